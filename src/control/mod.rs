//! Controllers: time and joint state in, joint targets out, at the controller's own rate
//! (targets are held between ticks).

pub mod process;
pub mod trajectory;
pub mod wave;

use crate::error::Result;

/// What a controller sees at a tick.
#[derive(Clone, Debug, Default)]
pub struct ControlInput<'a> {
    /// Simulated time (s).
    pub time: f64,
    /// Joint displacement per joint (rad or m).
    pub positions: &'a [f64],
    /// Joint velocity per joint.
    pub velocities: &'a [f64],
    /// Servo torque per joint at the last step (N·m), after clamping.
    pub torques: &'a [f64],
    /// Centre of mass of the robot (m, world frame).
    pub com: [f64; 3],
    /// Heading of the root link's x axis in the horizontal plane (rad).
    pub heading: f64,
}

/// A joint target: position and feed-forward velocity.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointTarget {
    pub position: f64,
    pub velocity: f64,
}

/// A joint-level controller.
pub trait Controller: Send {
    /// Scene keyword ("wave", …).
    fn kind(&self) -> &'static str;

    /// Control rate (Hz); `None` ticks every physics step.
    fn rate_hz(&self) -> Option<f64> {
        None
    }

    /// Writes one target per joint into `out`.
    fn targets(&mut self, input: &ControlInput<'_>, out: &mut [JointTarget]) -> Result<()>;

    /// Called once when the run ends normally (the process controller says `bye`).
    fn finish(&mut self) -> Result<()> {
        Ok(())
    }
}
