//! Rigid-body mass properties: URDF RPY rotations, moving an inertia tensor between frames,
//! combining bodies (parallel-axis theorem) and checking that an inertia tensor is physical.

use crate::math::{Pose, Rotation, Vector};
use parry3d_f64::math::{Matrix, SymmetricEigen3};

/// Relative tolerance of the triangle-inequality check on principal moments.
pub const TRIANGLE_TOLERANCE: f64 = 1e-9;

/// URDF's fixed-axis roll-pitch-yaw: R = Rz(yaw)·Ry(pitch)·Rx(roll).
pub fn rpy_rotation(roll: f64, pitch: f64, yaw: f64) -> Rotation {
    Rotation::from_rotation_z(yaw)
        * Rotation::from_rotation_y(pitch)
        * Rotation::from_rotation_x(roll)
}

/// A URDF `<origin xyz rpy>` as a pose.
pub fn urdf_pose(xyz: [f64; 3], rpy: [f64; 3]) -> Pose {
    Pose::from_parts(
        Vector::from_array(xyz),
        rpy_rotation(rpy[0], rpy[1], rpy[2]),
    )
}

/// The symmetric inertia matrix from URDF's six components.
pub fn inertia_matrix(ixx: f64, ixy: f64, ixz: f64, iyy: f64, iyz: f64, izz: f64) -> Matrix {
    Matrix::from_cols(
        Vector::new(ixx, ixy, ixz),
        Vector::new(ixy, iyy, iyz),
        Vector::new(ixz, iyz, izz),
    )
}

/// Mass, centre of mass and inertia about the centre of mass, all in one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassProps {
    pub mass: f64,
    pub com: Vector,
    pub inertia: Matrix,
}

impl MassProps {
    /// No mass at all.
    pub const ZERO: MassProps = MassProps {
        mass: 0.0,
        com: Vector::ZERO,
        inertia: Matrix::ZERO,
    };

    /// The same body described in a frame in which the current frame has pose `pose`:
    /// com' = pose·com, I' = R·I·Rᵀ.
    pub fn transformed(&self, pose: &Pose) -> MassProps {
        let r = Matrix::from_quat(pose.rotation);
        MassProps {
            mass: self.mass,
            com: pose.transform_point(self.com),
            inertia: r * self.inertia * r.transpose(),
        }
    }

    /// The rigid union of two bodies given in the same frame (parallel-axis theorem).
    pub fn combined(&self, other: &MassProps) -> MassProps {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return MassProps::ZERO;
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let inertia = self.inertia
            + shift(self.mass, self.com - com)
            + other.inertia
            + shift(other.mass, other.com - com);
        MassProps { mass, com, inertia }
    }
}

/// Parallel-axis term m·(|d|²·E − d·dᵀ).
fn shift(mass: f64, d: Vector) -> Matrix {
    let outer = Matrix::from_cols(d * d.x, d * d.y, d * d.z);
    (Matrix::IDENTITY * d.length_squared() - outer) * mass
}

/// Principal moments (ascending) of a symmetric inertia tensor.
pub fn principal_moments(inertia: &Matrix) -> Vector {
    SymmetricEigen3::eigenvalues(*inertia)
}

/// Checks that an inertia tensor is finite, positive definite and satisfies the triangle
/// inequality of its principal moments. Returns what is wrong, for an error message.
pub fn check_inertia(inertia: &Matrix) -> std::result::Result<(), String> {
    let m = inertia;
    let (ixx, ixy, ixz) = (m.x_axis.x, m.y_axis.x, m.z_axis.x);
    let (iyy, iyz, izz) = (m.y_axis.y, m.z_axis.y, m.z_axis.z);
    let values = format!("ixx={ixx:e} ixy={ixy:e} ixz={ixz:e} iyy={iyy:e} iyz={iyz:e} izz={izz:e}");
    if ![ixx, ixy, ixz, iyy, iyz, izz].iter().all(|v| v.is_finite()) {
        return Err(format!("inertia has a non-finite component ({values})"));
    }
    // Sylvester's criterion: all leading principal minors positive.
    let minor2 = ixx * iyy - ixy * ixy;
    let det = m.determinant();
    let p = principal_moments(m);
    if ixx <= 0.0 || minor2 <= 0.0 || det <= 0.0 || p.x <= 0.0 {
        return Err(format!(
            "inertia is not positive definite ({values}; principal moments {:e}, {:e}, {:e}); \
             every principal moment must be > 0",
            p.x, p.y, p.z
        ));
    }
    let tol = TRIANGLE_TOLERANCE * (p.x + p.y + p.z);
    if p.z > p.x + p.y + tol {
        return Err(format!(
            "inertia violates the triangle inequality ({values}; principal moments {:e}, {:e}, \
             {:e}: the largest exceeds the sum of the other two, which no real body can do)",
            p.x, p.y, p.z
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn box_props(m: f64, a: f64, b: f64, c: f64, com: Vector) -> MassProps {
        let k = m / 12.0;
        MassProps {
            mass: m,
            com,
            inertia: inertia_matrix(
                k * (b * b + c * c),
                0.0,
                0.0,
                k * (a * a + c * c),
                0.0,
                k * (a * a + b * b),
            ),
        }
    }

    #[test]
    fn two_half_boxes_make_one_box() {
        // Two 1×1×1 cubes of 1 kg side by side along x = one 2×1×1 box of 2 kg.
        let l = box_props(1.0, 1.0, 1.0, 1.0, Vector::new(-0.5, 0.0, 0.0));
        let r = box_props(1.0, 1.0, 1.0, 1.0, Vector::new(0.5, 0.0, 0.0));
        let both = l.combined(&r);
        let whole = box_props(2.0, 2.0, 1.0, 1.0, Vector::ZERO);
        assert!((both.mass - 2.0).abs() < 1e-15);
        assert!(both.com.length() < 1e-15);
        assert!(both.inertia.abs_diff_eq(whole.inertia, 1e-12));
    }

    #[test]
    fn rotated_tensor_and_checks() {
        let b = box_props(1.0, 3.0, 2.0, 1.0, Vector::ZERO);
        let pose = urdf_pose([0.0; 3], [0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let t = b.transformed(&pose);
        // A yaw of 90° swaps the x and y moments.
        assert!((t.inertia.x_axis.x - b.inertia.y_axis.y).abs() < 1e-12);
        assert!((t.inertia.y_axis.y - b.inertia.x_axis.x).abs() < 1e-12);
        assert!(check_inertia(&t.inertia).is_ok());
        assert!(check_inertia(&inertia_matrix(1.0, 0.0, 0.0, 1.0, 0.0, 3.0)).is_err());
        assert!(check_inertia(&inertia_matrix(1.0, 0.0, 0.0, 0.0, 0.0, 1.0)).is_err());
        // A flat plate sits exactly on the triangle bound and is accepted.
        assert!(check_inertia(&inertia_matrix(1.0, 0.0, 0.0, 2.0, 0.0, 3.0)).is_ok());
    }
}
