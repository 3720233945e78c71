//! The `sandswim` command line: parse, call the library, report errors.
//! Exit status: 0 success, 2 bad input (usage, scene, URDF), 1 a run that failed.

use clap::{Parser, Subcommand};
use sandswim::cli_dem;
use sandswim::scene::LoadedScene;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

#[derive(Parser)]
#[command(
    name = "sandswim",
    version,
    about = "Robots swimming through sand: URDF multibody in a granular medium"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene (the built-in default scene when none is given).
    Run {
        /// Scene file (TOML).
        scene: Option<PathBuf>,
        /// Override a scene value: key.path=value (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Output directory (default: out/<scene name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write DIR/checkpoint.bin every T simulated seconds (see `sandswim resume`).
        #[arg(long, value_name = "T")]
        checkpoint_every: Option<f64>,
    },
    /// Continue a run from DIR/checkpoint.bin (bit-identical to the uninterrupted run).
    Resume {
        /// The run's output directory.
        dir: PathBuf,
        /// Checkpoint interval from here on (default: the checkpointed run's).
        #[arg(long, value_name = "T")]
        checkpoint_every: Option<f64>,
    },
    /// Validate a robot file and print its links, joints, limits, mass and length.
    Check {
        /// URDF file.
        robot: PathBuf,
    },
    /// Build and settle a DEM bed from a TOML spec and save it.
    Bed(cli_dem::BedArgs),
    /// Benchmarks (throughput; never pass/fail).
    #[command(subcommand)]
    Bench(BenchCmd),
    /// Fit the RFT law's coefficients to DEM rod drags; write the coefficient file and a plot.
    CalibrateRft {
        /// Calibration spec (TOML): bed, rod, drag angles and depths.
        spec: PathBuf,
        /// Coefficient file to write (TOML); the plot goes next to it (.svg, .png).
        #[arg(long)]
        out: PathBuf,
    },
    /// Run a parameter sweep (one run per point, a table and a plot), or merge shard tables.
    Sweep(SweepArgs),
}

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
struct SweepArgs {
    #[command(subcommand)]
    cmd: Option<SweepCmd>,
    /// Sweep file (TOML).
    #[arg(required = true)]
    sweep: Option<PathBuf>,
    /// Output directory: run-000/, run-001/, …, sweep.csv, sweep.svg/.png.
    #[arg(long, required = true)]
    out: Option<PathBuf>,
    /// Run only the runs with index % N == I (I/N, e.g. 0/4); writes sweep-shard-I-of-N.csv.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
}

#[derive(Subcommand)]
enum SweepCmd {
    /// Merge shard tables (directories or CSV files) into OUT/sweep.csv, sorted by run index.
    Merge {
        /// Directories holding sweep-shard-*.csv (or sweep.csv), or the CSV files themselves.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// Output directory for sweep.csv and the plot.
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Subcommand)]
enum BenchCmd {
    /// DEM particle throughput on the settled 6 mm bed.
    Dem(cli_dem::BenchDemArgs),
    /// The built-in 7-link robot alone, gaiting in vacuum.
    Robot {
        /// Simulated seconds to run.
        #[arg(long, default_value_t = 2.0)]
        sim_seconds: f64,
        /// Time step (s).
        #[arg(long, default_value_t = 1e-5)]
        dt: f64,
    },
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match dispatch(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

fn dispatch(cmd: Command) -> sandswim::Result<()> {
    match cmd {
        Command::Run {
            scene,
            set,
            out,
            checkpoint_every,
        } => run(scene, set, out, checkpoint_every),
        Command::Resume {
            dir,
            checkpoint_every,
        } => {
            let opts = sandswim::run::RunOptions {
                progress: std::io::stderr().is_terminal(),
                interrupt: Some(interrupt_flag()),
                checkpoint_every_s: checkpoint_every,
            };
            eprintln!("sandswim: resuming the run in {}", dir.display());
            let summary = sandswim::run::resume(&dir, &opts)?;
            report(&summary, &dir);
            Ok(())
        }
        Command::Check { robot } => {
            let model = sandswim::robot::urdf::load(&robot)?;
            print!("{}", sandswim::robot::describe::describe(&model));
            Ok(())
        }
        Command::Bed(a) => cli_dem::run_bed(&a),
        Command::Sweep(a) => sweep(a),
        Command::CalibrateRft { spec, out } => calibrate_rft(&spec, &out),
        Command::Bench(BenchCmd::Dem(a)) => cli_dem::run_bench(&a),
        Command::Bench(BenchCmd::Robot { sim_seconds, dt }) => {
            let r = sandswim::bench::bench_robot(sim_seconds, dt)?;
            println!(
                "robot {} ({} links), dt {:e} s: {} steps in {:.2} s wall\n  \
                 {:.2} s wall per simulated second, {:.1} µs per step",
                r.robot, r.links, r.dt_s, r.steps, r.wall_s, r.wall_s_per_sim_s, r.us_per_step
            );
            Ok(())
        }
    }
}

/// A flag set by Ctrl-C; a second Ctrl-C while the first is being handled exits at once.
fn interrupt_flag() -> Arc<AtomicBool> {
    let interrupt = Arc::new(AtomicBool::new(false));
    let flag = interrupt.clone();
    let _ = ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    });
    interrupt
}

