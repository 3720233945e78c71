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
//!
//! The pass over a slot range ([`DriftArrays::drift`]) is also what the fused drift and force
//! pass (`forces::compute_fused`) runs at the start of each even strip task; [`kick_drift`]
//! runs it over fixed chunks. The result is the same bits for any split into ranges.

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

/// The step constants of the drift pass.
#[derive(Clone, Copy, Debug)]
pub struct DriftStep {
    pub dt: f64,
    /// Gravity (an acceleration).
    pub g: Vector,
    /// The previous step's second half kick is still to be done (in the same pass).
    pub owed: bool,
}

impl Drift {
    /// Nothing seen (the identity of [`join`](Self::join)).
    pub const NONE: Drift = Drift {
        d2: 0.0,
        vmax2: 0.0,
        vmax2_unmarked: 0.0,
        bad: None,
    };

    /// What two disjoint slot ranges saw together (maxima, and the first bad slot: the same
    /// whatever the split into ranges).
    pub fn join(a: Drift, b: Drift) -> Drift {
        Drift {
            d2: a.d2.max(b.d2),
            vmax2: a.vmax2.max(b.vmax2),
            vmax2_unmarked: a.vmax2_unmarked.max(b.vmax2_unmarked),
            bad: match (a.bad, b.bad) {
                (Some(x), Some(y)) => Some(x.min(y)),
                (x, y) => x.or(y),
            },
        }
    }
}

/// The arrays the drift pass reads and writes, as raw pointers, so that tasks can drift
/// disjoint slot ranges while others read other ranges of the same arrays (the fused drift
/// and force pass, `forces::compute_fused`).
#[derive(Clone, Copy)]
pub struct DriftArrays<'a> {
    pos: *mut Vector,
    vel: *mut Vector,
    omega: *mut Vector,
    force: *mut Acc,
    torque: *mut Acc,
    inv_mass: *const f64,
    inv_inertia: *const f64,
    x_ref: &'a [Vector],
    fast: &'a [bool],
}
// SAFETY: tasks write only the disjoint slot ranges they are given (see `drift`).
unsafe impl Send for DriftArrays<'_> {}
unsafe impl Sync for DriftArrays<'_> {}

impl<'a> DriftArrays<'a> {
    /// Views of `p`'s arrays for the active slots `0..fast.len()`; displacements are measured
    /// from `x_ref`, and `fast` marks the particles whose speed the close list's budget
    /// ignores (close_list.rs). Until the views are last used, `p` may be accessed only
    /// through pointers taken from its vectors with `as_ptr`/`as_mut_ptr` (which create no
    /// references to the elements), and `p`'s vectors must not be resized.
    pub fn new(p: &mut Particles, x_ref: &'a [Vector], fast: &'a [bool]) -> Self {
        let n = fast.len();
        assert!(
            n <= p.len() && n <= x_ref.len(),
            "active slots beyond the arrays"
        );
        DriftArrays {
            pos: p.pos.as_mut_ptr(),
            vel: p.vel.as_mut_ptr(),
            omega: p.omega.as_mut_ptr(),
            force: p.force.as_mut_ptr(),
            torque: p.torque.as_mut_ptr(),
            inv_mass: p.inv_mass.as_ptr(),
            inv_inertia: p.inv_inertia.as_ptr(),
            x_ref,
            fast,
        }
    }

    /// Half kick(s) and drift of slots `lo..hi`, clearing their force and torque once read.
    ///
    /// # Safety
    /// The particles given to [`new`](Self::new) are still alive, unresized and accessed as
    /// it says, and no other thread reads or writes the state of slots `lo..hi` meanwhile
    /// (`lo <= hi <= fast.len()` is checked).
    pub unsafe fn drift(&self, lo: usize, hi: usize, st: &DriftStep) -> Drift {
        self.drift_shaped(lo, hi, st, super::cpu_shape::kernel_shape())
    }

