//! DEM throughput benchmark on the settled 6 mm plastic bed of the LAMMPS yardstick
//! (`shared/peers/beds/bed_plastic6mm.data.gz`, embedded), replicated in x and y like
//! `run_lammps_bench.sh` does (factor F = round(N/10108), split rx × ry as square as possible),
//! dt = 1e-5 s, skin 0.1 d.

use super::bed::Bed;
use super::lammps::read_lammps_bytes;
use super::{DemWorld, Fusion, PairPrecision};
use crate::bench::cpu_time::process_cpu_s;
use crate::error::Result;
use std::time::Instant;

const BED_GZ: &[u8] = include_bytes!("../../../tests/fixtures/bed_plastic6mm.data.gz");

#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchReport {
    pub particles: usize,
    pub threads: usize,
    /// The pair law's arithmetic.
    pub precision: PairPrecision,
    /// Timed steps per segment.
    pub steps: usize,
    /// Wall time of all segments.
    pub wall_s: f64,
    /// Median over the segments (the machine is shared: one segment can be slowed by a
    /// neighbour, the median of several is the stable figure).
    pub particle_steps_per_s: f64,
    /// Each timed segment's rate, in order.
    pub segment_rates: Vec<f64>,
    /// Particle-steps per second of this process's CPU time (all its threads) over all
    /// segments: on a shared machine, where other jobs take turns on the cores, the figure
    /// that wall time over-states least (with one thread it is one core's speed).
    pub particle_steps_per_cpu_s: Option<f64>,
    /// The CPU (`/proc/cpuinfo`'s model name) and the pair kernel's shape on it.
    pub cpu_model: String,
    pub kernel_shape: &'static str,
    pub bytes_per_particle: f64,
    /// Wall-clock seconds per simulated second.
    pub wall_per_sim_s: f64,
    pub neighbour_rebuilds: u64,
    pub mean_neighbours: f64,
    /// Close-list filters in the timed steps (close_list.rs; rebuilds included).
    pub close_filters: u64,
    /// Mean close-list length (the pairs the force pass evaluates), counted as a full list.
    pub mean_close_neighbours: f64,
    /// Timed steps whose drift ran fused into the force pass, and those of them redone
    /// (`DemWorld::drift_and_forces`).
    pub fused_steps: u64,
    pub fused_redos: u64,
}

impl std::fmt::Display for BenchReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "DEM bench: {} particles, {} threads, {} pair law, {} × {} steps in {:.3} s\n\
             CPU {}, pair kernel {}\n\
             particle-steps/s {:.4e}{}\n\
             particle-steps per CPU second {}\nbytes/particle {:.0}\nwall s per simulated s {:.1}\n\
             neighbour rebuilds {}, mean list length {:.1}\n\
             close-list filters {}, mean close-list length {:.1}\n\
             steps with the drift fused into the force pass {} ({} redone)",
            self.particles,
            self.threads,
            self.precision.name(),
            self.segment_rates.len(),
            self.steps,
            self.wall_s,
            self.cpu_model,
            self.kernel_shape,
            self.particle_steps_per_s,
            if self.segment_rates.len() > 1 {
                let r: Vec<String> = self
                    .segment_rates
                    .iter()
                    .map(|x| format!("{x:.3e}"))
                    .collect();
                format!(" (median of {})", r.join(", "))
            } else {
                String::new()
            },
            self.particle_steps_per_cpu_s
                .map_or("(no process clock)".to_string(), |r| format!("{r:.4e}")),
            self.bytes_per_particle,
            self.wall_per_sim_s,
            self.neighbour_rebuilds,
            self.mean_neighbours,
            self.close_filters,
            self.mean_close_neighbours,
            self.fused_steps,
            self.fused_redos
        )
    }
}

/// The embedded LAMMPS bed (10 108 spheres, periodic x/y).
pub fn reference_bed() -> Result<Bed> {
    read_lammps_bytes(BED_GZ, [true, true], "embedded bed_plastic6mm.data.gz")
}

/// Replication factors like run_lammps_bench.sh.
pub fn factors(n: usize, base: usize) -> (usize, usize) {
    let f = ((n + base / 2) / base).max(1);
    let mut ry = 1;
    let mut i = 1;
    while i * i <= f {
        if f.is_multiple_of(i) {
            ry = i;
        }
        i += 1;
    }
    (f / ry, ry)
}

