//! Neighbour search: a uniform grid (cell ≥ largest diameter + skin) used at rebuilds to sort
//! particles by cell (memory locality) and to build half Verlet lists with a skin.
//!
//! Cells are numbered with z fastest and the horizontal axis with more cells slowest, so the
//! slot order sweeps the bed in *layers* along that long axis. Lists are *half* lists (each
//! pair once, in the list of its lower slot `i`, with `j > i`). Consecutive layers are grouped
//! into **strips** ([`NeighbourList::strips`]) of a size that depends only on the particles,
//! never on the thread count. A listed pair is *near* when `j` lies in the strip of `i` or the
//! next one — every pair except those that wrap around a periodic long axis, which go to a
//! short *far* list. The force loop (forces.rs) can then add each pair's reaction straight
//! into particle `j` (Newton's third law) without atomics: even strips run in parallel, then
//! odd strips, then the far pairs serially — a fixed order, so results are bitwise
//! independent of the thread count.
//! An entry packs the neighbour slot in the low 28 bits and the periodic image shift (0..9, see
//! [`Container::shifts`]) in the high 4 bits.

use super::container::Container;
use crate::error::{Error, Result};
use crate::math::Vector;
use rayon::prelude::*;

pub const SLOT_BITS: u32 = 28;
/// Flag bit of a one-sided entry (the neighbour is frozen and takes no reaction); slots use
/// the 27 bits below it.
pub const ONE_SIDED: u32 = 1 << 27;
pub const SLOT_MASK: u32 = ONE_SIDED - 1;
/// Shift code of "no periodic shift".
pub const NO_SHIFT: u32 = 4;

/// Uniform grid over the particles' bounding region.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    pub n: [usize; 3],
    pub cell: [f64; 3],
    pub z0: f64,
    /// The horizontal axis (0 = x, 1 = y) that varies slowest in the cell numbering: the one
    /// with more cells, so that there are many layers to form strips from.
    pub slow: usize,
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
        let slow = if n[1] > n[0] { 1 } else { 0 };
        Ok(Grid {
            n,
            cell,
            z0: zlo,
            slow,
        })
    }

    /// The horizontal axis that varies fastest after z.
    #[inline]
    fn fast(&self) -> usize {
        1 - self.slow
    }

    /// Cell index of integer cell coordinates `[x, y, z]`.
    #[inline]
    pub fn index(&self, c: [usize; 3]) -> usize {
        let f = self.fast();
        c[2] + self.n[2] * (c[f] + self.n[f] * c[self.slow])
    }

    /// Integer cell coordinates `[x, y, z]` of a cell index.
    #[inline]
    pub fn coords(&self, cell: usize) -> [usize; 3] {
        let f = self.fast();
        let mut c = [0usize; 3];
        c[2] = cell % self.n[2];
        let r = cell / self.n[2];
        c[f] = r % self.n[f];
        c[self.slow] = r / self.n[f];
        c
    }

    /// Cells per layer of the slow axis (layer `k` holds cells `k·stride .. (k+1)·stride`).
    #[inline]
    pub fn layer_stride(&self) -> usize {
        self.n[2] * self.n[self.fast()]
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
        self.index(self.coord(p))
    }

    pub fn cell_count(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }
}

/// Sort key of a particle: its cell, with the frozen particles (active region) after all
/// active ones (`key = cell + cell_count` for frozen).
#[inline]
pub fn sort_key(grid: &Grid, p: Vector, frozen: bool) -> u32 {
    (grid.cell_of(p) + if frozen { grid.cell_count() } else { 0 }) as u32
}

/// The [`sort_key`] of every particle.
pub fn sort_keys(grid: &Grid, pos: &[Vector], frozen: &[bool]) -> Vec<u32> {
    pos.iter()
        .zip(frozen)
        .map(|(&p, &f)| sort_key(grid, p, f))
        .collect()
}

/// Slot permutation that sorts particles by their `keys` (counting sort, stable in slot
/// order): active particles by cell, then frozen particles by cell.
pub fn key_order(grid: &Grid, keys: &[u32]) -> Vec<u32> {
    let mut count = key_starts(grid, keys);
    let mut perm = vec![0u32; keys.len()];
    for (slot, &c) in keys.iter().enumerate() {
        perm[count[c as usize] as usize] = slot as u32;
        count[c as usize] += 1;
    }
    perm
}

/// First slot of every sort key (2 × cells + 1 entries) of particles sorted by key.
pub fn key_starts(grid: &Grid, keys: &[u32]) -> Vec<u32> {
    let mut start = vec![0u32; 2 * grid.cell_count() + 1];
    for &c in keys {
        start[c as usize + 1] += 1;
    }
    for k in 1..start.len() {
        start[k] += start[k - 1];
    }
    start
}

/// Smallest number of particles in a strip (strips are whole layers of the slow axis; see
/// the module docs). Small enough for many strips per thread at 1e4 particles, large enough
/// that one strip's scheduling cost (~µs) is negligible against its work (~50 µs).
const MIN_STRIP: u32 = 512;

