//! The grains' contact law of the seed paper (Eq. 2), as pure functions, with its parameters:
//! the native DEM's pair and wall contacts and the robot–grain coupling use it, and so would
//! any other grain engine behind the coupling.
//!
//! Normal:  `Fn = k·δ^1.5 + Gn·δ̇·δ^0.5`, with δ the overlap and δ̇ = −(v_rel·n) its rate of
//! growth (the paper writes `− Gn·vn·δ^0.5` with vn the separation speed; either way the
//! damping resists both compression and expansion). `k` and `Gn` are used as given (no radius
//! scaling), exactly as in the paper and in `shared/peers/contact.lmp`.
//!
//! Choices the paper leaves open, all explicit parameters here:
//! * **Clamp** `Fn ≥ 0`: a separating pair never attracts (the damping term could otherwise
//!   pull the spheres together just before they part).
//! * **Regularised Coulomb** friction opposing the tangential slip velocity `vt` of the
//!   contact points (ω×r terms included):
//!   `|Fs| = min(µ·Fn, µ·Fn·|vt|/v_reg, γt·|vt|)` with `γt = x_γt·Gn·√δ`.
//!   Above the slip scale it is exactly Coulomb, µ·Fn. Below, it ramps linearly; the two ramps
//!   are there for two reasons:
//!   - `v_reg` (default 1e-4 m/s) is the slip-speed scale: no exact sign function at zero slip.
//!   - `γt` caps the ramp's slope. With `v_reg` alone the slope µ·Fn/v_reg grows with the load:
//!     at the bottom of a 13 cm bed (Fn ≈ 20·m·g) the tangential "viscosity" makes the explicit
//!     step unstable unless dt ≲ 1e-6 s (measured: friction chatter, wall loads 30 % off the
//!     weight at dt = 1e-5). `γt = x_γt·Gn·√δ` is exactly LAMMPS' `tangential
//!     linear_nohistory x_γt µ` (shared/peers/contact.lmp, x_γt = 100), whose slope grows only
//!     as Fn^(1/3) and is stable at t_c/50. Set `x_gt = 0` to use the v_reg ramp alone.
//!
//!   There is no tangential spring, so a bed creeps very slowly (slip ≲ 1 mm/s under shear)
//!   instead of holding static friction exactly.
//! * **Walls** (floor, side walls) use the same law with sphere–plane geometry (δ = r − distance
//!   to the plane) and their own µ (default 0.27, LAMMPS' `muwall`).
//! * The contact point sits at the middle of the overlap lens: the lever arm of sphere i is
//!   `r_i − δ/2` (for a wall `r − δ`, the contact point is on the plane).
//!
//! Body–particle contacts (the coupling) call [`hertz_coulomb_force`] with [`PairParams`] built
//! from `mu_bp`.

use crate::math::Vector;
use serde::{Deserialize, Serialize};

/// Parameters of the law for the whole medium (per pair type µ).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactParams {
    /// Hardness k of `k·δ^1.5` (kg s⁻² m⁻¹ᐟ²); paper: 2e5.
    pub k: f64,
    /// Damping Gn of `Gn·δ̇·δ^0.5` (kg s⁻¹ m⁻¹ᐟ²); paper: 5.
    pub gn: f64,
    /// Particle–particle friction; paper: 0.08.
    pub mu_pp: f64,
    /// Particle–wall (floor and side walls) friction; LAMMPS bench: 0.27.
    pub mu_wall: f64,
    /// Body(robot)–particle friction; paper: 0.27. Used by the coupling.
    pub mu_bp: f64,
    /// Slip-speed scale of the regularised Coulomb law (m/s).
    pub v_reg: f64,
    /// Slope cap of the friction ramp in units of Gn·√δ (LAMMPS x_γt); 0 = no cap.
    pub x_gt: f64,
}

impl Default for ContactParams {
    fn default() -> Self {
        ContactParams {
            k: 2e5,
            gn: 5.0,
            mu_pp: 0.08,
            mu_wall: 0.27,
            mu_bp: 0.27,
            v_reg: 1e-4,
            x_gt: 100.0,
        }
    }
}

