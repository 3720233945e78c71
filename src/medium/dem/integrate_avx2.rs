//! The AVX2 build of the drift pass over a slot range (integrate.rs `drift_slice`), written
//! with intrinsics: four particles at a time, their (x, y, z) transposed into registers as
//! the pair kernel gathers them (forces_avx2.rs), the kicks and the drift done lane-wise, and
//! the results transposed back. (Compiled for AVX2 as it stood, the scalar loop stayed
//! scalar: a `Vector` is three f64, which LLVM does not vectorise across particles.)
//!
//! **Bitwise the same state as the scalar pass**: each lane executes that pass's operations in
//! the same order (no fused multiply-add; `Vector`'s `length_squared` is `(x·x + y·y) + z·z`).
//! The maxima it reports are the same (a maximum does not depend on the order). The
//! finiteness sum runs in four lanes instead of one, which can change only whether a sum of
//! finite squares overflows, and then neither reports a bad slot (the search afterwards finds
//! none; the speed check reports it). The unit test in integrate.rs checks all of it.

#![cfg(target_arch = "x86_64")]

use super::forces_avx2::{gather3, half_lanes, lanes};
use super::integrate::{drift_slice, first_non_finite, Consts, Drift, DriftStep, State};
use super::particles::Acc;
use crate::math::Vector;
use std::arch::x86_64::*;

// A `Vector` is read as three consecutive f64, an `Acc` as four, 32-byte aligned.
const _: () = assert!(std::mem::size_of::<Vector>() == 24);
const _: () = assert!(std::mem::size_of::<Acc>() == 32 && std::mem::align_of::<Acc>() == 32);

/// Four `Acc` records from slot `k` on as (x, y, z) registers (a 4×4 transpose).
#[inline(always)]
unsafe fn load_acc4(p: *const Acc, k: usize) -> (__m256d, __m256d, __m256d) {
    let p = p.add(k) as *const f64;
    let r0 = _mm256_load_pd(p);
    let r1 = _mm256_load_pd(p.add(4));
    let r2 = _mm256_load_pd(p.add(8));
    let r3 = _mm256_load_pd(p.add(12));
    let t0 = _mm256_unpacklo_pd(r0, r1); // x0 x1 z0 z1
    let t1 = _mm256_unpackhi_pd(r0, r1); // y0 y1 0 0
    let t2 = _mm256_unpacklo_pd(r2, r3); // x2 x3 z2 z3
    let t3 = _mm256_unpackhi_pd(r2, r3); // y2 y3 0 0
    (
        _mm256_permute2f128_pd::<0x20>(t0, t2),
        _mm256_permute2f128_pd::<0x20>(t1, t3),
        _mm256_permute2f128_pd::<0x31>(t0, t2),
    )
}

/// [`load_acc4`] from each record's (x, y) and z (`cpu_shape::KernelShape::Halves`: no
/// permute across the 256-bit halves, which on Zen 1 costs 8 µops).
#[inline(always)]
unsafe fn load_acc4_halves(p: *const Acc, k: usize) -> (__m256d, __m256d, __m256d) {
    // (no closures here: with intrinsics inside they became calls that were not inlined)
    let p = p.add(k) as *const f64;
    let (a0, a1) = (_mm_load_pd(p), _mm_load_pd(p.add(4)));
    let (a2, a3) = (_mm_load_pd(p.add(8)), _mm_load_pd(p.add(12)));
    let z01 = _mm_loadh_pd(_mm_load_sd(p.add(2)), p.add(6));
    let z23 = _mm_loadh_pd(_mm_load_sd(p.add(10)), p.add(14));
    (
        join(_mm_unpacklo_pd(a0, a1), _mm_unpacklo_pd(a2, a3)),
        join(_mm_unpackhi_pd(a0, a1), _mm_unpackhi_pd(a2, a3)),
        join(z01, z23),
    )
}

/// The 256-bit register of two 128-bit halves (`lo` the lanes 0, 1).
#[inline(always)]
unsafe fn join(lo: __m128d, hi: __m128d) -> __m256d {
    _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(lo), hi)
}

