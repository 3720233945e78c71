//! The servo model bites: when the gait asks for more joint speed or torque than the servo
//! has, the joints follow the clamped command, not the requested one; the torque–speed
//! curve, the deadband, position quantisation and a digital loop rate each show in tracking.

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

/// Rms tracking error over t ≥ 0.4 s, mean |servo torque|, the set-up warnings, for a scene.
fn run_scene(text: &str, overrides: &[&str]) -> (f64, f64, Vec<String>) {
    let set: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let scene = LoadedScene::from_str(text, "servo", None, &set).unwrap();
    let setup = sandswim::setup::build(&scene).unwrap();
    let mut sim = setup.sim;
    let end = scene.scene.time.duration_s;
    let (mut sq, mut n, mut tau) = (0.0, 0.0, 0.0);
    while sim.time() < end - 1e-9 {
        sim.step().unwrap();
        if sim.time() < 0.4 {
            continue;
        }
        let j = sim.joints();
        for k in 0..j.positions.len() {
            sq += (j.targets[k].position - j.positions[k]).powi(2);
            tau += j.torques[k].abs();
            n += 1.0;
        }
    }
    ((sq / n).sqrt(), tau / n, setup.warnings)
}

const FLOOR: &str = r#"
[robot]
urdf = "builtin:sandfish7"
position_m = [0.0, 0.0, 0.02]
[servo]
max_torque_n_m = 0.15
[controller]
kind = "wave"
frequency_hz = 2.0
joint_amplitude_rad = 0.3
ramp_s = 0.3
[medium]
kind = "floor"
mu = 0.27
[time]
duration_s = 1.5
dt_s = 5e-5
"#;

#[test]
fn torque_speed_curve_shows_in_tracking_at_high_frequency() {
    // On the floor the friction load (≈ 0.05 N·m per joint, in phase with the joint speed) is
    // what the servo must push against at peak speed. With a 0.15 N·m stall torque the curve
    // leaves 0.15·(1 − ω/6.2) N·m: enough up to ω ≈ 4 rad/s. A ±0.3 rad wave peaks at
    // 2πf·0.3 = 3.8 rad/s at 2 Hz (tracks as with a flat limit) and 5.7 rad/s at 3 Hz
    // (below the 6.2 rad/s rate limit, but above what the curve can drive against the load).
    // Measured: 2 Hz 2.04e-4 rad with and without the curve; 3 Hz 4.4e-2 rad with it,
    // 2.9e-4 rad without.
    let (slow, _, _) = run_scene(FLOOR, &[]);
    let (fast, _, _) = run_scene(FLOOR, &["controller.frequency_hz=3.0"]);
    let (fast_flat, _, _) = run_scene(
        FLOOR,
        &[
            "controller.frequency_hz=3.0",
            "servo.torque_speed_curve=false",
        ],
    );
    eprintln!("tracking rms: 2 Hz {slow:.3e}, 3 Hz {fast:.3e}, 3 Hz flat limit {fast_flat:.3e}");
    assert!(slow < 1e-3 && fast_flat < 1e-3, "{slow} {fast_flat}");
    assert!(
        fast > 10.0 * fast_flat && fast > 1e-2,
        "{fast} vs {fast_flat}"
    );
}

const VACUUM: &str = r#"
gravity_m_s2 = [0.0, 0.0, 0.0]
[robot]
urdf = "builtin:sandfish7"
[controller]
kind = "wave"
frequency_hz = 1.0
joint_amplitude_rad = 0.8
ramp_s = 0.3
[medium]
kind = "vacuum"
[time]
duration_s = 1.2
dt_s = 1e-5
"#;

#[test]
fn position_quantisation_costs_tracking_within_its_step() {
    // With the default gains one step of 0.29° (1024 steps over 300°) is worth kp·q = 2.4 N·m,
    // the whole stall torque: the P term acts in quanta and the torque chatters (mean |τ|
    // grows ≈ 3×, measured 0.008 → 0.023 N·m), while the D term with velocity feed-forward
    // keeps the joint on the target's velocity. The tracking error stays far below a step:
    // measured 2.1e-5 rad exact, 2.7e-5 at 0.29°, 8.0e-5 at 0.02 rad.
    let (exact, tau_exact, _) = run_scene(VACUUM, &[]);
    let (q29, tau_q29, _) = run_scene(VACUUM, &["servo.resolution_rad=0.00506"]);
    let (q2, _, _) = run_scene(VACUUM, &["servo.resolution_rad=0.02"]);
    eprintln!(
        "tracking rms: exact {exact:.3e} rad, 0.29° {q29:.3e}, 0.02 rad {q2:.3e}; \
         mean |τ| {tau_exact:.4} → {tau_q29:.4} N·m"
    );
    assert!(exact < q29 && q29 < q2, "{exact} {q29} {q2}");
    assert!(q2 > 3.0 * exact && q2 < 0.02 / 2.0, "{q2}");
    assert!(tau_q29 > 2.0 * tau_exact, "{tau_q29} vs {tau_exact}");
}

#[test]
fn a_digital_servo_tracks_when_its_loop_is_fast_enough_and_chatters_when_not() {
    // kd = 0.3 N·m·s/rad: at 20 kHz (T = 5e-5 s, kd·T/I ≈ 1.15 with I ≈ 1.3e-5 kg·m²) the
    // held-torque loop tracks like the continuous servo (measured 1.627e-5 vs 1.637e-5 rad);
    // at 5 kHz (kd·T/I ≈ 4.6 > 2) the explicit loop is unstable, bounded by the torque limit:
    // the joints chatter at ±stall torque (measured mean |τ| 2.38 N·m, rms 8.6e-3 rad) and
    // the set-up warns.
    let (cont, _, _) = run_scene(VACUUM, &["servo.kd=0.3"]);
    let (fast, _, w_fast) = run_scene(VACUUM, &["servo.kd=0.3", "servo.rate_hz=20000"]);
    let (slow, tau_slow, w_slow) = run_scene(VACUUM, &["servo.kd=0.3", "servo.rate_hz=5000"]);
    eprintln!("tracking rms: continuous {cont:.3e}, 20 kHz {fast:.3e}, 5 kHz {slow:.3e}");
    assert!(w_fast.is_empty(), "{w_fast:?}");
    assert!((fast - cont).abs() < 0.2 * cont, "{fast} vs {cont}");
    assert!(slow > 100.0 * cont && tau_slow > 2.0, "{slow} {tau_slow}");
    assert!(
        w_slow.len() == 6 && w_slow[0].contains("servo.rate_hz = 5000"),
        "{w_slow:?}"
    );
}

#[test]
fn bad_servo_values_are_refused_naming_the_field() {
    for (set, field) in [
        ("servo.rate_hz=0", "servo.rate_hz = 0"),
        ("servo.resolution_rad=-0.1", "servo.resolution_rad = -0.1"),
        ("servo.joints.j2.rate_hz=-5", "servo.joints.j2.rate_hz = -5"),
        ("servo.torque_speed_curve=3", "torque_speed_curve"),
    ] {
        let err = LoadedScene::from_str(VACUUM, "bad-servo", None, &[set.to_string()])
            .err()
            .unwrap_or_else(|| panic!("{set} accepted"))
            .to_string();
        assert!(err.contains(field), "{set}: {err}");
    }
}
