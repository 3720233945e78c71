//! Stability watchdog and time-step advice.
//!
//! The step limit comes from the Hertz collision time `t_c` of the lightest pair at a
//! characteristic impact speed (default 1 m/s, a fast granular flow; physics.md §2):
//! * default dt = `t_c/50` (≈ 1e-5 s for 6 mm plastic): restitution and contact time of a
//!   binary collision are then within ≈ 1 % of the exact ODE;
//! * "accuracy limit" = `t_c/10`: above it a collision is resolved in fewer than ~10 steps;
//!   an elastic gas's energy error passes 5e-4 and a restitution's error 1 %
//!   (`sandswim stability dem`);
//! * "stable limit" = `2/ω_max` ≈ `0.50·t_c`: velocity Verlet's linear stability limit at the
//!   peak Hertz stiffness `1.5·k·√δ_max` of a head-on impact at the characteristic speed.
//!   Above it a collision gains energy (e > 1) and a gas blows up within a few hundred steps
//!   (the watchdog trips; tests/stability.rs brackets it at 0.9× and 1.05×). A user dt above
//!   the accuracy limit is accepted (the watchdog watches); its messages name the limits.
//!
//! Checks (stop with `Error::Run` naming cause, step and fix): non-finite state, an overlap
//! beyond `max_overlap` of the smaller radius (default 30 %: the law is soft — a settled 6 mm
//! bed has ≈ 0.1 %, but a head-on pair impact at 1 m/s reaches 5.6 % and at 3 m/s 13 %, a wall
//! impact 1.3× more — so only tunnelling or impacts ≳ 8 m/s exceed it),
//! and kinetic-energy blow-up: every `check_every` steps the total kinetic energy may grow by
//! at most `ke_growth` (default 100×) over `max(previous check, N·m·g·d)`; the floor term
//! keeps a bed starting at rest from tripping it.

use super::contact::hertz_collision_time;
use crate::error::Error;
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WatchdogParams {
    pub max_overlap: f64,
    pub ke_growth: f64,
    pub check_every: u64,
    /// Impact speed (m/s) at which the collision time sets dt.
    pub v_char: f64,
}

impl Default for WatchdogParams {
    fn default() -> Self {
        WatchdogParams {
            max_overlap: 0.3,
            ke_growth: 100.0,
            check_every: 50,
            v_char: 1.0,
        }
    }
}

/// Time-step numbers for a particle set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DtInfo {
    /// Hertz collision time of the lightest pair at `v_char`.
    pub t_c: f64,
    /// `t_c/50`.
    pub default_dt: f64,
    /// `t_c/10`: coarser steps run but resolve a collision in fewer than 10 steps.
    pub accuracy_limit: f64,
    /// `2/ω_max` (≈ 0.50·t_c): velocity Verlet is unstable at the peak contact stiffness of a
    /// `v_char` impact above it.
    pub stable_limit: f64,
}

impl DtInfo {
    /// From the lightest particle mass `m_min`, hardness `k` and impact speed `v_char`.
    pub fn new(m_min: f64, k: f64, v_char: f64) -> DtInfo {
        let m_eff = 0.5 * m_min;
        let t_c = hertz_collision_time(m_eff, k, v_char);
        // Peak overlap of the impact (energy balance ½·m·v² = 2/5·k·δ^2.5) and the contact's
        // stiffness there, dF/dδ = 1.5·k·√δ.
        let delta_max = (1.25 * m_eff * v_char * v_char / k).powf(0.4);
        let omega_max = (1.5 * k * delta_max.sqrt() / m_eff).sqrt();
        DtInfo {
            t_c,
            default_dt: t_c / 50.0,
            accuracy_limit: t_c / 10.0,
            stable_limit: 2.0 / omega_max,
        }
    }

    /// The fix to propose for a failure observed with step `dt`.
    pub fn advice(&self, dt: f64) -> String {
        if dt > self.stable_limit {
            format!(
                "dt = {dt:.3e} s is above the stable limit ≈ {:.2e} s for these particles \
                 (velocity Verlet at the peak stiffness of an impact at the characteristic \
                 speed, ≈ t_c/2 with the Hertz collision time t_c = {:.3e} s); use dt ≤ {:.2e} s",
                self.stable_limit, self.t_c, self.default_dt
            )
        } else if dt > self.accuracy_limit {
            format!(
                "dt = {dt:.3e} s is below the stable limit ≈ {:.2e} s but above the accuracy \
                 limit ≈ {:.2e} s (t_c/10, Hertz collision time t_c = {:.3e} s): collisions \
                 take fewer than 10 steps, gain energy, and impacts faster than the \
                 characteristic speed go unstable; use dt ≤ {:.2e} s",
                self.stable_limit, self.accuracy_limit, self.t_c, self.default_dt
            )
        } else {
            format!(
                "dt = {dt:.3e} s is within the accuracy limit ≈ {:.1e} s, so the likely cause is \
                 an external force or initial overlap too large for the particles, or impacts far \
                 faster than the characteristic speed; reduce dt (e.g. to {:.2e} s) or check the \
                 initial state and external forces",
                self.accuracy_limit,
                self.default_dt / 4.0
            )
        }
    }
}

/// What stopped the run.
pub fn non_finite(step: u64, time: f64, id: u32, dt: f64, info: &DtInfo) -> Error {
    Error::run(format!(
        "DEM unstable at step {step} (t = {time:.6} s): particle {id} has a non-finite \
         position or velocity. {}",
        info.advice(dt)
    ))
}

pub fn overlap(
    step: u64,
    time: f64,
    id: u32,
    ratio: f64,
    limit: f64,
    dt: f64,
    info: &DtInfo,
) -> Error {
    Error::run(format!(
        "DEM unstable at step {step} (t = {time:.6} s): particle {id} overlaps a neighbour or \
         wall by {:.1} % of its radius (limit {:.1} %). {}",
        100.0 * ratio,
        100.0 * limit,
        info.advice(dt)
    ))
}

pub fn energy(
    step: u64,
    time: f64,
    ke: f64,
    reference: f64,
    growth: f64,
    dt: f64,
    info: &DtInfo,
) -> Error {
    Error::run(format!(
        "DEM unstable at step {step} (t = {time:.6} s): kinetic energy {ke:.3e} J grew more \
         than {growth}× over {reference:.3e} J within one watchdog interval. {}",
        info.advice(dt)
    ))
}
