//! Swimming metrics: forward speed over whole wave cycles after the ramp-in, wave speed,
//! wave efficiency η, body lengths per cycle, joint tracking.
//!
//! Definitions (also in docs/outputs.md, "Definitions"):
//! * forward speed v = (COM(t_b) − COM(t_a))·ê / (t_b − t_a), ê the initial heading, t_a the
//!   first cycle boundary at or after the ramp-in, t_b the last cycle boundary before the end
//!   (cycle boundaries at t = k/f). Needs at least one whole cycle.
//! * wave speed v_w = f·λ, λ the body wavelength along the direction of travel
//!   (`control::wave::shape`).
//! * η = v / v_w; body lengths per cycle = v / (f·L), L the body length.
//! * joint tracking rms: rms over joints and steps with t ≥ ramp end of (controller target −
//!   actual angle).

use crate::math::Vector;
use crate::sim::{JointArrays, Simulation};

/// Gait parameters the metrics need.
#[derive(Clone, Copy, Debug)]
pub struct GaitInfo {
    pub frequency_hz: f64,
    pub wavelength_m: f64,
    pub ramp_s: f64,
}

/// Accumulates metrics during a run.
#[derive(Clone, Debug)]
pub struct Metrics {
    gait: Option<GaitInfo>,
    heading: Vector,
    start_com: Option<Vector>,
    last_com: Vector,
    /// COM at cycle boundaries after the ramp-in: (time, COM).
    boundaries: Vec<(f64, Vector)>,
    next_boundary: f64,
    tracking_sq: f64,
    tracking_n: u64,
    torque_abs_sum: f64,
    power_sum: f64,
    power_n: u64,
}

/// Final numbers.
#[derive(Clone, Copy, Debug, Default)]
pub struct MetricsReport {
    pub forward_speed_m_s: Option<f64>,
    pub lateral_speed_m_s: Option<f64>,
    pub vertical_speed_m_s: Option<f64>,
    /// The COM's mean height over the measured cycles (m): the trapezoid rule over its
    /// heights at the cycle boundaries, exact for a steady sinking or rising.
    pub mean_com_height_m: Option<f64>,
    pub wave_speed_m_s: Option<f64>,
    pub eta: Option<f64>,
    pub body_lengths_per_cycle: Option<f64>,
    pub com_displacement_m: [f64; 3],
    pub joint_tracking_rms_rad: Option<f64>,
    pub mean_abs_torque_n_m: Option<f64>,
    pub mean_mechanical_power_w: Option<f64>,
    pub cycles_measured: usize,
}

impl Metrics {
    pub fn new(gait: Option<GaitInfo>, heading_rad: f64) -> Self {
        let next_boundary = gait
            .map(|g| (g.ramp_s * g.frequency_hz - 1e-9).ceil().max(0.0) / g.frequency_hz)
            .unwrap_or(f64::INFINITY);
        Metrics {
            gait,
            heading: Vector::new(heading_rad.cos(), heading_rad.sin(), 0.0),
            start_com: None,
            last_com: Vector::ZERO,
            boundaries: Vec::new(),
            next_boundary,
            tracking_sq: 0.0,
            tracking_n: 0,
            torque_abs_sum: 0.0,
            power_sum: 0.0,
            power_n: 0,
        }
    }

    /// Records the COM at time `t` (call once before the first step and after every step).
    pub fn record_com(&mut self, t: f64, com: Vector) {
        if self.start_com.is_none() {
            self.start_com = Some(com);
        }
        self.last_com = com;
        if let Some(g) = self.gait {
            // Within half a step of a boundary counts as on it.
            if t >= self.next_boundary - 1e-12 {
                self.boundaries.push((t, com));
                let k = (t * g.frequency_hz + 1e-9).floor() + 1.0;
                self.next_boundary = k / g.frequency_hz;
            }
        }
    }

    /// Records joint tracking and servo effort of one step at time `t`.
    /// Tracking error is the controller's target against the angle at the start of the step
    /// in which that target was in force.
    pub fn record_joints(&mut self, t: f64, j: &JointArrays) {
        let ramp = self.gait.map(|g| g.ramp_s).unwrap_or(0.0);
        if t < ramp {
            return;
        }
        for k in 0..j.targets.len() {
            let e = j.targets[k].position - j.positions[k];
            self.tracking_sq += e * e;
            self.torque_abs_sum += j.torques[k].abs();
            self.power_sum += j.torques[k] * j.velocities[k];
        }
        self.tracking_n += j.targets.len() as u64;
        self.power_n += 1;
    }

    /// Records the step `sim` just took: its COM and its joints (what every run does after
    /// every step: `run_scene`'s recorders and `run::Tally`).
    pub fn record_step(&mut self, sim: &Simulation) {
        let t = sim.time();
        self.record_com(t, sim.com());
        self.record_joints(t, sim.joints());
    }

