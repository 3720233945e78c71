//! Parameter sweeps: `sandswim sweep SWEEP.toml --out DIR [--shard I/N]` and
//! `sandswim sweep merge DIR… --out DIR`.
//!
//! A sweep file names a base scene and a list of runs, each a list of `--set` overrides:
//!
//! ```toml
//! base = "floor.toml"                 # relative to the sweep file
//! set = ["time.duration_s=2.0"]       # optional, applied to every run first
//! metric = "eta"                      # optional: the summary field plotted (default eta)
//! x = "controller.frequency_hz"       # optional: the plot's x axis (default: first grid key)
//!
//! [[runs]]                            # explicit runs (optional)
//! set = ["controller.frequency_hz=0.5"]
//! label = "slow"
//!
//! [grid]                              # cartesian product (optional), first key outermost
//! controller.frequency_hz = [1.0, 2.0]
//! "servo.kp" = [300, 480]             # quoted or dotted keys are the same
//! ```
//!
//! Runs are numbered from 0: the `[[runs]]` entries first, then the grid points. Run `i` writes
//! its complete outputs into `DIR/run-iii/`. The table `DIR/sweep.csv` has one row per
//! finished run and is replaced atomically after each run. With `--shard I/N` only the runs
//! with `i % N == I` run, and the table is `DIR/sweep-shard-I-of-N.csv`, so shards may share
//! `DIR`; `merge` combines shard tables into `sweep.csv`, checking that every run index is
//! present exactly once. Each table has a manifest next to it (same name, `.json`: the total
//! run count, the shard, the plotted metric and x).

use crate::error::{Error, Result};
use crate::fsio::write_atomic;
use crate::output::plots::{self, SweepPlot, SweepSeries};
use crate::run::{run_scene, RunOptions};
use crate::scene::LoadedScene;
use crate::study::in_order::run_in_order;
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

/// The summary fields copied into every row of the sweep table, in column order.
pub const SUMMARY_COLUMNS: [&str; 10] = [
    "forward_speed_m_s",
    "eta",
    "body_lengths_per_cycle",
    "wave_speed_m_s",
    "lateral_speed_m_s",
    "vertical_speed_m_s",
    "mean_abs_torque_n_m",
    "mean_mechanical_power_w",
    "wall_time_s",
    "particles",
];

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepToml {
    base: String,
    #[serde(default)]
    set: Vec<String>,
    #[serde(default)]
    runs: Vec<RunToml>,
    #[serde(default)]
    grid: Grid,
    metric: Option<String>,
    x: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RunToml {
    #[serde(default)]
    set: Vec<String>,
    label: Option<String>,
}

/// The `[grid]` table flattened to (key path, values), in the order of the file.
#[derive(Default)]
struct Grid(Vec<(String, Vec<toml::Value>)>);

enum GridNode {
    List(Vec<toml::Value>),
    Table(Vec<(String, GridNode)>),
}

impl<'de> Deserialize<'de> for GridNode {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = GridNode;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a list of values (e.g. [0.5, 1.0]) or a table of such lists")
            }
            fn visit_seq<A: SeqAccess<'de>>(
                self,
                mut a: A,
            ) -> std::result::Result<GridNode, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = a.next_element::<toml::Value>()? {
                    v.push(x);
                }
                Ok(GridNode::List(v))
            }
            fn visit_map<A: MapAccess<'de>>(
                self,
                mut a: A,
            ) -> std::result::Result<GridNode, A::Error> {
                let mut v = Vec::new();
                while let Some((k, n)) = a.next_entry::<String, GridNode>()? {
                    v.push((k, n));
                }
                Ok(GridNode::Table(v))
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for Grid {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        fn flatten(
            prefix: &str,
            t: Vec<(String, GridNode)>,
            out: &mut Vec<(String, Vec<toml::Value>)>,
        ) {
            for (k, n) in t {
                let key = if prefix.is_empty() {
                    k
                } else {
                    format!("{prefix}.{k}")
                };
                match n {
                    GridNode::List(v) => out.push((key, v)),
                    GridNode::Table(t) => flatten(&key, t, out),
                }
            }
        }
        match GridNode::deserialize(d)? {
            GridNode::Table(t) => {
                let mut out = Vec::new();
                flatten("", t, &mut out);
                Ok(Grid(out))
            }
            GridNode::List(_) => Err(de::Error::custom(
                "grid must be a table of key paths to lists of values",
            )),
        }
    }
}

