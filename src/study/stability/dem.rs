//! DEM accuracy against the time step: `sandswim stability dem --out DIR`.
//!
//! t_c is the watchdog's: the Hertz collision time of the lightest pair at the characteristic
//! impact speed (1 m/s; `medium::dem::watchdog`), 6 mm plastic 1030 kg/m³ with the paper's law.
//! For each dt/t_c:
//! * an **elastic gas** (216 spheres, Gn = 0, µ = 0, no gravity, random velocities of
//!   ±`speed`/2 per axis, in a 6 cm walled box): the worst relative error of kinetic + Hertz
//!   energy over `steps` steps (exact value 0: the system is Hamiltonian), and whether the
//!   watchdog stopped the run, at which step and with which message;
//! * a **binary collision** head-on at 1 m/s with the paper's damping: the restitution e,
//!   and its error relative to e at the finest dt of the map (t_c/1000 is added to the list
//!   if finer than every dt asked for), i.e. the error is computed, not assumed.
//!
//! Writes `DIR/stability-dem.csv` and `stability-dem.svg`/`.png` (both errors against dt/t_c,
//! log–log, with the watchdog's reported stable limit as a dashed line and tripped runs left
//! off the energy curve).

use super::{cell, write_csv};
use crate::error::{Error, Result};
use crate::math::Vector;
use crate::medium::dem::particles::SplitMix64;
use crate::medium::dem::{Container, DemConfig, DemWorld, ParticleState};
use crate::output::charts::{self, Chart, Point, Series};
use std::path::Path;

/// Diameter and density of the probe particles (the paper's 6 mm plastic).
pub const D: f64 = 0.006;
pub const RHO: f64 = 1030.0;
const BOX: f64 = 0.06;

/// The elastic gas: 6 × 6 × 6 spheres on a 9.6 mm lattice in a 6 cm walled box, velocity
/// components uniform in ±`speed`/2 (seeded), Gn = 0, µ = 0, no gravity; `dt` None = default.
pub fn elastic_gas(dt: Option<f64>, speed: f64) -> Result<DemWorld> {
    let mut cfg = DemConfig::new(Container {
        size: [BOX, BOX, BOX],
        periodic: [false, false],
    });
    cfg.gravity = 0.0;
    cfg.contact.gn = 0.0;
    cfg.contact.mu_pp = 0.0;
    cfg.contact.mu_wall = 0.0;
    cfg.dt = dt;
    // The box has an open top (the container has no lid), so in zero gravity grains that
    // bounce upwards fly off for good; free flight conserves energy, and the study measures
    // the integrator, so the domain's ceiling check is lifted.
    cfg.watchdog.ceiling_heights = f64::INFINITY;
    let mut rng = SplitMix64::new(3);
    let mut states = Vec::new();
    for i in 0..6 {
        for j in 0..6 {
            for k in 0..6 {
                let mut v = || rng.uniform(-0.5 * speed, 0.5 * speed);
                let at = |n: i32| 0.006 + 0.0096 * n as f64;
                states.push(ParticleState {
                    pos: Vector::new(at(i), at(j), at(k)),
                    vel: Vector::new(v(), v(), v()),
                    omega: Vector::ZERO,
                    radius: D / 2.0,
                    density: RHO,
                });
            }
        }
    }
    DemWorld::new(cfg, &states)
}

/// Kinetic + Hertz elastic energy (2/5·k·δ^2.5 per contact, pairs and the five walls), by
/// brute force.
pub fn gas_energy(w: &DemWorld) -> f64 {
    let k = w.config().contact.k;
    let s = w.states();
    let mut e = w.kinetic_energy();
    let pot = |d: f64| if d > 0.0 { 0.4 * k * d.powf(2.5) } else { 0.0 };
    for i in 0..s.len() {
        for j in i + 1..s.len() {
            e += pot(s[i].radius + s[j].radius - (s[i].pos - s[j].pos).length());
        }
        let (p, r) = (s[i].pos, s[i].radius);
        for x in [p.x, p.y, p.z, BOX - p.x, BOX - p.y] {
            e += pot(r - x);
        }
    }
    e
}

