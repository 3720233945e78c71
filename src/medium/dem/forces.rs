//! The force loop: contacts (half Verlet lists, Newton's third law) and walls.
//!
//! Each pair is evaluated once, in the list of its lower slot `i`, four pairs per vector lane
//! group (their `i` may differ: the lists are concatenated); lane by lane the force is added
//! to `i` and the reaction subtracted from `j` in memory at once (no pair buffer: on the
//! settled bed the buffer's store and reload were ~40 % of the step). Writes to `j` are kept
//! race-free and in a fixed order by the strips of the neighbour list (grid.rs): a pair's `j`
//! lies in the strip of `i` or the next one, so all even strips run in parallel, then all odd
//! strips, then the few far pairs (wrapping a periodic long axis) serially. Strips depend only
//! on the particles, so every particle receives its contributions in the same order for any
//! thread count and the result is bitwise the same. [`compute_fused`] runs the drift of each
//! even task's two strips at the start of that task (the same order of contributions again).

use super::container::{wall_contact, Container};
use super::grid::{NeighbourList, ONE_SIDED, SLOT_BITS, SLOT_MASK};
use super::integrate::{Drift, DriftArrays, DriftStep};
use super::particles::{Acc, Particles};
use crate::math::Vector;
use crate::medium::grains::contact::PairParams;
use rayon::prelude::*;

/// Shift code of the padding lanes: 1 km away, so the pair never touches.
pub const FAR_SHIFT: u32 = 9;

/// Shift code of an unshifted pair (`Container::shifts`' index 4, exactly +0 in each
/// component, so `x − shift` is `x` bit for bit).
pub const NO_SHIFT: u32 = 4;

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

/// The arithmetic of the particle–particle law.
///
/// `F64` is the reference. `F32` forms the relative position, the relative velocity and
/// R² − d² in f64 (never an absolute position in f32) and evaluates the law on them in f32,
/// eight pairs per AVX2 instruction instead of four; δ = (R² − d²)/(R + d) keeps its relative
/// precision (≈ 1e-7) however small the overlap, where R − d in f32 would not. The forces and
/// torques go back to f64 before they are summed, and the reaction on `j` is the exact
/// negative of the force on `i`, so momentum balances as in f64. Walls and the coupling stay
/// f64.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum PairPrecision {
    #[default]
    F64,
    F32,
}

impl PairPrecision {
    /// Every precision, in the order the scene's error lists them.
    pub const ALL: [PairPrecision; 2] = [PairPrecision::F64, PairPrecision::F32];

    /// The name in scenes and on the command line ("f64", "f32").
    pub fn name(self) -> &'static str {
        match self {
            PairPrecision::F64 => "f64",
            PairPrecision::F32 => "f32",
        }
    }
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
    /// The pair law's arithmetic (the kernels [`kernel`] picks).
    pub precision: PairPrecision,
}

/// Particle arrays the pair kernel reads, as raw pointers: in the fused drift and force pass
/// ([`compute_fused`]) other tasks drift other slot ranges of the same arrays meanwhile, so no
/// task may hold a shared reference to a whole array (it would claim those ranges unchanging).
#[derive(Clone, Copy)]
pub struct PairInput {
    pos: *const Vector,
    vel: *const Vector,
    omega: *const Vector,
    radius: *const f64,
    inv_mass: *const f64,
    len: usize,
}
// SAFETY: the tasks reading through it read only slots that no task writes meanwhile (their
// own strips, drifted by themselves, and the frozen slots), see `compute_fused`.
unsafe impl Send for PairInput {}
unsafe impl Sync for PairInput {}

impl PairInput {
    /// The views, taken with `as_ptr` (no reference to the elements is created, so pointers
    /// taken from the same vectors for writing stay valid).
    fn of(p: &mut Particles) -> Self {
        PairInput {
            pos: p.pos.as_ptr(),
            vel: p.vel.as_ptr(),
            omega: p.omega.as_ptr(),
            radius: p.radius.as_ptr(),
            inv_mass: p.inv_mass.as_ptr(),
            len: p.len(),
        }
    }

    /// The state arrays as flat f64 (x, y, z per slot) and the radii, for the intrinsics
    /// kernel.
    pub(super) fn raw(&self) -> (*const f64, *const f64, *const f64, *const f64) {
        (
            self.pos as *const f64,
            self.vel as *const f64,
            self.omega as *const f64,
            self.radius,
        )
    }