/// One run of a sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSpec {
    /// Index in the sweep (names `run-iii`).
    pub index: usize,
    pub label: String,
    /// Overrides applied to the base scene, in order (the sweep's common `set` first).
    pub set: Vec<String>,
    /// The value given to each of the sweep's keys (`Sweep::keys`), as text; None if unset.
    pub values: Vec<Option<String>>,
}

/// A parsed and checked sweep.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The sweep file.
    pub source: PathBuf,
    /// The base scene file (resolved against the sweep file's directory).
    pub base: PathBuf,
    /// The swept key paths: the grid's keys, then those of `[[runs]]` by first appearance.
    pub keys: Vec<String>,
    pub runs: Vec<RunSpec>,
    /// The summary field plotted against `x`.
    pub metric: String,
    /// The swept key on the plot's x axis (None: the run index).
    pub x: Option<String>,
}

/// `--shard I/N`: run only the runs with index % N == I.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = Error;
    fn from_str(s: &str) -> Result<Shard> {
        let bad = |why: &str| {
            Error::input(format!(
                "--shard '{s}': {why} (expected I/N with 0 ≤ I < N, e.g. 0/4)"
            ))
        };
        let (i, n) = s.split_once('/').ok_or_else(|| bad("no '/'"))?;
        let index: usize = i
            .trim()
            .parse()
            .map_err(|_| bad("I is not a whole number"))?;
        let count: usize = n
            .trim()
            .parse()
            .map_err(|_| bad("N is not a whole number"))?;
        if count == 0 {
            return Err(bad("N must be at least 1"));
        }
        if index >= count {
            return Err(bad("I must be less than N"));
        }
        Ok(Shard { index, count })
    }
}

impl Shard {
    /// Whether run `index` belongs to this shard.
    pub fn owns(&self, index: usize) -> bool {
        index % self.count == self.index
    }
}

/// The key of a `key.path=value` assignment.
fn key_of(assignment: &str) -> Option<&str> {
    let (k, _) = assignment.split_once('=')?;
    let k = k.trim();
    (!k.is_empty()).then_some(k)
}

