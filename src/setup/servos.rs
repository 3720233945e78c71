//! The scene's servos: one per joint from the URDF limits and the `servo` section, and the
//! warnings for servos the time step does not resolve (continuous) or whose explicit loop is
//! likely unstable (digital).

use super::robot::unknown_joint;
use crate::error::Result;
use crate::robot::{JointKind, RobotModel, Servo, ServoParams};
use crate::scene::{LoadedScene, ServoOverride};

/// One servo per joint: the URDF limits, then `servo`'s settings for every joint, then its
/// per-joint overrides (an unknown joint name is refused).
pub fn servo_params(model: &RobotModel, scene: &LoadedScene) -> Result<Vec<Servo>> {
    let sec = &scene.scene.servo;
    for name in sec.joints.keys() {
        if !model.joints.iter().any(|j| &j.name == name) {
            return Err(unknown_joint(scene, "servo.joints", name, model));
        }
    }
    Ok(model
        .joints
        .iter()
        .map(|j| {
            let mut p = ServoParams::from_joint(j);
            let apply = |p: &mut ServoParams, o: &ServoOverride| {
                if let Some(v) = o.kp {
                    p.kp = v;
                }
                if let Some(v) = o.kd {
                    p.kd = v;
                }
                if let Some(v) = o.max_torque_n_m {
                    p.max_torque = v;
                }
                if let Some(v) = o.max_speed_rad_s {
                    p.max_speed = v;
                }
                if let Some(v) = o.deadband_rad {
                    p.deadband = v;
                }
                if let Some(v) = o.torque_speed_curve {
                    p.torque_speed_curve = v;
                }
                if let Some(v) = o.resolution_rad {
                    p.resolution = v;
                }
                if let Some(v) = o.rate_hz {
                    p.rate_hz = Some(v);
                }
            };
            apply(&mut p, &sec.all());
            if let Some(o) = sec.joints.get(&j.name) {
                apply(&mut p, o);
            }
            Servo::new(p)
        })
        .collect())
}

/// dt·√(kp/I) above which a continuous servo's implicit motor no longer follows its own
/// dynamics: measured on the RFT paper scene (docs/rft.md "Speed"; kp 480 N·m/rad, I ≈
/// 1.3e-5 kg·m² as below), η moves < 1 % up to 12 (dt 2e-3 s), 3–5 % at 18 (3e-3 s) and
/// 20 % at 30 (5e-3 s), with every number finite: the step stays stable and gets wrong.
pub const CONTINUOUS_SERVO_DT_LIMIT: f64 = 15.0;

/// Warnings for continuous servos (rapier's implicit motor) whose time constant √(I/kp)
/// the time step does not resolve: dt·√(kp/I) > [`CONTINUOUS_SERVO_DT_LIMIT`], I estimated as
/// for [`digital_servo_warnings`]. One warning for the robot, naming the worst joint.
pub fn continuous_servo_warnings(model: &RobotModel, servos: &[Servo], dt: f64) -> Vec<String> {
    let mut worst: Option<(f64, &str, f64)> = None;
    for (j, s) in model.joints.iter().zip(servos) {
        if s.params.rate_hz.is_some() || j.kind == JointKind::Prismatic || s.params.kp <= 0.0 {
            continue;
        }
        let inertia = joint_inertia(model, j);
        let ratio = dt * (s.params.kp / inertia).sqrt();
        if ratio > CONTINUOUS_SERVO_DT_LIMIT && worst.is_none_or(|w| ratio > w.0) {
            worst = Some((ratio, &j.name, inertia));
        }
    }
    worst
        .map(|(ratio, name, inertia)| {
            format!(
                "time.dt_s = {dt:e} s does not resolve the servos: on joint '{name}' \
                 dt·√(kp/I) = {ratio:.1} (I ≈ {inertia:.2e} kg·m²), above \
                 {CONTINUOUS_SERVO_DT_LIMIT}, where the RFT paper scene's η is off by 3–20 % \
                 without any instability showing (docs/rft.md \"Speed\"); reduce time.dt_s"
            )
        })
        .into_iter()
        .collect()
}

/// Half the smaller moment of inertia of a joint's two links about their centres of mass
/// along its axis (two free links pinned together have about that).
fn joint_inertia(model: &RobotModel, j: &crate::robot::JointModel) -> f64 {
    let (parent, child) = (&model.links[j.parent], &model.links[j.child]);
    // The axis in the parent's frame for the parent, in the child's (= joint) frame for
    // the child.
    let ap = j.origin.rotation * j.axis;
    0.5 * (ap.dot(parent.inertia * ap)).min(j.axis.dot(child.inertia * j.axis))
}

/// Warnings for digital servos (`servo.rate_hz`) whose explicit loop is likely unstable.
/// With the torque held over the update period T, a joint of effective inertia I needs
/// kd·T/I < 2 and kp·T²/I < 4; I is estimated as half the smaller moment of inertia of the
/// two links about their centres of mass along the axis (two free links pinned together have
/// about that). The torque limit bounds the instability: the joint chatters at ±limit.
pub fn digital_servo_warnings(model: &RobotModel, servos: &[Servo], dt: f64) -> Vec<String> {
    let mut out = Vec::new();
    for (j, s) in model.joints.iter().zip(servos) {
        let Some(hz) = s.params.rate_hz else { continue };
        if j.kind == JointKind::Prismatic {
            continue;
        }
        let inertia = joint_inertia(model, j);
        let period = crate::sim::control_every(Some(hz), dt) as f64 * dt;
        let (p, d) = (
            s.params.kp * period * period / inertia,
            s.params.kd * period / inertia,
        );
        if d > 2.0 || p > 4.0 {
            out.push(format!(
                "servo.rate_hz = {hz} on joint '{}': the explicit loop (kp = {}, kd = {}, \
                 torque held {period:e} s) is likely unstable: kd·T/I = {d:.2} (needs < 2), \
                 kp·T²/I = {p:.2} (needs < 4), I ≈ {inertia:.2e} kg·m²; lower the gains or \
                 raise the rate",
                j.name, s.params.kp, s.params.kd
            ));
        }
    }
    out
}
