//! The per-area resistive-force law of one surface element (physics.md §6).
//!
//! sandswim uses the **sand-swimming form** of granular RFT (Maladen et al. 2009, physics.md
//! §6), written per unit area and per unit depth so that it applies to every surface element of
//! any shape, not only to a rod:
//!
//! ```text
//! σ∥(ψ) = C_F·cos ψ + C_S·(1 − sin ψ)          along the element, against its in-plane motion
//! σ⊥(ψ) = C_S·sin β₀ + C_F·sin ψ,  tan β₀ = γ₀·sin ψ     along −n, leading elements only
//! traction = −|z|·s(|v|)·(σ∥·t̂ + σ⊥·n)
//! ```
//!
//! with ψ the angle between the element's velocity v and the element's plane (0: sliding along
//! it, 90°: pushed head-on; sin ψ = |n·v̂|), n the outward normal, t̂ the direction of v's
//! component in the plane, |z| the depth of the element below the free surface (zero above it)
//! and C_S, C_F in N/m³ (stress per depth). Choices the doc leaves open, made here:
//!
//! * **Leading and trailing elements.** An element whose normal faces away from its motion
//!   (n·v < 0: the back of a body) gets no normal stress — the grains do not pull — but keeps
//!   the tangential stress σ∥(ψ), which vanishes as it becomes a true back face (ψ → 90°). The
//!   traction is thereby continuous in the direction of motion: at n·v = 0 both sides give σ∥(0)
//!   = C_F + C_S and σ⊥(0) = 0.
//! * **Slow regime.** The traction does not depend on speed, except for the regularisation
//!   s(|v|) = |v|/√(|v|² + v₀²) (v₀ = `regularisation_speed_m_s`) that makes it continuous at
//!   rest; above a few v₀ it is speed-independent to < 1 % (s(10·v₀) = 0.995).
//! * **Lift.** This form gives no vertical force for horizontal motion (σ⊥ is along n, σ∥ along
//!   the in-plane velocity); a vertical velocity component is resisted like any other, the same
//!   up as down. The 3D form of Li et al. (2013) in physics.md §6, which has lift and an up/down
//!   asymmetry, is written for plates whose normal and velocity lie in one vertical plane, and
//!   the robot's side faces move mostly at an angle to their normal in the horizontal plane,
//!   which that form does not describe; so it is not used here.
//!
//! The coefficients are fitted to DEM rod drags (`sandswim calibrate-rft`); signs are not
//! constrained by the fit, see docs/rft.md.

use crate::math::Vector;
use serde::{Deserialize, Serialize};

/// Coefficients of the sand-swimming law (per area, per depth).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RftLaw {
    /// C_S (N/m³): the "shape" term (β₀-dependent normal stress, tangential at small ψ).
    pub c_s_n_m3: f64,
    /// C_F (N/m³): the "friction" term.
    pub c_f_n_m3: f64,
    /// γ₀ (dimensionless): tan β₀ = γ₀·sin ψ.
    pub gamma0: f64,
    /// v₀ (m/s) of the zero-speed regularisation s(|v|) = |v|/√(|v|² + v₀²).
    pub regularisation_speed_m_s: f64,
}

/// Default v₀: well below the robot's element speeds (≈ 0.1 m/s), large enough that the
/// explicit medium force stays stable at the robot's time steps (effective damping ≈ F/v₀).
pub const DEFAULT_REGULARISATION_SPEED: f64 = 1e-3;

impl RftLaw {
    /// σ∥ and σ⊥ (N/m³, per depth) at angle ψ given by sin ψ ∈ [0, 1].
    pub fn stresses(&self, sin_psi: f64) -> (f64, f64) {
        let s = sin_psi.clamp(0.0, 1.0);
        let c = (1.0 - s * s).max(0.0).sqrt();
        // sin β₀ with tan β₀ = γ₀·sin ψ, without the trigonometric calls (hot loop).
        let tan_b = self.gamma0 * s;
        let sin_b = tan_b / (1.0 + tan_b * tan_b).sqrt();
        let par = self.c_f_n_m3 * c + self.c_s_n_m3 * (1.0 - s);
        let perp = self.c_s_n_m3 * sin_b + self.c_f_n_m3 * s;
        (par, perp)
    }