    // Readers of slot `s`. Callers guarantee `s` is in bounds and not written meanwhile.
    #[inline(always)]
    unsafe fn pos(&self, s: usize) -> Vector {
        debug_assert!(s < self.len);
        *self.pos.add(s)
    }
    #[inline(always)]
    unsafe fn vel(&self, s: usize) -> Vector {
        debug_assert!(s < self.len);
        *self.vel.add(s)
    }
    #[inline(always)]
    unsafe fn omega(&self, s: usize) -> Vector {
        debug_assert!(s < self.len);
        *self.omega.add(s)
    }
    #[inline(always)]
    unsafe fn radius(&self, s: usize) -> f64 {
        debug_assert!(s < self.len);
        *self.radius.add(s)
    }
    #[inline(always)]
    unsafe fn inv_mass(&self, s: usize) -> f64 {
        debug_assert!(s < self.len);
        *self.inv_mass.add(s)
    }
}

/// Force and torque arrays shared by the strip tasks (opaque outside this module).
#[derive(Clone, Copy)]
pub struct Out {
    force: *mut Acc,
    torque: *mut Acc,
    len: usize,
}
// SAFETY: tasks running at the same time write disjoint slot ranges (strips of one colour are
// two strips apart and a task writes only its strip and the next), see `compute`.
unsafe impl Send for Out {}
unsafe impl Sync for Out {}

impl Out {
    fn of(p: &mut Particles) -> Self {
        Out {
            force: p.force.as_mut_ptr(),
            torque: p.torque.as_mut_ptr(),
            len: p.force.len(),
        }
    }

    /// The force and torque arrays as flat f64 (x, y, z, 0 per slot), for the intrinsics kernel.
    pub(super) fn raw(&self) -> (*mut f64, *mut f64) {
        (self.force as *mut f64, self.torque as *mut f64)
    }

    /// Adds to slot `s`. Callers guarantee no other thread touches `s` meanwhile.
    #[inline(always)]
    pub(super) unsafe fn add(&self, s: usize, f: Vector, t: Vector) {
        debug_assert!(s < self.len);
        *self.force.add(s) += f;
        *self.torque.add(s) += t;
    }
}

// ties go to the lower slot, so the report is thread-count independent
fn pick(a: OverlapMax, b: OverlapMax) -> OverlapMax {
    if b.ratio > a.ratio || (b.ratio == a.ratio && b.slot < a.slot) {
        b
    } else {
        a
    }
}

/// Computes contact and wall forces into `p.force`/`p.torque`: overwritten, or with `added`
/// added to the active slots (the integrator's first half kick leaves them cleared, so the
/// zeroing pass is skipped then).
pub fn compute(
    p: &mut Particles,
    nl: &NeighbourList,
    ctx: &ForceCtx,
    pool: Option<&rayon::ThreadPool>,
    added: bool,
) -> OverlapMax {
    compute_with(kernel(ctx.precision), p, nl, ctx, pool, added)
}

/// [`compute`] with a given build of the kernels.
pub fn compute_with(
    kern: Kernels,
    p: &mut Particles,
    nl: &NeighbourList,
    ctx: &ForceCtx,
    pool: Option<&rayon::ThreadPool>,
    added: bool,
) -> OverlapMax {
    let zero = |(f, t): (&mut [Acc], &mut [Acc])| {
        f.fill(Acc::ZERO);
        t.fill(Acc::ZERO);
    };
    const ZCHUNK: usize = 8192;
    // frozen particles (slots from nl.active on) keep zero force: they do not move
    let na = nl.active;
    let (force, torque) = (&mut p.force[..na], &mut p.torque[..na]);
    match pool {
        _ if added => {}
        Some(pool) => pool.install(|| {
            force
                .par_chunks_mut(ZCHUNK)
                .zip(torque.par_chunks_mut(ZCHUNK))
                .for_each(zero)
        }),
        None => zero((force, torque)),
    }
    let (inp, out) = (PairInput::of(p), Out::of(p));
    strip_passes(kern, inp, out, nl, ctx, pool, |_| (), (), |_, _| ()).0
}