/// [`store_vec4`] through `forces_avx2::half_lanes` (no cross-half permute).
#[inline(always)]
unsafe fn store_vec4_halves(p: *mut Vector, k: usize, x: __m256d, y: __m256d, z: __m256d) {
    let p = p.add(k) as *mut f64;
    for (l, (xy, zl)) in half_lanes([x, y, z]).into_iter().enumerate() {
        _mm_storeu_pd(p.add(3 * l), xy);
        _mm_store_sd(p.add(3 * l + 2), zl);
    }
}

/// Stores (x, y, z) registers as four `Vector`s from slot `k` on.
#[inline(always)]
unsafe fn store_vec4(p: *mut Vector, k: usize, x: __m256d, y: __m256d, z: __m256d) {
    let p = p.add(k) as *mut f64;
    for (l, r) in lanes(x, y, z).into_iter().enumerate() {
        _mm_storeu_pd(p.add(3 * l), _mm256_castpd256_pd128(r));
        _mm_store_sd(p.add(3 * l + 2), _mm256_extractf128_pd::<1>(r));
    }
}

/// `(x·x + y·y) + z·z` lane-wise, as `Vector::length_squared`.
#[inline(always)]
unsafe fn norm2(x: __m256d, y: __m256d, z: __m256d) -> __m256d {
    _mm256_add_pd(
        _mm256_add_pd(_mm256_mul_pd(x, x), _mm256_mul_pd(y, y)),
        _mm256_mul_pd(z, z),
    )
}

