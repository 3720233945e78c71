//! Servo maps, on a scene (default `configs/vacuum.toml`: no medium, so tracking error is the
//! servo's own):
//!
//! * `sandswim stability servo-gains --kp LIST --dt LIST --out DIR`: every (kp, dt), with
//!   kd = kp·0.01 s (the default damping time), gives `joint_tracking_rms_rad` (or the run's
//!   error) → `servo-gains.csv`, chart: tracking rms against dt, one line per kp;
//! * `sandswim stability servo-saturation --frequency LIST --amplitude LIST --out DIR`: every
//!   (f, A/λ) gives tracking rms, the joint speed the wave demands (2π·f·θ₀) and the mean
//!   |torque| → `servo-saturation.csv`, chart: tracking rms against the speed demand, one line
//!   per A/λ.
//!
//! A point "collapses" when the run failed or its tracking rms exceeds `threshold_rad`.

use super::{cell, run_map, write_csv, RunResult};
use crate::error::Result;
use crate::output::charts::{self, Chart, Point, Series};
use crate::scene::LoadedScene;
use crate::study::sweep::SweepOptions;
use std::path::Path;

/// Where a servo map runs.
#[derive(Clone, Debug)]
pub struct ServoMapSpec<'a> {
    /// The scene (its directory anchors relative paths).
    pub scene: &'a Path,
    /// Overrides applied to every run (e.g. a shorter duration).
    pub set: Vec<String>,
    /// Tracking rms above which a point counts as collapsed (rad).
    pub threshold_rad: f64,
}

fn base_name(p: &Path) -> String {
    p.file_name()
        .and_then(|n| n.to_str())
        .unwrap_or_default()
        .to_string()
}

fn collapsed(r: &RunResult, threshold: f64) -> bool {
    !r.completed
        || r.f("joint_tracking_rms_rad")
            .is_none_or(|x| !x.is_finite() || x > threshold)
}

/// One row of a servo map: the run and its two coordinates.
#[derive(Clone, Debug)]
pub struct ServoPoint {
    pub a: f64,
    pub b: f64,
    pub run: RunResult,
    pub collapsed: bool,
}

/// Runs the kp × dt map; returns (kp, dt) points.
pub fn gains(
    spec: &ServoMapSpec,
    kps: &[f64],
    dts: &[f64],
    out: &Path,
    opts: &SweepOptions,
) -> Result<Vec<ServoPoint>> {
    let mut runs = Vec::new();
    let mut coords = Vec::new();
    for &kp in kps {
        for &dt in dts {
            runs.push((
                format!("kp={kp} dt={dt:e}"),
                vec![
                    format!("servo.kp={kp:?}"),
                    format!("servo.kd={:?}", kp * 0.01),
                    format!("time.dt_s={dt:e}"),
                ],
            ));
            coords.push((kp, dt));
        }
    }
    let points = run_points(spec, runs, coords, out, opts)?;
    let header = [
        "kp_n_m_rad",
        "kd_n_m_s_rad",
        "dt_s",
        "completed",
        "error",
        "joint_tracking_rms_rad",
        "mean_abs_torque_n_m",
        "collapsed",
    ];
    let rows: Vec<Vec<String>> = points
        .iter()
        .map(|p| {
            vec![
                format!("{}", p.a),
                format!("{}", p.a * 0.01),
                format!("{:e}", p.b),
                p.run.completed.to_string(),
                p.run.error.clone(),
                cell(p.run.f("joint_tracking_rms_rad")),
                cell(p.run.f("mean_abs_torque_n_m")),
                p.collapsed.to_string(),
            ]
        })
        .collect();
    write_csv(&out.join("servo-gains.csv"), &header, &rows)?;
    let series = kps
        .iter()
        .map(|&kp| Series {
            name: format!("kp = {kp} N·m/rad (kd = kp·0.01 s)"),
            points: points
                .iter()
                .filter(|p| p.a == kp && p.run.completed)
                .filter_map(|p| {
                    Some(Point {
                        x: p.b,
                        y: p.run.f("joint_tracking_rms_rad")?,
                        ..Default::default()
                    })
                })
                .collect(),
            line: true,
        })
        .collect();
    charts::loglog(
        &Chart {
            title: "servo tracking against dt and gains (failed runs left off; see CSV)".into(),
            x_name: "dt (s)".into(),
            y_name: "joint tracking rms (rad)".into(),
            series,
            x_marks: Vec::new(),
        },
        out,
        "servo-gains",
    );
    Ok(points)
}

