//! The AVX2 build of the strip kernel, written with intrinsics.
//!
//! The generic kernel (`forces::strip_body`) gathers each lane's particle data into lane arrays
//! and lets LLVM vectorise the law; it did, but spent most of its instructions spilling those
//! arrays to the stack and reloading them (≈ 370 of ≈ 1350 instructions of the loop touched the
//! stack; the law itself was ≈ 115). Here the gathers are explicit 4×3 transposes straight into
//! registers, the law runs on `__m256d`, and the results are transposed back and added to memory
//! lane by lane in the generic kernel's order.
//!
//! **Bitwise the same as the generic kernel**: every lane executes the same IEEE operations in
//! the same order as `forces::pair_law` (no fused multiply-add; `max_pd(a, b)` is exactly
//! `if a > b { a } else { b }` and `min_pd` likewise), the reaction and torque arithmetic is
//! the same, and memory is updated in the same lane order. The unit test in forces.rs checks it.

#![cfg(target_arch = "x86_64")]

use super::forces::{wall_and_damping, ForceCtx, Out, PairInput, FAR_SHIFT};
use super::grid::{NeighbourList, ONE_SIDED, SLOT_BITS, SLOT_MASK};
use super::particles::Acc;
use crate::math::Vector;
use std::arch::x86_64::*;

// The gathers read a `Vector` as three consecutive f64; the scatters an `Acc` as four,
// 32-byte aligned.
const _: () = assert!(std::mem::size_of::<Vector>() == 24);
const _: () = assert!(std::mem::size_of::<Acc>() == 32 && std::mem::align_of::<Acc>() == 32);

/// Loads `v[idx[l]]` for the four lanes as (x, y, z) registers.
#[inline(always)]
pub(super) unsafe fn gather3(v: *const f64, idx: [usize; 4]) -> (__m256d, __m256d, __m256d) {
    let p = |l: usize| v.add(3 * idx[l]);
    let a0 = _mm_loadu_pd(p(0));
    let a1 = _mm_loadu_pd(p(1));
    let a2 = _mm_loadu_pd(p(2));
    let a3 = _mm_loadu_pd(p(3));
    let t0 = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(a0), a2); // x0 y0 x2 y2
    let t1 = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(a1), a3); // x1 y1 x3 y3
    let x = _mm256_unpacklo_pd(t0, t1);
    let y = _mm256_unpackhi_pd(t0, t1);
    let z01 = _mm_loadh_pd(_mm_load_sd(p(0).add(2)), p(1).add(2));
    let z23 = _mm_loadh_pd(_mm_load_sd(p(2).add(2)), p(3).add(2));
    let z = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(z01), z23);
    (x, y, z)
}

/// Loads `v[idx[l]]` of a scalar array for the four lanes.
#[inline(always)]
unsafe fn gather1(v: *const f64, idx: [usize; 4]) -> __m256d {
    let lo = _mm_loadh_pd(_mm_load_sd(v.add(idx[0])), v.add(idx[1]));
    let hi = _mm_loadh_pd(_mm_load_sd(v.add(idx[2])), v.add(idx[3]));
    _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(lo), hi)
}

/// Lane-major view of (x, y, z) registers: lane l's (x, y, z, 0), the layout of
/// [`Acc`](super::particles::Acc).
#[inline(always)]
pub(super) unsafe fn lanes(x: __m256d, y: __m256d, z: __m256d) -> [__m256d; 4] {
    let zero = _mm256_setzero_pd();
    let xy02 = _mm256_unpacklo_pd(x, y); // x0 y0 x2 y2
    let xy13 = _mm256_unpackhi_pd(x, y); // x1 y1 x3 y3
    let z02 = _mm256_unpacklo_pd(z, zero); // z0 0 z2 0
    let z13 = _mm256_unpackhi_pd(z, zero); // z1 0 z3 0
    [
        _mm256_permute2f128_pd::<0x20>(xy02, z02),
        _mm256_permute2f128_pd::<0x20>(xy13, z13),
        _mm256_permute2f128_pd::<0x31>(xy02, z02),
        _mm256_permute2f128_pd::<0x31>(xy13, z13),
    ]
}

/// `v[s] += a` (or `−=` with `sub`) on a 32-byte aligned (x, y, z, 0) slot, component by
/// component like `Vector += Vector` (the padding stays 0 ± 0 = 0).
#[inline(always)]
unsafe fn add_lane(v: *mut f64, s: usize, a: __m256d, sub: bool) {
    let p = v.add(4 * s);
    let m = _mm256_load_pd(p);
    let r = if sub {
        _mm256_sub_pd(m, a)
    } else {
        _mm256_add_pd(m, a)
    };
    _mm256_store_pd(p, r);
}

