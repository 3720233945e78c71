//! The traveling-wave gait (shared/reference/physics.md §4):
//! θ_i(t) = r(t)·θ₀·sin(2π·f·t − 2π·ξ·i/N), i = 0 at the head, N joints, so the wave travels
//! from head to tail and pushes the body forward (+x). r(t) ramps from 0 to 1 over the ramp-in
//! time with a smooth (C¹) profile so the servos are not kicked at t = 0.
//!
//! The amplitude can be given as a joint amplitude θ₀ directly, or as the body-shape ratio A/λ
//! of the paper: then θ₀ is solved for numerically so that the discrete chain (segment lengths
//! from the robot) forms a wave whose lateral half-amplitude A over its wavelength λ equals the
//! request, averaged over one phase cycle (see `shape`).

pub mod shape;

use super::{ControlInput, Controller, JointTarget};
use crate::error::Result;
use std::f64::consts::PI;

/// A traveling wave ready to run.
#[derive(Clone, Debug)]
pub struct TravelingWave {
    /// Wave frequency f (Hz).
    pub frequency_hz: f64,
    /// Number of periods on the body ξ.
    pub periods_on_body: f64,
    /// Joint amplitude θ₀ (rad).
    pub joint_amplitude_rad: f64,
    /// Ramp-in time (s).
    pub ramp_s: f64,
    /// Number of joints N.
    pub joints: usize,
    /// Control rate (Hz), `None` = every step.
    pub rate_hz: Option<f64>,
}

impl TravelingWave {
    /// Ramp factor r(t) and its derivative: smoothstep 3s² − 2s³ over [0, ramp].
    fn ramp(&self, t: f64) -> (f64, f64) {
        if self.ramp_s <= 0.0 || t >= self.ramp_s {
            return (1.0, 0.0);
        }
        let s = (t / self.ramp_s).max(0.0);
        (
            3.0 * s * s - 2.0 * s * s * s,
            (6.0 * s - 6.0 * s * s) / self.ramp_s,
        )
    }

    /// Phase lag of joint i (rad).
    pub fn phase_lag(&self, i: usize) -> f64 {
        2.0 * PI * self.periods_on_body * i as f64 / self.joints as f64
    }

    /// Target of joint i at time t.
    pub fn target(&self, i: usize, t: f64) -> JointTarget {
        let w = 2.0 * PI * self.frequency_hz;
        let phase = w * t - self.phase_lag(i);
        let (r, dr) = self.ramp(t);
        let a = self.joint_amplitude_rad;
        JointTarget {
            position: r * a * phase.sin(),
            velocity: dr * a * phase.sin() + r * a * w * phase.cos(),
            torque: None,
        }
    }
}

impl Controller for TravelingWave {
    fn kind(&self) -> &'static str {
        "wave"
    }

    fn rate_hz(&self) -> Option<f64> {
        self.rate_hz
    }

    fn targets(&mut self, input: &ControlInput<'_>, out: &mut [JointTarget]) -> Result<()> {
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.target(i, input.time);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wave() -> TravelingWave {
        TravelingWave {
            frequency_hz: 1.0,
            periods_on_body: 1.0,
            joint_amplitude_rad: 0.5,
            ramp_s: 0.5,
            joints: 6,
            rate_hz: None,
        }
    }

    #[test]
    fn velocity_is_the_derivative_of_position() {
        let w = wave();
        for &t in &[0.1, 0.3, 0.7, 1.3] {
            let h = 1e-6;
            let fd = (w.target(2, t + h).position - w.target(2, t - h).position) / (2.0 * h);
            assert!((fd - w.target(2, t).velocity).abs() < 1e-6, "t = {t}");
        }
    }

    #[test]
    fn wave_travels_head_to_tail() {
        // Joint i+1 repeats joint i's motion a phase lag later.
        let w = wave();
        let lag_t = 1.0 / (w.joints as f64 * w.frequency_hz);
        let a = w.target(1, 2.0).position;
        let b = w.target(2, 2.0 + lag_t).position;
        assert!((a - b).abs() < 1e-12);
    }
}
