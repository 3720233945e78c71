//! A gait in vacuum must not swim: with no external force the robot's linear momentum is
//! conserved, so its centre of mass cannot drift, and with the servos inside their limits the
//! joints follow the wave closely.

use sandswim::scene::LoadedScene;
use std::path::Path;

/// configs/vacuum.toml (dt 1e-5 s, 2 s, 1 Hz, A/λ 0.2), run to the end.
fn run_vacuum(overrides: &[&str]) -> sandswim::output::summary::Summary {
    let set: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let scene = LoadedScene::from_file(Path::new("configs/vacuum.toml"), &set).unwrap();
    let out = tempfile::tempdir().unwrap();
    sandswim::run::run_scene(&scene, out.path(), &Default::default()).unwrap()
}

#[test]
fn gait_in_vacuum_tracks_the_wave_and_does_not_swim() {
    let s = run_vacuum(&[]);
    // Tolerance 1e-3 rad: 0.1 % of the ≈1.09 rad joint amplitude. With velocity feed-forward
    // the PD servo lags only by the step and the small inertial load (measured ≈ 2.5e-5 rad).
    let rms = s.joint_tracking_rms_rad.unwrap();
    assert!(rms < 1e-3, "tracking rms {rms} rad");
    // Tolerance 1e-4 m/s: 0.04 % of the 0.245 m/s wave speed (η < 4e-4). The remaining drift
    // is the multibody integrator's O(dt) position error (measured 1.5e-5 m/s at dt 1e-5,
    // 3.1e-5 at 2e-5); momentum itself is kept exact by the projection.
    let v = s.forward_speed_m_s.unwrap();
    let lat = s.lateral_speed_m_s.unwrap();
    assert!(
        v.hypot(lat) < 1e-4,
        "COM drift {v} m/s forward, {lat} m/s lateral"
    );
    assert_eq!(s.cycles_measured, 1);
}

#[test]
fn without_projection_rapier_drift_is_first_order_in_dt() {
    // The reason the projection exists: without it the drift is O(dt) and at dt 2e-5 s
    // already above the 1e-4 m/s bound (measured 2.3e-4 m/s); halving dt halves it.
    let coarse = run_vacuum(&["robot.momentum_projection=false", "time.dt_s=4e-5"]);
    let fine = run_vacuum(&["robot.momentum_projection=false", "time.dt_s=2e-5"]);
    let (vc, vf) = (
        coarse.forward_speed_m_s.unwrap().abs(),
        fine.forward_speed_m_s.unwrap().abs(),
    );
    let ratio = vc / vf;
    // First order: ratio 2; ±30 % allows the second-order terms at these steps.
    assert!(
        (1.4..2.6).contains(&ratio),
        "drift {vc} vs {vf}: ratio {ratio}"
    );
}