/// A TOML value as a table cell: strings bare, everything else as TOML.
fn cell(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

impl Sweep {
    /// Reads and checks a sweep file: its fields, the runs, and every run's scene (so an
    /// unknown key fails before anything runs).
    pub fn load(path: &Path) -> Result<Sweep> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let t: SweepToml = toml::from_str(&text)
            .map_err(|e| Error::input(format!("sweep {}: {e}", path.display())))?;
        Self::from_parsed(path, t)
    }

    /// A sweep made by another study (tradeoff, stability): `runs` are (label, overrides) on
    /// `base` (relative to `source`'s directory), after the common overrides `set`; `metric`
    /// and `x` as in a sweep file. Checked like a sweep file; errors name `source`.
    pub fn from_runs(
        source: &Path,
        base: &str,
        set: Vec<String>,
        runs: Vec<(String, Vec<String>)>,
        metric: Option<String>,
        x: Option<String>,
    ) -> Result<Sweep> {
        let t = SweepToml {
            base: base.to_string(),
            set,
            runs: runs
                .into_iter()
                .map(|(label, set)| RunToml {
                    set,
                    label: Some(label),
                })
                .collect(),
            grid: Grid::default(),
            metric,
            x,
        };
        Self::from_parsed(source, t)
    }

    fn from_parsed(path: &Path, t: SweepToml) -> Result<Sweep> {
        let src = path.display();
        let dir = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let base = {
            let b = PathBuf::from(&t.base);
            if b.is_absolute() {
                b
            } else {
                dir.join(b)
            }
        };
        for (i, a) in t.set.iter().enumerate() {
            if key_of(a).is_none() {
                return Err(Error::input(format!(
                    "sweep {src}: set[{i}] = '{a}' is not key.path=value"
                )));
            }
        }
        let mut keys: Vec<String> = t.grid.0.iter().map(|(k, _)| k.clone()).collect();
        let mut specs: Vec<(String, Vec<(String, String)>)> = Vec::new();
        for (r, run) in t.runs.iter().enumerate() {
            let mut kv = Vec::new();
            for (i, a) in run.set.iter().enumerate() {
                let k = key_of(a).ok_or_else(|| {
                    Error::input(format!(
                        "sweep {src}: runs[{r}].set[{i}] = '{a}' is not key.path=value"
                    ))
                })?;
                if !keys.iter().any(|x| x == k) {
                    keys.push(k.to_string());
                }
                kv.push((
                    k.to_string(),
                    a.split_once('=').unwrap().1.trim().to_string(),
                ));
            }
            let label = run.label.clone().unwrap_or_else(|| run.set.join(" "));
            specs.push((label, kv));
        }
        for (k, vals) in &t.grid.0 {
            if vals.is_empty() {
                return Err(Error::input(format!(
                    "sweep {src}: grid.{k} is an empty list"
                )));
            }
        }
        if !t.grid.0.is_empty() {
            let mut odo = vec![0usize; t.grid.0.len()];
            'product: loop {
                let kv: Vec<(String, String)> = t
                    .grid
                    .0
                    .iter()
                    .zip(&odo)
                    .map(|((k, v), &i)| (k.clone(), v[i].to_string()))
                    .collect();
                let label = kv
                    .iter()
                    .map(|(k, v)| format!("{k}={v}"))
                    .collect::<Vec<_>>()
                    .join(" ");
                specs.push((label, kv));
                for d in (0..odo.len()).rev() {
                    odo[d] += 1;
                    if odo[d] < t.grid.0[d].1.len() {
                        continue 'product;
                    }
                    odo[d] = 0;
                }
                break;
            }
        }
        if specs.is_empty() {
            return Err(Error::input(format!(
                "sweep {src}: no runs: give [[runs]] entries and/or a [grid] table"
            )));
        }
        let grid_cells: BTreeMap<(String, String), String> = t
            .grid
            .0
            .iter()
            .flat_map(|(k, vs)| {
                vs.iter()
                    .map(move |v| ((k.clone(), v.to_string()), cell(v)))
            })
            .collect();
        let runs = specs
            .into_iter()
            .enumerate()
            .map(|(index, (label, kv))| {
                let mut set = t.set.clone();
                set.extend(kv.iter().map(|(k, v)| format!("{k}={v}")));
                let values = keys
                    .iter()
                    .map(|key| {
                        kv.iter().rev().find(|(k, _)| k == key).map(|(k, v)| {
                            grid_cells
                                .get(&(k.clone(), v.clone()))
                                .cloned()
                                .unwrap_or_else(|| v.clone())
                        })
                    })
                    .collect();
                RunSpec {
                    index,
                    label,
                    set,
                    values,
                }
            })
            .collect::<Vec<_>>();
        let metric = t.metric.unwrap_or_else(|| "eta".into());
        if !SUMMARY_COLUMNS.contains(&metric.as_str()) {
            return Err(Error::input(format!(
                "sweep {src}: metric = '{metric}' is not one of: {}",
                SUMMARY_COLUMNS.join(", ")
            )));
        }
        let x = match t.x {
            Some(x) if keys.contains(&x) => Some(x),
            Some(x) => {
                return Err(Error::input(format!(
                    "sweep {src}: x = '{x}' is not a swept key (swept: {})",
                    if keys.is_empty() {
                        "none".to_string()
                    } else {
                        keys.join(", ")
                    }
                )))
            }
            None => keys.first().cloned(),
        };
        for r in &runs {
            LoadedScene::from_file(&base, &r.set).map_err(|e| match e {
                Error::Input(m) => {
                    Error::input(format!("sweep {src}: run {} ({}): {m}", r.index, r.label))
                }
                other => other,
            })?;
        }
        Ok(Sweep {
            source: path.to_path_buf(),
            base,
            keys,
            runs,
            metric,
            x,
        })
    }

    /// The table's header: index, label, the swept keys, completed, error, the summary fields.
    pub fn header(&self) -> Vec<String> {
        let mut h = vec!["index".to_string(), "label".to_string()];
        h.extend(self.keys.iter().cloned());
        h.push("completed".into());
        h.push("error".into());
        h.extend(SUMMARY_COLUMNS.iter().map(|s| s.to_string()));
        h
    }
}

