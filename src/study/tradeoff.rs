//! Speed against accuracy: `sandswim tradeoff SCENE_OR_STUDY --out DIR [--shard I/N]
//! [--collect]`.
//!
//! A *study file* names a base scene and a ladder of fidelities ("rungs"), each a name and a
//! list of `--set` overrides of the base; the reference is the rung named by `reference`
//! (default: the first), which must be the most faithful one (the finest dt, the real bed):
//!
//! ```toml
//! base = "dem-small.toml"              # relative to the study file
//! set = ["time.duration_s=0.5"]        # optional, applied to every rung first
//! reference = "DEM reference"          # optional (default: the first rung)
//!
//! [[rungs]]
//! name = "DEM reference"
//! set = ["time.dt_s=5e-6"]
//!
//! [[rungs]]
//! name = "rigid floor"
//! set = ['medium={ kind = "floor", mu = 0.27 }']   # a medium is swapped as a whole table
//! ```
//!
//! A plain scene is a study with a dt ladder: dt/2 (the reference), dt, 2·dt, 4·dt.
//!
//! The rungs run as a sweep (`study::sweep`: `DIR/run-iii/`, `sweep.csv`, `--shard` for job
//! arrays); then `DIR/tradeoff.csv` and `DIR/tradeoff.svg`/`.png` are made from the runs'
//! `summary.json` files: per rung the cost (wall seconds per simulated second) and η, speed and
//! their errors relative to the reference's, computed from the runs. `--collect` makes the
//! table from runs already there (after the shards of a job array), running nothing.
//!
//! A rung with no `run-iii/summary.json` may be taken from the `tradeoff.csv` already in `DIR`
//! when that row has the same index, name and overrides and completed: so one rung can be
//! added to, or rerun in, a committed chart (with `--shard`) without rerunning the expensive
//! rungs whose run directories were not kept. The `source` column says where each row came
//! from.

use crate::error::{Error, Result};
use crate::fsio::write_atomic;
use crate::output::charts::{self, Chart, Point, Series};
use crate::scene::LoadedScene;
use crate::study::sweep::{run_sweep, Sweep, SweepOptions};
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyToml {
    base: String,
    #[serde(default)]
    set: Vec<String>,
    reference: Option<String>,
    rungs: Vec<RungToml>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RungToml {
    name: String,
    #[serde(default)]
    set: Vec<String>,
}

/// A ladder of fidelities, as a sweep (one run per rung, labelled by the rung's name).
#[derive(Clone, Debug)]
pub struct Tradeoff {
    pub sweep: Sweep,
    /// Index of the reference rung.
    pub reference: usize,
}

impl Tradeoff {
    /// Reads a study file (a TOML file with `[[rungs]]`) or a scene (the dt ladder).
    pub fn load(path: &Path) -> Result<Tradeoff> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let src = path.display();
        let table: toml::Table =
            toml::from_str(&text).map_err(|e| Error::input(format!("tradeoff {src}: {e}")))?;
        if !table.contains_key("rungs") {
            return Self::dt_ladder(path);
        }
        let t: StudyToml =
            toml::from_str(&text).map_err(|e| Error::input(format!("tradeoff {src}: {e}")))?;
        if t.rungs.is_empty() {
            return Err(Error::input(format!(
                "tradeoff {src}: rungs is empty: give at least a reference and one other rung"
            )));
        }
        let names: Vec<&str> = t.rungs.iter().map(|r| r.name.as_str()).collect();
        for (i, n) in names.iter().enumerate() {
            if n.trim().is_empty() {
                return Err(Error::input(format!(
                    "tradeoff {src}: rungs[{i}].name is empty"
                )));
            }
            if names[..i].contains(n) {
                return Err(Error::input(format!(
                    "tradeoff {src}: rungs[{i}].name = '{n}' is used twice"
                )));
            }
        }
        let reference = match &t.reference {
            None => 0,
            Some(r) => names.iter().position(|n| n == r).ok_or_else(|| {
                Error::input(format!(
                    "tradeoff {src}: reference = '{r}' is not a rung (rungs: {})",
                    names.join(", ")
                ))
            })?,
        };
        let runs = t.rungs.into_iter().map(|r| (r.name, r.set)).collect();
        let sweep = Sweep::from_runs(path, &t.base, t.set, runs, None, None)?;
        Ok(Tradeoff { sweep, reference })
    }

    /// A scene's dt ladder: dt/2 (reference), dt, 2·dt, 4·dt.
    fn dt_ladder(path: &Path) -> Result<Tradeoff> {
        let scene = LoadedScene::from_file(path, &[])?;
        // (an "auto" step is resolved as a run would: the robot and bed are read)
        let dt = crate::setup::resolve_time_step(&scene)?.dt_s;
        let base = path
            .file_name()
            .and_then(|n| n.to_str())
            .ok_or_else(|| Error::input(format!("tradeoff {}: not a file name", path.display())))?
            .to_string();
        let runs = [0.5, 1.0, 2.0, 4.0]
            .iter()
            .map(|f| {
                let d = f * dt;
                (format!("dt {d:.3e} s"), vec![format!("time.dt_s={d:e}")])
            })
            .collect();
        let sweep = Sweep::from_runs(path, &base, Vec::new(), runs, None, None)?;
        Ok(Tradeoff {
            sweep,
            reference: 0,
        })
    }
}

