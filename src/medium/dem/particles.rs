//! Particle state as a structure of arrays (f64 throughout: physics.md §2 shows f32 cannot
//! resolve a step of v·dt ≈ 1e-7 m at positions near 0.5 m), plus the seeded size
//! distributions and the small deterministic RNG the bed builder uses.

use crate::error::{Error, Result};
use crate::math::Vector;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// All particles. Slot order changes at neighbour-list rebuilds (sorted by grid cell for
/// memory locality); `id[slot]` is the stable particle id and `slot_of[id]` its inverse.
#[derive(Clone, Debug, Default)]
pub struct Particles {
    pub pos: Vec<Vector>,
    pub vel: Vec<Vector>,
    pub omega: Vec<Vector>,
    /// Contact and external force and torque, padded to 32 bytes (see [`Acc`]).
    pub force: Vec<Acc>,
    pub torque: Vec<Acc>,
    pub radius: Vec<f64>,
    pub density: Vec<f64>,
    pub inv_mass: Vec<f64>,
    /// 1/I with I = 2/5·m·r² (solid sphere).
    pub inv_inertia: Vec<f64>,
    pub id: Vec<u32>,
    pub slot_of: Vec<u32>,
    /// Frozen by the active region (see `activity.rs`): at rest, not integrated, its forces
    /// not computed. Right after a neighbour rebuild the frozen slots are the last ones.
    pub frozen: Vec<bool>,
}

/// A force or torque sum: (x, y, z) padded to 32 bytes, so that the pair kernel adds a
/// contribution with one aligned 256-bit load, add and store (for three components it took
/// two loads, two adds and two stores). The padding stays zero.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
pub struct Acc {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pad: f64,
}

impl Acc {
    pub const ZERO: Acc = Acc {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        pad: 0.0,
    };

    #[inline(always)]
    pub fn vec(self) -> Vector {
        Vector::new(self.x, self.y, self.z)
    }
}

impl From<Vector> for Acc {
    #[inline(always)]
    fn from(v: Vector) -> Acc {
        Acc {
            x: v.x,
            y: v.y,
            z: v.z,
            pad: 0.0,
        }
    }
}

/// Component by component, like `Vector += Vector`.
impl std::ops::AddAssign<Vector> for Acc {
    #[inline(always)]
    fn add_assign(&mut self, v: Vector) {
        self.x += v.x;
        self.y += v.y;
        self.z += v.z;
    }
}

/// One particle's state, in id order, as stored in bed files.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleState {
    pub pos: Vector,
    pub vel: Vector,
    pub omega: Vector,
    pub radius: f64,
    pub density: f64,
}

impl Particles {
    pub fn len(&self) -> usize {
        self.pos.len()
    }
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Builds the arrays from states given in id order (id = index).
    pub fn from_states(states: &[ParticleState]) -> Result<Self> {
        if states.len() >= (1 << 27) {
            return Err(Error::input(format!(
                "{} particles exceed the limit of 2^27 (neighbour lists pack ids in 27 bits)",
                states.len()
            )));
        }
        let mut p = Particles::default();
        for (i, s) in states.iter().enumerate() {
            let finite = [s.pos, s.vel, s.omega].iter().all(|v| v.is_finite());
            if !(finite && s.radius > 0.0 && s.density > 0.0 && s.radius.is_finite()) {
                return Err(Error::input(format!(
                    "particle {i}: radius {} and density {} must be positive and the state finite",
                    s.radius, s.density
                )));
            }
            let m = s.density * 4.0 / 3.0 * PI * s.radius.powi(3);
            p.pos.push(s.pos);
            p.vel.push(s.vel);
            p.omega.push(s.omega);
            p.radius.push(s.radius);
            p.density.push(s.density);
            p.inv_mass.push(1.0 / m);
            p.inv_inertia.push(1.0 / (0.4 * m * s.radius * s.radius));
            p.id.push(i as u32);
            p.slot_of.push(i as u32);
            p.frozen.push(false);
        }
        let n = p.len();
        p.force = vec![Acc::ZERO; n];
        p.torque = vec![Acc::ZERO; n];
        Ok(p)
    }

    /// States in id order (independent of the internal slot order).
    pub fn states(&self) -> Vec<ParticleState> {
        (0..self.len())
            .map(|id| {
                let s = self.slot_of[id] as usize;
                ParticleState {
                    pos: self.pos[s],
                    vel: self.vel[s],
                    omega: self.omega[s],
                    radius: self.radius[s],
                    density: self.density[s],
                }
            })
            .collect()
    }

    pub fn mass(&self, slot: usize) -> f64 {
        1.0 / self.inv_mass[slot]
    }

    /// Reorders all slots so that new slot `k` holds old slot `perm[k]`.
    pub fn permute(&mut self, perm: &[u32]) {
        assert_eq!(perm.len(), self.len());
        self.permute_prefix(perm, None);
    }