/// Half Verlet lists in CSR form, split into near pairs (by first partner) and far pairs, for
/// the active particles (slots `0..active`); frozen particles have no lists of their own.
#[derive(Clone, Debug, Default)]
pub struct NeighbourList {
    /// Number of active particles (they occupy the first slots).
    pub active: usize,
    /// Pairs of active slot `i` are `entries[start[i]..start[i + 1]]`: first the near pairs
    /// (active `j > i` in the strip of `i` or the next: the reaction goes to `j`), then the
    /// *one-sided* pairs with frozen particles, flagged [`ONE_SIDED`] (no reaction: frozen
    /// particles do not move).
    pub start: Vec<u32>,
    pub entries: Vec<u32>,
    /// `pair_i[k]`: the first partner of `entries[k]`, which the force pass reads; filled in
    /// the close list (close_list.rs), empty in the Verlet list itself.
    pub pair_i: Vec<u32>,
    /// Strip `s` holds slots `strips[s]..strips[s + 1]`.
    pub strips: Vec<u32>,
    /// Far pairs (wrapping around the periodic slow axis): first partner and entry, in slot
    /// order of the first partner.
    pub far_i: Vec<u32>,
    pub far_e: Vec<u32>,
}

impl NeighbourList {
    /// Builds lists of all pairs closer than `r_i + r_j + skin` (surface gap < skin) with at
    /// least one active partner, each pair once (in the list of its lower slot, which is the
    /// active one). Particles must already be sorted by their sort `keys` ([`key_order`]);
    /// `cell_start` is [`key_starts`] of those keys.
    ///
    /// Cells are numbered with z fastest, so the three cells stacked in z at one (x, y) hold a
    /// contiguous run of slots: the search visits 9 such columns (not 27 cells), and starts
    /// each active column at slot `i + 1`, which skips the pairs listed by lower slots without
    /// testing them.
    #[allow(clippy::too_many_arguments)]
    pub fn build(
        grid: &Grid,
        c: &Container,
        pos: &[Vector],
        radius: &[f64],
        keys: &[u32],
        cell_start: &[u32],
        skin: f64,
        pool: Option<&rayon::ThreadPool>,
    ) -> NeighbourList {
        let ncell = grid.cell_count();
        let n = cell_start[ncell] as usize; // active particles
        let strips = strips_of(grid, &cell_start[..=ncell]);
        let shifts = c.shifts();
        let [nx, ny, nz] = grid.n;
        const CHUNK: usize = 2048;
        let chunk = |ch: usize| {
            let lo = ch * CHUNK;
            let hi = (lo + CHUNK).min(n);
            let mut counts = Vec::with_capacity(hi - lo);
            let mut list = Vec::with_capacity((hi - lo) * 16);
            let mut one_sided = Vec::with_capacity(16);
            let mut far = Vec::new();
            let mut s = strips.partition_point(|&b| b as usize <= lo) - 1;
            for i in lo..hi {
                while i >= strips[s + 1] as usize {
                    s += 1;
                }
                let near_end = strips[(s + 2).min(strips.len() - 1)];
                let before = list.len();
                let xi = pos[i];
                let ri = radius[i] + skin;
                one_sided.clear();
                let [cx, cy, cz] = grid.coords(keys[i] as usize);
                let (zlo, zhi) = (cz.saturating_sub(1), (cz + 1).min(nz - 1));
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
                        let sh = (sx + 3 * sy) as usize;
                        let column = grid.index([x, y, 0]);
                        let (c0, c1) = (column + zlo, column + zhi + 1);
                        let xs = xi - shifts[sh];
                        let tag = (sh as u32) << SLOT_BITS;
                        let first = cell_start[c0].max(i as u32 + 1);
                        for j in first..cell_start[c1] {
                            let cut = ri + radius[j as usize];
                            if (xs - pos[j as usize]).length_squared() < cut * cut {
                                if j < near_end {
                                    list.push(j | tag);
                                } else {
                                    far.push((i as u32, j | tag));
                                }
                            }
                        }
                        for j in cell_start[ncell + c0]..cell_start[ncell + c1] {
                            let cut = ri + radius[j as usize];
                            if (xs - pos[j as usize]).length_squared() < cut * cut {
                                one_sided.push(j | ONE_SIDED | tag);
                            }
                        }
                    }
                }
                list.extend_from_slice(&one_sided);
                counts.push((list.len() - before) as u32);
            }
            (counts, list, far)
        };
        type Chunk = (Vec<u32>, Vec<u32>, Vec<(u32, u32)>);
        let chunks: Vec<Chunk> = match pool {
            Some(pool) => {
                pool.install(|| (0..n.div_ceil(CHUNK)).into_par_iter().map(chunk).collect())
            }
            None => (0..n.div_ceil(CHUNK)).map(chunk).collect(),
        };
        let total: usize = chunks.iter().map(|c| c.1.len()).sum();
        let mut start = Vec::with_capacity(n + 1);
        let mut entries = Vec::with_capacity(total);
        let (mut far_i, mut far_e) = (Vec::new(), Vec::new());
        start.push(0u32);
        for (counts, list, far) in chunks {
            let mut acc = *start.last().unwrap_or(&0);
            for k in counts {
                acc += k;
                start.push(acc);
            }
            entries.extend_from_slice(&list);
            for (i, e) in far {
                far_i.push(i);
                far_e.push(e);
            }
        }
        NeighbourList {
            active: n,
            start,
            entries,
            pair_i: Vec::new(),
            strips,
            far_i,
            far_e,
        }
    }

    /// Number of pairs (each counted once).
    pub fn pairs(&self) -> usize {
        self.entries.len() + self.far_e.len()
    }

    /// Number of strips.
    pub fn strip_count(&self) -> usize {
        self.strips.len() - 1
    }

    pub fn bytes(&self) -> usize {
        4 * (self.start.len()
            + self.pair_i.len()
            + self.entries.len()
            + self.strips.len()
            + self.far_i.len()
            + self.far_e.len())
    }
}

