//! `sandswim calibrate-rft SPEC.toml --out FILE.toml`: fit the RFT law to DEM rod drags.
//!
//! The spec names a bed (as a DEM scene's medium does: `bed` and/or `bed_spec`, relative to
//! the spec), a rod (a box), the drag (one speed, a travel with a transient, angles ψ and
//! depths) and the RFT discretisation. Every (ψ, depth) pair is dragged through the DEM bed
//! (`drag`), the law's C_S, C_F, γ₀ are fitted (`fit`), and the coefficient file is written
//! with the fit's 1σ uncertainties, the provenance and every DEM point, next to a plot of data
//! against fit (`plot`: FILE.svg / FILE.png).
//!
//! The form fitted is the per-area law (`fit`) or the per-length rod law (`fit_rod`), chosen
//! by [`Form`]. `refit` fits either form again to the `[[data]]` of an existing coefficient file
//! (no drags).

pub mod drag;
pub mod fit;
pub mod fit_rod;
pub mod plot;
pub mod swim_fit;

use crate::error::{Error, Result};
use crate::medium::dem::margins::BED_MARGIN_DIAMETERS;
use crate::medium::dem::Bed;
use crate::medium::rft::{
    CoefficientFile, Law, DEFAULT_ELEMENT_SIZE, DEFAULT_REGULARISATION_SPEED,
};
use drag::{dem_drag, DemDragSettings, RodDrag};
use fit::Point;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The calibration spec (TOML).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationSpec {
    /// A bed file (.bed or LAMMPS .data/.data.gz), relative to the spec.
    #[serde(default)]
    pub bed: Option<String>,
    /// A bed spec (TOML), built once and cached (see a DEM scene's `medium.bed_spec`).
    #[serde(default)]
    pub bed_spec: Option<String>,
    #[serde(default = "one_by_one")]
    pub bed_replicate: [usize; 2],
    /// Body–particle friction µ_bp.
    #[serde(default = "paper_mu_bp")]
    pub mu_body_particle: f64,
    #[serde(default = "one")]
    pub threads: usize,
    #[serde(default = "default_dt")]
    pub dt_s: f64,
    pub rod: RodSection,
    pub drag: DragSection,
    #[serde(default)]
    pub rft: RftSection,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RodSection {
    /// Length (along its axis), width, height (m).
    pub size_m: [f64; 3],
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DragSection {
    pub speed_m_s: f64,
    /// Distance dragged (m), of which the first `transient_m` is not averaged.
    pub travel_m: f64,
    pub transient_m: f64,
    /// Blocks of the averaging window for the standard error.
    #[serde(default = "eight")]
    pub blocks: usize,
    /// ψ between rod axis and velocity (degrees, 0 … 90).
    pub angles_deg: Vec<f64>,
    /// Depths of the rod's centre below the surface (m).
    pub depths_m: Vec<f64>,
}

#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RftSection {
    #[serde(default = "default_element")]
    pub element_size_m: f64,
    #[serde(default = "default_v0")]
    pub regularisation_speed_m_s: f64,
}

impl Default for RftSection {
    fn default() -> Self {
        RftSection {
            element_size_m: DEFAULT_ELEMENT_SIZE,
            regularisation_speed_m_s: DEFAULT_REGULARISATION_SPEED,
        }
    }
}

fn one_by_one() -> [usize; 2] {
    [1, 1]
}
fn paper_mu_bp() -> f64 {
    0.27
}
fn one() -> usize {
    1
}
fn eight() -> usize {
    8
}
fn default_dt() -> f64 {
    1e-5
}
fn default_element() -> f64 {
    DEFAULT_ELEMENT_SIZE
}
fn default_v0() -> f64 {
    DEFAULT_REGULARISATION_SPEED
}

/// A spec read from a file, with the directory its paths are relative to.
pub struct LoadedSpec {
    pub spec: CalibrationSpec,
    pub source: String,
    pub base_dir: PathBuf,
}

impl LoadedSpec {
    pub fn load(path: &Path) -> Result<LoadedSpec> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let source = path.display().to_string();
        let spec: CalibrationSpec = toml::from_str(&text)
            .map_err(|e| Error::input(format!("calibration spec {source}: {e}")))?;
        let l = LoadedSpec {
            spec,
            source,
            base_dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
        };
        l.validate()?;
        Ok(l)
    }

    fn fail(&self, field: &str, v: impl std::fmt::Display, valid: &str) -> Error {
        Error::input(format!(
            "calibration spec {}: {field} = {v}: {valid}",
            self.source
        ))
    }

    fn positive(&self, field: &str, v: f64) -> Result<()> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(self.fail(field, v, "must be a finite number > 0"))
        }
    }

    /// Checks that need no bed.
    fn validate(&self) -> Result<()> {
        let s = &self.spec;
        for (k, v) in s.rod.size_m.iter().enumerate() {
            self.positive(&format!("rod.size_m[{k}]"), *v)?;
        }
        self.positive("dt_s", s.dt_s)?;
        self.positive("drag.speed_m_s", s.drag.speed_m_s)?;
        self.positive("drag.travel_m", s.drag.travel_m)?;
        if !(s.drag.transient_m >= 0.0 && s.drag.transient_m < s.drag.travel_m) {
            return Err(self.fail(
                "drag.transient_m",
                s.drag.transient_m,
                &format!("must be ≥ 0 and below drag.travel_m = {}", s.drag.travel_m),
            ));
        }
        if s.drag.blocks < 2 {
            return Err(self.fail("drag.blocks", s.drag.blocks, "must be ≥ 2 (standard error)"));
        }
        if s.drag.angles_deg.is_empty() || s.drag.depths_m.is_empty() {
            return Err(self.fail(
                "drag.angles_deg / drag.depths_m",
                "[]",
                "give at least one angle and one depth (≥ 2 points in all)",
            ));
        }
        for a in &s.drag.angles_deg {
            if !(0.0..=90.0).contains(a) {
                return Err(self.fail("drag.angles_deg", a, "angles must be within 0 … 90°"));
            }
        }
        for d in &s.drag.depths_m {
            self.positive("drag.depths_m", *d)?;
        }
        if s.threads == 0 || s.threads > 1024 {
            return Err(self.fail("threads", s.threads, "must be 1 … 1024"));
        }
        if !(s.mu_body_particle.is_finite() && s.mu_body_particle >= 0.0) {
            return Err(self.fail("mu_body_particle", s.mu_body_particle, "must be ≥ 0"));
        }
        self.positive("rft.element_size_m", s.rft.element_size_m)?;
        self.positive(
            "rft.regularisation_speed_m_s",
            s.rft.regularisation_speed_m_s,
        )?;
        Ok(())
    }

    pub fn load_bed(&self) -> Result<Bed> {
        let s = &self.spec;
        let resolve = |p: &str| {
            let p = PathBuf::from(p);
            if p.is_absolute() {
                p
            } else {
                self.base_dir.join(p)
            }
        };
        crate::medium::dem::bed_source::load_bed(
            s.bed.as_deref(),
            s.bed_spec.as_deref(),
            &resolve,
            s.bed_replicate,
            s.threads,
        )
        .map_err(|e| match e {
            Error::Input(m) => Error::input(format!("calibration spec {}: {m}", self.source)),
            e => e,
        })
    }

    /// The rods of the fit, angles outer, depths inner.
    pub fn rods(&self) -> Vec<RodDrag> {
        let s = &self.spec;
        s.drag
            .angles_deg
            .iter()
            .flat_map(|a| {
                s.drag.depths_m.iter().map(move |d| RodDrag {
                    size_m: s.rod.size_m,
                    angle_deg: *a,
                    depth_m: *d,
                    speed_m_s: s.drag.speed_m_s,
                })
            })
            .collect()
    }

    pub fn drag_settings(&self) -> DemDragSettings {
        let s = &self.spec;
        DemDragSettings {
            travel_m: s.drag.travel_m,
            transient_m: s.drag.transient_m,
            blocks: s.drag.blocks,
            dt_s: s.dt_s,
            mu_body_particle: s.mu_body_particle,
            threads: s.threads,
        }
    }
}

