//! Running a scene headless: the step loop with recorders, progress, Ctrl-C and the outputs.
//! Whatever happens (success, instability, Ctrl-C), `summary.json` and `timeseries.csv` in the
//! output directory are valid files; `completed` says whether the run reached its end.

use crate::error::{Error, Result};
use crate::metrics::Metrics;
use crate::output::frames::FrameWriter;
use crate::output::midline::MidlineRecorder;
use crate::output::summary::Summary;
use crate::output::timeseries::TimeSeries;
use crate::output::tracking::TrackingRecorder;
use crate::output::write_atomic;
use crate::scene::LoadedScene;
use crate::setup::{self, Setup};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// How to run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Show a progress bar on stderr (the CLI sets it when stderr is a terminal).
    pub progress: bool,
    /// Set by a Ctrl-C handler: the run stops at the next step and says so.
    pub interrupt: Option<Arc<AtomicBool>>,
}

/// Seconds of wall time between refreshes of summary.json during a run.
const SUMMARY_REFRESH_S: f64 = 10.0;

/// Runs `scene`, writing outputs into `out_dir`. Returns the summary; a failed run returns its
/// error after writing the summary with `completed: false` and the error text.
pub fn run_scene(scene: &LoadedScene, out_dir: &Path, opts: &RunOptions) -> Result<Summary> {
    std::fs::create_dir_all(out_dir).map_err(|e| Error::io(out_dir, e))?;
    let Setup {
        mut sim,
        gait,
        body_length_m,
        joint_amplitude_rad,
        warnings,
        robot_hash,
        bed_hash,
    } = setup::build_with(
        scene,
        &setup::BuildOptions {
            controller_log: Some(out_dir.join("controller.log")),
        },
    )?;
    let s = &scene.scene;
    let mut summary = Summary {
        sandswim_version: env!("CARGO_PKG_VERSION").into(),
        scene: scene.source.clone(),
        scene_hash: scene.hash(),
        robot_hash,
        bed_hash,
        overrides: scene.overrides.clone(),
        robot: sim.model.name.clone(),
        medium: s.medium.kind().into(),
        warnings,
        dt_s: sim.dt(),
        particles: sim.medium().particle_count(),
        body_length_m,
        mass_kg: sim.total_mass(),
        frequency_hz: gait.map(|g| g.frequency_hz),
        joint_amplitude_rad,
        wavelength_m: gait.map(|g| g.wavelength_m),
        ..Default::default()
    };
    let summary_path = out_dir.join("summary.json");
    let write_summary = |s: &Summary| -> Result<()> {
        let text = serde_json::to_string_pretty(s).map_err(|e| Error::run(e.to_string()))?;
        write_atomic(&summary_path, text.as_bytes())
    };
    write_summary(&summary)?;

    let mut series = TimeSeries::create(&out_dir.join("timeseries.csv"), &sim)?;
    let mut metrics = Metrics::new(gait, s.robot.heading_deg.to_radians());
    let total_steps = (s.time.duration_s / s.time.dt_s).round() as u64;
    let sample_every = ((1.0 / (s.output.sample_hz * s.time.dt_s)).round() as u64).max(1);
    let bar = crate::progress::Bar::new(opts.progress, s.time.duration_s);

    let start = Instant::now();
    let mut last_refresh = 0.0;
    metrics.record_com(sim.time(), sim.com());
    let mut midline = MidlineRecorder::new(sim.dt());
    midline.maybe_record(&sim);
    let mut tracking = TrackingRecorder::new(&sim);
    let mut frames = if s.output.frames_hz > 0.0 {
        let mut f = FrameWriter::new(out_dir, s.output.frames_hz, sim.dt())?;
        f.maybe_write(&sim)?;
        Some(f)
    } else {
        None
    };
    let mut result: Result<()> = Ok(());
    while sim.steps() < total_steps {
        if opts
            .interrupt
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
        {
            result = Err(Error::Interrupted);
            break;
        }
        if let Err(e) = sim.step() {
            result = Err(e);
            break;
        }
        if sim.steps() == total_steps {
            result = sim.finish();
        }
        let t = sim.time();
        metrics.record_com(t, sim.com());
        metrics.record_joints(t, sim.joints());
        midline.maybe_record(&sim);
        tracking.maybe_record(&sim);
        if let Some(f) = frames.as_mut() {
            f.maybe_write(&sim)?;
        }
        if sim.steps() % sample_every == 0 {
            series.sample(&sim)?;
            bar.set(t);
            let wall = start.elapsed().as_secs_f64();
            if wall - last_refresh > SUMMARY_REFRESH_S {
                last_refresh = wall;
                fill(&mut summary, &sim, &metrics, wall, body_length_m);
                write_summary(&summary)?;
            }
        }
    }
    bar.finish();
    let wall = start.elapsed().as_secs_f64();
    fill(&mut summary, &sim, &metrics, wall, body_length_m);
    summary.completed = result.is_ok();
    summary.error = result.as_ref().err().map(|e| e.to_string());
    write_summary(&summary)?;
    midline.write_plots(out_dir);
    tracking.write_plots(out_dir);
    result.map(|_| summary)
}

fn fill(
    summary: &mut Summary,
    sim: &crate::sim::Simulation,
    metrics: &Metrics,
    wall: f64,
    body_length_m: f64,
) {
    let r = metrics.report(body_length_m);
    summary.sim_time_s = sim.time();
    summary.wall_time_s = wall;
    summary.steps = sim.steps();
    summary.wave_speed_m_s = r.wave_speed_m_s;
    summary.forward_speed_m_s = r.forward_speed_m_s;
    summary.lateral_speed_m_s = r.lateral_speed_m_s;
    summary.vertical_speed_m_s = r.vertical_speed_m_s;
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
}
