//! The force loop: contacts (half Verlet lists, Newton's third law) and walls.
//!
//! Pass 1 evaluates every pair once, four pairs per vector lane group over the concatenated
//! half lists, into a per-pair buffer ([`PairOut`]: force on the first partner, `c = n × Ft`
//! and half the overlap, from which both torques follow). Pass 2 gathers per particle in a
//! fixed order (own pairs with +, then the reverse list with −) and adds walls and damping.
//! Each pass writes only its own slots, so no atomics are needed and the result is bitwise the
//! same for any thread count.

use super::contact::PairParams;
use super::container::{wall_contact, Container};
use super::grid::{NeighbourList, SLOT_BITS, SLOT_MASK};
use super::particles::Particles;
use crate::math::Vector;
use rayon::prelude::*;

/// Particles per task of the gather pass.
const CHUNK: usize = 1024;
/// Pairs per task of the pair pass (a multiple of the lane count).
const PAIR_CHUNK: usize = 4096;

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

/// Result of one pair: `[Fx, Fy, Fz, cx, cy, cz, h]` with F the force on the first partner
/// `i` (the second gets −F), `c = n × F` (n from j towards i) and `h = δ⁺/2`; the torques are
/// `−(r_i − h)·c` on i and `−(r_j − h)·c` on j (lever arms to the middle of the overlap lens).
pub type PairOut = [f64; 7];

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

/// Particle arrays the pair kernel reads.
#[derive(Clone, Copy)]
pub struct PairInput<'a> {
    pub pos: &'a [Vector],
    pub vel: &'a [Vector],
    pub omega: &'a [Vector],
    pub radius: &'a [f64],
}

// ties go to the lower slot, so the report is thread-count independent
fn pick(a: OverlapMax, b: OverlapMax) -> OverlapMax {
    if b.ratio > a.ratio || (b.ratio == a.ratio && b.slot < a.slot) {
        b
    } else {
        a
    }
}

/// Computes contact and wall forces into `p.force`/`p.torque` (overwritten). `buf` is scratch
/// (resized to the pair count).
pub fn compute(
    p: &mut Particles,
    nl: &NeighbourList,
    ctx: &ForceCtx,
    buf: &mut Vec<PairOut>,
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
    let inp = PairInput {
        pos,
        vel,
        omega,
        radius,
    };
    let (vel, radius, inv_mass) = (&vel[..], &radius[..], &inv_mass[..]);
    buf.resize(nl.pairs(), [0.0; 7]);
    let kern = kernel();
    // pass 1: pairs. Worst overlap per chunk, reported at the lower slot i of the pair.
    let pairs = |(ch, out): (usize, &mut [PairOut])| {
        let (d, i) = kern(ch * PAIR_CHUNK, out, inp, nl, ctx);
        OverlapMax {
            ratio: d.max(0.0) * ctx.inv_r_min,
            slot: i,
        }
    };
    let w1 = match pool {
        Some(pool) => pool.install(|| {
            buf.par_chunks_mut(PAIR_CHUNK)
                .enumerate()
                .map(pairs)
                .reduce(OverlapMax::default, pick)
        }),
        None => buf
            .chunks_mut(PAIR_CHUNK)
            .enumerate()
            .map(pairs)
            .fold(OverlapMax::default(), pick),
    };
    let buf = &buf[..];
    // pass 2: gather per particle in a fixed order, walls, damping.
    let gather = |(ch, (fc, tc)): (usize, (&mut [Vector], &mut [Vector]))| {
        let mut worst = OverlapMax::default();
        for (k, (fo, to)) in fc.iter_mut().zip(tc.iter_mut()).enumerate() {
            let i = ch * CHUNK + k;
            let ri = radius[i];
            let (mut f, mut t) = (Vector::ZERO, Vector::ZERO);
            for q in &buf[nl.start[i] as usize..nl.start[i + 1] as usize] {
                let a = ri - q[6];
                f += Vector::new(q[0], q[1], q[2]);
                t -= Vector::new(a * q[3], a * q[4], a * q[5]);
            }
            for &kk in &nl.rpairs[nl.rstart[i] as usize..nl.rstart[i + 1] as usize] {
                let q = &buf[kk as usize];
                let a = ri - q[6];
                f -= Vector::new(q[0], q[1], q[2]);
                t -= Vector::new(a * q[3], a * q[4], a * q[5]);
            }
            let (xi, vi, wi) = (inp.pos[i], vel[i], inp.omega[i]);
            let mut wd = 0.0f64;
            ctx.container.for_each_wall_contact(xi, ri, |_, delta, n| {
                let (fw, tw) = wall_contact(delta, n, ri, vi, wi, &ctx.pw);
                f += fw;
                t += tw;
                wd = wd.max(delta);
            });
            if ctx.damping > 0.0 {
                f -= ctx.damping / inv_mass[i] * vi;
            }
            *fo = f;
            *to = t;
            let ratio = wd * ctx.inv_r_min;
            if ratio > worst.ratio {
                worst = OverlapMax { ratio, slot: i };
            }
        }
        worst
    };
    let w2 = match pool {
        Some(pool) => pool.install(|| {
            force
                .par_chunks_mut(CHUNK)
                .zip(torque.par_chunks_mut(CHUNK))
                .enumerate()
                .map(gather)
                .reduce(OverlapMax::default, pick)
        }),
        None => force
            .chunks_mut(CHUNK)
            .zip(torque.chunks_mut(CHUNK))
            .enumerate()
            .map(gather)
            .fold(OverlapMax::default(), pick),
    };
    pick(w1, w2)
}

