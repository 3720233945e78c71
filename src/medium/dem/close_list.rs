//! The **close list**: the Verlet list's pairs whose surfaces are within a small gap, the
//! only ones the force pass evaluates (a two-level Verlet list).
//!
//! The Verlet list (grid.rs) holds every pair within the skin (0.1 d), so that it stays valid
//! until some particle has moved skin/2, and a rebuild (grid, sort, search) is rare. But only
//! the pairs that touch have a force: in the settled 6 mm bed 71 % of its entries, and the law
//! costs ≈ 75 instructions per entry, touching or not. The close list is filtered from the
//! Verlet list — no grid, no sort, order kept — with a gap `g` far below the skin, and stays
//! valid while every particle has moved less than `g/2` since the filter. That is bounded
//! without a pass over the particles: a drift moves each particle by `dt·|v| ≤ dt·v_max`, and
//! the drift pass already returns `v_max`, so the world sums `dt·v_max` over the steps since
//! the filter and filters again when the sum reaches `g/2` ([`CloseBudget`]).
//!
//! **Bitwise the same forces as the Verlet list.** A pair left out had a gap ≥ g when filtered
//! and its partners have moved < g/2 each since, so it does not touch, and a pair that does
//! not touch contributes exact zeros (forces.rs `pair_law`: Fn = max(…, 0) = 0, then every
//! term is ±0). Adding ±0 to a sum changes no bit (a sum starts at +0.0 and never becomes −0.0
//! by adding anything but −0.0 to −0.0), and the filter keeps the list's order, so every
//! particle receives the same nonzero terms in the same order.
//!
//! **Fast particles.** In a swim a few grains next to the robot move ≈ 100× faster than the
//! rest, and a budget spent at *their* speed would filter every few steps (every ≈ 3.5 in the
//! paper scene). So a filter marks the particles faster than [`fast_speed`] (the speed that
//! would spend the budget in [`TARGET_FILTER_STEPS`] steps) and keeps **every** Verlet pair
//! of a marked particle, whatever its gap; the budget is then spent at the largest speed of
//! the *unmarked* particles (the drift pass returns it). A pair left out has two unmarked
//! partners, each of which has moved less than Σ dt·v_max,unmarked < g/2 since the filter, so
//! the argument above holds unchanged; a marked particle's pairs are all evaluated, and stay
//! valid as long as the Verlet list does. A grain that speeds up after the filter is unmarked
//! and raises the unmarked maximum, so it only brings the next filter forward.

use super::grid::{NeighbourList, SLOT_BITS, SLOT_MASK};
use crate::math::Vector;
use rayon::prelude::*;

/// Close-list gap as a fraction of the Verlet skin. Measured with the 0.1 d skin: on the
/// settled 1e5 bed the force pass's list shrinks from 8.3 to 6.7 neighbours per particle and
/// is filtered 3 times in 494 steps; in the paper scene (dt 4e-5 s, grains pushed at
/// ≈ 0.3 m/s) to 79 % of the Verlet list, filtered every ≈ 3.5 steps before fast grains were
/// marked (BENCHMARKS.md; now the filters there come mostly with the rebuilds).
pub const GAP_OF_SKIN: f64 = 0.2;

/// The number of steps the budget should last when spent at the speed of the unmarked
/// particles: particles faster than that are marked fast (see the module doc). A filter costs
/// about a third of a step in the paper scene, so filtering every 16 steps costs ≈ 2 %; the
/// fast particles' extra pairs (those with a gap between g and the skin) are a few per fast
/// particle, and fast particles are a few per cent of the active ones there.
pub const TARGET_FILTER_STEPS: f64 = 16.0;

/// Speed above which a particle is marked fast at a filter with gap `gap` and step `dt`:
/// the speed that spends the budget ([`CloseBudget::new`]) in [`TARGET_FILTER_STEPS`] steps.
/// (In a settled bed of 6 mm grains at dt 1e-5 s this is ≈ 0.4 m/s: none is marked.)
pub fn fast_speed(gap: f64, dt: f64) -> f64 {
    CloseBudget::new(gap).left / (TARGET_FILTER_STEPS * dt)
}

/// Marks the active particles (slots `0..vel.len()`) faster than `v_fast`.
pub fn fast_marks(vel: &[Vector], v_fast: f64) -> Vec<bool> {
    let v2 = v_fast * v_fast;
    vel.iter().map(|v| v.length_squared() > v2).collect()
}

