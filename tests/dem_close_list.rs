//! The force pass evaluates only the close list, the Verlet pairs within a small gap, and
//! filters it again when the particles may have moved half that gap (close_list.rs). Pairs it
//! leaves out do not touch and would add exact zeros, so the states must be bitwise those of
//! evaluating every Verlet pair (`close_gap = 1`), on a stirred bed (the LAMMPS reference bed,
//! 10 108 spheres, random velocities of ±0.1 m/s: lists go stale, particles wrap) where the
//! close list is filtered many times between neighbour rebuilds.

mod common;

use sandswim::math::Vector;
use sandswim::medium::dem::bench::reference_bed;
use sandswim::medium::dem::particles::SplitMix64;
use sandswim::medium::dem::DemWorld;

/// Bits of the state after 1000 steps, neighbour rebuilds, close-list filters and the mean
/// close-list length.
fn run(close_gap: f64) -> (Vec<u64>, u64, u64, f64) {
    let mut bed = reference_bed().unwrap();
    let mut rng = SplitMix64::new(11);
    for s in bed.states.iter_mut() {
        let mut v = || rng.uniform(-0.1, 0.1);
        s.vel = Vector::new(v(), v(), v());
    }
    let mut cfg = bed.spec().dem_config(1);
    cfg.dt = Some(1e-5);
    cfg.close_gap = close_gap;
    let mut w = DemWorld::new(cfg, &bed.states).unwrap();
    w.run(1000).unwrap();
    (
        common::state_bits(&w),
        w.rebuild_count(),
        w.close_filter_count(),
        w.mean_close_neighbours(),
    )
}

#[test]
fn close_list_gives_the_states_of_every_verlet_pair_bitwise() {
    let (all, rebuilds, _, all_len) = run(1.0);
    let (close, rebuilds_c, filters, close_len) = run(0.2);
    assert_eq!(rebuilds, rebuilds_c, "same neighbour rebuilds");
    // the budget path must be exercised: filters beyond the one each rebuild does
    assert!(
        filters > 2 * rebuilds,
        "{filters} filters for {rebuilds} rebuilds"
    );
    // and the close list must be a real subset, or the test shows nothing
    assert!(close_len < 0.9 * all_len, "{close_len} vs {all_len}");
    assert!(all == close, "states differ with the close list");
}
