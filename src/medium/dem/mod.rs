//! Discrete element model of a granular bed: Hertz–Coulomb spheres (the seed paper's law,
//! [`crate::medium::grains::contact`]) in a box with a floor and walls or periodic sides ([`container`]), half Verlet
//! lists on a uniform grid ([`grid`]) and the close pairs the force pass evaluates
//! ([`close_list`]), velocity Verlet ([`integrate`]), a stability watchdog
//! ([`watchdog`]), bed building and files ([`bed`], [`lammps`]), VTK output ([`vtk`]) and a
//! throughput benchmark ([`bench`]).
//!
//! One step of [`DemWorld`]: [`DemWorld::begin_step`] (the previous step's owed second half
//! kick, this step's half kick and drift in one pass, neighbour rebuild or close-list filter
//! if needed),
//! [`DemWorld::compute_forces`] (contacts and walls), then any number of
//! [`DemWorld::add_force`] (the robot coupling adds its reactions here), then
//! [`DemWorld::finish_step`] (the second half kick becomes owed; watchdog).
//! [`DemWorld::step`] does all three. [`DemWorld::drift_and_forces`] does the first two (and
//! the active-region update) with the same results, fusing the drift into the force pass on
//! the steps where the last drift predicts the lists will last (`forces::compute_fused`).
//! Readers between steps see the kicked state ([`DemWorld::synced`]).

pub mod activity;
pub mod bed;
pub mod bed_source;
pub mod bedfile;
pub mod bench;
pub mod build;
pub mod close_list;
pub mod container;
pub mod cpu_shape;
pub mod forces;
pub mod forces_avx2;
pub mod grain_view;
pub mod grid;
pub mod integrate;
mod integrate_avx2;
pub mod lammps;
pub mod margins;
pub mod medium;
pub mod particles;
pub mod query;
pub mod section;
pub mod vtk;
pub mod watchdog;

pub use activity::ActivityParams;
pub use bed::{build_bed, Bed, BedSpec};
pub use build::DemPlan;
// The grain law and its parameters are every grain engine's (`medium::grains::contact`).
pub use crate::medium::grains::contact::{
    hertz_coulomb_force, ContactOverrides, ContactParams, PairParams,
};
pub use container::Container;
pub use forces::PairPrecision;
pub use medium::DemMedium;
pub use particles::{ParticleState, Particles, SizeDistribution};
pub use section::{ActiveRegionSection, DemSection, Replicate};
pub use watchdog::{DtInfo, WatchdogParams};

use crate::error::{Error, Result};
use crate::math::{Vector, STANDARD_GRAVITY};
use crate::medium::grains::Grain;
use close_list::CloseBudget;
use forces::{ForceCtx, OverlapMax};
use grid::{Grid, NeighbourList};
use integrate::Drift;
use particles::Acc;

/// Everything about a DEM world except the particles.
#[derive(Clone, Debug, PartialEq)]
pub struct DemConfig {
    pub container: Container,
    pub contact: ContactParams,
    /// Gravity magnitude along −z (m/s²).
    pub gravity: f64,
    /// Time step; `None` = the watchdog's default (t_c/50).
    pub dt: Option<f64>,
    /// Verlet skin as a fraction of the largest diameter (LAMMPS bench: 0.1).
    pub skin: f64,
    /// Gap of the close list (the pairs the force pass evaluates) as a fraction of the skin,
    /// in (0, 1]; 1 evaluates every Verlet pair. The forces are bitwise the same for any
    /// value (close_list.rs); it trades filter passes against force-pass work.
    pub close_gap: f64,
    /// The pair law's arithmetic ([`PairPrecision`]; f64 unless asked).
    pub pair_precision: PairPrecision,
    /// Worker threads (≥ 1).
    pub threads: usize,
    pub watchdog: WatchdogParams,
    /// Global viscous damping rate (1/s), force −γ·m·v; 0 for physics, > 0 to settle beds.
    pub damping: f64,
    /// The active region (frozen far-away particles at rest); `None` = every particle moves.
    pub activity: Option<ActivityParams>,
}

/// When a step's drift runs fused into its force pass ([`DemWorld::drift_and_forces`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fusion {
    /// When the last drift predicts the lists will last (the default).
    Predicted,
    /// Whenever no activity update is due (the forces are computed again on every step that
    /// rebuilds or filters: for tests of that path).
    Always,
    /// Never (the separate passes: for comparisons).
    Never,
}

/// Default Verlet skin as a fraction of the largest diameter (LAMMPS bench: 0.1). The paper
/// scene runs faster with 0.2 (`medium.verlet_skin`, BENCHMARKS.md): its few fast grains
/// trigger a rebuild every ≈ 19 steps at 0.1; the settled bench is ≈ 7 % slower with 0.2.
pub const DEFAULT_SKIN: f64 = 0.1;

impl DemConfig {
    pub fn new(container: Container) -> Self {
        DemConfig {
            container,
            contact: ContactParams::default(),
            gravity: STANDARD_GRAVITY,
            dt: None,
            skin: DEFAULT_SKIN,
            close_gap: close_list::GAP_OF_SKIN,
            pair_precision: PairPrecision::F64,
            threads: 1,
            watchdog: WatchdogParams::default(),
            damping: 0.0,
            activity: None,
        }
    }
}

/// A force on a particle at a point, as [`DemWorld::add_force_at`] adds it.
#[derive(Clone, Copy, Debug)]
pub struct ForceAt {
    pub id: u32,
    slot: u32,
    frozen: bool,
    force: Vector,
    torque: Vector,
}

impl ForceAt {
    /// The force (N).
    pub fn force(&self) -> Vector {
        self.force
    }
}