/// The pairs of `nl` whose surface gap is below `gap` at positions `pos`, or that have a
/// partner marked in `fast` (one flag per active slot; frozen partners are never fast), in
/// the same order; the result also fills `pair_i`, the first partner of each entry, which the
/// force pass reads. `shifts` are the container's periodic image shifts (`Container::shifts`).
#[allow(clippy::too_many_arguments)]
pub fn close_pairs(
    nl: &NeighbourList,
    pos: &[Vector],
    radius: &[f64],
    fast: &[bool],
    shifts: &[Vector; 9],
    gap: f64,
    pool: Option<&rayon::ThreadPool>,
) -> NeighbourList {
    let n = nl.active;
    assert_eq!(fast.len(), n, "one fast mark per active particle");
    const CHUNK: usize = 4096;
    let close = |i: usize, e: u32| -> bool {
        let j = (e & SLOT_MASK) as usize;
        let d = pos[i] - shifts[(e >> SLOT_BITS) as usize] - pos[j];
        let cut = radius[i] + radius[j] + gap;
        let marked = fast[i] || fast.get(j).copied().unwrap_or(false);
        (d.length_squared() < cut * cut) | marked
    };
    // per chunk of slots: the counts, the entries and their first partners
    type Chunk = (Vec<u32>, Vec<u32>, Vec<u32>);
    let chunk = |ch: usize| -> Chunk {
        let (lo, hi) = (ch * CHUNK, ((ch + 1) * CHUNK).min(n));
        let (k0, k1) = (nl.start[lo] as usize, nl.start[hi] as usize);
        let mut counts = Vec::with_capacity(hi - lo);
        // branch-free append: every entry is written, the length advances only for close ones
        // (≈ 80 % are: a branch would mispredict often)
        let mut list = vec![0u32; k1 - k0];
        let mut firsts = vec![0u32; k1 - k0];
        let mut len = 0;
        for i in lo..hi {
            let before = len;
            for &e in &nl.entries[nl.start[i] as usize..nl.start[i + 1] as usize] {
                list[len] = e;
                firsts[len] = i as u32;
                len += close(i, e) as usize;
            }
            counts.push((len - before) as u32);
        }
        list.truncate(len);
        firsts.truncate(len);
        (counts, list, firsts)
    };
    let chunks: Vec<Chunk> = match pool {
        Some(pool) => pool.install(|| (0..n.div_ceil(CHUNK)).into_par_iter().map(chunk).collect()),
        None => (0..n.div_ceil(CHUNK)).map(chunk).collect(),
    };
    let total: usize = chunks.iter().map(|c| c.1.len()).sum();
    let mut start = Vec::with_capacity(n + 1);
    let mut entries = Vec::with_capacity(total);
    let mut pair_i = Vec::with_capacity(total);
    let mut acc = 0u32;
    start.push(acc);
    for (counts, list, firsts) in chunks {
        start.extend(counts.iter().map(|&k| {
            acc += k;
            acc
        }));
        entries.extend_from_slice(&list);
        pair_i.extend_from_slice(&firsts);
    }
    let (mut far_i, mut far_e) = (Vec::new(), Vec::new());
    for (&i, &e) in nl.far_i.iter().zip(&nl.far_e) {
        if close(i as usize, e) {
            far_i.push(i);
            far_e.push(e);
        }
    }
    NeighbourList {
        active: n,
        start,
        entries,
        pair_i,
        strips: nl.strips.clone(),
        far_i,
        far_e,
    }
}

/// How far every particle may still move before the close list must be filtered again.
#[derive(Clone, Copy, Debug, Default)]
pub struct CloseBudget {
    left: f64,
}

impl CloseBudget {
    /// A fresh budget after filtering with `gap`: each particle may move just under `gap/2`
    /// (2 % below, far above any rounding of the positions or the distance test).
    pub fn new(gap: f64) -> Self {
        CloseBudget { left: 0.49 * gap }
    }

    /// Spends one drift of `dt` at largest speed `vmax`; false when the list may have gone
    /// stale (filter again before the force pass).
    pub fn spend(&mut self, dt: f64, vmax: f64) -> bool {
        self.left -= dt * vmax;
        self.left > 0.0
    }