/// Lanes of the pair loop: four pairs at a time, so that with AVX2 one vector instruction
/// does the work of four (the per-pair math is ~100 flops with two sqrt and two divisions).
const W: usize = 4;

/// Signature of the pair kernel (generic or AVX2 build of the same source): evaluates pairs
/// `k0..k0 + out.len()` into `out`; returns the largest overlap and the slot i of its pair
/// (first in pair order on ties).
pub type Kernel = fn(usize, &mut [PairOut], PairInput, &NeighbourList, &ForceCtx) -> (f64, usize);

/// The kernel for this CPU. Both builds execute the same IEEE operations in the same order
/// (no fused multiply-add: Rust never contracts), so results are bitwise identical.
pub fn kernel() -> Kernel {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            return |k0, out, inp, nl, c| {
                // SAFETY: AVX2 support was checked at run time just above.
                unsafe { pair_forces_avx2(k0, out, inp, nl, c) }
            };
        }
    }
    pair_forces
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn pair_forces_avx2(
    k0: usize,
    out: &mut [PairOut],
    inp: PairInput,
    nl: &NeighbourList,
    ctx: &ForceCtx,
) -> (f64, usize) {
    pair_forces_body(k0, out, inp, nl, ctx)
}

fn pair_forces(
    k0: usize,
    out: &mut [PairOut],
    inp: PairInput,
    nl: &NeighbourList,
    ctx: &ForceCtx,
) -> (f64, usize) {
    pair_forces_body(k0, out, inp, nl, ctx)
}

