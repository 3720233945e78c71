//! Impulse–momentum theorem for the whole multibody: a constant external force F on one link
//! for a time T changes the velocity of the centre of mass by F·T/M, whatever the joints do.

use sandswim::math::Vector;
use sandswim::scene::LoadedScene;

const SCENE: &str = r#"
gravity_m_s2 = [0.0, 0.0, 0.0]
[robot]
urdf = "builtin:sandfish7"
[servo]
max_speed_rad_s = 7.5
[controller]
kind = "wave"
frequency_hz = 1.0
joint_amplitude_rad = 0.5
ramp_s = 0.1
[medium]
kind = "vacuum"
[time]
duration_s = 1.0
dt_s = 1e-5
"#;

fn com_velocity_change(projection: bool) -> (Vector, Vector) {
    let set = vec![format!("robot.momentum_projection={projection}")];
    let scene = LoadedScene::from_str(SCENE, "impulse", None, &set).unwrap();
    let mut sim = sandswim::setup::build(&scene).unwrap().sim;
    let m = sim.total_mass();
    let force = Vector::new(0.3, -0.2, 0.1);
    // 0.2 s of force on the tail link (index 6) while the body waves.
    let steps = 20_000;
    let p0 = sim.momentum();
    sim.set_probe_force(6, force);
    for _ in 0..steps {
        sim.step().unwrap();
    }
    let dv = (sim.momentum() - p0) / m;
    (dv, force * (steps as f64 * sim.dt()) / m)
}

#[test]
fn constant_force_changes_com_velocity_by_f_t_over_m() {
    // 0.1 % tolerance (the issue's bound). With the projection the momentum change is the
    // applied impulse to rounding; without it rapier's O(dt) drift (≈1e-4 m/s/s here) must
    // still stay inside 0.1 % of F·T/M ≈ 0.1 m/s.
    for projection in [true, false] {
        let (dv, expected) = com_velocity_change(projection);
        let err = (dv - expected).length() / expected.length();
        assert!(
            err < 1e-3,
            "projection {projection}: Δv {dv:?} vs F·T/M {expected:?} (rel {err:e})"
        );
    }
}
