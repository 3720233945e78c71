//! Least-squares fit of the sand-swimming law's C_S, C_F, γ₀ to measured rod forces.
//!
//! The model of a measurement is the RFT force on the same rod (`drag::rft_force`: the medium's
//! own surface elements, so the fit and the scenes use one code path). It is linear in C_S and
//! C_F for fixed γ₀ (`law`: σ∥ and σ⊥ are), so the fit solves the linear problem for each γ₀
//! and minimises the residual sum of squares over γ₀ (a log grid 1e-2 … 1e2 and 0, then golden
//! section between the best grid point's neighbours). Residuals are F∥ and F⊥ of every point,
//! unweighted (N). Uncertainty: the Gauss–Newton covariance σ²·(JᵀJ)⁻¹ with σ² = RSS/(m − 3)
//! from the scatter of the residuals (m = 2 × points), J the model's derivatives at the optimum.

use super::drag::{rft_force, RodDrag, RodForce};
use crate::error::{Error, Result};
use crate::medium::rft::coefficients::{LawUncertainty, Uncertainty};
use crate::medium::rft::{Law, RftLaw};

/// One measurement: the rod and its mean force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    pub rod: RodDrag,
    pub force: RodForce,
}

/// The fit's result.
#[derive(Clone, Debug, PartialEq)]
pub struct Fit {
    pub law: Law,
    pub sigma: LawUncertainty,
    /// √(RSS/(m − k)) (N), k coefficients: the scatter of the data about the fit.
    pub residual_rms_n: f64,
    /// The fit's prediction at every point, in order.
    pub predicted: Vec<RodForce>,
}

fn law(c_s: f64, c_f: f64, gamma0: f64, v0: f64) -> RftLaw {
    RftLaw {
        c_s_n_m3: c_s,
        c_f_n_m3: c_f,
        gamma0,
        regularisation_speed_m_s: v0,
    }
}

fn pair(f: RodForce) -> [f64; 2] {
    [f.parallel, f.perpendicular]
}

/// The model's basis at γ₀: per point, the force with (C_S, C_F) = (1, 0) and (0, 1).
fn basis(points: &[Point], gamma0: f64, v0: f64, h: f64) -> Result<Vec<([f64; 2], [f64; 2])>> {
    points
        .iter()
        .map(|p| {
            let s = rft_force(law(1.0, 0.0, gamma0, v0), h, &p.rod)?;
            let f = rft_force(law(0.0, 1.0, gamma0, v0), h, &p.rod)?;
            Ok((pair(s), pair(f)))
        })
        .collect()
}

