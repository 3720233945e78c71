//! The servo's torque–speed curve, measured on the joint: a 1 kg arm on a continuous joint of
//! a 1e5 kg base (effectively fixed; the base's inertia changes the arm's effective inertia by
//! < 1e-8), in zero gravity and vacuum, driven hard by a target speed above its no-load speed. The torque the joint
//! really got is I·Δω/Δt (I the arm's moment of inertia about the axis: nothing else acts on
//! it), compared with the curve τ_s·(1 − ω/ω₀) while driving and −τ_s while braking; and the
//! speed follows the curve's solution ω = ω₀(1 − e^(−t/T)), T = I·ω₀/τ_s.

use sandswim::control::JointTarget;
use sandswim::scene::LoadedScene;
use sandswim::sim::Simulation;

const STALL: f64 = 2.4;
const NO_LOAD: f64 = 6.2;
const DT: f64 = 1e-5;
/// Arm: 1 kg, COM 0.05 m from the axis, I_zz about its COM 1e-2 kg·m².
const INERTIA: f64 = 1e-2 + 1.0 * 0.05 * 0.05;

const URDF: &str = r#"<robot name="arm">
  <link name="base"><inertial><mass value="100000"/>
    <inertia ixx="1e5" iyy="1e5" izz="1e5" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="arm"><inertial><origin xyz="0.05 0 0"/><mass value="1"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0.05 0 0"/><geometry><box size="0.1 0.02 0.02"/></geometry>
    </collision></link>
  <joint name="j" type="continuous"><parent link="base"/><child link="arm"/>
    <origin xyz="0.1 0 0"/><axis xyz="0 0 1"/><limit effort="2.4" velocity="6.2"/></joint>
</robot>"#;

fn sim(dir: &std::path::Path, servo: &str) -> Simulation {
    let urdf = dir.join("arm.urdf");
    std::fs::write(&urdf, URDF).unwrap();
    let text = format!(
        r#"gravity_m_s2 = [0.0, 0.0, 0.0]
robot = {{ urdf = "{}" }}
servo = {{ {servo} }}
controller = {{ kind = "wave", frequency_hz = 1.0, joint_amplitude_rad = 0.0 }}
medium = {{ kind = "vacuum" }}
time = {{ duration_s = 1.0, dt_s = {DT:e} }}
"#,
        urdf.display()
    );
    let scene = LoadedScene::from_str(&text, "torque-speed", None, &[]).unwrap();
    sandswim::setup::build(&scene).unwrap().sim
}

/// Steps `n` times with a target velocity of `velocity` (clamped by the servo to ±ω₀; with
/// kp = 0 the servo is a velocity servo: kd·(±ω₀ − ω) exceeds the curve's limit
/// (τ_s/ω₀)·(ω₀ − ω) at every speed because kd = 4.8 > τ_s/ω₀ = 0.39 N·m·s/rad, so the limit
/// always applies); per step (ω at the start, reported torque, torque measured as
/// I·(ω_next − ω)/dt from the joint speeds at the starts of consecutive steps).
fn drive(sim: &mut Simulation, velocity: f64, n: usize) -> Vec<(f64, f64, f64)> {
    sim.set_targets(&[JointTarget {
        position: 0.0,
        velocity,
        torque: None,
    }])
    .unwrap();
    let mut raw = Vec::with_capacity(n + 1);
    for _ in 0..=n {
        sim.step().unwrap();
        let j = sim.joints();
        raw.push((j.velocities[0], j.torques[0]));
    }
    raw.windows(2)
        .map(|w| (w[0].0, w[0].1, INERTIA * (w[1].0 - w[0].0) / DT))
        .collect()
}

