//! The RFT coefficient file (TOML) that scenes reference (`medium.coefficients`) and
//! `sandswim calibrate-rft` writes:
//!
//! ```toml
//! [law]                               # read by the medium
//! c_s_n_m3 = 2.1e4                    # C_S (N/m³)
//! c_f_n_m3 = 8.0e3                    # C_F (N/m³)
//! gamma0 = 1.9                        # γ₀
//! regularisation_speed_m_s = 1e-3     # v₀
//! [uncertainty]                       # 1σ of the fit (optional, not used by the medium)
//! c_s_n_m3 = 1.0e3
//! c_f_n_m3 = 5.0e2
//! gamma0 = 0.3
//! [calibration]                       # provenance, free-form (optional)
//! [[data]]                            # the DEM points of the fit, free-form (optional)
//! ```

use super::law::RftLaw;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// 1σ uncertainties of the fitted coefficients.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Uncertainty {
    pub c_s_n_m3: f64,
    pub c_f_n_m3: f64,
    pub gamma0: f64,
}

/// A whole coefficient file.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoefficientFile {
    pub law: RftLaw,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<Uncertainty>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calibration: Option<toml::Table>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub data: Vec<toml::Table>,
}

impl CoefficientFile {
    /// Parses and checks `text`; `what` names the file in errors.
    pub fn from_toml(text: &str, what: &str) -> Result<CoefficientFile> {
        let f: CoefficientFile = toml::from_str(text)
            .map_err(|e| Error::input(format!("RFT coefficients {what}: {e}")))?;
        f.validate(what)?;
        Ok(f)
    }

    pub fn load(path: &Path) -> Result<CoefficientFile> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// Finite coefficients, γ₀ ≥ 0, v₀ > 0.
    pub fn validate(&self, what: &str) -> Result<()> {
        let l = &self.law;
        let fail = |field: &str, v: f64, valid: &str| {
            Err(Error::input(format!(
                "RFT coefficients {what}: law.{field} = {v}: {valid}"
            )))
        };
        for (field, v) in [("c_s_n_m3", l.c_s_n_m3), ("c_f_n_m3", l.c_f_n_m3)] {
            if !v.is_finite() {
                return fail(field, v, "must be a finite number (N/m³)");
            }
        }
        if !(l.gamma0.is_finite() && l.gamma0 >= 0.0) {
            return fail("gamma0", l.gamma0, "must be a finite number ≥ 0");
        }
        let v0 = l.regularisation_speed_m_s;
        if !(v0.is_finite() && v0 > 0.0) {
            return fail(
                "regularisation_speed_m_s",
                v0,
                "must be a finite number > 0 (m/s)",
            );
        }
        Ok(())
    }

    /// The file as TOML text with a comment header.
    pub fn to_toml(&self, header: &str) -> Result<String> {
        let body = toml::to_string(self)
            .map_err(|e| Error::run(format!("cannot write RFT coefficients: {e}")))?;
        let mut s = String::new();
        for line in header.lines() {
            s.push_str("# ");
            s.push_str(line);
            s.push('\n');
        }
        s.push_str(&body);
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str =
        "[law]\nc_s_n_m3 = 2e4\nc_f_n_m3 = 8e3\ngamma0 = 1.5\nregularisation_speed_m_s = 1e-3\n";

    #[test]
    fn round_trip_and_bad_fields_are_named() {
        let f = CoefficientFile::from_toml(GOOD, "t.toml").unwrap();
        let back = CoefficientFile::from_toml(&f.to_toml("hello").unwrap(), "t2").unwrap();
        assert_eq!(back.law, f.law);
        let e = CoefficientFile::from_toml(&GOOD.replace("1.5", "-1.0"), "t.toml").unwrap_err();
        assert!(e.to_string().contains("t.toml: law.gamma0 = -1"), "{e}");
        let e = CoefficientFile::from_toml(&GOOD.replace("gamma0", "gama0"), "t.toml").unwrap_err();
        assert!(e.to_string().contains("gama0"), "{e}");
        let e = CoefficientFile::from_toml(&GOOD.replace("1e-3", "0.0"), "t.toml").unwrap_err();
        assert!(
            e.to_string().contains("regularisation_speed_m_s = 0"),
            "{e}"
        );
    }
}