/// Best (C_S, C_F) at fixed γ₀ and its residual sum of squares.
fn linear(points: &[Point], b: &[([f64; 2], [f64; 2])]) -> Result<(f64, f64, f64)> {
    let (mut ss, mut sf, mut ff, mut sy, mut fy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (p, (gs, gf)) in points.iter().zip(b) {
        let y = pair(p.force);
        for k in 0..2 {
            ss += gs[k] * gs[k];
            sf += gs[k] * gf[k];
            ff += gf[k] * gf[k];
            sy += gs[k] * y[k];
            fy += gf[k] * y[k];
        }
    }
    let det = ss * ff - sf * sf;
    if det.abs() <= 1e-12 * ss * ff {
        return Err(Error::input(
            "RFT fit: C_S and C_F cannot be told apart from these points; use several angles \
             between 0° and 90°",
        ));
    }
    let c_s = (sy * ff - fy * sf) / det;
    let c_f = (fy * ss - sy * sf) / det;
    let mut rss = 0.0;
    for (p, (gs, gf)) in points.iter().zip(b) {
        let y = pair(p.force);
        for k in 0..2 {
            rss += (y[k] - c_s * gs[k] - c_f * gf[k]).powi(2);
        }
    }
    Ok((c_s, c_f, rss))
}

/// Fits C_S, C_F, γ₀ (see the module doc); v₀ and the element size are given.
pub fn fit(points: &[Point], v0: f64, element_size_m: f64) -> Result<Fit> {
    if points.len() < 2 {
        return Err(Error::input(
            "RFT fit: need at least 2 points (3 coefficients, 2 components each)",
        ));
    }
    let rss_at =
        |g: f64| -> Result<f64> { Ok(linear(points, &basis(points, g, v0, element_size_m)?)?.2) };
    let mut grid: Vec<f64> = vec![0.0];
    grid.extend((0..=200).map(|k| 10f64.powf(-2.0 + 4.0 * k as f64 / 200.0)));
    let mut best = (0, f64::INFINITY);
    for (i, g) in grid.iter().enumerate() {
        let r = rss_at(*g)?;
        if r < best.1 {
            best = (i, r);
        }
    }
    let (mut lo, mut hi) = (
        grid[best.0.saturating_sub(1)],
        grid[(best.0 + 1).min(grid.len() - 1)],
    );
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..60 {
        let a = hi - phi * (hi - lo);
        let b = lo + phi * (hi - lo);
        if rss_at(a)? < rss_at(b)? {
            hi = b;
        } else {
            lo = a;
        }
    }
    let gamma0 = 0.5 * (lo + hi);
    let b = basis(points, gamma0, v0, element_size_m)?;
    let (c_s, c_f, rss) = linear(points, &b)?;
    // Jacobian columns: ∂/∂C_S = g_S, ∂/∂C_F = g_F, ∂/∂γ₀ = C_S·∂g_S/∂γ₀ (central difference).
    let dg = 1e-4 * gamma0.max(1e-2);
    let bp = basis(points, gamma0 + dg, v0, element_size_m)?;
    let bm = basis(points, (gamma0 - dg).max(0.0), v0, element_size_m)?;
    let span = gamma0 + dg - (gamma0 - dg).max(0.0);
    let mut jtj = [[0.0; 3]; 3];
    for i in 0..points.len() {
        for k in 0..2 {
            let row = [b[i].0[k], b[i].1[k], c_s * (bp[i].0[k] - bm[i].0[k]) / span];
            for r in 0..3 {
                for c in 0..3 {
                    jtj[r][c] += row[r] * row[c];
                }
            }
        }
    }
    let m = 2 * points.len();
    let dof = m.saturating_sub(3).max(1) as f64;
    let s2 = rss / dof;
    // The columns differ by orders of magnitude (N per N/m³ against N per unit γ₀): invert
    // the correlation form D⁻¹·JᵀJ·D⁻¹, D = √diag, then undo the scaling.
    let d: Vec<f64> = (0..3)
        .map(|k| jtj[k][k].sqrt().max(f64::MIN_POSITIVE))
        .collect();
    let mut scaled = jtj;
    for r in 0..3 {
        for c in 0..3 {
            scaled[r][c] /= d[r] * d[c];
        }
    }
    let mut cov = invert3(scaled).ok_or_else(|| {
        Error::input("RFT fit: the coefficients are not determined by these points (singular JᵀJ)")
    })?;
    for r in 0..3 {
        for c in 0..3 {
            cov[r][c] /= d[r] * d[c];
        }
    }
    let predicted = points
        .iter()
        .map(|p| rft_force(law(c_s, c_f, gamma0, v0), element_size_m, &p.rod))
        .collect::<Result<Vec<_>>>()?;
    Ok(Fit {
        law: Law::Area(law(c_s, c_f, gamma0, v0)),
        sigma: LawUncertainty::Area(Uncertainty {
            c_s_n_m3: (s2 * cov[0][0]).sqrt(),
            c_f_n_m3: (s2 * cov[1][1]).sqrt(),
            gamma0: (s2 * cov[2][2]).sqrt(),
        }),
        residual_rms_n: s2.sqrt(),
        predicted,
    })
}

/// Inverse of a symmetric 3×3 matrix (None if singular).
fn invert3(a: [[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let cof =
        |r0: usize, r1: usize, c0: usize, c1: usize| a[r0][c0] * a[r1][c1] - a[r0][c1] * a[r1][c0];
    let c = [
        [cof(1, 2, 1, 2), -cof(1, 2, 0, 2), cof(1, 2, 0, 1)],
        [-cof(0, 2, 1, 2), cof(0, 2, 0, 2), -cof(0, 2, 0, 1)],
        [cof(0, 1, 1, 2), -cof(0, 1, 0, 2), cof(0, 1, 0, 1)],
    ];
    let det = a[0][0] * c[0][0] + a[0][1] * c[0][1] + a[0][2] * c[0][2];
    let scale = a.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    if det.abs() <= 1e-12 * scale.powi(3) {
        return None;
    }
    let mut inv = [[0.0; 3]; 3];
    for r in 0..3 {
        for k in 0..3 {
            inv[r][k] = c[k][r] / det;
        }
    }
    Some(inv)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rod(angle_deg: f64, depth_m: f64) -> RodDrag {
        RodDrag {
            size_m: [0.05, 0.025, 0.04],
            angle_deg,
            depth_m,
            speed_m_s: 0.1,
        }
    }

    /// Data made by the model itself with known coefficients are fitted back exactly (to the
    /// golden section's resolution), with a vanishing residual.
    struct Fitted {
        law: RftLaw,
        residual_rms_n: f64,
    }

    #[test]
    fn recovers_known_coefficients() {
        let truth = law(2.0e4, 7.0e3, 1.7, 1e-3);
        let points: Vec<Point> = [0.0, 20.0, 45.0, 70.0, 90.0]
            .iter()
            .flat_map(|a| [0.04, 0.07].map(|d| (*a, d)))
            .map(|(a, d)| Point {
                rod: rod(a, d),
                force: rft_force(truth, 0.01, &rod(a, d)).unwrap(),
            })
            .collect();
        let fitted = fit(&points, 1e-3, 0.01).unwrap();
        let f = Fitted {
            law: *fitted.law.area().unwrap(),
            residual_rms_n: fitted.residual_rms_n,
        };
        assert!((f.law.c_s_n_m3 / 2.0e4 - 1.0).abs() < 1e-6, "{:?}", f.law);
        assert!((f.law.c_f_n_m3 / 7.0e3 - 1.0).abs() < 1e-6, "{:?}", f.law);
        assert!((f.law.gamma0 / 1.7 - 1.0).abs() < 1e-5, "{:?}", f.law);
        assert!(f.residual_rms_n < 1e-6, "{}", f.residual_rms_n);
    }

    #[test]
    fn invert3_inverts() {
        let a = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        let i = invert3(a).unwrap();
        for (r, row) in a.iter().enumerate() {
            for c in 0..3 {
                let p: f64 = row.iter().zip(&i).map(|(x, ik)| x * ik[c]).sum();
                assert!((p - if r == c { 1.0 } else { 0.0 }).abs() < 1e-12);
            }
        }
    }
}