/// How to run a sweep.
#[derive(Clone, Debug, Default)]
pub struct SweepOptions {
    pub shard: Option<Shard>,
    /// Progress bar for each run (the CLI sets it on a terminal).
    pub progress: bool,
    /// Set by a Ctrl-C handler: the current runs stop, the sweep stops after recording them.
    pub interrupt: Option<Arc<AtomicBool>>,
    /// Runs at a time (`None`: [`default_jobs`]). The table is the same for any number.
    pub jobs: Option<usize>,
}

/// Runs at a time when the user does not say: one per core when every run's medium steps on
/// one thread (RFT, floor, vacuum), else 1: a DEM or LAMMPS run already uses the cores (its
/// `medium.threads`), and two of them side by side would only share them.
pub fn default_jobs(sweep: &Sweep, runs: &[&RunSpec]) -> usize {
    let single_threaded = runs.iter().all(|r| {
        LoadedScene::from_file(&sweep.base, &r.set)
            .is_ok_and(|s| matches!(s.scene.medium.kind(), "rft" | "floor" | "vacuum"))
    });
    if single_threaded {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        1
    }
}

/// What a sweep did.
#[derive(Clone, Debug)]
pub struct SweepOutcome {
    /// The table written.
    pub table: PathBuf,
    /// Runs attempted (this shard's).
    pub runs: usize,
    pub failed: usize,
}

/// The manifest written next to each table.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Manifest {
    sweep: String,
    base: String,
    runs_total: usize,
    shard: Option<[usize; 2]>,
    metric: String,
    x: Option<String>,
}

fn write_table(path: &Path, header: &[String], rows: &[Vec<String>]) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let csv_err = |e: csv::Error| Error::run(format!("{}: {e}", path.display()));
    w.write_record(header).map_err(csv_err)?;
    for r in rows {
        w.write_record(r).map_err(csv_err)?;
    }
    let bytes = w.into_inner().map_err(|e| Error::run(e.to_string()))?;
    write_atomic(path, &bytes)
}

fn write_manifest(path: &Path, m: &Manifest) -> Result<()> {
    let text = serde_json::to_string_pretty(m).map_err(|e| Error::run(e.to_string()))?;
    write_atomic(path, text.as_bytes())
}

/// The summary fields of a run as table cells (empty where unknown).
fn summary_cells(v: Option<&serde_json::Value>) -> Vec<String> {
    SUMMARY_COLUMNS
        .iter()
        .map(|c| match v.and_then(|v| v.get(*c)) {
            Some(serde_json::Value::Number(n)) => n.to_string(),
            _ => String::new(),
        })
        .collect()
}

