//! A run's checkpoints: how often (`--checkpoint-every`, or the resumed run's interval), and
//! `DIR/checkpoint.bin` written from the simulation and the recorders (see `crate::checkpoint`).

use super::recorders::Recorders;
use crate::checkpoint::{self, Checkpoint};
use crate::error::{Error, Result};
use crate::scene::LoadedScene;
use crate::sim::Simulation;
use std::path::{Path, PathBuf};

/// Writes the checkpoints of one run.
pub struct Checkpoints<'a> {
    scene: &'a LoadedScene,
    path: PathBuf,
    robot_hash: String,
    bed_hash: Option<String>,
    /// Simulated seconds between checkpoints as asked (0: none).
    every_s: f64,
    /// Steps between checkpoints (0: none).
    pub every_steps: u64,
}

impl<'a> Checkpoints<'a> {
    /// Every `every_s` simulated seconds (rounded to whole steps of `scene`'s dt; 0: never),
    /// into `out_dir`; refused when the interval is not a number ≥ 0 or the simulation cannot
    /// be saved.
    pub fn new(
        scene: &'a LoadedScene,
        out_dir: &Path,
        every_s: f64,
        hashes: (String, Option<String>),
        sim: &Simulation,
    ) -> Result<Checkpoints<'a>> {
        if !(every_s >= 0.0 && every_s.is_finite()) {
            return Err(Error::input(format!(
                "--checkpoint-every {every_s}: give a positive number of simulated seconds"
            )));
        }
        let every_steps = if every_s > 0.0 {
            ((every_s / sim.dt()).round() as u64).max(1)
        } else {
            0
        };
        if every_steps > 0 {
            if let Err(e) = sim.save_state() {
                return Err(Error::input(format!("--checkpoint-every: {e}")));
            }
        }
        Ok(Checkpoints {
            scene,
            path: out_dir.join(checkpoint::FILE_NAME),
            robot_hash: hashes.0,
            bed_hash: hashes.1,
            every_s,
            every_steps,
        })
    }

    /// Whether the step just taken, `steps` of `total_steps`, ends with a checkpoint (not
    /// the last one: a finished run needs none).
    pub fn due(&self, steps: u64, total_steps: u64) -> bool {
        self.every_steps > 0 && steps.is_multiple_of(self.every_steps) && steps < total_steps
    }

    /// Writes the checkpoint of `sim` and `rec`, `wall_s` seconds of wall time into the run.
    pub fn write(&self, sim: &Simulation, rec: &Recorders, wall_s: f64) -> Result<()> {
        let saved = rec.save_state()?;
        let scene = self.scene;
        let ck = Checkpoint {
            sandswim_version: env!("CARGO_PKG_VERSION").into(),
            source: scene.source.clone(),
            base_dir: scene
                .base_dir
                .as_ref()
                .map(|p| p.to_string_lossy().into_owned()),
            text: scene.text.clone(),
            overrides: scene.overrides.clone(),
            robot_hash: self.robot_hash.clone(),
            bed_hash: self.bed_hash.clone(),
            steps: sim.steps(),
            every_s: self.every_s,
            wall_s,
            timeseries_len: rec.series.len(),
            metrics: saved.metrics,
            midline: saved.midline,
            frames: saved.frames,
            sim: sim.save_state()?,
        };
        ck.write(&self.path)
    }
}
