//! The time step a grain medium needs, from its contact law and the speeds of the scene
//! (`time.dt_s = "auto"`, docs/dem.md "The time step").
//!
//! A Hertz contact `Fn = k·δ^1.5` between bodies of reduced mass `m*` meeting at speed `v`
//! lasts `t_c = 3.218·(m*/k)^(2/5)·v^(−1/5)` ([`hertz_collision_time`], undamped; the paper's
//! damping `Gn` lengthens it, 792 against 782 µs for 6 mm plastic at 0.1 m/s, so the undamped
//! time is the conservative one). A step resolves such a collision in `t_c/dt` steps; the
//! convergence study (`results/dt-auto/`, docs/dem.md) found η, speed and peak overlap settled
//! from [`STEPS_PER_COLLISION`] steps per collision at the fastest impact the scene can make.
//!
//! The fastest impacts, as estimated before the run ([`ImpactEstimate`]):
//! * **body–grain** at the robot's peak surface speed `v_b` (from the gait,
//!   `setup::controller::gait_speed`), `m* ≈ m` (the link outweighs a grain by 10³);
//! * **grain–grain** at `PUSH_FACTOR·v_b`: a grain struck by a much heavier body leaves at
//!   `(1 + e)·v_b ≤ 2·v_b` (e ≤ 1) and then strikes its neighbours, `m* = m/2`; and never
//!   below the **settling speed** `√(2·g·d)` (free fall over one diameter: a poured bed's
//!   grains land on each other at about that speed).
//!
//! `t_c` falls only as `v^(−1/5)`, so a generous speed costs little: twice the speed is 13 %
//! more steps. The smaller of the two collision times sets the step.

use super::contact::hertz_collision_time;
use crate::math::STANDARD_GRAVITY;
use serde::Serialize;

/// Steps per collision at the estimated fastest impact that the convergence study found
/// enough (η, forward speed and peak overlap within the run-to-run spread of the finest step;
/// docs/dem.md "The time step", `results/dt-auto/`).
pub const STEPS_PER_COLLISION: f64 = 12.0;

/// Below this many steps per collision the study's runs failed (the watchdog stopped them or
/// η left the spread): the run-time check warns louder when measured impacts bring a run
/// there.
pub const FAILING_STEPS_PER_COLLISION: f64 = 5.0;

/// A grain struck by a much heavier body leaves at most at `(1 + e)` times the body's speed,
/// `e ≤ 1`: the grain–grain impacts the robot causes are taken at twice its surface speed.
pub const PUSH_FACTOR: f64 = 2.0;

/// What the step depends on in a grain medium's law.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct GrainLaw {
    /// The lightest grain's mass (kg): its collisions are the shortest.
    pub lightest_mass_kg: f64,
    /// The smallest grain diameter (m), for the settling speed.
    pub smallest_diameter_m: f64,
    /// Hardness k of `Fn = k·δ^1.5` (kg s⁻² m⁻¹ᐟ²), after the scene's overrides.
    pub k: f64,
}

impl GrainLaw {
    /// Hertz collision time of two grains meeting at `v` (`m* = m/2`).
    pub fn grain_grain_time(&self, v: f64) -> f64 {
        hertz_collision_time(0.5 * self.lightest_mass_kg, self.k, v)
    }

    /// Hertz collision time of a grain and a robot link meeting at `v` (`m* ≈ m`).
    pub fn body_grain_time(&self, v: f64) -> f64 {
        hertz_collision_time(self.lightest_mass_kg, self.k, v)
    }

    /// The shorter collision time of grains meeting at `grain_speed` and of a link meeting a
    /// grain at `body_speed` (none: no robot speed known).
    pub fn shortest_time(&self, grain_speed: f64, body_speed: Option<f64>) -> f64 {
        let gg = self.grain_grain_time(grain_speed);
        body_speed.map_or(gg, |v| gg.min(self.body_grain_time(v)))
    }
}

/// The fastest impacts foreseen before the run, and their collision time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ImpactEstimate {
    pub law: GrainLaw,
    /// The robot's peak surface speed from its gait (m/s; `None` without a foreseeable gait).
    pub body_speed_m_s: Option<f64>,
    /// `√(2·g·d)` for the smallest grain (m/s).
    pub settling_speed_m_s: f64,
    /// `max(PUSH_FACTOR × body speed, settling speed)` (m/s).
    pub grain_speed_m_s: f64,
    pub push_factor: f64,
    /// Hertz collision time of two grains at `grain_speed_m_s` (s).
    pub grain_grain_collision_s: f64,
    /// Hertz collision time of a link and a grain at `body_speed_m_s` (s).
    pub body_grain_collision_s: Option<f64>,
    /// The shorter of the two (s): what the step must resolve.
    pub collision_s: f64,
}