/// Runs the sweep (or this shard of it) into `out`.
pub fn run_sweep(sweep: &Sweep, out: &Path, opts: &SweepOptions) -> Result<SweepOutcome> {
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let stem = match opts.shard {
        None => "sweep".to_string(),
        Some(s) => format!("sweep-shard-{}-of-{}", s.index, s.count),
    };
    let table = out.join(format!("{stem}.csv"));
    write_manifest(
        &out.join(format!("{stem}.json")),
        &Manifest {
            sweep: sweep.source.display().to_string(),
            base: sweep.base.display().to_string(),
            runs_total: sweep.runs.len(),
            shard: opts.shard.map(|s| [s.index, s.count]),
            metric: sweep.metric.clone(),
            x: sweep.x.clone(),
        },
    )?;
    let header = sweep.header();
    let mine: Vec<&RunSpec> = sweep
        .runs
        .iter()
        .filter(|r| opts.shard.is_none_or(|s| s.owns(r.index)))
        .collect();
    let mut rows: Vec<Vec<String>> = Vec::new();
    write_table(&table, &header, &rows)?;
    let jobs = opts.jobs.unwrap_or_else(|| default_jobs(sweep, &mine));
    let run_opts = RunOptions {
        // one bar per run would garble a terminal when runs go side by side
        progress: opts.progress && jobs <= 1,
        interrupt: opts.interrupt.clone(),
        checkpoint_every_s: None,
    };
    if jobs > 1 {
        eprintln!("sweep: {jobs} runs at a time");
    }
    let (mut failed, mut interrupted) = (0, false);
    let mut outcome: Result<()> = Ok(());
    let one_run = |k: usize| {
        let run = mine[k];
        let dir = out.join(format!("run-{:03}", run.index));
        eprintln!(
            "sweep: [{}/{}] run-{:03} {} → {}",
            k + 1,
            mine.len(),
            run.index,
            run.label,
            dir.display()
        );
        let start = Instant::now();
        let result = LoadedScene::from_file(&sweep.base, &run.set)
            .and_then(|s| run_scene(&s, &dir, &run_opts));
        let (summary, error) = match result {
            Ok(s) => (serde_json::to_value(&s).ok(), None),
            Err(e) => {
                // The run wrote what it had; take its numbers from there.
                let partial = std::fs::read_to_string(dir.join("summary.json"))
                    .ok()
                    .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok());
                (partial, Some(e))
            }
        };
        (summary, error, start.elapsed().as_secs_f64())
    };
    // Rows go into the table in run order, whichever run finishes first.
    run_in_order(mine.len(), jobs, one_run, |k, (summary, error, secs)| {
        let run = mine[k];
        interrupted |= matches!(error, Some(Error::Interrupted));
        let error = error.map(|e| e.to_string());
        let mut row = vec![run.index.to_string(), run.label.clone()];
        row.extend(run.values.iter().map(|v| v.clone().unwrap_or_default()));
        row.push(error.is_none().to_string());
        row.push(error.clone().unwrap_or_default());
        row.extend(summary_cells(summary.as_ref()));
        rows.push(row);
        if let Err(e) = write_table(&table, &header, &rows) {
            outcome = Err(e);
            return false;
        }
        match &error {
            None => {
                let m = summary
                    .as_ref()
                    .and_then(|v| v.get(&sweep.metric))
                    .and_then(|v| v.as_f64())
                    .map_or("n/a".to_string(), |x| format!("{x:.4}"));
                eprintln!(
                    "sweep: run-{:03} done in {secs:.1} s: {} = {m}",
                    run.index, sweep.metric
                );
            }
            Some(e) => {
                failed += 1;
                eprintln!("sweep: run-{:03} FAILED: {e}", run.index);
            }
        }
        !interrupted
    });
    outcome?;
    if opts.shard.is_none() {
        plot_table(out, &header, &rows, sweep.x.as_deref(), &sweep.metric);
    }
    if interrupted {
        return Err(Error::Interrupted);
    }
    if failed > 0 {
        return Err(Error::run(format!(
            "{failed} of {} runs failed (see {})",
            mine.len(),
            table.display()
        )));
    }
    Ok(SweepOutcome {
        table,
        runs: mine.len(),
        failed,
    })
}

