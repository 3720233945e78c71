//! Checkpoints: the complete state of a run in one versioned binary file, `DIR/checkpoint.bin`,
//! from which `sandswim resume DIR` continues **bit for bit** as if never stopped.
//!
//! What is in it: the scene (its text, source, base directory and `--set` overrides, so a
//! resume does not depend on the scene file being unchanged; the robot and bed files it names
//! must still hash as they did, else resume refuses), the checkpoint interval, the wall time
//! so far, the recorders' positions (the length of `timeseries.csv` at the checkpoint, the
//! metrics accumulators, the midline samples, the frames written) and the simulation
//! (`Simulation::save_state`): step counter, held controller targets, servo set points, stage
//! timers, rapier's own snapshot of the multibody (bincode of its serde state: joint
//! coordinates, velocities, bodies, islands) and the medium's state — for DEM the particles in
//! their current slot order with forces, the positions at the last neighbour rebuild (the
//! lists are rebuilt from them without re-sorting, so they are the uninterrupted run's), the
//! active region's bookkeeping and the counters (`DemWorld::save_state`). Vacuum, floor and
//! RFT have no state of their own; the built-in controllers are functions of time and joint
//! state. An external controller process cannot be checkpointed (refused with a message).
//! There is no random number generator in a run (beds are built from their seed beforehand).
//!
//! Layout (little endian): magic `SANDCKPT`, version (u32), then length-prefixed sections
//! read through [`binio::Reader`] (every count checked against the bytes left before any
//! allocation), then the FNV-1a checksum of everything before it ([`binio::seal`]). Written
//! with [`crate::fsio::write_atomic`] (temporary file, fsync, rename), so the previous
//! checkpoint stays whole until the new one is complete.

use crate::binio::{self, Reader, Writer};
use crate::error::{Error, Result};
use crate::scene::LoadedScene;
use std::path::{Path, PathBuf};

/// First bytes of a checkpoint file.
pub const MAGIC: &[u8; 8] = b"SANDCKPT";
/// The format version this build writes and reads (2: the DEM medium's impact peaks,
/// `grains::impact_watch`, follow its world's state).
pub const VERSION: u32 = 2;
/// The file name in the output directory.
pub const FILE_NAME: &str = "checkpoint.bin";

/// A checkpoint, parsed (the simulation's state kept as bytes for `Simulation::restore_state`).
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    pub sandswim_version: String,
    /// The scene as loaded: `LoadedScene::source`, `base_dir`, `text`, `overrides`.
    pub source: String,
    pub base_dir: Option<String>,
    pub text: String,
    pub overrides: Vec<String>,
    pub robot_hash: String,
    pub bed_hash: Option<String>,
    /// Simulation steps done.
    pub steps: u64,
    /// The interval the run checkpoints at (simulated s); 0 = only on Ctrl-C.
    pub every_s: f64,
    /// Wall time of the run so far (s).
    pub wall_s: f64,
    /// Length of `timeseries.csv` at the checkpoint (bytes).
    pub timeseries_len: u64,
    pub metrics: Vec<u8>,
    pub midline: Vec<u8>,
    pub frames: Option<Vec<u8>>,
    pub sim: Vec<u8>,
}

fn put_str(w: &mut Vec<u8>, s: &str) {
    w.put_bytes(s.as_bytes());
}

fn put_opt(w: &mut Vec<u8>, b: Option<&[u8]>) {
    w.put_u8(b.is_some() as u8);
    w.put_bytes(b.unwrap_or(&[]));
}

impl Checkpoint {
    /// The scene the checkpointed run ran.
    pub fn scene(&self) -> Result<LoadedScene> {
        LoadedScene::from_str(
            &self.text,
            &self.source,
            self.base_dir.as_ref().map(PathBuf::from),
            &self.overrides,
        )
    }

