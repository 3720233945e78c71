//! `time.dt_s`: a step in seconds, or the word `"auto"` (the step chosen from the grain
//! contact law and the speeds the scene can reach, `setup::time_step`). Written by hand
//! rather than as an untagged enum so that a wrong value is refused naming the field and
//! what is valid, where serde's untagged error names neither.

use serde::{Deserialize, Serialize};

/// The scene's time step as written.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TimeStep {
    /// A step in seconds.
    Seconds(f64),
    /// Chosen at set-up from the medium's contact law and the scene's speeds.
    Auto,
}

/// The word that asks for the automatic step.
pub const AUTO: &str = "auto";

impl TimeStep {
    /// The step in seconds, when the scene gives one.
    pub fn seconds(self) -> Option<f64> {
        match self {
            TimeStep::Seconds(s) => Some(s),
            TimeStep::Auto => None,
        }
    }

    pub fn is_auto(self) -> bool {
        self == TimeStep::Auto
    }
}

impl std::fmt::Display for TimeStep {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TimeStep::Seconds(s) => write!(f, "{s:e}"),
            TimeStep::Auto => write!(f, "\"{AUTO}\""),
        }
    }
}

impl Serialize for TimeStep {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            TimeStep::Seconds(v) => s.serialize_f64(*v),
            TimeStep::Auto => s.serialize_str(AUTO),
        }
    }
}

impl<'de> Deserialize<'de> for TimeStep {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = toml::Value::deserialize(d)?;
        match &v {
            toml::Value::Float(x) => Ok(TimeStep::Seconds(*x)),
            toml::Value::Integer(i) => Ok(TimeStep::Seconds(*i as f64)),
            toml::Value::String(s) if s == AUTO => Ok(TimeStep::Auto),
            _ => Err(serde::de::Error::custom(format!(
                "time.dt_s = {v}: must be a step in seconds (a number > 0, e.g. 4e-5) or \
                 \"{AUTO}\" (chosen from the grains' contact law and the scene's speeds; DEM \
                 and LAMMPS media)"
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Deserialize)]
    struct T {
        dt_s: TimeStep,
    }

    #[test]
    fn numbers_and_auto_parse_and_other_words_are_refused_by_name() {
        let t: T = toml::from_str("dt_s = 4e-5").unwrap();
        assert_eq!(t.dt_s, TimeStep::Seconds(4e-5));
        let t: T = toml::from_str("dt_s = 1").unwrap();
        assert_eq!(t.dt_s, TimeStep::Seconds(1.0));
        let t: T = toml::from_str("dt_s = \"auto\"").unwrap();
        assert_eq!(t.dt_s, TimeStep::Auto);
        let e = toml::from_str::<T>("dt_s = \"fast\"")
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("time.dt_s = \"fast\"") && e.contains("\"auto\""),
            "{e}"
        );
    }
}
