//! `sandswim bench rft`: an RFT scene (by default the paper scene with the swim-fitted rod
//! law) run whole at a ladder of time steps on the calling thread, through the same set-up,
//! `Simulation::step` and metrics (`run::Tally`) as `sandswim run`, with no output files. Per
//! dt: simulated seconds per wall second and per CPU second of this thread, µs per step, the
//! step's split by stage (`sim::StageSeconds`), and η and forward speed against the finest dt.
//!
//! What it leaves out of a `sandswim run`: the time series, midline, tracking and power
//! recorders and the plots written at the end (measured apart; docs/rft.md "Speed").

use super::cpu_time::thread_cpu_s;
use crate::error::{Error, Result};
use crate::run::Tally;
use crate::scene::LoadedScene;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The scene `bench rft` runs without `--scene`.
pub const DEFAULT_SCENE: &str = "configs/paper-rft-rod-ends.toml";
/// The override it adds to the default scene: the law fitted to the DEM swim.
pub const DEFAULT_LAW: &str = "medium.coefficients=\"rft-swim-plastic6mm.toml\"";
/// The default ladder of time steps (s).
pub const DEFAULT_DTS: [f64; 7] = [5e-5, 1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3];

/// What to run.
#[derive(Clone, Debug)]
pub struct RftBenchOptions {
    /// The scene file; `None`: [`DEFAULT_SCENE`] with [`DEFAULT_LAW`].
    pub scene: Option<PathBuf>,
    /// Overrides as in `sandswim run --set`, applied after the default law's.
    pub set: Vec<String>,
    /// The time steps (s), in any order; η is compared against the smallest.
    pub dts: Vec<f64>,
}

/// One dt of the ladder.
#[derive(Clone, Debug, serde::Serialize)]
pub struct RftBenchRow {
    pub dt_s: f64,
    pub steps: u64,
    pub sim_s: f64,
    pub wall_s: f64,
    /// CPU seconds of the stepping thread (`None` without a thread clock).
    pub cpu_s: Option<f64>,
    pub sim_s_per_wall_s: f64,
    pub sim_s_per_cpu_s: Option<f64>,
    /// Wall µs per step.
    pub us_per_step: f64,
    /// Fractions of the wall time in the step's stages: rapier's multibody step (with the
    /// momentum projection), the medium's wrenches (the RFT law), control (joint read-out,
    /// controller, servos, motor commands), and the rest (medium advance, link read-out, the
    /// watchdog, the metrics).
    pub robot_frac: f64,
    pub medium_frac: f64,
    pub control_frac: f64,
    pub rest_frac: f64,
    pub completed: bool,
    pub error: Option<String>,
    pub eta: Option<f64>,
    pub forward_speed_m_s: Option<f64>,
    pub joint_tracking_rms_rad: Option<f64>,
    /// Relative change of η and speed against the finest dt of the ladder.
    pub eta_change: Option<f64>,
    pub speed_change: Option<f64>,
}

/// Runs the ladder; a dt whose run fails (unstable) gives a row with its error.
pub fn bench_rft(opts: &RftBenchOptions) -> Result<Vec<RftBenchRow>> {
    if opts.dts.is_empty() || opts.dts.iter().any(|&dt| !(dt.is_finite() && dt > 0.0)) {
        return Err(Error::input(format!(
            "bench rft: --dt {:?}: need one or more finite time steps > 0",
            opts.dts
        )));
    }
    let (scene, mut set) = match &opts.scene {
        Some(p) => (p.clone(), Vec::new()),
        None => (PathBuf::from(DEFAULT_SCENE), vec![DEFAULT_LAW.to_string()]),
    };
    set.extend(opts.set.iter().cloned());
    let mut dts = opts.dts.clone();
    dts.sort_by(f64::total_cmp);
    let mut rows = Vec::with_capacity(dts.len());
    for &dt in &dts {
        rows.push(one_dt(&scene, &set, dt)?);
    }
    let finest = rows.first().map(|r| (r.eta, r.forward_speed_m_s));
    if let Some((eta0, v0)) = finest {
        let change = |x: Option<f64>, x0: Option<f64>| match (x, x0) {
            (Some(x), Some(x0)) if x0 != 0.0 => Some(x / x0 - 1.0),
            _ => None,
        };
        for r in &mut rows {
            r.eta_change = change(r.eta, eta0);
            r.speed_change = change(r.forward_speed_m_s, v0);
        }
    }
    Ok(rows)
}

