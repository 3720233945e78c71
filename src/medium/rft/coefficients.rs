//! The RFT coefficient file (TOML) that scenes reference (`medium.coefficients`) and
//! `sandswim calibrate-rft` writes:
//!
//! ```toml
//! [law]                               # read by the medium
//! form = "area"                       # "area" (default: the per-area law, law.rs) or "rod"
//! c_s_n_m3 = 2.1e4                    # C_S (N/m³)
//! c_f_n_m3 = 8.0e3                    # C_F (N/m³)
//! gamma0 = 1.9                        # γ₀
//! regularisation_speed_m_s = 1e-3     # v₀
//! [uncertainty]                       # 1σ of the fit (optional, not used by the medium)
//! c_s_n_m3 = 1.0e3
//! c_f_n_m3 = 5.0e2
//! gamma0 = 0.3
//! [validity]                          # where η was checked against the DEM (optional,
//!                                     # validity.rs: runs outside it are warned)
//! [calibration]                       # provenance, free-form (optional)
//! [[data]]                            # the DEM points of the fit, free-form (optional)
//! ```
//!
//! With `form = "rod"`, `[law]` holds the fields of [`RodLaw`] (rod.rs) and `[uncertainty]`
//! those of [`RodUncertainty`].

use super::law::{Law, RftLaw};
use super::rod::RodLaw;
use super::validity::Validity;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// 1σ uncertainties of the fitted per-area coefficients.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Uncertainty {
    pub c_s_n_m3: f64,
    pub c_f_n_m3: f64,
    pub gamma0: f64,
}

/// 1σ uncertainties of the fitted rod coefficients.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RodUncertainty {
    pub c_s_perp_n_m: f64,
    pub c_f_perp_n_m: f64,
    pub gamma0: f64,
    pub depth_exponent_perp: f64,
    pub c_f_par_n_m: f64,
    pub c_s_par_n_m: f64,
    pub depth_exponent_par: f64,
}

/// The uncertainties of either form.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LawUncertainty {
    Area(Uncertainty),
    Rod(RodUncertainty),
}

/// A whole coefficient file.
#[derive(Clone, Debug)]
pub struct CoefficientFile {
    pub law: Law,
    pub uncertainty: Option<LawUncertainty>,
    pub validity: Option<Validity>,
    pub calibration: Option<toml::Table>,
    pub data: Vec<toml::Table>,
}

/// The file as TOML sees it; `law` and `uncertainty` are read by the form.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    law: toml::Table,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    uncertainty: Option<toml::Table>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    validity: Option<Validity>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    calibration: Option<toml::Table>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    data: Vec<toml::Table>,
}

fn table<T: Serialize>(v: &T) -> Result<toml::Table> {
    toml::Table::try_from(v).map_err(|e| Error::run(format!("cannot write RFT coefficients: {e}")))
}

impl CoefficientFile {
    /// Parses and checks `text`; `what` names the file in errors.
    pub fn from_toml(text: &str, what: &str) -> Result<CoefficientFile> {
        let bad = |e: &dyn std::fmt::Display| Error::input(format!("RFT coefficients {what}: {e}"));
        let raw: RawFile = toml::from_str(text).map_err(|e| bad(&e))?;
        let mut law = raw.law;
        let form = match law.remove("form") {
            None => "area".to_string(),
            Some(toml::Value::String(s)) => s,
            Some(v) => {
                return Err(bad(&format!("law.form = {v}: must be \"area\" or \"rod\"")));
            }
        };
        let section = |name: &str, e: toml::de::Error| bad(&format!("[{name}] ({form} form): {e}"));
        let (law, uncertainty) = match form.as_str() {
            "area" => (
                Law::Area(
                    toml::Value::Table(law)
                        .try_into::<RftLaw>()
                        .map_err(|e| section("law", e))?,
                ),
                raw.uncertainty
                    .map(|u| {
                        toml::Value::Table(u)
                            .try_into::<Uncertainty>()
                            .map(LawUncertainty::Area)
                    })
                    .transpose()
                    .map_err(|e| section("uncertainty", e))?,
            ),
            "rod" => (
                Law::Rod(
                    toml::Value::Table(law)
                        .try_into::<RodLaw>()
                        .map_err(|e| section("law", e))?,
                ),
                raw.uncertainty
                    .map(|u| {
                        toml::Value::Table(u)
                            .try_into::<RodUncertainty>()
                            .map(LawUncertainty::Rod)
                    })
                    .transpose()
                    .map_err(|e| section("uncertainty", e))?,
            ),
            other => {
                return Err(bad(&format!(
                    "law.form = \"{other}\": must be \"area\" or \"rod\""
                )));
            }
        };
        let f = CoefficientFile {
            law,
            uncertainty,
            validity: raw.validity,
            calibration: raw.calibration,
            data: raw.data,
        };
        f.validate(what)?;
        Ok(f)
    }

