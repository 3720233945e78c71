//! Velocity Verlet (kick–drift–kick) for translation and rotation of spheres.
//!
//! A step is a half kick with the forces of the previous step and a full drift, force
//! computation (contacts, then any external forces), and the second half kick. That second
//! half kick is *owed* at the end of a step and done at the start of the next one, in the same
//! pass as its first half kick ([`kick_drift`]: the two use the same forces); a state read at
//! the step boundary is brought up to date with [`kick`] (the world does it). The
//! velocity-dependent damping and friction see the half-step velocity, as in LAMMPS'
//! `fix nve/sphere`. Gravity enters as an acceleration here, so the force arrays hold contact
//! and external forces only (which is what wall reactions and the coupling read).

use super::particles::{Acc, Particles};
use crate::math::Vector;
use rayon::prelude::*;

const CHUNK: usize = 4096;

/// What the drift pass saw.
#[derive(Clone, Copy, Debug)]
pub struct Drift {
    /// Largest squared displacement since `x_ref`.
    pub d2: f64,
    /// Largest squared drift speed.
    pub vmax2: f64,
    /// Largest squared drift speed of the particles not marked fast (close_list.rs).
    pub vmax2_unmarked: f64,
    /// First slot whose velocity or position is not finite, if any.
    pub bad: Option<usize>,
}

/// Half kick + drift of the active particles (slots `0..active`; frozen ones stay at rest),
/// after the previous step's second half kick when it is `owed` (the two half kicks use the
/// same forces, so they run in one pass over the arrays, with exactly the arithmetic of two
/// separate passes). Clears force and torque once read (the next force pass adds into zeros:
/// one pass over those arrays less). Displacements are measured from `x_ref` (the positions
/// at the last neighbour-list build); `fast` marks the particles whose speed the close list's
/// budget ignores (one flag per active slot).
#[allow(clippy::too_many_arguments)]
pub fn kick_drift(
    p: &mut Particles,
    active: usize,
    x_ref: &[Vector],
    fast: &[bool],
    dt: f64,
    g: Vector,
    owed: bool,
    pool: Option<&rayon::ThreadPool>,
) -> Drift {
    assert_eq!(fast.len(), active, "one fast mark per active particle");
    if owed {
        kick_drift_with::<true>(p, active, x_ref, fast, dt, g, pool)
    } else {
        kick_drift_with::<false>(p, active, x_ref, fast, dt, g, pool)
    }
}