/// Strip boundaries (slots) of the active particles (`cell_start` of their cells): whole
/// layers of the slow axis, grouped until a strip holds at least [`MIN_STRIP`] particles (the
/// last strip takes what remains).
fn strips_of(grid: &Grid, cell_start: &[u32]) -> Vec<u32> {
    let stride = grid.layer_stride();
    let layers = grid.n[grid.slow];
    let n = *cell_start.last().unwrap_or(&0);
    let mut strips = vec![0u32];
    for k in 1..layers {
        let b = cell_start[k * stride];
        if b - strips.last().copied().unwrap_or(0) >= MIN_STRIP && n - b >= MIN_STRIP {
            strips.push(b);
        }
    }
    strips.push(n);
    strips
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Every pair within the cutoff of a dense random packing (overlaps allowed), periodic in
    /// x, walled in y, a third of the particles frozen: the lists hold exactly the pairs a
    /// brute-force scan over all pairs and all nine images finds, each once, with the right
    /// image and the one-sided flag exactly on the frozen partners.
    #[test]
    fn lists_match_brute_force_with_periodic_images_and_frozen_particles() {
        let c = Container {
            size: [0.06, 0.04, 0.05],
            periodic: [true, false],
        };
        let skin = 0.0006;
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let n = 2500;
        let (mut pos, mut radius, mut frozen) = (vec![], vec![], vec![]);
        for _ in 0..n {
            pos.push(Vector::new(
                rnd() * c.size[0],
                rnd() * c.size[1],
                rnd() * c.size[2],
            ));
            radius.push(0.0025 + 0.001 * rnd());
            frozen.push(rnd() < 0.33);
        }
        let grid = Grid::new(&c, 0.007 + skin, &pos).unwrap();
        let keys = sort_keys(&grid, &pos, &frozen);
        let perm = key_order(&grid, &keys);
        let pos: Vec<Vector> = perm.iter().map(|&k| pos[k as usize]).collect();
        let radius: Vec<f64> = perm.iter().map(|&k| radius[k as usize]).collect();
        let frozen: Vec<bool> = perm.iter().map(|&k| frozen[k as usize]).collect();
        let keys: Vec<u32> = perm.iter().map(|&k| keys[k as usize]).collect();
        let starts = key_starts(&grid, &keys);
        let nl = NeighbourList::build(&grid, &c, &pos, &radius, &keys, &starts, skin, None);

        let active = frozen.iter().filter(|f| !**f).count();
        assert_eq!(nl.active, active);
        let mut found = Vec::new();
        for i in 0..active {
            for &e in &nl.entries[nl.start[i] as usize..nl.start[i + 1] as usize] {
                found.push((i as u32, e));
            }
        }
        found.extend(nl.far_i.iter().copied().zip(nl.far_e.iter().copied()));
        let mut found: Vec<(u32, u32, u32, bool)> = found
            .into_iter()
            .map(|(i, e)| (i, e & SLOT_MASK, e >> SLOT_BITS, e & ONE_SIDED != 0))
            .collect();
        found.sort_unstable();

        let shifts = c.shifts();
        let mut expected = Vec::new();
        for i in 0..active {
            for j in i + 1..n {
                for (sh, s) in shifts.iter().enumerate() {
                    if sh / 3 != 1 {
                        continue; // walled in y: no image
                    }
                    let cut = radius[i] + radius[j] + skin;
                    if (pos[i] - *s - pos[j]).length_squared() < cut * cut {
                        expected.push((i as u32, j as u32, sh as u32, frozen[j]));
                    }
                }
            }
        }
        expected.sort_unstable();
        assert!(
            expected.len() > 5 * n,
            "a dense test: {} pairs",
            expected.len()
        );
        let missing: Vec<_> = expected.iter().filter(|e| !found.contains(e)).collect();
        let extra: Vec<_> = found.iter().filter(|e| !expected.contains(e)).collect();
        assert!(
            missing.is_empty() && extra.is_empty() && found.len() == expected.len(),
            "missing {missing:?}, extra {extra:?} (found {}, expected {})",
            found.len(),
            expected.len()
        );
    }
}
