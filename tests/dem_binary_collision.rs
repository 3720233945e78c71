//! Head-on collision of two 6 mm plastic spheres (1030 kg/m³) against an accurate RK4
//! integration of the same 1-D law, `m_eff·δ'' = −max(k·δ^1.5 + Gn·δ'·δ^0.5, 0)`
//! (shared/peers/contact_physics.py; physics.md §2 lists e ≈ 0.89 and t_c ≈ 792 µs at 0.1 m/s).
//! Tolerance 1 %: the DEM runs at the default dt (t_c(1 m/s)/50 ≈ 1e-5 s), so a collision spans
//! 50–80 steps; velocity Verlet's O(dt²) error there is ~0.1 %, and the contact start/end are
//! found by linear interpolation of the overlap between steps. The same bound holds for the f32
//! pair law (`medium.pair_precision = "f32"`): its relative error per force, ≈ 1e-6
//! (forces::tests), is far below velocity Verlet's.

use sandswim::math::Vector;
use sandswim::medium::dem::{Container, DemConfig, DemWorld, PairPrecision, ParticleState};
use std::f64::consts::PI;

const D: f64 = 0.006;
const RHO: f64 = 1030.0;

/// Restitution and contact duration from RK4 with step h.
fn reference(v0: f64) -> (f64, f64) {
    let m = RHO * PI / 6.0 * D.powi(3);
    let meff = m / 2.0;
    let (k, gn) = (2e5, 5.0);
    let acc = |x: f64, v: f64| {
        if x <= 0.0 {
            0.0
        } else {
            -(k * x.powf(1.5) + gn * v * x.sqrt()).max(0.0) / meff
        }
    };
    let h = 2e-9;
    let (mut x, mut v, mut t) = (0.0f64, v0, 0.0f64);
    loop {
        let (k1x, k1v) = (v, acc(x, v));
        let (k2x, k2v) = (v + 0.5 * h * k1v, acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v));
        let (k3x, k3v) = (v + 0.5 * h * k2v, acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v));
        let (k4x, k4v) = (v + h * k3v, acc(x + h * k3x, v + h * k3v));
        let xn = x + h * (k1x + 2.0 * k2x + 2.0 * k3x + k4x) / 6.0;
        v += h * (k1v + 2.0 * k2v + 2.0 * k3v + k4v) / 6.0;
        if xn <= 0.0 && t > 10.0 * h {
            // interpolate the crossing inside the last step
            return (-v / v0, t + h * x / (x - xn));
        }
        x = xn;
        t += h;
    }
}

/// Restitution and contact duration from the DEM, the pair law in `precision`.
fn dem(v0: f64, precision: PairPrecision) -> (f64, f64) {
    let r = D / 2.0;
    let z = 0.05;
    let x0 = 0.05;
    let gap = 1e-4;
    let s = |x: f64, vx: f64| ParticleState {
        pos: Vector::new(x, 0.05, z),
        vel: Vector::new(vx, 0.0, 0.0),
        omega: Vector::ZERO,
        radius: r,
        density: RHO,
    };
    let mut cfg = DemConfig::new(Container {
        size: [0.1, 0.1, 0.1],
        periodic: [false, false],
    });
    cfg.gravity = 0.0;
    cfg.pair_precision = precision;
    let states = [s(x0, 0.5 * v0), s(x0 + D + gap, -0.5 * v0)];
    let mut w = DemWorld::new(cfg, &states).unwrap();
    let dt = w.dt();
    let overlap = |w: &DemWorld| D - (w.particle(1).pos.x - w.particle(0).pos.x);
    let (mut t_in, mut t_out) = (None, None);
    let mut prev = overlap(&w);
    while t_out.is_none() {
        w.step().unwrap();
        let o = overlap(&w);
        if t_in.is_none() && o > 0.0 {
            t_in = Some(w.time() - dt * o / (o - prev));
        } else if t_in.is_some() && o <= 0.0 {
            t_out = Some(w.time() - dt * o / (o - prev));
        }
        prev = o;
        assert!(w.time() < 0.1, "collision never ended");
    }
    let e = (w.particle(1).vel.x - w.particle(0).vel.x) / v0;
    (e, t_out.unwrap() - t_in.unwrap())
}

fn check(v0: f64, precision: PairPrecision) {
    let (e_ref, tc_ref) = reference(v0);
    let (e, tc) = dem(v0, precision);
    eprintln!("{precision:?}, v0 = {v0}: e = {e:.5} (ref {e_ref:.5}), t_c = {tc:.4e} s (ref {tc_ref:.4e} s)");
    assert!((e / e_ref - 1.0).abs() < 0.01, "restitution {e} vs {e_ref}");
    assert!(
        (tc / tc_ref - 1.0).abs() < 0.01,
        "contact time {tc} vs {tc_ref}"
    );
}

#[test]
fn reference_ode_reproduces_physics_md_numbers() {
    // physics.md §2: e = 0.89, t_c = 792 µs at 0.1 m/s; 0.83 / 504 µs at 1 m/s.
    let (e, tc) = reference(0.1);
    assert!(
        (e - 0.89).abs() < 0.005 && (tc - 792e-6).abs() < 2e-6,
        "{e} {tc}"
    );
    let (e, tc) = reference(1.0);
    assert!(
        (e - 0.83).abs() < 0.005 && (tc - 504e-6).abs() < 2e-6,
        "{e} {tc}"
    );
}

#[test]
fn head_on_collision_at_0_1_m_s_matches_the_ode_within_1_percent() {
    check(0.1, PairPrecision::F64);
}

#[test]
fn head_on_collision_at_1_m_s_matches_the_ode_within_1_percent() {
    check(1.0, PairPrecision::F64);
}

#[test]
fn f32_pair_law_collisions_match_the_ode_within_1_percent() {
    check(0.1, PairPrecision::F32);
    check(1.0, PairPrecision::F32);
}
