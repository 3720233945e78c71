//! The summary of a run that a library caller steps itself (the Python package): the same
//! metrics, recorded after the same steps, and the same `summary.json` object as
//! [`run_scene`](super::run_scene) writes, kept in memory, with no output files.

use super::report::Report;
use crate::error::Result;
use crate::metrics::Metrics;
use crate::output::summary::Summary;
use crate::scene::LoadedScene;
use crate::setup::Setup;
use crate::sim::Simulation;
use std::time::Instant;

/// A run's measurements, fed by [`step`](Tally::step).
pub struct Tally {
    report: Report,
    metrics: Metrics,
    total_steps: u64,
    /// Wall seconds spent in `step` (the CLI's wall time, too, starts after the set-up).
    wall_s: f64,
    /// The error that stopped the run, for the summary's `error`.
    error: Option<String>,
}

impl Tally {
    /// The tally of `scene` as `setup` built it, before `setup.sim`'s first step (it takes
    /// `setup.warnings` into the summary, as `run_scene` does).
    pub fn new(scene: &LoadedScene, setup: &mut Setup) -> Tally {
        let report = Report::new(scene, setup, None);
        // As `Recorders::open` does for a fresh run: the COM before the first step.
        let mut metrics = Metrics::new(setup.gait, scene.scene.robot.heading_deg.to_radians());
        metrics.record_com(setup.sim.time(), setup.sim.com());
        Tally {
            report,
            metrics,
            total_steps: super::total_steps(&scene.scene, setup.sim.dt()),
            wall_s: 0.0,
            error: None,
        }
    }

    /// Steps in the whole run (duration / dt).
    pub fn total_steps(&self) -> u64 {
        self.total_steps
    }

    /// The error that stopped the run, if one did.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// Takes one step of `sim` and records it, in `run_scene`'s order: the step, then at the
    /// run's last step `Simulation::finish` (an external controller says goodbye), then the
    /// metrics. A failed step records nothing and its error goes into the summary.
    pub fn step(&mut self, sim: &mut Simulation) -> Result<()> {
        let start = Instant::now();
        let result = sim.step().map(|()| {
            let end = if sim.steps() == self.total_steps {
                sim.finish()
            } else {
                Ok(())
            };
            self.metrics.record_step(sim);
            end
        });
        self.wall_s += start.elapsed().as_secs_f64();
        let result = result.and_then(|end| end);
        if let Err(e) = &result {
            self.error = Some(e.to_string());
        }
        result
    }

    /// The summary now: `completed` once the run has reached its last step without an error
    /// (as `run_scene`'s at its end), the numbers so far before that.
    pub fn summary(&mut self, sim: &Simulation) -> &Summary {
        self.report.fill(sim, &self.metrics, self.wall_s);
        let s = &mut self.report.summary;
        s.completed = self.error.is_none() && sim.steps() >= self.total_steps;
        s.error = self.error.clone();
        s
    }

    /// [`summary`](Self::summary) as summary.json's text.
    pub fn summary_json(&mut self, sim: &Simulation) -> Result<String> {
        self.summary(sim);
        self.report.json()
    }
}
