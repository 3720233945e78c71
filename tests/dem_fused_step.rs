//! A step's drift runs fused into the force pass when the last drift predicts the lists will
//! last (`DemWorld::drift_and_forces`); when that prediction fails, the lists are updated and
//! the forces computed again. Either way the states must be bitwise those of the separate
//! passes (`begin_step`, `compute_forces`). Checked on the stirred reference bed (10 108
//! spheres, dt 4e-5 s, one grain in ten at up to ±0.1 m/s, the rest at ±0.01 m/s: frequent
//! rebuilds and close-list filters), with grains kicked to 2 m/s every 25 steps by an
//! external force — a speed-up the prediction cannot see coming, so some fused steps must be
//! redone.

mod common;

use sandswim::math::Vector;
use sandswim::medium::dem::bench::reference_bed;
use sandswim::medium::dem::particles::SplitMix64;
use sandswim::medium::dem::{DemWorld, Fusion};

const DT: f64 = 4e-5;
const STEPS: u64 = 1000;
/// Speed-up of a kicked grain (m/s): 80 µm in a step, a quarter of the skin's half, so that
/// a kick can take a grain past skin/2 in a step that was predicted to keep the lists; the
/// collision time at 2 m/s is still ≈ 11 steps.
const KICK: f64 = 2.0;

fn world(threads: usize) -> DemWorld {
    let mut bed = reference_bed().unwrap();
    let mut rng = SplitMix64::new(11);
    for (k, s) in bed.states.iter_mut().enumerate() {
        let a = if k % 10 == 0 { 0.1 } else { 0.01 };
        let mut v = || rng.uniform(-a, a);
        s.vel = Vector::new(v(), v(), v());
    }
    let mut cfg = bed.spec().dem_config(threads);
    cfg.dt = Some(DT);
    DemWorld::new(cfg, &bed.states).unwrap()
}

/// Every 25 steps, five grains get the force that speeds them up by `KICK` in one step
/// (added after the contact forces, as the robot coupling adds its forces).
fn kick(w: &mut DemWorld, step: u64, rng: &mut SplitMix64) {
    if step % 25 != 7 {
        return;
    }
    let n = w.particles().len() as u64;
    for k in 0..5u64 {
        let id = ((step * 7919 + k * 104_729) % n) as u32;
        let dir = Vector::new(
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
        );
        let f = w.particle_mass(id) * KICK / DT * dir.normalize();
        w.add_force(id, f, Vector::ZERO);
    }
}

/// `STEPS` steps of the kicked bed with `fusion`.
fn run(fusion: Fusion, threads: usize) -> DemWorld {
    let mut w = world(threads);
    w.set_fusion(fusion);
    let mut rng = SplitMix64::new(5);
    for step in 0..STEPS {
        w.drift_and_forces(None).unwrap();
        kick(&mut w, step, &mut rng);
        w.finish_step().unwrap();
    }
    w
}

/// Fused where predicted (2 threads) against the separate passes (1 thread).
#[test]
fn fused_steps_give_the_states_of_separate_passes_bitwise() {
    let (fused, separate) = (run(Fusion::Predicted, 2), run(Fusion::Never, 1));
    let (steps, redos) = fused.fused_step_counts();
    // most steps fuse (a rebuild or filter is foreseen in the others)...
    assert!(steps > STEPS / 2, "{steps} of {STEPS} steps fused");
    // ...and the kicks make some fused steps find their lists stale: the redo path runs
    assert!(redos > 0, "no fused step was redone");
    assert_eq!(separate.fused_step_counts(), (0, 0));
    assert_same_run(&fused, &separate);
}

/// Every step fused, so every rebuild and filter comes after a speculative force pass: the
/// forces computed again must be those of the separate passes. (Keeping the speculative
/// forces instead makes this test fail: a rebuild reorders the particles, so the sums run in
/// another order. The predicted runs above redo too rarely to show that.)
#[test]
fn fused_steps_that_find_their_lists_stale_are_redone_bitwise() {
    let (fused, separate) = (run(Fusion::Always, 2), run(Fusion::Never, 2));
    let (steps, redos) = fused.fused_step_counts();
    assert_eq!(steps, STEPS, "every step fused");
    assert_eq!(
        redos,
        fused.close_filter_count() - 1,
        "every filter after the first (each rebuild does one) redoes its step"
    );
    assert_same_run(&fused, &separate);
}

fn assert_same_run(a: &DemWorld, b: &DemWorld) {
    assert!(a.rebuild_count() > 10, "{} rebuilds", a.rebuild_count());
    assert_eq!(a.rebuild_count(), b.rebuild_count());
    assert_eq!(a.close_filter_count(), b.close_filter_count());
    assert!(
        common::state_bits(a) == common::state_bits(b),
        "fused steps changed the states"
    );
}