/// The DEM particle world.
pub struct DemWorld {
    cfg: DemConfig,
    p: Particles,
    /// Verlet lists: every pair within the skin, rebuilt when a particle moved skin/2.
    nl: NeighbourList,
    /// The pairs of `nl` within the close gap: the ones the force pass evaluates
    /// ([`close_list`]), filtered again when `close_budget` runs out.
    cl: NeighbourList,
    close_gap: f64,
    close_budget: CloseBudget,
    /// Active slots marked fast at the last close-list filter (their pairs are all kept).
    fast: Vec<bool>,
    close_filters: u64,
    /// Σ over force passes of the close-list pairs evaluated and of the active particles (the
    /// pairs per active particle, which set the force pass's cost per active particle; not
    /// kept in checkpoints, like `partial_rebuilds`).
    pairs_evaluated: u64,
    active_evaluated: u64,
    grid: Grid,
    /// The sort key of every slot at the last list install (sorted).
    slot_keys: Vec<u32>,
    /// No particle froze or woke since the last list install: the frozen slots are still the
    /// last ones, unmoved and in the cell order of `grid` (a rebuild in the same grid then
    /// sorts only the active slots).
    frozen_in_place: bool,
    /// Whether rebuilds may sort the active slots only (see `rebuild`; the same results).
    partial_resort: bool,
    /// Rebuilds that sorted the active slots only.
    partial_rebuilds: u64,
    cell_start: Vec<u32>,
    x_ref: Vec<Vector>,
    /// None: run serially on the caller's thread (1 thread, or too few particles to split;
    /// results are identical either way, and this avoids a cross-thread hand-off per phase).
    /// Shared so that [`in_pool`](Self::in_pool) can run the world itself on it.
    pool: Option<std::sync::Arc<rayon::ThreadPool>>,
    dt: f64,
    dt_info: DtInfo,
    skin: f64,
    time: f64,
    step: u64,
    rebuilds: u64,
    ke_ref: f64,
    ke_floor: f64,
    last_overlap: OverlapMax,
    r_min: f64,
    domain: watchdog::Domain,
    /// Time each particle (by id) has been at rest outside the wake distance (s).
    rest_time: Vec<f64>,
    /// Where each particle (by id) was when it last moved (active region).
    anchor: Vec<Vector>,
    /// Steps since the last activity update.
    since_activity: u32,
    /// Activity updates so far, and the rebuilds they made (those that froze or woke one).
    activity_updates: u64,
    activity_rebuilds: u64,
    /// Frozen particles (ids) that received an external force: woken at the next update.
    touched_frozen: Vec<u32>,
    /// Body contacts with frozen particles so far (each is one step of a lost force).
    frozen_contacts: u64,
    /// Sum over finished steps of the active fraction.
    active_sum: f64,
    /// The first half kick cleared the active slots' forces after using them (true from
    /// `begin_step` to `compute_forces`, which then skips its zeroing pass).
    forces_cleared: bool,
    /// The second half kick of the last finished step is still to be applied (see
    /// [`finish_step`](Self::finish_step)).
    kick_owed: bool,
    /// What the last drift saw, from which the next step predicts whether its lists will
    /// still do (and so whether to fuse its drift into the force pass, see
    /// [`drift_and_forces`](Self::drift_and_forces)). Only speed depends on it.
    last_drift: Drift,
    fusion: Fusion,
    /// Steps whose drift ran fused into the force pass, and those of them whose forces were
    /// computed again because the drift showed the lists stale.
    fused_steps: u64,
    fused_redos: u64,
}