/// `integrate::drift_slice` (slots `lo..lo + xc.len()`), AVX2 build; its force loads and
/// state stores in 128-bit halves with `HALVES` (`cpu_shape`, the same bits).
///
/// # Safety
/// The CPU must support AVX2.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn drift_avx2<const OWED: bool, const HALVES: bool>(
    mut s: State,
    c: Consts,
    lo: usize,
    st: &DriftStep,
) -> Drift {
    let n = s.x.len();
    assert!(s.v.len() == n && s.w.len() == n && s.f.len() == n && s.t.len() == n);
    assert!(c.im.len() == n && c.ii.len() == n && c.xr.len() == n && c.fk.len() == n);
    let m = n - n % 4;
    let (xp, vp, wp) = (s.x.as_mut_ptr(), s.v.as_mut_ptr(), s.w.as_mut_ptr());
    let (fp, tp) = (s.f.as_mut_ptr(), s.t.as_mut_ptr());
    let (xr, im, ii) = (c.xr.as_ptr() as *const f64, c.im.as_ptr(), c.ii.as_ptr());
    let h = 0.5 * st.dt;
    let (hv, dtv) = (_mm256_set1_pd(h), _mm256_set1_pd(st.dt));
    let (gx, gy, gz) = (
        _mm256_set1_pd(st.g.x),
        _mm256_set1_pd(st.g.y),
        _mm256_set1_pd(st.g.z),
    );
    let zero = _mm256_setzero_pd();
    let (mut d2, mut vmax2, mut vmax2u, mut acc) = (zero, zero, zero, zero);
    let mut k = 0;
    while k < m {
        let idx = [k, k + 1, k + 2, k + 3];
        let ((fx, fy, fz), (tx, ty, tz)) = if HALVES {
            (load_acc4_halves(fp, k), load_acc4_halves(tp, k))
        } else {
            (load_acc4(fp, k), load_acc4(tp, k))
        };
        let imv = _mm256_loadu_pd(im.add(k));
        let hb = _mm256_mul_pd(hv, _mm256_loadu_pd(ii.add(k)));
        // a = f·m⁻¹ + g, then h·a and hb·t
        let hax = _mm256_mul_pd(hv, _mm256_add_pd(_mm256_mul_pd(fx, imv), gx));
        let hay = _mm256_mul_pd(hv, _mm256_add_pd(_mm256_mul_pd(fy, imv), gy));
        let haz = _mm256_mul_pd(hv, _mm256_add_pd(_mm256_mul_pd(fz, imv), gz));
        let (htx, hty, htz) = (
            _mm256_mul_pd(hb, tx),
            _mm256_mul_pd(hb, ty),
            _mm256_mul_pd(hb, tz),
        );
        let (mut vx, mut vy, mut vz) = gather3(vp as *const f64, idx);
        let (mut wx, mut wy, mut wz) = gather3(wp as *const f64, idx);
        // the owed half kick, then this step's (the same forces)
        for _ in 0..if OWED { 2 } else { 1 } {
            (vx, vy, vz) = (
                _mm256_add_pd(vx, hax),
                _mm256_add_pd(vy, hay),
                _mm256_add_pd(vz, haz),
            );
            (wx, wy, wz) = (
                _mm256_add_pd(wx, htx),
                _mm256_add_pd(wy, hty),
                _mm256_add_pd(wz, htz),
            );
        }
        let (px, py, pz) = gather3(xp as *const f64, idx);
        let px = _mm256_add_pd(px, _mm256_mul_pd(dtv, vx));
        let py = _mm256_add_pd(py, _mm256_mul_pd(dtv, vy));
        let pz = _mm256_add_pd(pz, _mm256_mul_pd(dtv, vz));
        if HALVES {
            store_vec4_halves(vp, k, vx, vy, vz);
            store_vec4_halves(wp, k, wx, wy, wz);
            store_vec4_halves(xp, k, px, py, pz);
        } else {
            store_vec4(vp, k, vx, vy, vz);
            store_vec4(wp, k, wx, wy, wz);
            store_vec4(xp, k, px, py, pz);
        }
        for l in 0..4 {
            _mm256_store_pd(fp.add(k + l) as *mut f64, zero);
            _mm256_store_pd(tp.add(k + l) as *mut f64, zero);
        }
        let v2 = norm2(vx, vy, vz);
        let xsum = _mm256_add_pd(_mm256_add_pd(px, py), pz);
        acc = _mm256_add_pd(
            acc,
            _mm256_add_pd(
                _mm256_add_pd(v2, norm2(wx, wy, wz)),
                _mm256_mul_pd(zero, xsum),
            ),
        );
        // (max_pd(a, b) is `a > b ? a : b`, the scalar pass's `if a > b`)
        vmax2 = _mm256_max_pd(v2, vmax2);
        // the fast marks as lane masks: all ones where unmarked
        let fk = u32::from_le_bytes(std::array::from_fn(|l| c.fk[k + l] as u8));
        let marked = _mm256_cvtepu8_epi64(_mm_cvtsi32_si128(fk as i32));
        let unmarked = _mm256_castsi256_pd(_mm256_cmpeq_epi64(marked, _mm256_setzero_si256()));
        vmax2u = _mm256_max_pd(_mm256_and_pd(unmarked, v2), vmax2u);
        let (rx, ry, rz) = gather3(xr, idx);
        let dx2 = norm2(
            _mm256_sub_pd(px, rx),
            _mm256_sub_pd(py, ry),
            _mm256_sub_pd(pz, rz),
        );
        d2 = _mm256_max_pd(dx2, d2);
        k += 4;
    }
    let hmax = |v: __m256d| {
        let mut a = [0.0f64; 4];
        _mm256_storeu_pd(a.as_mut_ptr(), v);
        a.into_iter().fold(0.0, |m, x| if x > m { x } else { m })
    };
    let mut a = [0.0f64; 4];
    _mm256_storeu_pd(a.as_mut_ptr(), acc);
    let body = Drift {
        d2: hmax(d2),
        vmax2: hmax(vmax2),
        vmax2_unmarked: hmax(vmax2u),
        bad: if a.iter().all(|x| x.is_finite()) {
            None
        } else {
            first_non_finite(&s.x[..m], &s.v[..m], &s.w[..m]).map(|k| lo + k)
        },
    };
    let rest = drift_slice::<OWED>(s.tail(m), c.tail(m), lo + m, st);
    Drift::join(body, rest)
}
