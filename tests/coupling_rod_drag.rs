//! A kinematically held box "rod" dragged horizontally through a small settled bed.
//!
//! Reference (physics.md §6, granular RFT): in the slow, frictional regime the drag on an
//! intruder is set by friction and the lithostatic pressure, so it is roughly independent of
//! speed and grows with depth (∝ depth for a deep intruder).
//!
//! Set-up: 6 mm plastic (±5 %), periodic 8 × 5 cm box filled to ≈ 6 cm; a 12 × 30 × 12 mm box
//! (long axis across the motion) moved along +x at constant speed through 8 mm, drag averaged
//! over the last 4 mm (after the initial transient of loading the grains in front).
//! Tolerances: the bed is only ~10 grains deep and 1.3e3 grains in all, so the force fluctuates
//! strongly (grain-scale stick–slip) and 0.1 m/s is already slightly inertial here (inertial
//! number ≈ 0.1). The checks separate frictional drag from the alternatives: over a 10× speed
//! change a viscous drag would change 10× and an inertial one 100×, so "roughly independent" is
//! a ratio within 2×; depth: drag at 3.5 cm > 1.1 × drag at 2 cm (lithostatic ∝ depth would
//! give 1.75; the rod's own height and the surface heave reduce it in so thin a bed).
//! Measured (1 thread, deterministic): 0.160 N at 0.01 m/s and 0.229 N at 0.1 m/s (3.5 cm),
//! 0.168 N at 2 cm; the estimate ρ_bulk·g·z·area = 620·9.81·0.035·3.6e-4 = 0.077 N times a
//! passive-pressure factor of 2–3 is 0.15–0.23 N.

mod common;

use sandswim::medium::dem::{build_bed, Bed, BedSpec};

const SPEC: &str = r#"
seed = 3
[container]
size = [0.08, 0.05, 0.2]
periodic = [true, true]
[particles]
diameter = 0.006
density = 1030.0
fill_height = 0.06
distribution = { kind = "uniform", half_width = 0.05 }
"#;

const DT: f64 = 1e-5;

fn drag(bed: &Bed, depth: f64, speed: f64) -> f64 {
    common::RodDrag {
        x0: 0.02,
        depth,
        speed,
        travel: 0.008,
        window: 0.004,
        dt: DT,
        activity: None,
    }
    .run(bed)
    .0
}

#[test]
fn rod_drag_is_roughly_speed_independent_and_grows_with_depth() {
    let spec = BedSpec::from_toml(SPEC, "rod bed").unwrap();
    let bed = build_bed(&spec, 1, |_| {}).unwrap();
    let slow = drag(&bed, 0.035, 0.01);
    let fast = drag(&bed, 0.035, 0.1);
    let shallow = drag(&bed, 0.02, 0.1);
    eprintln!(
        "{} grains: drag at 3.5 cm: {slow:.4} N (0.01 m/s), {fast:.4} N (0.1 m/s); \
         at 2 cm: {shallow:.4} N (0.1 m/s)",
        bed.states.len()
    );
    assert!(slow > 0.0 && fast > 0.0 && shallow > 0.0);
    let ratio = fast / slow;
    assert!(ratio > 0.5 && ratio < 2.0, "speed ratio {ratio}");
    assert!(fast > 1.1 * shallow, "depth: {fast} vs {shallow}");
}
