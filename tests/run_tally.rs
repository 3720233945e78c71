//! `run::Tally`, the summary of a run a library caller steps itself (the Python package's
//! `Simulation.run()`), against `run::run_scene`, the CLI's run:
//!
//! * stepped to the end, its summary equals the summary.json `run_scene` writes for the same
//!   scene in every field but the wall-clock ones (the same steps, recorded the same way:
//!   measured identical, so compared exactly);
//! * a step that fails stops the tally's run: `completed` false, the error in the summary.

use sandswim::control::{ControlInput, Controller, JointTarget};
use sandswim::run::{run_scene, RunOptions, Tally};
use sandswim::scene::LoadedScene;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The wall-clock fields, which differ between any two runs.
const WALL: [&str; 4] = [
    "wall_time_s",
    "wall_s_per_sim_s",
    "particle_steps_per_s",
    "profile_s",
];

#[test]
fn tally_summary_equals_run_scene_summary() {
    // The RFT paper scene cut to 2 s: one whole cycle after the ramp, so η is defined.
    let path = root().join("configs/paper-rft-rod-ends.toml");
    let set = vec!["time.duration_s=2.0".to_string()];
    let scene = LoadedScene::from_file(&path, &set).unwrap();

    let mut setup = sandswim::setup::build(&scene).unwrap();
    let mut tally = Tally::new(&scene, &mut setup);
    let mut sim = setup.sim;
    assert_eq!(tally.total_steps(), 2_000); // dt 1e-3 s
    while sim.steps() < tally.total_steps() {
        tally.step(&mut sim).unwrap();
    }
    let mine: serde_json::Value = serde_json::from_str(&tally.summary_json(&sim).unwrap()).unwrap();

    let dir = tempfile::tempdir().unwrap();
    run_scene(&scene, dir.path(), &RunOptions::default()).unwrap();
    let text = std::fs::read_to_string(dir.path().join("summary.json")).unwrap();
    let cli: serde_json::Value = serde_json::from_str(&text).unwrap();

    let (mine, cli) = (mine.as_object().unwrap(), cli.as_object().unwrap());
    assert_eq!(
        mine.keys().collect::<Vec<_>>(),
        cli.keys().collect::<Vec<_>>()
    );
    for (k, v) in cli {
        if !WALL.contains(&k.as_str()) {
            assert_eq!(&mine[k], v, "summary field {k}");
        }
    }
    assert_eq!(mine["completed"], true);
    let eta = mine["eta"].as_f64().unwrap();
    assert!(eta > 0.1, "the RFT paper scene swims forward: eta = {eta}");
}

/// Holds the joints still, then answers NaN from `at` seconds on.
struct NanAfter {
    at: f64,
}

impl Controller for NanAfter {
    fn kind(&self) -> &'static str {
        "nan-after"
    }
    fn targets(
        &mut self,
        input: &ControlInput<'_>,
        out: &mut [JointTarget],
    ) -> sandswim::Result<()> {
        let x = if input.time >= self.at { f64::NAN } else { 0.0 };
        out.fill(JointTarget {
            position: x,
            ..Default::default()
        });
        Ok(())
    }
}

#[test]
fn a_failed_step_ends_the_tally_incomplete_with_its_error() {
    let path = root().join("configs/vacuum.toml");
    let scene = LoadedScene::from_file(&path, &["time.duration_s=0.01".into()]).unwrap();
    let mut setup = sandswim::setup::build(&scene).unwrap();
    let mut tally = Tally::new(&scene, &mut setup);
    let mut sim = setup.sim;
    sim.set_controller(Box::new(NanAfter { at: 0.005 }));
    let mut failed = None;
    while sim.steps() < tally.total_steps() {
        if let Err(e) = tally.step(&mut sim) {
            failed = Some(e.to_string());
            break;
        }
    }
    let failed = failed.expect("a NaN target stops the run");
    // the step at t = 0.005 s (step 500 at dt 1e-5) is refused before it is taken
    assert_eq!(sim.steps(), 500);
    assert_eq!(tally.error(), Some(failed.as_str()));
    let s = tally.summary(&sim);
    assert!(!s.completed);
    assert_eq!(s.error.as_deref(), Some(failed.as_str()));
    assert_eq!(s.steps, 500);
}
