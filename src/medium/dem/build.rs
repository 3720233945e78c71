//! A DEM scene's `medium` section → [`DemMedium`]: the bed loaded (or poured) and replicated
//! (`"auto"`: for the robot's path), the robot's root buried below its surface, the margin and
//! cost warnings, and the world built from the bed's grains minus those inside the robot, with
//! the scene's µ_bp, contact law, gravity, dt, skin, precision and active region.

use super::bed_source::{load_bed_unreplicated, NO_BED};
use super::margins::{auto_replicate, bed_margin_warnings, BED_MARGIN_DIAMETERS};
use super::section::{DemSection, Replicate};
use super::watchdog::{cost_warning, CostEstimate};
use super::{Bed, DemMedium, DemWorld, DtInfo, WatchdogParams};
use crate::error::{Error, Result};
use crate::math::Vector;
use crate::medium::build::{MediumPlan, SceneContext, StepChoice, SwimPath};
use crate::medium::grains::{overlapping_particles, GrainLaw};
use crate::medium::Medium;
use crate::step::{LinkShapes, LinkState};

/// The bed of a DEM scene: the saved file `bed`, or `bed_spec` built and cached as
/// `<spec stem>.bed` next to the spec (reused while `Bed::check_matches` accepts it), with
/// the hash (`fsio::hash_hex`) of the bed file's bytes as read (a `.bed` or LAMMPS file, or
/// the spec's cache; for a bed poured on this run, the bytes it is saved as, which for
/// `builtin:` specs are never written), before any `bed_replicate`; then replicated
/// (`"auto"`: the fewest copies for the robot's path, [`auto_replicate`]).
pub fn scene_bed(sec: &DemSection, ctx: &SceneContext) -> Result<(Bed, String)> {
    let (tile, hash, [rx, ry]) = scene_tile(sec, ctx)?;
    if (rx, ry) == (1, 1) {
        Ok((tile, hash))
    } else {
        Ok((tile.replicate(rx, ry)?, hash))
    }
}

/// [`scene_bed`] before the copies: the bed as read, its hash, and the copies in x and y
/// that `bed_replicate` asks for.
pub fn scene_tile(sec: &DemSection, ctx: &SceneContext) -> Result<(Bed, String, [usize; 2])> {
    let source = ctx.source;
    let (loaded, hash) = load_bed_unreplicated(
        sec.bed.as_deref(),
        sec.bed_spec.as_deref(),
        &*ctx.resolve,
        sec.threads,
    )
    .map_err(|e| match e {
        Error::Input(m) if m == NO_BED => {
            Error::input(format!("scene {source}: medium: give bed or bed_spec"))
        }
        e => e,
    })?;
    let copies = match &sec.bed_replicate {
        Replicate::Counts(r) => *r,
        Replicate::Auto(_) => {
            let Some(path) = (ctx.swim_path)()? else {
                return Err(Error::input(format!(
                    "scene {source}: medium.bed_replicate = \"auto\" sizes the bed for the wave \
                     controller's path; with this controller give the copies, e.g. [5, 2]"
                )));
            };
            let r = auto_replicate(&loaded, &path);
            let c = loaded.spec().container.size;
            eprintln!(
                "bed_replicate = \"auto\": {r:?} → {:.3} × {:.3} m for a {:.3} m robot that \
                 sways ±{:.3} m and travels ≤ {:.3} m, {BED_MARGIN_DIAMETERS} grains of margin",
                c[0] * r[0] as f64,
                c[1] * r[1] as f64,
                path.body_length,
                path.envelope,
                path.travel
            );
            r
        }
    };
    Ok((loaded, hash, copies))
}

/// What the step depends on in `bed`'s grains under `sec`'s law: the lightest grain, the
/// smallest diameter, and k after `medium.contact` (the same for the DEM and LAMMPS, which run
/// the same grains and law). The robot removes grains but never the lightest's kind.
pub fn bed_grain_law(bed: &Bed, sec: &DemSection) -> GrainLaw {
    let s = &bed.states;
    let law = sec.run_contact(bed.spec().dem_config(1).contact);
    GrainLaw {
        lightest_mass_kg: s
            .iter()
            .map(|p| p.density * 4.0 / 3.0 * std::f64::consts::PI * p.radius.powi(3))
            .fold(f64::INFINITY, f64::min),
        smallest_diameter_m: 2.0 * s.iter().map(|p| p.radius).fold(f64::INFINITY, f64::min),
        k: law.k,
    }
}

/// Where a DEM scene puts the robot's root: the bed's horizontal centre, or `position_m`'s x, y
/// when either is non-zero, at the bed surface minus `burial_depth_m` (`position_m`'s z is
/// ignored).
pub fn dem_root_position(bed: &Bed, position_m: [f64; 3], burial_depth_m: f64) -> [f64; 3] {
    let size = bed.spec().container.size;
    let (x, y) = if position_m[0] != 0.0 || position_m[1] != 0.0 {
        (position_m[0], position_m[1])
    } else {
        (0.5 * size[0], 0.5 * size[1])
    };
    [x, y, bed.meta.surface_height - burial_depth_m]
}

/// [`dem_root_position`], refused when it puts the robot below the floor (scene `source`).
pub fn checked_root_position(
    bed: &Bed,
    position_m: [f64; 3],
    burial_depth_m: f64,
    source: &str,
) -> Result<[f64; 3]> {
    let p = dem_root_position(bed, position_m, burial_depth_m);
    if p[2] <= 0.0 {
        return Err(Error::input(format!(
            "scene {source}: medium.burial_depth_m = {burial_depth_m}: puts the robot below the \
             floor (bed surface at {:.4} m)",
            bed.meta.surface_height
        )));
    }
    Ok(p)
}