fn calibrate_rft(spec: &std::path::Path, out: &std::path::Path) -> sandswim::Result<()> {
    use sandswim::study::rft_calibrate::{calibrate, LoadedSpec};
    let l = LoadedSpec::load(spec)?;
    eprintln!(
        "sandswim: calibrating RFT from {} ({} drags), coefficients to {}",
        spec.display(),
        l.rods().len(),
        out.display()
    );
    let c = calibrate(&l, out)?;
    let (law, s) = (c.fit.law, c.fit.sigma);
    println!(
        "done: {} drags in a {}-particle bed, {:.0} s wall\n  C_S = {:.4e} ± {:.1e} N/m³, \
         C_F = {:.4e} ± {:.1e} N/m³, γ₀ = {:.3} ± {:.3}\n  residual rms {:.4} N\n  \
         coefficients: {}",
        c.measured.len(),
        c.particles,
        c.wall_s,
        law.c_s_n_m3,
        s.c_s_n_m3,
        law.c_f_n_m3,
        s.c_f_n_m3,
        law.gamma0,
        s.gamma0,
        c.fit.residual_rms_n,
        out.display()
    );
    Ok(())
}

fn sweep(a: SweepArgs) -> sandswim::Result<()> {
    use sandswim::study::sweep::{self, Shard, Sweep, SweepOptions};
    if let Some(SweepCmd::Merge { inputs, out }) = a.cmd {
        let m = sweep::merge(&inputs, &out)?;
        println!(
            "merged {} runs from {} table(s) into {}",
            m.runs,
            m.inputs.len(),
            m.table.display()
        );
        return Ok(());
    }
    let (Some(file), Some(out)) = (a.sweep, a.out) else {
        return Err(sandswim::Error::input(
            "sweep: give SWEEP.toml and --out DIR",
        ));
    };
    let shard = a.shard.as_deref().map(str::parse::<Shard>).transpose()?;
    let sw = Sweep::load(&file)?;
    eprintln!(
        "sandswim: sweep {} ({} runs{}), outputs in {}",
        file.display(),
        sw.runs.len(),
        shard.map_or(String::new(), |s| format!(
            ", shard {}/{}",
            s.index, s.count
        )),
        out.display()
    );
    let opts = SweepOptions {
        shard,
        progress: std::io::stderr().is_terminal(),
        interrupt: Some(interrupt_flag()),
    };
    let o = sweep::run_sweep(&sw, &out, &opts)?;
    println!("done: {} runs, table {}", o.runs, o.table.display());
    Ok(())
}

fn run(
    scene: Option<PathBuf>,
    set: Vec<String>,
    out: Option<PathBuf>,
    checkpoint_every: Option<f64>,
) -> sandswim::Result<()> {
    let loaded = match &scene {
        Some(p) => LoadedScene::from_file(p, &set)?,
        None => LoadedScene::builtin_default(&set)?,
    };
    let out_dir = out.unwrap_or_else(|| PathBuf::from("out").join(loaded.name()));
    let opts = sandswim::run::RunOptions {
        progress: std::io::stderr().is_terminal(),
        interrupt: Some(interrupt_flag()),
        checkpoint_every_s: checkpoint_every,
    };
    eprintln!(
        "sandswim: running {} ({}), outputs in {}",
        loaded.source,
        loaded.scene.medium.kind(),
        out_dir.display()
    );
    let summary = sandswim::run::run_scene(&loaded, &out_dir, &opts)?;
    report(&summary, &out_dir);
    Ok(())
}

fn report(summary: &sandswim::output::summary::Summary, out_dir: &std::path::Path) {
    let fmt = |v: Option<f64>| v.map_or("n/a".to_string(), |x| format!("{x:.4}"));
    println!(
        "done: {:.3} s simulated in {:.1} s wall ({} steps)\n  forward speed {} m/s, \
         wave speed {} m/s, eta {}, {} body lengths/cycle\n  joint tracking rms {} rad\n  \
         summary: {}",
        summary.sim_time_s,
        summary.wall_time_s,
        summary.steps,
        fmt(summary.forward_speed_m_s),
        fmt(summary.wave_speed_m_s),
        fmt(summary.eta),
        fmt(summary.body_lengths_per_cycle),
        summary
            .joint_tracking_rms_rad
            .map_or("n/a".into(), |x| format!("{x:.2e}")),
        out_dir.join("summary.json").display()
    );
}
