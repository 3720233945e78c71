//! Beds: a [`BedSpec`] (TOML), building one by pouring and settling, and versioned bed files.
//!
//! Settling: particles start on a jittered cubic lattice (spacing 1.1·d_max, jitter
//! ±0.04·d_max, so no initial overlap), fall under gravity with a global viscous damping
//! `settle.damping` (1/s) to drain energy quickly, until the mean kinetic energy per particle
//! is below `settle.ke_threshold·m̄·g·d̄`; then the damping is switched off and the bed must
//! stay below the threshold for `settle.relax_time` of free dynamics. The default threshold
//! 1e-5 corresponds to a mean speed of ≈ 1.5 mm/s for any material (KE/(m g d) = v²/(2 g d)),
//! well below the flows a robot drives (cm/s and up).
//!
//! The bed file format is in [`super::bedfile`].

use super::container::Container;
use super::particles::{ParticleState, SizeDistribution, SplitMix64};
use super::{DemConfig, DemWorld, WatchdogParams};
use crate::error::{Error, Result};
use crate::math::{Vector, STANDARD_GRAVITY};
use crate::medium::grains::contact::ContactParams;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::path::Path;

pub const FORMAT_VERSION: u32 = 1;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleSpec {
    /// Mean diameter (m).
    pub diameter: f64,
    #[serde(default = "mono")]
    pub distribution: SizeDistribution,
    /// Density (kg/m³).
    pub density: f64,
    /// Number of particles (give this or `fill_height`).
    #[serde(default)]
    pub count: Option<usize>,
    /// Target settled height (m), converted with a packing fraction of 0.6.
    #[serde(default)]
    pub fill_height: Option<f64>,
}

fn mono() -> SizeDistribution {
    SizeDistribution::Monodisperse
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SettleSpec {
    /// Mean KE per particle must fall below this × m̄·g·d̄.
    pub ke_threshold: f64,
    /// Viscous damping rate while pouring (1/s).
    pub damping: f64,
    /// Free (undamped) time the criterion must hold (s).
    pub relax_time: f64,
    /// Give up after this much simulated time (s).
    pub max_time: f64,
}

impl Default for SettleSpec {
    fn default() -> Self {
        SettleSpec {
            ke_threshold: 1e-5,
            damping: 20.0,
            relax_time: 0.02,
            max_time: 10.0,
        }
    }
}

/// Everything that defines a bed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BedSpec {
    pub container: Container,
    pub particles: ParticleSpec,
    #[serde(default)]
    pub contact: ContactParams,
    #[serde(default)]
    pub seed: u64,
    #[serde(default)]
    pub settle: SettleSpec,
    /// Time step (s); default from the watchdog (t_c/50).
    #[serde(default)]
    pub dt: Option<f64>,
}

impl BedSpec {
    pub fn from_toml(text: &str, what: &str) -> Result<BedSpec> {
        let s: BedSpec = toml::from_str(text).map_err(|e| Error::input(format!("{what}: {e}")))?;
        s.validate(what)?;
        Ok(s)
    }