/// A DEM scene with its bed loaded.
pub struct DemPlan {
    pub section: DemSection,
    pub bed: Bed,
    /// See [`scene_bed`].
    pub bed_hash: String,
    source: String,
    gravity_z: f64,
    duration_s: f64,
}

impl DemPlan {
    /// Loads the bed of `section` ([`scene_bed`]).
    pub fn new(section: &DemSection, ctx: &SceneContext) -> Result<DemPlan> {
        let (bed, bed_hash) = scene_bed(section, ctx)?;
        Ok(DemPlan {
            section: section.clone(),
            bed,
            bed_hash,
            source: ctx.source.to_string(),
            gravity_z: ctx.gravity_m_s2[2],
            duration_s: ctx.duration_s,
        })
    }

    /// The DEM medium for a robot already placed (`links`, `shapes`): the bed's particles
    /// minus those overlapping any link shape, with µ_bp and gravity from the scene, stepping
    /// with `step` (under `"auto"` its impacts are watched against the estimate).
    pub fn medium(
        &self,
        links: &[LinkState],
        shapes: &[LinkShapes],
        step: &StepChoice,
    ) -> Result<DemMedium> {
        let (sec, bed) = (&self.section, &self.bed);
        let mut cfg = bed.spec().dem_config(sec.threads);
        cfg.contact = sec.run_contact(cfg.contact);
        cfg.skin = sec.verlet_skin;
        cfg.pair_precision = sec.pair_precision;
        cfg.gravity = -self.gravity_z;
        cfg.dt = Some(step.dt_s);
        let world = DemWorld::new(cfg.clone(), &bed.states)?;
        let remove = overlapping_particles(&world, links, shapes);
        drop(world);
        if let Some(ar) = sec.active_region.as_ref().filter(|a| a.enabled) {
            let n = bed.states.len() as f64;
            let d_mean = 2.0 * bed.states.iter().map(|p| p.radius).sum::<f64>() / n;
            cfg.activity = Some(ar.resolve(d_mean));
        }
        let mut keep = Vec::with_capacity(bed.states.len() - remove.len());
        let mut r = remove.iter().peekable();
        for (id, st) in bed.states.iter().enumerate() {
            if r.peek().is_some_and(|&&x| x as usize == id) {
                r.next();
            } else {
                keep.push(*st);
            }
        }
        let mut medium = DemMedium::new(DemWorld::new(cfg, &keep)?, step.dt_s)?;
        if let Some(e) = step.estimate.filter(|_| step.auto) {
            medium.set_assumed_impacts(e);
        }
        Ok(medium)
    }

    /// The lightest grain, the smallest diameter and k after the scene's overrides.
    pub fn grain_law(&self) -> GrainLaw {
        bed_grain_law(&self.bed, &self.section)
    }

    /// The pre-run cost warning for `particles` grains stepping with `dt_s` (see
    /// `dem::watchdog::cost_warning`), or `None` when the run is estimated under an hour.
    pub fn cost_warning(&self, particles: usize, dt_s: f64) -> Option<String> {
        let (sec, bed) = (&self.section, &self.bed);
        let steps = (self.duration_s / dt_s).round() as u64;
        let est = CostEstimate::new(particles, steps, sec.threads);
        let m_min = bed
            .states
            .iter()
            .map(|s| s.density * 4.0 / 3.0 * std::f64::consts::PI * s.radius.powi(3))
            .fold(f64::INFINITY, f64::min);
        let info = DtInfo::new(
            m_min,
            bed.spec().contact.k,
            WatchdogParams::default().v_char,
        );
        let active_region = sec.active_region.as_ref().is_some_and(|a| a.enabled);
        cost_warning(
            &est,
            particles,
            self.duration_s,
            dt_s,
            info.default_dt,
            sec.threads,
            active_region,
        )
    }
}

impl MediumPlan for DemPlan {
    fn input_hash(&self) -> Option<String> {
        Some(self.bed_hash.clone())
    }

    /// [`dem_root_position`], refused when it puts the robot below the floor.
    fn root_position(&self, position_m: [f64; 3]) -> Result<[f64; 3]> {
        let depth = self.section.burial_depth_m;
        checked_root_position(&self.bed, position_m, depth, &self.source)
    }

    fn free_surface_height(&self) -> Option<f64> {
        Some(self.bed.meta.surface_height)
    }

    /// [`bed_margin_warnings`] along the robot's path (none without one).
    fn start_warnings(&self, start: Vector, path: Option<SwimPath>) -> Vec<String> {
        let Some(path) = path else {
            return Vec::new();
        };
        bed_margin_warnings(
            &self.bed,
            start,
            path.body_length,
            path.envelope,
            path.travel,
        )
    }

    fn grain_law(&self) -> Option<GrainLaw> {
        Some(DemPlan::grain_law(self))
    }

    fn build(
        &self,
        links: &[LinkState],
        shapes: &[LinkShapes],
        step: &StepChoice,
    ) -> Result<Box<dyn Medium>> {
        Ok(Box::new(self.medium(links, shapes, step)?))
    }

    fn medium_warnings(&self, medium: &dyn Medium, dt_s: f64) -> Vec<String> {
        self.cost_warning(medium.particle_count(), dt_s)
            .into_iter()
            .collect()
    }
}
