//! Value checks serde cannot express. Each error names the scene, the field, the value and
//! what would be valid.

use super::schema::*;
use crate::error::{Error, Result};

struct Check<'a> {
    source: &'a str,
}

impl Check<'_> {
    fn fail(&self, field: &str, value: impl std::fmt::Display, valid: &str) -> Error {
        Error::input(format!("scene {}: {field} = {value}: {valid}", self.source))
    }

    fn positive(&self, field: &str, v: f64) -> Result<()> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(self.fail(field, v, "must be a finite number > 0"))
        }
    }

    fn non_negative(&self, field: &str, v: f64) -> Result<()> {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(self.fail(field, v, "must be a finite number ≥ 0"))
        }
    }

    fn finite(&self, field: &str, v: &[f64]) -> Result<()> {
        if v.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(self.fail(field, format!("{v:?}"), "must be finite numbers"))
        }
    }

    fn servo(&self, prefix: &str, s: &ServoOverride) -> Result<()> {
        if let Some(v) = s.kp {
            self.non_negative(&format!("{prefix}kp"), v)?;
        }
        if let Some(v) = s.kd {
            self.non_negative(&format!("{prefix}kd"), v)?;
        }
        if let Some(v) = s.max_torque_n_m {
            self.positive(&format!("{prefix}max_torque_n_m"), v)?;
        }
        if let Some(v) = s.max_speed_rad_s {
            self.positive(&format!("{prefix}max_speed_rad_s"), v)?;
        }
        if let Some(v) = s.deadband_rad {
            self.non_negative(&format!("{prefix}deadband_rad"), v)?;
        }
        if let Some(v) = s.resolution_rad {
            self.non_negative(&format!("{prefix}resolution_rad"), v)?;
        }
        if let Some(v) = s.rate_hz {
            self.positive(&format!("{prefix}rate_hz"), v)?;
        }
        Ok(())
    }
}