/// The drift pass fused into the force pass: each even strip task first drifts its strip and
/// the next (`integrate::DriftArrays::drift`, which clears their forces), then computes its
/// strip's pairs, whose partners all lie in those two strips or are frozen; the odd strips
/// and the far pairs follow as in [`compute`], once everything has drifted. The drift and
/// the force pass of a step thus stream the particle arrays once instead of twice, and both
/// give exactly the bits of [`integrate::kick_drift`] then [`compute`] with the same lists.
/// Returns the force pass's largest overlap and what the drift saw (see
/// `DemWorld::drift_and_forces` for what is done when the drift shows the lists were stale).
pub fn compute_fused(
    p: &mut Particles,
    nl: &NeighbourList,
    ctx: &ForceCtx,
    pool: Option<&rayon::ThreadPool>,
    x_ref: &[Vector],
    fast: &[bool],
    st: &DriftStep,
) -> (OverlapMax, Drift) {
    assert_eq!(fast.len(), nl.active, "one fast mark per active particle");
    let drift = DriftArrays::new(p, x_ref, fast);
    let (inp, out) = (PairInput::of(p), Out::of(p));
    let strips = &nl.strips;
    let last = strips.len() - 1;
    let before = |k: usize| {
        let (lo, hi) = (
            strips[2 * k] as usize,
            strips[(2 * k + 2).min(last)] as usize,
        );
        // SAFETY: even task k is the only one touching strips 2k and 2k + 1 (see `Out`), and
        // this is the first thing it does.
        unsafe { drift.drift(lo, hi, st) }
    };
    strip_passes(
        kernel(ctx.precision),
        inp,
        out,
        nl,
        ctx,
        pool,
        before,
        Drift::NONE,
        Drift::join,
    )
}

/// The two colour passes over the strips, then the far pairs serially; `before(k)` runs at
/// the start of even task `k` (strip 2k), its results joined with `join` from `none`.
#[allow(clippy::too_many_arguments)]
fn strip_passes<D: Copy + Send + Sync>(
    kern: Kernels,
    inp: PairInput,
    out: Out,
    nl: &NeighbourList,
    ctx: &ForceCtx,
    pool: Option<&rayon::ThreadPool>,
    before: impl Fn(usize) -> D + Sync,
    none: D,
    join: impl Fn(D, D) -> D + Sync + Copy,
) -> (OverlapMax, D) {
    let strips = nl.strip_count();
    let mut worst = OverlapMax::default();
    let mut seen = none;
    for colour in 0..2 {
        let run = |k: usize| {
            let d = if colour == 0 { before(k) } else { none };
            let s = 2 * k + colour;
            let (lo, hi) = (nl.strips[s] as usize, nl.strips[s + 1] as usize);
            // SAFETY: see `Out`: this task writes slots of strips s and s + 1 only.
            let (delta, i) = unsafe { (kern.strip)(lo, hi, inp, nl, ctx, out) };
            let w = OverlapMax {
                ratio: delta.max(0.0) * ctx.inv_r_min,
                slot: i,
            };
            (w, d)
        };
        let both = |a: (OverlapMax, D), b: (OverlapMax, D)| (pick(a.0, b.0), join(a.1, b.1));
        let tasks = (strips + 1 - colour) / 2;
        let (w, d) = match pool {
            Some(pool) => pool.install(|| {
                (0..tasks)
                    .into_par_iter()
                    .map(run)
                    .reduce(|| (OverlapMax::default(), none), both)
            }),
            None => (0..tasks)
                .map(run)
                .fold((OverlapMax::default(), none), both),
        };
        worst = pick(worst, w);
        seen = join(seen, d);
    }
    // SAFETY: no other task is running.
    let (d, i) = unsafe { (kern.far)(inp, nl, ctx, out) };
    let far = OverlapMax {
        ratio: d.max(0.0) * ctx.inv_r_min,
        slot: i,
    };
    (pick(worst, far), seen)
}

/// Lanes of the pair loop: four neighbours at a time, so that with AVX2 one vector
/// instruction does the work of four (the per-pair math is ~100 flops with two sqrt and two
/// divisions).
const W: usize = 4;

/// Signature of the strip kernel (generic or AVX2 build of the same source): all pairs of the
/// first partners `lo..hi`, walls and damping of those particles; returns the largest overlap
/// and its slot (first in processing order on ties).
///
/// # Safety
/// No other thread may touch the force/torque slots of the strip of `lo..hi` and the next.
pub type Kernel =
    unsafe fn(usize, usize, PairInput, &NeighbourList, &ForceCtx, Out) -> (f64, usize);

/// Signature of the far-pair kernel: the far pairs in list order, serially; returns the
/// largest overlap and its first partner.
///
/// # Safety
/// No other thread may touch the force/torque arrays meanwhile.
pub type FarKernel = unsafe fn(PairInput, &NeighbourList, &ForceCtx, Out) -> (f64, usize);

/// The strip and far-pair kernels of one build.
#[derive(Clone, Copy)]
pub struct Kernels {
    pub strip: Kernel,
    pub far: FarKernel,
}