fn one_dt(scene: &Path, set: &[String], dt: f64) -> Result<RftBenchRow> {
    let mut set = set.to_vec();
    set.push(format!("time.dt_s={dt:e}"));
    let loaded = LoadedScene::from_file(scene, &set)?;
    if loaded.scene.medium.kind() != "rft" {
        eprintln!(
            "bench rft: note: {} is a '{}' scene, not an RFT one",
            scene.display(),
            loaded.scene.medium.kind()
        );
    }
    let mut setup = crate::setup::build(&loaded)?;
    let mut tally = Tally::new(&loaded, &mut setup);
    let mut sim = setup.sim;
    let total = tally.total_steps();
    let (cpu0, start) = (thread_cpu_s(), Instant::now());
    while sim.steps() < total {
        if tally.step(&mut sim).is_err() {
            break;
        }
    }
    let wall = start.elapsed().as_secs_f64();
    let cpu = thread_cpu_s().zip(cpu0).map(|(b, a)| b - a);
    let s = tally.summary(&sim).clone();
    let p = sim.profile();
    let frac = |x: f64| if wall > 0.0 { x / wall } else { 0.0 };
    let sim_s = sim.time();
    Ok(RftBenchRow {
        dt_s: dt,
        steps: sim.steps(),
        sim_s,
        wall_s: wall,
        cpu_s: cpu,
        sim_s_per_wall_s: sim_s / wall,
        sim_s_per_cpu_s: cpu.map(|c| sim_s / c),
        us_per_step: wall / sim.steps().max(1) as f64 * 1e6,
        robot_frac: frac(p.robot),
        medium_frac: frac(p.medium_wrenches),
        control_frac: frac(p.control),
        rest_frac: frac(wall - p.robot - p.medium_wrenches - p.control),
        completed: s.completed,
        error: s.error.clone(),
        eta: s.eta,
        forward_speed_m_s: s.forward_speed_m_s,
        joint_tracking_rms_rad: s.joint_tracking_rms_rad,
        eta_change: None,
        speed_change: None,
    })
}

/// The ladder as a text table.
pub fn table(rows: &[RftBenchRow]) -> String {
    let opt = |x: Option<f64>, f: &dyn Fn(f64) -> String| x.map_or("n/a".to_string(), f);
    let mut out = String::from(
        "      dt   steps  wall s   cpu s  sim-s/wall-s  sim-s/cpu-s  µs/step  robot  rft  \
         ctrl  rest       η      Δη   v (m/s)      Δv  track rms\n",
    );
    for r in rows {
        out.push_str(&format!(
            "{:>8.0e} {:>7} {:>7.3} {:>7} {:>13.1} {:>12} {:>8.2} {:>5.0}% {:>3.0}% {:>4.0}% \
             {:>4.0}% {:>7} {:>7} {:>9} {:>7} {:>10}\n",
            r.dt_s,
            r.steps,
            r.wall_s,
            opt(r.cpu_s, &|c| format!("{c:.3}")),
            r.sim_s_per_wall_s,
            opt(r.sim_s_per_cpu_s, &|x| format!("{x:.1}")),
            r.us_per_step,
            100.0 * r.robot_frac,
            100.0 * r.medium_frac,
            100.0 * r.control_frac,
            100.0 * r.rest_frac,
            opt(r.eta, &|x| format!("{x:.4}")),
            opt(r.eta_change, &|x| format!("{:+.2}%", 100.0 * x)),
            opt(r.forward_speed_m_s, &|x| format!("{x:.5}")),
            opt(r.speed_change, &|x| format!("{:+.2}%", 100.0 * x)),
            opt(r.joint_tracking_rms_rad, &|x| format!("{x:.2e}")),
        ));
        if let Some(e) = &r.error {
            out.push_str(&format!("          FAILED at dt {:e}: {e}\n", r.dt_s));
        }
    }
    out
}

/// The ladder as CSV.
pub fn write_csv(path: &Path, rows: &[RftBenchRow]) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let err = |e: csv::Error| Error::run(format!("{}: {e}", path.display()));
    for r in rows {
        w.serialize(r).map_err(err)?;
    }
    let bytes = w.into_inner().map_err(|e| Error::run(e.to_string()))?;
    crate::fsio::write_atomic(path, &bytes)
}
