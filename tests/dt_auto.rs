//! `time.dt_s = "auto"` (setup::time_step, medium::grains::{time_step, impact_watch}):
//! * the step equals the Hertz collision time at the settling speed over the steps per
//!   collision, computed here from physics.md's numbers (6 mm plastic, 1030 kg/m³, k = 2e5),
//!   to 1e-12 relative (the same closed form in another order of operations: rounding only);
//! * "auto" survives `--set` (with and without quotes) and a checkpoint: the resumed run
//!   resolves the same step and ends with the uninterrupted run's outputs;
//! * a grain shot at a resting one faster than "auto" assumed is named in a warning with both
//!   speeds, and a step leaving fewer than the study's failing steps per collision is warned
//!   about with a number given too; slower impacts give no warning;
//! * wrong values and media or controllers that cannot support "auto" are refused by name.

mod common;
use common::lattice_bed;
use sandswim::math::{Vector, STANDARD_GRAVITY};
use sandswim::medium::dem::{Container, DemConfig, DemMedium, DemWorld, ParticleState};
use sandswim::medium::grains::time_step::{FAILING_STEPS_PER_COLLISION, STEPS_PER_COLLISION};
use sandswim::medium::grains::ImpactEstimate;
use sandswim::medium::Medium;
use sandswim::scene::{LoadedScene, TimeStep};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The paper scene in the LAMMPS peer bed as it is (one tile), at frequency `f_hz`.
fn paper(f_hz: f64, set: &[&str]) -> LoadedScene {
    let mut o = vec![
        "medium.bed_replicate=[1,1]".to_string(),
        format!("controller.frequency_hz={f_hz}"),
        "time.dt_s=auto".to_string(),
    ];
    o.extend(set.iter().map(|s| s.to_string()));
    LoadedScene::from_file(&root().join("configs/paper.toml"), &o).unwrap()
}

#[test]
fn the_auto_step_is_the_collision_time_at_the_settling_speed_over_the_study_factor() {
    // At 0.05 Hz the robot's surface moves at ≈ 0.03 m/s, and the grains it pushes at twice
    // that stay below the settling speed √(2·g·d) = 0.343 m/s: the free fall over a grain
    // sets the step. physics.md §1–2: d = 6 mm, 1030 kg/m³, k = 2e5, pair m* = m/2.
    let c = sandswim::setup::resolve_time_step(&paper(0.05, &[])).unwrap();
    let m = 1030.0 * PI / 6.0 * 0.006f64.powi(3);
    let v = (2.0 * STANDARD_GRAVITY * 0.006).sqrt();
    let delta_max = (5.0 * (m / 2.0) * v * v / (4.0 * 2e5)).powf(0.4);
    let t_c = 2.9432 * delta_max / v;
    // rounded down to divide the paper scene's 4 s
    let want = 4.0 / (4.0 / (t_c / STEPS_PER_COLLISION)).ceil();
    assert!(c.auto);
    assert!((c.dt_s / want - 1.0).abs() < 1e-12, "{} vs {want}", c.dt_s);
    let e = c.estimate.unwrap();
    assert!(e.body_speed_m_s.unwrap() < 0.5 * v, "{e:?}");
    assert!((c.steps_per_collision.unwrap() / (t_c / want) - 1.0).abs() < 1e-12);
    assert!(c.reasoning.unwrap().contains("settling speed"));

    // At the paper's 1 Hz the grains the robot pushes (2 × its surface speed) set it; a
    // faster gait gives a shorter step, as t_c ∝ v^(−1/5).
    let c1 = sandswim::setup::resolve_time_step(&paper(1.0, &[])).unwrap();
    let c2 = sandswim::setup::resolve_time_step(&paper(2.0, &[])).unwrap();
    let (e1, e2) = (c1.estimate.unwrap(), c2.estimate.unwrap());
    assert!(e1.grain_speed_m_s > v && c1.dt_s < c.dt_s);
    let ratio = (e2.grain_speed_m_s / e1.grain_speed_m_s).powf(-0.2);
    assert!((e2.collision_s / e1.collision_s / ratio - 1.0).abs() < 1e-12);
    assert!(c2.dt_s < c1.dt_s);
    // (the rounding to divide 4 s moves a step by less than one part in 4 s / dt)
    assert!((c1.dt_s * STEPS_PER_COLLISION / e1.collision_s - 1.0).abs() < c1.dt_s / 4.0);

    // An explicit step is kept, with its steps per collision at the same estimate.
    let n = sandswim::setup::resolve_time_step(&paper(1.0, &["time.dt_s=1e-5"])).unwrap();
    assert!(!n.auto && n.dt_s == 1e-5);
    let spc = n.steps_per_collision.unwrap();
    assert!((spc - e1.collision_s / 1e-5).abs() < 1e-9, "{spc}");
}