    /// Force per area (Pa) on an element with outward unit normal `n`, velocity `v`, at
    /// `depth` (m, ≤ 0 means above the surface: no force).
    pub fn traction(&self, n: Vector, v: Vector, depth: f64) -> Vector {
        let speed = v.length();
        if depth <= 0.0 || speed == 0.0 {
            return Vector::ZERO;
        }
        let vh = v / speed;
        let cos_nv = n.dot(vh);
        let (par, perp) = self.stresses(cos_nv.abs());
        let in_plane = vh - cos_nv * n;
        let t_len = in_plane.length();
        let mut stress = Vector::ZERO;
        if t_len > 1e-12 {
            stress += par * (in_plane / t_len);
        }
        if cos_nv > 0.0 {
            stress += perp * n;
        }
        let reg = speed / (speed * speed + self.regularisation_speed_m_s.powi(2)).sqrt();
        -depth * reg * stress
    }
}

/// The law of an RFT medium: the per-area form on surface elements, or the per-length rod form
/// on each link's axis (`rod`). Chosen by the coefficient file's `law.form`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Law {
    Area(RftLaw),
    Rod(super::rod::RodLaw),
}

impl Law {
    /// The coefficient file's name of the form.
    pub fn form(&self) -> &'static str {
        match self {
            Law::Area(_) => "area",
            Law::Rod(_) => "rod",
        }
    }

    /// The per-area law, if that is the form.
    pub fn area(&self) -> Option<&RftLaw> {
        match self {
            Law::Area(l) => Some(l),
            Law::Rod(_) => None,
        }
    }

    /// The rod law, if that is the form.
    pub fn rod(&self) -> Option<&super::rod::RodLaw> {
        match self {
            Law::Rod(l) => Some(l),
            Law::Area(_) => None,
        }
    }
}

impl From<RftLaw> for Law {
    fn from(l: RftLaw) -> Law {
        Law::Area(l)
    }
}

impl From<super::rod::RodLaw> for Law {
    fn from(l: super::rod::RodLaw) -> Law {
        Law::Rod(l)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LAW: RftLaw = RftLaw {
        c_s_n_m3: 3.0e4,
        c_f_n_m3: 1.0e4,
        gamma0: 2.0,
        regularisation_speed_m_s: 1e-3,
    };

    /// The form's limits: σ⊥(0) = 0, σ∥(90°) = 0, σ∥(0) = C_F + C_S, σ⊥(90°) = C_S·sin(atan γ₀) + C_F.
    #[test]
    fn limits_of_the_sand_swimming_form() {
        let (par0, perp0) = LAW.stresses(0.0);
        let (par90, perp90) = LAW.stresses(1.0);
        assert!(perp0.abs() < 1e-9 && par90.abs() < 1e-9);
        assert!((par0 - 4.0e4).abs() < 1e-6);
        let expect = 3.0e4 * (2.0f64.atan()).sin() + 1.0e4;
        assert!((perp90 - expect).abs() < 1e-6);
    }

    /// Head-on: the traction is along −n, ∝ depth; a back face (n·v = −1) feels nothing;
    /// above the surface nothing.
    #[test]
    fn head_on_back_face_and_surface() {
        let n = Vector::X;
        let v = Vector::X * 0.1;
        let t = LAW.traction(n, v, 0.05);
        let (_, perp) = LAW.stresses(1.0);
        let reg = 0.1 / (0.01f64 + 1e-6).sqrt();
        assert!((t - (-0.05 * reg * perp) * Vector::X).length() < 1e-9);
        assert!((LAW.traction(n, v, 0.10) - 2.0 * t).length() < 1e-9);
        assert_eq!(LAW.traction(-n, v, 0.05), Vector::ZERO);
        assert_eq!(LAW.traction(n, v, -0.01), Vector::ZERO);
        assert_eq!(LAW.traction(n, Vector::ZERO, 0.05), Vector::ZERO);
    }

    /// Continuity in the direction of motion across n·v = 0 (leading ↔ trailing).
    #[test]
    fn traction_is_continuous_across_the_side() {
        let n = Vector::Y;
        let e = 1e-7;
        let a = LAW.traction(n, Vector::new(1.0, e, 0.0), 0.05);
        let b = LAW.traction(n, Vector::new(1.0, -e, 0.0), 0.05);
        assert!((a - b).length() < 1e-6 * a.length(), "{a:?} vs {b:?}");
    }

    /// With positive coefficients the traction never does positive work: F·v ≤ 0.
    #[test]
    fn traction_is_dissipative_for_positive_coefficients() {
        for k in 0..200 {
            let a = k as f64 * 0.1;
            let n = Vector::new(a.cos(), a.sin() * 0.6, a.sin() * 0.8).normalize();
            let v = Vector::new((1.3 * a).sin(), (0.7 * a).cos(), 0.3 * a.sin());
            assert!(LAW.traction(n, v, 0.03).dot(v) <= 1e-12);
        }
    }
}