/// Draws `sweep.svg`/`.png` from a table: the metric and forward speed against `x` (the run
/// index if `x` is None or not numeric), one series per combination of the other swept keys.
fn plot_table(out: &Path, header: &[String], rows: &[Vec<String>], x: Option<&str>, metric: &str) {
    let col = |name: &str| header.iter().position(|h| h == name);
    let (Some(mcol), Some(vcol), Some(ccol)) =
        (col(metric), col("forward_speed_m_s"), col("completed"))
    else {
        return;
    };
    // The swept keys sit between "label" and "completed".
    let keys: Vec<usize> = (2..ccol).collect();
    let xcol = x.and_then(col).filter(|&c| {
        rows.iter()
            .all(|r| r[c].is_empty() || r[c].parse::<f64>().is_ok())
    });
    let num = |s: &str| s.parse::<f64>().ok().filter(|v| v.is_finite());
    let mut groups: BTreeMap<String, SweepSeries> = BTreeMap::new();
    for r in rows {
        let xv = match xcol {
            Some(c) => num(&r[c]),
            None => num(&r[0]),
        };
        let Some(xv) = xv else { continue };
        let name = keys
            .iter()
            .filter(|&&k| Some(k) != xcol && !r[k].is_empty())
            .map(|&k| format!("{}={}", header[k], r[k]))
            .collect::<Vec<_>>()
            .join(", ");
        let s = groups.entry(name.clone()).or_insert_with(|| SweepSeries {
            name,
            ..Default::default()
        });
        if let Some(m) = num(&r[mcol]) {
            s.metric.push((xv, m));
        }
        if let Some(v) = num(&r[vcol]) {
            s.speed.push((xv, v));
        }
    }
    let mut series: Vec<SweepSeries> = groups.into_values().collect();
    for s in &mut series {
        s.metric.sort_by(|a, b| a.0.total_cmp(&b.0));
        s.speed.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    let plot = SweepPlot {
        x_name: xcol.map_or("run index".to_string(), |c| header[c].clone()),
        metric: metric.to_string(),
        series,
    };
    plots::sweep(&plot, out);
}

/// What a merge did.
#[derive(Clone, Debug)]
pub struct MergeOutcome {
    pub table: PathBuf,
    pub runs: usize,
    pub inputs: Vec<PathBuf>,
}

/// The tables an input names: a CSV file itself, or in a directory its shard tables
/// (`sweep-shard-*.csv`), else its `sweep.csv`.
fn tables_in(input: &Path) -> Result<Vec<PathBuf>> {
    if input.is_file() {
        return Ok(vec![input.to_path_buf()]);
    }
    if !input.is_dir() {
        return Err(Error::input(format!(
            "sweep merge: {} does not exist",
            input.display()
        )));
    }
    let mut shards: Vec<PathBuf> = std::fs::read_dir(input)
        .map_err(|e| Error::io(input, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("sweep-shard-") && n.ends_with(".csv"))
        })
        .collect();
    shards.sort();
    if !shards.is_empty() {
        return Ok(shards);
    }
    let whole = input.join("sweep.csv");
    if whole.is_file() {
        return Ok(vec![whole]);
    }
    Err(Error::input(format!(
        "sweep merge: {} has no sweep.csv or sweep-shard-*.csv",
        input.display()
    )))
}