impl DemWorld {
    /// A world with `states` (index = particle id).
    pub fn new(cfg: DemConfig, states: &[ParticleState]) -> Result<DemWorld> {
        cfg.container.validate("DEM")?;
        cfg.contact.validate("DEM")?;
        if states.is_empty() {
            return Err(Error::input("DEM world needs at least one particle"));
        }
        if let Some(a) = &cfg.activity {
            a.validate("medium.active_region")?;
        }
        if !(cfg.skin > 0.0 && cfg.skin.is_finite()) || cfg.threads == 0 {
            return Err(Error::input(format!(
                "DEM skin {} must be > 0 and threads {} ≥ 1",
                cfg.skin, cfg.threads
            )));
        }
        if !(cfg.close_gap > 0.0 && cfg.close_gap <= 1.0) {
            return Err(Error::input(format!(
                "DEM close_gap {} must be in (0, 1] (a fraction of the skin)",
                cfg.close_gap
            )));
        }
        let p = Particles::from_states(states)?;
        let m_min = (0..p.len())
            .map(|i| p.mass(i))
            .fold(f64::INFINITY, f64::min);
        let dt_info = DtInfo::new(m_min, cfg.contact.k, cfg.watchdog.v_char);
        let dt = cfg.dt.unwrap_or(dt_info.default_dt);
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(Error::input(format!("DEM dt = {dt} must be positive")));
        }
        let dmax = 2.0 * p.radius.iter().cloned().fold(0.0, f64::max);
        let n = p.len() as f64;
        let m_mean = (0..p.len()).map(|i| p.mass(i)).sum::<f64>() / n;
        let d_mean = 2.0 * p.radius.iter().sum::<f64>() / n;
        let p_r_min = p.radius.iter().cloned().fold(f64::INFINITY, f64::min);
        let domain = watchdog::Domain::new(cfg.container, &p, cfg.watchdog.ceiling_heights);
        let pool = if cfg.threads > 1 && p.len() > 2048 {
            Some(std::sync::Arc::new(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(cfg.threads)
                    .build()
                    .map_err(|e| {
                        Error::run(format!("cannot start {} DEM threads: {e}", cfg.threads))
                    })?,
            ))
        } else {
            None
        };
        let skin = cfg.skin * dmax;
        let close_gap = cfg.close_gap * skin;
        let mut w = DemWorld {
            skin,
            ke_floor: n * m_mean * cfg.gravity.abs().max(STANDARD_GRAVITY) * d_mean,
            cfg,
            p,
            nl: NeighbourList::default(),
            cl: NeighbourList::default(),
            close_gap,
            close_budget: CloseBudget::default(),
            fast: Vec::new(),
            close_filters: 0,
            pairs_evaluated: 0,
            active_evaluated: 0,
            grid: Grid {
                n: [1; 3],
                cell: [1.0; 3],
                z0: 0.0,
                slow: 0,
            },
            slot_keys: Vec::new(),
            frozen_in_place: false,
            partial_resort: true,
            partial_rebuilds: 0,
            cell_start: Vec::new(),
            x_ref: Vec::new(),
            pool,
            dt,
            dt_info,
            time: 0.0,
            step: 0,
            rebuilds: 0,
            activity_updates: 0,
            activity_rebuilds: 0,
            ke_ref: 0.0,
            last_overlap: OverlapMax::default(),
            r_min: p_r_min,
            domain,
            rest_time: vec![0.0; states.len()],
            anchor: states.iter().map(|s| s.pos).collect(),
            since_activity: 0,
            touched_frozen: Vec::new(),
            frozen_contacts: 0,
            forces_cleared: false,
            kick_owed: false,
            last_drift: Drift::NONE,
            fusion: Fusion::Predicted,
            fused_steps: 0,
            fused_redos: 0,
            active_sum: 0.0,
        };
        w.rebuild()?;
        w.ke_ref = w.p.kinetic_energy();
        w.compute_forces()?;
        Ok(w)
    }

    fn ctx(&self) -> ForceCtx<'_> {
        ctx_of(&self.cfg, self.r_min)
    }

    /// Wraps, sorts by cell and rebuilds the Verlet lists.
    fn rebuild(&mut self) -> Result<()> {
        // (frozen particles do not move: they were wrapped when they last moved)
        let na = self.nl.active;
        for x in self.p.pos[..na].iter_mut() {
            *x = self.cfg.container.wrap(*x);
        }
        let dmax = 2.0 * self.p.radius.iter().cloned().fold(0.0, f64::max);
        let grid = Grid::new(&self.cfg.container, dmax + self.skin, &self.p.pos)?;
        // The frozen slots, last and in cell order since the last install, have not moved and
        // keep their keys in the same grid: the stable sort of every slot would leave them where
        // they are, so then only the active slots are sorted and moved (the same slots).
        let partial = self.partial_resort && self.frozen_in_place && grid == self.grid;
        let m = if partial { na } else { self.p.len() };
        let keys = grid::sort_keys(&grid, &self.p.pos[..m], &self.p.frozen[..m]);
        let perm = grid::key_order(&grid, &keys);
        self.p.permute_prefix(&perm, self.pool.as_deref());
        let mut sorted: Vec<u32> = perm.iter().map(|&s| keys[s as usize]).collect();
        if partial {
            self.partial_rebuilds += 1;
            sorted.extend_from_slice(&self.slot_keys[m..]);
        }
        self.install_lists(grid, sorted);
        let na = self.nl.active;
        self.p.force[na..].fill(Acc::ZERO);
        self.p.torque[na..].fill(Acc::ZERO);
        self.rebuilds += 1;
        // (displacements now count from here)
        self.last_drift.d2 = 0.0;
        self.filter_close_pairs();
        Ok(())
    }

    /// The close list from the Verlet list at the current positions.
    fn filter_close_pairs(&mut self) {
        let shifts = self.cfg.container.shifts();
        let v_fast = close_list::fast_speed(self.close_gap, self.dt);
        self.fast = close_list::fast_marks(&self.p.vel[..self.nl.active], v_fast);
        self.cl = close_list::close_pairs(
            &self.nl,
            &self.p.pos,
            &self.p.radius,
            &self.fast,
            &shifts,
            self.close_gap,
            self.pool.as_deref(),
        );
        self.close_budget = CloseBudget::new(self.close_gap);
        self.close_filters += 1;
    }

    /// The grid sort key of every slot.
    fn cell_keys(&self, grid: &Grid) -> Vec<u32> {
        grid::sort_keys(grid, &self.p.pos, &self.p.frozen)
    }

    /// Neighbour lists, cell starts and reference positions for the particles in their current
    /// slot order (`keys` from [`cell_keys`](Self::cell_keys), sorted).
    fn install_lists(&mut self, grid: Grid, keys: Vec<u32>) {
        self.cell_start = grid::key_starts(&grid, &keys);
        self.nl = NeighbourList::build(
            &grid,
            &self.cfg.container,
            &self.p.pos,
            &self.p.radius,
            &keys,
            &self.cell_start,
            self.skin,
            self.pool.as_deref(),
        );
        self.grid = grid;
        self.slot_keys = keys;
        self.frozen_in_place = true;
        self.x_ref.clone_from(&self.p.pos);
    }

    fn g(&self) -> Vector {
        Vector::new(0.0, 0.0, -self.cfg.gravity)
    }

    /// First half of a step: half kick with the current forces, drift, neighbour rebuild when
    /// some particle moved more than skin/2 since the last one (else a close-list filter when
    /// its budget ran out).
    pub fn begin_step(&mut self) -> Result<()> {
        let g = self.g();
        let owed = std::mem::take(&mut self.kick_owed);
        let drift = integrate::kick_drift(
            &mut self.p,
            self.nl.active,
            &self.x_ref,
            &self.fast,
            self.dt,
            g,
            owed,
            self.pool.as_deref(),
        );
        self.forces_cleared = true;
        self.after_drift(drift)?;
        Ok(())
    }

    /// The checks and list updates after a drift: the watchdog's finiteness and step-motion
    /// checks, then a neighbour rebuild or a close-list filter when the drift made the lists
    /// stale. Returns whether the lists changed.
    fn after_drift(&mut self, drift: Drift) -> Result<bool> {
        self.last_drift = drift;
        let (step, time, dt, info) = (self.step, self.time, self.dt, &self.dt_info);
        if let Some(s) = drift.bad {
            return Err(watchdog::non_finite(step, time, self.p.id[s], dt, info));
        }
        // (named by the state it was found in: `step` steps done, before this one's forces)
        let frac = self.cfg.watchdog.max_step_fraction;
        watchdog::check_step_motion(&self.p, drift.vmax2, self.r_min, frac, step, time, dt, info)?;
        if drift.d2 > 0.25 * self.skin * self.skin {
            self.rebuild()?;
            Ok(true)
        } else if !self
            .close_budget
            .spend(self.dt, drift.vmax2_unmarked.sqrt())
        {
            self.filter_close_pairs();
            Ok(true)
        } else {
            Ok(false)
        }
    }

    /// [`begin_step`](Self::begin_step), the active-region update with `regions` (when given,
    /// see [`update_activity`](Self::update_activity)) and
    /// [`compute_forces`](Self::compute_forces): the first part of a step, with exactly
    /// their results. When the last drift predicts that this step's lists will still do
    /// (no rebuild, no filter: a grain may move twice as fast as the fastest did) and no
    /// activity update is due, the drift runs **fused into the force pass**
    /// (`forces::compute_fused`: the particle arrays streamed once instead of twice); should
    /// the drift show the lists stale after all, they are updated and the forces computed
    /// again, as the separate passes would have.
    pub fn drift_and_forces(&mut self, regions: Option<&[(Vector, Vector)]>) -> Result<()> {
        let activity = regions.and(self.cfg.activity);
        let activity_due = activity.is_some_and(|a| {
            self.since_activity + 1 >= a.update_every_steps || !self.touched_frozen.is_empty()
        });
        let fuse = match self.fusion {
            Fusion::Predicted => self.lists_will_last(),
            Fusion::Always => true,
            Fusion::Never => false,
        };
        if activity_due || !fuse {
            self.begin_step()?;
            if let Some(r) = regions {
                self.update_activity(r)?;
            }
            return self.compute_forces();
        }
        if activity.is_some() {
            // (what update_activity does when no update is due)
            self.since_activity += 1;
        }
        let st = integrate::DriftStep {
            dt: self.dt,
            g: self.g(),
            owed: std::mem::take(&mut self.kick_owed),
        };
        let ctx = ctx_of(&self.cfg, self.r_min);
        let pool = self.pool.as_deref();
        let (worst, drift) = forces::compute_fused(
            &mut self.p,
            &self.cl,
            &ctx,
            pool,
            &self.x_ref,
            &self.fast,
            &st,
        );
        self.fused_steps += 1;
        self.count_pass();
        self.forces_cleared = false;
        if self.after_drift(drift)? {
            self.fused_redos += 1;
            return self.compute_forces();
        }
        self.check_overlap(worst)
    }

    /// Whether a neighbour rebuild may sort and move only the active slots when no particle
    /// froze or woke since the last one (the default; the frozen slots would stay where they
    /// are anyway, so the results are the same bits either way: for comparisons).
    pub fn set_partial_resort(&mut self, on: bool) {
        self.partial_resort = on;
    }

    /// Rebuilds so far that sorted the active slots only (see
    /// [`set_partial_resort`](Self::set_partial_resort); not kept in checkpoints).
    pub fn partial_rebuild_count(&self) -> u64 {
        self.partial_rebuilds
    }

    /// When [`drift_and_forces`](Self::drift_and_forces) fuses the drift into the force pass
    /// (the results are the same bits for any choice; only the speed differs).
    pub fn set_fusion(&mut self, fusion: Fusion) {
        self.fusion = fusion;
    }

    /// Whether the lists are predicted to last through the next drift: the largest
    /// displacement plus two steps at the largest speed stays within skin/2, and the close
    /// budget covers a step at twice the largest unmarked speed.
    fn lists_will_last(&self) -> bool {
        let d = self.last_drift;
        let reach = d.d2.sqrt() + 2.0 * self.dt * d.vmax2.sqrt();
        reach <= 0.5 * self.skin
            && self
                .close_budget
                .would_last(self.dt, 2.0 * d.vmax2_unmarked.sqrt())
    }

    /// Contact and wall forces at the drifted positions (overwrites external forces).
    pub fn compute_forces(&mut self) -> Result<()> {
        self.count_pass();
        let ctx = ctx_of(&self.cfg, self.r_min);
        let cleared = std::mem::take(&mut self.forces_cleared);
        let worst = forces::compute(&mut self.p, &self.cl, &ctx, self.pool.as_deref(), cleared);
        self.check_overlap(worst)
    }

    /// Counts a force pass's work (see `pairs_evaluated`).
    fn count_pass(&mut self) {
        self.pairs_evaluated += self.cl.pairs() as u64;
        self.active_evaluated += self.cl.active as u64;
    }

    /// Records the force pass's largest overlap and stops the run when it is too large.
    fn check_overlap(&mut self, worst: OverlapMax) -> Result<()> {
        self.last_overlap = worst;
        if worst.ratio.is_nan() || worst.ratio > self.cfg.watchdog.max_overlap {
            return Err(watchdog::overlap(
                self.step,
                self.time,
                self.p.id[worst.slot],
                worst.ratio,
                self.cfg.watchdog.max_overlap,
                self.dt,
                &self.dt_info,
            ));
        }
        Ok(())
    }

    /// Adds an external force (at the centre) and torque to particle `id`, after
    /// [`compute_forces`](Self::compute_forces) and before [`finish_step`](Self::finish_step).
    /// A frozen particle takes no force (it does not move); it is woken at the next step.
    #[inline]
    pub fn add_force(&mut self, id: u32, force: Vector, torque: Vector) {
        let s = self.p.slot_of[id as usize] as usize;
        if self.p.frozen[s] {
            self.touch_frozen(id);
            return;
        }
        self.p.force[s] += force;
        self.p.torque[s] += torque;
    }

    fn touch_frozen(&mut self, id: u32) {
        self.touched_frozen.push(id);
        self.frozen_contacts += 1;
    }

    /// Adds force `f` acting at world point `at` (e.g. a body contact point) to particle `id`
    /// (nothing for a frozen particle, which is woken at the next step).
    pub fn add_force_at(&mut self, id: u32, f: Vector, at: Vector) {
        let t = self.force_at(id, f, at);
        self.apply_force_at(&t);
    }

    /// What [`add_force_at`](Self::add_force_at) would add, found without changing the
    /// world (so that callers can find many in parallel, then apply them in order with
    /// [`apply_force_at`](Self::apply_force_at): the same bits).
    pub fn force_at(&self, id: u32, f: Vector, at: Vector) -> ForceAt {
        let slot = self.p.slot_of[id as usize];
        let s = slot as usize;
        // lever from the centre to the image of `at` nearest the particle
        let pos = self.p.pos[s];
        let r = self.nearest_image(at, pos);
        ForceAt {
            id,
            slot,
            frozen: self.p.frozen[s],
            force: f,
            torque: (r - pos).cross(f),
        }
    }

    /// Applies a [`force_at`](Self::force_at) found since the last change of slots or
    /// activity (a neighbour rebuild).
    #[inline]
    pub fn apply_force_at(&mut self, t: &ForceAt) {
        if t.frozen {
            self.touch_frozen(t.id);
            return;
        }
        let s = t.slot as usize;
        self.p.force[s] += t.force;
        self.p.torque[s] += t.torque;
    }

    /// Ends a step: the second half kick is owed to the next [`begin_step`](Self::begin_step)
    /// (one pass over the particles for both; readers at the step boundary see the kicked
    /// state, see [`synced`](Self::synced)), then the watchdog's periodic checks. Speeds and
    /// finiteness are checked in that next pass, with this step's number.
    pub fn finish_step(&mut self) -> Result<()> {
        self.kick_owed = true;
        self.step += 1;
        self.time += self.dt;
        self.active_sum += self.active_fraction();
        let (step, time, dt, info) = (self.step, self.time, self.dt, &self.dt_info);
        if self
            .step
            .is_multiple_of(self.cfg.watchdog.check_every.max(1))
        {
            self.domain.check(&self.p, step, time, dt, info)?;
            let ke = self.kinetic_energy();
            let reference = self.ke_ref.max(self.ke_floor);
            if ke > self.cfg.watchdog.ke_growth * reference {
                return Err(watchdog::energy(
                    self.step,
                    self.time,
                    ke,
                    reference,
                    self.cfg.watchdog.ke_growth,
                    self.dt,
                    &self.dt_info,
                ));
            }
            self.ke_ref = ke;
        }
        Ok(())
    }

    /// The particle arrays with any owed half kick applied (a copy then; a borrow otherwise):
    /// the state at the end of the last step.
    pub fn synced(&self) -> std::borrow::Cow<'_, Particles> {
        if self.kick_owed {
            let mut p = self.p.clone();
            integrate::kick(&mut p, self.nl.active, self.dt, self.g());
            std::borrow::Cow::Owned(p)
        } else {
            std::borrow::Cow::Borrowed(&self.p)
        }
    }

    /// Applies an owed half kick now (before anything that changes how it would be done).
    fn sync(&mut self) {
        if std::mem::take(&mut self.kick_owed) {
            let g = self.g();
            integrate::kick(&mut self.p, self.nl.active, self.dt, g);
        }
    }

    /// The active-region update (see [`activity`]): every `update_every_steps` calls (and at
    /// once when a frozen particle was touched), freezes particles at rest outside the wake
    /// distance of the `regions` boxes and wakes those near them or next to fast neighbours;
    /// rebuilds the lists when anything changed. Call between [`begin_step`](Self::begin_step)
    /// and [`compute_forces`](Self::compute_forces). Does nothing without an active region.
    pub fn update_activity(&mut self, regions: &[(Vector, Vector)]) -> Result<()> {
        let Some(a) = self.cfg.activity else {
            return Ok(());
        };
        self.since_activity += 1;
        if self.since_activity < a.update_every_steps && self.touched_frozen.is_empty() {
            return Ok(());
        }
        let elapsed = self.since_activity as f64 * self.dt;
        self.since_activity = 0;
        self.activity_updates += 1;
        let n = self.p.len();
        let mut wake = vec![false; n];
        for id in self.touched_frozen.drain(..) {
            wake[self.p.slot_of[id as usize] as usize] = true;
        }
        // moving particles: re-anchor, and wake their frozen neighbours
        let lim2 = a.sleep_displacement_m * a.sleep_displacement_m;
        let mut moving = vec![false; self.nl.active];
        for (i, m) in moving.iter_mut().enumerate() {
            let id = self.p.id[i] as usize;
            let x = self.nearest_image(self.p.pos[i], self.anchor[id]);
            if (x - self.anchor[id]).length_squared() > lim2 {
                *m = true;
                self.anchor[id] = self.p.pos[i];
                let nl = &self.nl;
                for &e in &nl.entries[nl.start[i] as usize..nl.start[i + 1] as usize] {
                    if e & grid::ONE_SIDED != 0 {
                        wake[(e & grid::SLOT_MASK) as usize] = true;
                    }
                }
            }
        }
        let mut changed = false;
        let near_box = self.near_regions(regions, a.wake_distance_m);
        for (s, (wake_s, &near)) in wake.iter().zip(&near_box).enumerate() {
            let x = self.p.pos[s];
            let id = self.p.id[s] as usize;
            if self.p.frozen[s] {
                if near || *wake_s {
                    self.p.frozen[s] = false;
                    self.rest_time[id] = 0.0;
                    self.anchor[id] = x;
                    changed = true;
                }
            } else if near || moving[s] {
                self.rest_time[id] = 0.0;
            } else {
                self.rest_time[id] += elapsed;
                if self.rest_time[id] >= a.sleep_time_s {
                    self.p.frozen[s] = true;
                    self.p.vel[s] = Vector::ZERO;
                    self.p.omega[s] = Vector::ZERO;
                    changed = true;
                }
            }
        }
        if changed {
            self.frozen_in_place = false;
            self.activity_rebuilds += 1;
            self.rebuild()?;
        }
        Ok(())
    }

    /// For each slot, whether its sphere is within `wake` of a region box (nearest periodic
    /// image). The costly part of an activity update, and it only reads the world: on the
    /// world's threads, in chunks (the same answers for any thread count).
    fn near_regions(&self, regions: &[(Vector, Vector)], wake: f64) -> Vec<bool> {
        let c = &self.cfg.container;
        let period = [0, 1].map(|k| c.periodic[k].then_some(c.size[k]));
        let hull = activity::RegionHull::of(regions, period);
        let near = |s: usize| {
            let x = self.p.pos[s];
            let reach = wake + self.p.radius[s];
            let beyond = hull.as_ref().is_none_or(|h| h.surely_beyond(x, reach));
            !beyond
                && regions.iter().any(|&(lo, hi)| {
                    let xi = self.nearest_image(x, 0.5 * (lo + hi));
                    crate::math::box_distance2(xi, lo, hi) <= reach * reach
                })
        };
        let mut out = vec![false; self.p.len()];
        const CHUNK: usize = 4096;
        let fill = |(k, chunk): (usize, &mut [bool])| {
            for (i, o) in chunk.iter_mut().enumerate() {
                *o = near(k * CHUNK + i);
            }
        };
        match self.pool.as_deref() {
            Some(pool) => pool.install(|| {
                use rayon::prelude::*;
                out.par_chunks_mut(CHUNK).enumerate().for_each(fill)
            }),
            None => out.chunks_mut(CHUNK).enumerate().for_each(fill),
        }
        out
    }

    /// Appends the world's dynamic state to `w` for a checkpoint (see `crate::checkpoint`):
    /// the particles in their current slot order with their forces, the positions at the last
    /// neighbour rebuild (`x_ref`, from which [`restore_state`](Self::restore_state) rebuilds
    /// the same lists without re-sorting), the active-region bookkeeping and the counters.
    /// Everything else (container, contact law, dt limits, domain) comes from the scene.
    pub fn save_state(&self, w: &mut Vec<u8>) {
        use crate::binio::Writer;
        // the state at the step boundary (an owed half kick applied: resuming then does it as
        // a separate pass, with the same arithmetic)
        let p = &*self.synced();
        let v = |x: Vector| [x.x, x.y, x.z];
        w.put_u64(p.len() as u64);
        for s in 0..p.len() {
            w.put_u32(p.id[s]);
            w.put_u8(p.frozen[s] as u8);
            for x in [
                p.pos[s],
                p.vel[s],
                p.omega[s],
                p.force[s].vec(),
                p.torque[s].vec(),
                self.x_ref[s],
            ] {
                w.put_vec3(v(x));
            }
        }
        for id in 0..p.len() {
            w.put_f64(self.rest_time[id]);
            w.put_vec3(v(self.anchor[id]));
        }
        w.put_u64(self.touched_frozen.len() as u64);
        for &id in &self.touched_frozen {
            w.put_u32(id);
        }
        for x in [
            self.dt,
            self.time,
            self.ke_ref,
            self.active_sum,
            self.cfg.damping,
        ] {
            w.put_f64(x);
        }
        w.put_f64(self.last_overlap.ratio);
        w.put_u64(self.last_overlap.slot as u64);
        for x in [self.step, self.rebuilds, self.frozen_contacts] {
            w.put_u64(x);
        }
        w.put_u32(self.since_activity);
    }

    /// Restores the state written by [`save_state`](Self::save_state) into a world built from
    /// the same bed and configuration: same particle count, ids a permutation of them.
    pub fn restore_state(&mut self, r: &mut crate::binio::Reader<'_>) -> Result<()> {
        let bad = |what: &str| Error::input(format!("checkpoint: DEM state: {what}"));
        let n = r
            .count(4 + 1 + 18 * 8)
            .ok_or_else(|| bad("truncated particles"))?;
        if n != self.p.len() {
            return Err(bad(&format!(
                "{n} particles, the scene's bed has {}",
                self.p.len()
            )));
        }
        let vec = |r: &mut crate::binio::Reader<'_>| {
            r.vec3()
                .map(|a| Vector::new(a[0], a[1], a[2]))
                .ok_or_else(|| bad("truncated particles"))
        };
        let mut seen = vec![false; n];
        let mut perm = Vec::with_capacity(n);
        let (mut frozen, mut arrays) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for _ in 0..n {
            let id = r.u32().ok_or_else(|| bad("truncated particles"))? as usize;
            if id >= n || std::mem::replace(&mut seen[id], true) {
                return Err(bad(&format!("particle id {id} out of range or repeated")));
            }
            perm.push(self.p.slot_of[id]);
            frozen.push(match r.u8() {
                Some(0) => false,
                Some(1) => true,
                _ => return Err(bad("frozen flag not 0 or 1")),
            });
            let mut a = [Vector::ZERO; 6];
            for x in a.iter_mut() {
                *x = vec(r)?;
            }
            if !a.iter().all(|x| x.is_finite()) {
                return Err(bad(&format!("particle {id}: non-finite state")));
            }
            arrays.push(a);
        }
        let mut rest_time = Vec::with_capacity(n);
        let mut anchor = Vec::with_capacity(n);
        for _ in 0..n {
            rest_time.push(r.f64().ok_or_else(|| bad("truncated activity"))?);
            anchor.push(vec(r)?);
        }
        let k = r.count(4).ok_or_else(|| bad("truncated activity"))?;
        let mut touched = Vec::with_capacity(k);
        for _ in 0..k {
            let id = r.u32().ok_or_else(|| bad("truncated activity"))?;
            if id as usize >= n {
                return Err(bad(&format!("touched particle id {id} out of range")));
            }
            touched.push(id);
        }
        let mut f = [0.0; 6];
        for x in f.iter_mut() {
            *x = r.f64().ok_or_else(|| bad("truncated counters"))?;
        }
        let [dt, time, ke_ref, active_sum, damping, overlap] = f;
        let slot = r.u64().ok_or_else(|| bad("truncated counters"))? as usize;
        let mut c = [0u64; 3];
        for x in c.iter_mut() {
            *x = r.u64().ok_or_else(|| bad("truncated counters"))?;
        }
        let since = r.u32().ok_or_else(|| bad("truncated counters"))?;
        if slot >= n.max(1) || !(dt > 0.0 && dt.is_finite()) {
            return Err(bad("counters out of range"));
        }
        if frozen.windows(2).any(|w| w[0] && !w[1]) {
            return Err(bad("frozen particles not in the last slots"));
        }

        self.p.permute(&perm);
        for (s, (a, fr)) in arrays.iter().zip(&frozen).enumerate() {
            self.p.frozen[s] = *fr;
            self.p.pos[s] = a[5];
        }
        // The lists exactly as the last rebuild made them: the same grid and lists from the
        // same positions in the same slot order (no wrap, no sort: they were done then).
        let dmax = 2.0 * self.p.radius.iter().cloned().fold(0.0, f64::max);
        let grid = Grid::new(&self.cfg.container, dmax + self.skin, &self.p.pos)?;
        let keys = self.cell_keys(&grid);
        if keys.windows(2).any(|k| k[0] > k[1]) {
            return Err(bad("the slots are not in the neighbour grid's cell order"));
        }
        self.install_lists(grid, keys);
        for (s, a) in arrays.iter().enumerate() {
            self.p.pos[s] = a[0];
            self.p.vel[s] = a[1];
            self.p.omega[s] = a[2];
            self.p.force[s] = a[3].into();
            self.p.torque[s] = a[4].into();
        }
        // (the close list needs only to hold every pair close at the restored positions:
        // which superset it is changes no force bit, see close_list.rs)
        self.filter_close_pairs();
        self.rest_time = rest_time;
        self.anchor = anchor;
        self.forces_cleared = false;
        self.kick_owed = false;
        self.touched_frozen = touched;
        self.dt = dt;
        self.time = time;
        self.ke_ref = ke_ref;
        self.active_sum = active_sum;
        self.cfg.damping = damping;
        self.last_overlap = OverlapMax {
            ratio: overlap,
            slot,
        };
        [self.step, self.rebuilds, self.frozen_contacts] = c;
        self.since_activity = since;
        Ok(())
    }

    /// Fraction of the particles that are active (1 without an active region).
    pub fn active_fraction(&self) -> f64 {
        self.nl.active as f64 / self.p.len() as f64
    }

    /// Time average of [`active_fraction`](Self::active_fraction) over the steps so far.
    pub fn mean_active_fraction(&self) -> f64 {
        if self.step == 0 {
            self.active_fraction()
        } else {
            self.active_sum / self.step as f64
        }
    }

    /// How much list and activity work the world has done so far, by kind (for a run's
    /// summary: what a step's cost is made of).
    pub fn work_counts(&self) -> Vec<(&'static str, u64)> {
        vec![
            ("neighbour_rebuilds", self.rebuilds),
            ("rebuilds_sorting_active_slots_only", self.partial_rebuilds),
            ("rebuilds_for_activity", self.activity_rebuilds),
            ("close_list_filters", self.close_filters),
            ("close_pairs_evaluated", self.pairs_evaluated),
            ("active_particles_evaluated", self.active_evaluated),
            ("steps_fused", self.fused_steps),
            ("steps_fused_redone", self.fused_redos),
            ("activity_updates", self.activity_updates),
            ("frozen_contacts", self.frozen_contacts),
        ]
    }

    /// Body contacts that found a frozen particle (its force for that step was dropped and
    /// it was woken); 0 when the wake distance does its job.
    pub fn frozen_contacts(&self) -> u64 {
        self.frozen_contacts
    }

    /// One full step with no external forces.
    pub fn step(&mut self) -> Result<()> {
        self.in_pool(|w| {
            w.drift_and_forces(None)?;
            w.finish_step()
        })
    }

    /// Runs `f` on one of the world's pool threads (directly without a pool). The parallel
    /// passes inside then start from a pool thread instead of each calling into the pool from
    /// outside (an injected job and a blocking wait, two thread wake-ups per pass). Same work,
    /// same split into tasks: results are unchanged.
    pub fn in_pool<R: Send>(&mut self, f: impl FnOnce(&mut Self) -> R + Send) -> R {
        match self.pool.clone() {
            Some(pool) => pool.install(|| f(self)),
            None => f(self),
        }
    }

    /// `n` steps.
    pub fn run(&mut self, n: usize) -> Result<()> {
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// Total force each wall exerts on the particles: floor, x−, x+, y−, y+.
    pub fn wall_reactions(&self) -> [Vector; 5] {
        forces::wall_reactions(&self.synced(), &self.ctx())
    }

    /// Velocity and angular velocity of slot `s`, an owed half kick included.
    fn synced_velocity(&self, s: usize) -> (Vector, Vector) {
        if self.kick_owed && s < self.nl.active {
            integrate::half_kicked(&self.p, s, self.dt, self.g())
        } else {
            (self.p.vel[s], self.p.omega[s])
        }
    }

    /// Mass of particle `id` (kg).
    pub fn particle_mass(&self, id: u32) -> f64 {
        self.p.mass(self.p.slot_of[id as usize] as usize)
    }

    /// Position, velocities and radius of particle `id` (at the step boundary).
    pub fn particle(&self, id: u32) -> Grain {
        let s = self.p.slot_of[id as usize] as usize;
        let (vel, omega) = self.synced_velocity(s);
        Grain {
            id,
            pos: self.p.pos[s],
            vel,
            omega,
            radius: self.p.radius[s],
        }
    }
    /// States in id order.
    pub fn states(&self) -> Vec<ParticleState> {
        self.synced().states()
    }
    /// Raw arrays (slot order; `particles().id[slot]` is the id). Between steps `vel` and
    /// `omega` lack the owed second half kick (they are the mid-step velocities the forces
    /// saw); [`synced`](Self::synced), [`states`](Self::states) and
    /// [`particle`](Self::particle) include it.
    pub fn particles(&self) -> &Particles {
        &self.p
    }
    pub fn len(&self) -> usize {
        self.p.len()
    }
    pub fn is_empty(&self) -> bool {
        self.p.is_empty()
    }
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// Changes the step (accepted as given; the watchdog watches).
    pub fn set_dt(&mut self, dt: f64) -> Result<()> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(Error::input(format!("DEM dt = {dt} must be positive")));
        }
        // the owed half kick belongs to the old step
        self.sync();
        self.dt = dt;
        Ok(())
    }
    /// The world's thread pool (none for one thread or a small bed).
    pub fn pool(&self) -> Option<&rayon::ThreadPool> {
        self.pool.as_deref()
    }
    pub fn dt_info(&self) -> DtInfo {
        self.dt_info
    }
    pub fn time(&self) -> f64 {
        self.time
    }
    pub fn step_count(&self) -> u64 {
        self.step
    }
    pub fn rebuild_count(&self) -> u64 {
        self.rebuilds
    }
    pub fn config(&self) -> &DemConfig {
        &self.cfg
    }
    /// Sets the global viscous damping rate (1/s).
    pub fn set_damping(&mut self, gamma: f64) {
        self.cfg.damping = gamma;
    }
    /// Kinetic energy at the end of the last step (owed half kick included). The frozen
    /// slots (the last ones) are left out: they are at rest, with velocities of exactly zero
    /// (set when they froze, never integrated since), so each would add +0.0 to the sum.
    pub fn kinetic_energy(&self) -> f64 {
        let p = &self.p;
        (0..self.nl.active)
            .map(|s| {
                let (v, w) = self.synced_velocity(s);
                0.5 * (v.length_squared() / p.inv_mass[s] + w.length_squared() / p.inv_inertia[s])
            })
            .sum()
    }
    /// The region the watchdog keeps the particles in (its `ceiling`).
    pub fn domain(&self) -> &watchdog::Domain {
        &self.domain
    }
    /// Gravitational potential energy relative to z = 0.
    pub fn potential_energy(&self) -> f64 {
        (0..self.p.len())
            .map(|i| self.p.mass(i) * self.cfg.gravity * self.p.pos[i].z)
            .sum()
    }
    /// Largest overlap / smaller radius in the last force pass.
    pub fn max_overlap_ratio(&self) -> f64 {
        self.last_overlap.ratio
    }
    /// What the step depends on in this world's law (`grains::time_step`): the lightest
    /// grain, the smallest diameter and k.
    pub fn grain_law(&self) -> crate::medium::grains::GrainLaw {
        let p = &self.p;
        crate::medium::grains::GrainLaw {
            lightest_mass_kg: (0..p.len())
                .map(|i| p.mass(i))
                .fold(f64::INFINITY, f64::min),
            smallest_diameter_m: 2.0 * self.r_min,
            k: self.cfg.contact.k,
        }
    }
    /// Largest grain speed seen by the last drift (m/s; the half-step velocities, active
    /// grains), which the step-motion check already reads.
    pub fn last_max_speed(&self) -> f64 {
        self.last_drift.vmax2.sqrt()
    }
    /// Approximate bytes of state per particle (arrays, reference positions, lists).
    pub fn bytes_per_particle(&self) -> f64 {
        let n = self.p.len() as f64;
        (Particles::bytes_per_particle() + std::mem::size_of::<Vector>()) as f64
            + (self.nl.bytes() + self.cl.bytes() + 4 * self.cell_start.len()) as f64 / n
    }
    /// The current Verlet lists (slot indices; every pair within the skin).
    pub fn verlet_list(&self) -> &NeighbourList {
        &self.nl
    }
    /// The current close list: the pairs the force pass evaluates ([`close_list`]).
    pub fn force_list(&self) -> &NeighbourList {
        &self.cl
    }
    /// Mean Verlet-list length per particle (neighbours of a particle, as in a full list).
    pub fn mean_neighbours(&self) -> f64 {
        2.0 * self.nl.pairs() as f64 / self.p.len() as f64
    }
    /// Mean close-list length per particle, counted like [`mean_neighbours`](Self::mean_neighbours).
    pub fn mean_close_neighbours(&self) -> f64 {
        2.0 * self.cl.pairs() as f64 / self.p.len() as f64
    }
    /// Close-list filters so far (each neighbour rebuild does one).
    pub fn close_filter_count(&self) -> u64 {
        self.close_filters
    }
    /// Steps whose drift ran fused into the force pass, and how many of those computed their
    /// forces again because the lists had gone stale after all
    /// ([`drift_and_forces`](Self::drift_and_forces)).
    pub fn fused_step_counts(&self) -> (u64, u64) {
        (self.fused_steps, self.fused_redos)
    }
    /// Particles marked fast at the last close-list filter (all their Verlet pairs kept).
    pub fn fast_marked(&self) -> usize {
        self.fast.iter().filter(|&&f| f).count()
    }
}

fn ctx_of(cfg: &DemConfig, r_min: f64) -> ForceCtx<'_> {
    ForceCtx {
        inv_r_min: 1.0 / r_min,
        container: &cfg.container,
        shifts: forces::shift_table(&cfg.container),
        pp: cfg.contact.particle_particle(),
        pw: cfg.contact.particle_wall(),
        damping: cfg.damping,
        precision: cfg.pair_precision,
    }
}