/// The strip kernel (see `forces::Kernel`), AVX2 build.
///
/// # Safety
/// The CPU must support AVX2; the caller keeps the slot-range promise of `forces::Kernel`.
#[target_feature(enable = "avx2")]
pub unsafe fn strip_avx2(
    lo: usize,
    hi: usize,
    inp: PairInput,
    nl: &NeighbourList,
    ctx: &ForceCtx,
    out: Out,
) -> (f64, usize) {
    let (k0, k1) = (nl.start[lo] as usize, nl.start[hi] as usize);
    let worst = pairs_avx2(&nl.entries[k0..k1], &nl.pair_i[k0..k1], inp, ctx, out);
    wall_and_damping(lo, hi, inp, ctx, out, worst)
}

/// The far pairs (see `forces::FarKernel`), AVX2 build: in list order like the strips' pairs,
/// so lane by lane in the order of the portable `far_pairs` (no far entry is one-sided).
///
/// # Safety
/// The CPU must support AVX2, and no other thread may touch the force/torque arrays meanwhile.
#[target_feature(enable = "avx2")]
pub unsafe fn far_pairs_avx2(
    inp: PairInput,
    nl: &NeighbourList,
    ctx: &ForceCtx,
    out: Out,
) -> (f64, usize) {
    pairs_avx2(&nl.far_e, &nl.far_i, inp, ctx, out)
}