    pub fn load(path: &Path) -> Result<BedSpec> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::from_toml(&text, &path.display().to_string())
    }

    pub fn validate(&self, what: &str) -> Result<()> {
        self.container.validate(what)?;
        self.contact.validate(what)?;
        self.particles.distribution.validate()?;
        let p = &self.particles;
        if !(p.diameter > 0.0 && p.density > 0.0 && p.diameter.is_finite() && p.density.is_finite())
        {
            return Err(Error::input(format!(
                "{what}: particles.diameter {} and density {} must be positive",
                p.diameter, p.density
            )));
        }
        match (p.count, p.fill_height) {
            (Some(n), None) if n > 0 => Ok(()),
            (None, Some(h)) if h > 0.0 && h.is_finite() => Ok(()),
            _ => Err(Error::input(format!(
                "{what}: give exactly one of particles.count (> 0) or particles.fill_height (> 0 m)"
            ))),
        }
    }

    /// Particle count (from `fill_height` with packing fraction 0.6 if no count is given).
    pub fn count(&self) -> usize {
        let p = &self.particles;
        p.count.unwrap_or_else(|| {
            let v = PI / 6.0 * p.diameter.powi(3);
            let h = p.fill_height.unwrap_or(0.0);
            ((0.6 * self.container.size[0] * self.container.size[1] * h / v).round() as usize)
                .max(1)
        })
    }

    pub fn dem_config(&self, threads: usize) -> DemConfig {
        DemConfig {
            container: self.container,
            contact: self.contact,
            gravity: STANDARD_GRAVITY,
            dt: self.dt,
            skin: super::DEFAULT_SKIN,
            close_gap: super::close_list::GAP_OF_SKIN,
            pair_precision: super::PairPrecision::F64,
            threads,
            watchdog: WatchdogParams::default(),
            damping: 0.0,
            activity: None,
        }
    }

    /// Jittered cubic lattice, no overlaps, filled from the floor up.
    pub fn initial_states(&self) -> Vec<ParticleState> {
        let mut rng = SplitMix64::new(self.seed);
        let p = &self.particles;
        let dmax = p.diameter * p.distribution.max_factor();
        let a = 1.1 * dmax;
        let c = &self.container;
        let nx = ((c.size[0] / a).floor() as usize).max(1);
        let ny = ((c.size[1] / a).floor() as usize).max(1);
        let (sx, sy) = (c.size[0] / nx as f64, c.size[1] / ny as f64);
        let n = self.count();
        let mut out = Vec::with_capacity(n);
        'fill: for k in 0.. {
            for j in 0..ny {
                for i in 0..nx {
                    if out.len() == n {
                        break 'fill;
                    }
                    let mut jit = || 0.04 * dmax * rng.uniform(-1.0, 1.0);
                    let pos = Vector::new(
                        (i as f64 + 0.5) * sx + jit(),
                        (j as f64 + 0.5) * sy + jit(),
                        (k as f64 + 0.5) * a + jit(),
                    );
                    let radius = 0.5 * p.diameter * p.distribution.sample(&mut rng);
                    out.push(ParticleState {
                        pos,
                        vel: Vector::ZERO,
                        omega: Vector::ZERO,
                        radius,
                        density: p.density,
                    });
                }
            }
        }
        out
    }
}

/// Progress of [`build_bed`], reported every few hundred steps.
#[derive(Clone, Copy, Debug)]
pub struct BuildProgress {
    pub time: f64,
    pub max_time: f64,
    /// Mean KE per particle / (m̄·g·d̄).
    pub ke_ratio: f64,
    pub ke_threshold: f64,
    /// false while pouring with damping, true in the free relaxation.
    pub relaxing: bool,
}

/// A settled (or imported) bed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BedMeta {
    pub format_version: u32,
    pub spec: BedSpec,
    pub packing_fraction: f64,
    pub surface_height: f64,
    /// "sandswim build_bed" or "lammps:FILE".
    pub source: String,
    pub count: u64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Bed {
    pub meta: BedMeta,
    /// Particle states in id order.
    pub states: Vec<ParticleState>,
}

/// Pours and settles a bed (see the module doc).
pub fn build_bed(
    spec: &BedSpec,
    threads: usize,
    mut progress: impl FnMut(BuildProgress),
) -> Result<Bed> {
    spec.validate("bed spec")?;
    let mut cfg = spec.dem_config(threads);
    cfg.damping = spec.settle.damping;
    let mut w = DemWorld::new(cfg, &spec.initial_states())?;
    let n = w.len() as f64;
    let m_mean = spec.particles.density * PI / 6.0 * spec.particles.diameter.powi(3);
    let unit = m_mean * STANDARD_GRAVITY * spec.particles.diameter;
    let s = spec.settle;
    let check = ((2e-3 / w.dt()).round() as usize).max(1); // every 2 ms
    let mut relax_start: Option<f64> = None;
    loop {
        w.run(check)?;
        let ratio = w.kinetic_energy() / n / unit;
        let t = w.time();
        progress(BuildProgress {
            time: t,
            max_time: s.max_time,
            ke_ratio: ratio,
            ke_threshold: s.ke_threshold,
            relaxing: relax_start.is_some(),
        });
        match relax_start {
            None if ratio < s.ke_threshold => {
                relax_start = Some(t);
                w.set_damping(0.0);
            }
            Some(t0) if ratio >= s.ke_threshold => {
                // disturbed after release: damp again, then retry
                let _ = t0;
                relax_start = None;
                w.set_damping(s.damping);
            }
            Some(t0) if t - t0 >= s.relax_time => break,
            _ => {}
        }
        if t > s.max_time {
            return Err(Error::run(format!(
                "bed did not settle within settle.max_time = {} s: mean KE/(m·g·d) = {ratio:.2e} \
                 above settle.ke_threshold = {:.1e}; raise max_time or damping, or loosen the threshold",
                s.max_time, s.ke_threshold
            )));
        }
    }
    Ok(Bed::from_states(
        spec.clone(),
        w.states(),
        "sandswim build_bed".into(),
    ))
}