#[test]
fn driving_torque_falls_linearly_with_speed_and_braking_keeps_stall_torque() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = sim(dir.path(), "kp = 0.0");
    // Driving: 0.1 s ≈ 3 time constants (T = I·ω₀/τ_s = 32 ms).
    let drive_steps = drive(&mut s, 100.0, 10_000);
    let tc = INERTIA * NO_LOAD / STALL;
    let mut worst: f64 = 0.0;
    for (k, &(w, tau, meas)) in drive_steps.iter().enumerate() {
        let curve = STALL * (1.0 - w / NO_LOAD);
        assert!(
            (tau - curve).abs() < 1e-9,
            "step {k}: reported {tau}, curve {curve}"
        );
        worst = worst.max((meas - curve).abs());
        if k == (tc / DT).round() as usize {
            // ω(T) = ω₀(1 − 1/e); explicit Euler at dt/T = 3e-4 is within 1e-3 relative.
            let expect = NO_LOAD * (1.0 - (-1.0f64).exp());
            assert!(
                (w - expect).abs() < 1e-3 * expect,
                "ω(T) = {w}, analytic {expect}"
            );
        }
    }
    eprintln!("driving: max |I·α − τ_s(1 − ω/ω₀)| = {worst:.3e} N·m");
    // rapier applies the max force we set exactly (impulse = max_force·dt): agreement to
    // the base's recoil (1e-7) and rounding of the velocity difference (1e-5 of the stall
    // torque).
    assert!(
        worst < 1e-5 * STALL,
        "achieved torque off the curve by {worst} N·m"
    );

    // Braking: reverse the target at ≈ 0.95 ω₀. While ω > 0 the torque is the full −τ_s.
    let brake = drive(&mut s, -100.0, 6_000);
    let mut braked = 0;
    let mut worst: f64 = 0.0;
    for &(w, tau, meas) in &brake {
        if w > 1e-3 {
            braked += 1;
            assert!(
                (tau + STALL).abs() < 1e-9,
                "braking at ω = {w}: torque {tau}"
            );
            worst = worst.max((meas + STALL).abs());
        } else if w < -1e-3 {
            // Driving backwards: the curve again, mirrored.
            let curve = -STALL * (1.0 - w.abs() / NO_LOAD);
            worst = worst.max((meas - curve).abs());
        }
    }
    eprintln!("braking over {braked} steps: max error {worst:.3e} N·m");
    // Braking from 0.95 ω₀ at τ_s takes 0.95·I·ω₀/τ_s ≈ 31 ms = 3100 steps.
    assert!(braked > 2_500, "{braked}");
    assert!(worst < 1e-5 * STALL, "{worst}");
}

#[test]
fn without_the_curve_the_servo_keeps_stall_torque_up_to_the_speed_limit() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = sim(dir.path(), "kp = 0.0, torque_speed_curve = false");
    let steps = drive(&mut s, 100.0, 2_000);
    // Flat limit: α = τ_s/I until the speed limit; ω(20 ms) = τ_s·t/I = 3.84 rad/s.
    for &(w, _, meas) in &steps {
        if w < 3.0 {
            assert!((meas - STALL).abs() < 1e-5 * STALL, "ω {w}: torque {meas}");
        }
    }
}

#[test]
fn a_digital_servo_holds_its_torque_between_updates() {
    // 1 kHz loop (kd·T/I = 0.38 < 2: stable): the torque is evaluated every 100 steps from the state then and held; the
    // arm gets exactly the held torque (an explicit joint couple), so I·α equals the reported
    // torque at every step and changes only at updates.
    let dir = tempfile::tempdir().unwrap();
    let mut s = sim(dir.path(), "kp = 0.0, rate_hz = 1000");
    let steps = drive(&mut s, 100.0, 5_000);
    let mut last_update_w = 0.0;
    for (k, &(w, tau, meas)) in steps.iter().enumerate() {
        if k % 100 == 0 {
            last_update_w = w;
        }
        assert!(
            (meas - tau).abs() < 1e-5 * STALL,
            "step {k}: I·α {meas}, held {tau}"
        );
        let curve = STALL * (1.0 - last_update_w / NO_LOAD);
        assert!(
            (tau - curve).abs() < 1e-9,
            "step {k}: held {tau}, curve at update {curve}"
        );
    }
    // Still the curve's exponential approach, delayed by at most one hold: at 50 ms
    // (1.55 T) the speed is within 5 % of the continuous ω₀(1 − e^(−1.55)).
    let w = steps.last().unwrap().0;
    let tc = INERTIA * NO_LOAD / STALL;
    let expect = NO_LOAD * (1.0 - (-0.05 / tc).exp());
    assert!((w - expect).abs() < 0.05 * expect, "{w} vs {expect}");
}
