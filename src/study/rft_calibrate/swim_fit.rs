//! `sandswim calibrate-rft --from-swim DIR… --out FILE.toml`: the rod law (`medium::rft::rod`)
//! fitted to the forces the links of DEM swims felt, instead of to drags of one isolated rod.
//!
//! A swim run with `output.link_states = true` and `output.link_wrenches = true` writes, in
//! every time-series row, each link's pose and velocities and the DEM's wrench on it. For every
//! row after the gait's ramp, the RFT medium itself (the same slices, end faces and shielding a
//! run uses) is evaluated on those link states with unit coefficient laws; the wrench it gives
//! is linear in the four C's for fixed (γ₀, p⊥, p∥), so the fit solves the linear least
//! squares on a grid of the three and keeps the best. The residual is taken on each link's
//! horizontal force (Fx, Fy) and its yaw torque divided by the link's radius of gyration as a
//! rod (L/√12), so that all three are forces (N) and weigh alike. Vertical forces are not
//! fitted: the RFT scenes are planar (gravity off), and the DEM's vertical wrench is mostly the
//! bed carrying the robot's weight.
//!
//! Why fit to swims: the DEM drags of one segment (`fit_rod`) miss what the swim has and one
//! rod does not — grains the segment ahead or its own last stroke disturbed, the neighbours'
//! shielding, the chain's changing depth — and the law fitted to them gives η 31–36 % below
//! the DEM (docs/rft.md). This fit is an *empirical* law of the swimming robot in this medium,
//! documented as such; whether it holds away from its training gaits is measured by the
//! held-out runs (docs/rft.md, "Fitted to swims").
//!
//! The rows are time samples of one noisy trajectory (DEM wrenches fluctuate from step to step
//! and successive rows are correlated), so no standard errors are given: σ²(JᵀJ)⁻¹ would treat
//! the rows as independent and understate them. The coefficient of determination R² of each
//! component is reported instead.

use crate::error::{Error, Result};
use crate::medium::rft::{
    link_rod_along, link_rods, Law, RftMedium, RodLaw, DEFAULT_ELEMENT_SIZE,
    DEFAULT_REGULARISATION_SPEED, DEFAULT_ROD_SLICES, DEFAULT_SHIELD_GAP,
};
use crate::medium::Medium;
use crate::robot::StartPose;
use crate::scene::{ControllerSection, LoadedScene};
use crate::step::{LinkShapes, LinkState, Wrench};
use std::path::Path;

use super::fit_rod::REFERENCE_DEPTH_M;

/// One swim's data: the links' geometry, the free surface and the rows used.
pub struct SwimData {
    /// Where the data came from (the run directory).
    pub source: String,
    pub shapes: Vec<LinkShapes>,
    /// The robot's body axis through each link (the rods' directions, as an RFT run uses).
    pub rod_axes: Vec<crate::math::Vector>,
    /// Radius of gyration of each link's rod, L/√12 (m): yaw torques are divided by it.
    pub gyration_m: Vec<f64>,
    pub surface_height_m: f64,
    /// Rows from this time on (s): the end of the gait's ramp.
    pub from_time_s: f64,
    pub samples: Vec<(Vec<LinkState>, Vec<Wrench>)>,
}

fn bad(dir: &Path, what: impl std::fmt::Display) -> Error {
    Error::input(format!(
        "calibrate-rft --from-swim {}: {what}",
        dir.display()
    ))
}

