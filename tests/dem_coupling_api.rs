//! The API the robot coupling uses: AABB queries (with periodic images) must return exactly the
//! particles a brute-force scan finds, also when split into parts, and an external force
//! added between force computation and the second half kick must act as F = m·a (velocity
//! Verlet with a constant force is exact).

use sandswim::math::Vector;
use sandswim::medium::dem::bench::reference_bed;
use sandswim::medium::dem::vtk::VtkSeries;
use sandswim::medium::dem::{Container, DemConfig, DemWorld, ParticleState};

#[test]
fn aabb_query_matches_brute_force_including_periodic_images() {
    let bed = reference_bed().unwrap();
    let w = bed.world(1, None).unwrap();
    let (lx, ly) = (bed.spec().container.size[0], bed.spec().container.size[1]);
    // one box inside, one straddling the x = 0 / x = lx seam and the y seam
    for (lo, hi) in [
        (Vector::new(0.04, 0.05, 0.05), Vector::new(0.07, 0.08, 0.09)),
        (
            Vector::new(-0.02, -0.01, 0.02),
            Vector::new(0.015, 0.02, 0.06),
        ),
    ] {
        let mut got: Vec<(u32, Vector)> = Vec::new();
        w.for_each_in_aabb(lo, hi, |p| got.push((p.id, p.pos)));
        got.sort_by_key(|g| g.0);
        let mut want = Vec::new();
        for (id, s) in bed.states.iter().enumerate() {
            let r = s.radius;
            let p = w.particle(id as u32).pos;
            for sx in [-lx, 0.0, lx] {
                for sy in [-ly, 0.0, ly] {
                    let q = p + Vector::new(sx, sy, 0.0);
                    if (0..3).all(|a| q[a] >= lo[a] - r && q[a] <= hi[a] + r) {
                        want.push((id as u32, q));
                    }
                }
            }
        }
        want.sort_by_key(|g| g.0);
        assert!(!want.is_empty());
        assert_eq!(got.len(), want.len());
        for (g, h) in got.iter().zip(&want) {
            assert_eq!(g.0, h.0);
            assert!((g.1 - h.1).length() < 1e-12);
        }
        // the query in parts (for threads) makes the same calls, each once, in any count of
        // parts, including more parts than the box has rows of grid columns
        for parts in [1, 2, 3, 64] {
            let mut split: Vec<(u32, [u64; 3])> = Vec::new();
            for k in 0..parts {
                w.for_each_in_aabb_part(lo, hi, (k, parts), |p| {
                    split.push((p.id, p.pos.to_array().map(f64::to_bits)))
                });
            }
            split.sort();
            let mut whole: Vec<(u32, [u64; 3])> = got
                .iter()
                .map(|g| (g.0, g.1.to_array().map(f64::to_bits)))
                .collect();
            whole.sort();
            assert!(split == whole, "{parts} parts: not the whole query's calls");
        }
    }
}

#[test]
fn external_force_between_compute_and_finish_gives_f_equals_m_a() {
    let mut cfg = DemConfig::new(Container {
        size: [0.1, 0.1, 0.1],
        periodic: [false, false],
    });
    cfg.gravity = 0.0;
    let s = ParticleState {
        pos: Vector::new(0.05, 0.05, 0.05),
        vel: Vector::ZERO,
        omega: Vector::ZERO,
        radius: 0.003,
        density: 1030.0,
    };
    let mut w = DemWorld::new(cfg, &[s]).unwrap();
    let m = w.particle_mass(0);
    let f = Vector::new(1e-4, 0.0, 0.0);
    let n = 100;
    for _ in 0..n {
        w.begin_step().unwrap();
        w.compute_forces().unwrap();
        w.add_force(0, f, Vector::ZERO);
        w.finish_step().unwrap();
    }
    let t = w.time();
    let v = w.particle(0).vel.x;
    // the first half kick of step 1 saw no external force (it enters after compute_forces),
    // so the velocity lags by F/m·dt/2
    let expect = f.x / m * (t - 0.5 * w.dt());
    assert!((v / expect - 1.0).abs() < 1e-9, "{v} vs {expect}");
}

#[test]
fn vtk_series_writes_frames_and_collection() {
    let bed = reference_bed().unwrap();
    let mut w = bed.world(1, None).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut vtk = VtkSeries::new(dir.path(), "bed", 5).unwrap();
    for _ in 0..10 {
        w.step().unwrap();
        vtk.maybe_write(&w).unwrap();
    }
    let pvd = std::fs::read_to_string(dir.path().join("bed.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 2);
    let f = std::fs::read_to_string(dir.path().join("bed_000001.vtp")).unwrap();
    assert!(f.contains("NumberOfPoints=\"10108\"") && f.contains("Name=\"velocity\""));
}
