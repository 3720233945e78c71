//! Servo model: PD position control with velocity feed-forward, a set-point rate limit, a
//! linear torque–speed curve, an optional deadband and position quantisation, evaluated either
//! every physics step by rapier's implicit motor or at the servo's own loop rate with the
//! torque held between updates. All in physical units.
//!
//! Per evaluation (every physics step, or every servo tick with `rate_hz`):
//! 1. **Set point**: the controller's target moves toward it by at most `max_speed`·Δt (a real
//!    servo cannot move its set point faster than its no-load speed), then is quantised.
//! 2. **Measured angle**: the joint angle quantised to the servo's `resolution` (an encoder or
//!    potentiometer with 1024 steps over 300° has 0.29°); joint velocity is not quantised.
//! 3. **Error** e = set point − measured, through the **deadband** db: |e| ≤ db gives no P
//!    torque, larger errors act as e − sign(e)·db.
//! 4. **PD**: τ = kp·e + kd·(θ̇* − θ̇), θ̇* the (rate-limited) feed-forward velocity.
//! 5. **Torque–speed curve** (linear, DC-motor-like): driving in the direction of motion
//!    (τ·θ̇ > 0) the servo has at most τ_s·max(0, 1 − |θ̇|/ω₀), τ_s = `max_torque` (stall
//!    torque), ω₀ = `max_speed` (no-load speed); braking against the motion (τ·θ̇ ≤ 0) it has
//!    the full stall torque τ_s. (An H-bridge servo that brakes by shorting or reversing its
//!    motor gets at least stall torque from the back EMF; capping it at τ_s is the
//!    conservative choice.) τ is clamped to that limit.
//!
//! **Continuous servo (no `rate_hz`)**: rapier's force-based motor applies the PD implicitly
//! within the step; sandswim hands it the set point moved so that its P term at the start of
//! the step equals kp·e of steps 2–3 (target = θ + e), and a symmetric max force equal to the
//! curve's limit for the sign of the PD torque at the start of the step (rapier's max force
//! cannot differ by direction). The reported torque is the same law evaluated explicitly at
//! the start of the step.
//!
//! **Digital servo (`rate_hz`)**: every round(1/(rate·dt)) physics steps the law is evaluated
//! from the joint state at that step and the resulting torque is **held** (zero-order hold)
//! until the next update, applied as an explicit joint torque (an equal and opposite couple on
//! the two links; rapier's motor is switched off). The reported torque is exactly the applied
//! one. An explicit loop is stable only if kd·Δt_servo/I < 2 (I the joint's effective inertia):
//! the default gains (kd = kp·0.01 s) need loop rates of tens of kHz on the paper robot, so
//! lower kd with a slow loop (the setup warns).

use super::model::JointModel;
use serde::{Deserialize, Serialize};

/// Servo parameters of one joint.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ServoParams {
    /// Proportional gain (N·m/rad).
    pub kp: f64,
    /// Derivative gain (N·m·s/rad).
    pub kd: f64,
    /// Stall torque: the torque limit at rest and when braking (N·m).
    pub max_torque: f64,
    /// No-load speed (rad/s): the set point's speed limit and the torque–speed curve's zero.
    pub max_speed: f64,
    /// Deadband of the position error (rad); 0 = none.
    #[serde(default)]
    pub deadband: f64,
    /// Whether the driving torque limit falls linearly with speed (module doc, step 5); off,
    /// the limit is ±`max_torque` at every speed.
    #[serde(default = "yes")]
    pub torque_speed_curve: bool,
    /// Position resolution (rad) of the measured angle and of the set point; 0 = exact.
    #[serde(default)]
    pub resolution: f64,
    /// Servo loop rate (Hz): evaluate the law at this rate and hold the torque; `None` =
    /// continuous (rapier's implicit motor, every physics step).
    #[serde(default)]
    pub rate_hz: Option<f64>,
}

fn yes() -> bool {
    true
}

/// Position error at which the default proportional gain reaches the torque limit (rad).
pub const DEFAULT_SATURATION_ERROR_RAD: f64 = 0.005;
/// Damping time constant kd/kp of the default gains (s).
pub const DEFAULT_DAMPING_TIME_S: f64 = 0.01;

impl ServoParams {
    /// Defaults from the URDF `<limit effort velocity>`: stall torque = effort, no-load speed =
    /// velocity, the torque–speed curve on; the torque limit is reached at a position error of
    /// `DEFAULT_SATURATION_ERROR_RAD` (a stiff hobby servo), kd = kp·0.01 s; no deadband, exact
    /// positions, a continuous loop. For the paper's 2.4 N·m servo: kp = 480 N·m/rad,
    /// kd = 4.8 N·m·s/rad.
    pub fn from_joint(j: &JointModel) -> Self {
        let kp = j.effort / DEFAULT_SATURATION_ERROR_RAD;
        ServoParams {
            kp,
            kd: kp * DEFAULT_DAMPING_TIME_S,
            max_torque: j.effort,
            max_speed: j.velocity,
            deadband: 0.0,
            torque_speed_curve: true,
            resolution: 0.0,
            rate_hz: None,
        }
    }

    /// The torque limit for a torque of sign `torque` at joint speed `velocity`: the stall
    /// torque falling linearly to 0 at the no-load speed when driving in the direction of
    /// motion, the stall torque when braking or at rest.
    pub fn torque_limit(&self, torque: f64, velocity: f64) -> f64 {
        if self.torque_speed_curve && torque * velocity > 0.0 {
            self.max_torque * (1.0 - velocity.abs() / self.max_speed).max(0.0)
        } else {
            self.max_torque
        }
    }