impl ContactParams {
    /// Law for one pair type with friction `mu`.
    pub fn pair(&self, mu: f64) -> PairParams {
        PairParams {
            k: self.k,
            gn: self.gn,
            mu,
            v_reg: self.v_reg,
            x_gt: self.x_gt,
        }
    }
    pub fn particle_particle(&self) -> PairParams {
        self.pair(self.mu_pp)
    }
    pub fn particle_wall(&self) -> PairParams {
        self.pair(self.mu_wall)
    }
    pub fn body_particle(&self) -> PairParams {
        self.pair(self.mu_bp)
    }

    /// Checks ranges; `what` names the place for the message.
    pub fn validate(&self, what: &str) -> crate::Result<()> {
        let checks = [
            ("k", self.k, self.k > 0.0),
            ("gn", self.gn, self.gn >= 0.0),
            ("mu_pp", self.mu_pp, self.mu_pp >= 0.0),
            ("mu_wall", self.mu_wall, self.mu_wall >= 0.0),
            ("mu_bp", self.mu_bp, self.mu_bp >= 0.0),
            ("v_reg", self.v_reg, self.v_reg > 0.0),
            ("x_gt", self.x_gt, self.x_gt >= 0.0),
        ];
        for (name, v, ok) in checks {
            if !(ok && v.is_finite()) {
                return Err(crate::Error::input(format!(
                    "{what}: contact.{name} = {v} is invalid (k, v_reg must be > 0; gn, µ ≥ 0)"
                )));
            }
        }
        Ok(())
    }
}

/// Contact parameters a scene or a drag spec sets for one run over a bed poured with others
/// (`medium.contact`): each given field replaces the bed's value, the packing stays the bed's.
/// µ_bp is not here: it has its own field (`medium.mu_body_particle`), which always replaces
/// the bed's.
///
/// A bed settled under other values is not in equilibrium under these: a smaller k deepens
/// every overlap (δ ∝ k^(-2/3) at a given load), a different µ_pp changes which contacts slip.
/// The run then starts with the bed relaxing; docs/dem.md "Contact parameters for one run"
/// gives the measured size of that relaxation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactOverrides {
    /// Hardness k (kg s⁻² m⁻¹ᐟ²), > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k: Option<f64>,
    /// Damping Gn (kg s⁻¹ m⁻¹ᐟ²), ≥ 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gn: Option<f64>,
    /// Particle–particle friction, ≥ 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu_pp: Option<f64>,
    /// Particle–wall (floor, side walls) friction, ≥ 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu_wall: Option<f64>,
    /// Slip-speed scale of the friction ramp (m/s), > 0: how the law treats near-zero slip
    /// (every contact: grain–grain, wall, body).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v_reg: Option<f64>,
}

impl ContactOverrides {
    /// `params` with every given field replaced.
    pub fn apply(&self, params: &mut ContactParams) {
        let set = |slot: &mut f64, v: Option<f64>| {
            if let Some(v) = v {
                *slot = v;
            }
        };
        set(&mut params.k, self.k);
        set(&mut params.gn, self.gn);
        set(&mut params.mu_pp, self.mu_pp);
        set(&mut params.mu_wall, self.mu_wall);
        set(&mut params.v_reg, self.v_reg);
    }

    /// Checks each given value's range; `what` names the section for the message (e.g.
    /// "scene paper.toml: medium.contact").
    pub fn validate(&self, what: &str) -> crate::Result<()> {
        let fields = [
            (
                "k",
                self.k,
                "a finite number > 0",
                self.k.is_some_and(|v| v > 0.0),
            ),
            (
                "gn",
                self.gn,
                "a finite number ≥ 0",
                self.gn.is_some_and(|v| v >= 0.0),
            ),
            (
                "mu_pp",
                self.mu_pp,
                "a finite number ≥ 0",
                self.mu_pp.is_some_and(|v| v >= 0.0),
            ),
            (
                "mu_wall",
                self.mu_wall,
                "a finite number ≥ 0",
                self.mu_wall.is_some_and(|v| v >= 0.0),
            ),
            (
                "v_reg",
                self.v_reg,
                "a finite number > 0 (m/s)",
                self.v_reg.is_some_and(|v| v > 0.0),
            ),
        ];
        for (name, value, valid, ok) in fields {
            if let Some(v) = value {
                if !(ok && v.is_finite()) {
                    return Err(crate::Error::input(format!(
                        "{what}.{name} = {v}: must be {valid}"
                    )));
                }
            }
        }
        Ok(())
    }
}