impl Bed {
    pub fn from_states(spec: BedSpec, states: Vec<ParticleState>, source: String) -> Bed {
        let (phi, h) = packing(&spec.container, &states);
        Bed {
            meta: BedMeta {
                format_version: FORMAT_VERSION,
                spec,
                packing_fraction: phi,
                surface_height: h,
                source,
                count: states.len() as u64,
            },
            states,
        }
    }

    pub fn spec(&self) -> &BedSpec {
        &self.meta.spec
    }

    /// A DEM world from this bed.
    pub fn world(&self, threads: usize, dt: Option<f64>) -> Result<DemWorld> {
        let mut cfg = self.meta.spec.dem_config(threads);
        if dt.is_some() {
            cfg.dt = dt;
        }
        DemWorld::new(cfg, &self.states)
    }

    /// Ok if this bed was built from `spec`; otherwise the list of differing fields.
    pub fn matches(&self, spec: &BedSpec) -> std::result::Result<(), Vec<String>> {
        let a = serde_json::to_value(&self.meta.spec).unwrap_or_default();
        let b = serde_json::to_value(spec).unwrap_or_default();
        let mut diffs = Vec::new();
        diff("", &a, &b, &mut diffs);
        if diffs.is_empty() {
            Ok(())
        } else {
            Err(diffs)
        }
    }

    /// Like [`matches`](Self::matches) but as an input error naming the differences.
    pub fn check_matches(&self, spec: &BedSpec, what: &str) -> Result<()> {
        self.matches(spec).map_err(|d| {
            Error::input(format!(
                "{what}: the bed was built from a different spec (bed vs requested): {}; rebuild it",
                d.join("; ")
            ))
        })
    }

    /// Tiles a bed periodic in x and y `rx × ry` times.
    pub fn replicate(&self, rx: usize, ry: usize) -> Result<Bed> {
        let spec = self.replicated_spec(rx, ry)?;
        let mut states = Vec::with_capacity(self.states.len() * rx * ry);
        for off in replica_offsets(&self.meta.spec.container, rx, ry) {
            states.extend(self.states.iter().map(|s| ParticleState {
                pos: s.pos + off,
                ..*s
            }));
        }
        Ok(Bed::from_states(
            spec,
            states,
            format!("{} replicated {rx}x{ry}", self.meta.source),
        ))
    }

    /// What [`replicate`](Self::replicate) would give — spec, packing fraction, surface height,
    /// count — without its grains (`states` empty): for an engine that replicates the bed
    /// itself (LAMMPS's `replicate`), so no process holds the whole bed. The packing and the
    /// surface are computed over the same copies, streamed, so they are the replicated bed's
    /// to the bit.
    pub fn replicated_geometry(&self, rx: usize, ry: usize) -> Result<Bed> {
        let spec = self.replicated_spec(rx, ry)?;
        let offsets = replica_offsets(&self.meta.spec.container, rx, ry);
        let grains = || {
            offsets
                .iter()
                .flat_map(|&off| self.states.iter().map(move |s| (s.pos + off, s.radius)))
        };
        let (phi, h) = packing_of(&spec.container, grains);
        Ok(Bed {
            meta: BedMeta {
                format_version: FORMAT_VERSION,
                packing_fraction: phi,
                surface_height: h,
                source: format!("{} replicated {rx}x{ry}", self.meta.source),
                count: (self.states.len() * rx * ry) as u64,
                spec,
            },
            states: Vec::new(),
        })
    }

