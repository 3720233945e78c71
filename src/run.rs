//! Running a scene headless: the step loop with its recorders (`recorders`), progress, Ctrl-C,
//! the summary (`report`) and checkpoints (`checkpoints`); `tally`, the same summary for a run
//! a library caller steps itself. Whatever happens (success, instability, Ctrl-C),
//! `summary.json` and `timeseries.csv` in the output directory are valid files; `completed`
//! says whether the run reached its end.

pub mod checkpoints;
pub mod recorders;
pub mod report;
pub mod tally;

use crate::checkpoint::{self, Checkpoint};
use crate::error::{Error, Result};
use crate::output::summary::Summary;
use crate::scene::LoadedScene;
use crate::setup;
use checkpoints::Checkpoints;
use recorders::Recorders;
use report::Report;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;
pub use tally::Tally;

/// How to run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Show a progress bar on stderr (the CLI sets it when stderr is a terminal).
    pub progress: bool,
    /// Set by a Ctrl-C handler: the run stops at the next step and says so.
    pub interrupt: Option<Arc<AtomicBool>>,
    /// Write `DIR/checkpoint.bin` every this many simulated seconds (rounded to whole steps;
    /// see `crate::checkpoint`). A resume without it keeps the checkpointed run's interval.
    pub checkpoint_every_s: Option<f64>,
}

/// Steps in a whole run of `scene` stepping with `dt_s` (the set-up's, `Setup::time_step`):
/// its duration over dt, rounded.
pub fn total_steps(scene: &crate::scene::Scene, dt_s: f64) -> u64 {
    (scene.time.duration_s / dt_s).round() as u64
}

/// Seconds of wall time between refreshes of summary.json during a run.
const SUMMARY_REFRESH_S: f64 = 10.0;

/// Runs `scene`, writing outputs into `out_dir`. Returns the summary; a failed run returns its
/// error after writing the summary with `completed: false` and the error text.
pub fn run_scene(scene: &LoadedScene, out_dir: &Path, opts: &RunOptions) -> Result<Summary> {
    run_from(scene, out_dir, opts, None)
}

/// Continues the run whose checkpoint is `out_dir/checkpoint.bin`, with the scene and overrides
/// recorded in it, appending to its outputs; the result is the uninterrupted run's, bit for bit.
pub fn resume(out_dir: &Path, opts: &RunOptions) -> Result<Summary> {
    let path = out_dir.join(checkpoint::FILE_NAME);
    let ck = Checkpoint::read(&path)?;
    let scene = ck.scene()?;
    run_from(&scene, out_dir, opts, Some(ck))
}

fn run_from(
    scene: &LoadedScene,
    out_dir: &Path,
    opts: &RunOptions,
    resumed: Option<Checkpoint>,
) -> Result<Summary> {
    std::fs::create_dir_all(out_dir).map_err(|e| Error::io(out_dir, e))?;
    let mut setup = setup::build_with(
        scene,
        &setup::BuildOptions {
            controller_log: Some(out_dir.join("controller.log")),
        },
    )?;
    let mut report = Report::new(scene, &mut setup, Some(out_dir.join("summary.json")));
    report.write()?;
    let hashes = (setup.robot_hash, setup.bed_hash);
    if let Some(ck) = &resumed {
        if ck.robot_hash != hashes.0 || ck.bed_hash != hashes.1 {
            return Err(Error::input(format!(
                "resume {}: the robot or bed file changed since the checkpoint (robot hash {} \
                 then, {} now; bed hash {:?} then, {:?} now)",
                out_dir.display(),
                ck.robot_hash,
                hashes.0,
                ck.bed_hash,
                hashes.1
            )));
        }
    }
    let mut sim = setup.sim;
    let s = &scene.scene;
    let total_steps = total_steps(s, sim.dt());
    let every_s = opts
        .checkpoint_every_s
        .or(resumed.as_ref().map(|c| c.every_s))
        .unwrap_or(0.0);
    let checkpoints = Checkpoints::new(scene, out_dir, every_s, hashes, &sim)?;
    let bar = crate::progress::Bar::new(opts.progress, s.time.duration_s);

    let start = Instant::now();
    let mut last_refresh = 0.0;
    let mut rec = Recorders::open(&mut sim, s, setup.gait, out_dir, resumed.as_ref())?;
    let wall_before = resumed.as_ref().map_or(0.0, |ck| ck.wall_s);
    let wall = || wall_before + start.elapsed().as_secs_f64();
    let mut result: Result<()> = Ok(());
    while sim.steps() < total_steps {
        let interrupted = opts
            .interrupt
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed));
        // under MPI every rank stops at the same step (a free check alone)
        if crate::parallel::any(interrupted) {
            if let Err(e) = checkpoints.write(&sim, &rec, wall()) {
                eprintln!("sandswim: interrupted; no checkpoint written: {e}");
            }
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
        if rec.record(&sim)? {
            bar.set(sim.time());
            let elapsed = start.elapsed().as_secs_f64();
            if elapsed - last_refresh > SUMMARY_REFRESH_S {
                last_refresh = elapsed;
                report.fill(&sim, &rec.metrics, wall_before + elapsed);
                report.write()?;
            }
        }
        if checkpoints.due(sim.steps(), total_steps) {
            checkpoints.write(&sim, &rec, wall())?;
        }
    }
    bar.finish();
    report.fill(&sim, &rec.metrics, wall());
    report.summary.completed = result.is_ok();
    report.summary.error = result.as_ref().err().map(|e| e.to_string());
    report.write()?;
    rec.write_plots(out_dir);
    result.map(|_| report.summary)
}
