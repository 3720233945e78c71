//! Where methods fail (`sandswim stability`), as facts with their tolerances.
//!
//! DEM (`study::stability::dem`, t_c = Hertz collision time at the characteristic 1 m/s):
//! * the watchdog reports its stable limit ≈ 0.50·t_c (velocity Verlet at the peak Hertz
//!   stiffness); an elastic gas (216 spheres, impacts ≲ 0.9 m/s, below the characteristic
//!   speed) runs 20 000 steps at 0.9× that limit without a trip, and is stopped, with a message
//!   naming the limit and the fix, at 1.05×. The bracket is not tighter because a gas stepped
//!   near the limit gains energy (11 % at 0.9×), so its impacts speed up and the real limit
//!   drifts down by a few per cent;
//! * below the accuracy limit (t_c/10) the gas's energy error is second order in dt
//!   (symplectic Verlet): quadrupling dt from t_c/50 to t_c/12.5 multiplies it by 16 within a
//!   factor 2 (measured ×17), and it stays under 1e-4 at the default dt;
//! * a binary collision's restitution error against the finest dt grows from < 0.1 % at the
//!   default dt to > 1 % at 0.2·t_c, and the collision *gains* energy (e > 1) above the limit.

use sandswim::medium::dem::DtInfo;
use sandswim::study::stability::dem::{elastic_gas, restitution, run_gas};

const SPEED: f64 = 0.5;

fn info() -> DtInfo {
    elastic_gas(None, SPEED).unwrap().dt_info()
}

#[test]
fn stable_limit_is_half_the_collision_time_for_any_particles() {
    // t_c and 2/ω_max both scale as (m/k)^(2/5)·v^(−1/5), so their ratio is a pure number of
    // the Hertz law, 0.4963 (from the formulas), for any mass, hardness and speed.
    for (m, k, v) in [(1.165e-4, 2e5, 1.0), (1e-3, 1e6, 0.1), (2e-6, 5e4, 3.0)] {
        let i = DtInfo::new(m, k, v);
        assert!(
            (i.stable_limit / i.t_c - 0.4963).abs() < 1e-3,
            "{}",
            i.stable_limit / i.t_c
        );
        assert!((i.accuracy_limit / i.t_c - 0.1).abs() < 1e-12);
        assert!((i.default_dt / i.t_c - 0.02).abs() < 1e-12);
    }
}

#[test]
fn watchdog_trips_above_the_limit_it_reports_and_not_below() {
    let i = info();
    assert!(
        (i.stable_limit / i.t_c - 0.496).abs() < 0.005,
        "{}",
        i.stable_limit / i.t_c
    );
    let below = run_gas(0.9 * i.stable_limit, SPEED, 20_000, 500).unwrap();
    assert!(
        below.tripped.is_none(),
        "tripped at 0.9× the reported limit: {:?}",
        below.tripped
    );
    let above = run_gas(1.05 * i.stable_limit, SPEED, 20_000, 500).unwrap();
    let (step, msg) = above
        .tripped
        .expect("1.05× the reported limit must be stopped by the watchdog");
    eprintln!("tripped at step {step}: {msg}");
    assert!(
        msg.contains(&format!("stable limit ≈ {:.2e} s", i.stable_limit)),
        "{msg}"
    );
    assert!(msg.contains("use dt ≤"), "{msg}");
    // The step named in the message is where the run stopped.
    assert!(msg.contains(&format!("step {step}")), "{msg}");
    // The message for the band between the accuracy and the stable limit says which it is.
    let mid = i.advice(0.3 * i.t_c);
    assert!(
        mid.contains("below the stable limit") && mid.contains("accuracy"),
        "{mid}"
    );
}

#[test]
fn gas_energy_error_is_second_order_in_dt_below_the_accuracy_limit() {
    let i = info();
    let e1 = run_gas(i.t_c / 50.0, SPEED, 4000, 50).unwrap();
    let e4 = run_gas(i.t_c / 12.5, SPEED, 1000, 50).unwrap();
    assert!(e1.tripped.is_none() && e4.tripped.is_none());
    let ratio = e4.energy_error / e1.energy_error;
    eprintln!(
        "energy error {:.3e} → {:.3e}: ×{ratio:.1}",
        e1.energy_error, e4.energy_error
    );
    assert!(e1.energy_error < 1e-4, "{}", e1.energy_error);
    assert!((8.0..32.0).contains(&ratio), "×{ratio}, expected ≈ 16");
}

#[test]
fn restitution_error_grows_with_dt_and_energy_is_gained_above_the_limit() {
    let i = info();
    let e_ref = restitution(i.t_c / 1000.0, 1.0).unwrap().unwrap();
    let err = |r: f64| (restitution(r * i.t_c, 1.0).unwrap().unwrap() / e_ref - 1.0).abs();
    let (fine, coarse) = (err(0.02), err(0.2));
    eprintln!("e_ref {e_ref:.5}; error at t_c/50 {fine:.2e}, at t_c/5 {coarse:.2e}");
    assert!(fine < 1e-3 && coarse > 1e-2, "{fine} {coarse}");
    let e = restitution(1.2 * i.stable_limit, 1.0).unwrap().unwrap();
    assert!(
        e > 1.0,
        "e = {e} above the stable limit: an explicit step adds energy"
    );
}

// Servos, in vacuum (configs/vacuum.toml: servos at 7.5 rad/s, 2.9 N·m; the wave A/λ = 0.2
// needs θ₀ = 1.094 rad, i.e. 2π·f·θ₀ = 6.87 rad/s of joint speed at 1 Hz).

