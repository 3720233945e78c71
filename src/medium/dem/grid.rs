//! Neighbour search: a uniform grid (cell ≥ largest diameter + skin) used at rebuilds to sort
//! particles by cell (memory locality) and to build half Verlet lists with a skin.
//!
//! Lists are *half* lists (each pair once, in the list of its lower slot `i`, with `j > i`):
//! the force loop evaluates every pair once into a pair buffer (Newton's third law) and then
//! gathers per particle in a fixed order, its own pairs (+) then the pairs where it is the
//! second partner (−, the reverse list [`NeighbourList::rstart`]/[`NeighbourList::rpairs`],
//! ascending pair index). No atomics, and results are bitwise independent of the thread count.
//! An entry packs the neighbour slot in the low 28 bits and the periodic image shift (0..9, see
//! [`Container::shifts`]) in the high 4 bits.

use super::container::Container;
use crate::error::{Error, Result};
use crate::math::Vector;
use rayon::prelude::*;

pub const SLOT_BITS: u32 = 28;
pub const SLOT_MASK: u32 = (1 << SLOT_BITS) - 1;
/// Shift code of "no periodic shift".
pub const NO_SHIFT: u32 = 4;

/// Uniform grid over the particles' bounding region.
#[derive(Clone, Debug)]
pub struct Grid {
    pub n: [usize; 3],
    pub cell: [f64; 3],
    pub z0: f64,
}

impl Grid {
    /// Grid for cells of at least `min_cell`; periodic axes get a whole number of cells.
    pub fn new(c: &Container, min_cell: f64, pos: &[Vector]) -> Result<Grid> {
        let mut n = [1usize; 3];
        let mut cell = [min_cell; 3];
        for a in 0..2 {
            n[a] = ((c.size[a] / min_cell).floor() as usize).max(1);
            if c.periodic[a] && n[a] < 3 {
                return Err(Error::input(format!(
                    "periodic box length {} m along {} is below 3 neighbour cells ({} m each); \
                     make the box at least {} m or use walls",
                    c.size[a],
                    ["x", "y"][a],
                    min_cell,
                    3.0 * min_cell
                )));
            }
            cell[a] = c.size[a] / n[a] as f64;
        }
        let (mut zlo, mut zhi) = (0.0f64, min_cell);
        for p in pos {
            zlo = zlo.min(p.z);
            zhi = zhi.max(p.z);
        }
        // Cap the layer count at O(N) cells so one particle flung far up cannot allocate a
        // huge grid. Particles above the last layer are clamped into it (see `coord`), which
        // stays correct: anything close to a clamped particle is clamped into the same layer.
        let cap = 4 * pos.len() / (n[0] * n[1]).max(1) + 4;
        let nz = (((zhi - zlo) / min_cell).floor() as usize + 1).min(cap);
        n[2] = nz;
        cell[2] = min_cell;
        Ok(Grid { n, cell, z0: zlo })
    }

    #[inline]
    fn coord(&self, p: Vector) -> [usize; 3] {
        let f = [
            p.x / self.cell[0],
            p.y / self.cell[1],
            (p.z - self.z0) / self.cell[2],
        ];
        let mut out = [0usize; 3];
        for a in 0..3 {
            // clamp: walled axes let a sphere overlap the wall slightly, outside [0, l]
            out[a] = (f[a].max(0.0) as usize).min(self.n[a] - 1);
        }
        out
    }

    #[inline]
    pub fn cell_of(&self, p: Vector) -> usize {
        let c = self.coord(p);
        c[0] + self.n[0] * (c[1] + self.n[1] * c[2])
    }

    pub fn cell_count(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }
}

/// Slot permutation that sorts particles by cell (counting sort, stable in slot order).
pub fn cell_order(grid: &Grid, pos: &[Vector]) -> Vec<u32> {
    let cells: Vec<u32> = pos.iter().map(|&p| grid.cell_of(p) as u32).collect();
    let mut count = vec![0u32; grid.cell_count() + 1];
    for &c in &cells {
        count[c as usize + 1] += 1;
    }
    for k in 1..count.len() {
        count[k] += count[k - 1];
    }
    let mut perm = vec![0u32; pos.len()];
    for (slot, &c) in cells.iter().enumerate() {
        perm[count[c as usize] as usize] = slot as u32;
        count[c as usize] += 1;
    }
    perm
}

/// Half Verlet lists in CSR form, with the first partner of every pair and the reverse lists.
#[derive(Clone, Debug, Default)]
pub struct NeighbourList {
    /// Pairs of slot `i` are `entries[start[i]..start[i + 1]]` (all with `j > i`).
    pub start: Vec<u32>,
    pub entries: Vec<u32>,
    /// `pair_i[k]`: the first partner `i` of pair `k`.
    pub pair_i: Vec<u32>,
    /// Pairs in which slot `j` is the second partner: `rpairs[rstart[j]..rstart[j + 1]]`,
    /// ascending pair index.
    pub rstart: Vec<u32>,
    pub rpairs: Vec<u32>,
}