/// Checks that the rod stays buried, `BED_MARGIN_DIAMETERS` grains above the floor, away from
/// the walls or its own periodic image, and clear of its own wake across a periodic x.
pub fn check_clearance(bed: &Bed, rod: &RodDrag, travel_m: f64, what: &str) -> Result<()> {
    let spec = bed.spec();
    let margin = BED_MARGIN_DIAMETERS * spec.particles.diameter;
    let h = 0.5 * rod.size_m[2];
    let surface = bed.meta.surface_height;
    let (ex, ey) = rod.extent_xy();
    let [lx, ly, _] = spec.container.size;
    let fail = |m: String| {
        Err(Error::input(format!(
            "{what}: rod at ψ = {}°, depth {} m: {m} (margin {margin:.3} m = \
             {BED_MARGIN_DIAMETERS} grain diameters)",
            rod.angle_deg, rod.depth_m
        )))
    };
    if rod.depth_m < h {
        return fail(format!(
            "its top ({:.3} m above its centre) is above the bed surface; depths must be ≥ {h} m",
            h
        ));
    }
    let floor_gap = surface - rod.depth_m - h;
    if floor_gap < margin {
        return fail(format!(
            "its bottom is {floor_gap:.3} m above the floor (bed surface at {surface:.3} m); use \
             a shallower depth or a deeper bed"
        ));
    }
    let side_gap = if spec.container.periodic[1] {
        ly - ey
    } else {
        0.5 * (ly - ey)
    };
    if side_gap < margin {
        return fail(format!(
            "it spans {ey:.3} m across a {ly:.3} m box in y, leaving {side_gap:.3} m; widen the bed"
        ));
    }
    let x_gap = if spec.container.periodic[0] {
        lx - ex - travel_m
    } else {
        0.5 * (lx - ex - travel_m)
    };
    if x_gap < margin {
        return fail(format!(
            "travelling {travel_m} m with an extent of {ex:.3} m in a {lx:.3} m box leaves \
             {x_gap:.3} m ahead (to its own wake, or a wall); shorten drag.travel_m or lengthen \
             the bed (bed_replicate)"
        ));
    }
    Ok(())
}

