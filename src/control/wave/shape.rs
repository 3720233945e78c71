//! Body shape of a planar chain under the traveling wave, used to turn a requested A/λ into a
//! joint amplitude and to define the body wavelength λ for the wave speed v_w = f·λ.
//!
//! The chain is described by the positions of its joints and tips along the body at zero joint
//! angles (head first). For a joint amplitude θ₀ and a phase φ, joint i bends by
//! θ₀·sin(φ − 2πξ·i/N); the chain's points (sampled densely along every segment) are fitted with
//! their principal axis. λ is the extent along that axis divided by ξ, A half the extent across
//! it. Both are averaged over `PHASES` phases of one cycle.

use crate::error::{Error, Result};
use std::f64::consts::PI;

/// Phases per cycle over which A and λ are averaged.
const PHASES: usize = 24;
/// Samples per segment for the principal-axis fit.
const SAMPLES_PER_SEGMENT: usize = 8;

/// A planar chain: node positions along the body at zero angles, head first, descending.
/// `nodes[0]` is the head tip, `nodes[last]` the tail tip, the others the joints.
#[derive(Clone, Debug)]
pub struct Chain {
    pub nodes: Vec<f64>,
    pub periods_on_body: f64,
}

/// Mean half-amplitude A and wavelength λ of the chain's wave (m).
#[derive(Clone, Copy, Debug)]
pub struct WaveShape {
    pub amplitude_m: f64,
    pub wavelength_m: f64,
}

impl Chain {
    fn joints(&self) -> usize {
        self.nodes.len().saturating_sub(2)
    }

    /// Points along the chain for amplitude θ₀ at phase φ.
    fn points(&self, theta0: f64, phase: f64, out: &mut Vec<[f64; 2]>) {
        out.clear();
        let n = self.joints().max(1) as f64;
        let (mut x, mut y, mut heading) = (0.0f64, 0.0f64, PI);
        for s in 0..self.nodes.len() - 1 {
            if s > 0 {
                let i = (s - 1) as f64;
                heading += theta0 * (phase - 2.0 * PI * self.periods_on_body * i / n).sin();
            }
            let len = (self.nodes[s] - self.nodes[s + 1]).abs();
            for k in 0..SAMPLES_PER_SEGMENT {
                let f = k as f64 / SAMPLES_PER_SEGMENT as f64;
                out.push([x + f * len * heading.cos(), y + f * len * heading.sin()]);
            }
            x += len * heading.cos();
            y += len * heading.sin();
        }
        out.push([x, y]);
    }

    /// A and λ for joint amplitude θ₀, averaged over a cycle.
    pub fn shape(&self, theta0: f64) -> WaveShape {
        let mut pts = Vec::new();
        let (mut a_sum, mut l_sum) = (0.0, 0.0);
        for p in 0..PHASES {
            self.points(theta0, 2.0 * PI * p as f64 / PHASES as f64, &mut pts);
            let (along, across) = principal_extents(&pts);
            a_sum += across / 2.0;
            l_sum += along / self.periods_on_body;
        }
        WaveShape {
            amplitude_m: a_sum / PHASES as f64,
            wavelength_m: l_sum / PHASES as f64,
        }
    }

    /// Joint amplitude θ₀ whose wave has the requested A/λ (bisection; A/λ grows with θ₀ up to
    /// the point where the chain folds onto itself).
    pub fn amplitude_for(&self, a_over_lambda: f64) -> Result<f64> {
        if self.joints() == 0 {
            return Err(Error::input("an A/λ amplitude needs a robot with joints"));
        }
        let ratio = |t: f64| {
            let s = self.shape(t);
            s.amplitude_m / s.wavelength_m
        };
        // Largest A/λ reachable before folding: scan for the maximum.
        let (mut best_t, mut best_r) = (0.0, 0.0);
        for k in 1..=60 {
            let t = 3.0 * k as f64 / 60.0;
            let r = ratio(t);
            if r > best_r {
                best_r = r;
                best_t = t;
            }
        }
        if a_over_lambda.is_nan() || a_over_lambda <= 0.0 || a_over_lambda >= best_r {
            return Err(Error::input(format!(
                "controller.amplitude_over_wavelength = {a_over_lambda}: this chain reaches at \
                 most A/λ ≈ {best_r:.3} (joint amplitude {best_t:.2} rad); use a value in (0, {best_r:.3})"
            )));
        }
        let (mut lo, mut hi) = (0.0, best_t);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if ratio(mid) < a_over_lambda {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Ok(0.5 * (lo + hi))
    }
}

/// Extent of the points along and across their principal axis.
fn principal_extents(pts: &[[f64; 2]]) -> (f64, f64) {
    let n = pts.len() as f64;
    let (mx, my) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p[0] / n, b + p[1] / n));
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for p in pts {
        let (dx, dy) = (p[0] - mx, p[1] - my);
        sxx += dx * dx;
        syy += dy * dy;
        sxy += dx * dy;
    }
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let (u, w) = ([angle.cos(), angle.sin()], [-angle.sin(), angle.cos()]);
    let (mut umin, mut umax, mut wmin, mut wmax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in pts {
        let a = p[0] * u[0] + p[1] * u[1];
        let b = p[0] * w[0] + p[1] * w[1];
        umin = umin.min(a);
        umax = umax.max(a);
        wmin = wmin.min(b);
        wmax = wmax.max(b);
    }
    (umax - umin, wmax - wmin)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chain(segments: usize, length: f64) -> Chain {
        Chain {
            nodes: (0..=segments)
                .map(|i| -(i as f64) * length / segments as f64)
                .collect(),
            periods_on_body: 1.0,
        }
    }

    #[test]
    fn straight_chain_has_no_amplitude() {
        let s = chain(7, 0.35).shape(0.0);
        assert!(s.amplitude_m.abs() < 1e-12);
        assert!((s.wavelength_m - 0.35).abs() < 1e-12);
    }

    #[test]
    fn solved_amplitude_reproduces_request() {
        let c = chain(7, 0.35);
        let t = c.amplitude_for(0.2).unwrap();
        let s = c.shape(t);
        assert!((s.amplitude_m / s.wavelength_m - 0.2).abs() < 1e-9);
        // A fine chain approximates the continuous sine, whose max curvature is 7.9/λ for
        // A/λ = 0.2; the joint angle ≈ curvature × segment length (physics.md §4), so for 7
        // segments θ₀ is of order 1 rad.
        assert!(t > 0.5 && t < 1.6, "θ₀ = {t}");
    }

    #[test]
    fn unreachable_ratio_is_an_input_error() {
        assert!(chain(7, 0.35).amplitude_for(5.0).is_err());
    }
}
