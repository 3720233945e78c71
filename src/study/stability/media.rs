//! Two (or more) media compared as the scene leaves one's assumptions:
//! `sandswim stability media STUDY.toml --out DIR`.
//!
//! ```toml
//! base = "dem-small.toml"                  # relative to the study file
//! set = ["time.duration_s=2.0"]            # optional, every run first
//! reference = "dem"                        # optional (default: the first medium)
//!
//! [[media]]                                # each medium: a name and its overrides
//! name = "dem"
//! set = []
//! [[media]]
//! name = "rft"
//! set = ['medium={ kind = "rft", coefficients = "rft-plastic6mm.toml" }']
//!
//! [[axes]]                                 # each axis is varied alone from the base
//! name = "frequency_hz"
//! values = [0.5, 1.0, 2.0, 4.0]
//! set = ["controller.frequency_hz={x}"]    # {x} = the value; applied after the medium's set
//! [axes.only]                              # optional: overrides for one medium only
//! dem = []
//! ```
//!
//! Every (axis, value, medium) is one run. `DIR/media.csv`: axis, x, medium, η, speed, cost,
//! and η's divergence from the reference medium at the same point, (η − η_ref)/|η_ref|;
//! `DIR/media-<axis>.svg`/`.png`: |divergence| against x for each other medium.