/// The form of the law to fit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Form {
    /// The per-area sand-swimming law on surface elements (`medium::rft::law`).
    Area,
    /// The per-length rod law on each link's axis (`medium::rft::rod`).
    Rod,
    /// The rod law's end-face variant: F∥ split into skin and a leading end face (the rod's
    /// width), shielded between links (`RodLaw::end_face_width_m`).
    RodEnds,
}

impl std::str::FromStr for Form {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Form, String> {
        match s {
            "area" => Ok(Form::Area),
            "rod" => Ok(Form::Rod),
            "rod-ends" => Ok(Form::RodEnds),
            _ => Err(format!(
                "form = {s:?}: must be \"area\", \"rod\" or \"rod-ends\""
            )),
        }
    }
}

/// Fits `form` to the points.
pub fn fit_form(form: Form, points: &[Point], v0: f64, element_size_m: f64) -> Result<fit::Fit> {
    match form {
        Form::Area => fit::fit(points, v0, element_size_m),
        Form::Rod => fit_rod::fit_rod(points, v0, element_size_m, 0.0),
        Form::RodEnds => {
            let w = points.first().map_or(0.0, |p| p.rod.size_m[1]);
            fit_rod::fit_rod(points, v0, element_size_m, w)
        }
    }
}

impl Form {
    fn flag(self) -> &'static str {
        match self {
            Form::Area => "",
            Form::Rod => " --form rod",
            Form::RodEnds => " --form rod-ends",
        }
    }
}

/// The comment header of a coefficient file of `law`'s form fitted to drags.
fn header(law: &Law, how: &str) -> String {
    format!(
        "{};\n{how} (sandswim {}).\n[uncertainty] is 1σ of the fit; [[data]] are the DEM points \
         with the fit's predictions (rft_*).",
        form_header(law),
        env!("CARGO_PKG_VERSION")
    )
}

