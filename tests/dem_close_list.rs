//! The force pass evaluates only the close list, the Verlet pairs within a small gap (and every
//! pair of a particle marked fast), and filters it again when the unmarked particles may have
//! moved half that gap (close_list.rs). Pairs it leaves out do not touch and would add exact
//! zeros, so the states must be bitwise those of evaluating every Verlet pair
//! (`close_gap = 1`), on a stirred bed (the LAMMPS reference bed, 10 108 spheres, random
//! velocities of ±0.1 m/s: lists go stale, particles wrap) where the close list is filtered
//! many times between neighbour rebuilds.

mod common;

use sandswim::math::Vector;
use sandswim::medium::dem::bench::reference_bed;
use sandswim::medium::dem::particles::SplitMix64;
use sandswim::medium::dem::DemWorld;

/// What a run of 1000 steps left.
struct Run {
    bits: Vec<u64>,
    rebuilds: u64,
    filters: u64,
    mean_close: f64,
    /// Largest number of particles marked fast at a filter (sampled every 10 steps).
    max_fast: usize,
}

/// A run of the reference bed at step `dt` with velocity components uniform in ±`slow`,
/// every tenth grain's scaled up to ±`fast`.
fn run(close_gap: f64, dt: f64, slow: f64, fast: f64) -> Run {
    let mut bed = reference_bed().unwrap();
    let mut rng = SplitMix64::new(11);
    for (k, s) in bed.states.iter_mut().enumerate() {
        let a = if k % 10 == 0 { fast } else { slow };
        let mut v = || rng.uniform(-a, a);
        s.vel = Vector::new(v(), v(), v());
    }
    let mut cfg = bed.spec().dem_config(1);
    cfg.dt = Some(dt);
    cfg.close_gap = close_gap;
    let mut w = DemWorld::new(cfg, &bed.states).unwrap();
    let mut max_fast = 0;
    for _ in 0..100 {
        w.run(10).unwrap();
        max_fast = max_fast.max(w.fast_marked());
    }
    Run {
        bits: common::state_bits(&w),
        rebuilds: w.rebuild_count(),
        filters: w.close_filter_count(),
        mean_close: w.mean_close_neighbours(),
        max_fast,
    }
}

/// The close-list run `close` against the every-pair run `all`: the same rebuilds, filters
/// beyond the one each rebuild does (or the budget path is not exercised), a close list below
/// 90 % of the Verlet list (or it is no real subset and the test shows nothing), and bitwise
/// the same states.
fn assert_same_states_with_a_real_close_list(all: &Run, close: &Run) {
    assert_eq!(all.rebuilds, close.rebuilds, "same neighbour rebuilds");
    assert!(
        close.filters > 2 * close.rebuilds,
        "{} filters for {} rebuilds",
        close.filters,
        close.rebuilds
    );
    assert!(
        close.mean_close < 0.9 * all.mean_close,
        "{} vs {}",
        close.mean_close,
        all.mean_close
    );
    assert!(all.bits == close.bits, "states differ with the close list");
}

/// At dt 1e-5 s no grain of the stirred bed (|v| ≤ 0.17 m/s) reaches the fast speed
/// (≈ 0.4 m/s for this gap and step), so this checks the plain budget.
#[test]
fn close_list_gives_the_states_of_every_verlet_pair_bitwise() {
    let all = run(1.0, 1e-5, 0.1, 0.1);
    let close = run(0.2, 1e-5, 0.1, 0.1);
    assert_eq!(close.max_fast, 0, "no particle is fast at this step");
    assert_same_states_with_a_real_close_list(&all, &close);
}

/// At dt 4e-5 s the fast speed is ≈ 0.1 m/s: one grain in ten, shot at up to ±0.3 m/s per
/// component through a bed stirred at ±0.01 m/s, is marked fast at the filters, so their pairs
/// are all kept and the budget follows the slow rest (and every grain they hit). The states
/// must still be bitwise those of every Verlet pair. (Leaving the marked particles' pairs with
/// a gap above g out of the list makes this test fail: the fast grains then close such gaps
/// before the next filter.)
#[test]
fn fast_marks_keep_the_states_of_every_verlet_pair_bitwise() {
    let all = run(1.0, 4e-5, 0.01, 0.3);
    let close = run(0.2, 4e-5, 0.01, 0.3);
    assert!(close.max_fast > 100, "{} marked fast", close.max_fast);
    assert_same_states_with_a_real_close_list(&all, &close);
}
