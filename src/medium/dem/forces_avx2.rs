//! The AVX2 build of the strip kernel, written with intrinsics.
//!
//! The generic kernel (`forces::strip_body`) gathers each lane's particle data into lane arrays
//! and lets LLVM vectorise the law; it did, but spent most of its instructions spilling those
//! arrays to the stack and reloading them (≈ 370 of ≈ 1350 instructions of the loop touched the
//! stack; the law itself was ≈ 115). Here the gathers are explicit 4×3 transposes straight into
//! registers, the law runs on `__m256d`, and the results are transposed back and added to memory
//! lane by lane in the generic kernel's order.
//!
//! **Latency, not instructions, bound it.** Per group of four pairs the law is one dependency
//! chain two square roots and two divisions deep (≈ 125 cycles), in ≈ 380 instructions: too
//! long for the out-of-order window to overlap one group's chain with the next one's. Cutting
//! 17 % of the instructions changed nothing measurable; leaving out one square root (a test
//! build) gained 6 %. So the kernel runs each block of groups ([`BLOCK`] of four pairs in f64,
//! [`BLOCK_F32`] of eight in f32) in three passes — normals, slips, forces and scatter
//! ([`three_passes`]) — whose groups are short and independent, so their chains overlap: the
//! f64 kernel 1.2–1.3× faster on the settled bed, the f32 one 1.05–1.07× (BENCHMARKS.md).
//!
//! **Bitwise the same as the generic kernel**: every lane executes the same IEEE operations in
//! the same order as `forces::pair_law` (no fused multiply-add; `max_pd(a, b)` is exactly
//! `if a > b { a } else { b }` and `min_pd` likewise), the reaction and torque arithmetic is
//! the same, and memory is updated in the same lane order. The unit test in forces.rs checks it.
//! The f32 build (`pairs_avx2_f32`, eight pairs on `__m256`) is likewise bitwise
//! `forces::pair_law_f32`.

#![cfg(target_arch = "x86_64")]

use super::forces::{wall_and_damping, ForceCtx, Out, PairInput, FAR_SHIFT, NO_SHIFT};
use super::grid::{NeighbourList, ONE_SIDED, SLOT_BITS, SLOT_MASK};
use super::particles::Acc;
use crate::math::Vector;
use std::arch::x86_64::*;

// The gathers read a `Vector` as three consecutive f64; the scatters an `Acc` as four,
// 32-byte aligned.
const _: () = assert!(std::mem::size_of::<Vector>() == 24);
const _: () = assert!(std::mem::size_of::<Acc>() == 32 && std::mem::align_of::<Acc>() == 32);
// `unshifted` reads the shift code with a constant shift count.
const _: () = assert!(SLOT_BITS == 28);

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

