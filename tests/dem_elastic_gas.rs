//! An elastic gas (Gn = 0, µ = 0, no gravity) in a walled box is a Hamiltonian system: kinetic
//! plus Hertz potential energy (2/5·k·δ^2.5 per contact) is conserved. Velocity Verlet is
//! symplectic, so the energy error stays bounded (no drift), of order (dt/t_c)² ≈ 4e-4 of the
//! energy held in contacts at any moment, which is a small fraction of the total in a dilute
//! gas: at the default dt = t_c/50 we allow 1e-4 over 2000 steps (hundreds of collisions,
//! measured 1.5e-5). At a dt far
//! above the stable limit the watchdog must stop the run and say so.

use sandswim::math::Vector;
use sandswim::medium::dem::particles::SplitMix64;
use sandswim::medium::dem::{Container, DemConfig, DemWorld, ParticleState};
use sandswim::study::stability::dem::gas_energy;
use sandswim::Error;

const D: f64 = 0.006;

fn gas(dt: Option<f64>) -> DemWorld {
    let mut cfg = DemConfig::new(Container {
        size: [0.06, 0.06, 0.06],
        periodic: [false, false],
    });
    cfg.gravity = 0.0;
    cfg.contact.gn = 0.0;
    cfg.contact.mu_pp = 0.0;
    cfg.contact.mu_wall = 0.0;
    cfg.dt = dt;
    let mut rng = SplitMix64::new(3);
    let mut states = Vec::new();
    for i in 0..6 {
        for j in 0..6 {
            for k in 0..6 {
                let mut v = || rng.uniform(-0.5, 0.5);
                states.push(ParticleState {
                    pos: Vector::new(
                        0.006 + 0.0096 * i as f64,
                        0.006 + 0.0096 * j as f64,
                        0.006 + 0.0096 * k as f64,
                    ),
                    vel: Vector::new(v(), v(), v()),
                    omega: Vector::ZERO,
                    radius: D / 2.0,
                    density: 1030.0,
                });
            }
        }
    }
    DemWorld::new(cfg, &states).unwrap()
}

#[test]
fn elastic_gas_conserves_energy_at_the_default_dt() {
    let mut w = gas(None);
    let e0 = gas_energy(&w);
    let mut worst = 0.0f64;
    for _ in 0..20 {
        w.run(100).unwrap();
        worst = worst.max((gas_energy(&w) / e0 - 1.0).abs());
    }
    eprintln!(
        "dt = {:.3e}: worst relative energy error {worst:.2e}",
        w.dt()
    );
    assert!(worst < 1e-4, "{worst}");
}

#[test]
fn watchdog_stops_a_gas_stepped_far_above_the_stable_limit() {
    let probe = gas(None);
    let dt = 5.0 * probe.dt_info().stable_limit;
    let mut w = gas(Some(dt));
    let err = w
        .run(20_000)
        .expect_err("a dt 5× the stable limit must be caught");
    let msg = err.to_string();
    eprintln!("{msg}");
    assert!(matches!(err, Error::Run(_)));
    assert!(
        msg.contains("step") && msg.contains("above the stable limit") && msg.contains("use dt ≤")
    );
}