    /// `x` rounded to the servo's resolution (unchanged without one).
    pub fn quantise(&self, x: f64) -> f64 {
        if self.resolution > 0.0 {
            self.resolution * (x / self.resolution).round()
        } else {
            x
        }
    }

    /// The position error after the deadband.
    pub fn deadband_error(&self, e: f64) -> f64 {
        let db = self.deadband;
        if db <= 0.0 {
            e
        } else if e.abs() <= db {
            0.0
        } else {
            e - db * e.signum()
        }
    }
}

/// Run-time state of one servo.
#[derive(Clone, Copy, Debug)]
pub struct Servo {
    pub params: ServoParams,
    /// The rate-limited set point of the last update, before quantisation (rad).
    set_point: Option<f64>,
}

/// What the servo commands at an update.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ServoCommand {
    /// Rate-limited, quantised set point (rad).
    pub position: f64,
    /// Feed-forward velocity (rad/s), consistent with the rate limit.
    pub velocity: f64,
}

/// The servo law evaluated for one joint state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ServoOutput {
    /// Torque after the deadband, quantisation and the torque–speed limit (N·m).
    pub torque: f64,
    /// The position error the P term acts on (after quantisation and deadband, rad).
    pub error: f64,
    /// The torque limit that applied (N·m).
    pub limit: f64,
}

impl Servo {
    pub fn new(params: ServoParams) -> Self {
        Servo {
            params,
            set_point: None,
        }
    }

    /// Moves the set point toward the controller's `target` by at most `max_speed·dt` (`dt`
    /// the time since the last update) and quantises it.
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
        ServoCommand {
            position: self.params.quantise(position),
            velocity,
        }
    }

    /// The servo law for command `cmd` at joint `angle` and `velocity` (module doc, 2–5).
    pub fn evaluate(&self, cmd: &ServoCommand, angle: f64, velocity: f64) -> ServoOutput {
        let p = &self.params;
        let error = p.deadband_error(cmd.position - p.quantise(angle));
        let raw = p.kp * error + p.kd * (cmd.velocity - velocity);
        let limit = p.torque_limit(raw, velocity);
        ServoOutput {
            torque: raw.clamp(-limit, limit),
            error,
            limit,
        }
    }

    /// Restores the set point (a checkpoint's).
    pub fn set_set_point(&mut self, set_point: Option<f64>) {
        self.set_point = set_point;
    }

    /// The set point after the last command (before quantisation), if any.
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
            torque_speed_curve: false,
            resolution: 0.0,
            rate_hz: None,
        })
    }

    fn at(p: f64) -> ServoCommand {
        ServoCommand {
            position: p,
            velocity: 0.0,
        }
    }

    #[test]
    fn deadband_removes_small_errors_and_shifts_large_ones() {
        let mut s = servo();
        s.params.deadband = 0.01;
        assert_eq!(s.evaluate(&at(0.005), 0.0, 0.0).torque, 0.0);
        assert_eq!(s.evaluate(&at(-0.01), 0.0, 0.0).torque, 0.0);
        // e = 0.015 acts as 0.005: 100·0.005 = 0.5 N·m.
        assert!((s.evaluate(&at(0.015), 0.0, 0.0).torque - 0.5).abs() < 1e-12);
        assert!((s.evaluate(&at(-0.015), 0.0, 0.0).torque + 0.5).abs() < 1e-12);
        assert!((s.evaluate(&at(0.515), 0.5, 0.0).error - 0.005).abs() < 1e-12);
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
        assert_eq!(s.evaluate(&at(1.0), 0.0, 0.0).torque, 2.0);
        assert_eq!(s.evaluate(&at(1.0), 2.0, 0.0).torque, -2.0);
        assert!((s.evaluate(&at(1.0), 0.99, 0.0).torque - 1.0).abs() < 1e-9);
    }

    #[test]
    fn torque_speed_curve_limits_driving_not_braking() {
        let mut s = servo();
        s.params.torque_speed_curve = true;
        // Driving forward at 2 of 5 rad/s: 2·(1 − 0.4) = 1.2 N·m.
        let o = s.evaluate(&at(1.0), 0.0, 2.0);
        assert!((o.torque - 1.2).abs() < 1e-12, "{o:?}");
        // Driving backward at −2 rad/s: the same magnitude.
        assert!((s.evaluate(&at(-1.0), 0.0, -2.0).torque + 1.2).abs() < 1e-12);
        // Braking a forward motion: full stall torque.
        assert_eq!(s.evaluate(&at(-1.0), 0.0, 2.0).torque, -2.0);
        // At and beyond the no-load speed nothing drives.
        assert_eq!(s.evaluate(&at(1.0), 0.0, 5.0).torque, 0.0);
        assert_eq!(s.evaluate(&at(1.0), 0.0, 7.0).torque, 0.0);
    }

    #[test]
    fn quantisation_rounds_measured_angle_and_set_point() {
        let mut s = servo();
        s.params.resolution = 0.01;
        // Angle 0.0049 reads 0, set point 0.0151 is sent as 0.02: error 0.02.
        let c = s.command(0.0151, 0.0, 1.0);
        assert!((c.position - 0.02).abs() < 1e-15);
        let o = s.evaluate(&c, 0.0049, 0.0);
        assert!((o.error - 0.02).abs() < 1e-15);
        // An angle within half a step of the set point reads as on target.
        assert_eq!(s.evaluate(&at(0.01), 0.0149, 0.0).torque, 0.0);
    }
}