/// Runs the frequency × A/λ map; returns (f, A/λ) points.
pub fn saturation(
    spec: &ServoMapSpec,
    freqs: &[f64],
    amps: &[f64],
    out: &Path,
    opts: &SweepOptions,
) -> Result<Vec<ServoPoint>> {
    let mut runs = Vec::new();
    let mut coords = Vec::new();
    for &a in amps {
        for &f in freqs {
            runs.push((
                format!("A/λ={a} f={f}"),
                vec![
                    format!("controller.amplitude_over_wavelength={a:?}"),
                    format!("controller.frequency_hz={f:?}"),
                ],
            ));
            coords.push((f, a));
        }
    }
    let points = run_points(spec, runs, coords, out, opts)?;
    let demand = |p: &ServoPoint| {
        p.run
            .f("joint_amplitude_rad")
            .map(|th| 2.0 * std::f64::consts::PI * p.a * th)
    };
    let header = [
        "frequency_hz",
        "amplitude_over_wavelength",
        "joint_amplitude_rad",
        "speed_demand_rad_s",
        "completed",
        "error",
        "joint_tracking_rms_rad",
        "mean_abs_torque_n_m",
        "collapsed",
    ];
    let rows: Vec<Vec<String>> = points
        .iter()
        .map(|p| {
            vec![
                format!("{}", p.a),
                format!("{}", p.b),
                cell(p.run.f("joint_amplitude_rad")),
                cell(demand(p)),
                p.run.completed.to_string(),
                p.run.error.clone(),
                cell(p.run.f("joint_tracking_rms_rad")),
                cell(p.run.f("mean_abs_torque_n_m")),
                p.collapsed.to_string(),
            ]
        })
        .collect();
    write_csv(&out.join("servo-saturation.csv"), &header, &rows)?;
    let series = amps
        .iter()
        .map(|&a| Series {
            name: format!("A/λ = {a}"),
            points: points
                .iter()
                .filter(|p| p.b == a && p.run.completed)
                .filter_map(|p| {
                    Some(Point {
                        x: demand(p)?,
                        y: p.run.f("joint_tracking_rms_rad")?,
                        ..Default::default()
                    })
                })
                .collect(),
            line: true,
        })
        .collect();
    // The scene's speed limit for every joint, if it sets one (else the URDF's, not marked).
    let limit = LoadedScene::from_file(spec.scene, &spec.set)
        .ok()
        .and_then(|s| s.scene.servo.max_speed_rad_s);
    charts::loglog(
        &Chart {
            title: "servo saturation: tracking against the joint speed the wave demands".into(),
            x_name: "speed demand 2π·f·θ₀ (rad/s)".into(),
            y_name: "joint tracking rms (rad)".into(),
            series,
            x_marks: limit
                .map(|l| vec![(l, format!("servo speed limit {l} rad/s"))])
                .unwrap_or_default(),
        },
        out,
        "servo-saturation",
    );
    Ok(points)
}

/// Runs the map's runs over the spec's scene and pairs each result with its coordinates.
fn run_points(
    spec: &ServoMapSpec,
    runs: Vec<(String, Vec<String>)>,
    coords: Vec<(f64, f64)>,
    out: &Path,
    opts: &SweepOptions,
) -> Result<Vec<ServoPoint>> {
    let results = run_map(
        spec.scene,
        &base_name(spec.scene),
        spec.set.clone(),
        runs,
        out,
        opts,
    )?;
    Ok(coords
        .into_iter()
        .zip(results)
        .map(|((a, b), run)| ServoPoint {
            a,
            b,
            collapsed: collapsed(&run, spec.threshold_rad),
            run,
        })
        .collect())
}
