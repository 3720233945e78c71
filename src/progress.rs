//! A progress bar in simulated time (with wall time and ETA) on a terminal; nothing otherwise.

use indicatif::{ProgressBar, ProgressStyle};

/// Progress of one run, in simulated seconds.
pub struct Bar {
    bar: Option<ProgressBar>,
}

/// Resolution of the bar: ms of simulated time.
const TICKS_PER_S: f64 = 1000.0;

impl Bar {
    /// A visible bar when `show`, else a no-op.
    pub fn new(show: bool, total_sim_s: f64) -> Self {
        let bar = show.then(|| {
            let b = ProgressBar::new((total_sim_s * TICKS_PER_S).round() as u64);
            b.set_style(
                ProgressStyle::with_template(
                    "{msg} [{bar:30}] sim {pos}/{len} ms  wall {elapsed_precise}  eta {eta_precise}",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            b
        });
        Bar { bar }
    }

    /// Sets a message shown left of the bar.
    pub fn message(&self, m: &str) {
        if let Some(b) = &self.bar {
            b.set_message(m.to_string());
        }
    }

    /// Simulated time reached.
    pub fn set(&self, sim_s: f64) {
        if let Some(b) = &self.bar {
            b.set_position((sim_s * TICKS_PER_S) as u64);
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