    /// The file's bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut w = Vec::with_capacity(self.sim.len() + self.text.len() + 4096);
        w.extend_from_slice(MAGIC);
        w.put_u32(VERSION);
        put_str(&mut w, &self.sandswim_version);
        put_str(&mut w, &self.source);
        put_opt(&mut w, self.base_dir.as_deref().map(str::as_bytes));
        put_str(&mut w, &self.text);
        w.put_u64(self.overrides.len() as u64);
        for o in &self.overrides {
            put_str(&mut w, o);
        }
        put_str(&mut w, &self.robot_hash);
        put_opt(&mut w, self.bed_hash.as_deref().map(str::as_bytes));
        w.put_u64(self.steps);
        w.put_f64(self.every_s);
        w.put_f64(self.wall_s);
        w.put_u64(self.timeseries_len);
        w.put_bytes(&self.metrics);
        w.put_bytes(&self.midline);
        put_opt(&mut w, self.frames.as_deref());
        w.put_bytes(&self.sim);
        binio::seal(&mut w);
        w
    }

    /// Parses a checkpoint file's bytes; `name` names it in errors. Any malformed input is an
    /// `Error::Input` (never a panic; allocations bounded by the input's length).
    pub fn from_bytes(b: &[u8], name: &str) -> Result<Checkpoint> {
        let bad = |what: &str| Error::input(format!("checkpoint {name}: {what}"));
        if b.len() < 12 || &b[..8] != MAGIC {
            return Err(bad("not a sandswim checkpoint (no SANDCKPT header)"));
        }
        let version = u32::from_le_bytes([b[8], b[9], b[10], b[11]]);
        if version != VERSION {
            return Err(bad(&format!(
                "format version {version} (0x{version:08x}); this sandswim reads version \
                 {VERSION}: resume it with the sandswim that wrote it"
            )));
        }
        let body = binio::checked_body(b)
            .ok_or_else(|| bad("checksum mismatch (truncated or corrupted file)"))?;
        let mut r = Reader::new(&body[12..]);
        let t = || bad("truncated");
        let string = |r: &mut Reader<'_>| -> Result<String> {
            let s = r.bytes().ok_or_else(t)?;
            String::from_utf8(s.to_vec()).map_err(|_| bad("a text field is not UTF-8"))
        };
        let opt = |r: &mut Reader<'_>| -> Result<Option<Vec<u8>>> {
            let has = r.u8().ok_or_else(t)?;
            let v = r.bytes().ok_or_else(t)?.to_vec();
            match has {
                0 => Ok(None),
                1 => Ok(Some(v)),
                _ => Err(bad("an option flag is not 0 or 1")),
            }
        };
        let utf8 = |v: Option<Vec<u8>>| -> Result<Option<String>> {
            v.map(|v| String::from_utf8(v).map_err(|_| bad("a text field is not UTF-8")))
                .transpose()
        };
        let sandswim_version = string(&mut r)?;
        let source = string(&mut r)?;
        let base_dir = utf8(opt(&mut r)?)?;
        let text = string(&mut r)?;
        let n = r.count(8).ok_or_else(t)?;
        let mut overrides = Vec::with_capacity(n);
        for _ in 0..n {
            overrides.push(string(&mut r)?);
        }
        let robot_hash = string(&mut r)?;
        let bed_hash = utf8(opt(&mut r)?)?;
        let steps = r.u64().ok_or_else(t)?;
        let every_s = r.f64().ok_or_else(t)?;
        let wall_s = r.f64().ok_or_else(t)?;
        let timeseries_len = r.u64().ok_or_else(t)?;
        let metrics = r.bytes().ok_or_else(t)?.to_vec();
        let midline = r.bytes().ok_or_else(t)?.to_vec();
        let frames = opt(&mut r)?;
        let sim = r.bytes().ok_or_else(t)?.to_vec();
        if r.left() != 0 {
            return Err(bad("trailing bytes"));
        }
        if !(every_s >= 0.0 && every_s.is_finite() && wall_s >= 0.0 && wall_s.is_finite()) {
            return Err(bad("checkpoint interval or wall time out of range"));
        }
        if sim.len() < 8 || u64::from_le_bytes(sim[..8].try_into().unwrap_or([0; 8])) != steps {
            return Err(bad(
                "the simulation's step counter disagrees with the header",
            ));
        }
        Ok(Checkpoint {
            sandswim_version,
            source,
            base_dir,
            text,
            overrides,
            robot_hash,
            bed_hash,
            steps,
            every_s,
            wall_s,
            timeseries_len,
            metrics,
            midline,
            frames,
            sim,
        })
    }

    /// Reads `path`.
    pub fn read(path: &Path) -> Result<Checkpoint> {
        let b = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        Self::from_bytes(&b, &path.display().to_string())
    }

    /// Writes `path` atomically (temporary file, fsync, rename).
    pub fn write(&self, path: &Path) -> Result<()> {
        crate::fsio::write_atomic(path, &self.to_bytes())
    }
}