/// The kernels for this CPU and precision. For either precision both builds execute the same
/// IEEE operations in the same order (no fused multiply-add: Rust never contracts), so
/// results are bitwise identical; so do both shapes of the AVX2 f64 kernel
/// ([`cpu_shape::kernel_shape`](super::cpu_shape::kernel_shape) picks the one for the CPU).
pub fn kernel(precision: PairPrecision) -> Kernels {
    kernel_shaped(precision, super::cpu_shape::kernel_shape())
}

/// [`kernel`] with the AVX2 f64 kernel in a given shape (the f32 one has one shape).
pub fn kernel_shaped(precision: PairPrecision, shape: super::cpu_shape::KernelShape) -> Kernels {
    #[cfg(target_arch = "x86_64")]
    {
        use super::cpu_shape::KernelShape;
        use super::forces_avx2::{far_pairs_avx2, strip_avx2};
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY (each closure): AVX2 support was checked at run time just above; the
            // caller keeps the slot-range promise of `Kernel` / `FarKernel`.
            return match (precision, shape) {
                (PairPrecision::F64, KernelShape::Wide) => Kernels {
                    strip: |lo, hi, inp, nl, c, out| unsafe {
                        strip_avx2::<false, false>(lo, hi, inp, nl, c, out)
                    },
                    far: |inp, nl, c, out| unsafe {
                        far_pairs_avx2::<false, false>(inp, nl, c, out)
                    },
                },
                (PairPrecision::F64, KernelShape::Halves) => Kernels {
                    strip: |lo, hi, inp, nl, c, out| unsafe {
                        strip_avx2::<false, true>(lo, hi, inp, nl, c, out)
                    },
                    far: |inp, nl, c, out| unsafe {
                        far_pairs_avx2::<false, true>(inp, nl, c, out)
                    },
                },
                (PairPrecision::F32, _) => Kernels {
                    strip: |lo, hi, inp, nl, c, out| unsafe {
                        strip_avx2::<true, false>(lo, hi, inp, nl, c, out)
                    },
                    far: |inp, nl, c, out| unsafe {
                        far_pairs_avx2::<true, false>(inp, nl, c, out)
                    },
                },
            };
        }
    }
    let _ = shape;
    portable_kernel(precision)
}

/// The portable build of the kernels.
pub fn portable_kernel(precision: PairPrecision) -> Kernels {
    match precision {
        PairPrecision::F64 => Kernels {
            strip: strip_body::<false>,
            far: far_pairs::<false>,
        },
        PairPrecision::F32 => Kernels {
            strip: strip_body::<true>,
            far: far_pairs::<true>,
        },
    }
}

/// What the law gives for one pair: the force `f` on the first partner `i` (the second gets
/// −f), the torques on `i` and `j`, and the signed overlap δ.
struct PairOut {
    f: Vector,
    ti: Vector,
    tj: Vector,
    delta: f64,
}

/// The inputs of the law for one pair: `d` = x_i − x_j (image shift applied), the
/// velocities, spins and radii.
struct PairIn {
    d: [f64; 3],
    vi: [f64; 3],
    vj: [f64; 3],
    wi: [f64; 3],
    wj: [f64; 3],
    ri: f64,
    rj: f64,
}