    /// [`drift`](Self::drift) with the AVX2 build's loads and stores in a given shape
    /// (`cpu_shape`; the same bits either way).
    ///
    /// # Safety
    /// As for [`drift`](Self::drift).
    pub unsafe fn drift_shaped(
        &self,
        lo: usize,
        hi: usize,
        st: &DriftStep,
        shape: super::cpu_shape::KernelShape,
    ) -> Drift {
        assert!(lo <= hi && hi <= self.fast.len());
        let n = hi - lo;
        let s = State {
            x: std::slice::from_raw_parts_mut(self.pos.add(lo), n),
            v: std::slice::from_raw_parts_mut(self.vel.add(lo), n),
            w: std::slice::from_raw_parts_mut(self.omega.add(lo), n),
            f: std::slice::from_raw_parts_mut(self.force.add(lo), n),
            t: std::slice::from_raw_parts_mut(self.torque.add(lo), n),
        };
        let c = Consts {
            im: std::slice::from_raw_parts(self.inv_mass.add(lo), n),
            ii: std::slice::from_raw_parts(self.inv_inertia.add(lo), n),
            xr: &self.x_ref[lo..hi],
            fk: &self.fast[lo..hi],
        };
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                use super::cpu_shape::KernelShape::{Halves, Wide};
                use super::integrate_avx2::drift_avx2;
                // SAFETY: AVX2 support was checked just above.
                return match (st.owed, shape) {
                    (true, Wide) => drift_avx2::<true, false>(s, c, lo, st),
                    (false, Wide) => drift_avx2::<false, false>(s, c, lo, st),
                    (true, Halves) => drift_avx2::<true, true>(s, c, lo, st),
                    (false, Halves) => drift_avx2::<false, true>(s, c, lo, st),
                };
            }
        }
        drift_slice_any(s, c, lo, st)
    }
}

/// The state slices of a drift range, which the pass writes: positions, velocities, angular
/// velocities, forces and torques (the last two cleared).
pub(super) struct State<'a> {
    pub(super) x: &'a mut [Vector],
    pub(super) v: &'a mut [Vector],
    pub(super) w: &'a mut [Vector],
    pub(super) f: &'a mut [Acc],
    pub(super) t: &'a mut [Acc],
}

impl State<'_> {
    /// The slots from `k` on.
    pub(super) fn tail(&mut self, k: usize) -> State<'_> {
        State {
            x: &mut self.x[k..],
            v: &mut self.v[k..],
            w: &mut self.w[k..],
            f: &mut self.f[k..],
            t: &mut self.t[k..],
        }
    }
}

/// The first index whose position, velocity or angular velocity is not finite, searched
/// after a drift range's finiteness sum came out non-finite (none when only a square
/// overflowed: the speed check reports that).
pub(super) fn first_non_finite(x: &[Vector], v: &[Vector], w: &[Vector]) -> Option<usize> {
    (0..x.len()).find(|&k| !(v[k].is_finite() && w[k].is_finite() && x[k].is_finite()))
}

/// The read-only per-particle inputs of a drift range: inverse masses and inertias, the
/// positions at the last rebuild, the fast marks.
#[derive(Clone, Copy)]
pub(super) struct Consts<'a> {
    pub(super) im: &'a [f64],
    pub(super) ii: &'a [f64],
    pub(super) xr: &'a [Vector],
    pub(super) fk: &'a [bool],
}

impl<'a> Consts<'a> {
    /// The slots from `k` on.
    pub(super) fn tail(&self, k: usize) -> Consts<'a> {
        Consts {
            im: &self.im[k..],
            ii: &self.ii[k..],
            xr: &self.xr[k..],
            fk: &self.fk[k..],
        }
    }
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
    let arrays = DriftArrays::new(p, x_ref, fast);
    let st = DriftStep { dt, g, owed };
    // SAFETY: each chunk is drifted by one task, and nothing else runs meanwhile.
    let chunk = |c: usize| unsafe { arrays.drift(c * CHUNK, ((c + 1) * CHUNK).min(active), &st) };
    let chunks = active.div_ceil(CHUNK);
    match pool {
        Some(pool) => pool.install(|| {
            (0..chunks)
                .into_par_iter()
                .map(chunk)
                .reduce(|| Drift::NONE, Drift::join)
        }),
        None => (0..chunks).map(chunk).fold(Drift::NONE, Drift::join),
    }
}

/// [`drift_slice`] for either value of the owed kick.
#[inline(always)]
fn drift_slice_any(s: State, c: Consts, lo: usize, st: &DriftStep) -> Drift {
    if st.owed {
        drift_slice::<true>(s, c, lo, st)
    } else {
        drift_slice::<false>(s, c, lo, st)
    }
}

