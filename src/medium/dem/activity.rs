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
//! Every `update_every_steps` steps, particle by particle (slot order, serial: the rules read
//! only the state, so the result does not depend on the thread count), with each particle's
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
//! comparison (README "Active region") measure its effect.

use crate::error::{Error, Result};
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
    /// 10 d one by 1.9 %, against every grain moving; README "Active region"), moving when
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
