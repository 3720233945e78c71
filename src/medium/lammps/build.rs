//! A `kind = "lammps"` scene's medium section → the LAMMPS medium: the bed, burial, margins
//! and the removal of the grains inside the robot are the DEM's ([`DemPlan`]), so both engines
//! start from the same grains with the same ids; what LAMMPS cannot do is refused by name.

use crate::error::{Error, Result};
use crate::math::Vector;
use crate::medium::build::{MediumPlan, SceneContext, SwimPath};
use crate::medium::dem::{DemPlan, DemSection, PairPrecision};
use crate::medium::Medium;
use crate::step::{LinkShapes, LinkState};

/// A LAMMPS scene with its bed loaded (by the DEM's plan).
pub struct LammpsPlan {
    dem: DemPlan,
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
        Ok(LammpsPlan {
            dem: DemPlan::new(section, ctx)?,
        })
    }
}

impl MediumPlan for LammpsPlan {
    fn input_hash(&self) -> Option<String> {
        self.dem.input_hash()
    }

    fn root_position(&self, position_m: [f64; 3]) -> Result<[f64; 3]> {
        self.dem.root_position(position_m)
    }

    fn start_warnings(&self, start: Vector, path: Option<SwimPath>) -> Vec<String> {
        self.dem.start_warnings(start, path)
    }

    #[cfg(feature = "lammps")]
    fn build(&self, links: &[LinkState], shapes: &[LinkShapes]) -> Result<Box<dyn Medium>> {
        use super::engine::{LammpsBed, LammpsMedium};
        // the DEM medium the scene would have: the bed minus the grains inside the robot, the
        // contact law after the scene's overrides (built on every rank, deterministically)
        let native = self.dem.medium(links, shapes)?;
        let world = native.world();
        let cfg = world.config();
        let bed = LammpsBed {
            states: world.states(),
            size: cfg.container.size,
            periodic: cfg.container.periodic,
        };
        let medium = LammpsMedium::new(
            &bed,
            cfg.contact,
            self.dem.section.tangential_history,
            cfg.gravity,
            world.dt(),
            self.dem.section.verlet_skin,
            cfg.watchdog.max_tunnel_fraction,
        )?;
        Ok(Box::new(medium))
    }

    #[cfg(not(feature = "lammps"))]
    fn build(&self, _links: &[LinkState], _shapes: &[LinkShapes]) -> Result<Box<dyn Medium>> {
        unreachable!("LammpsPlan::new refuses the scene without the lammps feature")
    }

    /// The DEM's cost warning is for sandswim's own engine; LAMMPS's cost is its own.
    fn medium_warnings(&self, _medium: &dyn Medium) -> Vec<String> {
        Vec::new()
    }
}