/// What the gas did at one dt.
#[derive(Clone, Debug)]
pub struct GasRun {
    /// Worst |E/E0 − 1| over the checks made before the end or the trip.
    pub energy_error: f64,
    /// The watchdog's error, if it stopped the run: (step, message).
    pub tripped: Option<(u64, String)>,
}

/// Runs the gas at `dt` for `steps` steps, checking the energy every `every` steps.
pub fn run_gas(dt: f64, speed: f64, steps: u64, every: u64) -> Result<GasRun> {
    let mut w = elastic_gas(Some(dt), speed)?;
    let e0 = gas_energy(&w);
    let mut worst = 0.0f64;
    while w.step_count() < steps {
        let n = every.min(steps - w.step_count()).max(1);
        for _ in 0..n {
            if let Err(e) = w.step() {
                return match e {
                    Error::Run(m) => Ok(GasRun {
                        energy_error: worst,
                        tripped: Some((w.step_count(), m)),
                    }),
                    other => Err(other),
                };
            }
        }
        worst = worst.max((gas_energy(&w) / e0 - 1.0).abs());
    }
    Ok(GasRun {
        energy_error: worst,
        tripped: None,
    })
}

/// Restitution of a head-on collision of two probe spheres at `v0` (paper's damping, no
/// gravity) at step `dt`; None if the watchdog stopped it or it never separated.
pub fn restitution(dt: f64, v0: f64) -> Result<Option<f64>> {
    let s = |x: f64, vx: f64| ParticleState {
        pos: Vector::new(x, 0.05, 0.05),
        vel: Vector::new(vx, 0.0, 0.0),
        omega: Vector::ZERO,
        radius: D / 2.0,
        density: RHO,
    };
    let mut cfg = DemConfig::new(Container {
        size: [0.1, 0.1, 0.1],
        periodic: [false, false],
    });
    cfg.gravity = 0.0;
    cfg.dt = Some(dt);
    let mut w = DemWorld::new(cfg, &[s(0.05, 0.5 * v0), s(0.05 + D + 1e-4, -0.5 * v0)])?;
    let overlap = |w: &DemWorld| D - (w.particle(1).pos.x - w.particle(0).pos.x);
    let mut touched = false;
    // Long enough for 20 collision times at the slowest dt.
    let limit = 20.0 * w.dt_info().t_c + 1e-3;
    while w.time() < limit {
        if w.step().is_err() {
            return Ok(None);
        }
        let o = overlap(&w);
        if o > 0.0 {
            touched = true;
        } else if touched {
            return Ok(Some((w.particle(1).vel.x - w.particle(0).vel.x) / v0));
        }
    }
    Ok(None)
}

/// One row of the DEM map.
#[derive(Clone, Debug)]
pub struct DemPoint {
    pub dt_over_tc: f64,
    pub dt_s: f64,
    pub gas: GasRun,
    pub restitution: Option<f64>,
    /// |e/e_ref − 1|, e_ref at the finest dt.
    pub restitution_error: Option<f64>,
}

/// The map's result.
#[derive(Clone, Debug)]
pub struct DemMap {
    /// t_c (s) of the probe particles at the characteristic speed.
    pub t_c: f64,
    /// The watchdog's reported stable limit over t_c.
    pub stable_limit_over_tc: f64,
    pub default_dt_over_tc: f64,
    pub e_ref: f64,
    pub points: Vec<DemPoint>,
}

