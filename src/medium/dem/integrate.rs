//! Velocity Verlet (kick–drift–kick) for translation and rotation of spheres.
//!
//! A step is `kick_drift` (half kick with the forces of the previous step, full drift),
//! force computation (contacts, then any external forces), `kick` (second half kick). The
//! velocity-dependent damping and friction see the half-step velocity, as in LAMMPS'
//! `fix nve/sphere`. Gravity enters as an acceleration here, so the force arrays hold contact
//! and external forces only (which is what wall reactions and the coupling read).

use super::particles::Particles;
use crate::math::Vector;
use rayon::prelude::*;

const CHUNK: usize = 4096;

/// Half kick + drift of the active particles (slots `0..active`; frozen ones stay at rest).
/// Returns the largest squared displacement since `x_ref` (the positions at the last
/// neighbour-list build).
pub fn kick_drift(
    p: &mut Particles,
    active: usize,
    x_ref: &[Vector],
    dt: f64,
    g: Vector,
    pool: Option<&rayon::ThreadPool>,
) -> f64 {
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
    let (force, torque, inv_mass, inv_inertia) =
        (&force[..], &torque[..], &inv_mass[..], &inv_inertia[..]);
    type C3<'a> = (
        usize,
        ((&'a mut [Vector], &'a mut [Vector]), &'a mut [Vector]),
    );
    let chunk = |(ch, ((xc, vc), wc)): C3| {
        let mut worst = 0.0f64;
        for k in 0..xc.len() {
            let i = ch * CHUNK + k;
            vc[k] += h * (force[i] * inv_mass[i] + g);
            wc[k] += h * inv_inertia[i] * torque[i];
            xc[k] += dt * vc[k];
            worst = worst.max((xc[k] - x_ref[i]).length_squared());
        }
        worst
    };
    let (pos, vel, omega) = (&mut pos[..active], &mut vel[..active], &mut omega[..active]);
    match pool {
        Some(pool) => pool.install(|| {
            pos.par_chunks_mut(CHUNK)
                .zip(vel.par_chunks_mut(CHUNK))
                .zip(omega.par_chunks_mut(CHUNK))
                .enumerate()
                .map(chunk)
                .reduce(|| 0.0, f64::max)
        }),
        None => pos
            .chunks_mut(CHUNK)
            .zip(vel.chunks_mut(CHUNK))
            .zip(omega.chunks_mut(CHUNK))
            .enumerate()
            .map(chunk)
            .fold(0.0, f64::max),
    }
}

/// Second half kick of the active particles (slots `0..active`). Returns the largest squared
/// speed and the first slot whose state is not finite (NaN/inf), if any.
pub fn kick(
    p: &mut Particles,
    active: usize,
    dt: f64,
    g: Vector,
    pool: Option<&rayon::ThreadPool>,
) -> (f64, Option<usize>) {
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
    let (pos, force, torque, inv_mass, inv_inertia) = (
        &pos[..],
        &force[..],
        &torque[..],
        &inv_mass[..],
        &inv_inertia[..],
    );
    let chunk = |(ch, (vc, wc)): (usize, (&mut [Vector], &mut [Vector]))| {
        let mut vmax2 = 0.0f64;
        let mut bad = None;
        for k in 0..vc.len() {
            let i = ch * CHUNK + k;
            vc[k] += h * (force[i] * inv_mass[i] + g);
            wc[k] += h * inv_inertia[i] * torque[i];
            let v2 = vc[k].length_squared();
            let ok = v2.is_finite() && wc[k].is_finite() && pos[i].is_finite();
            if !ok && bad.is_none() {
                bad = Some(i);
            }
            vmax2 = vmax2.max(v2);
        }
        (vmax2, bad)
    };
    let join = |a: (f64, Option<usize>), b: (f64, Option<usize>)| {
        let bad = match (a.1, b.1) {
            (Some(x), Some(y)) => Some(x.min(y)),
            (x, y) => x.or(y),
        };
        (a.0.max(b.0), bad)
    };
    let (vel, omega) = (&mut vel[..active], &mut omega[..active]);
    match pool {
        Some(pool) => pool.install(|| {
            vel.par_chunks_mut(CHUNK)
                .zip(omega.par_chunks_mut(CHUNK))
                .enumerate()
                .map(chunk)
                .reduce(|| (0.0, None), join)
        }),
        None => vel
            .chunks_mut(CHUNK)
            .zip(omega.chunks_mut(CHUNK))
            .enumerate()
            .map(chunk)
            .fold((0.0, None), join),
    }
}