/// The lines of a coefficient file's header that say what its law is.
fn form_header(law: &Law) -> &'static str {
    match law {
        Law::Area(_) => {
            "RFT coefficients of the per-area sand-swimming law (src/medium/rft/law.rs)\n\
             Per area and per depth: σ∥ = C_F cos ψ + C_S (1 − sin ψ), σ⊥ = C_S sin β₀ + C_F sin ψ,\n\
             tan β₀ = γ₀ sin ψ"
        }
        Law::Rod(l) if l.end_face_width_m > 0.0 => {
            "RFT coefficients of the per-length rod law, end-face variant (src/medium/rft/rod.rs)\n\
             Per length (N/m at reference_depth_m): F⊥ = [C_S⊥ sin β₀ + C_F⊥ sin ψ] (|z|/z_ref)^p⊥,\n\
             tan β₀ = γ₀ sin ψ; skin F∥ = [C_F∥ cos ψ + C_S∥ (1 − sin ψ)] (|z|/z_ref)^p∥; an\n\
             unshielded leading end face gets end_face_width_m × F⊥/ℓ(ψ′), sin ψ′ = cos ψ"
        }
        Law::Rod(_) => {
            "RFT coefficients of the per-length rod law (src/medium/rft/rod.rs)\n\
             Per length (N/m at reference_depth_m): F⊥ = [C_S⊥ sin β₀ + C_F⊥ sin ψ] (|z|/z_ref)^p⊥,\n\
             tan β₀ = γ₀ sin ψ; F∥ = [C_F∥ cos ψ + C_S∥ (1 − sin ψ)] (|z|/z_ref)^p∥"
        }
    }
}

/// What `calibrate` did.
pub struct Calibration {
    pub file: CoefficientFile,
    pub fit: fit::Fit,
    pub measured: Vec<plot::Measured>,
    pub particles: usize,
    pub wall_s: f64,
}

/// Runs the spec's drags, fits, writes `out` (TOML) and its plot.
pub fn calibrate(l: &LoadedSpec, out: &Path, form: Form) -> Result<Calibration> {
    let t0 = std::time::Instant::now();
    let bed = l.load_bed()?;
    let settings = l.drag_settings();
    let rods = l.rods();
    for rod in &rods {
        check_clearance(
            &bed,
            rod,
            settings.travel_m,
            &format!("calibration spec {}", l.source),
        )?;
    }
    let mut measured = Vec::new();
    let mut particles = 0;
    for (k, rod) in rods.iter().enumerate() {
        let r = dem_drag(&bed, rod, &settings)?;
        particles = r.particles;
        eprintln!(
            "  [{}/{}] ψ = {:4.1}°, depth {:.3} m: F∥ = {:.4} ± {:.4} N, F⊥ = {:.4} ± {:.4} N, \
             lift {:.4} ± {:.4} N ({} steps, {:.0} s)",
            k + 1,
            rods.len(),
            rod.angle_deg,
            rod.depth_m,
            r.mean.parallel,
            r.std_error.parallel,
            r.mean.perpendicular,
            r.std_error.perpendicular,
            r.mean.lift,
            r.std_error.lift,
            r.steps,
            r.wall_s
        );
        measured.push((
            plot::Measured {
                point: Point {
                    rod: *rod,
                    force: r.mean,
                },
                se_parallel: r.std_error.parallel,
                se_perpendicular: r.std_error.perpendicular,
            },
            r,
        ));
    }
    let points: Vec<Point> = measured.iter().map(|(m, _)| m.point).collect();
    let rft = l.spec.rft;
    let f = fit_form(
        form,
        &points,
        rft.regularisation_speed_m_s,
        rft.element_size_m,
    )?;
    let wall_s = t0.elapsed().as_secs_f64();
    let file = coefficient_file(l, &bed, &f, &measured, wall_s);
    let how = format!(
        "fitted to DEM rod drags by `sandswim calibrate-rft {} --out {}{}`, {:.0} s wall",
        l.source,
        out.display(),
        form.flag(),
        wall_s
    );
    let text = file.to_toml(&header(&f.law, &how))?;
    std::fs::write(out, text).map_err(|e| Error::io(out, e))?;
    let measured: Vec<plot::Measured> = measured.into_iter().map(|(m, _)| m).collect();
    plot::calibration_plot(out, &measured, f.law, rft.element_size_m);
    Ok(Calibration {
        file,
        fit: f,
        measured,
        particles,
        wall_s,
    })
}