/// The float type the law runs in: f64 (the reference) or f32 ([`PairPrecision::F32`]).
trait Real:
    Copy
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Div<Output = Self>
    + std::ops::Neg<Output = Self>
    + PartialOrd
{
    const ZERO: Self;
    const HALF: Self;
    fn of(x: f64) -> Self;
    fn to_f64(self) -> f64;
    fn sqrt(self) -> Self;
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    const HALF: Self = 0.5;
    #[inline(always)]
    fn of(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    const HALF: Self = 0.5;
    /// Rounded to nearest, as `_mm256_cvtpd_ps`.
    #[inline(always)]
    fn of(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f32::sqrt(self)
    }
}

/// max/min as one vector instruction (`f64::max` also handles NaN, which costs a compare and a
/// blend per call; a NaN state is caught by the integrator's finiteness check anyway):
/// exactly `max_pd`/`min_pd` (and `_ps`).
#[inline(always)]
fn fmax<T: Real>(a: T, b: T) -> T {
    if a > b {
        a
    } else {
        b
    }
}

#[inline(always)]
fn fmin<T: Real>(a: T, b: T) -> T {
    if a < b {
        a
    } else {
        b
    }
}

/// The law for one pair in `T`, on the relative quantities in `T`: `d` = x_i − x_j, `v0` =
/// v_i − v_j, the spins and radii, and the overlap as `delta(dist)`. With `c = n × f` (n from
/// j towards i) and `h = δ⁺/2`, the torques are `−(r_i − h)·c` on i and `−(r_j − h)·c` on j
/// (lever arms to the middle of the overlap lens). Branch-free: a listed pair that does not
/// touch (δ < 0) gives Fn = 0 and hence exactly zero force and torques. The AVX2 kernels run
/// these operations in this order on four f64 or eight f32 lanes.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn law_in<T: Real>(
    [dx, dy, dz]: [T; 3],
    [v0x, v0y, v0z]: [T; 3],
    wi: [T; 3],
    wj: [T; 3],
    ri: T,
    rj: T,
    delta: impl Fn(T) -> T,
    pp: &PairParams,
    xg: T,
) -> PairOut {
    let (k, gn, mu, v_reg) = (T::of(pp.k), T::of(pp.gn), T::of(pp.mu), T::of(pp.v_reg));
    let dist = (dx * dx + dy * dy + dz * dz).sqrt();
    let inv = T::of(1.0) / dist;
    let (nx, ny, nz) = (dx * inv, dy * inv, dz * inv); // from j towards i
    let delta = delta(dist);
    let dp = fmax(delta, T::ZERO);
    let h = T::HALF * dp;
    let ai = ri - h;
    let aj = rj - h;
    // contact-point velocity of i minus that of j: vi − vj − (ai ωi + aj ωj) × n
    let sx = ai * wi[0] + aj * wj[0];
    let sy = ai * wi[1] + aj * wj[1];
    let sz = ai * wi[2] + aj * wj[2];
    let vx = v0x - (sy * nz - sz * ny);
    let vy = v0y - (sz * nx - sx * nz);
    let vz = v0z - (sx * ny - sy * nx);
    let vn = vx * nx + vy * ny + vz * nz;
    let (tx, ty, tz) = (vx - vn * nx, vy - vn * ny, vz - vn * nz);
    let vt2 = tx * tx + ty * ty + tz * tz;
    let sq = dp.sqrt();
    let fnm = fmax(sq * (k * dp - gn * vn), T::ZERO);
    let c = fmin(mu * fnm / fmax(vt2.sqrt(), v_reg), xg * sq);
    let (fx, fy, fz) = (-c * tx, -c * ty, -c * tz);
    let (cx, cy, cz) = (ny * fz - nz * fy, nz * fx - nx * fz, nx * fy - ny * fx);
    let v = |x: T, y: T, z: T| Vector::new(x.to_f64(), y.to_f64(), z.to_f64());
    let (mai, maj) = (-ai, -aj);
    PairOut {
        f: v(fnm * nx + fx, fnm * ny + fy, fnm * nz + fz),
        ti: v(mai * cx, mai * cy, mai * cz),
        tj: v(maj * cx, maj * cy, maj * cz),
        delta: delta.to_f64(),
    }
}

/// The law for one pair in f64: δ = r_i + r_j − d.
#[inline(always)]
fn pair_law(q: &PairIn, pp: &PairParams, xg: f64) -> PairOut {
    let v0 = [0, 1, 2].map(|c| q.vi[c] - q.vj[c]);
    let (ri, rj) = (q.ri, q.rj);
    let delta = |dist| ri + rj - dist;
    law_in(q.d, v0, q.wi, q.wj, ri, rj, delta, pp, xg)
}

/// The law for one pair in f32 ([`PairPrecision::F32`]): d, R² − d² and v_i − v_j formed in
/// f64 and rounded, the rest in f32, δ = (R² − d²)/(R + d) (the AVX2 f32 kernel's order).
#[inline(always)]
fn pair_law_f32(q: &PairIn, pp: &PairParams, xg: f64) -> PairOut {
    let d = q.d;
    let rr = q.ri + q.rj;
    let qd = f32::of(rr * rr - (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]));
    let v0 = [0, 1, 2].map(|c| f32::of(q.vi[c] - q.vj[c]));
    let (ri, rj) = (f32::of(q.ri), f32::of(q.rj));
    let delta = |dist| qd / ((ri + rj) + dist);
    let f = |v: [f64; 3]| v.map(f32::of);
    law_in(f(d), v0, f(q.wi), f(q.wj), ri, rj, delta, pp, xg_f32(xg))
}

/// The friction cap slope in f32: [`ramp_slope`]'s "no cap" (f64::MAX) would round to ∞,
/// and ∞·0 is NaN for a pair that does not touch.
#[inline(always)]
pub(super) fn xg_f32(xg: f64) -> f32 {
    xg.min(f32::MAX as f64) as f32
}

/// Friction cap slope of the `linear_nohistory` ramp (∞ = pure regularised Coulomb).
/// (f64::MAX, not ∞: a non-touching pair has √δ = 0, and ∞·0 would be NaN.)
pub(super) fn ramp_slope(pp: &PairParams) -> f64 {
    if pp.x_gt > 0.0 {
        pp.x_gt * pp.gn
    } else {
        f64::MAX
    }
}

