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
//!
//! Also (each with the particle id, its position, the step and the likely fix):
//! * **a particle moving more than `max_step_fraction` of its radius in one step** (default
//!   20 %): the contact law resolves an impact over ~10 steps only while a step moves a
//!   particle by a small part of the overlap it builds; checked every step from the largest
//!   speed the half kick already returns (free), the offender found by a scan only on a trip;
//! * **a particle leaving the domain** (checked every `check_every` steps, a scan of the
//!   positions): its centre more than a radius below the floor or beyond a wall (it went
//!   through: the contact is too stiff for dt), or above a ceiling `ceiling_heights` × the
//!   bed's height (the larger of the box's nominal `lz` and the highest sphere top at the
//!   start): flung out of an open box, it would never come back into the physics;
//! * **a particle tunnelling through a robot segment** (checked by the coupling, see
//!   [`crate::medium::grains::coupling`]): its speed relative to the segment, times dt, above
//!   `max_tunnel_fraction` of the segment's thinnest dimension, or its centre inside the
//!   segment.
//!
//! Before a run, [`cost_warning`] estimates its wall time from the particle-steps and
//! [`ASSUMED_PARTICLE_STEPS_PER_S`].

use super::container::Container;
use super::particles::Particles;
use crate::error::Error;
use crate::math::Vector;
use crate::medium::grains::contact::hertz_collision_time;
use crate::medium::grains::TunnelCandidate;
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WatchdogParams {
    pub max_overlap: f64,
    pub ke_growth: f64,
    pub check_every: u64,
    /// Impact speed (m/s) at which the collision time sets dt.
    pub v_char: f64,
    /// Largest displacement of a particle in one step, as a fraction of its radius.
    pub max_step_fraction: f64,
    /// The ceiling of the open box, in bed heights (see the module doc).
    pub ceiling_heights: f64,
    /// Largest displacement of a particle relative to a robot segment in one step, as a
    /// fraction of the segment's thinnest dimension.
    pub max_tunnel_fraction: f64,
}