/// `repeats` timed segments of `steps` steps each on the settled bed, after 50 warm-up steps,
/// with the drift fused into the force pass as `fusion` says (the same results either way)
/// and the pair law in `precision`.
pub fn bench_dem(
    particles: usize,
    threads: usize,
    steps: usize,
    repeats: usize,
    fusion: Fusion,
    precision: PairPrecision,
) -> Result<BenchReport> {
    let base = reference_bed()?;
    let (rx, ry) = factors(particles, base.states.len());
    let bed = base.replicate(rx, ry)?;
    let mut cfg = bed.spec().dem_config(threads.max(1));
    cfg.dt = Some(1e-5);
    cfg.pair_precision = precision;
    let mut w = DemWorld::new(cfg, &bed.states)?;
    w.set_fusion(fusion);
    w.run(50)?; // warm-up: caches, first rebuilds
    let (r0, f0) = (w.rebuild_count(), w.close_filter_count());
    let (s0, d0) = w.fused_step_counts();
    let n = w.len();
    let repeats = repeats.max(1);
    let mut rates = Vec::with_capacity(repeats);
    let mut wall = 0.0;
    let cpu0 = process_cpu_s();
    for _ in 0..repeats {
        let t0 = Instant::now();
        w.run(steps)?;
        let t = t0.elapsed().as_secs_f64();
        wall += t;
        rates.push((n * steps) as f64 / t);
    }
    let cpu = process_cpu_s().zip(cpu0).map(|(b, a)| b - a);
    let median = median(&rates);
    Ok(BenchReport {
        particles: n,
        threads,
        precision,
        steps,
        wall_s: wall,
        particle_steps_per_s: median,
        segment_rates: rates,
        particle_steps_per_cpu_s: cpu.map(|c| (n * steps * repeats) as f64 / c),
        cpu_model: cpu_model(),
        kernel_shape: if precision == PairPrecision::F64 {
            super::cpu_shape::kernel_shape().name()
        } else {
            "f32 (one shape)"
        },
        bytes_per_particle: w.bytes_per_particle(),
        wall_per_sim_s: n as f64 / (median * w.dt()),
        neighbour_rebuilds: w.rebuild_count() - r0,
        mean_neighbours: w.mean_neighbours(),
        close_filters: w.close_filter_count() - f0,
        mean_close_neighbours: w.mean_close_neighbours(),
        fused_steps: w.fused_step_counts().0 - s0,
        fused_redos: w.fused_step_counts().1 - d0,
    })
}

/// One build of the force pass, timed by [`probe_kernels`].
pub struct ProbeVariant {
    pub name: String,
    pub kernels: super::forces::Kernels,
}

/// What [`probe_kernels`] measured for one variant: the median time of its force passes per
/// close-list entry, and the median over rounds of its time against the first variant's in
/// the same round.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ProbeResult {
    pub name: String,
    pub ns_per_pair: f64,
    pub ratio_to_first: f64,
}

/// Times whole force passes (one thread, walls included, no drift) of several builds of the
/// kernels on one fixed state of the settled bed (after 50 steps), `rounds` rounds of one
/// pass of each in turn, so that the machine's drifting speed (up to 1.5× within a minute on
/// the shared VMs) cancels in each round's ratios. Each variant must give the same forces
/// bit for bit: this is checked after every pass, so a probe of a wrong kernel fails.
pub fn probe_kernels(
    particles: usize,
    variants: &[ProbeVariant],
    rounds: usize,
) -> Result<Vec<ProbeResult>> {
    let base = reference_bed()?;
    let (rx, ry) = factors(particles, base.states.len());
    let bed = base.replicate(rx, ry)?;
    let mut cfg = bed.spec().dem_config(1);
    cfg.dt = Some(1e-5);
    let mut w = DemWorld::new(cfg, &bed.states)?;
    w.run(50)?;
    let r_min = w
        .particles()
        .radius
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let ctx = super::ctx_of(w.config(), r_min);
    let nl = w.force_list();
    let mut p = w.particles().clone();
    let mut first_bits: Option<Vec<u64>> = None;
    let mut times = vec![Vec::with_capacity(rounds); variants.len()];
    for _ in 0..rounds.max(1) {
        for (v, t) in variants.iter().zip(&mut times) {
            let t0 = Instant::now();
            super::forces::compute_with(v.kernels, &mut p, nl, &ctx, None, false);
            t.push(t0.elapsed().as_secs_f64());
            let bits: Vec<u64> = p
                .force
                .iter()
                .chain(&p.torque)
                .flat_map(|a| [a.x, a.y, a.z])
                .map(f64::to_bits)
                .collect();
            match &first_bits {
                None => first_bits = Some(bits),
                Some(b) if *b != bits => {
                    return Err(crate::error::Error::input(format!(
                        "kernel {} gives other forces than {}",
                        v.name, variants[0].name
                    )))
                }
                Some(_) => {}
            }
        }
    }
    let pairs = (nl.entries.len() + nl.far_e.len()).max(1) as f64;
    Ok(variants
        .iter()
        .zip(&times)
        .map(|(v, t)| {
            let ratios: Vec<f64> = t.iter().zip(&times[0]).map(|(a, b)| a / b).collect();
            ProbeResult {
                name: v.name.clone(),
                ns_per_pair: median(t) * 1e9 / pairs,
                ratio_to_first: median(&ratios),
            }
        })
        .collect())
}

/// The CPU's model name from `/proc/cpuinfo` ("unknown" elsewhere).
pub fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".to_string())
}

/// Median (mean of the middle two for an even count).
fn median(x: &[f64]) -> f64 {
    let mut v = x.to_vec();
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}