#[inline(always)]
fn arr(v: Vector) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Strip kernel body: the strip's pairs in list order, four at a time (padding lanes past the
/// end pair slot 0 with itself through the far-away shift and contribute exact zeros), each
/// pair's force added to `i` and — unless the entry is one-sided — its reaction subtracted
/// from `j`, lane by lane; then walls and damping of each `i` in slot order.
unsafe fn strip_body<const F32: bool>(
    lo: usize,
    hi: usize,
    inp: PairInput,
    nl: &NeighbourList,
    ctx: &ForceCtx,
    out: Out,
) -> (f64, usize) {
    let xg = ramp_slope(&ctx.pp);
    let mut worst = (f64::NEG_INFINITY, 0usize);
    let pad = FAR_SHIFT << SLOT_BITS;
    let (k0, k1) = (nl.start[lo] as usize, nl.start[hi] as usize);
    for (ec, ic) in nl.entries[k0..k1]
        .chunks(W)
        .zip(nl.pair_i[k0..k1].chunks(W))
    {
        // (element-wise, not copy_from_slice: that became a memcpy call that spilled every
        // accumulator register around it)
        let e4: [u32; W] = std::array::from_fn(|l| ec.get(l).copied().unwrap_or(pad));
        let i: [usize; W] = std::array::from_fn(|l| ic.get(l).copied().unwrap_or(0) as usize);
        let j: [usize; W] = std::array::from_fn(|l| (e4[l] & SLOT_MASK) as usize);
        // gather into lane arrays first, then one branch-free loop over the lanes: that is
        // the shape LLVM turns into 4-wide vector code (with the gathers inside the lane loop
        // it stayed scalar: measured 2.5× slower)
        let sh: [Vector; W] = std::array::from_fn(|l| ctx.shifts[(e4[l] >> SLOT_BITS) as usize]);
        let pi: [Vector; W] = std::array::from_fn(|l| inp.pos(i[l]));
        let pj: [Vector; W] = std::array::from_fn(|l| inp.pos(j[l]));
        let vvi: [Vector; W] = std::array::from_fn(|l| inp.vel(i[l]));
        let vvj: [Vector; W] = std::array::from_fn(|l| inp.vel(j[l]));
        let wwi: [Vector; W] = std::array::from_fn(|l| inp.omega(i[l]));
        let wwj: [Vector; W] = std::array::from_fn(|l| inp.omega(j[l]));
        let ri: [f64; W] = std::array::from_fn(|l| inp.radius(i[l]));
        let rj: [f64; W] = std::array::from_fn(|l| inp.radius(j[l]));
        let d: [[f64; W]; 3] =
            std::array::from_fn(|c| std::array::from_fn(|l| pi[l][c] - sh[l][c] - pj[l][c]));
        let lanes = |v: &[Vector; W]| -> [[f64; W]; 3] {
            std::array::from_fn(|c| std::array::from_fn(|l| v[l][c]))
        };
        let (vi, vj, wi, wj) = (lanes(&vvi), lanes(&vvj), lanes(&wwi), lanes(&wwj));
        let law = if F32 { pair_law_f32 } else { pair_law };
        let res: [PairOut; W] = std::array::from_fn(|l| {
            let lane = |v: &[[f64; W]; 3]| [v[0][l], v[1][l], v[2][l]];
            let q = PairIn {
                d: lane(&d),
                vi: lane(&vi),
                vj: lane(&vj),
                wi: lane(&wi),
                wj: lane(&wj),
                ri: ri[l],
                rj: rj[l],
            };
            law(&q, &ctx.pp, xg)
        });
        for l in 0..ec.len() {
            let q = &res[l];
            out.add(i[l], q.f, q.ti);
            if e4[l] & ONE_SIDED == 0 {
                out.add(j[l], -q.f, q.tj);
            }
            if q.delta > worst.0 {
                worst = (q.delta, i[l]);
            }
        }
    }
    wall_and_damping(lo, hi, inp, ctx, out, worst)
}