/// A tangential spring with history on the grain–grain and grain–wall contacts
/// (`medium.tangential_history`; absent = the paper's sliding law, Eq. 2, which has none).
///
/// The sliding law opposes the slip *velocity*: a contact that does not slip carries no
/// friction, so a sheared packing creeps instead of sticking. The standard remedy (Cundall &
/// Strack 1979; Mindlin 1949 for Hertzian spheres) is an elastic tangential displacement ξ
/// accumulated over the contact's life: `Ft = −kt·a·ξ − γt·vt`, truncated at µ·Fn (ξ
/// rescaled to the cap while slipping). Here it is the Hertz–Mindlin companion of the paper's
/// normal law, so it adds no free stiffness: for equal elastic spheres (and a sphere on a
/// rigid wall) the tangential stiffness 8G*·a is `3(1 − ν)/(2 − ν)` times the Hertz prefactor
/// kn = k/√R_eff, with ν the grains' Poisson ratio; the damping γt is `damping`·Gn·√δ, the
/// normal law's dashpot. LAMMPS runs it exactly (`pair granular … tangential mindlin`); the
/// native DEM has no per-contact state and refuses it. The robot's skin keeps the sliding law
/// (µ_bp on a smooth skin).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TangentialHistory {
    /// The grains' Poisson ratio ν (default 0.35, a generic hard polymer: polystyrene 0.34,
    /// PMMA 0.37; the paper's "plastic" is not named). In (−1, 0.5].
    pub poisson_ratio: f64,
    /// Tangential dashpot in units of the normal one, Gn·√δ (default 1: the same dashpot).
    pub damping: f64,
}

impl Default for TangentialHistory {
    fn default() -> Self {
        TangentialHistory {
            poisson_ratio: 0.35,
            damping: 1.0,
        }
    }
}

impl TangentialHistory {
    /// Mindlin's tangential stiffness 8G* over the Hertz prefactor kn (Fn = kn·√R_eff·δ^1.5 =
    /// (4/3)E*·√R_eff·δ^1.5): with 1/E* = 2(1 − ν²)/E and 1/G* = 2·2(2 − ν)(1 + ν)/E for a pair
    /// of equal spheres (or half of each for a sphere on a rigid wall), 8G*/kn = 6G*/E* =
    /// 3(1 − ν)/(2 − ν).
    pub fn stiffness_over_kn(&self) -> f64 {
        let nu = self.poisson_ratio;
        3.0 * (1.0 - nu) / (2.0 - nu)
    }

    /// Checks ranges; `what` names the section (e.g. "scene s.toml: medium.tangential_history").
    pub fn validate(&self, what: &str) -> crate::Result<()> {
        let nu = self.poisson_ratio;
        if !(nu.is_finite() && nu > -1.0 && nu <= 0.5) {
            return Err(crate::Error::input(format!(
                "{what}.poisson_ratio = {nu}: must be in (−1, 0.5] (an elastic solid's Poisson \
                 ratio)"
            )));
        }
        let x = self.damping;
        if !(x.is_finite() && x >= 0.0) {
            return Err(crate::Error::input(format!(
                "{what}.damping = {x}: must be a finite number ≥ 0 (units of the normal \
                 dashpot Gn·√δ)"
            )));
        }
        Ok(())
    }
}

/// Rolling resistance on the grain–grain and grain–wall contacts (`medium.rolling_resistance`;
/// absent = none, as in the paper's law): a spring–dashpot–slider on the contact's rolling
/// displacement whose torque is capped at `mu`·Fn·R_eff (LAMMPS `rolling sds`; the native DEM
/// has no per-contact state and refuses it). Spheres without it roll freely, so sticking
/// contacts still let a packing flow by rolling. The spring and dashpot are those of a typical
/// bed contact of the paper's law (δ ≈ 10 µm, ten grain weights in the 6 mm bed): stiffness
/// 1.5·k·√δ ≈ 950 N/m, damping Gn·√δ ≈ 0.016 N·s/m; only `mu` is a choice of the scene.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RollingResistance {
    /// Rolling friction coefficient (torque cap over Fn·R_eff), ≥ 0; DEM practice 0.01–0.1.
    pub mu: f64,
}