/// Runs the map at `ratios` = dt/t_c (sorted ascending).
pub fn map(ratios: &[f64], speed: f64, steps: u64) -> Result<DemMap> {
    let info = elastic_gas(None, speed)?.dt_info();
    let t_c = info.t_c;
    let mut rs: Vec<f64> = ratios.to_vec();
    rs.sort_by(f64::total_cmp);
    let finest = rs[0].min(1e-3);
    let e_ref = restitution(finest * t_c, 1.0)?.ok_or_else(|| {
        Error::run("stability dem: the reference collision (dt = t_c/1000) did not complete")
    })?;
    let mut points = Vec::new();
    for &r in &rs {
        let dt = r * t_c;
        let gas = run_gas(dt, speed, steps, 50)?;
        let e = restitution(dt, 1.0)?;
        eprintln!(
            "stability dem: dt/t_c = {r:.4}: energy error {:.3e}{}, e = {}",
            gas.energy_error,
            gas.tripped.as_ref().map_or(String::new(), |(s, _)| format!(
                ", watchdog tripped at step {s}"
            )),
            e.map_or("n/a".into(), |e| format!("{e:.5}"))
        );
        points.push(DemPoint {
            dt_over_tc: r,
            dt_s: dt,
            restitution_error: e.map(|e| (e / e_ref - 1.0).abs()),
            restitution: e,
            gas,
        });
    }
    Ok(DemMap {
        t_c,
        stable_limit_over_tc: info.stable_limit / t_c,
        default_dt_over_tc: info.default_dt / t_c,
        e_ref,
        points,
    })
}

/// Writes `stability-dem.csv` and the chart.
pub fn write(m: &DemMap, out: &Path) -> Result<()> {
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let header = [
        "dt_over_tc",
        "dt_s",
        "t_c_s",
        "above_reported_stable_limit",
        "gas_energy_error",
        "watchdog_tripped",
        "trip_step",
        "watchdog_message",
        "restitution",
        "restitution_ref",
        "restitution_error",
    ];
    let rows: Vec<Vec<String>> = m
        .points
        .iter()
        .map(|p| {
            vec![
                format!("{:.6}", p.dt_over_tc),
                format!("{:.6e}", p.dt_s),
                format!("{:.6e}", m.t_c),
                (p.dt_over_tc > m.stable_limit_over_tc).to_string(),
                format!("{:.6e}", p.gas.energy_error),
                p.gas.tripped.is_some().to_string(),
                p.gas
                    .tripped
                    .as_ref()
                    .map_or(String::new(), |t| t.0.to_string()),
                p.gas
                    .tripped
                    .as_ref()
                    .map_or(String::new(), |t| t.1.clone()),
                cell(p.restitution),
                format!("{:.6}", m.e_ref),
                cell(p.restitution_error),
            ]
        })
        .collect();
    write_csv(&out.join("stability-dem.csv"), &header, &rows)?;
    let tag = |i: usize| i.to_string();
    let gas = m
        .points
        .iter()
        .enumerate()
        .filter(|(_, p)| p.gas.tripped.is_none())
        .map(|(i, p)| Point {
            x: p.dt_over_tc,
            y: p.gas.energy_error,
            tag: tag(i),
            label: String::new(),
        })
        .collect();
    let tripped = m
        .points
        .iter()
        .enumerate()
        .filter_map(|(i, p)| {
            let (step, _) = p.gas.tripped.as_ref()?;
            Some(Point {
                x: p.dt_over_tc,
                y: p.gas.energy_error,
                tag: tag(i),
                label: format!("tripped at step {step}"),
            })
        })
        .collect();
    let rest = m
        .points
        .iter()
        .filter_map(|p| {
            Some(Point {
                x: p.dt_over_tc,
                y: p.restitution_error.filter(|e| *e > 0.0)?,
                ..Default::default()
            })
        })
        .collect();
    let c = Chart {
        title: format!(
            "DEM error against dt/t_c (t_c = {:.3e} s: Hertz, 6 mm plastic, 1 m/s)",
            m.t_c
        ),
        x_name: "dt / t_c".into(),
        y_name: "relative error".into(),
        series: vec![
            Series {
                name: "elastic gas: worst |E/E0 − 1| (completed)".into(),
                points: gas,
                line: true,
            },
            Series {
                name: "elastic gas: energy error until the watchdog tripped".into(),
                points: tripped,
                line: false,
            },
            Series {
                name: "binary collision at 1 m/s: |e/e_ref − 1|".into(),
                points: rest,
                line: true,
            },
        ],
        x_marks: vec![
            (m.default_dt_over_tc, "default dt".into()),
            (m.stable_limit_over_tc, "reported stable limit".into()),
        ],
    };
    charts::loglog(&c, out, "stability-dem");
    Ok(())
}