/// The pass over one slot range (slots `lo..lo + s.x.len()`), portable build (the AVX2 one
/// is integrate_avx2.rs).
#[inline(always)]
pub(super) fn drift_slice<const OWED: bool>(
    s: State,
    c: Consts,
    lo: usize,
    st: &DriftStep,
) -> Drift {
    let State {
        x: xc,
        v: vc,
        w: wc,
        f: fc,
        t: tc,
    } = s;
    let (dt, g) = (st.dt, st.g);
    let h = 0.5 * dt;
    let (mut d2, mut vmax2, mut vmax2_unmarked) = (0.0f64, 0.0f64, 0.0f64);
    // NaN/inf anywhere in v, ω or x makes this sum non-finite (x enters times 0: 0 when
    // finite, NaN otherwise); branch-free, so the loop vectorises; the rare bad range is
    // searched afterwards
    let mut acc = 0.0f64;
    // (equal lengths, so no bounds check per particle)
    let n = xc.len();
    let (vc, wc, fc, tc) = (&mut vc[..n], &mut wc[..n], &mut fc[..n], &mut tc[..n]);
    let (im, ii, xr, fk) = (&c.im[..n], &c.ii[..n], &c.xr[..n], &c.fk[..n]);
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
        first_non_finite(xc, vc, wc).map(|k| lo + k)
    };
    Drift {
        d2,
        vmax2,
        vmax2_unmarked,
        bad,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::medium::dem::particles::SplitMix64;

    /// Random state for `n` slots (forces and torques too), every third particle marked fast.
    fn random(n: usize, seed: u64) -> (Particles, Vec<Vector>, Vec<bool>) {
        use crate::medium::dem::ParticleState;
        let mut rng = SplitMix64::new(seed);
        let mut v =
            |a: f64| Vector::new(rng.uniform(-a, a), rng.uniform(-a, a), rng.uniform(-a, a));
        let states: Vec<ParticleState> = (0..n)
            .map(|s| ParticleState {
                pos: v(0.1),
                // (the marked ones faster, so that the unmarked maximum differs)
                vel: if s % 3 == 1 { v(1.0) } else { v(0.3) },
                omega: v(20.0),
                radius: 3e-3 * (1.0 + 0.001 * s as f64),
                density: 1000.0,
            })
            .collect();
        let mut p = Particles::from_states(&states).unwrap();
        for s in 0..n {
            p.force[s] = Acc::from(v(1e-2));
            p.torque[s] = Acc::from(v(1e-5));
        }
        let x_ref = (0..n).map(|s| p.pos[s] + v(1e-4)).collect();
        let fast = (0..n).map(|s| s % 3 == 1).collect();
        (p, x_ref, fast)
    }

    fn bits(p: &Particles) -> Vec<u64> {
        let n = p.len();
        (0..n)
            .flat_map(|s| {
                [
                    p.pos[s],
                    p.vel[s],
                    p.omega[s],
                    p.force[s].vec(),
                    p.torque[s].vec(),
                ]
                .into_iter()
                .flat_map(|v| v.to_array())
            })
            .map(f64::to_bits)
            .collect()
    }

    /// The dispatched drift (AVX2 on such a CPU) gives bitwise the state and the report of the
    /// portable loop, owed kick or not, with a tail of 3 slots past the groups of four, and
    /// finds the same first non-finite slot.
    #[test]
    fn dispatched_drift_matches_portable_drift_bitwise() {
        use crate::medium::dem::cpu_shape::KernelShape;
        let n = 4 * 25 + 3;
        for (owed, shape) in [false, true]
            .into_iter()
            .flat_map(|o| [(o, KernelShape::Wide), (o, KernelShape::Halves)])
        {
            for bad in [None, Some(57), Some(101)] {
                let (mut a, x_ref, fast) = random(n, 3);
                if let Some(s) = bad {
                    a.vel[s].y = f64::NAN;
                }
                let mut b = a.clone();
                let st = DriftStep {
                    dt: 4e-5,
                    g: Vector::new(0.0, 0.0, -9.81),
                    owed,
                };
                // SAFETY: one thread, the whole range.
                let da = unsafe {
                    DriftArrays::new(&mut a, &x_ref, &fast).drift_shaped(0, n, &st, shape)
                };
                let mut bv = b.clone();
                let c = Consts {
                    im: &b.inv_mass,
                    ii: &b.inv_inertia,
                    xr: &x_ref,
                    fk: &fast,
                };
                let sb = State {
                    x: &mut bv.pos,
                    v: &mut bv.vel,
                    w: &mut bv.omega,
                    f: &mut bv.force,
                    t: &mut bv.torque,
                };
                let db = drift_slice_any(sb, c, 0, &st);
                b = bv;
                assert_eq!(bits(&a), bits(&b), "owed {owed}, {shape:?}, bad {bad:?}");
                assert_eq!(da.bad, bad);
                assert_eq!(db.bad, bad);
                if bad.is_none() {
                    for (x, y) in [
                        (da.d2, db.d2),
                        (da.vmax2, db.vmax2),
                        (da.vmax2_unmarked, db.vmax2_unmarked),
                    ] {
                        assert_eq!(x.to_bits(), y.to_bits());
                    }
                    assert!(da.vmax2_unmarked < da.vmax2, "the marks are seen");
                }
            }
        }
    }
}