    /// Reorders the first `perm.len()` slots (a permutation of `0..perm.len()`), as
    /// [`permute`](Self::permute) does all of them; the later slots stay where they are. With
    /// a pool, two threads share the arrays (each array is moved as a whole by one of them,
    /// so the result is the same).
    pub fn permute_prefix(&mut self, perm: &[u32], pool: Option<&rayon::ThreadPool>) {
        fn apply<T: Copy>(v: &mut [T], perm: &[u32]) {
            let out: Vec<T> = perm.iter().map(|&k| v[k as usize]).collect();
            v[..perm.len()].copy_from_slice(&out);
        }
        let Particles {
            pos,
            vel,
            omega,
            force,
            torque,
            radius,
            density,
            inv_mass,
            inv_inertia,
            id,
            slot_of,
            frozen,
        } = self;
        // (the two halves move about the same number of bytes per slot: 104, and 69 plus the
        // ids' inverse)
        let mut state = move || {
            apply(pos, perm);
            apply(vel, perm);
            apply(omega, perm);
            apply(force, perm);
        };
        let mut rest = move || {
            apply(torque, perm);
            apply(radius, perm);
            apply(density, perm);
            apply(inv_mass, perm);
            apply(inv_inertia, perm);
            apply(id, perm);
            apply(frozen, perm);
            for (slot, &id) in id[..perm.len()].iter().enumerate() {
                slot_of[id as usize] = slot as u32;
            }
        };
        match pool {
            Some(pool) => {
                pool.install(|| rayon::join(state, rest));
            }
            None => {
                state();
                rest();
            }
        }
    }

    /// Total kinetic energy (translational + rotational).
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.len())
            .map(|i| {
                0.5 * (self.vel[i].length_squared() / self.inv_mass[i]
                    + self.omega[i].length_squared() / self.inv_inertia[i])
            })
            .sum()
    }

    /// Approximate memory per particle of these arrays (bytes).
    pub fn bytes_per_particle() -> usize {
        3 * std::mem::size_of::<Vector>() + 2 * std::mem::size_of::<Acc>() + 4 * 8 + 2 * 4 + 1
    }
}

/// Particle size distribution about a mean diameter.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SizeDistribution {
    /// All diameters equal.
    Monodisperse,
    /// Uniform in `d·(1 ± half_width)`.
    Uniform { half_width: f64 },
    /// Normal with relative standard deviation `sigma`, clipped at `d·(1 ± clip)`.
    Normal { sigma: f64, clip: f64 },
}

impl SizeDistribution {
    pub fn validate(&self) -> Result<()> {
        let ok = match *self {
            SizeDistribution::Monodisperse => true,
            SizeDistribution::Uniform { half_width } => (0.0..0.5).contains(&half_width),
            SizeDistribution::Normal { sigma, clip } => {
                (0.0..0.5).contains(&sigma) && (0.0..0.5).contains(&clip)
            }
        };
        if ok {
            Ok(())
        } else {
            Err(Error::input(format!(
                "size distribution {self:?}: relative widths must be in [0, 0.5)"
            )))
        }
    }

    /// Largest diameter factor the distribution can produce.
    pub fn max_factor(&self) -> f64 {
        match *self {
            SizeDistribution::Monodisperse => 1.0,
            SizeDistribution::Uniform { half_width } => 1.0 + half_width,
            SizeDistribution::Normal { clip, .. } => 1.0 + clip,
        }
    }

    /// Draws one diameter factor.
    pub fn sample(&self, rng: &mut SplitMix64) -> f64 {
        match *self {
            SizeDistribution::Monodisperse => 1.0,
            SizeDistribution::Uniform { half_width } => 1.0 + half_width * rng.uniform(-1.0, 1.0),
            SizeDistribution::Normal { sigma, clip } => {
                (1.0 + sigma * rng.normal()).clamp(1.0 - clip, 1.0 + clip)
            }
        }
    }
}

/// SplitMix64 (Steele, Lea & Flood 2014): tiny, fast, and statistically fine for placing
/// particles; chosen so bed building is reproducible from the seed on every platform.
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1) with 53 random bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.next_f64(); // (0, 1]
        let u2 = self.next_f64();
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rng_is_reproducible_and_in_range() {
        let mut a = SplitMix64::new(7);
        let mut b = SplitMix64::new(7);
        for _ in 0..1000 {
            let x = a.next_f64();
            assert_eq!(x, b.next_f64());
            assert!((0.0..1.0).contains(&x));
        }
    }

    #[test]
    fn normal_distribution_is_clipped() {
        let d = SizeDistribution::Normal {
            sigma: 0.05,
            clip: 0.1,
        };
        let mut r = SplitMix64::new(1);
        let mut sum = 0.0;
        for _ in 0..10000 {
            let f = d.sample(&mut r);
            assert!((0.9..=1.1).contains(&f));
            sum += f;
        }
        assert!((sum / 10000.0 - 1.0).abs() < 3e-3);
    }

    #[test]
    fn permute_keeps_ids() {
        let s: Vec<ParticleState> = (0..4)
            .map(|i| ParticleState {
                pos: Vector::splat(i as f64),
                vel: Vector::ZERO,
                omega: Vector::ZERO,
                radius: 1.0,
                density: 1.0,
            })
            .collect();
        let mut p = Particles::from_states(&s).unwrap();
        p.permute(&[2, 0, 3, 1]);
        assert_eq!(p.states(), s);
        assert_eq!(p.pos[0], Vector::splat(2.0));
    }
}
