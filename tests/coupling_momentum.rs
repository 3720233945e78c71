//! Newton's third law across the robot–particle coupling.
//!
//! Reference: with no gravity and no walls touched (periodic box, particles far above the
//! floor), the only forces are internal: particle–particle contacts, the servos inside the
//! multibody, and the body–particle contacts, which the coupling applies as equal and opposite
//! forces at one point. The robot's momentum projection (docs/physics-choices.md "Physics choices")
//! makes its momentum change equal the applied impulse to rounding, and the DEM's velocity Verlet
//! gives each coupling force to the particles for exactly one dt (two half kicks), so the total
//! linear momentum robot + particles must be constant to rounding after the first step.
//!
//! Tolerance: rounding of a sum of ~700 particle momenta (each ≤ 1.2e-4 kg × 0.1 m/s) and of
//! the robot's (~0.2 kg × 0.1 m/s) over 3000 steps: ≲ 1e-16 × 0.02 × 3000 ≈ 1e-14 kg·m/s per
//! component; the bound 1e-12 kg·m/s is ≥ 100× that (measured: 7.1e-16 with 488 particles), and ≥ 1e4 × smaller than the momentum the
//! coupling moves between robot and particles (asserted > 1e-6 kg·m/s), so a missing factor,
//! sign or half kick would fail it by orders of magnitude.

use sandswim::math::Vector;
use sandswim::medium::dem::{Bed, BedSpec, ParticleState};
use sandswim::scene::LoadedScene;

const SPEC: &str = r#"
[container]
size = [0.6, 0.3, 0.6]
periodic = [true, true]
[particles]
diameter = 0.006
density = 1030.0
count = 1
"#;

fn cloud() -> Vec<ParticleState> {
    // a band of spheres around the robot's body line y = 0.15, z = 0.33, with random velocities
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut rnd = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut out = Vec::new();
    for i in 0..43 {
        for j in 0..4 {
            for k in 0..4 {
                let off = |n: usize| (n as f64 - 1.5) * 0.014;
                out.push(ParticleState {
                    pos: Vector::new(0.007 + 0.014 * i as f64, 0.15 + off(j), 0.33 + off(k)),
                    vel: 0.1 * Vector::new(rnd(), rnd(), rnd()),
                    omega: Vector::ZERO,
                    radius: 0.003,
                    density: 1030.0,
                });
            }
        }
    }
    out
}

#[test]
fn robot_plus_particles_momentum_is_constant() {
    let dir = tempfile::tempdir().unwrap();
    let spec = BedSpec::from_toml(SPEC, "spec").unwrap();
    let bed = Bed::from_states(spec, cloud(), "test cloud".into());
    let path = dir.path().join("cloud.bed");
    bed.save(&path).unwrap();
    let burial = bed.meta.surface_height - 0.33;
    let scene = format!(
        r#"
gravity_m_s2 = [0.0, 0.0, 0.0]
[robot]
urdf = "builtin:sandfish7"
position_m = [0.45, 0.15, 0.0]
[controller]
kind = "wave"
frequency_hz = 2.0
joint_amplitude_rad = 0.6
ramp_s = 0.005
[medium]
kind = "dem"
bed = "{}"
burial_depth_m = {burial}
[time]
duration_s = 1.0
dt_s = 1e-5
"#,
        path.display()
    );
    let scene = LoadedScene::from_str(&scene, "momentum", None, &[]).unwrap();
    let mut sim = sandswim::setup::build(&scene).unwrap().sim;
    let n = sim.medium().particle_count();
    assert!(n > 300 && n < 688, "{n} particles left around the robot");
    sim.step().unwrap();
    let p_robot0 = sim.momentum();
    let p0 = p_robot0 + sim.medium().momentum();
    let mut max_dev: f64 = 0.0;
    let mut max_transfer: f64 = 0.0;
    for _ in 0..3000 {
        sim.step().unwrap();
        let p = sim.momentum() + sim.medium().momentum();
        max_dev = max_dev.max((p - p0).abs().max_element());
        max_transfer = max_transfer.max((sim.momentum() - p_robot0).length());
    }
    eprintln!(
        "{n} particles: max |ΔP_total| = {max_dev:e} kg·m/s, max |ΔP_robot| = {max_transfer:e}"
    );
    assert!(
        max_transfer > 1e-6,
        "no coupling happened: {max_transfer:e}"
    );
    assert!(
        max_dev < 1e-12,
        "total momentum drifted by {max_dev:e} kg·m/s"
    );
}
