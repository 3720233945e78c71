//! The robot's midline over time, for a top view: at [`MidlineRecorder::RATE_HZ`] the xy
//! positions of every link's centre of mass (in the order of `sim.model.links`) and of the
//! robot's COM. At the end of a run it is drawn as `midline.svg` and `midline.png`
//! (see `output::plots`); a plotting failure only warns.

use crate::sim::Simulation;
use std::path::Path;

/// Recorded midlines of one run.
#[derive(Clone, Debug, Default)]
pub struct MidlineRecorder {
    /// Physics steps between samples.
    every: u64,
    /// Sample times (s).
    pub times: Vec<f64>,
    /// Per sample, the xy of each link's COM, in link order.
    pub links: Vec<Vec<[f64; 2]>>,
    /// Per sample, the xy of the robot's COM.
    pub com: Vec<[f64; 2]>,
}

impl MidlineRecorder {
    /// Sampling rate (Hz).
    pub const RATE_HZ: f64 = 10.0;

    /// A recorder for a simulation stepping at `dt` seconds.
    pub fn new(dt: f64) -> Self {
        MidlineRecorder {
            every: ((1.0 / (Self::RATE_HZ * dt)).round() as u64).max(1),
            ..Default::default()
        }
    }

    /// Records the current state if it is a sampling step (step 0 included).
    pub fn maybe_record(&mut self, sim: &Simulation) {
        if sim.steps().is_multiple_of(self.every) {
            self.times.push(sim.time());
            self.links
                .push(sim.links().iter().map(|l| [l.com.x, l.com.y]).collect());
            let c = sim.com();
            self.com.push([c.x, c.y]);
        }
    }

    /// The samples so far, for a checkpoint.
    pub fn save_state(&self, w: &mut Vec<u8>) {
        use crate::binio::Writer;
        let per = self.links.first().map_or(0, |l| l.len());
        w.put_u64(per as u64);
        w.put_u64(self.times.len() as u64);
        for (k, t) in self.times.iter().enumerate() {
            w.put_f64(*t);
            for xy in self.links[k].iter().chain([&self.com[k]]) {
                w.put_f64(xy[0]);
                w.put_f64(xy[1]);
            }
        }
    }

    /// Restores [`save_state`](Self::save_state)'s samples (`links` links each); `None` if
    /// truncated or for another number of links.
    pub fn restore_state(&mut self, r: &mut crate::binio::Reader<'_>, links: usize) -> Option<()> {
        let per = r.u64()?;
        let n = r.count(8 + 16 * (links + 1))?;
        if n > 0 && per != links as u64 {
            return None;
        }
        let (mut times, mut all, mut com) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..n {
            times.push(r.f64()?);
            let mut l = Vec::with_capacity(links);
            for _ in 0..links {
                l.push([r.f64()?, r.f64()?]);
            }
            all.push(l);
            com.push([r.f64()?, r.f64()?]);
        }
        (self.times, self.links, self.com) = (times, all, com);
        Some(())
    }

    /// Writes `midline.svg` and `midline.png` into `out_dir`; on failure prints a warning.
    pub fn write_plots(&self, out_dir: &Path) {
        crate::output::plots::midline(self, out_dir);
    }
}