/// Reads the swim in `dir`: `summary.json` (its scene and overrides, loaded again for the
/// robot's link shapes; the free surface) and `timeseries.csv` (the link states and wrenches).
pub fn load_swim(dir: &Path) -> Result<SwimData> {
    let summary_path = dir.join("summary.json");
    let text = std::fs::read_to_string(&summary_path).map_err(|e| Error::io(&summary_path, e))?;
    let summary: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(dir, format!("summary.json: {e}")))?;
    if summary["completed"] != serde_json::Value::Bool(true) {
        return Err(bad(
            dir,
            "the run did not complete (summary.json: completed is not true)",
        ));
    }
    let scene_path = summary["scene"]
        .as_str()
        .ok_or_else(|| bad(dir, "summary.json has no \"scene\""))?;
    let overrides: Vec<String> = summary["overrides"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|v| v.as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default();
    let surface_height_m = summary["free_surface_height_m"].as_f64().ok_or_else(|| {
        bad(
            dir,
            "summary.json has no free_surface_height_m (a run of a medium without a free \
             surface, or of a sandswim before it was recorded)",
        )
    })?;
    let scene = LoadedScene::from_file(Path::new(scene_path), &overrides).map_err(|e| {
        bad(
            dir,
            format!(
                "its scene {scene_path} (as summary.json names it, relative to where the run \
                 started; run calibrate-rft from there): {e}"
            ),
        )
    })?;
    let from_time_s = match &scene.scene.controller {
        ControllerSection::Wave { ramp_s, .. } => *ramp_s,
        _ => 0.0,
    };
    let model = crate::setup::robot::load_robot(&scene)?;
    // Shapes in the links' body frames (centre of mass origin), as the medium receives them;
    // they do not depend on the pose the robot is built at.
    let start = StartPose {
        root: crate::math::Pose::IDENTITY,
        joint_positions: vec![0.0; model.joints.len()],
    };
    let body = crate::robot::RobotBody::build(&model, &start, 1e-4, crate::math::Vector::ZERO)?;
    let shapes = body.link_shapes().to_vec();
    let rod_axes = model.link_body_axes();
    let gyration_m = link_rods(&shapes, &rod_axes)?
        .iter()
        .map(|r| r.length / 12f64.sqrt())
        .collect();
    let series = dir.join("timeseries.csv");
    let mut reader = csv::Reader::from_path(&series).map_err(|e| bad(dir, e))?;
    let header = reader.headers().map_err(|e| bad(dir, e))?.clone();
    let col = |name: &str| {
        header.iter().position(|h| h == name).ok_or_else(|| {
            bad(
                dir,
                format!(
                    "timeseries.csv has no column {name}: run the swim with \
                     --set output.link_states=true --set output.link_wrenches=true"
                ),
            )
        })
    };
    use crate::output::timeseries::{LINK_STATE_COLUMNS, LINK_WRENCH_COLUMNS};
    let time_col = col("time_s")?;
    let mut state_cols = Vec::new();
    let mut wrench_cols = Vec::new();
    for s in &shapes {
        let st: Vec<usize> = LINK_STATE_COLUMNS
            .iter()
            .map(|c| col(&format!("{}_{c}", s.name)))
            .collect::<Result<_>>()?;
        let wr: Vec<usize> = LINK_WRENCH_COLUMNS
            .iter()
            .map(|c| col(&format!("{}_{c}", s.name)))
            .collect::<Result<_>>()?;
        state_cols.push(st);
        wrench_cols.push(wr);
    }
    let mut samples = Vec::new();
    for (i, rec) in reader.records().enumerate() {
        let rec = rec.map_err(|e| bad(dir, e))?;
        let num = |c: usize| -> Result<f64> {
            rec.get(c)
                .and_then(|v| v.parse::<f64>().ok())
                .ok_or_else(|| {
                    bad(
                        dir,
                        format!("timeseries.csv row {}: column {c} is not a number", i + 2),
                    )
                })
        };
        if num(time_col)? < from_time_s {
            continue;
        }
        let mut links = Vec::with_capacity(shapes.len());
        let mut wrenches = Vec::with_capacity(shapes.len());
        for (st, wr) in state_cols.iter().zip(&wrench_cols) {
            let v: Vec<f64> = st.iter().map(|c| num(*c)).collect::<Result<_>>()?;
            let w: Vec<f64> = wr.iter().map(|c| num(*c)).collect::<Result<_>>()?;
            let p = crate::math::Vector::new(v[0], v[1], v[2]);
            let q = crate::math::Rotation::from_xyzw(v[4], v[5], v[6], v[3]).normalize();
            links.push(LinkState {
                pose: crate::math::Pose::from_parts(p, q),
                com: p,
                linvel: crate::math::Vector::new(v[7], v[8], v[9]),
                angvel: crate::math::Vector::new(v[10], v[11], v[12]),
            });
            wrenches.push(Wrench {
                force: crate::math::Vector::new(w[0], w[1], w[2]),
                torque: crate::math::Vector::new(w[3], w[4], w[5]),
            });
        }
        samples.push((links, wrenches));
    }
    if samples.is_empty() {
        return Err(bad(
            dir,
            format!("timeseries.csv has no rows after the ramp (t ≥ {from_time_s} s)"),
        ));
    }
    Ok(SwimData {
        source: dir.display().to_string(),
        shapes,
        rod_axes,
        gyration_m,
        surface_height_m,
        from_time_s,
        samples,
    })
}

