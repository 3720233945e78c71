//! What a run writes: `summary.json` (atomically replaced, valid at every instant),
//! `timeseries.csv` (whole rows, one write each, so a crash leaves a valid prefix), the
//! midline top view (`midline.svg`/`.png`), the joint tracking and power plots
//! (`tracking.svg`/`.png`, `power.svg`/`.png`), drawn at the end into temporary files renamed
//! when complete (a plotting error only warns), and frames (each file atomic). Every other file
//! sandswim writes (bed files, sweep tables) goes through [`write_atomic`] too.

pub mod charts;
pub mod frames;
pub mod midline;
pub mod plots;
pub mod summary;
pub mod timeseries;
pub mod tracking;
pub mod vtk_robot;

use crate::error::{Error, Result};
use std::io::Write;
use std::path::Path;

/// FNV-1a (64 bit) of `bytes` as 16 hex digits: identifies an input file in the summary (not
/// a cryptographic hash; the scene hash is the same function).
pub fn hash_hex(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h = (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// Writes `bytes` to `path` atomically: a temporary file in the same directory, flushed and
/// synced, then renamed over the target.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension(format!(
        "{}.tmp",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    let mut f = std::fs::File::create(&tmp).map_err(|e| Error::io(&tmp, e))?;
    f.write_all(bytes).map_err(|e| Error::io(&tmp, e))?;
    f.sync_all().map_err(|e| Error::io(&tmp, e))?;
    drop(f);
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}