impl NeighbourList {
    /// Builds lists of all pairs closer than `r_i + r_j + skin` (surface gap < skin), each
    /// pair once (in the list of its lower slot).
    /// Particles must already be sorted by `grid` cells (see [`cell_order`]).
    pub fn build(
        grid: &Grid,
        c: &Container,
        pos: &[Vector],
        radius: &[f64],
        skin: f64,
        pool: Option<&rayon::ThreadPool>,
    ) -> NeighbourList {
        let n = pos.len();
        let cells: Vec<u32> = pos.iter().map(|&p| grid.cell_of(p) as u32).collect();
        let mut cell_start = vec![0u32; grid.cell_count() + 1];
        for &cc in &cells {
            cell_start[cc as usize + 1] += 1;
        }
        for k in 1..cell_start.len() {
            cell_start[k] += cell_start[k - 1];
        }
        let shifts = c.shifts();
        let [nx, ny, nz] = grid.n;
        const CHUNK: usize = 2048;
        let chunk = |ch: usize| {
            let lo = ch * CHUNK;
            let hi = (lo + CHUNK).min(n);
            let mut counts = Vec::with_capacity(hi - lo);
            let mut list = Vec::with_capacity((hi - lo) * 16);
            for i in lo..hi {
                let before = list.len();
                let xi = pos[i];
                let ri = radius[i] + skin;
                let ci = cells[i] as usize;
                let (cx, cy, cz) = (ci % nx, (ci / nx) % ny, ci / (nx * ny));
                for dz in -1i64..=1 {
                    let z = cz as i64 + dz;
                    if z < 0 || z >= nz as i64 {
                        continue;
                    }
                    for dy in -1i64..=1 {
                        let (y, sy) = match wrap_axis(cy as i64 + dy, ny, c.periodic[1]) {
                            Some(v) => v,
                            None => continue,
                        };
                        for dx in -1i64..=1 {
                            let (x, sx) = match wrap_axis(cx as i64 + dx, nx, c.periodic[0]) {
                                Some(v) => v,
                                None => continue,
                            };
                            let s = (sx + 3 * sy) as usize;
                            let cell = x + nx * (y + ny * z as usize);
                            let xs = xi - shifts[s];
                            let (a, b) = (cell_start[cell], cell_start[cell + 1]);
                            for j in a..b {
                                let ju = j as usize;
                                if ju <= i {
                                    continue;
                                }
                                let cut = ri + radius[ju];
                                if (xs - pos[ju]).length_squared() < cut * cut {
                                    list.push(j | ((s as u32) << SLOT_BITS));
                                }
                            }
                        }
                    }
                }
                counts.push((list.len() - before) as u32);
            }
            (counts, list)
        };
        let chunks: Vec<(Vec<u32>, Vec<u32>)> = match pool {
            Some(pool) => {
                pool.install(|| (0..n.div_ceil(CHUNK)).into_par_iter().map(chunk).collect())
            }
            None => (0..n.div_ceil(CHUNK)).map(chunk).collect(),
        };
        let total: usize = chunks.iter().map(|c| c.1.len()).sum();
        let mut start = Vec::with_capacity(n + 1);
        let mut entries = Vec::with_capacity(total);
        start.push(0u32);
        for (counts, list) in chunks {
            let mut acc = *start.last().unwrap_or(&0);
            for k in counts {
                acc += k;
                start.push(acc);
            }
            entries.extend_from_slice(&list);
        }
        let mut pair_i = Vec::with_capacity(total);
        for i in 0..n {
            pair_i.extend(std::iter::repeat_n(
                i as u32,
                (start[i + 1] - start[i]) as usize,
            ));
        }
        // reverse lists: counting sort of the pairs by second partner (stable: ascending k)
        let mut rstart = vec![0u32; n + 1];
        for &e in &entries {
            rstart[(e & SLOT_MASK) as usize + 1] += 1;
        }
        for k in 1..rstart.len() {
            rstart[k] += rstart[k - 1];
        }
        let mut fill = rstart.clone();
        let mut rpairs = vec![0u32; total];
        for (k, &e) in entries.iter().enumerate() {
            let j = (e & SLOT_MASK) as usize;
            rpairs[fill[j] as usize] = k as u32;
            fill[j] += 1;
        }
        NeighbourList {
            start,
            entries,
            pair_i,
            rstart,
            rpairs,
        }
    }

    /// Number of pairs (each counted once).
    pub fn pairs(&self) -> usize {
        self.entries.len()
    }

    pub fn bytes(&self) -> usize {
        4 * (self.start.len()
            + self.entries.len()
            + self.pair_i.len()
            + self.rstart.len()
            + self.rpairs.len())
    }
}

/// Neighbour cell index along one axis and its shift code (0: −L, 1: none, 2: +L): the image
/// of particle j seen by i sits at `x_j + shift`, so the distance vector is `x_i − shift − x_j`.
/// Stepping below cell 0 reaches cell n−1, whose image is one box length down (−L).
#[inline]
fn wrap_axis(k: i64, n: usize, periodic: bool) -> Option<(usize, i64)> {
    if k < 0 {
        periodic.then_some((n - 1, 0))
    } else if k >= n as i64 {
        periodic.then_some((0, 2))
    } else {
        Some((k as usize, 1))
    }
}
