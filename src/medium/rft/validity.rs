//! Where an RFT law may be trusted: a coefficient file's optional `[validity]` table, the
//! gaits, burial depths and robots on which its η was checked against the DEM (the held-out
//! table of docs/rft.md), and the warnings a run outside them gets.
//!
//! ```toml
//! [validity]
//! frequency_hz = [0.5, 1.0]                   # wave frequency, inclusive range
//! amplitude_over_wavelength = [0.1, 0.3]      # A/λ
//! periods_on_body = [1.0, 1.5]                # ξ, waves on the body
//! burial_depth_m = [0.035, 0.05]              # the root's depth below the free surface
//! robots = ["sandfish7", "sandfish7_wedge"]   # URDF <robot name>s
//! basis = "…"                                 # what "validated" means, and where it is shown
//! ```
//!
//! A run is never refused for being outside: the law still gives forces, only nobody has
//! checked them there. A file without the table (a law fitted to drags, never compared
//! with a swim) gets one warning saying so.

use crate::error::{Error, Result};
use crate::medium::build::Drive;
use serde::{Deserialize, Serialize};

/// The validated range of one law.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Validity {
    pub frequency_hz: [f64; 2],
    pub amplitude_over_wavelength: [f64; 2],
    pub periods_on_body: [f64; 2],
    pub burial_depth_m: [f64; 2],
    pub robots: Vec<String>,
    pub basis: String,
}

/// What a run is, in the terms of a validity range.
pub struct RunPoint<'a> {
    pub drive: &'a Drive,
    pub robot: &'a str,
    pub burial_depth_m: f64,
}

/// Slack on a range's ends, so that a value printed with a few digits (0.035 m) is inside
/// the range it was written from.
const END_TOLERANCE: f64 = 1e-9;

fn inside(v: f64, [lo, hi]: [f64; 2]) -> bool {
    let tol = END_TOLERANCE * lo.abs().max(hi.abs()).max(1.0);
    v >= lo - tol && v <= hi + tol
}

impl Validity {
    /// Every range finite, ordered and positive (they are physical magnitudes), at least one
    /// robot: the first bad field is named.
    pub fn check(&self, what: &str) -> Result<()> {
        for (field, r) in self.ranges() {
            if !(r[0].is_finite() && r[1].is_finite() && r[0] > 0.0 && r[0] <= r[1]) {
                return Err(Error::input(format!(
                    "RFT coefficients {what}: validity.{field} = [{}, {}]: must be [low, high] \
                     with 0 < low ≤ high",
                    r[0], r[1]
                )));
            }
        }
        if self.robots.is_empty() {
            return Err(Error::input(format!(
                "RFT coefficients {what}: validity.robots is empty: name the URDF <robot name>s \
                 the law was validated on"
            )));
        }
        Ok(())
    }

