//! The DEM active region: particles far from the robot and at rest are frozen.
//!
//! What must hold: (1) the rule itself — every particle near a region box is active, particles
//! at rest far from it freeze, frozen ones do not move; (2) the physics near the robot is
//! unchanged — the drag on a rod dragged through a bed whose far field freezes equals the drag
//! with every particle moving, within the run-to-run spread of a chaotic granular flow; (3) determinism — 1 and 2
//! threads give bitwise identical states with freezing and waking going on.

mod common;

use sandswim::math::box_distance2;
use sandswim::math::Vector;
use sandswim::medium::dem::bench::reference_bed;
use sandswim::medium::dem::particles::SplitMix64;
use sandswim::medium::dem::{build_bed, ActivityParams, Bed, BedSpec, DemWorld};

fn quick_activity() -> ActivityParams {
    ActivityParams {
        wake_distance_m: 0.015,
        sleep_displacement_m: 1e-4,
        sleep_time_s: 1e-3,
        update_every_steps: 10,
    }
}

/// One step of a world with a fixed region box, the sequence the DEM medium uses.
fn step(w: &mut DemWorld, region: (Vector, Vector)) {
    w.begin_step().unwrap();
    w.update_activity(&[region]).unwrap();
    w.compute_forces().unwrap();
    w.finish_step().unwrap();
}

#[test]
fn particles_near_the_region_stay_active_and_far_ones_at_rest_freeze() {
    let bed = reference_bed().unwrap();
    let mut cfg = bed.spec().dem_config(1);
    cfg.dt = Some(1e-5);
    let a = quick_activity();
    cfg.activity = Some(a);
    let mut w = DemWorld::new(cfg, &bed.states).unwrap();
    let region = (Vector::new(0.05, 0.05, 0.06), Vector::new(0.07, 0.07, 0.08));
    for _ in 0..300 {
        step(&mut w, region);
    }
    let p = w.particles();
    let mut near_active = 0;
    for s in 0..p.len() {
        let reach = a.wake_distance_m + p.radius[s];
        let near = box_distance2(p.pos[s], region.0, region.1) <= reach * reach;
        if near {
            assert!(
                !p.frozen[s],
                "particle {} near the region is frozen",
                p.id[s]
            );
            near_active += 1;
        }
        if p.frozen[s] {
            assert_eq!(p.vel[s], Vector::ZERO);
            assert_eq!(p.omega[s], Vector::ZERO);
        }
    }
    let f = w.active_fraction();
    eprintln!(
        "{} particles, {near_active} near the region, active fraction {f:.3}",
        p.len()
    );
    // the settled bed is at rest (it vibrates by µm, far below the 0.1 mm displacement
    // threshold) almost everywhere: little beyond the region and its wake distance (≈ 7 % of
    // the bed's volume) may stay active
    assert!(near_active > 100);
    assert!(f < 0.25, "active fraction {f}");
}

const SPEC: &str = r#"
seed = 3
[container]
size = [0.2, 0.05, 0.2]
periodic = [true, true]
[particles]
diameter = 0.006
density = 1030.0
fill_height = 0.06
distribution = { kind = "uniform", half_width = 0.05 }
"#;

const DT: f64 = 1e-5;

/// Mean drag on the 12 × 30 × 12 mm box of tests/coupling_rod_drag.rs moved at 0.1 m/s
/// through 20 mm at 3.5 cm depth, averaged over the last 12 mm; and the mean active fraction.
fn drag(bed: &Bed, activity: Option<ActivityParams>) -> (f64, f64) {
    common::RodDrag {
        x0: 0.05,
        depth: 0.035,
        speed: 0.1,
        travel: 0.02,
        window: 0.012,
        dt: DT,
        activity,
    }
    .run(bed)
}

