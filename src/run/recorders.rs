//! Everything a run records while it steps: the metrics (COM path, joints), the midline and
//! tracking recorders, the VTK frames and the time series, opened together for a fresh run or
//! restored from a checkpoint, fed once per step, saved into checkpoints.

use crate::checkpoint::Checkpoint;
use crate::error::{Error, Result};
use crate::metrics::{GaitInfo, Metrics};
use crate::output::frames::FrameWriter;
use crate::output::midline::MidlineRecorder;
use crate::output::timeseries::{SeriesColumns, TimeSeries};
use crate::output::tracking::TrackingRecorder;
use crate::scene::Scene;
use crate::sim::Simulation;
use std::path::Path;

/// The recorders' states a checkpoint keeps (the tracking recorder is not among them).
pub struct SavedRecorders {
    pub metrics: Vec<u8>,
    pub midline: Vec<u8>,
    /// `None` when the run writes no frames.
    pub frames: Option<Vec<u8>>,
}

/// The recorders of one run.
pub struct Recorders {
    pub metrics: Metrics,
    pub midline: MidlineRecorder,
    /// (not checkpointed: after a resume the tracking and power plots cover the resumed part)
    pub tracking: TrackingRecorder,
    pub frames: Option<FrameWriter>,
    pub series: TimeSeries,
    /// A time-series row every this many steps.
    sample_every: u64,
}

impl Recorders {
    /// The recorders of `scene` writing into `out_dir`. A fresh run (`resumed` = `None`)
    /// creates `timeseries.csv` and records the initial state; a resumed one restores `sim`
    /// and the recorders from the checkpoint and appends to its time series.
    pub fn open(
        sim: &mut Simulation,
        scene: &Scene,
        gait: Option<GaitInfo>,
        out_dir: &Path,
        resumed: Option<&Checkpoint>,
    ) -> Result<Recorders> {
        let dt = sim.dt();
        let mut metrics = Metrics::new(gait, scene.robot.heading_deg.to_radians());
        let mut midline = MidlineRecorder::new(sim.dt());
        let mut tracking = TrackingRecorder::new(sim);
        let mut frames = if scene.output.frames_hz > 0.0 {
            Some(FrameWriter::new(out_dir, scene.output.frames_hz, sim.dt())?)
        } else {
            None
        };
        let series_path = out_dir.join("timeseries.csv");
        let series = match resumed {
            None => {
                let series =
                    TimeSeries::create(&series_path, sim, SeriesColumns::of(&scene.output))?;
                metrics.record_com(sim.time(), sim.com());
                midline.maybe_record(sim);
                tracking.maybe_record(sim);
                if let Some(f) = frames.as_mut() {
                    f.maybe_write(sim)?;
                }
                series
            }
            Some(ck) => {
                let bad = |what: &str| {
                    Error::input(format!("checkpoint in {}: {what}", out_dir.display()))
                };
                sim.restore_state(&ck.sim)?;
                metrics
                    .restore_state(&mut crate::binio::Reader::new(&ck.metrics))
                    .ok_or_else(|| bad("metrics truncated"))?;
                midline
                    .restore_state(
                        &mut crate::binio::Reader::new(&ck.midline),
                        sim.links().len(),
                    )
                    .ok_or_else(|| bad("midline truncated"))?;
                match (frames.as_mut(), &ck.frames) {
                    (Some(f), Some(b)) => f
                        .restore_state(&mut crate::binio::Reader::new(b))
                        .ok_or_else(|| bad("frames truncated"))?,
                    (None, None) => {}
                    _ => return Err(bad("frames on in one of scene and checkpoint only")),
                }
                TimeSeries::resume(
                    &series_path,
                    ck.timeseries_len,
                    SeriesColumns::of(&scene.output),
                )?
            }
        };
        Ok(Recorders {
            metrics,
            midline,
            tracking,
            frames,
            series,
            sample_every: ((1.0 / (scene.output.sample_hz * dt)).round() as u64).max(1),
        })
    }

    /// Records the step `sim` just took; `true` on a step that wrote a time-series row.
    pub fn record(&mut self, sim: &Simulation) -> Result<bool> {
        self.metrics.record_step(sim);
        self.midline.maybe_record(sim);
        self.tracking.maybe_record(sim);
        if let Some(f) = self.frames.as_mut() {
            f.maybe_write(sim)?;
        }
        if sim.steps().is_multiple_of(self.sample_every) {
            self.series.sample(sim)?;
            return Ok(true);
        }
        Ok(false)
    }

    /// The checkpointed recorders' states, after the time series is on disk up to
    /// [`TimeSeries::len`].
    pub fn save_state(&self) -> Result<SavedRecorders> {
        self.series.sync()?;
        let mut m = Vec::new();
        self.metrics.save_state(&mut m);
        let mut ml = Vec::new();
        self.midline.save_state(&mut ml);
        let fr = self.frames.as_ref().map(|f| {
            let mut b = Vec::new();
            f.save_state(&mut b);
            b
        });
        Ok(SavedRecorders {
            metrics: m,
            midline: ml,
            frames: fr,
        })
    }

    /// The end-of-run plots (midline, tracking, power); a plotting error only warns.
    pub fn write_plots(&self, out_dir: &Path) {
        self.midline.write_plots(out_dir);
        self.tracking.write_plots(out_dir);
    }
}
