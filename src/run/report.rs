//! A run's `summary.json`: what is known before the first step (scene, hashes, medium, gait),
//! then the measurements filled in from the simulation and the metrics, written atomically at
//! the start, every few seconds of wall time, and at the end.

use crate::error::{Error, Result};
use crate::fsio::write_atomic;
use crate::metrics::Metrics;
use crate::output::summary::Summary;
use crate::scene::LoadedScene;
use crate::setup::Setup;
use crate::sim::Simulation;
use std::path::PathBuf;

/// The summary of a run and where it is written.
pub struct Report {
    pub summary: Summary,
    /// `None`: kept in memory only (`run::Tally`, a run a library caller steps).
    path: Option<PathBuf>,
    body_length_m: f64,
    /// The set-up's warnings; the medium's run-time ones follow them.
    setup_warnings: Vec<String>,
}

impl Report {
    /// The summary before the first step, for `scene` as `setup` built it (`setup.sim`),
    /// written to `path` (`None`: never written, see [`json`](Self::json)).
    pub fn new(scene: &LoadedScene, setup: &mut Setup, path: Option<PathBuf>) -> Report {
        let sim = &setup.sim;
        let setup_warnings = std::mem::take(&mut setup.warnings);
        let summary = Summary {
            sandswim_version: env!("CARGO_PKG_VERSION").into(),
            scene: scene.source.clone(),
            scene_hash: scene.hash(),
            robot_hash: setup.robot_hash.clone(),
            bed_hash: setup.bed_hash.clone(),
            overrides: scene.overrides.clone(),
            robot: sim.model.name.clone(),
            medium: scene.scene.medium.kind().into(),
            warnings: setup_warnings.clone(),
            dt_s: sim.dt(),
            time_step: Some(setup.time_step.clone()),
            particles: sim.medium().particle_count(),
            medium_parameters: sim
                .medium()
                .parameters()
                .into_iter()
                .map(|(k, v)| (k.to_string(), v))
                .collect(),
            free_surface_height_m: setup.free_surface_height_m,
            body_length_m: setup.body_length_m,
            mass_kg: sim.total_mass(),
            frequency_hz: setup.gait.map(|g| g.frequency_hz),
            joint_amplitude_rad: setup.joint_amplitude_rad,
            wavelength_m: setup.gait.map(|g| g.wavelength_m),
            ..Default::default()
        };
        Report {
            summary,
            path,
            body_length_m: setup.body_length_m,
            setup_warnings,
        }
    }

    /// The summary as summary.json's text.
    pub fn json(&self) -> Result<String> {
        serde_json::to_string_pretty(&self.summary).map_err(|e| Error::run(e.to_string()))
    }

    /// Writes summary.json (atomically: a reader never sees half a file); nothing for a
    /// summary kept in memory.
    pub fn write(&self) -> Result<()> {
        match &self.path {
            Some(path) => write_atomic(path, self.json()?.as_bytes()),
            None => Ok(()),
        }
    }

    /// Fills in the measurements so far: `sim`'s time and steps, `metrics`' report, `wall`
    /// seconds of wall time, the profile and the medium's work.
    pub fn fill(&mut self, sim: &Simulation, metrics: &Metrics, wall: f64) {
        let summary = &mut self.summary;
        let r = metrics.report(self.body_length_m);
        summary.sim_time_s = sim.time();
        summary.wall_time_s = wall;
        summary.steps = sim.steps();
        summary.wave_speed_m_s = r.wave_speed_m_s;
        summary.forward_speed_m_s = r.forward_speed_m_s;
        summary.lateral_speed_m_s = r.lateral_speed_m_s;
        summary.vertical_speed_m_s = r.vertical_speed_m_s;
        summary.mean_com_depth_m = summary
            .free_surface_height_m
            .zip(r.mean_com_height_m)
            .map(|(surface, z)| surface - z);
        summary.body_lengths_per_cycle = r.body_lengths_per_cycle;
        summary.eta = r.eta;
        summary.cycles_measured = r.cycles_measured;
        summary.com_displacement_m = r.com_displacement_m;
        summary.joint_tracking_rms_rad = r.joint_tracking_rms_rad;
        summary.mean_abs_torque_n_m = r.mean_abs_torque_n_m;
        summary.mean_mechanical_power_w = r.mean_mechanical_power_w;
        summary.wall_s_per_sim_s = if sim.time() > 0.0 {
            wall / sim.time()
        } else {
            0.0
        };
        summary.particle_steps_per_s = if wall > 0.0 {
            sim.medium().particle_count() as f64 * sim.steps() as f64 / wall
        } else {
            0.0
        };
        summary.mean_active_fraction = sim.medium().mean_active_fraction();
        summary.impacts = sim.medium().impacts();
        summary.warnings = self.setup_warnings.clone();
        summary.warnings.extend(sim.medium().run_warnings());
        let p = sim.profile();
        summary.profile_s = [
            ("control", p.control),
            ("medium_wrenches", p.medium_wrenches),
            ("robot", p.robot),
            ("medium_advance", p.medium_advance),
        ]
        .into_iter()
        .chain(sim.medium().stage_seconds())
        .map(|(k, v)| (k.to_string(), v))
        .collect();
        summary.medium_work = sim
            .medium()
            .work_counts()
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect();
    }
}