#[test]
fn freezing_the_far_field_leaves_the_drag_on_a_rod_unchanged() {
    let spec = BedSpec::from_toml(SPEC, "long rod bed").unwrap();
    let bed = build_bed(&spec, 1, |_| {}).unwrap();
    let (all, _) = drag(&bed, None);
    let d = 0.006;
    // a 5 d wake, half the default: in this 0.2 m bed the default 10 d would leave little
    // to freeze, and the tighter wake is the harder case for the drag
    let tight = ActivityParams {
        wake_distance_m: 5.0 * d,
        ..ActivityParams::for_grain(d)
    };
    let (frozen, fraction) = drag(&bed, Some(tight));
    let rel = (frozen - all).abs() / all;
    eprintln!(
        "{} grains: drag {all:.4} N all moving, {frozen:.4} N with the active region \
         (active fraction {fraction:.3}); relative difference {rel:.4}",
        bed.states.len()
    );
    assert!(fraction < 0.7, "the far field should freeze ({fraction})");
    // Tolerance: DEM is chaotic, so the mean drag over this 12 mm window already moves by
    // ±10 % between runs that differ only in floating-point summation order (measured: 0.376
    // and 0.400 N for two neighbour-rebuild sequences, nothing frozen). Freezing must not
    // shift it beyond that spread; a frozen grain in the rod's way would also trip the
    // frozen-contact check above.
    assert!(rel < 0.15, "drag changed by {rel}");
}

fn threaded_run(threads: usize) -> (Vec<u64>, f64) {
    let (bits, frozen, _) = stirred_run(threads, 0.1, 10, true);
    (bits, frozen)
}

/// The bed with one half stirred to random velocities of up to `stir` (m/s) and a region
/// moving through it, activity updates every `update_every` steps: the final state's bits,
/// the largest frozen fraction and the number of rebuilds that sorted the active slots only.
fn stirred_run(
    threads: usize,
    stir: f64,
    update_every: u32,
    partial_resort: bool,
) -> (Vec<u64>, f64, u64) {
    let mut bed = reference_bed().unwrap();
    let mut rng = SplitMix64::new(5);
    // stir one half of the bed so that particles keep moving there while the rest freezes
    for s in bed.states.iter_mut().filter(|s| s.pos.x < 0.05) {
        let mut v = || rng.uniform(-stir, stir);
        s.vel = Vector::new(v(), v(), v());
    }
    let mut cfg = bed.spec().dem_config(threads);
    cfg.dt = Some(1e-5);
    cfg.activity = Some(ActivityParams {
        update_every_steps: update_every,
        ..quick_activity()
    });
    let mut w = DemWorld::new(cfg, &bed.states).unwrap();
    w.set_partial_resort(partial_resort);
    let mut fraction = 0.0f64;
    for k in 0..600 {
        // a region moving through the bed along x
        let x = 0.02 + 1e-4 * k as f64;
        let region = (
            Vector::new(x, 0.05, 0.05),
            Vector::new(x + 0.02, 0.07, 0.07),
        );
        step(&mut w, region);
        fraction = fraction.max(1.0 - w.active_fraction());
    }
    let bits = w
        .states()
        .iter()
        .flat_map(|s| {
            [s.pos, s.vel, s.omega]
                .into_iter()
                .flat_map(|v| v.to_array())
        })
        .map(f64::to_bits)
        .collect();
    (bits, fraction, w.partial_rebuild_count())
}

#[test]
fn one_and_two_threads_agree_bitwise_with_an_active_region() {
    let (a, frozen) = threaded_run(1);
    let (b, _) = threaded_run(2);
    assert!(
        frozen > 0.2,
        "the run should freeze part of the bed ({frozen})"
    );
    assert!(a == b, "states differ between 1 and 2 threads");
}

/// A rebuild between activity changes sorts only the active slots (the frozen ones, last and
/// in cell order, would not move): the run must give the same bits as one that sorts every
/// slot at every rebuild, and it must have taken that shortcut (else it tests nothing).
#[test]
fn sorting_only_the_active_slots_changes_no_bit() {
    // (stirred hard, so that the lists are rebuilt often between the activity updates)
    let (a, _, partial) = stirred_run(1, 1.0, 100, true);
    let (b, _, none) = stirred_run(1, 1.0, 100, false);
    assert_eq!(none, 0);
    assert!(partial > 0, "no rebuild sorted the active slots only");
    assert!(a == b, "states differ between partial and full sorts");
}
