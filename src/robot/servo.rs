//! Servo model: PD position control with velocity feed-forward, a torque limit and a speed
//! limit, in physical units.
//!
//! The controller's target is first rate-limited to the servo's no-load speed (a real servo
//! cannot move its set point faster), then handed to rapier's force-based motor, which applies
//! τ = kp·(θ* − θ) + kd·(θ̇* − θ̇) clamped to ±τ_max implicitly within the step. rapier cannot
//! report the torque it applied, so `pd_torque` evaluates the same law explicitly at the start
//! of the step for the outputs.
//!
//! An optional **deadband** db, evaluated on the joint angle at the start of the step:
//! position errors |e| ≤ db give no proportional torque, larger ones act as e − sign(e)·db
//! (the P set point handed to rapier is moved accordingly); the D term is unchanged.

use super::model::JointModel;
use serde::{Deserialize, Serialize};

/// Servo parameters of one joint.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ServoParams {
    /// Proportional gain (N·m/rad).
    pub kp: f64,
    /// Derivative gain (N·m·s/rad).
    pub kd: f64,
    /// Torque limit (N·m).
    pub max_torque: f64,
    /// Speed limit of the set point (rad/s): the servo's no-load speed.
    pub max_speed: f64,
    /// Deadband of the position error (rad); 0 = none.
    #[serde(default)]
    pub deadband: f64,
}

/// Position error at which the default proportional gain reaches the torque limit (rad).
pub const DEFAULT_SATURATION_ERROR_RAD: f64 = 0.005;
/// Damping time constant kd/kp of the default gains (s).
pub const DEFAULT_DAMPING_TIME_S: f64 = 0.01;

impl ServoParams {
    /// Defaults from the URDF `<limit effort velocity>`: the torque limit is reached at a
    /// position error of `DEFAULT_SATURATION_ERROR_RAD` (a stiff hobby servo), kd = kp·0.01 s.
    /// For the paper's 2.4 N·m servo this gives kp = 480 N·m/rad, kd = 4.8 N·m·s/rad.
    pub fn from_joint(j: &JointModel) -> Self {
        let kp = j.effort / DEFAULT_SATURATION_ERROR_RAD;
        ServoParams {
            kp,
            kd: kp * DEFAULT_DAMPING_TIME_S,
            max_torque: j.effort,
            max_speed: j.velocity,
            deadband: 0.0,
        }
    }
}

/// Run-time state of one servo.
#[derive(Clone, Copy, Debug)]
pub struct Servo {
    pub params: ServoParams,
    /// The rate-limited set point of the last step (rad).
    set_point: Option<f64>,
}

/// What the servo commands this step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ServoCommand {
    /// Rate-limited set point (rad).
    pub position: f64,
    /// Feed-forward velocity (rad/s), consistent with the rate limit.
    pub velocity: f64,
}

impl Servo {
    pub fn new(params: ServoParams) -> Self {
        Servo {
            params,
            set_point: None,
        }
    }

    /// Moves the set point toward the controller's `target` by at most `max_speed·dt`.
    pub fn command(&mut self, target: f64, target_velocity: f64, dt: f64) -> ServoCommand {
        let vmax = self.params.max_speed;
        let previous = self.set_point.unwrap_or(target);
        let max_step = vmax * dt;
        let position = previous + (target - previous).clamp(-max_step, max_step);
        let limited = (target - position).abs() > 1e-15;
        let velocity = if limited {
            (position - previous) / dt
        } else {
            target_velocity.clamp(-vmax, vmax)
        };
        self.set_point = Some(position);
        ServoCommand { position, velocity }
    }

    /// The P set point after the deadband: `angle` inside it, else `set_point` moved toward
    /// `angle` by the deadband.
    pub fn p_set_point(&self, set_point: f64, angle: f64) -> f64 {
        let db = self.params.deadband;
        let e = set_point - angle;
        if db <= 0.0 {
            set_point
        } else if e.abs() <= db {
            angle
        } else {
            set_point - db * e.signum()
        }
    }

    /// The PD law's torque for the given command and joint state (after the deadband),
    /// clamped to the limit.
    pub fn pd_torque(&self, cmd: &ServoCommand, angle: f64, velocity: f64) -> f64 {
        let p = &self.params;
        (p.kp * (self.p_set_point(cmd.position, angle) - angle) + p.kd * (cmd.velocity - velocity))
            .clamp(-p.max_torque, p.max_torque)
    }

    /// Restores the set point (a checkpoint's).
    pub fn set_set_point(&mut self, set_point: Option<f64>) {
        self.set_point = set_point;
    }

    /// The set point after the last command, if any.
    pub fn set_point(&self) -> Option<f64> {
        self.set_point
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn servo() -> Servo {
        Servo::new(ServoParams {
            kp: 100.0,
            kd: 1.0,
            max_torque: 2.0,
            max_speed: 5.0,
            deadband: 0.0,
        })
    }

    #[test]
    fn deadband_removes_small_errors_and_shifts_large_ones() {
        let mut s = servo();
        s.params.deadband = 0.01;
        let at = |p: f64| ServoCommand {
            position: p,
            velocity: 0.0,
        };
        assert_eq!(s.pd_torque(&at(0.005), 0.0, 0.0), 0.0);
        assert_eq!(s.pd_torque(&at(-0.01), 0.0, 0.0), 0.0);
        // e = 0.015 acts as 0.005: 100·0.005 = 0.5 N·m.
        assert!((s.pd_torque(&at(0.015), 0.0, 0.0) - 0.5).abs() < 1e-12);
        assert!((s.pd_torque(&at(-0.015), 0.0, 0.0) + 0.5).abs() < 1e-12);
        assert!((s.p_set_point(0.515, 0.5) - 0.505).abs() < 1e-12);
    }

    #[test]
    fn rate_limit_caps_set_point_speed() {
        let mut s = servo();
        s.command(0.0, 0.0, 0.01);
        let c = s.command(1.0, 0.0, 0.01);
        assert!((c.position - 0.05).abs() < 1e-12);
        assert!((c.velocity - 5.0).abs() < 1e-9);
    }

    #[test]
    fn feed_forward_passes_when_not_limited() {
        let mut s = servo();
        s.command(0.0, 0.0, 0.01);
        let c = s.command(0.01, 1.0, 0.01);
        assert_eq!(c.position, 0.01);
        assert_eq!(c.velocity, 1.0);
    }

    #[test]
    fn torque_is_clamped() {
        let s = servo();
        let c = ServoCommand {
            position: 1.0,
            velocity: 0.0,
        };
        assert_eq!(s.pd_torque(&c, 0.0, 0.0), 2.0);
        assert_eq!(s.pd_torque(&c, 2.0, 0.0), -2.0);
        assert!((s.pd_torque(&c, 0.99, 0.0) - 1.0).abs() < 1e-9);
    }
}