fn coefficient_file(
    l: &LoadedSpec,
    bed: &Bed,
    f: &fit::Fit,
    measured: &[(plot::Measured, drag::DemDragResult)],
    wall_s: f64,
) -> CoefficientFile {
    use toml::Value;
    let s = &l.spec;
    let mut cal = toml::Table::new();
    let arr = |v: &[f64]| Value::Array(v.iter().map(|x| Value::Float(*x)).collect());
    cal.insert("spec".into(), Value::String(l.source.clone()));
    cal.insert("bed".into(), Value::String(bed.meta.source.clone()));
    cal.insert(
        "bed_surface_m".into(),
        Value::Float(bed.meta.surface_height),
    );
    cal.insert(
        "grain_diameter_m".into(),
        Value::Float(bed.spec().particles.diameter),
    );
    cal.insert("particles".into(), Value::Integer(bed.states.len() as i64));
    cal.insert("mu_pp".into(), Value::Float(bed.spec().contact.mu_pp));
    cal.insert("mu_body_particle".into(), Value::Float(s.mu_body_particle));
    cal.insert("rod_size_m".into(), arr(&s.rod.size_m));
    cal.insert("speed_m_s".into(), Value::Float(s.drag.speed_m_s));
    cal.insert("travel_m".into(), Value::Float(s.drag.travel_m));
    cal.insert("transient_m".into(), Value::Float(s.drag.transient_m));
    cal.insert("blocks".into(), Value::Integer(s.drag.blocks as i64));
    cal.insert("dt_s".into(), Value::Float(s.dt_s));
    cal.insert("element_size_m".into(), Value::Float(s.rft.element_size_m));
    cal.insert("residual_rms_n".into(), Value::Float(f.residual_rms_n));
    cal.insert("wall_s".into(), Value::Float(wall_s.round()));
    let data = measured
        .iter()
        .zip(&f.predicted)
        .map(|((m, r), p)| {
            let mut t = toml::Table::new();
            let rod = m.point.rod;
            for (k, v) in [
                ("angle_deg", rod.angle_deg),
                ("depth_m", rod.depth_m),
                ("dem_parallel_n", r.mean.parallel),
                ("dem_parallel_se_n", r.std_error.parallel),
                ("dem_perpendicular_n", r.mean.perpendicular),
                ("dem_perpendicular_se_n", r.std_error.perpendicular),
                ("dem_lift_n", r.mean.lift),
                ("dem_lift_se_n", r.std_error.lift),
                ("rft_parallel_n", p.parallel),
                ("rft_perpendicular_n", p.perpendicular),
            ] {
                t.insert(k.into(), Value::Float(v));
            }
            t
        })
        .collect();
    CoefficientFile {
        law: f.law,
        uncertainty: Some(f.sigma),
        // a new law has been checked on no swim yet (validity.rs)
        validity: None,
        calibration: Some(cal),
        data,
    }
}

