//! Helpers shared by several test files (each test binary includes this module with
//! `mod common;` and uses what it needs).
#![allow(dead_code)]

use parry3d_f64::shape::SharedShape;
use sandswim::math::{Pose, Vector};
use sandswim::medium::dem::{ActivityParams, Bed, DemMedium, DemWorld};
use sandswim::medium::grains::overlapping_particles;
use sandswim::medium::Medium;
use sandswim::step::{LinkShapes, LinkState, Wrench};

/// A rod drag: a kinematically held 12 × 30 × 12 mm box (long axis across the motion) moved
/// along +x from `x0` at `speed`, `depth` below the bed surface, through `travel`; the mean
/// drag over the last `window` and the mean active fraction there (1 without `activity`).
pub struct RodDrag {
    pub x0: f64,
    pub depth: f64,
    pub speed: f64,
    pub travel: f64,
    pub window: f64,
    pub dt: f64,
    pub activity: Option<ActivityParams>,
}

impl RodDrag {
    /// Runs the drag through `bed` (the rod's start overlap removed) on one thread.
    pub fn run(&self, bed: &Bed) -> (f64, f64) {
        let mut cfg = bed.spec().dem_config(1);
        cfg.dt = Some(self.dt);
        cfg.activity = self.activity;
        let shapes = vec![LinkShapes {
            name: "rod".into(),
            shapes: vec![(Pose::IDENTITY, SharedShape::cuboid(0.006, 0.015, 0.006))],
        }];
        let start = Vector::new(self.x0, 0.025, bed.meta.surface_height - self.depth);
        let speed = self.speed;
        let link = |t: f64| {
            let c = start + Vector::X * (speed * t);
            LinkState {
                pose: Pose::translation(c.x, c.y, c.z),
                com: c,
                linvel: Vector::X * speed,
                angvel: Vector::ZERO,
            }
        };
        let w = DemWorld::new(cfg.clone(), &bed.states).unwrap();
        let remove = overlapping_particles(&w, &[link(0.0)], &shapes);
        let keep: Vec<_> = (0..bed.states.len())
            .filter(|i| remove.binary_search(&(*i as u32)).is_err())
            .map(|i| bed.states[i])
            .collect();
        let dt = self.dt;
        let mut m = DemMedium::new(DemWorld::new(cfg, &keep).unwrap(), dt).unwrap();
        let steps = (self.travel / speed / dt).round() as usize;
        let from = ((self.travel - self.window) / speed / dt).round() as usize;
        let (mut sum, mut active) = (0.0, 0.0);
        for k in 0..steps {
            let mut out = [Wrench::ZERO];
            m.link_wrenches(k as f64 * dt, &[link(k as f64 * dt)], &shapes, &mut out)
                .unwrap();
            if k >= from {
                sum += -out[0].force.x;
                active += m.active_fraction().unwrap_or(1.0);
            }
            m.advance(dt).unwrap();
        }
        assert_eq!(
            m.world().frozen_contacts(),
            0,
            "the rod touched frozen grains"
        );
        let n = (steps - from) as f64;
        (sum / n, active / n)
    }
}

/// Position, velocity and angular velocity of every particle (id order) as bits.
pub fn state_bits(w: &DemWorld) -> Vec<u64> {
    w.states()
        .iter()
        .flat_map(|s| {
            [s.pos, s.vel, s.omega]
                .into_iter()
                .flat_map(|v| v.to_array())
        })
        .map(f64::to_bits)
        .collect()
}

/// A stack of 6 mm spheres in touching contact, 70 × 12 × 5 on the floor of a periodic
/// 0.42 × 0.072 m box (4200 spheres before the robot's overlap is removed: more than the 2048
/// above which the DEM runs on its thread pool), saved as `dir/lattice.bed`; returns the path
/// and the bed's surface height.
pub fn lattice_bed(dir: &std::path::Path) -> (std::path::PathBuf, f64) {
    use sandswim::medium::dem::{BedSpec, ParticleState};
    const SPEC: &str = "[container]\nsize = [0.42, 0.072, 0.3]\nperiodic = [true, true]\n\
                        [particles]\ndiameter = 0.006\ndensity = 1030.0\ncount = 1\n";
    let mut states = Vec::new();
    for i in 0..70 {
        for j in 0..12 {
            for k in 0..5 {
                states.push(ParticleState {
                    pos: Vector::new(
                        0.003 + 0.006 * i as f64,
                        0.003 + 0.006 * j as f64,
                        0.003 + 0.005_999 * k as f64,
                    ),
                    vel: Vector::ZERO,
                    omega: Vector::ZERO,
                    radius: 0.003,
                    density: 1030.0,
                });
            }
        }
    }
    let spec = BedSpec::from_toml(SPEC, "spec").unwrap();
    let bed = Bed::from_states(spec, states, "lattice".into());
    let path = dir.join("lattice.bed");
    bed.save(&path).unwrap();
    (path, bed.meta.surface_height)
}