impl Default for WatchdogParams {
    fn default() -> Self {
        WatchdogParams {
            max_overlap: 0.3,
            ke_growth: 100.0,
            check_every: 50,
            v_char: 1.0,
            max_step_fraction: 0.2,
            ceiling_heights: 10.0,
            max_tunnel_fraction: 0.25,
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

fn fmt_pos(p: Vector) -> String {
    format!("({:.4}, {:.4}, {:.4}) m", p.x, p.y, p.z)
}

/// The region a particle centre may occupy: beyond it the particle has left the domain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Domain {
    container: Container,
    /// z of the ceiling (m).
    pub ceiling: f64,
}

impl Domain {
    /// The domain of `container` with the ceiling `ceiling_heights` × the larger of the box's
    /// nominal height and the highest sphere top of `p` (the bed's height at the start).
    pub fn new(container: Container, p: &Particles, ceiling_heights: f64) -> Domain {
        let top = (0..p.len())
            .map(|i| p.pos[i].z + p.radius[i])
            .fold(container.size[2], f64::max);
        Domain {
            container,
            ceiling: ceiling_heights * top,
        }
    }

    /// Why a sphere at `x` with radius `r` is outside, if it is.
    fn outside(&self, x: Vector, r: f64) -> Option<&'static str> {
        let c = &self.container;
        if x.z < -r {
            return Some("below the floor");
        }
        if x.z > self.ceiling {
            return Some("above the ceiling");
        }
        let walled = |axis: usize, v: f64| !c.periodic[axis] && (v < -r || v > c.size[axis] + r);
        if walled(0, x.x) || walled(1, x.y) {
            return Some("outside a wall");
        }
        None
    }

    /// The first particle (lowest id) outside the domain, as the watchdog's error.
    pub fn check(
        &self,
        p: &Particles,
        step: u64,
        time: f64,
        dt: f64,
        info: &DtInfo,
    ) -> Result<(), Error> {
        let Some((s, why)) = (0..p.len())
            .filter_map(|s| self.outside(p.pos[s], p.radius[s]).map(|w| (s, w)))
            .min_by_key(|(s, _)| p.id[*s])
        else {
            return Ok(());
        };
        let fix =
            match why {
                "above the ceiling" => format!(
                "it was flung up (ceiling {:.3} m = bed height × {:.0}): an impact far faster than \
                 the bed's flow, usually a step too large for the contacts (or the robot moving \
                 too fast); {}",
                self.ceiling,
                self.ceiling / self.container.size[2].max(1e-300),
                info.advice(dt)
            ),
                _ => {
                    format!(
                "it went through the {} in one step: the contact is too stiff or the particle \
                 too fast for the step; {}",
                if why == "below the floor" { "floor" } else { "wall" },
                info.advice(dt)
            )
                }
            };
        Err(Error::run(format!(
            "DEM particle left the domain at step {step} (t = {time:.6} s): particle {} at {} is \
             {why} (box {:?} m, periodic {:?}). Likely fix: {fix}",
            p.id[s],
            fmt_pos(p.pos[s]),
            self.container.size,
            self.container.periodic,
        )))
    }
}

/// Checks that no particle moves more than `fraction` of its radius in the next step.
/// `vmax2` is the largest squared speed (the kick returns it), `r_min` the smallest radius:
/// only when `vmax2·dt² > (fraction·r_min)²` are the particles scanned for the offender.
#[allow(clippy::too_many_arguments)]
pub fn check_step_motion(
    p: &Particles,
    vmax2: f64,
    r_min: f64,
    fraction: f64,
    step: u64,
    time: f64,
    dt: f64,
    info: &DtInfo,
) -> Result<(), Error> {
    let lim = fraction * r_min / dt;
    if vmax2 <= lim * lim {
        return Ok(());
    }
    let worst = (0..p.len())
        .map(|s| (s, p.vel[s].length() * dt / p.radius[s]))
        .filter(|(_, ratio)| *ratio > fraction)
        .max_by(|a, b| a.1.total_cmp(&b.1));
    let Some((s, ratio)) = worst else {
        return Ok(());
    };
    let v = p.vel[s].length();
    let dt_ok = 0.5 * fraction * p.radius[s] / v;
    Err(Error::run(format!(
        "DEM particle too fast at step {step} (t = {time:.6} s): particle {} at {} moves \
         {:.3e} m per step (speed {v:.3e} m/s), {:.0} % of its radius {:.3e} m (limit {:.0} %). \
         Likely fix: a step at which it moves ≤ half the limit, dt ≤ {dt_ok:.2e} s, or find \
         what accelerated it (the robot's speed, an external force, an initial overlap); {}",
        p.id[s],
        fmt_pos(p.pos[s]),
        v * dt,
        100.0 * ratio,
        p.radius[s],
        100.0 * fraction,
        info.advice(dt)
    )))
}

/// A particle passing through a robot segment (`t`, found by the coupling next to link
/// `link`, whose verdict [`TunnelCandidate::trips`] gave): what stopped the run.
pub fn tunnelling(
    t: &TunnelCandidate,
    link: &str,
    step: u64,
    time: f64,
    fraction: f64,
    dt: f64,
) -> Error {
    let TunnelCandidate {
        id,
        pos,
        thinnest,
        rel_speed,
        inside,
        ..
    } = *t;
    let what = if inside {
        format!(
            "has its centre inside the segment (relative speed {rel_speed:.3e} m/s): it is \
             passing through"
        )
    } else {
        format!(
            "moves {:.3e} m per step relative to it ({rel_speed:.3e} m/s), {:.0} % of the \
             segment's thinnest dimension {thinnest:.3e} m (limit {:.0} %)",
            rel_speed * dt,
            100.0 * rel_speed * dt / thinnest,
            100.0 * fraction
        )
    };
    let dt_ok = 0.5 * fraction * thinnest / rel_speed.max(1e-300);
    Error::run(format!(
        "DEM particle tunnelling through robot link '{link}' at step {step} (t = {time:.6} s): \
         particle {id} at {} {what}. Likely fix: a smaller dt (≤ {dt_ok:.2e} s keeps it to half \
         the limit), a slower gait or robot start, or a thicker segment",
        fmt_pos(pos)
    ))
}

/// Particle-steps per second assumed for the pre-run cost estimate: 1e7 on 2 threads, i.e.
/// 5e6 per thread, rounded down from the measured 9.1e6 (1 thread) and 1.7e7 (2 threads) on
/// the settled 1e5-grain 6 mm bed (BENCHMARKS.md), leaving room for the coupling and a
/// loaded machine. The estimate scales it with the scene's thread count.
pub const ASSUMED_PARTICLE_STEPS_PER_S_PER_THREAD: f64 = 5e6;
/// The same figure for 2 threads (what docs/dem.md quotes).
pub const ASSUMED_PARTICLE_STEPS_PER_S: f64 = 2.0 * ASSUMED_PARTICLE_STEPS_PER_S_PER_THREAD;
/// A run estimated above this wall time (s) gets a warning before it starts.
pub const COST_WARNING_S: f64 = 3600.0;

/// What a DEM run will cost, from its size: particles × steps at the assumed throughput.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CostEstimate {
    pub particle_steps: f64,
    /// Estimated wall time (s).
    pub wall_s: f64,
}

