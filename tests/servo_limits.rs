//! The servo limits bite: when the gait asks for more joint speed or torque than the servo
//! has, the joints follow the clamped command, not the requested one.

use sandswim::scene::LoadedScene;

const SCENE: &str = r#"
gravity_m_s2 = [0.0, 0.0, 0.0]
[robot]
urdf = "builtin:sandfish7"
[controller]
kind = "wave"
frequency_hz = 1.0
amplitude_over_wavelength = 0.2
ramp_s = 0.2
[medium]
kind = "vacuum"
[time]
duration_s = 1.2
dt_s = 1e-5
"#;

/// Peak |joint velocity|, peak |servo torque|, peak |requested velocity| and rms tracking
/// error over t ≥ 0.4 s.
fn run(overrides: &[&str]) -> (f64, f64, f64, f64) {
    let set: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let scene = LoadedScene::from_str(SCENE, "servo-limits", None, &set).unwrap();
    let mut sim = sandswim::setup::build(&scene).unwrap().sim;
    let (mut vmax, mut tmax, mut vreq, mut sq, mut n) = (0.0f64, 0.0f64, 0.0f64, 0.0, 0.0);
    while sim.time() < 1.2 {
        sim.step().unwrap();
        if sim.time() < 0.4 {
            continue;
        }
        let j = sim.joints();
        for k in 0..j.positions.len() {
            vmax = vmax.max(j.velocities[k].abs());
            tmax = tmax.max(j.torques[k].abs());
            vreq = vreq.max(j.targets[k].velocity.abs());
            sq += (j.targets[k].position - j.positions[k]).powi(2);
            n += 1.0;
        }
    }
    (vmax, tmax, vreq, (sq / n).sqrt())
}

#[test]
fn speed_limit_caps_joint_speed_below_the_wave_demand() {
    // At the URDF's 6.2 rad/s (6 V rating) the wave's 2π·f·θ₀ ≈ 6.9 rad/s is out of reach.
    let (vmax, _, vreq, rms) = run(&[]);
    assert!(vreq > 6.5, "the wave asks {vreq} rad/s");
    // Joint speed stays near the limit: the set point never moves faster than 6.2 rad/s, but
    // the joint lags it and the PD's catch-up overshoots by a few % (measured 4.2 %); 6 % bounds
    // that while an unclipped wave (6.9 rad/s, +11 %) would fail.
    assert!(
        vmax < 6.2 * 1.06,
        "joint speed {vmax} rad/s above the 6.2 rad/s limit"
    );
    // Clipping the sine's peak speed by 10 % leaves a lag of order (6.9 − 6.2)/6.9 × θ₀ / few:
    // far above the 2.5e-5 rad of the unclipped servo.
    assert!(rms > 5e-3, "tracking rms {rms} rad: the limit did not bite");
    // Raising the limit to the 7.4 V rating restores tracking.
    let (_, _, _, rms_free) = run(&["servo.max_speed_rad_s=7.5"]);
    assert!(rms_free < 1e-3, "tracking rms with 7.5 rad/s: {rms_free}");
}

#[test]
fn torque_limit_caps_torque_and_tracking_collapses() {
    // 2 mN·m cannot accelerate the segments through a ±1 rad wave at 1 Hz (the free-space
    // wave needs ≈0.01–0.1 N·m per joint, rapier-notes.md).
    let (_, tmax, _, rms) = run(&["servo.max_speed_rad_s=7.5", "servo.max_torque_n_m=0.002"]);
    assert!(
        tmax <= 0.002 + 1e-12,
        "reported torque {tmax} above the limit"
    );
    assert!(
        rms > 0.05,
        "tracking rms {rms} rad: the torque limit did not bite"
    );
}

#[test]
fn deadband_leaves_errors_below_it_uncorrected() {
    // A 0.02 rad deadband: errors inside it go uncorrected by the P term (the D term still
    // tracks the feed-forward velocity, so they drift slowly): tracking rms grows well above
    // the servo's own ≈5.6e-5 rad (measured 9.8e-4 rad) but stays below the deadband.
    let base = ["servo.max_speed_rad_s=7.5", "time.dt_s=5e-5"];
    let (_, _, _, rms0) = run(&base);
    let mut db = base.to_vec();
    db.push("servo.deadband_rad=0.02");
    let (_, _, _, rms_db) = run(&db);
    eprintln!("rms without deadband {rms0}, with 0.02 rad {rms_db}");
    assert!(rms0 < 1e-4, "{rms0}");
    assert!(
        rms_db > 5.0 * rms0 && rms_db < 0.02,
        "tracking rms {rms_db} rad"
    );
}