/// [`lanes`] of an (x, y, z) array.
#[inline(always)]
unsafe fn lanes3([x, y, z]: [__m256d; 3]) -> [__m256d; 4] {
    lanes(x, y, z)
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

/// Lane by lane (x, y) and z of (x, y, z) registers: the (x, y) as a 128-bit register, z in
/// the low half of one, without a permute across the 256-bit halves (`cpu_shape`: on Zen 1
/// [`lanes`]' two `vperm2f128` per vector were 16 µops).
#[inline(always)]
pub(super) unsafe fn half_lanes([x, y, z]: [__m256d; 3]) -> [(__m128d, __m128d); 4] {
    let (xl, yl, zl) = (
        _mm256_castpd256_pd128(x),
        _mm256_castpd256_pd128(y),
        _mm256_castpd256_pd128(z),
    );
    let (xh, yh, zh) = (
        _mm256_extractf128_pd::<1>(x),
        _mm256_extractf128_pd::<1>(y),
        _mm256_extractf128_pd::<1>(z),
    );
    [
        (_mm_unpacklo_pd(xl, yl), zl),
        (_mm_unpackhi_pd(xl, yl), _mm_unpackhi_pd(zl, zl)),
        (_mm_unpacklo_pd(xh, yh), zh),
        (_mm_unpackhi_pd(xh, yh), _mm_unpackhi_pd(zh, zh)),
    ]
}

/// [`add_lane`] as a 128-bit add of (x, y) and a scalar add of z (the padding untouched):
/// the same three IEEE additions.
#[inline(always)]
unsafe fn add_lane_halves(v: *mut f64, s: usize, (xy, z): (__m128d, __m128d), sub: bool) {
    let p = v.add(4 * s);
    let (m, mz) = (_mm_load_pd(p), _mm_load_sd(p.add(2)));
    let (r, rz) = if sub {
        (_mm_sub_pd(m, xy), _mm_sub_sd(mz, z))
    } else {
        (_mm_add_pd(m, xy), _mm_add_sd(mz, z))
    };
    _mm_store_pd(p, r);
    _mm_store_sd(p.add(2), rz);
}

/// The strip kernel (see `forces::Kernel`), AVX2 build; the law in f32 with `F32`
/// (`forces::PairPrecision`); the f64 results added in 128-bit halves with `HALVES`
/// (`cpu_shape::KernelShape`, the same bits).
///
/// # Safety
/// The CPU must support AVX2; the caller keeps the slot-range promise of `forces::Kernel`.
#[target_feature(enable = "avx2")]
pub unsafe fn strip_avx2<const F32: bool, const HALVES: bool>(
    lo: usize,
    hi: usize,
    inp: PairInput,
    nl: &NeighbourList,
    ctx: &ForceCtx,
    out: Out,
) -> (f64, usize) {
    let (k0, k1) = (nl.start[lo] as usize, nl.start[hi] as usize);
    let worst = if F32 {
        pairs_avx2_f32(&nl.entries[k0..k1], &nl.pair_i[k0..k1], inp, ctx, out)
    } else {
        pairs_avx2::<HALVES>(&nl.entries[k0..k1], &nl.pair_i[k0..k1], inp, ctx, out)
    };
    wall_and_damping(lo, hi, inp, ctx, out, worst)
}

/// The far pairs (see `forces::FarKernel`), AVX2 build: in list order like the strips' pairs,
/// so lane by lane in the order of the portable `far_pairs` (no far entry is one-sided).
///
/// # Safety
/// The CPU must support AVX2, and no other thread may touch the force/torque arrays meanwhile.
#[target_feature(enable = "avx2")]
pub unsafe fn far_pairs_avx2<const F32: bool, const HALVES: bool>(
    inp: PairInput,
    nl: &NeighbourList,
    ctx: &ForceCtx,
    out: Out,
) -> (f64, usize) {
    if F32 {
        pairs_avx2_f32(&nl.far_e, &nl.far_i, inp, ctx, out)
    } else {
        pairs_avx2::<HALVES>(&nl.far_e, &nl.far_i, inp, ctx, out)
    }
}

/// A kernel's lane register: four f64 (`__m256d`) or eight f32 (`__m256`), with the
/// operations the law uses (each one instruction, no fused multiply-add).
trait Lanes: Copy {
    unsafe fn splat(x: f64) -> Self;
    unsafe fn add(a: Self, b: Self) -> Self;
    unsafe fn sub(a: Self, b: Self) -> Self;
    unsafe fn mul(a: Self, b: Self) -> Self;
    unsafe fn div(a: Self, b: Self) -> Self;
    unsafe fn sqrt(a: Self) -> Self;
    /// `if a > b { a } else { b }`, lane-wise (`forces::fmax`).
    unsafe fn max(a: Self, b: Self) -> Self;
    /// `if a < b { a } else { b }`, lane-wise (`forces::fmin`).
    unsafe fn min(a: Self, b: Self) -> Self;
    /// −a, exact (the sign bit flipped).
    unsafe fn neg(a: Self) -> Self;
}

/// `impl Lanes` for one register type from its intrinsics (the two impls differ only in
/// the suffix: `_pd` for four f64, `_ps` for eight f32; `splat` rounds to the lane type to
/// nearest, as `forces::Real::of`).
macro_rules! impl_lanes {
    ($t:ty, $float:ty, $set1:ident, $add:ident, $sub:ident, $mul:ident, $div:ident,
     $sqrt:ident, $max:ident, $min:ident, $xor:ident) => {
        impl Lanes for $t {
            #[inline(always)]
            unsafe fn splat(x: f64) -> Self {
                $set1(x as $float)
            }
            #[inline(always)]
            unsafe fn add(a: Self, b: Self) -> Self {
                $add(a, b)
            }
            #[inline(always)]
            unsafe fn sub(a: Self, b: Self) -> Self {
                $sub(a, b)
            }
            #[inline(always)]
            unsafe fn mul(a: Self, b: Self) -> Self {
                $mul(a, b)
            }
            #[inline(always)]
            unsafe fn div(a: Self, b: Self) -> Self {
                $div(a, b)
            }
            #[inline(always)]
            unsafe fn sqrt(a: Self) -> Self {
                $sqrt(a)
            }
            #[inline(always)]
            unsafe fn max(a: Self, b: Self) -> Self {
                $max(a, b)
            }
            #[inline(always)]
            unsafe fn min(a: Self, b: Self) -> Self {
                $min(a, b)
            }
            #[inline(always)]
            unsafe fn neg(a: Self) -> Self {
                $xor(a, $set1(-0.0))
            }
        }
    };
}

impl_lanes!(
    __m256d,
    f64,
    _mm256_set1_pd,
    _mm256_add_pd,
    _mm256_sub_pd,
    _mm256_mul_pd,
    _mm256_div_pd,
    _mm256_sqrt_pd,
    _mm256_max_pd,
    _mm256_min_pd,
    _mm256_xor_pd
);
impl_lanes!(
    __m256,
    f32,
    _mm256_set1_ps,
    _mm256_add_ps,
    _mm256_sub_ps,
    _mm256_mul_ps,
    _mm256_div_ps,
    _mm256_sqrt_ps,
    _mm256_max_ps,
    _mm256_min_ps,
    _mm256_xor_ps
);

/// The law's constants, splatted once per call of a kernel.
#[derive(Clone, Copy)]
struct LawConsts<L> {
    k: L,
    gn: L,
    mu: L,
    v_reg: L,
    xg: L,
}

impl<L: Lanes> LawConsts<L> {
    #[inline(always)]
    unsafe fn of(pp: &crate::medium::grains::contact::PairParams, xg: f64) -> Self {
        LawConsts {
            k: L::splat(pp.k),
            gn: L::splat(pp.gn),
            mu: L::splat(pp.mu),
            v_reg: L::splat(pp.v_reg),
            xg: L::splat(xg),
        }
    }
}

/// The law's results on the lanes: the force on `i` and the torques on `i` and `j`, as
/// (x, y, z) registers.
struct LawLanes<L> {
    f: [L; 3],
    ti: [L; 3],
    tj: [L; 3],
}

/// The first part of the law on lanes: the contact normal and what depends on the overlap
/// alone (the first lines of `forces::law_in`).
#[derive(Clone, Copy)]
struct Normal<L> {
    n: [L; 3],
    /// max(δ, 0) and its square root.
    dp: L,
    sq: L,
    /// r_i − δ⁺/2 and r_j − δ⁺/2, the lever arms to the contact point.
    ai: L,
    aj: L,
}

/// [`Normal`] from `d` = x_i − shift − x_j, its length `dist`, the signed overlap `delta`
/// (computed by the caller from `dist`, as the precision's law does) and the radii.
#[inline(always)]
unsafe fn normal_lanes<L: Lanes>(
    [dx, dy, dz]: [L; 3],
    dist: L,
    delta: L,
    ri: L,
    rj: L,
) -> Normal<L> {
    let (sub, mul) = (L::sub, L::mul);
    let inv = L::div(L::splat(1.0), dist);
    let dp = L::max(delta, L::splat(0.0));
    let h = mul(L::splat(0.5), dp);
    Normal {
        n: [mul(dx, inv), mul(dy, inv), mul(dz, inv)],
        dp,
        sq: L::sqrt(dp),
        ai: sub(ri, h),
        aj: sub(rj, h),
    }
}

/// The slip at the contact point: its tangential part, normal speed and tangential speed.
#[derive(Clone, Copy)]
struct Slip<L> {
    t: [L; 3],
    vn: L,
    vt: L,
}

/// The middle of `forces::law_in` on lanes: the [`Slip`] from the [`Normal`], v0 = v_i − v_j
/// and the spins.
#[inline(always)]
unsafe fn slip_lanes<L: Lanes>(
    g: &Normal<L>,
    [v0x, v0y, v0z]: [L; 3],
    [wix, wiy, wiz]: [L; 3],
    [wjx, wjy, wjz]: [L; 3],
) -> Slip<L> {
    let (add, sub, mul) = (L::add, L::sub, L::mul);
    let [nx, ny, nz] = g.n;
    let (ai, aj) = (g.ai, g.aj);
    let sxv = add(mul(ai, wix), mul(aj, wjx));
    let syv = add(mul(ai, wiy), mul(aj, wjy));
    let szv = add(mul(ai, wiz), mul(aj, wjz));
    let vx = sub(v0x, sub(mul(syv, nz), mul(szv, ny)));
    let vy = sub(v0y, sub(mul(szv, nx), mul(sxv, nz)));
    let vz = sub(v0z, sub(mul(sxv, ny), mul(syv, nx)));
    let vn = add(add(mul(vx, nx), mul(vy, ny)), mul(vz, nz));
    let tx = sub(vx, mul(vn, nx));
    let ty = sub(vy, mul(vn, ny));
    let tz = sub(vz, mul(vn, nz));
    let vt2 = add(add(mul(tx, tx), mul(ty, ty)), mul(tz, tz));
    Slip {
        t: [tx, ty, tz],
        vn,
        vt: L::sqrt(vt2),
    }
}

/// The end of `forces::law_in` on lanes: the forces and torques from the [`Normal`] and the
/// [`Slip`].
#[inline(always)]
unsafe fn force_lanes<L: Lanes>(g: &Normal<L>, s: &Slip<L>, c: &LawConsts<L>) -> LawLanes<L> {
    let (add, sub, mul) = (L::add, L::sub, L::mul);
    let [nx, ny, nz] = g.n;
    let [tx, ty, tz] = s.t;
    let (dp, sq) = (g.dp, g.sq);
    let fnm = L::max(mul(sq, sub(mul(c.k, dp), mul(c.gn, s.vn))), L::splat(0.0));
    let cf = L::min(L::div(mul(c.mu, fnm), L::max(s.vt, c.v_reg)), mul(c.xg, sq));
    let mc = L::neg(cf);
    let (fx, fy, fz) = (mul(mc, tx), mul(mc, ty), mul(mc, tz));
    let f = [
        add(mul(fnm, nx), fx),
        add(mul(fnm, ny), fy),
        add(mul(fnm, nz), fz),
    ];
    let cv = [
        sub(mul(ny, fz), mul(nz, fy)),
        sub(mul(nz, fx), mul(nx, fz)),
        sub(mul(nx, fy), mul(ny, fx)),
    ];
    // torques −(r − h)·c on each partner (r − h is ai / aj, computed the same way)
    let (mai, maj) = (L::neg(g.ai), L::neg(g.aj));
    LawLanes {
        f,
        ti: [mul(mai, cv[0]), mul(mai, cv[1]), mul(mai, cv[2])],
        tj: [mul(maj, cv[0]), mul(maj, cv[1]), mul(maj, cv[2])],
    }
}

/// `|x|²` on lanes, summed as `forces::law_in` does.
#[inline(always)]
unsafe fn norm2<L: Lanes>([x, y, z]: [L; 3]) -> L {
    L::add(L::add(L::mul(x, x), L::mul(y, y)), L::mul(z, z))
}

/// One group of `N` lanes of a pair list: its length (< N only at the end; the padding lanes
/// pair slot 0 with itself through the far-away shift), entries and slots.
#[derive(Clone, Copy)]
struct Group<const N: usize> {
    n: usize,
    e: [u32; N],
    i: [usize; N],
    j: [usize; N],
}

impl<const N: usize> Group<N> {
    /// The group at `g`: `N` lanes if `FULL` (the caller has checked that they exist: every
    /// group but a list's last, which then needs no test per lane), else the rest, padded.
    #[inline(always)]
    fn at<const FULL: bool>(entries: &[u32], pair_i: &[u32], g: usize) -> Self {
        let pad = FAR_SHIFT << SLOT_BITS;
        let (n, e, i): (usize, [u32; N], [u32; N]) = if FULL {
            (
                N,
                entries[g..g + N].try_into().unwrap(),
                pair_i[g..g + N].try_into().unwrap(),
            )
        } else {
            let n = (entries.len() - g).min(N);
            (
                n,
                std::array::from_fn(|l| if l < n { entries[g + l] } else { pad }),
                std::array::from_fn(|l| if l < n { pair_i[g + l] } else { 0 }),
            )
        };
        Group {
            n,
            e,
            i: i.map(|x| x as usize),
            j: std::array::from_fn(|l| (e[l] & SLOT_MASK) as usize),
        }
    }

    /// The slots `i`, `j` and entries of lanes `4q .. 4q + 4`.
    #[inline(always)]
    fn quad(&self, q: usize) -> Quad {
        let four = |a: &[usize; N]| [a[4 * q], a[4 * q + 1], a[4 * q + 2], a[4 * q + 3]];
        let e = [
            self.e[4 * q],
            self.e[4 * q + 1],
            self.e[4 * q + 2],
            self.e[4 * q + 3],
        ];
        Quad {
            i: four(&self.i),
            j: four(&self.j),
            e,
        }
    }
}

/// Four lanes of a [`Group`]: first and second partners, entries.
struct Quad {
    i: [usize; 4],
    j: [usize; 4],
    e: [u32; 4],
}

impl Quad {
    /// Shift codes of the four lanes.
    #[inline(always)]
    fn shifts(&self) -> [usize; 4] {
        let s = |l: usize| (self.e[l] >> SLOT_BITS) as usize;
        [s(0), s(1), s(2), s(3)]
    }

    /// Whether no lane is shifted (then `d` needs no shift gathered: most pairs of a bed
    /// are not periodic images). Four integer lanes compared at once.
    #[inline(always)]
    unsafe fn unshifted(&self) -> bool {
        let e = _mm_loadu_si128(self.e.as_ptr() as *const __m128i);
        let code = _mm_srli_epi32::<28>(e);
        let same = _mm_cmpeq_epi32(code, _mm_set1_epi32(NO_SHIFT as i32));
        _mm_movemask_epi8(same) == 0xFFFF
    }
}

/// The running largest overlap of a kernel, lane by lane: each lane keeps its largest value
/// and the first list position where it occurred, so that [`Worst::result`] gives what a
/// sequential `if delta > worst { worst = (delta, i) }` over the list gives (the first in
/// list order on ties; NaN never wins). Four instructions a group instead of a compare and
/// branch per lane.
struct Worst {
    value: __m256d,
    at: __m256d,
    /// The list positions of the next group's lanes (exact integers in f64).
    next: __m256d,
}

impl Worst {
    /// The lane numbers 0, 1, 2, 3.
    #[inline(always)]
    unsafe fn iota() -> __m256d {
        _mm256_setr_pd(0.0, 1.0, 2.0, 3.0)
    }

    #[inline(always)]
    unsafe fn new() -> Self {
        Worst {
            value: _mm256_set1_pd(f64::NEG_INFINITY),
            at: _mm256_setzero_pd(),
            next: Self::iota(),
        }
    }

    /// Sees the next four list positions' overlaps, of which the first `n` are real.
    #[inline(always)]
    unsafe fn see(&mut self, delta: __m256d, n: usize) {
        let mut larger = _mm256_cmp_pd::<_CMP_GT_OQ>(delta, self.value);
        if n < 4 {
            let real = _mm256_cmp_pd::<_CMP_LT_OQ>(Self::iota(), _mm256_set1_pd(n as f64));
            larger = _mm256_and_pd(larger, real);
        }
        self.value = _mm256_blendv_pd(self.value, delta, larger);
        self.at = _mm256_blendv_pd(self.at, self.next, larger);
        self.next = _mm256_add_pd(self.next, _mm256_set1_pd(4.0));
    }

    /// The largest overlap and its first partner (`pair_i` at its position), or
    /// (−∞, 0) if none was larger than −∞.
    #[target_feature(enable = "avx2")]
    unsafe fn result(self, pair_i: &[u32]) -> (f64, usize) {
        let (mut v, mut k) = ([0.0f64; 4], [0.0f64; 4]);
        _mm256_storeu_pd(v.as_mut_ptr(), self.value);
        _mm256_storeu_pd(k.as_mut_ptr(), self.at);
        let mut best = (f64::NEG_INFINITY, 0.0f64);
        for l in 0..4 {
            // (a tie at −∞ may move `best.1`, but −∞ is answered below without it)
            if v[l] > best.0 || (v[l] == best.0 && k[l] < best.1) {
                best = (v[l], k[l]);
            }
        }
        if best.0 > f64::NEG_INFINITY {
            (best.0, pair_i[best.1 as usize] as usize)
        } else {
            (f64::NEG_INFINITY, 0)
        }
    }
}

/// The shift table as three coordinate arrays, gathered like particle data.
struct Shifts([[f64; 10]; 3]);

impl Shifts {
    fn of(ctx: &ForceCtx) -> Self {
        Shifts(std::array::from_fn(|c| {
            std::array::from_fn(|s| ctx.shifts[s][c])
        }))
    }
}

/// The geometry of four pairs `q`: `d` = x_i − shift − x_j, r_i, r_j (the shift
/// subtraction left out when no lane is shifted: x − (+0) is x).
#[inline(always)]
unsafe fn gather_geometry(
    inp: &PairInput,
    sh: &Shifts,
    q: &Quad,
) -> ([__m256d; 3], __m256d, __m256d) {
    // (no closures or `array::from_fn` here or in the kernels: with intrinsics inside they
    // became calls that were not inlined)
    let (i, j) = (q.i, q.j);
    let (pos, _, _, radius) = inp.raw();
    let (pix, piy, piz) = gather3(pos, i);
    let (pjx, pjy, pjz) = gather3(pos, j);
    let d = if q.unshifted() {
        [
            _mm256_sub_pd(pix, pjx),
            _mm256_sub_pd(piy, pjy),
            _mm256_sub_pd(piz, pjz),
        ]
    } else {
        let s = q.shifts();
        [
            _mm256_sub_pd(_mm256_sub_pd(pix, gather1(sh.0[0].as_ptr(), s)), pjx),
            _mm256_sub_pd(_mm256_sub_pd(piy, gather1(sh.0[1].as_ptr(), s)), pjy),
            _mm256_sub_pd(_mm256_sub_pd(piz, gather1(sh.0[2].as_ptr(), s)), pjz),
        ]
    };
    (d, gather1(radius, i), gather1(radius, j))
}

/// The motion of four pairs `q`: v_i − v_j, ω_i, ω_j.
#[inline(always)]
unsafe fn gather_motion(inp: &PairInput, q: &Quad) -> ([__m256d; 3], [__m256d; 3], [__m256d; 3]) {
    let (i, j) = (q.i, q.j);
    let (_, vel, omega, _) = inp.raw();
    let (vix, viy, viz) = gather3(vel, i);
    let (vjx, vjy, vjz) = gather3(vel, j);
    let v0 = [
        _mm256_sub_pd(vix, vjx),
        _mm256_sub_pd(viy, vjy),
        _mm256_sub_pd(viz, vjz),
    ];
    let (wix, wiy, wiz) = gather3(omega, i);
    let (wjx, wjy, wjz) = gather3(omega, j);
    (v0, [wix, wiy, wiz], [wjx, wjy, wjz])
}

/// Adds four lanes' results, those of lanes `4q ..` of the group (`f`, `ti`, `tj` in the
/// layout of [`lanes`]), to memory lane by lane: `out.add(i, f, ti)` then, unless
/// one-sided, `out.add(j, −f, tj)` (x − y is bitwise x + (−y)). Lanes past the group's
/// length are skipped unless the group is `FULL`.
#[inline(always)]
unsafe fn scatter_quad<const N: usize, const FULL: bool>(
    (force, torque): (*mut f64, *mut f64),
    grp: &Group<N>,
    q: usize,
    f: [__m256d; 4],
    ti: [__m256d; 4],
    tj: [__m256d; 4],
) {
    for l in 0..4 {
        let m = 4 * q + l;
        if !FULL && m >= grp.n {
            break;
        }
        let (i, j) = (grp.i[m], grp.j[m]);
        add_lane(force, i, f[l], false);
        add_lane(torque, i, ti[l], false);
        if grp.e[m] & ONE_SIDED == 0 {
            add_lane(force, j, f[l], true);
            add_lane(torque, j, tj[l], false);
        }
    }
}

/// [`scatter_quad`] with the results as (x, y, z) registers, added in halves
/// ([`half_lanes`], [`add_lane_halves`]): the same additions in the same order.
#[inline(always)]
unsafe fn scatter_quad_halves<const N: usize, const FULL: bool>(
    (force, torque): (*mut f64, *mut f64),
    grp: &Group<N>,
    q: usize,
    r: &LawLanes<__m256d>,
) {
    let (f, ti, tj) = (half_lanes(r.f), half_lanes(r.ti), half_lanes(r.tj));
    for l in 0..4 {
        let m = 4 * q + l;
        if !FULL && m >= grp.n {
            break;
        }
        let (i, j) = (grp.i[m], grp.j[m]);
        add_lane_halves(force, i, f[l], false);
        add_lane_halves(torque, i, ti[l], false);
        if grp.e[m] & ONE_SIDED == 0 {
            add_lane_halves(force, j, f[l], true);
            add_lane_halves(torque, j, tj[l], false);
        }
    }
}

/// What a precision's kernel does per group of `N` pairs in [`three_passes`]; the rest (the
/// blocks, the passes, the bookkeeping) is shared.
trait GroupLaw<const N: usize> {
    /// The law's lane register (`N` lanes).
    type L: Lanes;
    /// The first pass: the group's geometry, its overlaps shown to `worst` in list order,
    /// and the [`Normal`].
    unsafe fn normal(
        inp: &PairInput,
        sh: &Shifts,
        grp: &Group<N>,
        worst: &mut Worst,
    ) -> Normal<Self::L>;
    /// The second pass's gathers: v_i − v_j, ω_i, ω_j.
    unsafe fn motion(inp: &PairInput, grp: &Group<N>) -> [[Self::L; 3]; 3];
    /// The third pass's scatter of the results, lane by lane in list order.
    unsafe fn scatter(out: (*mut f64, *mut f64), grp: &Group<N>, r: &LawLanes<Self::L>);
}

/// The kernel of both precisions: the pairs `entries[k]` of first partners `pair_i[k]` in
/// groups of `N`, `B` groups a block; returns the largest overlap and its first partner (the
/// first in list order on ties).
///
/// Three passes over each block (module doc): the normals (a square root and a division
/// deep), the slips (a square root), then the forces (a division) and the scatter in list
/// order. Each lane's arithmetic is that of one pass over the law.
#[inline(always)]
unsafe fn three_passes<const N: usize, const B: usize, K: GroupLaw<N>>(
    entries: &[u32],
    pair_i: &[u32],
    inp: &PairInput,
    sh: &Shifts,
    consts: &LawConsts<K::L>,
    out: Out,
) -> (f64, usize) {
    assert_eq!(entries.len(), pair_i.len());
    let mut worst = Worst::new();
    let none = Group::<N> {
        n: 0,
        e: [0; N],
        i: [0; N],
        j: [0; N],
    };
    let z = K::L::splat(0.0);
    let mut grp = [none; B];
    let mut nrm = [Normal {
        n: [z; 3],
        dp: z,
        sq: z,
        ai: z,
        aj: z,
    }; B];
    let mut slip = [Slip {
        t: [z; 3],
        vn: z,
        vt: z,
    }; B];
    let mut g = 0;
    while g < entries.len() {
        let groups = (entries.len() - g).div_ceil(N).min(B);
        for q in 0..groups {
            let at = g + N * q;
            grp[q] = if at + N <= entries.len() {
                Group::<N>::at::<true>(entries, pair_i, at)
            } else {
                Group::<N>::at::<false>(entries, pair_i, at)
            };
            nrm[q] = K::normal(inp, sh, &grp[q], &mut worst);
        }
        for q in 0..groups {
            let [v0, wi, wj] = K::motion(inp, &grp[q]);
            slip[q] = slip_lanes(&nrm[q], v0, wi, wj);
        }
        for q in 0..groups {
            let r = force_lanes(&nrm[q], &slip[q], consts);
            K::scatter(out.raw(), &grp[q], &r);
        }
        g += N * groups;
    }
    worst.result(pair_i)
}

/// The f64 law, four pairs a group; the results added in halves with `HALVES`.
struct F64Law<const HALVES: bool>;

impl<const HALVES: bool> GroupLaw<4> for F64Law<HALVES> {
    type L = __m256d;

    #[inline(always)]
    unsafe fn normal(
        inp: &PairInput,
        sh: &Shifts,
        grp: &Group<4>,
        worst: &mut Worst,
    ) -> Normal<__m256d> {
        let (d, ri, rj) = gather_geometry(inp, sh, &grp.quad(0));
        let dist = _mm256_sqrt_pd(norm2(d));
        let delta = _mm256_sub_pd(_mm256_add_pd(ri, rj), dist);
        worst.see(delta, grp.n);
        normal_lanes(d, dist, delta, ri, rj)
    }

    #[inline(always)]
    unsafe fn motion(inp: &PairInput, grp: &Group<4>) -> [[__m256d; 3]; 3] {
        let (v0, wi, wj) = gather_motion(inp, &grp.quad(0));
        [v0, wi, wj]
    }

    #[inline(always)]
    unsafe fn scatter(out: (*mut f64, *mut f64), grp: &Group<4>, r: &LawLanes<__m256d>) {
        if HALVES {
            if grp.n == 4 {
                scatter_quad_halves::<4, true>(out, grp, 0, r);
            } else {
                scatter_quad_halves::<4, false>(out, grp, 0, r);
            }
            return;
        }
        let (f, ti, tj) = (lanes3(r.f), lanes3(r.ti), lanes3(r.tj));
        if grp.n == 4 {
            scatter_quad::<4, true>(out, grp, 0, f, ti, tj);
        } else {
            scatter_quad::<4, false>(out, grp, 0, f, ti, tj);
        }
    }
}

/// The f64 kernel: [`three_passes`] with [`F64Law`] (its results added in halves with
/// `HALVES`).
///
/// # Safety
/// As for the callers: AVX2, and the slots written are not touched by another thread.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn pairs_avx2<const HALVES: bool>(
    entries: &[u32],
    pair_i: &[u32],
    inp: PairInput,
    ctx: &ForceCtx,
    out: Out,
) -> (f64, usize) {
    let sh = Shifts::of(ctx);
    let consts = LawConsts::<__m256d>::of(&ctx.pp, super::forces::ramp_slope(&ctx.pp));
    three_passes::<4, BLOCK, F64Law<HALVES>>(entries, pair_i, &inp, &sh, &consts, out)
}