use sandswim::study::stability::servo::{gains, saturation, ServoMapSpec};
use sandswim::study::sweep::SweepOptions;
use std::path::Path;

fn spec(set: &[&str]) -> ServoMapSpec<'static> {
    ServoMapSpec {
        scene: Path::new("configs/vacuum.toml"),
        set: set.iter().map(|s| s.to_string()).collect(),
        threshold_rad: 0.05,
    }
}

fn rms(p: &sandswim::study::stability::servo::ServoPoint) -> f64 {
    p.run.f("joint_tracking_rms_rad").unwrap()
}

/// Tracking holds while the wave's joint speed is below the servo's limit and collapses (by
/// more than two orders of magnitude, past the 0.05 rad threshold) once it is above: at
/// A/λ = 0.2, 0.8 Hz demands 5.5 rad/s (< 7.5; measured 3.5e-5 rad) and 1.5 Hz 10.3 rad/s
/// (measured 0.17 rad). Torque never limits in vacuum (mean |τ| ≪ 2.9 N·m).
#[test]
fn tracking_collapses_when_the_wave_outruns_the_servo_speed_limit() {
    let dir = tempfile::tempdir().unwrap();
    let s = spec(&[
        "time.duration_s=2.0",
        "controller.ramp_s=0.5",
        "time.dt_s=5e-5",
    ]);
    let pts = saturation(
        &s,
        &[0.8, 1.5],
        &[0.2],
        dir.path(),
        &SweepOptions::default(),
    )
    .unwrap();
    let (slow, fast) = (&pts[0], &pts[1]);
    assert!(slow.run.completed && fast.run.completed);
    assert!(rms(slow) < 1e-3 && !slow.collapsed, "0.8 Hz: {}", rms(slow));
    assert!(rms(fast) > 0.05 && fast.collapsed, "1.5 Hz: {}", rms(fast));
    for p in &pts {
        assert!(
            p.run.f("mean_abs_torque_n_m").unwrap() < 0.5,
            "torque stays far from 2.9"
        );
    }
    assert!(dir.path().join("servo-saturation.csv").is_file());
    let svg = std::fs::read_to_string(dir.path().join("servo-saturation.svg")).unwrap();
    assert!(svg.contains("servo speed limit 7.5"), "the limit is marked");
}

/// rapier's motor is implicit: no gain × dt makes it unstable (kp = 4.8e7 N·m/rad at
/// dt = 3e-3 s, ω·dt ≫ 2 for any link inertia here, still tracks to 3.3e-3 rad), and at a
/// stiff gain the tracking error is a one-step lag, proportional to dt: ×10 in dt gives ×10
/// within 30 % (measured ×11).
#[test]
fn implicit_servo_is_stable_at_any_gain_and_lags_one_step() {
    let dir = tempfile::tempdir().unwrap();
    let s = spec(&["time.duration_s=1.5"]);
    let pts = gains(
        &s,
        &[4.8e4, 4.8e7],
        &[1e-4, 1e-3, 3e-3],
        dir.path(),
        &SweepOptions::default(),
    )
    .unwrap();
    for p in &pts {
        assert!(p.run.completed, "kp {} dt {}: {}", p.a, p.b, p.run.error);
        assert!(rms(p) < 0.01, "kp {} dt {}: {}", p.a, p.b, rms(p));
    }
    let ratio = rms(&pts[1]) / rms(&pts[0]);
    assert!((7.0..13.0).contains(&ratio), "×{ratio}");
}

/// `stability media`: two media given as override sets, one axis; the divergence column is
/// (η − η_ref)/|η_ref| of the two runs at the same axis value (checked against their
/// summaries), and a study naming a medium that does not exist is refused before running.
#[test]
fn media_divergence_is_computed_from_the_two_runs() {
    use sandswim::study::stability::media;
    let dir = tempfile::tempdir().unwrap();
    let base = std::env::current_dir().unwrap().join("configs/floor.toml");
    let study = |only: &str| {
        format!(
            r#"base = "{}"
set = ["time.duration_s=0.55", "time.dt_s=5e-5", "controller.ramp_s=0.05"]
[[media]]
name = "floor"
[[media]]
name = "slippery"
set = ['medium={{ kind = "floor", mu = 0.05 }}']
[[axes]]
name = "f"
values = [4.0, 5.0]
set = ["controller.frequency_hz={{x}}"]
{only}
"#,
            base.display().to_string().replace('\\', "/")
        )
    };
    let p = dir.path().join("m.toml");
    std::fs::write(&p, study("")).unwrap();
    let out = dir.path().join("out");
    let pts = media::run(&p, &out, &SweepOptions::default()).unwrap();
    assert_eq!(pts.len(), 4);
    for x in [4.0, 5.0] {
        let at = |m: &str| pts.iter().find(|q| q.x == x && q.medium == m).unwrap();
        let (r, o) = (at("floor"), at("slippery"));
        assert!(r.completed && o.completed);
        assert_eq!(r.divergence, Some(0.0));
        let (e, er) = (o.eta.unwrap(), r.eta.unwrap());
        assert!((o.divergence.unwrap() - (e - er) / er.abs()).abs() < 1e-12);
    }
    assert!(out.join("media.csv").is_file() && out.join("media-f.svg").is_file());
    std::fs::write(&p, study("[axes.only]\nrft = [\"x.y={x}\"]")).unwrap();
    match media::run(&p, &dir.path().join("bad"), &SweepOptions::default()) {
        Err(sandswim::Error::Input(m)) => assert!(m.contains("axes[0].only.rft"), "{m}"),
        other => panic!("{other:?}"),
    }
}
