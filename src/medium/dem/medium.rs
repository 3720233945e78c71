//! The DEM medium: a [`DemWorld`] coupled to the robot through [`crate::medium::grains`]'s
//! coupling, which sees the world through its `GrainView` (`dem::grain_view`).
//!
//! Velocity-Verlet sequencing across the robot's step (the simulation calls `link_wrenches`
//! at t_n, steps the robot, then `advance`):
//! * construction: the world's forces at x_0 are computed (`DemWorld::new` does it);
//! * `link_wrenches(t_n)`: the particles are at x_n with their contact/wall forces at x_n;
//!   the coupling adds the body–particle forces (and returns the reactions on the links), then
//!   — except on the very first call — `finish_step` gives the second half kick of the step
//!   that ended at t_n with the complete force F_n;
//! * `advance(dt)`: `begin_step` (half kick with F_n, drift to x_{n+1}) and `compute_forces`.
//!
//! So each body–particle force acts on the particles for exactly one dt (two half kicks) and
//! on the link for the same dt: the linear momentum of robot + particles is conserved. The
//! world's own step counter lags the simulation by one half step. The DEM dt is the scene dt.

use super::{DemWorld, ForceAt, PairParams};
use crate::error::{Error, Result};
use crate::math::Vector;
use crate::medium::grains::{Coupler, CouplingStats, ImpactEstimate, ImpactWatch, Impacts};
use crate::medium::Medium;
use crate::step::{LinkShapes, LinkState, Wrench};

/// The DEM medium.
pub struct DemMedium {
    world: DemWorld,
    law: PairParams,
    coupler: Coupler<ForceAt>,
    first: bool,
    last: CouplingStats,
    /// Wall seconds spent in the robot–particle coupling.
    coupling_s: f64,
    /// The world's work counts when this process took it over (zero, or a checkpoint's):
    /// [`Medium::work_counts`] reports this process's work.
    counts_at_start: Vec<(&'static str, u64)>,
    /// Steps advanced by this process.
    steps_here: u64,
    /// The fastest impacts against those the step was chosen for.
    watch: ImpactWatch,
}

impl DemMedium {
    /// A medium around `world`, stepping with `dt` (the scene's step; replaces the world's).
    /// The body–particle law is the world's `contact.body_particle()`.
    pub fn new(mut world: DemWorld, dt: f64) -> Result<DemMedium> {
        world.set_dt(dt)?;
        let law = world.config().contact.body_particle();
        let watch = ImpactWatch::new(world.grain_law(), dt, None);
        Ok(DemMedium {
            watch,
            world,
            law,
            coupler: Coupler::default(),
            first: true,
            last: CouplingStats::default(),
            coupling_s: 0.0,
            counts_at_start: Vec::new(),
            steps_here: 0,
        })
    }

    /// Judges the run's impacts against what `time.dt_s = "auto"` assumed.
    pub fn set_assumed_impacts(&mut self, assumed: ImpactEstimate) {
        self.watch = ImpactWatch::new(self.world.grain_law(), self.world.dt(), Some(assumed));
    }

    pub fn world(&self) -> &DemWorld {
        &self.world
    }

    /// Statistics of the last coupling pass.
    pub fn last_coupling(&self) -> CouplingStats {
        self.last
    }
}

impl Medium for DemMedium {
    fn kind(&self) -> &'static str {
        "dem"
    }

    fn link_wrenches(
        &mut self,
        _time: f64,
        links: &[LinkState],
        shapes: &[LinkShapes],
        out: &mut [Wrench],
    ) -> Result<()> {
        let start = std::time::Instant::now();
        let (coupler, law) = (&mut self.coupler, &self.law);
        self.last = self
            .world
            .in_pool(|w| coupler.couple(w, links, shapes, law, out));
        self.coupling_s += start.elapsed().as_secs_f64();
        let rel_speed = self.last.tunnel.map(|t| t.rel_speed);
        self.watch
            .observe_body(rel_speed, self.last.max_overlap_ratio);
        let frac = self.world.config().watchdog.max_tunnel_fraction;
        if let Some(t) = self.last.tunnel.filter(|t| t.trips(frac)) {
            let w = &self.world;
            let name = shapes.get(t.link).map_or("?", |s| s.name.as_str());
            return Err(super::watchdog::tunnelling(
                &t,
                name,
                w.step_count(),
                w.time(),
                frac,
                w.dt(),
            ));
        }
        if self.first {
            self.first = false;
            Ok(())
        } else {
            self.world.finish_step()
        }
    }