/// Checks every value of `scene`.
pub fn validate(scene: &Scene, source: &str) -> Result<()> {
    let c = Check { source };
    c.positive("time.duration_s", scene.time.duration_s)?;
    if let Some(dt) = scene.time.dt_s.seconds() {
        c.positive("time.dt_s", dt)?;
        if dt > scene.time.duration_s {
            return Err(c.fail(
                "time.dt_s",
                dt,
                &format!(
                    "is longer than time.duration_s = {}; use a smaller step",
                    scene.time.duration_s
                ),
            ));
        }
    }
    c.finite("gravity_m_s2", &scene.gravity_m_s2)?;
    c.finite("robot.position_m", &scene.robot.position_m)?;
    c.finite("robot.heading_deg", &[scene.robot.heading_deg])?;
    for (name, v) in &scene.robot.joint_angles_rad {
        c.finite(&format!("robot.joint_angles_rad.{name}"), &[*v])?;
    }
    c.servo("servo.", &scene.servo.all())?;
    for (name, s) in &scene.servo.joints {
        c.servo(&format!("servo.joints.{name}."), s)?;
    }
    c.positive("output.sample_hz", scene.output.sample_hz)?;
    c.non_negative("output.frames_hz", scene.output.frames_hz)?;
    match &scene.controller {
        ControllerSection::Wave {
            frequency_hz,
            periods_on_body,
            amplitude_over_wavelength,
            joint_amplitude_rad,
            ramp_s,
            rate_hz,
        } => {
            c.positive("controller.frequency_hz", *frequency_hz)?;
            c.positive("controller.periods_on_body", *periods_on_body)?;
            c.non_negative("controller.ramp_s", *ramp_s)?;
            if let Some(r) = rate_hz {
                c.positive("controller.rate_hz", *r)?;
            }
            match (amplitude_over_wavelength, joint_amplitude_rad) {
                (Some(a), None) => c.positive("controller.amplitude_over_wavelength", *a)?,
                (None, Some(a)) => c.non_negative("controller.joint_amplitude_rad", *a)?,
                _ => {
                    return Err(Error::input(format!(
                        "scene {source}: controller: give exactly one of \
                         amplitude_over_wavelength (A/λ, e.g. 0.2) or joint_amplitude_rad"
                    )))
                }
            }
        }
        ControllerSection::Process {
            command,
            rate_hz,
            timeout_s,
            latency_ticks,
            ..
        } => {
            if command.is_empty() || command[0].is_empty() {
                return Err(c.fail(
                    "controller.command",
                    format!("{command:?}"),
                    "give the program and its arguments, e.g. [\"python3\", \"ctl.py\"]",
                ));
            }
            if let Some(r) = rate_hz {
                c.positive("controller.rate_hz", *r)?;
            }
            c.positive("controller.timeout_s", *timeout_s)?;
            if *latency_ticks > 1_000_000 {
                return Err(c.fail("controller.latency_ticks", latency_ticks, "must be ≤ 1e6"));
            }
        }
        ControllerSection::Trajectory { file, rate_hz, .. } => {
            if file.is_empty() {
                return Err(c.fail("controller.file", "\"\"", "give a CSV file"));
            }
            if let Some(r) = rate_hz {
                c.positive("controller.rate_hz", *r)?;
            }
        }
    }
    match &scene.medium {
        MediumSection::Vacuum {} => {}
        MediumSection::Rft(RftSection {
            coefficients,
            surface_height_m,
            burial_depth_m,
            element_size_m,
            shield_gap_m,
            rod_slices,
        }) => {
            if coefficients.is_empty() {
                return Err(c.fail(
                    "medium.coefficients",
                    "\"\"",
                    "give an RFT coefficient file, e.g. \"rft-plastic6mm.toml\"",
                ));
            }
            c.finite("medium.surface_height_m", &[*surface_height_m])?;
            c.finite("medium.burial_depth_m", &[*burial_depth_m])?;
            c.positive("medium.element_size_m", *element_size_m)?;
            c.non_negative("medium.shield_gap_m", *shield_gap_m)?;
            if !(1..=1000).contains(rod_slices) {
                return Err(c.fail("medium.rod_slices", rod_slices, "must be 1 … 1000"));
            }
        }
        MediumSection::Floor(FloorSection {
            height_m,
            mu,
            k,
            gn,
            slip_regularisation_m_s,
        }) => {
            c.finite("medium.height_m", &[*height_m])?;
            c.non_negative("medium.mu", *mu)?;
            c.positive("medium.k", *k)?;
            c.non_negative("medium.gn", *gn)?;
            c.positive("medium.slip_regularisation_m_s", *slip_regularisation_m_s)?;
        }
        // the LAMMPS medium reads the DEM's section (its own refusals: `medium::lammps::build`)
        MediumSection::Dem(section) | MediumSection::Lammps(section) => {
            let DemSection {
                bed,
                bed_spec,
                bed_replicate,
                mu_body_particle,
                contact,
                threads,
                burial_depth_m,
                verlet_skin,
                active_region,
                pair_precision: _,
                tangential_history,
                rolling_resistance,
            } = section;
            contact.validate(&format!("scene {source}: medium.contact"))?;
            // keys of per-contact state, which only LAMMPS keeps
            let native = matches!(scene.medium, MediumSection::Dem(_));
            let lammps_only = |key: &str, what: &str| {
                Error::input(format!(
                    "scene {source}: medium.{key}: the native DEM has no {what} (it keeps no \
                     per-contact state); run it with medium.kind = \"lammps\" (docs/lammps.md \
                     \"Beyond one machine\"), or remove the key for the paper's law"
                ))
            };
            if let Some(t) = tangential_history {
                t.validate(&format!("scene {source}: medium.tangential_history"))?;
                if native {
                    return Err(lammps_only("tangential_history", "tangential spring"));
                }
            }
            if let Some(r) = rolling_resistance {
                r.validate(&format!("scene {source}: medium.rolling_resistance"))?;
                if native {
                    return Err(lammps_only("rolling_resistance", "rolling resistance"));
                }
            }
            if let Some(ar) = active_region {
                // grain size is not known before the bed is read: check with a nominal one
                // (only wake_distance_m depends on it, and that is checked when given)
                ar.resolve(1e-3)
                    .validate(&format!("scene {source}: medium.active_region"))?;
            }
            let given = |b: &Option<String>| b.as_ref().is_some_and(|b| !b.is_empty());
            if !given(bed) && !given(bed_spec) {
                return Err(Error::input(format!(
                    "scene {source}: medium: give bed (a .bed or LAMMPS .data file), bed_spec \
                     (a bed spec TOML, built and cached), or both (the spec's bed kept at bed)"
                )));
            }
            match bed_replicate {
                Replicate::Counts(r) if r.iter().any(|&r| r == 0 || r > 64) => {
                    return Err(c.fail(
                        "medium.bed_replicate",
                        format!("{r:?}"),
                        "copies in x and y must be 1 … 64",
                    ));
                }
                Replicate::Auto(w) if w != "auto" => {
                    return Err(c.fail(
                        "medium.bed_replicate",
                        format!("{w:?}"),
                        "give copies in x and y, e.g. [5, 2], or \"auto\"",
                    ));
                }
                _ => {}
            }
            c.non_negative("medium.mu_body_particle", *mu_body_particle)?;
            if *threads == 0 || *threads > 1024 {
                return Err(c.fail("medium.threads", threads, "must be 1 … 1024"));
            }
            c.finite("medium.burial_depth_m", &[*burial_depth_m])?;
            if !(*verlet_skin > 0.0 && *verlet_skin <= 1.0) {
                return Err(c.fail(
                    "medium.verlet_skin",
                    verlet_skin,
                    "must be in (0, 1] (a fraction of the largest grain diameter)",
                ));
            }
            let g = scene.gravity_m_s2;
            if g[0] != 0.0 || g[1] != 0.0 || g[2] > 0.0 {
                return Err(c.fail(
                    "gravity_m_s2",
                    format!("{g:?}"),
                    "with a grain bed (medium.kind = \"dem\" or \"lammps\") gravity must point \
                     along −z (or be zero)",
                ));
            }
        }
    }
    Ok(())
}