/// One row of `tradeoff.csv`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Rung {
    pub index: usize,
    pub name: String,
    pub medium: String,
    pub particles: u64,
    pub dt_s: f64,
    pub completed: bool,
    pub error: String,
    pub sim_time_s: f64,
    pub wall_time_s: f64,
    /// The cost: wall seconds per simulated second.
    pub wall_s_per_sim_s: f64,
    pub eta: Option<f64>,
    pub forward_speed_m_s: Option<f64>,
    /// (η − η_ref)/|η_ref|, from the runs.
    pub rel_err_eta: Option<f64>,
    /// (v − v_ref)/|v_ref|.
    pub rel_err_speed: Option<f64>,
    /// Wall time relative to the reference's cost: reference cost / this cost.
    pub speedup: Option<f64>,
    pub overrides: String,
    /// Where the row came from: `run-iii/summary.json`, or [`KEPT`] (a row of the table that
    /// was in `DIR` before, for a rung whose run directory is not there).
    pub source: String,
}

/// The `source` of a row kept from the previous `tradeoff.csv`.
pub const KEPT: &str = "an earlier tradeoff.csv";

/// The table: the rungs and which is the reference.
#[derive(Clone, Debug)]
pub struct TradeoffTable {
    pub rungs: Vec<Rung>,
    pub reference: usize,
    pub csv: PathBuf,
}

/// Runs the rungs (this shard's), then, unless sharded, writes the table and the chart. A
/// rung that fails is kept in the table with its error, and the command then fails (exit 1)
/// after writing everything.
pub fn run(t: &Tradeoff, out: &Path, opts: &SweepOptions) -> Result<Option<TradeoffTable>> {
    let ran = run_sweep(&t.sweep, out, opts);
    if matches!(ran, Err(Error::Interrupted)) || opts.shard.is_some() {
        return ran.map(|_| None);
    }
    let table = collect(t, out)?;
    ran.map(|_| Some(table))
}

fn rel(x: Option<f64>, r: Option<f64>) -> Option<f64> {
    match (x, r) {
        (Some(x), Some(r)) if r != 0.0 && x.is_finite() && r.is_finite() => Some((x - r) / r.abs()),
        _ => None,
    }
}

