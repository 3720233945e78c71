//! The force loop: contacts (Verlet lists) and walls, gathered per particle.
//!
//! Each particle sums its own contacts in list order and writes only its own force/torque, so
//! no atomics are needed and the result is bitwise the same for any thread count. Every pair
//! is evaluated twice (once from each side); that costs flops but no synchronisation.

use super::contact::PairParams;
use super::container::{wall_contact, Container};
use super::grid::{NeighbourList, SLOT_BITS, SLOT_MASK};
use super::particles::Particles;
use crate::math::Vector;
use rayon::prelude::*;

const CHUNK: usize = 1024;

/// Shift code of the padding lanes: 1 km away, so the pair never touches.
pub const FAR_SHIFT: u32 = 9;

/// The shift table of a container with the padding shift appended.
pub fn shift_table(c: &Container) -> [Vector; 10] {
    let s = c.shifts();
    let mut out = [Vector::new(1e3, 0.0, 0.0); 10];
    out[..9].copy_from_slice(&s);
    out
}

/// Largest overlap seen in a force pass, relative to the smallest radius of the medium (one
/// division per particle instead of one per contact; for the ±5 % polydispersity of sand beds
/// the difference to the pair's own smaller radius is immaterial for a watchdog).
#[derive(Clone, Copy, Debug, Default)]
pub struct OverlapMax {
    pub ratio: f64,
    pub slot: usize,
}

