//! A `kind = "lammps"` scene's medium section → the LAMMPS medium. The bed is read as the DEM
//! reads it but never replicated here: LAMMPS reads the bed as it is and makes the copies
//! itself (`replicate`), each rank holding only its own part, and each rank removes the grains
//! of its part that the robot overlaps (`engine::LammpsMedium::new`). The robot's burial and
//! the margins come from the replicated bed's geometry ([`Bed::replicated_geometry`], the
//! same to the bit as the DEM's), and the grains keep the DEM's ids, so both engines start
//! from the same grains. What LAMMPS cannot do is refused by name.

use crate::error::{Error, Result};
use crate::math::Vector;
use crate::medium::build::{MediumPlan, SceneContext, StepChoice, SwimPath};
use crate::medium::dem::build::{bed_grain_law, checked_root_position, scene_tile};
use crate::medium::dem::margins::bed_margin_warnings;
use crate::medium::dem::{Bed, DemSection, PairPrecision};
use crate::medium::grains::GrainLaw;
use crate::medium::Medium;
use crate::step::{LinkShapes, LinkState};

/// A LAMMPS scene with its bed read (once, unreplicated).
#[cfg_attr(not(feature = "lammps"), allow(dead_code))]
pub struct LammpsPlan {
    section: DemSection,
    /// The bed as read, and the copies LAMMPS makes of it.
    tile: Bed,
    copies: [usize; 2],
    /// The replicated bed's spec, surface and packing, without its grains.
    geometry: Bed,
    bed_hash: String,
    source: String,
    gravity_z: f64,
}

impl LammpsPlan {
    pub fn new(section: &DemSection, ctx: &SceneContext) -> Result<LammpsPlan> {
        let source = ctx.source;
        if !cfg!(feature = "lammps") {
            return Err(Error::input(format!(
                "scene {source}: medium.kind = \"lammps\" needs the lammps feature: this \
                 sandswim was built without it; rebuild with `cargo build --release --features \
                 lammps` after `apt install liblammps-dev libopenmpi-dev openmpi-bin` \
                 (docs/lammps.md \"Beyond one machine\"), or use medium.kind = \"dem\""
            )));
        }
        if section.active_region.as_ref().is_some_and(|a| a.enabled) {
            return Err(Error::input(format!(
                "scene {source}: medium.active_region: LAMMPS integrates every grain (it has no \
                 active region); remove the section or set medium.active_region.enabled = \
                 false, and compare with kind = \"dem\" run the same way"
            )));
        }
        if let Some(v) = section.contact.v_reg {
            return Err(Error::input(format!(
                "scene {source}: medium.contact.v_reg = {v}: LAMMPS's friction ramp has no \
                 slip-speed scale (it is the native law as v_reg → 0); remove the key"
            )));
        }
        if section.pair_precision != PairPrecision::F64 {
            return Err(Error::input(format!(
                "scene {source}: medium.pair_precision = \"{}\": LAMMPS computes the grain law \
                 in f64 only; remove the key",
                section.pair_precision.name()
            )));
        }
        let (tile, bed_hash, [rx, ry]) = scene_tile(section, ctx)?;
        let geometry = tile.replicated_geometry(rx, ry)?;
        Ok(LammpsPlan {
            section: section.clone(),
            tile,
            copies: [rx, ry],
            geometry,
            bed_hash,
            source: source.to_string(),
            gravity_z: ctx.gravity_m_s2[2],
        })
    }
}

impl MediumPlan for LammpsPlan {
    fn input_hash(&self) -> Option<String> {
        Some(self.bed_hash.clone())
    }

    fn root_position(&self, position_m: [f64; 3]) -> Result<[f64; 3]> {
        let depth = self.section.burial_depth_m;
        checked_root_position(&self.geometry, position_m, depth, &self.source)
    }

    fn free_surface_height(&self) -> Option<f64> {
        Some(self.geometry.meta.surface_height)
    }

    fn start_warnings(&self, start: Vector, path: Option<SwimPath>) -> Vec<String> {
        let Some(p) = path else {
            return Vec::new();
        };
        bed_margin_warnings(&self.geometry, start, p.body_length, p.envelope, p.travel)
    }

    /// The DEM's (the same grains under the same law): "auto" gives both engines one step.
    fn grain_law(&self) -> Option<GrainLaw> {
        Some(bed_grain_law(&self.tile, &self.section))
    }

    /// (LAMMPS's grains live in LAMMPS: their impacts are not watched here.)
    #[cfg(feature = "lammps")]
    fn build(
        &self,
        links: &[LinkState],
        shapes: &[LinkShapes],
        step: &StepChoice,
    ) -> Result<Box<dyn Medium>> {
        use super::engine::{LammpsBed, LammpsMedium};
        let sec = &self.section;
        // the contact law as the DEM would run it: the bed's, then the scene's overrides
        let cfg = self.tile.spec().dem_config(1);
        let law = sec.run_contact(cfg.contact);
        law.validate(&format!("scene {}: medium.contact", self.source))?;
        let c = &self.tile.spec().container;
        let bed = LammpsBed {
            states: self.tile.states.clone(),
            size: c.size,
            periodic: c.periodic,
            copies: self.copies,
        };
        let medium = LammpsMedium::new(
            &bed,
            law,
            sec.tangential_history,
            sec.rolling_resistance,
            -self.gravity_z,
            step.dt_s,
            sec.verlet_skin,
            cfg.watchdog.max_tunnel_fraction,
            links,
            shapes,
        )?;
        Ok(Box::new(medium))
    }

    #[cfg(not(feature = "lammps"))]
    fn build(
        &self,
        _links: &[LinkState],
        _shapes: &[LinkShapes],
        _step: &StepChoice,
    ) -> Result<Box<dyn Medium>> {
        unreachable!("LammpsPlan::new refuses the scene without the lammps feature")
    }

    /// The DEM's cost warning is for sandswim's own engine; LAMMPS's cost is its own.
    fn medium_warnings(&self, _medium: &dyn Medium, _dt_s: f64) -> Vec<String> {
        Vec::new()
    }
}