/// How the RFT medium is set up for the fit (as the RFT scenes that will use the law).
#[derive(Clone, Copy, Debug)]
pub struct SwimFitOptions {
    /// End-face width (m; 0: the plain rod law).
    pub end_face_width_m: f64,
    pub rod_slices: usize,
    pub shield_gap_m: f64,
    pub regularisation_speed_m_s: f64,
    /// Constrain the fit so that the law, on the swims' own kinematics, gives the same total
    /// force along x (the robot's heading) as the DEM did, summed over every link and row
    /// (see [`fit_swims`]).
    pub balance: bool,
}

impl Default for SwimFitOptions {
    fn default() -> Self {
        SwimFitOptions {
            end_face_width_m: 0.0,
            rod_slices: DEFAULT_ROD_SLICES,
            shield_gap_m: DEFAULT_SHIELD_GAP,
            regularisation_speed_m_s: DEFAULT_REGULARISATION_SPEED,
            balance: true,
        }
    }
}

/// The fitted law and how well it describes the swims' link forces.
#[derive(Clone, Debug)]
pub struct SwimFit {
    pub law: RodLaw,
    /// RMS of the residual over every fitted component (N).
    pub residual_rms_n: f64,
    /// R² of the link forces along x, along y, and of the yaw torques / gyration radius.
    pub r2: [f64; 3],
    /// Rows (time samples × swims) and fitted numbers (rows × links × 3).
    pub rows: usize,
    pub components: usize,
}

/// A law with every C zero except the one `unit` sets to 1.
fn unit_law(opts: &SwimFitOptions, gamma0: f64, p_perp: f64, p_par: f64, unit: usize) -> RodLaw {
    let mut c = [0.0; 4];
    c[unit] = 1.0;
    RodLaw {
        reference_depth_m: REFERENCE_DEPTH_M,
        c_s_perp_n_m: c[0],
        c_f_perp_n_m: c[1],
        gamma0,
        depth_exponent_perp: p_perp,
        c_f_par_n_m: c[2],
        c_s_par_n_m: c[3],
        depth_exponent_par: p_par,
        regularisation_speed_m_s: opts.regularisation_speed_m_s,
        end_face_width_m: opts.end_face_width_m,
    }
}

/// The fitted components of every row of `data` under `law`: per link Fx, Fy, Tz/r_g.
fn predict(data: &[SwimData], law: RodLaw, opts: &SwimFitOptions) -> Result<Vec<f64>> {
    let mut out = Vec::new();
    for d in data {
        let mut medium = RftMedium::with_shield_gap(
            Law::Rod(law),
            d.surface_height_m,
            DEFAULT_ELEMENT_SIZE,
            opts.shield_gap_m,
        )?
        .with_rod_slices(opts.rod_slices)?
        .with_rod_axes(d.rod_axes.clone());
        let mut w = vec![Wrench::ZERO; d.shapes.len()];
        for (links, _) in &d.samples {
            w.fill(Wrench::ZERO);
            medium.link_wrenches(0.0, links, &d.shapes, &mut w)?;
            push_components(&mut out, &w, &d.gyration_m);
        }
    }
    Ok(out)
}

fn push_components(out: &mut Vec<f64>, w: &[Wrench], gyration: &[f64]) {
    for (w, g) in w.iter().zip(gyration) {
        out.extend([w.force.x, w.force.y, w.torque.z / g]);
    }
}

