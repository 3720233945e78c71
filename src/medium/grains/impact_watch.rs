//! The run-time re-check of the step: the fastest impacts a grain medium really makes, against
//! those the step was chosen for ([`super::time_step`]). The engine feeds it what it already
//! computes each step — the fastest grain (the drift's largest speed, which the step-motion
//! check reads), the fastest grain relative to a link (the coupling's worst tunnelling
//! candidate) and the largest overlaps — so it costs a few comparisons a step.
//!
//! A grain at speed `v` strikes a grain at rest at `v` (`m* = m/2`); one near a link at
//! relative speed `u` strikes it at `u` (`m* ≈ m`). The shorter of their Hertz collision
//! times over dt is the steps per collision the run really had. Under `"auto"` the watch
//! warns when that is fewer than the step was chosen for (a faster impact than the estimate:
//! it names both speeds); with any step it warns when it falls below the study's failing
//! [`FAILING_STEPS_PER_COLLISION`]. The hard stops (overlap, step motion, tunnelling,
//! energy) stay the watchdog's.

use super::time_step::{GrainLaw, ImpactEstimate, FAILING_STEPS_PER_COLLISION};
use crate::binio::{Reader, Writer};
use crate::error::{Error, Result};
use serde::Serialize;

/// The fastest impacts of a run so far, for the summary.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Impacts {
    /// Largest grain speed (m/s).
    pub peak_grain_speed_m_s: f64,
    /// Largest speed of a grain near a link relative to the link's surface (m/s).
    pub peak_body_grain_speed_m_s: f64,
    /// Largest grain–grain or grain–wall overlap / smaller radius.
    pub peak_overlap_ratio: f64,
    /// Largest grain–link overlap / grain radius.
    pub peak_body_overlap_ratio: f64,
    /// Hertz collision time at those speeds (s; see the module doc).
    pub collision_s: f64,
    /// `collision_s / dt`.
    pub steps_per_collision: f64,
}

/// Tracks [`Impacts`] and judges them against the step's assumptions.
#[derive(Clone, Debug)]
pub struct ImpactWatch {
    law: GrainLaw,
    dt: f64,
    /// What `"auto"` assumed (`None`: the scene gave dt).
    assumed: Option<ImpactEstimate>,
    peaks: Impacts,
    /// A warning was printed already (this process).
    announced: bool,
}

impl ImpactWatch {
    pub fn new(law: GrainLaw, dt: f64, assumed: Option<ImpactEstimate>) -> ImpactWatch {
        ImpactWatch {
            law,
            dt,
            assumed,
            peaks: Impacts::default(),
            announced: false,
        }
    }

    /// A step's fastest grain and largest grain–grain overlap ratio.
    pub fn observe_grains(&mut self, speed: f64, overlap_ratio: f64) {
        let p = &mut self.peaks;
        p.peak_grain_speed_m_s = p.peak_grain_speed_m_s.max(speed);
        p.peak_overlap_ratio = p.peak_overlap_ratio.max(overlap_ratio);
        self.announce();
    }

    /// A coupling pass's fastest grain relative to a link and largest overlap ratio.
    pub fn observe_body(&mut self, rel_speed: Option<f64>, overlap_ratio: f64) {
        let p = &mut self.peaks;
        if let Some(u) = rel_speed {
            p.peak_body_grain_speed_m_s = p.peak_body_grain_speed_m_s.max(u);
        }
        p.peak_body_overlap_ratio = p.peak_body_overlap_ratio.max(overlap_ratio);
    }

    /// The peaks so far, with their collision time and steps per collision.
    pub fn impacts(&self) -> Impacts {
        let mut p = self.peaks;
        let body = (p.peak_body_grain_speed_m_s > 0.0).then_some(p.peak_body_grain_speed_m_s);
        // (a bed at rest: no impact, an unbounded collision time)
        p.collision_s = if p.peak_grain_speed_m_s > 0.0 || body.is_some() {
            self.law
                .shortest_time(p.peak_grain_speed_m_s.max(1e-300), body)
        } else {
            f64::INFINITY
        };
        p.steps_per_collision = p.collision_s / self.dt;
        p
    }

    /// Whether the impacts so far call for a warning: faster than `"auto"` assumed, or at
    /// fewer steps per collision than the study's failing threshold.
    fn tripped(&self, m: &Impacts) -> bool {
        m.steps_per_collision < FAILING_STEPS_PER_COLLISION
            || self.assumed.is_some_and(|a| m.collision_s < a.collision_s)
    }

    /// What the user should know about the impacts so far (none, or one warning).
    pub fn warning(&self) -> Option<String> {
        let m = self.impacts();
        if !self.tripped(&m) {
            return None;
        }
        let failing = m.steps_per_collision < FAILING_STEPS_PER_COLLISION;
        let measured = format!(
            "the fastest grain moved at {:.3} m/s and a grain met a link at {:.3} m/s relative \
             speed, so the shortest collision took ≈ {:.3e} s, {:.1} steps of dt = {:.3e} s",
            m.peak_grain_speed_m_s,
            m.peak_body_grain_speed_m_s,
            m.collision_s,
            m.steps_per_collision,
            self.dt
        );
        let fail_note = format!(
            "fewer than the {FAILING_STEPS_PER_COLLISION} at which the convergence study's runs \
             failed (docs/dem.md \"The time step\"): the result is not to be trusted; rerun \
             with time.dt_s ≤ {:.2e} s",
            m.collision_s / super::time_step::STEPS_PER_COLLISION
        );
        match &self.assumed {
            Some(a) if m.collision_s < a.collision_s => Some(format!(
                "time.dt_s = \"auto\" assumed impacts of at most {:.3} m/s between grains and \
                 {} at a link (collision time {:.3e} s); {measured}{}",
                a.grain_speed_m_s,
                a.body_speed_m_s
                    .map_or("none".to_string(), |v| format!("{v:.3} m/s")),
                a.collision_s,
                if failing {
                    format!(", {fail_note}")
                } else {
                    " (still more than the study's failing threshold: the step holds, with \
                     less margin)"
                        .to_string()
                }
            )),
            _ => Some(format!("{measured}, {fail_note}")),
        }
    }

    /// Prints the warning the first time there is one.
    fn announce(&mut self) {
        if self.announced || !self.tripped(&self.impacts()) {
            return;
        }
        if let Some(w) = self.warning() {
            eprintln!("warning: {w}");
            self.announced = true;
        }
    }

    /// Appends the peaks to a checkpoint (so a resumed run's summary is the whole run's).
    pub fn save_state(&self, w: &mut Vec<u8>) {
        let p = &self.peaks;
        for x in [
            p.peak_grain_speed_m_s,
            p.peak_body_grain_speed_m_s,
            p.peak_overlap_ratio,
            p.peak_body_overlap_ratio,
        ] {
            w.put_f64(x);
        }
    }

    pub fn restore_state(&mut self, r: &mut Reader<'_>) -> Result<()> {
        let mut f = [0.0; 4];
        for x in f.iter_mut() {
            *x = r
                .f64()
                .filter(|v| *v >= 0.0)
                .ok_or_else(|| Error::input("checkpoint: DEM impact peaks truncated or invalid"))?;
        }
        let p = &mut self.peaks;
        [
            p.peak_grain_speed_m_s,
            p.peak_body_grain_speed_m_s,
            p.peak_overlap_ratio,
            p.peak_body_overlap_ratio,
        ] = f;
        self.announced = self.warning().is_some();
        Ok(())
    }
}
