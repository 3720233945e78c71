//! Command-line front ends of the DEM engine: `sandswim bed SPEC.toml -o FILE` and
//! `sandswim bench dem --particles N --threads T`. The binary wires these `Args` into its
//! subcommand enum.

use crate::error::{Error, Result};
use crate::medium::dem::bed::{build_bed, BedSpec};
use crate::medium::dem::bench::bench_dem;
use crate::medium::dem::{Fusion, PairPrecision};
use clap::Args;
use std::io::IsTerminal;
use std::path::PathBuf;

/// Build and settle a bed from a TOML spec, save it as a bed file.
#[derive(Args, Debug, Clone)]
pub struct BedArgs {
    /// Bed spec (TOML).
    pub spec: PathBuf,
    /// Output bed file.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Worker threads (results are identical for any count).
    #[arg(short, long, default_value_t = 1)]
    pub threads: usize,
}

/// Measure DEM throughput on the settled 6 mm reference bed.
#[derive(Args, Debug, Clone)]
pub struct BenchDemArgs {
    /// Target particle count (the 10 108-sphere bed is replicated to about this).
    #[arg(long, default_value_t = 100_000)]
    pub particles: usize,
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Timed steps (default: about 5e7 particle-steps, at least 200).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Timed segments of `--steps` each; the report gives their median (default 1).
    #[arg(long, default_value_t = 1)]
    pub repeats: usize,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
    /// Run the drift and the force pass as separate passes on every step instead of fusing
    /// them where predicted (the same results: for comparing the two in one binary).
    #[arg(long)]
    pub separate_passes: bool,
    /// Arithmetic of the pair law: f64 (the default) or f32 (docs/dem.md "DEM").
    #[arg(long, value_enum, default_value = "f64")]
    pub precision: PairPrecision,
    /// Instead of the steps, time this many rounds of single-thread force passes of each
    /// build of the pair kernel in turn on one state of the bed (portable, AVX2 wide, AVX2
    /// halves: `cpu_shape`), checking that they give the same bits.
    #[arg(long)]
    pub probe_kernels: Option<usize>,
}

pub fn run_bed(args: &BedArgs) -> Result<()> {
    let spec = BedSpec::load(&args.spec)?;
    let bar = std::io::stderr().is_terminal().then(|| {
        let b = indicatif::ProgressBar::new(1000);
        b.set_style(
            indicatif::ProgressStyle::with_template("{spinner} pouring [{elapsed}] {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
        );
        b
    });
    let bed = build_bed(&spec, args.threads, |p| {
        if let Some(b) = &bar {
            b.set_message(format!(
                "t = {:.3} s (max {:.1}), KE/(m g d) = {:.2e} (target {:.1e}){}",
                p.time,
                p.max_time,
                p.ke_ratio,
                p.ke_threshold,
                if p.relaxing { ", relaxing" } else { "" }
            ));
            b.tick();
        }
    })?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    bed.save(&args.output)?;
    eprintln!(
        "bed: {} particles, packing fraction {:.3}, surface height {:.4} m → {}",
        bed.states.len(),
        bed.meta.packing_fraction,
        bed.meta.surface_height,
        args.output.display()
    );
    Ok(())
}

pub fn run_bench(args: &BenchDemArgs) -> Result<()> {
    if args.particles == 0 || args.threads == 0 || args.repeats == 0 {
        return Err(Error::input(
            "--particles, --threads and --repeats must be ≥ 1",
        ));
    }
    if let Some(rounds) = args.probe_kernels {
        return probe(args, rounds);
    }
    let steps = args.steps.unwrap_or((50_000_000 / args.particles).max(200));
    let fusion = if args.separate_passes {
        Fusion::Never
    } else {
        Fusion::Predicted
    };
    let r = bench_dem(
        args.particles,
        args.threads,
        steps,
        args.repeats,
        fusion,
        args.precision,
    )?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&r).unwrap_or_default());
    } else {
        println!("{r}");
    }
    Ok(())
}

/// `bench dem --probe-kernels ROUNDS`: the kernel builds side by side on one state.
fn probe(args: &BenchDemArgs, rounds: usize) -> Result<()> {
    use crate::medium::dem::bench::{cpu_model, probe_kernels, ProbeVariant};
    use crate::medium::dem::cpu_shape::{kernel_shape, KernelShape};
    use crate::medium::dem::forces::{kernel_shaped, portable_kernel};
    let mut variants = vec![ProbeVariant {
        name: "portable".into(),
        kernels: portable_kernel(args.precision),
    }];
    for shape in [KernelShape::Wide, KernelShape::Halves] {
        variants.push(ProbeVariant {
            name: format!("avx2 {}", shape.name()),
            kernels: kernel_shaped(args.precision, shape),
        });
    }
    let r = probe_kernels(args.particles, &variants, rounds)?;
    println!(
        "force passes, {} pair law, CPU {}, chosen shape {}",
        args.precision.name(),
        cpu_model(),
        kernel_shape().name()
    );
    for v in &r {
        println!(
            "{:40} {:7.2} ns per pair, {:.3} × the first",
            v.name, v.ns_per_pair, v.ratio_to_first
        );
    }
    Ok(())
}