/// Groups of four pairs per block of the f64 kernel's passes (a block's normals and slips,
/// 13 registers of 32 bytes per group, stay in L1). 8 and 32 ran as fast.
const BLOCK: usize = 16;

/// The geometry of four pairs of the f32 kernel ([`gather_geometry`], and R² − d²), as f32
/// lanes: d, R² − d², r_i, r_j (`forces::pair_law_f32`'s first lines).
#[inline(always)]
unsafe fn geometry4_f32(inp: &PairInput, sh: &Shifts, q: &Quad) -> [__m128; 6] {
    let (d, ri, rj) = gather_geometry(inp, sh, q);
    let rr = _mm256_add_pd(ri, rj);
    let qd = _mm256_sub_pd(_mm256_mul_pd(rr, rr), norm2(d));
    [
        _mm256_cvtpd_ps(d[0]),
        _mm256_cvtpd_ps(d[1]),
        _mm256_cvtpd_ps(d[2]),
        _mm256_cvtpd_ps(qd),
        _mm256_cvtpd_ps(ri),
        _mm256_cvtpd_ps(rj),
    ]
}

/// The motion of four pairs of the f32 kernel ([`gather_motion`]) as f32 lanes: v_i − v_j,
/// ω_i, ω_j.
#[inline(always)]
unsafe fn motion4_f32(inp: &PairInput, q: &Quad) -> [__m128; 9] {
    let (v0, wi, wj) = gather_motion(inp, q);
    [
        _mm256_cvtpd_ps(v0[0]),
        _mm256_cvtpd_ps(v0[1]),
        _mm256_cvtpd_ps(v0[2]),
        _mm256_cvtpd_ps(wi[0]),
        _mm256_cvtpd_ps(wi[1]),
        _mm256_cvtpd_ps(wi[2]),
        _mm256_cvtpd_ps(wj[0]),
        _mm256_cvtpd_ps(wj[1]),
        _mm256_cvtpd_ps(wj[2]),
    ]
}