use super::{cell, run_map, write_csv};
use crate::error::{Error, Result};
use crate::output::charts::{self, Chart, Point, Series};
use crate::study::sweep::SweepOptions;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyToml {
    base: String,
    #[serde(default)]
    set: Vec<String>,
    reference: Option<String>,
    media: Vec<Named>,
    axes: Vec<Axis>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Named {
    name: String,
    #[serde(default)]
    set: Vec<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Axis {
    name: String,
    values: Vec<f64>,
    set: Vec<String>,
    #[serde(default)]
    only: BTreeMap<String, Vec<String>>,
}

/// One row of `media.csv`.
#[derive(Clone, Debug)]
pub struct MediaPoint {
    pub axis: String,
    pub x: f64,
    pub medium: String,
    pub completed: bool,
    pub error: String,
    pub eta: Option<f64>,
    pub forward_speed_m_s: Option<f64>,
    pub wall_s_per_sim_s: Option<f64>,
    /// (η − η_ref)/|η_ref| at the same axis value.
    pub divergence: Option<f64>,
}

/// Reads the study, runs every point, writes the table and one chart per axis.
pub fn run(path: &Path, out: &Path, opts: &SweepOptions) -> Result<Vec<MediaPoint>> {
    let src = path.display();
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let t: StudyToml =
        toml::from_str(&text).map_err(|e| Error::input(format!("stability media {src}: {e}")))?;
    let bad = |m: String| Error::input(format!("stability media {src}: {m}"));
    if t.media.len() < 2 {
        return Err(bad(format!(
            "media has {} entries: give at least two to compare",
            t.media.len()
        )));
    }
    let names: Vec<&str> = t.media.iter().map(|m| m.name.as_str()).collect();
    for (i, n) in names.iter().enumerate() {
        if names[..i].contains(n) {
            return Err(bad(format!("media[{i}].name = '{n}' is used twice")));
        }
    }
    let reference = match &t.reference {
        None => t.media[0].name.clone(),
        Some(r) if names.contains(&r.as_str()) => r.clone(),
        Some(r) => {
            return Err(bad(format!(
                "reference = '{r}' is not a medium (media: {})",
                names.join(", ")
            )))
        }
    };
    if t.axes.is_empty() {
        return Err(bad("axes is empty: give at least one [[axes]]".into()));
    }
    let mut runs = Vec::new();
    let mut coords = Vec::new();
    for (a, axis) in t.axes.iter().enumerate() {
        if axis.values.is_empty() {
            return Err(bad(format!("axes[{a}] ('{}'): values is empty", axis.name)));
        }
        if !axis
            .set
            .iter()
            .chain(axis.only.values().flatten())
            .any(|s| s.contains("{x}"))
        {
            return Err(bad(format!(
                "axes[{a}] ('{}'): no entry of set or only contains {{x}}, so the axis varies \
                 nothing",
                axis.name
            )));
        }
        for k in axis.only.keys() {
            if !names.contains(&k.as_str()) {
                return Err(bad(format!(
                    "axes[{a}].only.{k}: '{k}' is not a medium (media: {})",
                    names.join(", ")
                )));
            }
        }
        for &x in &axis.values {
            for m in &t.media {
                let xs = format!("{x:?}");
                let mut set = m.set.clone();
                set.extend(axis.set.iter().map(|s| s.replace("{x}", &xs)));
                if let Some(extra) = axis.only.get(&m.name) {
                    set.extend(extra.iter().map(|s| s.replace("{x}", &xs)));
                }
                runs.push((format!("{} {}={xs}", m.name, axis.name), set));
                coords.push((axis.name.clone(), x, m.name.clone()));
            }
        }
    }
    let results = run_map(path, &t.base, t.set.clone(), runs, out, opts)?;
    let mut points: Vec<MediaPoint> = coords
        .into_iter()
        .zip(results)
        .map(|((axis, x, medium), r)| MediaPoint {
            axis,
            x,
            medium,
            completed: r.completed,
            error: r.error.clone(),
            eta: r.f("eta").filter(|_| r.completed),
            forward_speed_m_s: r.f("forward_speed_m_s").filter(|_| r.completed),
            wall_s_per_sim_s: r.f("wall_s_per_sim_s"),
            divergence: None,
        })
        .collect();
    let refs: Vec<(String, f64, Option<f64>)> = points
        .iter()
        .filter(|p| p.medium == reference)
        .map(|p| (p.axis.clone(), p.x, p.eta))
        .collect();
    for p in &mut points {
        let r = refs
            .iter()
            .find(|(a, x, _)| *a == p.axis && *x == p.x)
            .and_then(|r| r.2);
        p.divergence = match (p.eta, r) {
            (Some(e), Some(r)) if r != 0.0 => Some((e - r) / r.abs()),
            _ => None,
        };
    }
    let header = [
        "axis",
        "x",
        "medium",
        "reference",
        "completed",
        "error",
        "eta",
        "forward_speed_m_s",
        "wall_s_per_sim_s",
        "divergence_eta",
    ];
    let rows: Vec<Vec<String>> = points
        .iter()
        .map(|p| {
            vec![
                p.axis.clone(),
                format!("{}", p.x),
                p.medium.clone(),
                (p.medium == reference).to_string(),
                p.completed.to_string(),
                p.error.clone(),
                cell(p.eta),
                cell(p.forward_speed_m_s),
                cell(p.wall_s_per_sim_s),
                cell(p.divergence),
            ]
        })
        .collect();
    write_csv(&out.join("media.csv"), &header, &rows)?;
    for axis in &t.axes {
        let series = names
            .iter()
            .filter(|n| **n != reference)
            .map(|n| Series {
                name: format!("{n} against {reference}"),
                points: points
                    .iter()
                    .filter(|p| p.axis == axis.name && p.medium == *n)
                    .filter_map(|p| {
                        Some(Point {
                            x: p.x,
                            y: p.divergence?.abs(),
                            ..Default::default()
                        })
                    })
                    .collect(),
                line: true,
            })
            .collect();
        charts::loglog(
            &Chart {
                title: format!("η divergence from {reference} as {} varies", axis.name),
                x_name: axis.name.clone(),
                y_name: format!("|η − η_{reference}| / η_{reference}"),
                series,
                x_marks: Vec::new(),
            },
            out,
            &format!("media-{}", file_safe(&axis.name)),
        );
    }
    Ok(points)
}

fn file_safe(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}