/// Inputs of the force loop that are not particle arrays.
pub struct ForceCtx<'a> {
    pub container: &'a Container,
    /// The nine periodic image shifts plus a far-away one ([`FAR_SHIFT`]) for padding.
    pub shifts: [Vector; 10],
    pub pp: PairParams,
    pub pw: PairParams,
    /// Global viscous damping rate γ (1/s): force −γ·m·v (0 except while building beds).
    pub damping: f64,
    /// 1 / smallest particle radius.
    pub inv_r_min: f64,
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
    let kern = kernel();
    let chunk = |(ch, (fc, tc)): (usize, (&mut [Vector], &mut [Vector]))| {
        let mut worst = OverlapMax::default();
        for (k, (fo, to)) in fc.iter_mut().zip(tc.iter_mut()).enumerate() {
            let i = ch * CHUNK + k;
            let (f, t, ratio) = kern(i, pos, vel, omega, radius, nl, ctx);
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

/// Lanes of the pair loop: four neighbours at a time, so that with AVX2 one vector
/// instruction does the work of four (the per-pair math is ~100 flops with two sqrt and two
/// divisions, and the scalar loop was instruction-throughput bound at ≈ 5e6 particle-steps/s).
const W: usize = 4;

/// Signature of the per-particle kernel (generic or AVX2 build of the same source).
pub type Kernel = fn(
    usize,
    &[Vector],
    &[Vector],
    &[Vector],
    &[f64],
    &NeighbourList,
    &ForceCtx,
) -> (Vector, Vector, f64);

/// The kernel for this CPU. Both builds execute the same IEEE operations in the same order
/// (no fused multiply-add: Rust never contracts), so results are bitwise identical.
pub fn kernel() -> Kernel {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            return |i, p, v, w, r, nl, c| {
                // SAFETY: AVX2 support was checked at run time just above.
                unsafe { particle_force_avx2(i, p, v, w, r, nl, c) }
            };
        }
    }
    particle_force
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn particle_force_avx2(
    i: usize,
    pos: &[Vector],
    vel: &[Vector],
    omega: &[Vector],
    radius: &[f64],
    nl: &NeighbourList,
    ctx: &ForceCtx,
) -> (Vector, Vector, f64) {
    particle_force_body(i, pos, vel, omega, radius, nl, ctx)
}

fn particle_force(
    i: usize,
    pos: &[Vector],
    vel: &[Vector],
    omega: &[Vector],
    radius: &[f64],
    nl: &NeighbourList,
    ctx: &ForceCtx,
) -> (Vector, Vector, f64) {
    particle_force_body(i, pos, vel, omega, radius, nl, ctx)
}

/// Force, torque and worst overlap ratio of particle `i`.
///
/// Neighbours are gathered four at a time into lane arrays and evaluated branch-free: a listed
/// neighbour that does not touch (δ < 0; ~30 % of list entries) gives Fn = 0 and hence exactly
/// zero force and torque, and padding lanes sit 1 m away with zero radius. Lane sums are added
/// in lane order at the end: a fixed order, independent of the thread count.
#[inline(always)]
fn particle_force_body(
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
    let (k, gn, mu, v_reg) = (pp.k, pp.gn, pp.mu, pp.v_reg);
    let xg = if pp.x_gt > 0.0 {
        pp.x_gt * pp.gn
    } else {
        f64::INFINITY
    };
    let mut acc = [[0.0f64; W]; 6];
    let mut worst = [f64::NEG_INFINITY; W];
    let (a, b) = (nl.start[i] as usize, nl.start[i + 1] as usize);
    // padding lanes: the particle itself, seen through the far-away shift (zero force)
    let pad = i as u32 | (FAR_SHIFT << SLOT_BITS);
    for chunk in nl.entries[a..b].chunks(W) {
        // (element-wise, not copy_from_slice: that became a memcpy call that spilled every
        // accumulator register around it, 18 % of the kernel's time)
        let e4: [u32; W] = std::array::from_fn(|l| chunk.get(l).copied().unwrap_or(pad));
        let j: [usize; W] = std::array::from_fn(|l| (e4[l] & SLOT_MASK) as usize);
        let sh: [Vector; W] = std::array::from_fn(|l| ctx.shifts[(e4[l] >> SLOT_BITS) as usize]);
        let pj: [Vector; W] = std::array::from_fn(|l| pos[j[l]]);
        let vv: [Vector; W] = std::array::from_fn(|l| vel[j[l]]);
        let ww: [Vector; W] = std::array::from_fn(|l| omega[j[l]]);
        let rj: [f64; W] = std::array::from_fn(|l| radius[j[l]]);
        let d: [[f64; W]; 3] =
            std::array::from_fn(|c| std::array::from_fn(|l| xi[c] - sh[l][c] - pj[l][c]));
        let vj: [[f64; W]; 3] = std::array::from_fn(|c| std::array::from_fn(|l| vv[l][c]));
        let wj: [[f64; W]; 3] = std::array::from_fn(|c| std::array::from_fn(|l| ww[l][c]));
        for l in 0..W {
            let (dx, dy, dz) = (d[0][l], d[1][l], d[2][l]);
            let dist = (dx * dx + dy * dy + dz * dz).sqrt();
            let inv = 1.0 / dist;
            let (nx, ny, nz) = (dx * inv, dy * inv, dz * inv); // from j towards i
            let delta = ri + rj[l] - dist;
            let dp = delta.max(0.0);
            let ai = ri - 0.5 * dp;
            let aj = rj[l] - 0.5 * dp;
            // contact-point velocity of i minus that of j: vi − vj − (ai ωi + aj ωj) × n
            let sx = ai * wi.x + aj * wj[0][l];
            let sy = ai * wi.y + aj * wj[1][l];
            let sz = ai * wi.z + aj * wj[2][l];
            let vx = vi.x - vj[0][l] - (sy * nz - sz * ny);
            let vy = vi.y - vj[1][l] - (sz * nx - sx * nz);
            let vz = vi.z - vj[2][l] - (sx * ny - sy * nx);
            let vn = vx * nx + vy * ny + vz * nz;
            let (tx, ty, tz) = (vx - vn * nx, vy - vn * ny, vz - vn * nz);
            let vt2 = tx * tx + ty * ty + tz * tz;
            let sq = dp.sqrt();
            let fnm = (sq * (k * dp - gn * vn)).max(0.0);
            let c = (mu * fnm / vt2.sqrt().max(v_reg)).min(xg * sq);
            let (fx, fy, fz) = (-c * tx, -c * ty, -c * tz);
            acc[0][l] += fnm * nx + fx;
            acc[1][l] += fnm * ny + fy;
            acc[2][l] += fnm * nz + fz;
            // torque −ai n × Ft
            acc[3][l] -= ai * (ny * fz - nz * fy);
            acc[4][l] -= ai * (nz * fx - nx * fz);
            acc[5][l] -= ai * (nx * fy - ny * fx);
            worst[l] = worst[l].max(delta);
        }
    }
    let sum = |a: &[f64; W]| (a[0] + a[1]) + (a[2] + a[3]);
    let mut f = Vector::new(sum(&acc[0]), sum(&acc[1]), sum(&acc[2]));
    let mut t = Vector::new(sum(&acc[3]), sum(&acc[4]), sum(&acc[5]));
    let mut worst = worst.iter().cloned().fold(0.0f64, f64::max);
    ctx.container.for_each_wall_contact(xi, ri, |_, delta, n| {
        let (fw, tw) = wall_contact(delta, n, ri, vi, wi, &ctx.pw);
        f += fw;
        t += tw;
        worst = worst.max(delta);
    });
    (f, t, worst * ctx.inv_r_min)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::medium::dem::bench::reference_bed;

    /// The AVX2 build of the kernel must agree bitwise with the portable one, so results do
    /// not depend on the CPU either.
    #[test]
    fn dispatched_kernel_matches_portable_kernel_bitwise() {
        let bed = reference_bed().unwrap();
        let mut states = bed.states.clone();
        for (k, s) in states.iter_mut().enumerate() {
            s.vel = Vector::new(1e-3 * (k % 7) as f64, -2e-3 * (k % 3) as f64, 1e-3);
            s.omega = Vector::new(0.1, -0.2 * (k % 5) as f64, 0.05);
        }
        let w = crate::medium::dem::DemWorld::new(bed.spec().dem_config(1), &states).unwrap();
        let p = w.particles();
        let cfg = w.config();
        let ctx = ForceCtx {
            container: &cfg.container,
            shifts: shift_table(&cfg.container),
            pp: cfg.contact.particle_particle(),
            pw: cfg.contact.particle_wall(),
            damping: 0.0,
            inv_r_min: 1.0 / 0.003,
        };
        let nl = w.neighbour_list();
        let fast = kernel();
        for i in 0..p.len() {
            let a = fast(i, &p.pos, &p.vel, &p.omega, &p.radius, nl, &ctx);
            let b = particle_force(i, &p.pos, &p.vel, &p.omega, &p.radius, nl, &ctx);
            assert!(a.0.to_array().map(f64::to_bits) == b.0.to_array().map(f64::to_bits));
            assert!(a.1.to_array().map(f64::to_bits) == b.1.to_array().map(f64::to_bits));
        }
    }
}