/// Two four-lane f32 registers as one eight-lane register.
#[inline(always)]
unsafe fn join_ps(lo: __m128, hi: __m128) -> __m256 {
    _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(lo), hi)
}

/// [`join_ps`] of the three registers `k ..` of two halves' arrays.
#[inline(always)]
unsafe fn join3_ps(a: &[__m128], b: &[__m128], k: usize) -> [__m256; 3] {
    [
        join_ps(a[k], b[k]),
        join_ps(a[k + 1], b[k + 1]),
        join_ps(a[k + 2], b[k + 2]),
    ]
}

/// The low (`H = 0`) or high four lanes of an f32 register as f64.
#[inline(always)]
unsafe fn half_pd<const H: i32>(x: __m256) -> __m256d {
    _mm256_cvtps_pd(_mm256_extractf128_ps::<H>(x))
}

/// The f32 law, eight pairs a group: the f64 part of each half ([`geometry4_f32`],
/// [`motion4_f32`]), then the law on `__m256` operation for operation as
/// `forces::pair_law_f32`, and the results back in f64.
struct F32Law;

impl GroupLaw<8> for F32Law {
    type L = __m256;

    #[inline(always)]
    unsafe fn normal(
        inp: &PairInput,
        sh: &Shifts,
        grp: &Group<8>,
        worst: &mut Worst,
    ) -> Normal<__m256> {
        let a = geometry4_f32(inp, sh, &grp.quad(0));
        let b = geometry4_f32(inp, sh, &grp.quad(1));
        let d = join3_ps(&a, &b, 0);
        let [qd, ri, rj] = join3_ps(&a, &b, 3);
        let dist = _mm256_sqrt_ps(norm2(d));
        let delta = _mm256_div_ps(qd, _mm256_add_ps(_mm256_add_ps(ri, rj), dist));
        worst.see(half_pd::<0>(delta), grp.n.min(4));
        worst.see(half_pd::<1>(delta), grp.n.saturating_sub(4));
        normal_lanes(d, dist, delta, ri, rj)
    }