/// Reads every rung's `run-iii/summary.json` and writes `tradeoff.csv` and the chart. A rung
/// without one keeps its row of the `tradeoff.csv` already in `out` when that row has the same
/// index, name and overrides and completed. Fails if a rung has neither (not run yet: a shard
/// missing) or the reference did not complete.
pub fn collect(t: &Tradeoff, out: &Path) -> Result<TradeoffTable> {
    // read only when a rung needs it: a full run never depends on the table it replaces
    let mut earlier: Option<Vec<Rung>> = None;
    let mut rungs = Vec::new();
    for r in &t.sweep.runs {
        let run = format!("run-{:03}", r.index);
        let p = out.join(&run).join("summary.json");
        let overrides = r.set.join(" ");
        let text = match std::fs::read_to_string(&p) {
            Ok(text) => text,
            Err(e) => {
                if earlier.is_none() {
                    earlier = Some(earlier_rows(&out.join("tradeoff.csv"))?);
                }
                let kept = earlier
                    .iter()
                    .flatten()
                    .find(|k| k.index == r.index && k.name == r.label && k.overrides == overrides);
                match kept {
                    Some(k) if k.completed => {
                        eprintln!(
                            "tradeoff: rung {} ('{}') has no {run}/: its row is kept from the \
                             tradeoff.csv already in {} (cost and results as recorded then)",
                            r.index,
                            r.label,
                            out.display()
                        );
                        rungs.push(Rung {
                            source: KEPT.into(),
                            ..k.clone()
                        });
                        continue;
                    }
                    _ => {
                        return Err(Error::input(format!(
                            "tradeoff: rung {} ('{}') has no summary ({}: {e}) and no \
                             completed row of the same index, name and overrides in {}: run \
                             it (or its shard) first",
                            r.index,
                            r.label,
                            p.display(),
                            out.join("tradeoff.csv").display()
                        )))
                    }
                }
            }
        };
        let v: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| Error::input(format!("tradeoff: {}: {e}", p.display())))?;
        let f = |k: &str| v.get(k).and_then(|x| x.as_f64());
        rungs.push(Rung {
            index: r.index,
            name: r.label.clone(),
            medium: v["medium"].as_str().unwrap_or("").to_string(),
            particles: v["particles"].as_u64().unwrap_or(0),
            dt_s: f("dt_s").unwrap_or(f64::NAN),
            completed: v["completed"].as_bool().unwrap_or(false),
            error: v["error"].as_str().unwrap_or("").to_string(),
            sim_time_s: f("sim_time_s").unwrap_or(0.0),
            wall_time_s: f("wall_time_s").unwrap_or(0.0),
            wall_s_per_sim_s: f("wall_s_per_sim_s").unwrap_or(f64::NAN),
            eta: f("eta"),
            forward_speed_m_s: f("forward_speed_m_s"),
            overrides,
            source: format!("{run}/summary.json"),
            ..Default::default()
        });
    }
    let reference = rungs[t.reference].clone();
    if !reference.completed {
        return Err(Error::run(format!(
            "tradeoff: the reference rung '{}' did not complete ({}); no errors can be computed",
            reference.name, reference.error
        )));
    }
    for r in &mut rungs {
        if !r.completed {
            continue;
        }
        r.rel_err_eta = rel(r.eta, reference.eta);
        r.rel_err_speed = rel(r.forward_speed_m_s, reference.forward_speed_m_s);
        r.speedup =
            (r.wall_s_per_sim_s > 0.0).then(|| reference.wall_s_per_sim_s / r.wall_s_per_sim_s);
    }
    let csv = out.join("tradeoff.csv");
    write_csv(&csv, &rungs, t.reference)?;
    chart(&rungs, t.reference, out);
    Ok(TradeoffTable {
        rungs,
        reference: t.reference,
        csv,
    })
}

/// The columns of `tradeoff.csv`.
pub const COLUMNS: [&str; 18] = [
    "index",
    "name",
    "reference",
    "medium",
    "particles",
    "dt_s",
    "completed",
    "error",
    "sim_time_s",
    "wall_time_s",
    "wall_s_per_sim_s",
    "speedup_vs_reference",
    "eta",
    "forward_speed_m_s",
    "rel_err_eta",
    "rel_err_speed",
    "overrides",
    "source",
];