    /// The accumulators, for a checkpoint (the gait and heading come from the scene).
    pub fn save_state(&self, w: &mut Vec<u8>) {
        use crate::binio::Writer;
        let v = |x: Vector| [x.x, x.y, x.z];
        w.put_u8(self.start_com.is_some() as u8);
        w.put_vec3(v(self.start_com.unwrap_or(Vector::ZERO)));
        w.put_vec3(v(self.last_com));
        w.put_u64(self.boundaries.len() as u64);
        for &(t, c) in &self.boundaries {
            w.put_f64(t);
            w.put_vec3(v(c));
        }
        for x in [
            self.next_boundary,
            self.tracking_sq,
            self.torque_abs_sum,
            self.power_sum,
        ] {
            w.put_f64(x);
        }
        w.put_u64(self.tracking_n);
        w.put_u64(self.power_n);
    }

    /// Restores [`save_state`](Self::save_state)'s accumulators; `None` if truncated.
    pub fn restore_state(&mut self, r: &mut crate::binio::Reader<'_>) -> Option<()> {
        let v = |a: [f64; 3]| Vector::new(a[0], a[1], a[2]);
        let has = r.u8()?;
        let start = v(r.vec3()?);
        self.start_com = match has {
            0 => None,
            1 => Some(start),
            _ => return None,
        };
        self.last_com = v(r.vec3()?);
        let n = r.count(32)?;
        self.boundaries = Vec::with_capacity(n);
        for _ in 0..n {
            let t = r.f64()?;
            self.boundaries.push((t, v(r.vec3()?)));
        }
        self.next_boundary = r.f64()?;
        self.tracking_sq = r.f64()?;
        self.torque_abs_sum = r.f64()?;
        self.power_sum = r.f64()?;
        self.tracking_n = r.u64()?;
        self.power_n = r.u64()?;
        Some(())
    }

    /// The numbers so far.
    pub fn report(&self, body_length_m: f64) -> MetricsReport {
        let start = self.start_com.unwrap_or(self.last_com);
        let d = self.last_com - start;
        let mut r = MetricsReport {
            com_displacement_m: [d.x, d.y, d.z],
            ..Default::default()
        };
        if self.tracking_n > 0 {
            r.joint_tracking_rms_rad = Some((self.tracking_sq / self.tracking_n as f64).sqrt());
            r.mean_abs_torque_n_m = Some(self.torque_abs_sum / self.tracking_n as f64);
            r.mean_mechanical_power_w = Some(self.power_sum / self.power_n as f64);
        }
        if let Some(g) = self.gait {
            let vw = g.frequency_hz * g.wavelength_m;
            r.wave_speed_m_s = Some(vw);
            if self.boundaries.len() >= 2 {
                let (ta, ca) = self.boundaries[0];
                let (tb, cb) = self.boundaries[self.boundaries.len() - 1];
                let dc = cb - ca;
                let dt = tb - ta;
                let lateral = Vector::new(-self.heading.y, self.heading.x, 0.0);
                let v = dc.dot(self.heading) / dt;
                r.forward_speed_m_s = Some(v);
                r.lateral_speed_m_s = Some(dc.dot(lateral) / dt);
                r.vertical_speed_m_s = Some(dc.z / dt);
                let area: f64 = self
                    .boundaries
                    .windows(2)
                    .map(|w| 0.5 * (w[0].1.z + w[1].1.z) * (w[1].0 - w[0].0))
                    .sum();
                r.mean_com_height_m = Some(area / dt);
                r.eta = Some(v / vw);
                r.body_lengths_per_cycle = Some(v / (g.frequency_hz * body_length_m));
                r.cycles_measured = self.boundaries.len() - 1;
            }
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The report of a 2 Hz gait (ramp 0.3 s) whose COM follows `com(t)` for 2 s, sampled
    /// every 1 ms: cycle boundaries at 0.5, 1.0, 1.5, 2.0 s.
    fn report_along(com: impl Fn(f64) -> Vector) -> MetricsReport {
        let g = GaitInfo {
            frequency_hz: 2.0,
            wavelength_m: 0.3,
            ramp_s: 0.3,
        };
        let mut m = Metrics::new(Some(g), 0.0);
        for i in 0..=2000 {
            let t = i as f64 * 1e-3;
            m.record_com(t, com(t));
        }
        m.report(0.35)
    }

    #[test]
    fn speed_over_whole_cycles() {
        // COM moving at 0.1 m/s along x from t = 0.
        let r = report_along(|t| Vector::new(0.1 * t, 0.0, 0.0));
        // Boundaries at 0.5, 1.0, 1.5, 2.0: three whole cycles.
        assert_eq!(r.cycles_measured, 3);
        assert!((r.forward_speed_m_s.unwrap() - 0.1).abs() < 1e-9);
        assert!((r.eta.unwrap() - 0.1 / 0.6).abs() < 1e-9);
        assert!((r.body_lengths_per_cycle.unwrap() - 0.1 / (2.0 * 0.35)).abs() < 1e-9);
    }

    /// A COM sinking steadily from z = 0 at 1 cm/s: over the cycles from 0.5 to 2 s its
    /// mean height is that at their middle, −12.5 mm (the trapezoid rule is exact on a line).
    #[test]
    fn mean_height_over_whole_cycles() {
        let r = report_along(|t| Vector::new(0.0, 0.0, -0.01 * t));
        assert!((r.mean_com_height_m.unwrap() + 0.0125).abs() < 1e-12);
        assert!((r.vertical_speed_m_s.unwrap() + 0.01).abs() < 1e-12);
    }
}