    #[inline(always)]
    unsafe fn motion(inp: &PairInput, grp: &Group<8>) -> [[__m256; 3]; 3] {
        let (a, b) = (
            motion4_f32(inp, &grp.quad(0)),
            motion4_f32(inp, &grp.quad(1)),
        );
        [
            join3_ps(&a, &b, 0),
            join3_ps(&a, &b, 3),
            join3_ps(&a, &b, 6),
        ]
    }

    #[inline(always)]
    unsafe fn scatter(out: (*mut f64, *mut f64), grp: &Group<8>, r: &LawLanes<__m256>) {
        if grp.n == 8 {
            scatter_half::<0, true>(out, grp, r);
            scatter_half::<1, true>(out, grp, r);
        } else {
            scatter_half::<0, false>(out, grp, r);
            if grp.n > 4 {
                scatter_half::<1, false>(out, grp, r);
            }
        }
    }
}

/// [`pairs_avx2`] with the law in f32 (`forces::PairPrecision::F32`): [`three_passes`] with
/// [`F32Law`], the results added in f64 lane by lane in list order.
///
/// # Safety
/// As for [`pairs_avx2`].
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn pairs_avx2_f32(
    entries: &[u32],
    pair_i: &[u32],
    inp: PairInput,
    ctx: &ForceCtx,
    out: Out,
) -> (f64, usize) {
    let sh = Shifts::of(ctx);
    // (the cap slope clamped to f32's range first, as `forces::xg_f32`)
    let xg = super::forces::xg_f32(super::forces::ramp_slope(&ctx.pp)) as f64;
    let consts = LawConsts::<__m256>::of(&ctx.pp, xg);
    three_passes::<8, BLOCK_F32, F32Law>(entries, pair_i, &inp, &sh, &consts, out)
}

/// Eight-pair groups per block of the f32 kernel's passes.
const BLOCK_F32: usize = 8;

/// The f32 kernel's lanes `4H ..` back in f64, added as [`scatter_quad`] does.
#[inline(always)]
unsafe fn scatter_half<const H: i32, const FULL: bool>(
    out: (*mut f64, *mut f64),
    grp: &Group<8>,
    r: &LawLanes<__m256>,
) {
    let (f, ti, tj) = (half3::<H>(r.f), half3::<H>(r.ti), half3::<H>(r.tj));
    scatter_quad::<8, FULL>(out, grp, H as usize, f, ti, tj);
}

/// Lanes `4H ..` of f32 (x, y, z) registers, in f64 and lane-major ([`lanes`]).
#[inline(always)]
unsafe fn half3<const H: i32>([x, y, z]: [__m256; 3]) -> [__m256d; 4] {
    lanes(half_pd::<H>(x), half_pd::<H>(y), half_pd::<H>(z))
}