fn kick_drift_with<const OWED: bool>(
    p: &mut Particles,
    active: usize,
    x_ref: &[Vector],
    fast: &[bool],
    dt: f64,
    g: Vector,
    pool: Option<&rayon::ThreadPool>,
) -> Drift {
    let h = 0.5 * dt;
    let Particles {
        pos,
        vel,
        omega,
        force,
        torque,
        inv_mass,
        inv_inertia,
        ..
    } = p;
    let (inv_mass, inv_inertia) = (&inv_mass[..], &inv_inertia[..]);
    type C5<'a> = (
        usize,
        (
            (
                ((&'a mut [Vector], &'a mut [Vector]), &'a mut [Vector]),
                &'a mut [Acc],
            ),
            &'a mut [Acc],
        ),
    );
    let chunk = |(ch, ((((xc, vc), wc), fc), tc)): C5| {
        let (mut d2, mut vmax2, mut vmax2_unmarked) = (0.0f64, 0.0f64, 0.0f64);
        // NaN/inf anywhere in v, ω or x makes this sum non-finite (x enters times 0: 0 when
        // finite, NaN otherwise); branch-free, so the loop vectorises; the rare bad chunk is
        // searched afterwards
        let mut acc = 0.0f64;
        // the chunk's slices of the per-particle arrays (no bounds check per particle)
        let n = xc.len();
        let lo = ch * CHUNK;
        let (im, ii, xr, fk) = (
            &inv_mass[lo..lo + n],
            &inv_inertia[lo..lo + n],
            &x_ref[lo..lo + n],
            &fast[lo..lo + n],
        );
        let (vc, wc, fc, tc) = (&mut vc[..n], &mut wc[..n], &mut fc[..n], &mut tc[..n]);
        for k in 0..n {
            let a = fc[k].vec() * im[k] + g;
            let hb = h * ii[k];
            if OWED {
                vc[k] += h * a;
                wc[k] += hb * tc[k].vec();
            }
            vc[k] += h * a;
            wc[k] += hb * tc[k].vec();
            xc[k] += dt * vc[k];
            fc[k] = Acc::ZERO;
            tc[k] = Acc::ZERO;
            let v2 = vc[k].length_squared();
            let x = xc[k];
            acc += v2 + wc[k].length_squared() + 0.0 * (x.x + x.y + x.z);
            // (`if >`, not f64::max: the same result here, where a NaN is caught by `acc`,
            // without max's NaN handling in the loop)
            if v2 > vmax2 {
                vmax2 = v2;
            }
            let v2u = if fk[k] { 0.0 } else { v2 };
            if v2u > vmax2_unmarked {
                vmax2_unmarked = v2u;
            }
            let dx2 = (xc[k] - xr[k]).length_squared();
            if dx2 > d2 {
                d2 = dx2;
            }
        }
        let bad = if acc.is_finite() {
            None
        } else {
            // (none when only a square overflowed: the speed check reports that)
            (0..xc.len())
                .find(|&k| !(vc[k].is_finite() && wc[k].is_finite() && xc[k].is_finite()))
                .map(|k| ch * CHUNK + k)
        };
        Drift {
            d2,
            vmax2,
            vmax2_unmarked,
            bad,
        }
    };
    let join = |a: Drift, b: Drift| Drift {
        d2: a.d2.max(b.d2),
        vmax2: a.vmax2.max(b.vmax2),
        vmax2_unmarked: a.vmax2_unmarked.max(b.vmax2_unmarked),
        bad: match (a.bad, b.bad) {
            (Some(x), Some(y)) => Some(x.min(y)),
            (x, y) => x.or(y),
        },
    };
    let none = Drift {
        d2: 0.0,
        vmax2: 0.0,
        vmax2_unmarked: 0.0,
        bad: None,
    };
    let (pos, vel, omega) = (&mut pos[..active], &mut vel[..active], &mut omega[..active]);
    let (force, torque) = (&mut force[..active], &mut torque[..active]);
    match pool {
        Some(pool) => pool.install(|| {
            pos.par_chunks_mut(CHUNK)
                .zip(vel.par_chunks_mut(CHUNK))
                .zip(omega.par_chunks_mut(CHUNK))
                .zip(force.par_chunks_mut(CHUNK))
                .zip(torque.par_chunks_mut(CHUNK))
                .enumerate()
                .map(chunk)
                .reduce(|| none, join)
        }),
        None => pos
            .chunks_mut(CHUNK)
            .zip(vel.chunks_mut(CHUNK))
            .zip(omega.chunks_mut(CHUNK))
            .zip(force.chunks_mut(CHUNK))
            .zip(torque.chunks_mut(CHUNK))
            .enumerate()
            .map(chunk)
            .fold(none, join),
    }
}

/// Second half kick of the active particles (slots `0..active`), on its own: what
/// [`kick_drift`] does first when the kick is owed, for a state that must be read at the step
/// boundary (bitwise the same arithmetic).
pub fn kick(p: &mut Particles, active: usize, dt: f64, g: Vector) {
    for i in 0..active {
        (p.vel[i], p.omega[i]) = half_kicked(p, i, dt, g);
    }
}

/// Velocity and angular velocity of slot `s` after a half kick with its current force and
/// torque (the arithmetic of [`kick_drift`]'s kicks, which inline it on their chunk slices).
#[inline]
pub fn half_kicked(p: &Particles, s: usize, dt: f64, g: Vector) -> (Vector, Vector) {
    let h = 0.5 * dt;
    let a = p.force[s].vec() * p.inv_mass[s] + g;
    let hb = h * p.inv_inertia[s];
    (p.vel[s] + h * a, p.omega[s] + hb * p.torque[s].vec())
}