/// Walls and global damping of the particles `lo..hi`, in slot order, after their pairs;
/// `worst` is the largest overlap so far, returned updated.
///
/// # Safety
/// As for the strip kernel: no other thread touches these slots meanwhile.
#[inline(always)]
pub(super) unsafe fn wall_and_damping(
    lo: usize,
    hi: usize,
    inp: PairInput,
    ctx: &ForceCtx,
    out: Out,
    mut worst: (f64, usize),
) -> (f64, usize) {
    let damped = ctx.damping > 0.0;
    for i in lo..hi {
        let (xi, ri) = (inp.pos(i), inp.radius(i));
        // most particles touch no wall: skip them before anything else is loaded (adding the
        // zero force changes no bit: the sums start at +0.0, and IEEE addition turns +0.0
        // into −0.0 only by adding −0.0 to −0.0)
        if !damped && !ctx.container.near_wall(xi, ri) {
            continue;
        }
        let (v, w) = (inp.vel(i), inp.omega(i));
        let (mut f, mut t) = (Vector::ZERO, Vector::ZERO);
        let mut wd = f64::NEG_INFINITY;
        ctx.container.for_each_wall_contact(xi, ri, |_, dw, n| {
            let (fw, tw) = wall_contact(dw, n, ri, v, w, &ctx.pw);
            f += fw;
            t += tw;
            wd = wd.max(dw);
        });
        if wd > worst.0 {
            worst = (wd, i);
        }
        if damped {
            f -= ctx.damping / inp.inv_mass(i) * v;
        }
        out.add(i, f, t);
    }
    worst
}