    /// The spec of this bed tiled `rx × ry` times (refused unless periodic in x and y).
    fn replicated_spec(&self, rx: usize, ry: usize) -> Result<BedSpec> {
        let c = self.meta.spec.container;
        if !(c.periodic[0] && c.periodic[1]) || rx == 0 || ry == 0 {
            return Err(Error::input(
                "only beds periodic in x and y can be replicated, by factors ≥ 1",
            ));
        }
        let mut spec = self.meta.spec.clone();
        spec.container.size[0] *= rx as f64;
        spec.container.size[1] *= ry as f64;
        spec.particles.count = Some(self.states.len() * rx * ry);
        spec.particles.fill_height = None;
        Ok(spec)
    }
}

/// The shifts of the copies of a bed tiled `rx × ry` times, in the copies' id order (x
/// fastest: copy `j·rx + i` at `(i·Lx, j·Ly)`, as LAMMPS's `replicate` numbers them).
fn replica_offsets(c: &Container, rx: usize, ry: usize) -> Vec<Vector> {
    let mut v = Vec::with_capacity(rx * ry);
    for j in 0..ry {
        for i in 0..rx {
            v.push(Vector::new(i as f64 * c.size[0], j as f64 * c.size[1], 0.0));
        }
    }
    v
}

fn diff(path: &str, a: &serde_json::Value, b: &serde_json::Value, out: &mut Vec<String>) {
    use serde_json::Value::Object;
    match (a, b) {
        (Object(x), Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                let null = serde_json::Value::Null;
                diff(
                    &p,
                    x.get(k).unwrap_or(&null),
                    y.get(k).unwrap_or(&null),
                    out,
                );
            }
        }
        _ if a != b => out.push(format!("{path}: {a} vs {b}")),
        _ => {}
    }
}

/// Packing fraction of the bulk and surface height.
///
/// Surface height: mean over 2d̄ × 2d̄ columns of the highest sphere top in the column.
/// Packing fraction: sphere volume with centres in the slab `[2d̄, H − 2d̄]` over the slab
/// volume (away from the floor layering and the rough surface; the whole `[0, H]` if the bed
/// is shallower than 5 d̄).
pub fn packing(c: &Container, states: &[ParticleState]) -> (f64, f64) {
    packing_of(c, || states.iter().map(|s| (s.pos, s.radius)))
}

/// [`packing`] over grains given as (centre, radius), read three times.
fn packing_of<I: Iterator<Item = (Vector, f64)>>(
    c: &Container,
    grains: impl Fn() -> I,
) -> (f64, f64) {
    let (mut n, mut r_sum) = (0usize, 0.0);
    for (_, r) in grains() {
        n += 1;
        r_sum += r;
    }
    if n == 0 {
        return (0.0, 0.0);
    }
    let d = 2.0 * r_sum / n as f64;
    // At most MAX_COLUMNS² columns: a box absurdly wide for its grains (a corrupt input) must
    // not allocate without bound; real beds have ≲ 100 columns a side.
    const MAX_COLUMNS: usize = 4096;
    let nx = ((c.size[0] / (2.0 * d)).floor() as usize).clamp(1, MAX_COLUMNS);
    let ny = ((c.size[1] / (2.0 * d)).floor() as usize).clamp(1, MAX_COLUMNS);
    let mut top = vec![f64::NEG_INFINITY; nx * ny];
    for (pos, r) in grains() {
        let i = ((pos.x.rem_euclid(c.size[0]) / c.size[0] * nx as f64) as usize).min(nx - 1);
        let j = ((pos.y.rem_euclid(c.size[1]) / c.size[1] * ny as f64) as usize).min(ny - 1);
        let t = &mut top[i + nx * j];
        *t = t.max(pos.z + r);
    }
    let filled: Vec<f64> = top.into_iter().filter(|t| t.is_finite()).collect();
    let h = filled.iter().sum::<f64>() / filled.len().max(1) as f64;
    let (lo, hi) = if h > 5.0 * d {
        (2.0 * d, h - 2.0 * d)
    } else {
        (0.0, h)
    };
    let vol: f64 = grains()
        .filter(|(pos, _)| pos.z >= lo && pos.z < hi)
        .map(|(_, r)| 4.0 / 3.0 * PI * r.powi(3))
        .sum();
    (vol / (c.size[0] * c.size[1] * (hi - lo)), h)
}