fn measured(data: &[SwimData]) -> Vec<f64> {
    let mut out = Vec::new();
    for d in data {
        for (_, w) in &d.samples {
            push_components(&mut out, w, &d.gyration_m);
        }
    }
    out
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Solves the small dense system G·c = b (normal or KKT equations, k ≤ 7) by Gaussian elimination with partial
/// pivoting; `None` when G is singular to working precision.
fn solve(mut g: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let k = b.len();
    let scale = g.iter().flatten().fold(0.0, |m: f64, v| m.max(v.abs()));
    for col in 0..k {
        let piv = (col..k).max_by(|x, y| g[*x][col].abs().total_cmp(&g[*y][col].abs()))?;
        // (NaN fails the comparison too)
        if g[piv][col].abs().partial_cmp(&(1e-10 * scale)) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        g.swap(col, piv);
        b.swap(col, piv);
        let (pivot_row, below) = g.split_at_mut(col + 1);
        let pivot_row = &pivot_row[col];
        for (r, row) in below.iter_mut().enumerate() {
            let f = row[col] / pivot_row[col];
            for (x, p) in row[col..].iter_mut().zip(&pivot_row[col..]) {
                *x -= f * p;
            }
            b[col + 1 + r] -= f * b[col];
        }
    }
    let mut c = vec![0.0; k];
    for r in (0..k).rev() {
        let s: f64 = (r + 1..k).map(|j| g[r][j] * c[j]).sum();
        c[r] = (b[r] - s) / g[r][r];
    }
    Some(c)
}

/// The γ₀ grid (0 and a rough log grid: the swims' data resolve γ₀ only roughly).
const GAMMA_GRID: [f64; 9] = [0.0, 0.1, 0.3, 1.0, 2.0, 3.0, 10.0, 30.0, 100.0];

/// The depth exponents' grid, 0 … 2 in steps of 0.1.
fn exponent_grid() -> Vec<f64> {
    (0..=20).map(|k| k as f64 * 0.1).collect()
}

/// Σ over rows and links of the x components (the forces along the heading) of a column or
/// of the data (interleaved Fx, Fy, Tz/r_g).
fn forward_sum(col: &[f64]) -> f64 {
    col.iter().step_by(3).sum()
}

/// Where each swim's numbers lie in a column or the data (rows × links × 3, swim by swim).
fn swim_spans(data: &[SwimData]) -> Vec<std::ops::Range<usize>> {
    let mut start = 0;
    data.iter()
        .map(|d| {
            let n = d.samples.len() * d.shapes.len() * 3;
            start += n;
            start - n..start
        })
        .collect()
}

/// Fits the rod law to the swims (see the module doc). With `opts.balance`, the least squares
/// is solved under one equality per swim: the law's total force along x over each swim
/// equals the DEM's (one equality over all swims together let a fit trade a net thrust on one
/// swim against a net drag on another, and the RFT robot then swam 7–43 % off the DEM on its
/// own training gaits; docs/rft.md). Why: a swimmer's speed is set by the balance of thrust and drag along its heading,
/// a small difference of large forces; an unconstrained fit to the instantaneous forces can
/// leave a net mean thrust on the very kinematics it was fitted to (the DEM's net force over
/// whole cycles is ≈ 0, the robot's momentum changing little), and the RFT robot then swims
/// faster than the DEM one. The constraint makes the law reproduce the training swims' force
/// balance; whether that carries to other gaits is the held-out runs' question.
pub fn fit_swims(data: &[SwimData], opts: &SwimFitOptions) -> Result<SwimFit> {
    let y = measured(data);
    if y.len() < 50 {
        return Err(Error::input(format!(
            "calibrate-rft --from-swim: {} fitted numbers are too few for 7 coefficients; \
             record more rows (output.sample_hz) or a longer swim",
            y.len()
        )));
    }
    let pg = exponent_grid();
    // Columns: C_S⊥ at each (γ₀, p⊥); C_F⊥ at each p⊥; C_F∥ and C_S∥ at each p∥.
    let mut s_perp = Vec::new();
    for g in GAMMA_GRID {
        let mut row = Vec::new();
        for p in &pg {
            row.push(predict(data, unit_law(opts, g, *p, 1.0, 0), opts)?);
        }
        s_perp.push(row);
    }
    let f_perp = pg
        .iter()
        .map(|p| predict(data, unit_law(opts, 0.0, *p, 1.0, 1), opts))
        .collect::<Result<Vec<_>>>()?;
    let f_par = pg
        .iter()
        .map(|p| predict(data, unit_law(opts, 0.0, 1.0, *p, 2), opts))
        .collect::<Result<Vec<_>>>()?;
    let s_par = pg
        .iter()
        .map(|p| predict(data, unit_law(opts, 0.0, 1.0, *p, 3), opts))
        .collect::<Result<Vec<_>>>()?;
    let yy = dot(&y, &y);
    let spans = swim_spans(data);
    let y_forward: Vec<f64> = spans.iter().map(|r| forward_sum(&y[r.clone()])).collect();
    let mut best: Option<(f64, usize, usize, usize, Vec<f64>)> = None;
    for (gi, row) in s_perp.iter().enumerate() {
        for (pi, sp) in row.iter().enumerate() {
            for ai in 0..pg.len() {
                let cols: [&[f64]; 4] = [sp, &f_perp[pi], &f_par[ai], &s_par[ai]];
                // γ₀ = 0 makes the C_S⊥ column vanish: fit the other three, C_S⊥ = 0.
                let used: Vec<usize> = (0..4).filter(|k| dot(cols[*k], cols[*k]) > 0.0).collect();
                let g: Vec<Vec<f64>> = used
                    .iter()
                    .map(|i| used.iter().map(|j| dot(cols[*i], cols[*j])).collect())
                    .collect();
                let b: Vec<f64> = used.iter().map(|i| dot(cols[*i], &y)).collect();
                let solved = if opts.balance {
                    if spans.len() >= used.len() {
                        // as many equalities as coefficients: nothing left to fit
                        continue;
                    }
                    // KKT system [[G, Aᵀ], [A, 0]]·[c, λ] = [b, Σ Fx of the DEM per swim],
                    // A[s][i] = Σ Fx of column i over swim s
                    let a: Vec<Vec<f64>> = spans
                        .iter()
                        .map(|r| {
                            used.iter()
                                .map(|i| forward_sum(&cols[*i][r.clone()]))
                                .collect()
                        })
                        .collect();
                    let mut gk: Vec<Vec<f64>> = g
                        .iter()
                        .enumerate()
                        .map(|(k, row)| {
                            row.iter()
                                .copied()
                                .chain(a.iter().map(|ar| ar[k]))
                                .collect()
                        })
                        .collect();
                    for ar in &a {
                        gk.push(
                            ar.iter()
                                .copied()
                                .chain(std::iter::repeat_n(0.0, a.len()))
                                .collect(),
                        );
                    }
                    let bk: Vec<f64> = b.iter().copied().chain(y_forward.iter().copied()).collect();
                    solve(gk, bk).map(|mut c| {
                        c.truncate(used.len());
                        c
                    })
                } else {
                    solve(g.clone(), b.clone())
                };
                let Some(c) = solved else {
                    continue;
                };
                // RSS = yᵀy − 2cᵀb + cᵀGc
                let mut rss = yy - 2.0 * dot(&c, &b);
                for (r, gr) in g.iter().enumerate() {
                    rss += c[r] * dot(gr, &c);
                }
                if best.as_ref().is_none_or(|b| rss < b.0) {
                    let mut full = vec![0.0; 4];
                    for (k, i) in used.iter().enumerate() {
                        full[*i] = c[k];
                    }
                    best = Some((rss, gi, pi, ai, full));
                }
            }
        }
    }
    let (_, gi, pi, ai, c) = best.ok_or_else(|| {
        Error::input(format!(
            "calibrate-rft --from-swim: the coefficients are not determined by these {} \
             swims (every grid point singular, or, with the force balance of each swim imposed, \
             as many swims as coefficients: give at most 3, or --unbalanced)",
            data.len()
        ))
    })?;
    let law = RodLaw {
        reference_depth_m: REFERENCE_DEPTH_M,
        c_s_perp_n_m: c[0],
        c_f_perp_n_m: c[1],
        gamma0: GAMMA_GRID[gi],
        depth_exponent_perp: pg[pi],
        c_f_par_n_m: c[2],
        c_s_par_n_m: c[3],
        depth_exponent_par: pg[ai],
        regularisation_speed_m_s: opts.regularisation_speed_m_s,
        end_face_width_m: opts.end_face_width_m,
    };
    let fit = predict(data, law, opts)?;
    Ok(SwimFit {
        law,
        residual_rms_n: residual_rms(&y, &fit),
        r2: r_squared(&y, &fit),
        rows: data.iter().map(|d| d.samples.len()).sum(),
        components: y.len(),
    })
}

/// RMS of the residual between data `y` and model `fit` (N).
fn residual_rms(y: &[f64], fit: &[f64]) -> f64 {
    let rss: f64 = y.iter().zip(fit).map(|(a, b)| (a - b).powi(2)).sum();
    (rss / y.len().max(1) as f64).sqrt()
}

/// R² of each of the three interleaved components (Fx, Fy, Tz/r_g).
fn r_squared(y: &[f64], fit: &[f64]) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (k, o) in out.iter_mut().enumerate() {
        let ys: Vec<f64> = y.iter().skip(k).step_by(3).copied().collect();
        let fs: Vec<f64> = fit.iter().skip(k).step_by(3).copied().collect();
        let mean = ys.iter().sum::<f64>() / ys.len().max(1) as f64;
        let tot: f64 = ys.iter().map(|v| (v - mean).powi(2)).sum();
        let res: f64 = ys.iter().zip(&fs).map(|(a, b)| (a - b).powi(2)).sum();
        *o = if tot > 0.0 { 1.0 - res / tot } else { f64::NAN };
    }
    out
}