impl RollingResistance {
    /// The typical contact overlap the spring and dashpot are taken at (m).
    pub const DELTA_REF: f64 = 1e-5;

    /// Rolling spring (N/m) of the law `c` at [`Self::DELTA_REF`].
    pub fn stiffness(&self, c: &ContactParams) -> f64 {
        1.5 * c.k * Self::DELTA_REF.sqrt()
    }

    /// Rolling dashpot (N·s/m) of the law `c` at [`Self::DELTA_REF`].
    pub fn damping(&self, c: &ContactParams) -> f64 {
        c.gn * Self::DELTA_REF.sqrt()
    }

    pub fn validate(&self, what: &str) -> crate::Result<()> {
        if !(self.mu.is_finite() && self.mu >= 0.0) {
            return Err(crate::Error::input(format!(
                "{what}.mu = {}: must be a finite number ≥ 0",
                self.mu
            )));
        }
        Ok(())
    }
}

/// The law for one pair type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairParams {
    pub k: f64,
    pub gn: f64,
    pub mu: f64,
    pub v_reg: f64,
    pub x_gt: f64,
}

/// Magnitude of the normal force for overlap `delta` > 0 and overlap rate `delta_dot`
/// (positive while approaching), clamped at zero.
#[inline(always)]
pub fn normal_force(delta: f64, delta_dot: f64, p: &PairParams) -> f64 {
    let s = delta.sqrt();
    (s * (p.k * delta + p.gn * delta_dot)).max(0.0)
}

/// Normal force magnitude and the friction coefficient `c` such that `Fs = −c·vt`, for
/// overlap `delta` > 0, overlap rate `delta_dot` and squared slip speed `vt2`:
/// `c = min(µFn / max(|vt|, v_reg), γt)` (see the module doc). The particle force loop
/// evaluates the same expression lane-wise (forces.rs).
#[inline(always)]
pub fn normal_and_friction(delta: f64, delta_dot: f64, vt2: f64, p: &PairParams) -> (f64, f64) {
    let s = delta.sqrt();
    let fn_mag = (s * (p.k * delta + p.gn * delta_dot)).max(0.0);
    let coulomb = p.mu * fn_mag / vt2.sqrt().max(p.v_reg);
    let c = if p.x_gt > 0.0 {
        coulomb.min(p.x_gt * p.gn * s)
    } else {
        coulomb
    };
    (fn_mag, c)
}

/// Contact force on body A from body B.
///
/// * `delta`: overlap (m); no force for `delta ≤ 0`.
/// * `n`: unit normal pointing from B towards A (the direction A is pushed).
/// * `v_rel`: velocity of A's material contact point minus B's (ω×r terms included).
///
/// Returns `(normal force vector, tangential force vector)` on A; B gets the opposite.
#[inline(always)]
pub fn hertz_coulomb_force(
    delta: f64,
    n: Vector,
    v_rel: Vector,
    p: &PairParams,
) -> (Vector, Vector) {
    if delta <= 0.0 {
        return (Vector::ZERO, Vector::ZERO);
    }
    let vn = v_rel.dot(n); // separation speed
    let vt = v_rel - vn * n;
    let (fn_mag, c) = normal_and_friction(delta, -vn, vt.length_squared(), p);
    (fn_mag * n, -c * vt)
}