    /// Whether [`spend`](Self::spend) would return true (the budget unchanged).
    pub fn would_last(&self, dt: f64, vmax: f64) -> bool {
        self.left - dt * vmax > 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::medium::dem::bench::reference_bed;
    use crate::medium::dem::grid::ONE_SIDED;

    /// The close list holds exactly the Verlet list's pairs with a gap below `g`, in the same
    /// order, with `pair_i` their first partner.
    #[test]
    fn close_list_is_the_verlet_list_filtered_in_order() {
        let bed = reference_bed().unwrap();
        let w = crate::medium::dem::DemWorld::new(bed.spec().dem_config(1), &bed.states).unwrap();
        let nl = w.verlet_list();
        let p = w.particles();
        let shifts = w.config().container.shifts();
        let gap = 1e-4;
        // every 97th particle marked fast: all of its pairs are kept, whatever their gap
        let fast: Vec<bool> = (0..nl.active).map(|s| s % 97 == 5).collect();
        let cl = close_pairs(nl, &p.pos, &p.radius, &fast, &shifts, gap, None);
        let gap_of = |i: usize, e: u32| {
            let j = (e & SLOT_MASK) as usize;
            let d = p.pos[i] - shifts[(e >> SLOT_BITS) as usize] - p.pos[j];
            d.length() - p.radius[i] - p.radius[j]
        };
        let keep = |i: usize, e: u32| {
            let j = (e & SLOT_MASK) as usize;
            gap_of(i, e) < gap || fast[i] || fast[j]
        };
        let mut kept_for_marks = 0;
        let mut kept = 0;
        for i in 0..nl.active {
            let want: Vec<u32> = nl.entries[nl.start[i] as usize..nl.start[i + 1] as usize]
                .iter()
                .copied()
                .filter(|&e| keep(i, e))
                .collect();
            kept_for_marks += want.iter().filter(|&&e| gap_of(i, e) >= gap).count();
            let (a, b) = (cl.start[i] as usize, cl.start[i + 1] as usize);
            assert_eq!(&cl.entries[a..b], &want[..], "slot {i}");
            assert!(cl.pair_i[a..b].iter().all(|&x| x as usize == i));
            kept += want.len();
        }
        assert_eq!(cl.entries.len(), kept);
        assert_eq!(cl.pair_i.len(), kept);
        let far: Vec<(u32, u32)> = nl
            .far_i
            .iter()
            .copied()
            .zip(nl.far_e.iter().copied())
            .filter(|&(i, e)| keep(i as usize, e))
            .collect();
        let got: Vec<(u32, u32)> = cl
            .far_i
            .iter()
            .copied()
            .zip(cl.far_e.iter().copied())
            .collect();
        assert_eq!(got, far);
        assert!(!far.is_empty(), "the periodic bed has close wrapping pairs");
        assert!(
            kept_for_marks > 50,
            "the marks keep far pairs: {kept_for_marks}"
        );
        // a real filter: the settled bed's skin (0.6 mm) lists many pairs that do not touch
        assert!(
            kept < nl.entries.len() * 9 / 10,
            "{kept} of {}",
            nl.entries.len()
        );
        assert!(
            cl.entries.iter().all(|e| e & ONE_SIDED == 0),
            "no frozen particles here"
        );
    }

    /// The fast speed spends the budget in the target number of steps, and marks exactly the
    /// particles above it.
    #[test]
    fn fast_speed_spends_the_budget_in_the_target_steps() {
        let (gap, dt) = (1.2e-4, 4e-5);
        let v = fast_speed(gap, dt);
        let mut b = CloseBudget::new(gap);
        // 16 steps at 0.99 v spend 99 % of it, a 17th overspends
        for _ in 0..TARGET_FILTER_STEPS as usize {
            assert!(b.spend(dt, 0.99 * v));
        }
        assert!(!b.spend(dt, 0.99 * v));
        let vel = [Vector::new(0.0, 0.0, 0.0), Vector::new(0.0, 1.01 * v, 0.0)];
        assert_eq!(fast_marks(&vel, v), vec![false, true]);
    }

    #[test]
    fn budget_runs_out_after_half_the_gap() {
        let mut b = CloseBudget::new(1e-4);
        // 0.12 m/s for 1e-5 s = 1.2 µm a step: 40 steps stay under 49 µm, the 41st does not
        for _ in 0..40 {
            assert!(b.spend(1e-5, 0.12));
        }
        assert!(!b.spend(1e-5, 0.12));
    }
}
