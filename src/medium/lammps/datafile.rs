//! The bed as a LAMMPS data file (atom style `sphere`, one atom type), for `read_data`: ids
//! 1…N in sandswim's id order (so a grain's id is the same in both engines), every number
//! with 17 significant digits (the same doubles back).

use super::engine::LammpsBed;
use crate::error::{Error, Result};
use std::fmt::Write as _;
use std::path::Path;

pub fn write(path: &Path, bed: &LammpsBed) -> Result<()> {
    let n = bed.states.len();
    let top = bed
        .states
        .iter()
        .map(|s| s.pos.z + s.radius)
        .fold(bed.size[2], f64::max);
    let mut s = String::with_capacity(n * 200 + 512);
    let _ = writeln!(s, "LAMMPS data file written by sandswim\n");
    let _ = writeln!(s, "{n} atoms\n1 atom types\n");
    let _ = writeln!(s, "0 {:.17e} xlo xhi", bed.size[0]);
    let _ = writeln!(s, "0 {:.17e} ylo yhi", bed.size[1]);
    let _ = writeln!(s, "0 {:.17e} zlo zhi\n", top);
    let _ = writeln!(s, "Atoms # sphere\n");
    for (i, p) in bed.states.iter().enumerate() {
        let _ = writeln!(
            s,
            "{} 1 {:.17e} {:.17e} {:.17e} {:.17e} {:.17e}",
            i + 1,
            2.0 * p.radius,
            p.density,
            p.pos.x,
            p.pos.y,
            p.pos.z
        );
    }
    let _ = writeln!(s, "\nVelocities\n");
    for (i, p) in bed.states.iter().enumerate() {
        let _ = writeln!(
            s,
            "{} {:.17e} {:.17e} {:.17e} {:.17e} {:.17e} {:.17e}",
            i + 1,
            p.vel.x,
            p.vel.y,
            p.vel.z,
            p.omega.x,
            p.omega.y,
            p.omega.z
        );
    }
    std::fs::write(path, s).map_err(|e| Error::io(path, e))
}