/// The points, their standard errors and the rod, speed and element size of an existing
/// coefficient file's `[[data]]` and `[calibration]`.
pub fn file_points(file: &CoefficientFile, what: &str) -> Result<(Vec<plot::Measured>, f64)> {
    let bad = |m: String| Error::input(format!("RFT coefficients {what}: {m}"));
    let cal = file
        .calibration
        .as_ref()
        .ok_or_else(|| bad("no [calibration] section (rod size, speed) to refit from".into()))?;
    let num = |t: &toml::Table, k: &str, sect: &str| -> Result<f64> {
        match t.get(k) {
            Some(toml::Value::Float(x)) => Ok(*x),
            Some(toml::Value::Integer(i)) => Ok(*i as f64),
            _ => Err(bad(format!("{sect}.{k}: missing or not a number"))),
        }
    };
    let size = match cal.get("rod_size_m") {
        Some(toml::Value::Array(a)) if a.len() == 3 => {
            let v: Vec<f64> = a.iter().filter_map(|x| x.as_float()).collect();
            if v.len() != 3 || v.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
                return Err(bad("calibration.rod_size_m: must be 3 numbers > 0".into()));
            }
            [v[0], v[1], v[2]]
        }
        _ => {
            return Err(bad(
                "calibration.rod_size_m: missing or not 3 numbers".into()
            ))
        }
    };
    let speed = num(cal, "speed_m_s", "calibration")?;
    let h = num(cal, "element_size_m", "calibration").unwrap_or(DEFAULT_ELEMENT_SIZE);
    if file.data.is_empty() {
        return Err(bad("no [[data]] points to refit".into()));
    }
    let measured = file
        .data
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let sect = format!("data[{i}]");
            Ok(plot::Measured {
                point: Point {
                    rod: drag::RodDrag {
                        size_m: size,
                        angle_deg: num(t, "angle_deg", &sect)?,
                        depth_m: num(t, "depth_m", &sect)?,
                        speed_m_s: speed,
                    },
                    force: drag::RodForce {
                        parallel: num(t, "dem_parallel_n", &sect)?,
                        perpendicular: num(t, "dem_perpendicular_n", &sect)?,
                        lift: num(t, "dem_lift_n", &sect).unwrap_or(0.0),
                    },
                },
                se_parallel: num(t, "dem_parallel_se_n", &sect).unwrap_or(0.0),
                se_perpendicular: num(t, "dem_perpendicular_se_n", &sect).unwrap_or(0.0),
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok((measured, h))
}

/// Fits `form` to the `[[data]]` of the coefficient file `source` (no drags) and writes `out`
/// (and its plot): the provenance is copied, with `refit_from` and the new residual.
pub fn refit(source: &Path, out: &Path, form: Form) -> Result<Calibration> {
    let t0 = std::time::Instant::now();
    let what = source.display().to_string();
    let old = CoefficientFile::load(source)?;
    let (measured, h) = file_points(&old, &what)?;
    let v0 = match old.law {
        Law::Area(l) => l.regularisation_speed_m_s,
        Law::Rod(l) => l.regularisation_speed_m_s,
    };
    let points: Vec<Point> = measured.iter().map(|m| m.point).collect();
    let f = fit_form(form, &points, v0, h)?;
    let mut cal = old.calibration.clone().unwrap_or_default();
    cal.insert("refit_from".into(), toml::Value::String(what.clone()));
    cal.insert(
        "residual_rms_n".into(),
        toml::Value::Float(f.residual_rms_n),
    );
    let data = old
        .data
        .iter()
        .zip(&f.predicted)
        .map(|(t, p)| {
            let mut t = t.clone();
            t.insert("rft_parallel_n".into(), toml::Value::Float(p.parallel));
            t.insert(
                "rft_perpendicular_n".into(),
                toml::Value::Float(p.perpendicular),
            );
            t
        })
        .collect();
    let particles = cal
        .get("particles")
        .and_then(toml::Value::as_integer)
        .unwrap_or(0) as usize;
    let file = CoefficientFile {
        law: f.law,
        uncertainty: Some(f.sigma),
        // a new law has been checked on no swim yet (validity.rs)
        validity: None,
        calibration: Some(cal),
        data,
    };
    let how = format!(
        "refitted to the DEM rod drags of {what} by `sandswim calibrate-rft --refit {what} --out \
         {}{}`",
        out.display(),
        form.flag(),
    );
    std::fs::write(out, file.to_toml(&header(&f.law, &how))?).map_err(|e| Error::io(out, e))?;
    plot::calibration_plot(out, &measured, f.law, h);
    Ok(Calibration {
        file,
        fit: f,
        measured,
        particles,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}