    fn advance(&mut self, dt: f64) -> Result<()> {
        let own = self.world.dt();
        if (dt - own).abs() > 1e-12 * own {
            return Err(Error::run(format!(
                "DEM medium steps with dt = {own:e} s but was advanced by {dt:e} s; \
                 the DEM step must equal the scene's time.dt_s"
            )));
        }
        self.steps_here += 1;
        let regions = &self.coupler.regions;
        self.world.in_pool(|w| w.drift_and_forces(Some(regions)))?;
        let w = &self.world;
        self.watch
            .observe_grains(w.last_max_speed(), w.max_overlap_ratio());
        Ok(())
    }

    fn impacts(&self) -> Option<Impacts> {
        Some(self.watch.impacts())
    }

    fn run_warnings(&self) -> Vec<String> {
        self.watch.warning().into_iter().collect()
    }

    fn active_fraction(&self) -> Option<f64> {
        self.world
            .config()
            .activity
            .map(|_| self.world.active_fraction())
    }

    fn mean_active_fraction(&self) -> Option<f64> {
        self.world
            .config()
            .activity
            .map(|_| self.world.mean_active_fraction())
    }

    /// Total linear momentum of the particles at the world's current velocities (after
    /// `advance`: the half-step velocities, which carry every impulse applied so far).
    fn momentum(&self) -> Vector {
        let p = self.world.particles();
        (0..p.len()).fold(Vector::ZERO, |acc, i| acc + p.mass(i) * p.vel[i])
    }

    fn particle_count(&self) -> usize {
        self.world.len()
    }

    fn parameters(&self) -> Vec<(&'static str, f64)> {
        let c = &self.world.config().contact;
        vec![
            ("k", c.k),
            ("gn", c.gn),
            ("mu_pp", c.mu_pp),
            ("mu_wall", c.mu_wall),
            ("mu_bp", c.mu_bp),
            ("v_reg_m_s", c.v_reg),
            ("x_gt", c.x_gt),
        ]
    }

    fn stage_seconds(&self) -> Vec<(&'static str, f64)> {
        vec![("coupling", self.coupling_s)]
    }

    fn work_counts(&self) -> Vec<(&'static str, u64)> {
        let now = self.world.work_counts();
        let base = &self.counts_at_start;
        let since_start = now.into_iter().map(|(k, v)| {
            let b = base.iter().find(|(bk, _)| *bk == k).map_or(0, |&(_, b)| b);
            (k, v - b)
        });
        std::iter::once(("steps", self.steps_here))
            .chain(since_start)
            .collect()
    }

    fn save_state(&self, w: &mut Vec<u8>, timers: bool) {
        use crate::binio::Writer;
        w.put_u8(self.first as u8);
        w.put_f64(if timers { self.coupling_s } else { 0.0 });
        w.put_u64(self.coupler.regions.len() as u64);
        for &(lo, hi) in &self.coupler.regions {
            w.put_vec3([lo.x, lo.y, lo.z]);
            w.put_vec3([hi.x, hi.y, hi.z]);
        }
        self.world.save_state(w);
        self.watch.save_state(w);
    }

    fn restore_state(&mut self, r: &mut crate::binio::Reader<'_>) -> Result<()> {
        let bad = || Error::input("checkpoint: DEM medium state truncated or invalid");
        self.first = match r.u8() {
            Some(0) => false,
            Some(1) => true,
            _ => return Err(bad()),
        };
        self.coupling_s = r.f64().ok_or_else(bad)?;
        let n = r.count(48).ok_or_else(bad)?;
        let v = |a: [f64; 3]| Vector::new(a[0], a[1], a[2]);
        self.coupler.regions.clear();
        for _ in 0..n {
            let lo = v(r.vec3().ok_or_else(bad)?);
            let hi = v(r.vec3().ok_or_else(bad)?);
            self.coupler.regions.push((lo, hi));
        }
        self.world.restore_state(r)?;
        self.watch.restore_state(r)?;
        self.counts_at_start = self.world.work_counts();
        Ok(())
    }

    fn particle_frame(&self) -> Option<String> {
        Some(super::vtk::frame(&self.world))
    }

    fn grains(&self) -> Option<crate::medium::Grains> {
        // `states` applies the owed half kick to a copy: the velocities belong to the time of
        // the positions.
        let states = self.world.states();
        Some(crate::medium::Grains {
            positions: states.iter().map(|s| s.pos).collect(),
            velocities: states.iter().map(|s| s.vel).collect(),
            radii: states.iter().map(|s| s.radius).collect(),
        })
    }
}