#[test]
fn auto_round_trips_through_overrides() {
    let p = root().join("configs/paper.toml");
    for set in ["time.dt_s=auto", "time.dt_s=\"auto\""] {
        let s = LoadedScene::from_file(&p, &[set.into()]).unwrap();
        assert_eq!(s.scene.time.dt_s, TimeStep::Auto, "{set}");
    }
    let s = LoadedScene::from_file(&p, &["time.dt_s=4e-5".into()]).unwrap();
    assert_eq!(s.scene.time.dt_s, TimeStep::Seconds(4e-5));
}

#[test]
fn wrong_values_and_unsupported_scenes_are_refused_by_name() {
    let p = root().join("configs/paper.toml");
    for set in ["time.dt_s=fast", "time.dt_s=[1]", "time.dt_s=true"] {
        let e = LoadedScene::from_file(&p, &[set.into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("configs/paper.toml"), "{e}");
        assert!(e.contains("time.dt_s") && e.contains("\"auto\""), "{e}");
    }
    let e = LoadedScene::from_file(&p, &["time.dt_s=-1e-5".into()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("time.dt_s") && e.contains("> 0"), "{e}");
    // media without grains
    for scene in [
        "configs/paper-rft.toml",
        "configs/vacuum.toml",
        "configs/floor.toml",
    ] {
        let s = LoadedScene::from_file(&root().join(scene), &["time.dt_s=auto".into()]).unwrap();
        let e = sandswim::setup::resolve_time_step(&s)
            .unwrap_err()
            .to_string();
        let kind = s.scene.medium.kind();
        assert!(
            e.contains("time.dt_s = \"auto\"") && e.contains(&format!("medium.kind = \"{kind}\"")),
            "{e}"
        );
    }
    // a controller whose speeds cannot be foreseen
    let s = paper(1.0, &["controller={kind=\"process\",command=[\"true\"]}"]);
    let e = sandswim::setup::resolve_time_step(&s)
        .unwrap_err()
        .to_string();
    assert!(e.contains("controller.kind = \"process\""), "{e}");
}

#[test]
fn an_auto_run_resumed_from_its_checkpoint_resolves_the_same_step_and_ends_the_same() {
    let dir = std::env::temp_dir().join(format!("sandswim-dt-auto-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (bed, surface) = lattice_bed(&dir);
    let text = format!(
        "name = \"dt-auto\"\n[robot]\nurdf = \"builtin:sandfish7\"\nposition_m = [0.05, 0.036, 0.0]\n\
         [controller]\nkind = \"wave\"\nfrequency_hz = 20.0\njoint_amplitude_rad = 0.6\nramp_s = 0.002\n\
         [medium]\nkind = \"dem\"\nbed = \"{}\"\nburial_depth_m = {}\nthreads = 2\n\
         [time]\nduration_s = 0.008\ndt_s = \"auto\"\n[output]\nsample_hz = 2000\n",
        bed.display(),
        surface - 0.014
    );
    let scene_path = dir.join("scene.toml");
    std::fs::write(&scene_path, &text).unwrap();
    let scene = LoadedScene::from_file(&scene_path, &[]).unwrap();
    let full = dir.join("full");
    let opts = sandswim::run::RunOptions {
        checkpoint_every_s: Some(0.003),
        ..Default::default()
    };
    let a = sandswim::run::run_scene(&scene, &full, &opts).unwrap();
    let step = a.time_step.clone().unwrap();
    assert!(
        step.auto && a.dt_s == step.dt_s && a.steps > 100,
        "{step:?}"
    );

    // The checkpoint records the scene as written ("auto"); resolved again, the same bits.
    let ck = sandswim::checkpoint::Checkpoint::read(&full.join("checkpoint.bin")).unwrap();
    let again = sandswim::setup::resolve_time_step(&ck.scene().unwrap()).unwrap();
    assert_eq!(again.dt_s.to_bits(), step.dt_s.to_bits());

    // Resumed in a copy of the run's folder, it ends with the same outputs.
    let resumed = dir.join("resumed");
    std::fs::create_dir_all(&resumed).unwrap();
    for f in ["checkpoint.bin", "timeseries.csv", "summary.json"] {
        std::fs::copy(full.join(f), resumed.join(f)).unwrap();
    }
    let b = sandswim::run::resume(&resumed, &Default::default()).unwrap();
    assert_eq!(b.time_step, a.time_step);
    assert_eq!(
        b.impacts, a.impacts,
        "the impact peaks survive the checkpoint"
    );
    assert_eq!(b.steps, a.steps);
    let series = |d: &Path| std::fs::read(d.join("timeseries.csv")).unwrap();
    assert!(
        series(&full) == series(&resumed),
        "timeseries.csv differs after resume"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Two 6 mm grains without gravity, the second shot at the first at `v` (m/s), in a
/// DEM medium stepping with `dt` whose impacts are judged against `assumed`; the run's
/// warnings after the collision.
fn shot(v: f64, dt: f64, assumed: Option<ImpactEstimate>) -> (Vec<String>, f64) {
    let mut cfg = DemConfig::new(Container {
        size: [0.1, 0.1, 0.1],
        periodic: [false, false],
    });
    cfg.gravity = 0.0;
    let s = |x: f64, vx: f64| ParticleState {
        pos: Vector::new(x, 0.05, 0.05),
        vel: Vector::new(vx, 0.0, 0.0),
        omega: Vector::ZERO,
        radius: 0.003,
        density: 1030.0,
    };
    let world = DemWorld::new(cfg, &[s(0.05, 0.0), s(0.0565, -v)]).unwrap();
    let mut m = DemMedium::new(world, dt).unwrap();
    if let Some(a) = assumed {
        m.set_assumed_impacts(a);
    }
    for _ in 0..(3e-3 / dt) as usize {
        m.link_wrenches(0.0, &[], &[], &mut []).unwrap();
        m.advance(dt).unwrap();
    }
    let peak = m.impacts().unwrap();
    assert!(peak.peak_overlap_ratio > 0.0, "the grains never met");
    (m.run_warnings(), peak.peak_grain_speed_m_s)
}

#[test]
fn a_grain_faster_than_auto_assumed_is_named_in_a_warning() {
    let m = 1030.0 * PI / 6.0 * 0.006f64.powi(3);
    let law = sandswim::medium::grains::GrainLaw {
        lightest_mass_kg: m,
        smallest_diameter_m: 0.006,
        k: 2e5,
    };
    // "auto" for a bed without a robot: the settling speed, 0.343 m/s
    let assumed = ImpactEstimate::new(law, None, STANDARD_GRAVITY);
    let dt = assumed.auto_dt();
    let (w, peak) = shot(3.0, dt, Some(assumed));
    assert!((peak - 3.0).abs() < 0.01, "{peak}");
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].contains("\"auto\" assumed impacts of at most 0.343 m/s"),
        "{}",
        w[0]
    );
    assert!(
        w[0].contains("the fastest grain moved at 3.000 m/s"),
        "{}",
        w[0]
    );
    // slower than assumed: nothing to say
    let (w, _) = shot(0.2, dt, Some(assumed));
    assert!(w.is_empty(), "{w:?}");
    // a given step at which a 3 m/s impact takes fewer steps than the study's runs that
    // failed: warned with the step that would do
    let tc = law.grain_grain_time(3.0);
    let coarse = tc / (0.8 * FAILING_STEPS_PER_COLLISION);
    let (w, _) = shot(3.0, coarse, None);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].contains("fewer than the") && w[0].contains("time.dt_s ≤"),
        "{}",
        w[0]
    );
    let (w, _) = shot(3.0, tc / (2.0 * STEPS_PER_COLLISION), None);
    assert!(w.is_empty(), "{w:?}");
}