impl CostEstimate {
    pub fn new(particles: usize, steps: u64, threads: usize) -> CostEstimate {
        let particle_steps = particles as f64 * steps as f64;
        let rate = ASSUMED_PARTICLE_STEPS_PER_S_PER_THREAD * threads.max(1) as f64;
        CostEstimate {
            particle_steps,
            wall_s: particle_steps / rate,
        }
    }
}

/// The warning for a run estimated above [`COST_WARNING_S`], with what would make it cheaper;
/// `None` below it. `dt`, `default_dt`: the scene's step and the DEM default (t_c/50).
pub fn cost_warning(
    est: &CostEstimate,
    particles: usize,
    duration_s: f64,
    dt: f64,
    default_dt: f64,
    threads: usize,
    active_region: bool,
) -> Option<String> {
    if est.wall_s <= COST_WARNING_S {
        return None;
    }
    let hours = est.wall_s / 3600.0;
    let per_hour = COST_WARNING_S / est.wall_s;
    let mut cheaper = vec![
        format!(
            "a coarser bed (cost ∝ particles: at most {:.0} particles for an hour; doubling the \
             grain diameter divides the count by 8)",
            particles as f64 * per_hour
        ),
        format!(
            "a shorter duration (time.duration_s ≤ {:.3} s for an hour)",
            duration_s * per_hour
        ),
        "a cheaper medium (medium.kind = \"rft\" costs no particles, see docs/rft.md \"RFT\" \
         for its accuracy; medium.kind = \"floor\" for a surface gait)"
            .to_string(),
    ];
    if !active_region {
        cheaper.insert(
            0,
            "the active region (medium.active_region = {}: grains far from the robot and at \
             rest are frozen; ≈ 4× fewer integrated in the paper scene)"
                .to_string(),
        );
    }
    if dt < default_dt {
        cheaper.push(format!(
            "a larger dt (the scene's {dt:.2e} s is below the DEM default {default_dt:.2e} s)"
        ));
    }
    cheaper.push(format!(
        "more threads (medium.threads = {threads} now; the estimate assumes {:.0e} \
         particle-steps/s per thread)",
        ASSUMED_PARTICLE_STEPS_PER_S_PER_THREAD
    ));
    let bound = if active_region {
        " (an upper bound: the active region integrates only the grains near the robot)"
    } else {
        ""
    };
    Some(format!(
        "cost: {particles} particles × {:.3e} steps = {:.2e} particle-steps, ≈ {hours:.1} h of \
         wall time at the assumed throughput{bound}; cheaper: {}",
        est.particle_steps / particles.max(1) as f64,
        est.particle_steps,
        cheaper.join("; ")
    ))
}