impl ImpactEstimate {
    /// For `law`, a robot whose surface moves at up to `body_speed` (m/s) and gravity of
    /// magnitude `gravity` (m/s²).
    pub fn new(law: GrainLaw, body_speed: Option<f64>, gravity: f64) -> ImpactEstimate {
        // (standard gravity when the scene's is weaker: a bed poured under gravity carries
        // its landing speeds)
        let g = gravity.abs().max(STANDARD_GRAVITY);
        let settling = (2.0 * g * law.smallest_diameter_m).sqrt();
        let grain = body_speed.map_or(settling, |v| (PUSH_FACTOR * v).max(settling));
        let gg = law.grain_grain_time(grain);
        let bg = body_speed.map(|v| law.body_grain_time(v));
        ImpactEstimate {
            law,
            body_speed_m_s: body_speed,
            settling_speed_m_s: settling,
            grain_speed_m_s: grain,
            push_factor: PUSH_FACTOR,
            grain_grain_collision_s: gg,
            body_grain_collision_s: bg,
            collision_s: bg.map_or(gg, |b| gg.min(b)),
        }
    }

    /// The automatic step: the collision time over [`STEPS_PER_COLLISION`].
    pub fn auto_dt(&self) -> f64 {
        self.collision_s / STEPS_PER_COLLISION
    }

    /// One sentence of why: the impact that sets the step and its collision time.
    pub fn reasoning(&self, dt: f64) -> String {
        let l = &self.law;
        let body = match (self.body_speed_m_s, self.body_grain_collision_s) {
            (Some(v), Some(t)) => format!(
                "; the robot's surface at ≤ {v:.3} m/s (its gait) meets a grain (m* ≈ m) in \
                 {t:.3e} s and pushes grains to ≤ {}× that",
                self.push_factor
            ),
            _ => "; no robot speed foreseen".to_string(),
        };
        format!(
            "dt = {dt:.3e} s = t_c/{:.1}, t_c = {:.3e} s the Hertz collision time (k = {:.3e}, \
             lightest grain {:.3e} kg, d = {:.2e} m) of two grains (m* = m/2) meeting at \
             {:.3} m/s (the larger of {} × the robot's speed and the settling speed √(2gd) = \
             {:.3} m/s){body}",
            self.collision_s / dt,
            self.grain_grain_collision_s,
            l.k,
            l.lightest_mass_kg,
            l.smallest_diameter_m,
            self.grain_speed_m_s,
            self.push_factor,
            self.settling_speed_m_s,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plastic6mm() -> GrainLaw {
        let m = 1030.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.003f64.powi(3);
        GrainLaw {
            lightest_mass_kg: m,
            smallest_diameter_m: 0.006,
            k: 2e5,
        }
    }

    #[test]
    fn collision_time_is_the_closed_form() {
        // physics.md §2: t_c = 792 µs for 6 mm plastic at 0.1 m/s with the paper's damping,
        // which lengthens the contact; undamped it is 1.3 % shorter, 782 µs
        let t = plastic6mm().grain_grain_time(0.1);
        assert!(t < 792e-6 && t > 0.98 * 792e-6, "{t}");
        // t_c ∝ (m*/k)^(2/5)·v^(−1/5): 3.2181 = 2.9432·(5/4)^(2/5)
        let l = plastic6mm();
        let closed = 2.9432
            * 1.25f64.powf(0.4)
            * (0.5 * l.lightest_mass_kg / l.k).powf(0.4)
            * 0.1f64.powf(-0.2);
        assert!((t / closed - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_grain_grain_impact_at_twice_the_body_speed_sets_the_step() {
        let e = ImpactEstimate::new(plastic6mm(), Some(0.7), 9.81);
        assert_eq!(e.grain_speed_m_s, 1.4);
        // m/2 at 2v against m at v: (1/2)^(2/5)·2^(−1/5) = 0.66 of the body's time
        let ratio = e.grain_grain_collision_s / e.body_grain_collision_s.unwrap();
        assert!((ratio - 0.5f64.powf(0.4) * 2f64.powf(-0.2)).abs() < 1e-12);
        assert_eq!(e.collision_s, e.grain_grain_collision_s);
        // without a robot the settling speed √(2·g·d) sets it
        let s = ImpactEstimate::new(plastic6mm(), None, STANDARD_GRAVITY);
        let settle = (2.0 * STANDARD_GRAVITY * 0.006).sqrt();
        assert!((s.grain_speed_m_s - settle).abs() < 1e-15);
    }
}
