//! Least-squares fit of the rod law (`medium::rft::rod`) to measured rod forces.
//!
//! The rod form's F⊥ and F∥ have no coefficient in common, so they are fitted separately:
//! F⊥ of every point to (C_S⊥, C_F⊥, γ₀, p⊥), F∥ of every point to (C_F∥, C_S∥, p∥). Each is
//! linear in its two C's for fixed (γ₀, p), so the fit solves the linear problem on a grid
//! (γ₀: 0 and a log grid 1e-2 … 1e2; p: 0 … 3 in steps of 0.01) and refines the best grid
//! point by alternating golden sections between its neighbours. Residuals are unweighted (N).
//! The model of a measurement is the rod law on a translating horizontal rod of the measured
//! length, L·s(v)·F(ψ, depth), which is what the medium computes for it (every slice at the
//! same depth and velocity); the reported predictions are the medium's own (`rft_force`).
//! Uncertainty: σ²·(JᵀJ)⁻¹ per component, σ² = RSS/(m − k) (m = points, k = 4 or 3).

use super::drag::{rft_force, RodForce};
use super::fit::{Fit, Point};
use crate::error::{Error, Result};
use crate::medium::rft::{Law, LawUncertainty, RodLaw, RodUncertainty};

/// Reference depth of the fitted coefficients (m): the paper robot's mid-plane. It only sets
/// the units (N/m at this depth); the fitted law does not depend on it.
pub const REFERENCE_DEPTH_M: f64 = 0.05;

struct Row {
    /// ψ (rad), depth ratio z/z_ref, L·s(v) (m), measured F∥, F⊥ (N), depth (m), s(v).
    psi: f64,
    ratio: f64,
    scale: f64,
    par: f64,
    perp: f64,
    depth: f64,
    reg: f64,
}

fn rows(points: &[Point], v0: f64) -> Vec<Row> {
    points
        .iter()
        .map(|p| {
            let v = p.rod.speed_m_s;
            Row {
                psi: p.rod.angle_deg.to_radians(),
                ratio: p.rod.depth_m / REFERENCE_DEPTH_M,
                scale: p.rod.size_m[0] * v / (v * v + v0 * v0).sqrt(),
                par: p.force.parallel,
                perp: p.force.perpendicular,
                depth: p.rod.depth_m,
                reg: v / (v * v + v0 * v0).sqrt(),
            }
        })
        .collect()
}

fn sin_beta(gamma0: f64, s: f64) -> f64 {
    let t = gamma0 * s;
    t / (1.0 + t * t).sqrt()
}

/// The two basis functions and the datum of each row, for the given nonlinear parameters.
type Basis = Vec<(f64, f64, f64)>;

fn perp_basis(rows: &[Row], gamma0: f64, p: f64) -> Basis {
    rows.iter()
        .map(|r| {
            let s = r.psi.sin();
            let d = r.scale * r.ratio.powf(p);
            (d * sin_beta(gamma0, s), d * s, r.perp)
        })
        .collect()
}

/// `cap`: per row the end face's share of F∥ (N), taken off the datum (end-face variant).
fn par_basis(rows: &[Row], p: f64, cap: &[f64]) -> Basis {
    rows.iter()
        .zip(cap)
        .map(|(r, cap)| {
            let (s, c) = r.psi.sin_cos();
            let d = r.scale * r.ratio.powf(p);
            (d * c, d * (1.0 - s), r.par - cap)
        })
        .collect()
}

/// Least squares y ≈ a·g₁ + b·g₂: (a, b, RSS); None when g₁, g₂ are not independent.
fn linear(b: &Basis) -> Option<(f64, f64, f64)> {
    let (mut aa, mut ab, mut bb, mut ay, mut by) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (g1, g2, y) in b {
        aa += g1 * g1;
        ab += g1 * g2;
        bb += g2 * g2;
        ay += g1 * y;
        by += g2 * y;
    }
    let det = aa * bb - ab * ab;
    if det.is_nan() || det.abs() <= 1e-12 * aa * bb {
        return None;
    }
    let a = (ay * bb - by * ab) / det;
    let c = (by * aa - ay * ab) / det;
    let rss = b
        .iter()
        .map(|(g1, g2, y)| (y - a * g1 - c * g2).powi(2))
        .sum();
    Some((a, c, rss))
}

