//! The medium the robot moves in. Vacuum, a rigid floor, DEM and RFT all answer the same
//! question — "given these link states, what wrench acts on each link?" — so the robot,
//! controllers, metrics and outputs never know which medium they talk to.

pub mod build;
pub mod contact_law;
pub mod dem;
pub mod floor;
pub mod grains;
pub mod lammps;
pub mod rft;
pub mod vacuum;

use crate::error::Result;
use crate::math::Vector;
use crate::step::{LinkShapes, LinkState, Wrench};

/// A medium: computes one wrench per link and advances its own state.
///
/// Per step the simulation calls `link_wrenches` with the links' state at time t (the medium
/// stores the reactions on itself), steps the robot, then calls `advance`.
pub trait Medium: Send {
    /// Scene keyword of this medium ("vacuum", "floor", "dem", "lammps", "rft").
    fn kind(&self) -> &'static str;

    /// Wrench on every link at time `time`. `out` has one entry per link and is zeroed by
    /// the caller.
    fn link_wrenches(
        &mut self,
        time: f64,
        links: &[LinkState],
        shapes: &[LinkShapes],
        out: &mut [Wrench],
    ) -> Result<()>;

    /// Advances the medium's own state by `dt` (DEM integrates its particles).
    fn advance(&mut self, _dt: f64) -> Result<()> {
        Ok(())
    }

    /// Linear momentum of the medium's own moving matter (kg·m/s; DEM: the particles at their
    /// current, half-step velocities). Zero for media without state.
    fn momentum(&self) -> Vector {
        Vector::ZERO
    }

    /// Fraction of the particles being integrated, for media with an active region.
    fn active_fraction(&self) -> Option<f64> {
        None
    }

    /// Time average of [`active_fraction`](Self::active_fraction) over the steps so far.
    fn mean_active_fraction(&self) -> Option<f64> {
        None
    }

    /// Number of simulated particles (0 for continuum media).
    fn particle_count(&self) -> usize {
        0
    }

    /// The physical parameters in force (for the run's summary), e.g. DEM's contact law after
    /// the scene's overrides; empty for media without such parameters.
    fn parameters(&self) -> Vec<(&'static str, f64)> {
        Vec::new()
    }

    /// Seconds spent in the medium's own sub-stages so far (for the run's profile), e.g. DEM's
    /// robot–particle coupling.
    fn stage_seconds(&self) -> Vec<(&'static str, f64)> {
        Vec::new()
    }

    /// Counts of the medium's own work done by this process (for the run's summary), e.g.
    /// DEM's neighbour rebuilds; a resumed run counts from its resume, like its timers.
    fn work_counts(&self) -> Vec<(&'static str, u64)> {
        Vec::new()
    }

    /// The fastest impacts so far, for grain media that watch them
    /// (`grains::impact_watch`); `None` for the others.
    fn impacts(&self) -> Option<crate::medium::grains::Impacts> {
        None
    }

    /// What the user should know about the run so far (DEM: impacts faster than the step
    /// was chosen for); the summary lists them after the set-up's warnings.
    fn run_warnings(&self) -> Vec<String> {
        Vec::new()
    }

    /// Why this medium's state cannot go into a checkpoint (`None`: it can). The LAMMPS
    /// medium's grains live in LAMMPS, spread over the ranks.
    fn checkpoint_refusal(&self) -> Option<String> {
        None
    }

    /// Appends the medium's dynamic state to a checkpoint (nothing for stateless media: vacuum,
    /// floor and RFT compute each step's wrenches from the link states alone); wall-time
    /// counters are written as 0 unless `timers`.
    fn save_state(&self, _w: &mut Vec<u8>, _timers: bool) {}

    /// Restores what [`save_state`](Self::save_state) wrote, into a medium built from the
    /// same scene.
    fn restore_state(&mut self, _r: &mut crate::binio::Reader<'_>) -> Result<()> {
        Ok(())
    }

    /// The medium's particles as one VTK PolyData document, for frames (None: nothing to show).
    fn particle_frame(&self) -> Option<String> {
        None
    }

    /// The grains' state for a library caller (the Python package's `grains()`): `None` for
    /// media without grains, and for the LAMMPS medium, whose grains are spread over the MPI
    /// ranks.
    fn grains(&self) -> Option<Grains> {
        None
    }
}

/// Every grain of a particle medium, in the order of the grains' ids, which is the same at
/// every step (the engine's own storage order changes when it re-sorts by grid cell).
#[derive(Clone, Debug, Default)]
pub struct Grains {
    /// Centres (m, world frame).
    pub positions: Vec<Vector>,
    /// Velocities (m/s, world frame) at the simulation's time: synchronised with the
    /// positions, not the half-step velocities the engine keeps between steps.
    pub velocities: Vec<Vector>,
    /// Radii (m).
    pub radii: Vec<f64>,
}