/// How well `law` predicts the link forces of `data` (swims not used in its fit): the
/// residual RMS (N) and R² per component.
pub fn score(data: &[SwimData], law: RodLaw, opts: &SwimFitOptions) -> Result<(f64, [f64; 3])> {
    let y = measured(data);
    let fit = predict(data, law, opts)?;
    Ok((residual_rms(&y, &fit), r_squared(&y, &fit)))
}

/// The end-face width of the end-face variant for a robot: its root link's extent across its
/// rod axis in the horizontal plane of its body frame (a segment's width; the smallest extent
/// when the axis is vertical).
pub fn end_face_width(shapes: &[LinkShapes], rod_axes: &[crate::math::Vector]) -> Result<f64> {
    let root = shapes
        .first()
        .ok_or_else(|| Error::input("calibrate-rft --from-swim: the robot has no links"))?;
    let rod = match rod_axes.first() {
        Some(a) => link_rod_along(root, *a)?,
        None => crate::medium::rft::link_rod(root)?,
    };
    let mut lo = crate::math::Vector::splat(f64::INFINITY);
    let mut hi = crate::math::Vector::splat(f64::NEG_INFINITY);
    for (pose, shape) in &root.shapes {
        let b = shape.compute_aabb(pose);
        lo = lo.min(b.mins);
        hi = hi.max(b.maxs);
    }
    let e = hi - lo;
    let axis = (0..3)
        .max_by(|a, b| rod.axis[*a].abs().total_cmp(&rod.axis[*b].abs()))
        .unwrap_or(0);
    Ok(match axis {
        0 => e.y,
        1 => e.x,
        _ => e.x.min(e.y),
    })
}