/// The far pairs, serially in list order (scalar law, same operations as the lanes): the
/// portable [`FarKernel`].
///
/// # Safety
/// No other thread may touch the force/torque arrays meanwhile.
unsafe fn far_pairs<const F32: bool>(
    inp: PairInput,
    nl: &NeighbourList,
    ctx: &ForceCtx,
    out: Out,
) -> (f64, usize) {
    let pp = &ctx.pp;
    let xg = ramp_slope(pp);
    let law = if F32 { pair_law_f32 } else { pair_law };
    let mut worst = (f64::NEG_INFINITY, 0usize);
    for (&i, &e) in nl.far_i.iter().zip(&nl.far_e) {
        let (i, j) = (i as usize, (e & SLOT_MASK) as usize);
        let sh = ctx.shifts[(e >> SLOT_BITS) as usize];
        let q = law(
            &PairIn {
                d: arr(inp.pos(i) - sh - inp.pos(j)),
                vi: arr(inp.vel(i)),
                vj: arr(inp.vel(j)),
                wi: arr(inp.omega(i)),
                wj: arr(inp.omega(j)),
                ri: inp.radius(i),
                rj: inp.radius(j),
            },
            pp,
            xg,
        );
        out.add(i, q.f, q.ti);
        out.add(j, -q.f, q.tj);
        if q.delta > worst.0 {
            worst = (q.delta, i);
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

    /// The reference bed with every grain moving and spinning a little (so friction and the
    /// spin terms are exercised), and its world.
    fn stirred_reference() -> crate::medium::dem::DemWorld {
        let bed = reference_bed().unwrap();
        let mut states = bed.states.clone();
        for (k, s) in states.iter_mut().enumerate() {
            s.vel = Vector::new(1e-3 * (k % 7) as f64, -2e-3 * (k % 3) as f64, 1e-3);
            s.omega = Vector::new(0.1, -0.2 * (k % 5) as f64, 0.05);
        }
        crate::medium::dem::DemWorld::new(bed.spec().dem_config(1), &states).unwrap()
    }

    fn bits(v: &[Acc]) -> Vec<u64> {
        v.iter()
            .flat_map(|x| [x.x, x.y, x.z])
            .map(f64::to_bits)
            .collect()
    }

    /// The AVX2 build of the kernel must agree bitwise with the portable one, in either
    /// precision and either shape, so results do not depend on the CPU either.
    #[test]
    fn dispatched_kernel_matches_portable_kernel_bitwise() {
        use crate::medium::dem::cpu_shape::KernelShape;
        let w = stirred_reference();
        let nl = w.force_list();
        assert!(nl.strip_count() > 4, "{} strips", nl.strip_count());
        assert!(!nl.far_e.is_empty(), "periodic bed has wrapping pairs");
        let cases = [
            (PairPrecision::F64, KernelShape::Wide),
            (PairPrecision::F64, KernelShape::Halves),
            (PairPrecision::F32, KernelShape::Wide),
        ];
        for (precision, shape) in cases {
            let mut ctx = crate::medium::dem::ctx_of(w.config(), 0.003);
            ctx.precision = precision;
            let mut a = w.particles().clone();
            let mut b = a.clone();
            let kern = kernel_shaped(precision, shape);
            let wa = compute_with(kern, &mut a, nl, &ctx, None, false);
            let wb = compute_with(portable_kernel(precision), &mut b, nl, &ctx, None, false);
            assert_eq!(
                wa.ratio.to_bits(),
                wb.ratio.to_bits(),
                "{precision:?} {shape:?}"
            );
            assert_eq!(wa.slot, wb.slot, "{precision:?} {shape:?}");
            assert_eq!(bits(&a.force), bits(&b.force), "{precision:?} {shape:?}");
            assert_eq!(bits(&a.torque), bits(&b.torque), "{precision:?} {shape:?}");
            assert!(a.force.iter().filter(|f| f.vec().length() > 0.0).count() > a.len() / 2);
        }
    }

    /// The f32 law gives the f64 law's force and torques to within f32 rounding, pair by
    /// pair over the stirred bed's close list: for every touching pair |f₃₂ − f₆₄| ≤ 1e-5 |f₆₄|
    /// and |τ₃₂ − τ₆₄| ≤ 1e-5 r |f₆₄| (the torque against the largest a pair's force can
    /// exert: the torque is the friction part alone, so relative to itself its error grows
    /// without bound as the slip vanishes). Why 1e-5: δ = (R² − d²)/(R + d) keeps a relative
    /// error ≈ 1e-7 however small the overlap, and the normal, √δ and the friction add a few
    /// f32 ulps (6e-8 each), so a correct f32 law stays near 1e-6; a law that formed
    /// δ = R − d in f32 (an absolute error ≈ 4e-10 m, against the smallest overlaps of this
    /// bed) fails it: 1.3e-2, tried.
    #[test]
    fn f32_law_agrees_with_f64_law_pair_by_pair() {
        let w = stirred_reference();
        let ctx = crate::medium::dem::ctx_of(w.config(), 0.003);
        let (p, nl) = (w.particles(), w.force_list());
        let xg = ramp_slope(&ctx.pp);
        let (mut touching, mut worst_f, mut worst_t) = (0, 0.0f64, 0.0f64);
        for (&i, &e) in nl.pair_i.iter().zip(&nl.entries) {
            let (i, j) = (i as usize, (e & SLOT_MASK) as usize);
            let sh = ctx.shifts[(e >> SLOT_BITS) as usize];
            let q = PairIn {
                d: arr(p.pos[i] - sh - p.pos[j]),
                vi: arr(p.vel[i]),
                vj: arr(p.vel[j]),
                wi: arr(p.omega[i]),
                wj: arr(p.omega[j]),
                ri: p.radius[i],
                rj: p.radius[j],
            };
            let (a, b) = (pair_law(&q, &ctx.pp, xg), pair_law_f32(&q, &ctx.pp, xg));
            if a.delta <= 0.0 {
                assert_eq!(b.f, Vector::ZERO, "a pair that does not touch has no force");
                continue;
            }
            touching += 1;
            let rel = |x: Vector, y: Vector| (x - y).length() / y.length();
            worst_f = worst_f.max(rel(b.f, a.f));
            let arm = q.ri.max(q.rj) * a.f.length();
            let dt = (b.ti - a.ti).length().max((b.tj - a.tj).length());
            worst_t = worst_t.max(dt / arm);
        }
        eprintln!("f32 against f64, {touching} pairs: worst {worst_f:.2e} (force), {worst_t:.2e} (torque)");
        assert!(touching > p.len(), "{touching} touching pairs");
        assert!(worst_f < 1e-5, "force {worst_f:e}");
        assert!(worst_t < 1e-5, "torque {worst_t:e}");
        assert!(worst_f > 0.0, "the f32 law differs from the f64 one");
    }

    /// Newton's third law: the contact forces sum to zero up to rounding, so only walls
    /// (here: the floor) and nothing else exert a net force on the bed; in f32 as in f64,
    /// because the reaction is the exact negative of the f64 force added to the partner.
    #[test]
    fn contact_forces_cancel_in_pairs() {
        let bed = reference_bed().unwrap();
        let w = crate::medium::dem::DemWorld::new(bed.spec().dem_config(1), &bed.states).unwrap();
        for precision in [PairPrecision::F64, PairPrecision::F32] {
            let mut p = w.particles().clone();
            let mut ctx = crate::medium::dem::ctx_of(w.config(), 0.003);
            ctx.precision = precision;
            compute(&mut p, w.force_list(), &ctx, None, false);
            let total: Vector = p.force.iter().map(|f| f.vec()).sum();
            let floor = wall_reactions(&p, &ctx)[0];
            let scale: f64 = p.force.iter().map(|f| f.vec().length()).sum();
            // rounding of the f64 sums: ~1e5 terms of relative size 1e-16 each
            assert!(
                (total - floor).length() < 1e-12 * scale,
                "{precision:?}: {total} vs floor {floor}"
            );
        }
    }
}