fn golden(mut lo: f64, mut hi: f64, f: impl Fn(f64) -> f64) -> f64 {
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..60 {
        let a = hi - phi * (hi - lo);
        let b = lo + phi * (hi - lo);
        if f(a) < f(b) {
            hi = b;
        } else {
            lo = a;
        }
    }
    0.5 * (lo + hi)
}

fn neighbours(grid: &[f64], i: usize) -> (f64, f64) {
    (grid[i.saturating_sub(1)], grid[(i + 1).min(grid.len() - 1)])
}

/// σ of each parameter from σ²·(JᵀJ)⁻¹ (columns scaled to unit norm before inverting).
fn sigmas(jac: &[Vec<f64>], s2: f64) -> Result<Vec<f64>> {
    let k = jac.first().map_or(0, Vec::len);
    let mut a = vec![vec![0.0; k]; k];
    for row in jac {
        for r in 0..k {
            for c in 0..k {
                a[r][c] += row[r] * row[c];
            }
        }
    }
    let d: Vec<f64> = (0..k)
        .map(|i| a[i][i].sqrt().max(f64::MIN_POSITIVE))
        .collect();
    for r in 0..k {
        for c in 0..k {
            a[r][c] /= d[r] * d[c];
        }
    }
    // Gauss–Jordan with partial pivoting.
    let mut inv: Vec<Vec<f64>> = (0..k)
        .map(|i| (0..k).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
        .collect();
    for col in 0..k {
        let piv = (col..k)
            .max_by(|x, y| a[*x][col].abs().total_cmp(&a[*y][col].abs()))
            .unwrap_or(col);
        if a[piv][col].is_nan() || a[piv][col].abs() <= 1e-12 {
            return Err(Error::input(
                "RFT rod fit: the coefficients are not determined by these points (singular JᵀJ); \
                 use several angles and at least two depths",
            ));
        }
        a.swap(col, piv);
        inv.swap(col, piv);
        let p = a[col][col];
        for j in 0..k {
            a[col][j] /= p;
            inv[col][j] /= p;
        }
        for r in 0..k {
            if r != col {
                let f = a[r][col];
                for j in 0..k {
                    a[r][j] -= f * a[col][j];
                    inv[r][j] -= f * inv[col][j];
                }
            }
        }
    }
    Ok((0..k).map(|i| (s2 * inv[i][i]).sqrt() / d[i]).collect())
}

/// Fits the rod law (see the module doc); v₀ is given. `element_size_m` only passes to the
/// medium for the predictions (the rod form has no elements). `end_face_width_m` > 0 fits the
/// end-face variant (`RodLaw::end_face_width_m`): F⊥ first, then F∥ less the leading end
/// face's share w·s(v)·F⊥/ℓ(ψ′) (sin ψ′ = cos ψ) from the fitted F⊥ as the skin's data.
pub fn fit_rod(
    points: &[Point],
    v0: f64,
    element_size_m: f64,
    end_face_width_m: f64,
) -> Result<Fit> {
    let mut depths: Vec<f64> = points.iter().map(|p| p.rod.depth_m).collect();
    depths.sort_by(f64::total_cmp);
    depths.dedup();
    if points.len() < 5 || depths.len() < 2 {
        return Err(Error::input(format!(
            "RFT rod fit: need at least 5 points at 2 or more depths (4 coefficients per \
             component, a depth exponent each); got {} points at {} depth(s)",
            points.len(),
            depths.len()
        )));
    }
    let rows = rows(points, v0);
    let none = || {
        Error::input(
            "RFT rod fit: the two terms of a component cannot be told apart from these points; \
             use several angles between 0° and 90°",
        )
    };
    let rss_perp = |g: f64, p: f64| linear(&perp_basis(&rows, g, p)).map_or(f64::INFINITY, |x| x.2);
    let mut g_grid = vec![0.0];
    g_grid.extend((0..=200).map(|k| 10f64.powf(-2.0 + 4.0 * k as f64 / 200.0)));
    let p_grid: Vec<f64> = (0..=300).map(|k| k as f64 * 0.01).collect();
    // F⊥: grid over (γ₀, p⊥), then alternate golden sections within the neighbours.
    let mut best = (0, 0, f64::INFINITY);
    for (i, g) in g_grid.iter().enumerate() {
        for (j, p) in p_grid.iter().enumerate() {
            let r = rss_perp(*g, *p);
            if r < best.2 {
                best = (i, j, r);
            }
        }
    }
    let (g_lo, g_hi) = neighbours(&g_grid, best.0);
    let (p_lo, p_hi) = neighbours(&p_grid, best.1);
    let (mut g, mut p_perp) = (g_grid[best.0], p_grid[best.1]);
    for _ in 0..6 {
        g = golden(g_lo, g_hi, |x| rss_perp(x, p_perp));
        p_perp = golden(p_lo, p_hi, |x| rss_perp(g, x));
    }
    let (c_s_perp, c_f_perp, rss_p) = linear(&perp_basis(&rows, g, p_perp)).ok_or_else(none)?;
    let perp_law = RodLaw {
        reference_depth_m: REFERENCE_DEPTH_M,
        c_s_perp_n_m: c_s_perp,
        c_f_perp_n_m: c_f_perp,
        gamma0: g,
        depth_exponent_perp: p_perp,
        c_f_par_n_m: 0.0,
        c_s_par_n_m: 0.0,
        depth_exponent_par: 1.0,
        regularisation_speed_m_s: v0,
        end_face_width_m,
    };
    let cap: Vec<f64> = rows
        .iter()
        .map(|r| end_face_width_m * r.reg * perp_law.per_length(r.psi.cos(), r.depth).1)
        .collect();
    let rss_par = |p: f64| linear(&par_basis(&rows, p, &cap)).map_or(f64::INFINITY, |x| x.2);
    // F∥: grid over p∥, golden section.
    let j = (0..p_grid.len())
        .min_by(|a, b| rss_par(p_grid[*a]).total_cmp(&rss_par(p_grid[*b])))
        .unwrap_or(0);
    let (lo, hi) = neighbours(&p_grid, j);
    let p_par = golden(lo, hi, rss_par);
    let (c_f_par, c_s_par, rss_a) = linear(&par_basis(&rows, p_par, &cap)).ok_or_else(none)?;
    let law = RodLaw {
        c_f_par_n_m: c_f_par,
        c_s_par_n_m: c_s_par,
        depth_exponent_par: p_par,
        ..perp_law
    };
    // Jacobians: the linear columns are the bases; the nonlinear ones central differences.
    let m = rows.len();
    let model_perp = |g: f64, p: f64| -> Vec<f64> {
        perp_basis(&rows, g, p)
            .iter()
            .map(|(a, b, _)| c_s_perp * a + c_f_perp * b)
            .collect()
    };
    let model_par = |p: f64| -> Vec<f64> {
        par_basis(&rows, p, &cap)
            .iter()
            .map(|(a, b, _)| c_f_par * a + c_s_par * b)
            .collect()
    };
    let dg = 1e-4 * g.max(1e-2);
    let (g_up, g_dn) = (g + dg, (g - dg).max(0.0));
    let (mg_up, mg_dn) = (model_perp(g_up, p_perp), model_perp(g_dn, p_perp));
    let dp = 1e-4;
    let (mp_up, mp_dn) = (
        model_perp(g, p_perp + dp),
        model_perp(g, (p_perp - dp).max(0.0)),
    );
    let span_p = p_perp + dp - (p_perp - dp).max(0.0);
    let bp = perp_basis(&rows, g, p_perp);
    let jac_perp: Vec<Vec<f64>> = (0..m)
        .map(|i| {
            vec![
                bp[i].0,
                bp[i].1,
                (mg_up[i] - mg_dn[i]) / (g_up - g_dn),
                (mp_up[i] - mp_dn[i]) / span_p,
            ]
        })
        .collect();
    let (ma_up, ma_dn) = (model_par(p_par + dp), model_par((p_par - dp).max(0.0)));
    let span_a = p_par + dp - (p_par - dp).max(0.0);
    let ba = par_basis(&rows, p_par, &cap);
    let jac_par: Vec<Vec<f64>> = (0..m)
        .map(|i| vec![ba[i].0, ba[i].1, (ma_up[i] - ma_dn[i]) / span_a])
        .collect();
    let sp = sigmas(&jac_perp, rss_p / (m.saturating_sub(4).max(1)) as f64)?;
    let sa = sigmas(&jac_par, rss_a / (m.saturating_sub(3).max(1)) as f64)?;
    let predicted = points
        .iter()
        .map(|p| rft_force(law, element_size_m, &p.rod))
        .collect::<Result<Vec<RodForce>>>()?;
    Ok(Fit {
        law: Law::Rod(law),
        sigma: LawUncertainty::Rod(RodUncertainty {
            c_s_perp_n_m: sp[0],
            c_f_perp_n_m: sp[1],
            gamma0: sp[2],
            depth_exponent_perp: sp[3],
            c_f_par_n_m: sa[0],
            c_s_par_n_m: sa[1],
            depth_exponent_par: sa[2],
        }),
        residual_rms_n: ((rss_p + rss_a) / (2 * m).saturating_sub(7).max(1) as f64).sqrt(),
        predicted,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::rft_calibrate::drag::RodDrag;

    /// Data made by the medium's rod law with known coefficients are fitted back exactly.
    #[test]
    fn recovers_known_rod_coefficients() {
        let truth = RodLaw {
            reference_depth_m: REFERENCE_DEPTH_M,
            c_s_perp_n_m: 11.0,
            c_f_perp_n_m: 13.0,
            gamma0: 2.3,
            depth_exponent_perp: 0.45,
            c_f_par_n_m: 24.0,
            c_s_par_n_m: -6.0,
            depth_exponent_par: 0.9,
            regularisation_speed_m_s: 1e-3,
            end_face_width_m: 0.0,
        };
        let points: Vec<Point> = [0.0, 15.0, 45.0, 60.0, 90.0]
            .iter()
            .flat_map(|a| [0.04, 0.07].map(|d| (*a, d)))
            .map(|(a, d)| {
                let rod = RodDrag {
                    size_m: [0.05, 0.025, 0.04],
                    angle_deg: a,
                    depth_m: d,
                    speed_m_s: 0.1,
                };
                Point {
                    rod,
                    force: rft_force(truth, 0.01, &rod).unwrap(),
                }
            })
            .collect();
        let f = fit_rod(&points, 1e-3, 0.01, 0.0).unwrap();
        let l = *f.law.rod().unwrap();
        for (got, want) in [
            (l.c_s_perp_n_m, truth.c_s_perp_n_m),
            (l.c_f_perp_n_m, truth.c_f_perp_n_m),
            (l.gamma0, truth.gamma0),
            (l.depth_exponent_perp, truth.depth_exponent_perp),
            (l.c_f_par_n_m, truth.c_f_par_n_m),
            (l.c_s_par_n_m, truth.c_s_par_n_m),
            (l.depth_exponent_par, truth.depth_exponent_par),
        ] {
            assert!((got / want - 1.0).abs() < 1e-5, "{l:?}");
        }
        assert!(f.residual_rms_n < 1e-6, "{}", f.residual_rms_n);
    }
}