/// What `calibrate_from_swims` made: the fit, the held-out scores (source, residual RMS (N),
/// R² per component) and the coefficient file written.
pub struct SwimCalibration {
    pub fit: SwimFit,
    pub held_out: Vec<(String, f64, [f64; 3])>,
    pub file: crate::medium::rft::CoefficientFile,
}

/// Fits `form` (rod or rod-ends) to the swims in `train`, scores it on those in `held_out`,
/// and writes the coefficient file `out` with the provenance and the scores.
pub fn calibrate_from_swims(
    train: &[std::path::PathBuf],
    held_out: &[std::path::PathBuf],
    out: &Path,
    form: super::Form,
    balance: bool,
) -> Result<SwimCalibration> {
    let train_data = train
        .iter()
        .map(|d| load_swim(d))
        .collect::<Result<Vec<_>>>()?;
    let end_face_width_m = match form {
        super::Form::Rod => 0.0,
        super::Form::RodEnds => end_face_width(&train_data[0].shapes, &train_data[0].rod_axes)?,
        super::Form::Area => {
            return Err(Error::input(
                "calibrate-rft --from-swim fits the rod law: use --form rod or --form rod-ends",
            ))
        }
    };
    let opts = SwimFitOptions {
        end_face_width_m,
        balance,
        ..SwimFitOptions::default()
    };
    let fit = fit_swims(&train_data, &opts)?;
    drop(train_data);
    let mut scores = Vec::new();
    for d in held_out {
        let data = load_swim(d)?;
        let (rms, r2) = score(std::slice::from_ref(&data), fit.law, &opts)?;
        scores.push((d.display().to_string(), rms, r2));
    }
    let mut cal = toml::Table::new();
    let strings = |v: &[std::path::PathBuf]| {
        toml::Value::Array(
            v.iter()
                .map(|d| toml::Value::String(d.display().to_string()))
                .collect(),
        )
    };
    cal.insert("method".into(), toml::Value::String(
        "least squares on the DEM link forces of swims (Fx, Fy, Tz/r_g per link and row after the \
         ramp), src/study/rft_calibrate/swim_fit.rs".into()));
    cal.insert("swims".into(), strings(train));
    cal.insert("rows".into(), toml::Value::Integer(fit.rows as i64));
    cal.insert("forward_balance".into(), toml::Value::Boolean(balance));
    cal.insert(
        "residual_rms_n".into(),
        toml::Value::Float(fit.residual_rms_n),
    );
    cal.insert(
        "r2_fx_fy_tz".into(),
        toml::Value::Array(fit.r2.iter().map(|v| toml::Value::Float(*v)).collect()),
    );
    for (src, rms, r2) in &scores {
        let mut t = toml::Table::new();
        t.insert("residual_rms_n".into(), toml::Value::Float(*rms));
        t.insert(
            "r2_fx_fy_tz".into(),
            toml::Value::Array(r2.iter().map(|v| toml::Value::Float(*v)).collect()),
        );
        cal.insert(format!("held_out {src}"), toml::Value::Table(t));
    }
    let file = crate::medium::rft::CoefficientFile {
        law: Law::Rod(fit.law),
        uncertainty: None,
        // where it holds is the held-out runs' to say, added by hand (docs/rft.md)
        validity: None,
        calibration: Some(cal),
        data: Vec::new(),
    };
    let dirs: Vec<String> = train
        .iter()
        .map(|d| format!(" --from-swim {}", d.display()))
        .collect();
    let how = format!(
        "fitted to the DEM link forces of swims by `sandswim calibrate-rft{} --out {}{}{}`",
        dirs.concat(),
        out.display(),
        form.flag(),
        if balance { "" } else { " --unbalanced" }
    );
    let header = format!(
        "{};\n{how} (sandswim {}).\nAn empirical law of the swimming robot in this medium: no \
         [uncertainty] (the rows are correlated samples of one trajectory); [calibration] has the \
         fit's R² and residual. docs/rft.md \"Fitted to swims\".",
        super::form_header(&file.law),
        env!("CARGO_PKG_VERSION")
    );
    std::fs::write(out, file.to_toml(&header)?).map_err(|e| Error::io(out, e))?;
    Ok(SwimCalibration {
        fit,
        held_out: scores,
        file,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_equations_are_solved() {
        // G = AᵀA for A = [[1,0],[1,1],[1,2]], b = Aᵀy for y = 1 + 2x: c = (1, 2)
        let g = vec![vec![3.0, 3.0], vec![3.0, 5.0]];
        let b = vec![1.0 + 3.0 + 5.0, 3.0 + 10.0];
        let c = solve(g, b).unwrap();
        assert!(
            (c[0] - 1.0).abs() < 1e-12 && (c[1] - 2.0).abs() < 1e-12,
            "{c:?}"
        );
        assert!(solve(vec![vec![1.0, 1.0], vec![1.0, 1.0]], vec![1.0, 1.0]).is_none());
    }
}
