//! The force loop: contacts (Verlet lists) and walls, gathered per particle.
//!
//! Each particle sums its own contacts in list order and writes only its own force/torque, so
//! no atomics are needed and the result is bitwise the same for any thread count. Every pair
//! is evaluated twice (once from each side); that costs flops but no synchronisation.

use super::contact::{normal_and_friction, PairParams};
use super::container::{wall_contact, Container};
use super::grid::{NeighbourList, SLOT_BITS, SLOT_MASK};
use super::particles::Particles;
use crate::math::Vector;
use rayon::prelude::*;

const CHUNK: usize = 1024;

/// Largest overlap seen in a force pass, relative to the smaller radius of the pair.
#[derive(Clone, Copy, Debug, Default)]
pub struct OverlapMax {
    pub ratio: f64,
    pub slot: usize,
}

/// Inputs of the force loop that are not particle arrays.
pub struct ForceCtx<'a> {
    pub container: &'a Container,
    pub shifts: [Vector; 9],
    pub pp: PairParams,
    pub pw: PairParams,
    /// Global viscous damping rate γ (1/s): force −γ·m·v (0 except while building beds).
    pub damping: f64,
}

/// Computes contact and wall forces into `p.force`/`p.torque` (overwritten).
pub fn compute(
    p: &mut Particles,
    nl: &NeighbourList,
    ctx: &ForceCtx,
    pool: Option<&rayon::ThreadPool>,
) -> OverlapMax {
    let Particles {
        pos,
        vel,
        omega,
        force,
        torque,
        radius,
        inv_mass,
        ..
    } = p;
    let (pos, vel, omega, radius, inv_mass) =
        (&pos[..], &vel[..], &omega[..], &radius[..], &inv_mass[..]);
    let chunk = |(ch, (fc, tc)): (usize, (&mut [Vector], &mut [Vector]))| {
        let mut worst = OverlapMax::default();
        for (k, (fo, to)) in fc.iter_mut().zip(tc.iter_mut()).enumerate() {
            let i = ch * CHUNK + k;
            let (f, t, ratio) = particle_force(i, pos, vel, omega, radius, nl, ctx);
            let mut f = f;
            if ctx.damping > 0.0 {
                f -= ctx.damping / inv_mass[i] * vel[i];
            }
            *fo = f;
            *to = t;
            if ratio > worst.ratio {
                worst = OverlapMax { ratio, slot: i };
            }
        }
        worst
    };
    // ties go to the lower slot, so the report is thread-count independent
    let pick = |a: OverlapMax, b: OverlapMax| {
        if b.ratio > a.ratio || (b.ratio == a.ratio && b.slot < a.slot) {
            b
        } else {
            a
        }
    };
    match pool {
        Some(pool) => pool.install(|| {
            force
                .par_chunks_mut(CHUNK)
                .zip(torque.par_chunks_mut(CHUNK))
                .enumerate()
                .map(chunk)
                .reduce(OverlapMax::default, pick)
        }),
        None => force
            .chunks_mut(CHUNK)
            .zip(torque.chunks_mut(CHUNK))
            .enumerate()
            .map(chunk)
            .fold(OverlapMax::default(), pick),
    }
}

/// Force, torque and worst overlap ratio of particle `i`.
#[inline(always)]
fn particle_force(
    i: usize,
    pos: &[Vector],
    vel: &[Vector],
    omega: &[Vector],
    radius: &[f64],
    nl: &NeighbourList,
    ctx: &ForceCtx,
) -> (Vector, Vector, f64) {
    let xi = pos[i];
    let vi = vel[i];
    let wi = omega[i];
    let ri = radius[i];
    let pp = &ctx.pp;
    let mut f = Vector::ZERO;
    let mut t = Vector::ZERO;
    let mut worst = 0.0f64;
    let (a, b) = (nl.start[i] as usize, nl.start[i + 1] as usize);
    for &e in &nl.entries[a..b] {
        let j = (e & SLOT_MASK) as usize;
        let s = (e >> SLOT_BITS) as usize;
        let d = xi - ctx.shifts[s] - pos[j];
        let dist2 = d.length_squared();
        let rj = radius[j];
        let rsum = ri + rj;
        if dist2 >= rsum * rsum {
            continue;
        }
        let dist = dist2.sqrt();
        let n = d * (1.0 / dist); // from j towards i
        let delta = rsum - dist;
        let ai = ri - 0.5 * delta;
        let aj = rj - 0.5 * delta;
        // contact-point velocity of i minus that of j: vi + ωi×(−ai n) − (vj + ωj×(aj n))
        let v_rel = vi - vel[j] - (ai * wi + aj * omega[j]).cross(n);
        let vn = v_rel.dot(n);
        let vt = v_rel - vn * n;
        let (fn_mag, c) = normal_and_friction(delta, -vn, vt.length(), pp);
        let ft = -c * vt;
        f += fn_mag * n + ft;
        t -= ai * n.cross(ft);
        worst = worst.max(delta / ri.min(rj));
    }
    ctx.container.for_each_wall_contact(xi, ri, |_, delta, n| {
        let (fw, tw) = wall_contact(delta, n, ri, vi, wi, &ctx.pw);
        f += fw;
        t += tw;
        worst = worst.max(delta / ri);
    });
    (f, t, worst)
}

/// Total force each wall exerts on the particles (floor, x−, x+, y−, y+), summed serially in
/// slot order from the current state.
pub fn wall_reactions(p: &Particles, ctx: &ForceCtx) -> [Vector; 5] {
    let mut out = [Vector::ZERO; 5];
    for i in 0..p.len() {
        ctx.container
            .for_each_wall_contact(p.pos[i], p.radius[i], |w, delta, n| {
                let (fw, _) = wall_contact(delta, n, p.radius[i], p.vel[i], p.omega[i], &ctx.pw);
                out[w as usize] += fw;
            });
    }
    out
}