/// Pairs `k0..k0 + out.len()`, gathered four at a time into lane arrays and evaluated
/// branch-free: a listed pair that does not touch (δ < 0) gives Fn = 0 and hence exactly zero
/// force and `c`; padding lanes (past the end) pair slot 0 with itself through the far-away
/// shift and are not stored.
#[inline(always)]
fn pair_forces_body(
    k0: usize,
    out: &mut [PairOut],
    inp: PairInput,
    nl: &NeighbourList,
    ctx: &ForceCtx,
) -> (f64, usize) {
    let PairInput {
        pos,
        vel,
        omega,
        radius,
    } = inp;
    let pp = &ctx.pp;
    let (k, gn, mu, v_reg) = (pp.k, pp.gn, pp.mu, pp.v_reg);
    let xg = if pp.x_gt > 0.0 {
        pp.x_gt * pp.gn
    } else {
        f64::INFINITY
    };
    let mut worst = (f64::NEG_INFINITY, 0usize);
    let entries = &nl.entries[k0..k0 + out.len()];
    let firsts = &nl.pair_i[k0..k0 + out.len()];
    let pad = FAR_SHIFT << SLOT_BITS;
    for ((ec, ic), oc) in entries
        .chunks(W)
        .zip(firsts.chunks(W))
        .zip(out.chunks_mut(W))
    {
        // (element-wise, not copy_from_slice: that became a memcpy call that spilled every
        // accumulator register around it)
        let e4: [u32; W] = std::array::from_fn(|l| ec.get(l).copied().unwrap_or(pad));
        let i: [usize; W] = std::array::from_fn(|l| ic.get(l).copied().unwrap_or(0) as usize);
        let j: [usize; W] = std::array::from_fn(|l| (e4[l] & SLOT_MASK) as usize);
        let sh: [Vector; W] = std::array::from_fn(|l| ctx.shifts[(e4[l] >> SLOT_BITS) as usize]);
        let pi: [Vector; W] = std::array::from_fn(|l| pos[i[l]]);
        let pj: [Vector; W] = std::array::from_fn(|l| pos[j[l]]);
        let vvi: [Vector; W] = std::array::from_fn(|l| vel[i[l]]);
        let vvj: [Vector; W] = std::array::from_fn(|l| vel[j[l]]);
        let wwi: [Vector; W] = std::array::from_fn(|l| omega[i[l]]);
        let wwj: [Vector; W] = std::array::from_fn(|l| omega[j[l]]);
        let ri: [f64; W] = std::array::from_fn(|l| radius[i[l]]);
        let rj: [f64; W] = std::array::from_fn(|l| radius[j[l]]);
        let d: [[f64; W]; 3] =
            std::array::from_fn(|c| std::array::from_fn(|l| pi[l][c] - sh[l][c] - pj[l][c]));
        let vi: [[f64; W]; 3] = std::array::from_fn(|c| std::array::from_fn(|l| vvi[l][c]));
        let vj: [[f64; W]; 3] = std::array::from_fn(|c| std::array::from_fn(|l| vvj[l][c]));
        let wi: [[f64; W]; 3] = std::array::from_fn(|c| std::array::from_fn(|l| wwi[l][c]));
        let wj: [[f64; W]; 3] = std::array::from_fn(|c| std::array::from_fn(|l| wwj[l][c]));
        let mut res = [[0.0f64; 7]; W];
        let mut delta = [0.0f64; W];
        for l in 0..W {
            let (dx, dy, dz) = (d[0][l], d[1][l], d[2][l]);
            let dist = (dx * dx + dy * dy + dz * dz).sqrt();
            let inv = 1.0 / dist;
            let (nx, ny, nz) = (dx * inv, dy * inv, dz * inv); // from j towards i
            delta[l] = ri[l] + rj[l] - dist;
            let dp = delta[l].max(0.0);
            let h = 0.5 * dp;
            let ai = ri[l] - h;
            let aj = rj[l] - h;
            // contact-point velocity of i minus that of j: vi − vj − (ai ωi + aj ωj) × n
            let sx = ai * wi[0][l] + aj * wj[0][l];
            let sy = ai * wi[1][l] + aj * wj[1][l];
            let sz = ai * wi[2][l] + aj * wj[2][l];
            let vx = vi[0][l] - vj[0][l] - (sy * nz - sz * ny);
            let vy = vi[1][l] - vj[1][l] - (sz * nx - sx * nz);
            let vz = vi[2][l] - vj[2][l] - (sx * ny - sy * nx);
            let vn = vx * nx + vy * ny + vz * nz;
            let (tx, ty, tz) = (vx - vn * nx, vy - vn * ny, vz - vn * nz);
            let vt2 = tx * tx + ty * ty + tz * tz;
            let sq = dp.sqrt();
            let fnm = (sq * (k * dp - gn * vn)).max(0.0);
            let c = (mu * fnm / vt2.sqrt().max(v_reg)).min(xg * sq);
            let (fx, fy, fz) = (-c * tx, -c * ty, -c * tz);
            res[l] = [
                fnm * nx + fx,
                fnm * ny + fy,
                fnm * nz + fz,
                ny * fz - nz * fy,
                nz * fx - nx * fz,
                nx * fy - ny * fx,
                h,
            ];
        }
        for (l, o) in oc.iter_mut().enumerate() {
            *o = res[l];
            if delta[l] > worst.0 {
                worst = (delta[l], i[l]);
            }
        }
    }
    worst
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
        let inp = PairInput {
            pos: &p.pos,
            vel: &p.vel,
            omega: &p.omega,
            radius: &p.radius,
        };
        let fast = kernel();
        let mut a = vec![[0.0; 7]; nl.pairs()];
        let mut b = a.clone();
        let wa = fast(0, &mut a, inp, nl, &ctx);
        let wb = pair_forces(0, &mut b, inp, nl, &ctx);
        assert_eq!(wa.0.to_bits(), wb.0.to_bits());
        assert_eq!(wa.1, wb.1);
        for (x, y) in a.iter().zip(&b) {
            assert!(x.map(f64::to_bits) == y.map(f64::to_bits));
        }
        assert!(a.iter().filter(|q| q[0] != 0.0).count() > nl.pairs() / 2);
    }
}
