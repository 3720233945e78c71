//! The active region — "model no more than a scene needs". Particles far from the robot and
//! at rest are **frozen**: not integrated, their contacts with each other skipped, but still
//! pushing on moving neighbours (one-sided pairs, grid.rs). They wake when the robot comes
//! within a distance or a moving neighbour touches them.
//!
//! "At rest" is judged by **displacement, not speed**: a settled bed of elastic grains
//! (restitution ≈ 0.9) never falls quiet — in the settled 6 mm bed a third of the grains move
//! faster than 1 mm/s at any instant, up to 5 cm/s, but these are µm-sized vibrations about
//! fixed places. A grain that flows moves by a sizeable fraction of its diameter.
//!
//! Every `update_every_steps` steps, particle by particle (slot order, serial; the distance
//! test to the region boxes runs on the threads first: the rules read only the state, so the
//! result does not depend on the thread count), with each particle's
//! *anchor* (its position when it last moved):
//! * **moving**: displaced more than `sleep_displacement_m` from its anchor → the anchor moves
//!   to it, its rest timer restarts, and it wakes its frozen neighbours (listed within the
//!   skin) — a disturbance spreads at least one neighbour layer per update, ≥ 6 m/s for the
//!   defaults, far faster than the grain flow it follows;
//! * **near**: its sphere is within `wake_distance_m` of a region box (the robot's link
//!   AABBs, nearest periodic image) → active (woken if frozen), rest timer restarted;
//! * **at rest**: active, neither moving nor near for `sleep_time_s` → frozen with zero
//!   velocity (its vibration energy is dropped).
//!
//! A frozen particle sits in the static equilibrium of the bed, so its missing integration
//! changes nothing until it wakes; the error of the approximation is that a frozen grain does
//! not yield to a push too weak to move its active neighbours by `sleep_displacement_m`,
//! which the wake distance keeps away from the robot. The tests and the paper-scene
//! comparison (docs/dem.md "Active region") measure its effect.

use crate::error::{Error, Result};
use crate::math::Vector;
use serde::{Deserialize, Serialize};

/// Thresholds of the active region.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActivityParams {
    /// Particles whose surface is within this distance of a region box stay active (m).
    pub wake_distance_m: f64,
    /// A particle displaced more than this from its anchor is moving (m).
    pub sleep_displacement_m: f64,
    /// How long a particle must stay at rest outside the wake distance to freeze (s).
    pub sleep_time_s: f64,
    /// Steps between activity updates.
    pub update_every_steps: u32,
}

impl ActivityParams {
    /// Defaults for grains of mean diameter `d` (m): wake distance 10 d (a frozen grain does
    /// not yield, so the region must hold the bed that the robot's push deforms, not only the
    /// few diameters of the shear zone: in the paper scene a 5 d wake raised η by ≈ 5 %, a
    /// 10 d one by 1.9 %, against every grain moving; docs/dem.md "Active region"), moving when
    /// displaced by 2 % of d (120 µm for 6 mm grains: 50× the vibration amplitude of a
    /// settled bed), at rest after 20 ms without (a mean speed below 6 mm/s), updated every
    /// 100 steps.
    pub fn for_grain(d: f64) -> Self {
        ActivityParams {
            wake_distance_m: 10.0 * d,
            sleep_displacement_m: 0.02 * d,
            sleep_time_s: 0.02,
            update_every_steps: 100,
        }
    }

    /// Checks the thresholds; `what` names the scene field in errors.
    pub fn validate(&self, what: &str) -> Result<()> {
        let pos = |name: &str, v: f64| {
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(Error::input(format!(
                    "{what}.{name} = {v} must be a positive finite number"
                )))
            }
        };
        pos("wake_distance_m", self.wake_distance_m)?;
        pos("sleep_displacement_m", self.sleep_displacement_m)?;
        pos("sleep_time_s", self.sleep_time_s)?;
        if self.update_every_steps == 0 {
            return Err(Error::input(format!(
                "{what}.update_every_steps must be ≥ 1"
            )));
        }
        Ok(())
    }
}