/// Merges sweep tables (shards) into `out/sweep.csv`, sorted by run index; every index of the
/// sweep must appear exactly once.
pub fn merge(inputs: &[PathBuf], out: &Path) -> Result<MergeOutcome> {
    if inputs.is_empty() {
        return Err(Error::input("sweep merge: no inputs given"));
    }
    let mut files = Vec::new();
    for i in inputs {
        files.extend(tables_in(i)?);
    }
    let mut header: Option<(Vec<String>, PathBuf)> = None;
    let mut manifest: Option<(Manifest, PathBuf)> = None;
    let mut by_index: BTreeMap<usize, (Vec<String>, PathBuf)> = BTreeMap::new();
    for f in &files {
        let bad = |m: String| Error::input(format!("sweep merge: {}: {m}", f.display()));
        let mut rd = csv::Reader::from_path(f).map_err(|e| bad(e.to_string()))?;
        let h: Vec<String> = rd
            .headers()
            .map_err(|e| bad(e.to_string()))?
            .iter()
            .map(String::from)
            .collect();
        if h.first().map(String::as_str) != Some("index") {
            return Err(bad(
                "not a sweep table (its first column is not 'index')".into()
            ));
        }
        match &header {
            None => header = Some((h.clone(), f.clone())),
            Some((h0, f0)) if *h0 != h => {
                return Err(bad(format!(
                    "its columns differ from those of {}",
                    f0.display()
                )))
            }
            _ => {}
        }
        let mpath = f.with_extension("json");
        if let Ok(text) = std::fs::read_to_string(&mpath) {
            let m: Manifest = serde_json::from_str(&text)
                .map_err(|e| Error::input(format!("sweep merge: {}: {e}", mpath.display())))?;
            if let Some((m0, p0)) = &manifest {
                if m0.runs_total != m.runs_total {
                    return Err(Error::input(format!(
                        "sweep merge: {} says the sweep has {} runs, {} says {}",
                        p0.display(),
                        m0.runs_total,
                        mpath.display(),
                        m.runs_total
                    )));
                }
            } else {
                manifest = Some((m, mpath.clone()));
            }
        }
        for (line, rec) in rd.records().enumerate() {
            let rec = rec.map_err(|e| bad(e.to_string()))?;
            let row: Vec<String> = rec.iter().map(String::from).collect();
            let index: usize = row[0].parse().map_err(|_| {
                bad(format!(
                    "row {}: index '{}' is not a number",
                    line + 1,
                    row[0]
                ))
            })?;
            if let Some((_, other)) = by_index.get(&index) {
                return Err(Error::input(format!(
                    "sweep merge: run index {index} appears twice ({} and {})",
                    other.display(),
                    f.display()
                )));
            }
            by_index.insert(index, (row, f.clone()));
        }
    }
    let (header, _) = header.expect("at least one table");
    let total = match &manifest {
        Some((m, _)) => m.runs_total,
        None => by_index.keys().next_back().map_or(0, |&i| i + 1),
    };
    if let Some((&i, (_, f))) = by_index.range(total..).next() {
        return Err(Error::input(format!(
            "sweep merge: {}: run index {i} is beyond the sweep's {total} runs",
            f.display()
        )));
    }
    let missing: Vec<String> = (0..total)
        .filter(|i| !by_index.contains_key(i))
        .map(|i| i.to_string())
        .collect();
    if !missing.is_empty() || total == 0 {
        return Err(Error::input(format!(
            "sweep merge: missing run index {} (of {total} runs): did every shard finish?",
            if missing.is_empty() {
                "0".to_string()
            } else {
                missing.join(", ")
            }
        )));
    }
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let rows: Vec<Vec<String>> = by_index.into_values().map(|(r, _)| r).collect();
    let table = out.join("sweep.csv");
    write_table(&table, &header, &rows)?;
    let m = manifest.map(|(m, _)| m);
    let metric = m.as_ref().map_or("eta".to_string(), |m| m.metric.clone());
    let x = match &m {
        Some(m) => m.x.clone(),
        None => header.get(2).filter(|h| *h != "completed").cloned(),
    };
    write_manifest(
        &out.join("sweep.json"),
        &Manifest {
            sweep: m.as_ref().map_or(String::new(), |m| m.sweep.clone()),
            base: m.as_ref().map_or(String::new(), |m| m.base.clone()),
            runs_total: total,
            shard: None,
            metric: metric.clone(),
            x: x.clone(),
        },
    )?;
    plot_table(out, &header, &rows, x.as_deref(), &metric);
    Ok(MergeOutcome {
        table,
        runs: rows.len(),
        inputs: files,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(text: &str) -> Result<Sweep> {
        let dir = tempfile::tempdir().unwrap();
        let base = std::fs::read_to_string("configs/vacuum.toml")
            .unwrap()
            .replace("../robots/sandfish7.urdf", "builtin:sandfish7");
        std::fs::write(dir.path().join("base.toml"), base).unwrap();
        let p = dir.path().join("s.toml");
        std::fs::write(&p, text).unwrap();
        Sweep::load(&p)
    }

    #[test]
    fn grid_is_a_cartesian_product_in_file_order() {
        let s = load(
            "base = \"base.toml\"\n[[runs]]\nset = [\"controller.ramp_s=0.2\"]\nlabel = \"r\"\n\
             [grid]\n\"servo.kp\" = [300.0, 400.0, 500.0]\ncontroller.frequency_hz = [0.5, 1.0]\n",
        )
        .unwrap();
        // File order, not alphabetical: the first grid key is the default x.
        assert_eq!(
            s.keys,
            ["servo.kp", "controller.frequency_hz", "controller.ramp_s"]
        );
        assert_eq!(s.x.as_deref(), Some("servo.kp"));
        assert_eq!(s.runs.len(), 1 + 6);
        assert_eq!(s.runs[0].label, "r");
        assert_eq!(s.runs[0].values, [None, None, Some("0.2".into())]);
        let v: Vec<_> = s.runs[1..]
            .iter()
            .map(|r| (r.values[0].clone().unwrap(), r.values[1].clone().unwrap()))
            .collect();
        // First key outermost.
        assert_eq!(v[0], ("300.0".into(), "0.5".into()));
        assert_eq!(v[1], ("300.0".into(), "1.0".into()));
        assert_eq!(v[2], ("400.0".into(), "0.5".into()));
        assert_eq!(
            s.runs[6].set,
            ["servo.kp=500.0", "controller.frequency_hz=1.0"]
        );
    }

    #[test]
    fn bad_sweeps_name_the_field() {
        let cases = [
            ("base = \"base.toml\"\n", "no runs"),
            ("base = \"base.toml\"\nbogus = 1\n[grid]\na.b = [1]\n", "bogus"),
            ("base = \"base.toml\"\n[grid]\n\"controller.frequency_hz\" = []\n", "grid.controller.frequency_hz"),
            ("base = \"base.toml\"\n[grid]\ncontroller.frequnecy_hz = [1.0]\n", "frequnecy_hz"),
            ("base = \"base.toml\"\nmetric = \"speed\"\n[grid]\ncontroller.frequency_hz = [1.0]\n", "metric"),
            ("base = \"base.toml\"\nx = \"servo.kp\"\n[grid]\ncontroller.frequency_hz = [1.0]\n", "x = 'servo.kp'"),
            ("base = \"base.toml\"\n[[runs]]\nset = [\"nonsense\"]\n", "runs[0].set[0]"),
        ];
        for (text, needle) in cases {
            match load(text) {
                Err(Error::Input(m)) => assert!(m.contains(needle), "{needle}: {m}"),
                other => panic!("{needle}: {other:?}"),
            }
        }
    }

    #[test]
    fn shard_specs() {
        assert_eq!(
            "1/4".parse::<Shard>().unwrap(),
            Shard { index: 1, count: 4 }
        );
        for bad in ["3/2", "2/2", "0/0", "1", "a/2", "-1/2"] {
            match bad.parse::<Shard>() {
                Err(Error::Input(m)) => assert!(m.contains("--shard"), "{m}"),
                other => panic!("{bad}: {other:?}"),
            }
        }
        let s = Shard { index: 1, count: 3 };
        assert!(s.owns(1) && s.owns(4) && !s.owns(0));
    }
}