    fn ranges(&self) -> [(&'static str, [f64; 2]); 4] {
        [
            ("frequency_hz", self.frequency_hz),
            ("amplitude_over_wavelength", self.amplitude_over_wavelength),
            ("periods_on_body", self.periods_on_body),
            ("burial_depth_m", self.burial_depth_m),
        ]
    }

    /// One warning per way in which `run` lies outside the range, each naming the range;
    /// empty inside it.
    pub fn warnings(&self, law: &str, run: &RunPoint) -> Vec<String> {
        let mut out = Vec::new();
        let mut outside = |what: String, range: String| {
            out.push(format!(
                "RFT law {law}: this run's {what} is outside the range the law was validated \
                 on ({range}; {}): its η may be further from the DEM's",
                self.basis
            ));
        };
        let span = |r: [f64; 2], unit: &str| format!("{}–{}{unit}", r[0], r[1]);
        match run.drive {
            Drive::Wave {
                frequency_hz,
                periods_on_body,
                amplitude_over_wavelength,
            } => {
                if !inside(*frequency_hz, self.frequency_hz) {
                    outside(
                        format!("frequency {frequency_hz} Hz"),
                        format!("frequency {}", span(self.frequency_hz, " Hz")),
                    );
                }
                if !inside(*periods_on_body, self.periods_on_body) {
                    outside(
                        format!("waves on the body ξ = {periods_on_body}"),
                        format!("ξ {}", span(self.periods_on_body, "")),
                    );
                }
                let a = self.amplitude_over_wavelength;
                match amplitude_over_wavelength {
                    Some(v) if inside(*v, a) => {}
                    Some(v) => outside(format!("A/λ {v}"), format!("A/λ {}", span(a, ""))),
                    None => outside(
                        "amplitude (given as joint_amplitude_rad, so A/λ is unknown)".into(),
                        format!("A/λ {}", span(a, "")),
                    ),
                }
            }
            Drive::Other { kind } => outside(
                format!("controller \"{kind}\""),
                "the wave gait only".into(),
            ),
        }
        if !inside(run.burial_depth_m, self.burial_depth_m) {
            outside(
                format!("burial depth {} m", run.burial_depth_m),
                format!("burial depth {}", span(self.burial_depth_m, " m")),
            );
        }
        if !self.robots.iter().any(|r| r == run.robot) {
            outside(
                format!("robot \"{}\"", run.robot),
                format!("robots {}", self.robots.join(", ")),
            );
        }
        out
    }
}

/// The warning for a law without a `[validity]` table.
pub fn unvalidated_warning(law: &str) -> String {
    format!(
        "RFT law {law} has no [validity] table: its η has not been checked against the DEM on \
         any swim, so no range is known where it can be trusted (docs/rft.md, \"Where the law \
         holds\")"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn validity() -> Validity {
        Validity {
            frequency_hz: [0.5, 1.0],
            amplitude_over_wavelength: [0.1, 0.3],
            periods_on_body: [1.0, 1.5],
            burial_depth_m: [0.035, 0.05],
            robots: vec!["sandfish7".into()],
            basis: "test".into(),
        }
    }

    fn wave(f: f64, xi: f64, a: Option<f64>) -> Drive {
        Drive::Wave {
            frequency_hz: f,
            periods_on_body: xi,
            amplitude_over_wavelength: a,
        }
    }

    /// Inside every range (its ends included) nothing is said; each way out is said once,
    /// naming the value and the range.
    #[test]
    fn each_way_out_is_named_once() {
        let v = validity();
        let at = |drive: &Drive, robot: &str, depth: f64| {
            v.warnings(
                "l.toml",
                &RunPoint {
                    drive,
                    robot,
                    burial_depth_m: depth,
                },
            )
        };
        assert!(at(&wave(1.0, 1.5, Some(0.1)), "sandfish7", 0.035).is_empty());
        assert!(at(&wave(0.5, 1.0, Some(0.3)), "sandfish7", 0.05).is_empty());
        let w = at(&wave(2.0, 1.0, Some(0.2)), "sandfish7", 0.05);
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0].contains("frequency 2 Hz") && w[0].contains("0.5–1 Hz"),
            "{}",
            w[0]
        );
        let w = at(&wave(1.0, 2.0, None), "snake", 0.02);
        assert_eq!(w.len(), 4, "{w:?}");
        assert!(w[0].contains("ξ = 2") && w[0].contains("ξ 1–1.5"));
        assert!(w[1].contains("joint_amplitude_rad"));
        assert!(w[2].contains("burial depth 0.02 m") && w[2].contains("0.035–0.05 m"));
        assert!(w[3].contains("robot \"snake\"") && w[3].contains("robots sandfish7"));
        let w = at(&Drive::Other { kind: "process" }, "sandfish7", 0.05);
        assert_eq!(w.len(), 1);
        assert!(w[0].contains("controller \"process\""));
    }

    #[test]
    fn bad_ranges_are_refused_by_name() {
        let mut v = validity();
        v.periods_on_body = [1.5, 1.0];
        let e = v.check("l.toml").unwrap_err().to_string();
        assert!(
            e.contains("l.toml: validity.periods_on_body = [1.5, 1]"),
            "{e}"
        );
        let mut v = validity();
        v.robots.clear();
        assert!(v
            .check("l.toml")
            .unwrap_err()
            .to_string()
            .contains("robots"));
    }
}
