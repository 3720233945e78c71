//! The force loop adds every pair's force to both partners in an order fixed by the particles
//! alone (strips, src/medium/dem/grid.rs), so the result must not depend on the thread count: bitwise identical states after 1000 steps of a
//! stirred bed (the LAMMPS reference bed, 10 108 spheres, periodic x/y, with random velocities
//! of ±0.1 m/s so particles cross periodic boundaries and lists are rebuilt), with the pair law
//! in f64 and in f32.

mod common;

use sandswim::math::Vector;
use sandswim::medium::dem::bench::reference_bed;
use sandswim::medium::dem::particles::SplitMix64;
use sandswim::medium::dem::{DemWorld, PairPrecision};

fn run(threads: usize, precision: PairPrecision) -> (Vec<u64>, u64) {
    let mut bed = reference_bed().unwrap();
    let mut rng = SplitMix64::new(11);
    for s in bed.states.iter_mut() {
        let mut v = || rng.uniform(-0.1, 0.1);
        s.vel = Vector::new(v(), v(), v());
    }
    let mut cfg = bed.spec().dem_config(threads);
    cfg.dt = Some(1e-5);
    cfg.pair_precision = precision;
    let mut w = DemWorld::new(cfg, &bed.states).unwrap();
    w.run(1000).unwrap();
    (common::state_bits(&w), w.rebuild_count())
}

#[test]
fn one_and_two_threads_give_bitwise_identical_states() {
    let (a, rebuilds) = run(1, PairPrecision::F64);
    let (b, _) = run(2, PairPrecision::F64);
    assert!(
        rebuilds > 2,
        "the run should exercise neighbour rebuilds ({rebuilds})"
    );
    assert!(a == b, "states differ between 1 and 2 threads");
}

#[test]
fn one_and_two_threads_give_bitwise_identical_states_with_the_f32_law() {
    let (a, rebuilds) = run(1, PairPrecision::F32);
    let (b, _) = run(2, PairPrecision::F32);
    assert!(rebuilds > 2, "rebuilds: {rebuilds}");
    assert!(a == b, "states differ between 1 and 2 threads");
    let (c, _) = run(1, PairPrecision::F64);
    assert!(a != c, "the f32 law ran");
}
