//! `timeseries.csv`: time, COM position and heading, and per joint target / actual angle /
//! velocity / servo torque / servo power (τ·θ̇). Each row is formatted whole and written with one `write_all` on an
//! unbuffered file, so the file is a valid CSV prefix at any instant.

use crate::error::{Error, Result};
use crate::sim::Simulation;
use std::fmt::Write as _;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The time-series writer.
pub struct TimeSeries {
    file: File,
    path: PathBuf,
    row: String,
}

impl TimeSeries {
    /// Creates the file and writes the header for `sim`'s joints.
    pub fn create(path: &Path, sim: &Simulation) -> Result<Self> {
        let file = File::create(path).map_err(|e| Error::io(path, e))?;
        let mut ts = TimeSeries {
            file,
            path: path.to_path_buf(),
            row: String::new(),
        };
        let mut header = String::from("time_s,com_x_m,com_y_m,com_z_m,heading_rad");
        for j in &sim.model.joints {
            let n = &j.name;
            let _ = write!(
                header,
                ",{n}_target_rad,{n}_angle_rad,{n}_velocity_rad_s,{n}_torque_n_m,{n}_power_w"
            );
        }
        if sim.medium().active_fraction().is_some() {
            header.push_str(",active_fraction");
        }
        header.push('\n');
        ts.write(&header)?;
        Ok(ts)
    }

    fn write(&mut self, s: &str) -> Result<()> {
        self.file
            .write_all(s.as_bytes())
            .map_err(|e| Error::io(&self.path, e))
    }

    /// Appends the current state of `sim` as one row.
    pub fn sample(&mut self, sim: &Simulation) -> Result<()> {
        let mut row = std::mem::take(&mut self.row);
        row.clear();
        let c = sim.com();
        let _ = write!(
            row,
            "{:.6},{:.9},{:.9},{:.9},{:.9}",
            sim.time(),
            c.x,
            c.y,
            c.z,
            sim.heading()
        );
        let j = sim.joints();
        for k in 0..j.positions.len() {
            let _ = write!(
                row,
                ",{:.9},{:.9},{:.9},{:.9},{:.9}",
                j.targets[k].position,
                j.positions[k],
                j.velocities[k],
                j.torques[k],
                j.torques[k] * j.velocities[k]
            );
        }
        if let Some(a) = sim.medium().active_fraction() {
            let _ = write!(row, ",{a:.6}");
        }
        row.push('\n');
        let r = self.write(&row);
        self.row = row;
        r
    }
}
