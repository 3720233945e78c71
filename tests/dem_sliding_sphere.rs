//! A sphere launched sliding (v0, ω = 0) on the floor: kinetic friction µ·m·g decelerates it at
//! µ·g and spins it up at 5µg/(2r) until it rolls, at v = 5/7·v0 (classical result for a solid
//! sphere, I = 2/5 m r²). With the regularised Coulomb law the transition to rolling is smooth
//! over a slip of ~v_reg = 1e-4 m/s, i.e. 0.03 % of v0, and the lever arm is r − δ with δ/r ≈
//! 1e-3 (static overlap 3.2 µm): both far inside the 1 % tolerance.

use sandswim::math::Vector;
use sandswim::medium::dem::{Container, DemConfig, DemWorld, ParticleState};
use std::f64::consts::PI;

#[test]
fn sliding_sphere_decelerates_at_mu_g_and_rolls_at_five_sevenths() {
    let (d, rho, v0) = (0.006, 1030.0, 0.5);
    let r = d / 2.0;
    let m = rho * PI / 6.0 * d * d * d;
    let cfg = DemConfig::new(Container {
        size: [1.0, 0.05, 0.05],
        periodic: [false, false],
    });
    let (mu, g, k) = (cfg.contact.mu_wall, cfg.gravity, cfg.contact.k);
    let delta_eq = (m * g / k).powf(2.0 / 3.0); // rest overlap, so it does not bounce
    let s = ParticleState {
        pos: Vector::new(0.05, 0.025, r - delta_eq),
        vel: Vector::new(v0, 0.0, 0.0),
        omega: Vector::ZERO,
        radius: r,
        density: rho,
    };
    let mut w = DemWorld::new(cfg, &[s]).unwrap();
    // sliding lasts 2 v0 / (7 µ g) = 0.054 s; measure the deceleration over its first half
    let t_slide = 2.0 * v0 / (7.0 * mu * g);
    let n1 = (0.5 * t_slide / w.dt()).round() as usize;
    w.run(n1).unwrap();
    let a = (v0 - w.particle(0).vel.x) / w.time();
    eprintln!("deceleration {a:.5} m/s² vs µg = {:.5}", mu * g);
    assert!((a / (mu * g) - 1.0).abs() < 0.01);
    w.run(n1 * 4).unwrap();
    let p = w.particle(0);
    eprintln!(
        "final v = {:.6} (5/7 v0 = {:.6}), ω·r = {:.6}",
        p.vel.x,
        5.0 / 7.0 * v0,
        -p.omega.y * r
    );
    assert!((p.vel.x / (5.0 / 7.0 * v0) - 1.0).abs() < 0.01);
    // rolling: the contact point is at rest
    assert!((p.vel.x - p.omega.y * (r - delta_eq)).abs() < 1e-3 * v0);
}