/// Undamped Hertz collision time of `m_eff·δ'' = −k·δ^1.5` at impact speed `v`:
/// `t_c = 2.9432·δ_max/v` with `δ_max = (5·m_eff·v²/(4k))^(2/5)`. Damping lengthens the real
/// contact (792 vs 782 µs for 6 mm plastic at 0.1 m/s), so this is the conservative number
/// for choosing dt.
pub fn hertz_collision_time(m_eff: f64, k: f64, v: f64) -> f64 {
    let delta_max = (5.0 * m_eff * v * v / (4.0 * k)).powf(0.4);
    2.943_2 * delta_max / v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_force_without_overlap() {
        let p = ContactParams::default().particle_particle();
        let (f, t) = hertz_coulomb_force(-1e-6, Vector::Z, Vector::X, &p);
        assert_eq!(f, Vector::ZERO);
        assert_eq!(t, Vector::ZERO);
    }

    #[test]
    fn static_normal_force_is_k_delta_to_1_5() {
        let p = ContactParams::default().particle_particle();
        let (f, t) = hertz_coulomb_force(1e-4, Vector::Z, Vector::ZERO, &p);
        assert!((f.z - 2e5 * 1e-6).abs() < 1e-12);
        assert_eq!(t, Vector::ZERO);
    }

    #[test]
    fn damping_resists_approach_and_clamps_on_fast_separation() {
        let p = ContactParams::default().particle_particle();
        // approaching: v_rel · n < 0
        let (f_in, _) = hertz_coulomb_force(1e-4, Vector::Z, -Vector::Z, &p);
        assert!(f_in.z > 2e5 * 1e-6);
        // separating fast: the damping would exceed the spring, clamp to zero
        let (f_out, _) = hertz_coulomb_force(1e-4, Vector::Z, 100.0 * Vector::Z, &p);
        assert_eq!(f_out.z, 0.0);
    }

    #[test]
    fn friction_is_mu_fn_above_v_reg_and_linear_below() {
        let p = ContactParams::default().particle_particle();
        let (f, t) = hertz_coulomb_force(1e-4, Vector::Z, Vector::new(1.0, 0.0, 0.0), &p);
        assert!((t.length() - p.mu * f.z).abs() < 1e-15);
        assert!(t.x < 0.0);
        let q = PairParams { x_gt: 0.0, ..p };
        let (f2, t2) = hertz_coulomb_force(1e-4, Vector::Z, Vector::new(0.5e-4, 0.0, 0.0), &q);
        assert!((t2.length() - 0.5 * q.mu * f2.z).abs() < 1e-15);
        // with the LAMMPS cap the slope is x_gt·Gn·√δ
        let (_, t3) = hertz_coulomb_force(1e-4, Vector::Z, Vector::new(1e-6, 0.0, 0.0), &p);
        assert!((t3.length() - 100.0 * 5.0 * 1e-2 * 1e-6).abs() < 1e-18);
    }

    #[test]
    fn mindlin_stiffness_ratio_has_the_textbook_limits() {
        // The incremental stiffnesses are kt = 8G*·a and kn' = dFn/dδ = 2E*·a, so
        // kt/kn' = 4G*/E* = 2(1 − ν)/(2 − ν): 1 for ν = 0, 2/3 for an incompressible solid,
        // 0.824 for ν = 0.3 (Mindlin 1949; e.g. Johnson, Contact Mechanics §7.2).
        for (nu, want) in [(0.0, 1.0), (0.5, 2.0 / 3.0), (0.3, 1.4 / 1.7)] {
            let h = TangentialHistory {
                poisson_ratio: nu,
                ..Default::default()
            };
            // kn' = 1.5·kn·a: the ratio to the prefactor is 1.5 times the incremental one
            let got = h.stiffness_over_kn() / 1.5;
            assert!((got - want).abs() < 1e-12, "ν {nu}: {got} vs {want}");
        }
    }

    #[test]
    fn tangential_history_ranges_are_checked() {
        let ok = TangentialHistory::default();
        assert!(ok.validate("t").is_ok());
        let bad = TangentialHistory {
            poisson_ratio: 0.6,
            ..ok
        };
        let e = bad.validate("t").unwrap_err().to_string();
        assert!(e.contains("t.poisson_ratio = 0.6"), "{e}");
        let bad = TangentialHistory {
            damping: -1.0,
            ..ok
        };
        assert!(bad
            .validate("t")
            .unwrap_err()
            .to_string()
            .contains("damping"));
    }

    #[test]
    fn collision_time_matches_physics_md_order() {
        // 6 mm plastic pair at 1 m/s: physics.md lists 504 µs with damping; undamped is shorter.
        let m = 1030.0 * std::f64::consts::PI / 6.0 * 0.006f64.powi(3);
        let t = hertz_collision_time(m / 2.0, 2e5, 1.0);
        assert!(t > 4.5e-4 && t < 5.04e-4, "{t}");
    }
}