/// The rows of a `tradeoff.csv` written before (none if there is no file): the measured
/// columns only (the errors and speed-ups are computed again against this table's reference).
/// A table from before the `source` column reads the same.
fn earlier_rows(path: &Path) -> Result<Vec<Rung>> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    let bad = |why: String| Error::input(format!("tradeoff: {}: {why}", path.display()));
    let mut rd = csv::Reader::from_path(path).map_err(|e| bad(e.to_string()))?;
    let header: Vec<String> = rd
        .headers()
        .map_err(|e| bad(e.to_string()))?
        .iter()
        .map(String::from)
        .collect();
    let mut rows = Vec::new();
    for rec in rd.records() {
        let rec = rec.map_err(|e| bad(e.to_string()))?;
        let col = |n: &str| {
            header
                .iter()
                .position(|h| h == n)
                .and_then(|i| rec.get(i))
                .unwrap_or("")
                .to_string()
        };
        let num = |n: &str| col(n).parse::<f64>().ok();
        let Ok(index) = col("index").parse::<usize>() else {
            return Err(bad(format!("row without an index: {rec:?}")));
        };
        rows.push(Rung {
            index,
            name: col("name"),
            medium: col("medium"),
            particles: col("particles").parse().unwrap_or(0),
            dt_s: num("dt_s").unwrap_or(f64::NAN),
            completed: col("completed") == "true",
            error: col("error"),
            sim_time_s: num("sim_time_s").unwrap_or(0.0),
            wall_time_s: num("wall_time_s").unwrap_or(0.0),
            wall_s_per_sim_s: num("wall_s_per_sim_s").unwrap_or(f64::NAN),
            eta: num("eta"),
            forward_speed_m_s: num("forward_speed_m_s"),
            overrides: col("overrides"),
            ..Default::default()
        });
    }
    Ok(rows)
}

fn write_csv(path: &Path, rungs: &[Rung], reference: usize) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let e = |e: csv::Error| Error::run(format!("{}: {e}", path.display()));
    w.write_record(COLUMNS).map_err(e)?;
    // Shortest round-trip form: a row kept by a later `--collect` reads back the same bits.
    let o = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v:e}"));
    for r in rungs {
        w.write_record([
            r.index.to_string(),
            r.name.clone(),
            (r.index == reference).to_string(),
            r.medium.clone(),
            r.particles.to_string(),
            format!("{:e}", r.dt_s),
            r.completed.to_string(),
            r.error.clone(),
            format!("{:.6}", r.sim_time_s),
            format!("{:.3}", r.wall_time_s),
            format!("{:e}", r.wall_s_per_sim_s),
            o(r.speedup),
            o(r.eta),
            o(r.forward_speed_m_s),
            o(r.rel_err_eta),
            o(r.rel_err_speed),
            r.overrides.clone(),
            r.source.clone(),
        ])
        .map_err(e)?;
    }
    let bytes = w.into_inner().map_err(|x| Error::run(x.to_string()))?;
    write_atomic(path, &bytes)
}

/// |relative η error| against cost, one labelled point per completed rung but the reference
/// (its error is 0 by definition: it is a dashed line at its cost).
fn chart(rungs: &[Rung], reference: usize, out: &Path) {
    let r = &rungs[reference];
    let points = rungs
        .iter()
        .filter(|x| x.index != reference)
        .filter_map(|x| {
            let e = x.rel_err_eta?;
            Some(Point {
                x: x.wall_s_per_sim_s,
                y: e.abs(),
                tag: x.index.to_string(),
                label: format!("{} (η {:.3})", x.name, x.eta.unwrap_or(f64::NAN)),
            })
        })
        .collect();
    let c = Chart {
        title: format!(
            "error against cost; reference: {} (η {:.3}, dashed)",
            r.name,
            r.eta.unwrap_or(f64::NAN)
        ),
        x_name: "cost: wall seconds per simulated second".into(),
        y_name: "|η − η_ref| / η_ref".into(),
        series: vec![Series {
            name: String::new(),
            points,
            line: false,
        }],
        x_marks: vec![(r.wall_s_per_sim_s, format!("{}: reference", r.index))],
    };
    charts::loglog(&c, out, "tradeoff");
}