/// The box around all the region boxes of an update: a particle farther than the wake
/// distance from it (over every periodic image) is farther from each region box, so the
/// per-box tests are skipped for it. Most of a bed is that far in a robot scene.
pub struct RegionHull {
    lo: Vector,
    hi: Vector,
    /// The period of each horizontal axis (None: walled).
    period: [Option<f64>; 2],
}

impl RegionHull {
    /// The hull of `regions` (None if there are none) in a container with these periods.
    pub fn of(regions: &[(Vector, Vector)], period: [Option<f64>; 2]) -> Option<Self> {
        let (&first, rest) = regions.split_first()?;
        let (lo, hi) = rest.iter().fold(first, |(lo, hi), &(l, h)| {
            (
                Vector::new(lo.x.min(l.x), lo.y.min(l.y), lo.z.min(l.z)),
                Vector::new(hi.x.max(h.x), hi.y.max(h.y), hi.z.max(h.z)),
            )
        });
        Some(RegionHull { lo, hi, period })
    }

    /// Whether the sphere at `x` is surely farther than `reach` from every region box, over
    /// every periodic image: its distance to the hull exceeds `reach` by 1 nm, far more than
    /// the rounding of either computation (positions are ≲ 10 m, rounding ≲ 1e-14 m), so a
    /// particle this test calls far is far for the exact per-box test too.
    pub fn surely_beyond(&self, x: Vector, reach: f64) -> bool {
        let mut d2 = 0.0;
        for a in 0..3 {
            let e = match self.period.get(a).copied().flatten() {
                Some(l) if self.hi[a] - self.lo[a] < l => {
                    // offset past the hull's low end, in [0, l): the nearest image is either
                    // beyond the high end or before the low end
                    let t = x[a] - self.lo[a];
                    let t = t - l * (t / l).floor();
                    let w = self.hi[a] - self.lo[a];
                    if t <= w {
                        0.0
                    } else {
                        (t - w).min(l - t)
                    }
                }
                Some(_) => 0.0,
                None => (self.lo[a] - x[a]).max(x[a] - self.hi[a]).max(0.0),
            };
            d2 += e * e;
        }
        let r = reach + 1e-9;
        d2 > r * r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The hull test agrees with the distance to the nearest box over the periodic images
    /// wherever it calls a point far, and calls far every point well beyond the hull (it is a
    /// cheap pre-test, so it must never be wrong, and it must be useful). The boxes straddle
    /// both periodic faces, so a test that ignored the images would fail.
    #[test]
    fn hull_test_is_conservative_and_useful() {
        let l = [0.84, 0.24];
        let boxes = [
            (Vector::new(0.80, 0.20, 0.05), Vector::new(0.86, 0.23, 0.08)),
            (Vector::new(0.74, 0.18, 0.06), Vector::new(0.81, 0.21, 0.09)),
        ];
        let hull = RegionHull::of(&boxes, [Some(l[0]), Some(l[1])]).unwrap();
        let reach = 0.06;
        let exact = |x: Vector| {
            let mut best = f64::INFINITY;
            for kx in -2..=2 {
                for ky in -2..=2 {
                    let xi = x + Vector::new(kx as f64 * l[0], ky as f64 * l[1], 0.0);
                    for &(lo, hi) in &boxes {
                        best = best.min(crate::math::box_distance2(xi, lo, hi).sqrt());
                    }
                }
            }
            best
        };
        let mut far = 0;
        let mut rng = crate::medium::dem::particles::SplitMix64::new(7);
        for _ in 0..20000 {
            let x = Vector::new(
                rng.uniform(0.0, l[0]),
                rng.uniform(0.0, l[1]),
                rng.uniform(0.0, 0.13),
            );
            let d = exact(x);
            let called = hull.surely_beyond(x, reach);
            if called {
                assert!(d > reach, "{x} called far at {d} m");
            }
            // the hull reaches at most 0.07 m beyond the boxes, so a point farther than that
            // beyond the reach is called far
            if d > reach + 0.07 {
                far += 1;
                assert!(called, "{x} at {d} m not called far");
            }
        }
        assert!(
            far > 2000,
            "the test boxes leave only {far} clearly far points"
        );
    }
}