    pub fn load(path: &Path) -> Result<CoefficientFile> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// Area: finite coefficients, γ₀ ≥ 0, v₀ > 0. Rod: `RodLaw::invalid_field`. Validity:
    /// `Validity::check`.
    pub fn validate(&self, what: &str) -> Result<()> {
        if let Some(v) = &self.validity {
            v.check(what)?;
        }
        let fail = |field: &str, v: f64, valid: &str| {
            Err(Error::input(format!(
                "RFT coefficients {what}: law.{field} = {v}: {valid}"
            )))
        };
        let l = match &self.law {
            Law::Area(l) => l,
            Law::Rod(r) => {
                return match r.invalid_field() {
                    Some((field, v, valid)) => fail(field, v, valid),
                    None => Ok(()),
                };
            }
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
        let mut law = match &self.law {
            Law::Area(l) => table(l)?,
            Law::Rod(l) => table(l)?,
        };
        law.insert("form".into(), toml::Value::String(self.law.form().into()));
        let raw = RawFile {
            law,
            uncertainty: match &self.uncertainty {
                None => None,
                Some(LawUncertainty::Area(u)) => Some(table(u)?),
                Some(LawUncertainty::Rod(u)) => Some(table(u)?),
            },
            validity: self.validity.clone(),
            calibration: self.calibration.clone(),
            data: self.data.clone(),
        };
        let body = toml::to_string(&raw)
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
        let e =
            CoefficientFile::from_toml(&format!("{GOOD}form = \"rods\"\n"), "t.toml").unwrap_err();
        assert!(e.to_string().contains("t.toml: law.form = \"rods\""), "{e}");
    }

    const ROD: &str = "[law]\nform = \"rod\"\nreference_depth_m = 0.05\nc_s_perp_n_m = 10.0\n\
        c_f_perp_n_m = 12.0\ngamma0 = 2.0\ndepth_exponent_perp = 0.5\nc_f_par_n_m = 20.0\n\
        c_s_par_n_m = -5.0\ndepth_exponent_par = 1.0\nregularisation_speed_m_s = 1e-3\n";

    /// The rod form round-trips; its fields are checked by name; area fields are refused in it.
    #[test]
    fn rod_form_round_trips_and_names_bad_fields() {
        let f = CoefficientFile::from_toml(ROD, "r.toml").unwrap();
        assert_eq!(f.law.form(), "rod");
        let back = CoefficientFile::from_toml(&f.to_toml("x").unwrap(), "r2").unwrap();
        assert_eq!(back.law, f.law);
        let e = CoefficientFile::from_toml(&ROD.replace("= 0.5", "= -0.5"), "r.toml").unwrap_err();
        assert!(
            e.to_string()
                .contains("r.toml: law.depth_exponent_perp = -0.5"),
            "{e}"
        );
        let e =
            CoefficientFile::from_toml(&ROD.replace("c_s_par", "c_s_parr"), "r.toml").unwrap_err();
        assert!(
            e.to_string().contains("r.toml") && e.to_string().contains("c_s_parr"),
            "{e}"
        );
        let e =
            CoefficientFile::from_toml(&format!("{ROD}c_s_n_m3 = 1.0\n"), "r.toml").unwrap_err();
        assert!(e.to_string().contains("c_s_n_m3"), "{e}");
        let e =
            CoefficientFile::from_toml(&format!("{ROD}[uncertainty]\nc_s_n_m3 = 1.0\n"), "r.toml")
                .unwrap_err();
        assert!(
            e.to_string().contains("uncertainty") && e.to_string().contains("c_s_n_m3"),
            "{e}"
        );
    }
}