/// The pairs `entries[k]` of first partners `pair_i[k]`, four at a time; returns the largest
/// overlap and its first partner (the first in list order on ties).
///
/// # Safety
/// As for the callers: AVX2, and the slots written are not touched by another thread.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn pairs_avx2(
    entries: &[u32],
    pair_i: &[u32],
    inp: PairInput,
    ctx: &ForceCtx,
    out: Out,
) -> (f64, usize) {
    let (pos, vel, omega, radius) = inp.raw();
    let (force, torque) = out.raw();
    // the shift table as three coordinate arrays, gathered like particle data
    let sx: [f64; 10] = std::array::from_fn(|s| ctx.shifts[s].x);
    let sy: [f64; 10] = std::array::from_fn(|s| ctx.shifts[s].y);
    let sz: [f64; 10] = std::array::from_fn(|s| ctx.shifts[s].z);
    let pp = &ctx.pp;
    let k = _mm256_set1_pd(pp.k);
    let gn = _mm256_set1_pd(pp.gn);
    let mu = _mm256_set1_pd(pp.mu);
    let v_reg = _mm256_set1_pd(pp.v_reg);
    let xg = _mm256_set1_pd(super::forces::ramp_slope(pp));
    let zero = _mm256_setzero_pd();
    let half = _mm256_set1_pd(0.5);
    let one = _mm256_set1_pd(1.0);
    let sign = _mm256_set1_pd(-0.0);
    let mut worst = (f64::NEG_INFINITY, 0usize);
    let pad = FAR_SHIFT << SLOT_BITS;
    assert_eq!(entries.len(), pair_i.len());
    let mut g = 0;
    while g < entries.len() {
        let n = (entries.len() - g).min(4);
        // (the full groups, all but a strip's last, without a test per lane)
        let (e, i): ([u32; 4], [u32; 4]) = if n == 4 {
            (
                entries[g..g + 4].try_into().unwrap(),
                pair_i[g..g + 4].try_into().unwrap(),
            )
        } else {
            (
                std::array::from_fn(|l| if l < n { entries[g + l] } else { pad }),
                std::array::from_fn(|l| if l < n { pair_i[g + l] } else { 0 }),
            )
        };
        let i: [usize; 4] = i.map(|x| x as usize);
        let j: [usize; 4] = std::array::from_fn(|l| (e[l] & SLOT_MASK) as usize);
        let s: [usize; 4] = std::array::from_fn(|l| (e[l] >> SLOT_BITS) as usize);

        let (pix, piy, piz) = gather3(pos, i);
        let (pjx, pjy, pjz) = gather3(pos, j);
        let (shx, shy, shz) = (
            gather1(sx.as_ptr(), s),
            gather1(sy.as_ptr(), s),
            gather1(sz.as_ptr(), s),
        );
        let dx = _mm256_sub_pd(_mm256_sub_pd(pix, shx), pjx);
        let dy = _mm256_sub_pd(_mm256_sub_pd(piy, shy), pjy);
        let dz = _mm256_sub_pd(_mm256_sub_pd(piz, shz), pjz);
        let ri = gather1(radius, i);
        let rj = gather1(radius, j);

        // pair_law, operation for operation
        let d2 = _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
            _mm256_mul_pd(dz, dz),
        );
        let dist = _mm256_sqrt_pd(d2);
        let inv = _mm256_div_pd(one, dist);
        let (nx, ny, nz) = (
            _mm256_mul_pd(dx, inv),
            _mm256_mul_pd(dy, inv),
            _mm256_mul_pd(dz, inv),
        );
        let delta = _mm256_sub_pd(_mm256_add_pd(ri, rj), dist);
        let dp = _mm256_max_pd(delta, zero);
        let h = _mm256_mul_pd(half, dp);
        let ai = _mm256_sub_pd(ri, h);
        let aj = _mm256_sub_pd(rj, h);
        let (wix, wiy, wiz) = gather3(omega, i);
        let (wjx, wjy, wjz) = gather3(omega, j);
        let sxv = _mm256_add_pd(_mm256_mul_pd(ai, wix), _mm256_mul_pd(aj, wjx));
        let syv = _mm256_add_pd(_mm256_mul_pd(ai, wiy), _mm256_mul_pd(aj, wjy));
        let szv = _mm256_add_pd(_mm256_mul_pd(ai, wiz), _mm256_mul_pd(aj, wjz));
        let (vix, viy, viz) = gather3(vel, i);
        let (vjx, vjy, vjz) = gather3(vel, j);
        let vx = _mm256_sub_pd(
            _mm256_sub_pd(vix, vjx),
            _mm256_sub_pd(_mm256_mul_pd(syv, nz), _mm256_mul_pd(szv, ny)),
        );
        let vy = _mm256_sub_pd(
            _mm256_sub_pd(viy, vjy),
            _mm256_sub_pd(_mm256_mul_pd(szv, nx), _mm256_mul_pd(sxv, nz)),
        );
        let vz = _mm256_sub_pd(
            _mm256_sub_pd(viz, vjz),
            _mm256_sub_pd(_mm256_mul_pd(sxv, ny), _mm256_mul_pd(syv, nx)),
        );
        let vn = _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(vx, nx), _mm256_mul_pd(vy, ny)),
            _mm256_mul_pd(vz, nz),
        );
        let tx = _mm256_sub_pd(vx, _mm256_mul_pd(vn, nx));
        let ty = _mm256_sub_pd(vy, _mm256_mul_pd(vn, ny));
        let tz = _mm256_sub_pd(vz, _mm256_mul_pd(vn, nz));
        let vt2 = _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(tx, tx), _mm256_mul_pd(ty, ty)),
            _mm256_mul_pd(tz, tz),
        );
        let sq = _mm256_sqrt_pd(dp);
        let fnm = _mm256_max_pd(
            _mm256_mul_pd(
                sq,
                _mm256_sub_pd(_mm256_mul_pd(k, dp), _mm256_mul_pd(gn, vn)),
            ),
            zero,
        );
        let c = _mm256_min_pd(
            _mm256_div_pd(
                _mm256_mul_pd(mu, fnm),
                _mm256_max_pd(_mm256_sqrt_pd(vt2), v_reg),
            ),
            _mm256_mul_pd(xg, sq),
        );
        let mc = _mm256_xor_pd(c, sign); // −c, exact
        let (fx, fy, fz) = (
            _mm256_mul_pd(mc, tx),
            _mm256_mul_pd(mc, ty),
            _mm256_mul_pd(mc, tz),
        );
        let f_x = _mm256_add_pd(_mm256_mul_pd(fnm, nx), fx);
        let f_y = _mm256_add_pd(_mm256_mul_pd(fnm, ny), fy);
        let f_z = _mm256_add_pd(_mm256_mul_pd(fnm, nz), fz);
        let c_x = _mm256_sub_pd(_mm256_mul_pd(ny, fz), _mm256_mul_pd(nz, fy));
        let c_y = _mm256_sub_pd(_mm256_mul_pd(nz, fx), _mm256_mul_pd(nx, fz));
        let c_z = _mm256_sub_pd(_mm256_mul_pd(nx, fy), _mm256_mul_pd(ny, fx));
        // torques −(r − h)·c on each partner (r − h is ai / aj, computed the same way)
        let mai = _mm256_xor_pd(ai, sign);
        let maj = _mm256_xor_pd(aj, sign);
        let ti = lanes(
            _mm256_mul_pd(mai, c_x),
            _mm256_mul_pd(mai, c_y),
            _mm256_mul_pd(mai, c_z),
        );
        let tj = lanes(
            _mm256_mul_pd(maj, c_x),
            _mm256_mul_pd(maj, c_y),
            _mm256_mul_pd(maj, c_z),
        );
        let f = lanes(f_x, f_y, f_z);
        let mut dl = [0.0f64; 4];
        _mm256_storeu_pd(dl.as_mut_ptr(), delta);
        // `out.add(i, f, ti)` then, unless one-sided, `out.add(j, −f, tj)`, lane by lane
        // (x − y is bitwise x + (−y))
        for l in 0..n {
            add_lane(force, i[l], f[l], false);
            add_lane(torque, i[l], ti[l], false);
            if e[l] & ONE_SIDED == 0 {
                add_lane(force, j[l], f[l], true);
                add_lane(torque, j[l], tj[l], false);
            }
            if dl[l] > worst.0 {
                worst = (dl[l], i[l]);
            }
        }
        g += 4;
    }
    worst
}
