//! The robot alone: wall time per simulated second of the built-in 7-link robot gaiting in
//! vacuum, everything of a real run's step included (controller, servos, medium call, rapier
//! step, projection, read-outs).

use crate::error::Result;
use crate::scene::LoadedScene;
use std::time::Instant;

/// Result of `bench robot`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct RobotBenchReport {
    pub robot: String,
    pub links: usize,
    pub dt_s: f64,
    pub sim_seconds: f64,
    pub steps: u64,
    pub wall_s: f64,
    pub wall_s_per_sim_s: f64,
    pub us_per_step: f64,
}

const BENCH_SCENE: &str = r#"
gravity_m_s2 = [0.0, 0.0, 0.0]
[robot]
urdf = "builtin:sandfish7"
[servo]
max_speed_rad_s = 7.5
[controller]
kind = "wave"
frequency_hz = 1.0
amplitude_over_wavelength = 0.2
ramp_s = 0.5
[medium]
kind = "vacuum"
[time]
duration_s = 1.0
dt_s = 1e-5
"#;

/// Steps the built-in robot for `sim_seconds` at `dt` and times it.
pub fn bench_robot(sim_seconds: f64, dt: f64) -> Result<RobotBenchReport> {
    let set = vec![
        format!("time.dt_s={dt:e}"),
        format!("time.duration_s={sim_seconds}"),
    ];
    let scene = LoadedScene::from_str(BENCH_SCENE, "bench-robot", None, &set)?;
    let mut sim = crate::setup::build(&scene)?.sim;
    let steps = (sim_seconds / dt).round() as u64;
    let start = Instant::now();
    for _ in 0..steps {
        sim.step()?;
    }
    let wall = start.elapsed().as_secs_f64();
    Ok(RobotBenchReport {
        robot: sim.model.name.clone(),
        links: sim.model.links.len(),
        dt_s: dt,
        sim_seconds,
        steps,
        wall_s: wall,
        wall_s_per_sim_s: wall / sim_seconds,
        us_per_step: wall / steps as f64 * 1e6,
    })
}
