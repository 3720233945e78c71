//! The math types of the whole crate: parry's f64 glam types (what rapier 0.36 speaks).

pub use parry3d_f64::math::{Pose, Real, Rotation, Vector};

/// Gravity of the scene frame: z up.
pub const STANDARD_GRAVITY: f64 = 9.81;

/// Squared distance from point `p` to the box `[lo, hi]` (0 inside).
#[inline]
pub fn box_distance2(p: Vector, lo: Vector, hi: Vector) -> f64 {
    let mut d2 = 0.0;
    for a in 0..3 {
        let e = (lo[a] - p[a]).max(p[a] - hi[a]).max(0.0);
        d2 += e * e;
    }
    d2
}
