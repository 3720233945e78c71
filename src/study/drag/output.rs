//! The outputs of `sandswim drag`: `summary.json`, `drag.csv` and the force-against-travel
//! plot.

use super::spec::LoadedDragSpec;
use super::{CaseResult, Estimate, Intruder};
use crate::math::Vector;
use crate::medium::dem::{Bed, DemConfig};
use crate::output::plots::{stacked_plot, Series, Stacked};
use serde_json::{json, Value};
use std::path::Path;

fn estimate(e: Estimate) -> Value {
    json!({ "mean": e.mean, "std_error": e.std_error })
}

fn vector_estimate(r: &CaseResult, torque: bool) -> Value {
    let axes = [Vector::X, Vector::Y, Vector::Z];
    let e: Vec<Estimate> = axes.iter().map(|a| r.component(*a, 1.0, torque)).collect();
    json!({
        "mean": e.iter().map(|e| e.mean).collect::<Vec<_>>(),
        "std_error": e.iter().map(|e| e.std_error).collect::<Vec<_>>(),
    })
}

/// The summary object (see docs/drag.md "The intruder experiment" for the fields).
#[allow(clippy::too_many_arguments)]
pub fn summary(
    l: &LoadedDragSpec,
    bed: &Bed,
    bed_hash: &str,
    intruder: &Intruder,
    cfg: &DemConfig,
    results: &[CaseResult],
    t0: std::time::Instant,
    completed: bool,
    error: Option<&str>,
) -> Value {
    let c = &cfg.contact;
    let m = &l.spec.motion;
    let wall = t0.elapsed().as_secs_f64();
    let particle_steps: f64 = results
        .iter()
        .map(|r| r.outcome.particles as f64 * (r.motion.settle_steps + r.outcome.steps) as f64)
        .sum();
    let cases: Vec<Value> = results
        .iter()
        .map(|r| {
            json!({
                "depth_m": r.case.depth_m,
                "speed_m_s": r.case.speed_m_s,
                "start_m": [r.motion.start.x, r.motion.start.y, r.motion.start.z],
                "steps": r.outcome.steps,
                "settle_steps": r.motion.settle_steps,
                "transient_steps": r.motion.transient_steps,
                "blocks": r.outcome.block_force.len(),
                "steps_per_block": r.motion.steps_per_block(),
                "particles": r.outcome.particles,
                "removed_particles": r.outcome.removed,
                "drag_n": estimate(r.drag()),
                "lift_n": estimate(r.lift()),
                "side_n": estimate(r.side()),
                "force_n": vector_estimate(r, false),
                "torque_n_m": vector_estimate(r, true),
                "wall_time_s": r.outcome.wall_s,
            })
        })
        .collect();
    json!({
        "sandswim_version": env!("CARGO_PKG_VERSION"),
        "spec": l.source,
        "spec_hash": crate::fsio::hash_hex(l.text.as_bytes()),
        "overrides": l.overrides,
        "name": l.name(),
        "completed": completed,
        "error": error,
        "bed": bed.meta.source,
        "bed_hash": bed_hash,
        "bed_size_m": bed.spec().container.size,
        "bed_periodic": bed.spec().container.periodic,
        "surface_height_m": bed.meta.surface_height,
        "packing_fraction": bed.meta.packing_fraction,
        "particles_in_bed": bed.states.len(),
        "intruder": intruder.description,
        "direction": m.direction,
        "yaw_deg": m.yaw_deg,
        "attack_deg": m.attack_deg,
        "travel_m": m.travel_m,
        "transient_m": m.transient_m,
        "settle_s": m.settle_s,
        "dt_s": l.spec.dt_s,
        "threads": l.spec.threads,
        "contact": {
            "k": c.k, "gn": c.gn, "mu_pp": c.mu_pp, "mu_wall": c.mu_wall, "mu_bp": c.mu_bp,
            "v_reg_m_s": c.v_reg, "x_gt": c.x_gt,
        },
        "wall_time_s": wall,
        "particle_steps_per_s": if wall > 0.0 { particle_steps / wall } else { 0.0 },
        "cases": cases,
    })
}

/// `drag.csv`: one row per sample of every case.
pub fn csv(results: &[CaseResult]) -> String {
    let mut s = String::from(
        "case,depth_m,speed_m_s,t_s,travel_m,x_m,y_m,z_m,fx_n,fy_n,fz_n,tx_n_m,ty_n_m,tz_n_m,\
         drag_n,lift_n\n",
    );
    for (k, r) in results.iter().enumerate() {
        for p in &r.outcome.samples {
            let travel = (p.position - r.motion.start).dot(r.dir);
            let (f, t) = (p.force, p.torque);
            s += &format!(
                "{k},{},{},{},{travel},{},{},{},{},{},{},{},{},{},{},{}\n",
                r.case.depth_m,
                r.case.speed_m_s,
                p.t_s,
                p.position.x,
                p.position.y,
                p.position.z,
                f.x,
                f.y,
                f.z,
                t.x,
                t.y,
                t.z,
                -f.dot(r.dir),
                f.z
            );
        }
    }
    s
}

/// `drag.svg` / `drag.png`: drag and lift against travel, one line per case.
pub fn plot(results: &[CaseResult], out: &Path) {
    let series = |pick: fn(&CaseResult, Vector) -> f64| -> Vec<Series> {
        results
            .iter()
            .map(|r| Series {
                name: format!("depth {} m, {} m/s", r.case.depth_m, r.case.speed_m_s),
                points: r
                    .outcome
                    .samples
                    .iter()
                    .map(|p| ((p.position - r.motion.start).dot(r.dir), pick(r, p.force)))
                    .collect(),
            })
            .collect()
    };
    let plot = Stacked {
        x_name: "travel (m)".into(),
        markers: false,
        rows: vec![
            ("drag (N)".into(), series(|r, f| -f.dot(r.dir))),
            ("lift (N)".into(), series(|_, f| f.z)),
        ],
    };
    stacked_plot(&plot, out, "drag");
}
