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
        /// Resolve the scene's time step (`time.dt_s = "auto"` with its reasoning), print it
        /// as summary.json's `time_step` object and stop: nothing is simulated or written.
        #[arg(long)]
        dry_run: bool,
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
    /// The intruder experiment: a body dragged at a prescribed velocity through a DEM bed;
    /// drag.csv, summary.json and a plot of force against travel.
    Drag {
        /// Drag spec (TOML): bed, intruder, motion (see docs/drag.md "The intruder experiment").
        spec: PathBuf,
        /// Override a spec value: key.path=value (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
    },
    /// Fit the RFT law's coefficients to DEM rod drags; write the coefficient file and a plot.
    CalibrateRft {
        /// Calibration spec (TOML): bed, rod, drag angles and depths (not with --refit).
        spec: Option<PathBuf>,
        /// Coefficient file to write (TOML); the plot goes next to it (.svg, .png).
        #[arg(long)]
        out: PathBuf,
        /// Fit again to the [[data]] of this coefficient file instead of running drags.
        #[arg(long, conflicts_with = "spec")]
        refit: Option<PathBuf>,
        /// Fit the rod law to the link forces of these DEM swims instead (run directories
        /// written with output.link_states and output.link_wrenches; repeatable).
        #[arg(long = "from-swim", value_name = "DIR", conflicts_with_all = ["spec", "refit"])]
        from_swim: Vec<PathBuf>,
        /// With --from-swim: score the fitted law on these swims too (not fitted; repeatable).
        #[arg(long = "held-out", value_name = "DIR", requires = "from_swim")]
        held_out: Vec<PathBuf>,
        /// With --from-swim: drop the constraint that the law reproduce the swims' total force
        /// along the heading (a plain least squares on the link forces).
        #[arg(long, requires = "from_swim")]
        unbalanced: bool,
        /// The law to fit: "area" (per-area, on surface elements) or "rod" (per length).
        #[arg(long, default_value = "area")]
        form: sandswim::study::rft_calibrate::Form,
    },
    /// Run a parameter sweep (one run per point, a table and a plot), or merge shard tables.
    Sweep(SweepArgs),
    /// Speed against accuracy: a scene at a ladder of fidelities, tradeoff.csv and the chart.
    Tradeoff {
        /// A study file with [[rungs]] (name + overrides each), or a scene (its dt ladder).
        study: PathBuf,
        /// Output directory: run-000/, …, tradeoff.csv, tradeoff.svg/.png.
        #[arg(long)]
        out: PathBuf,
        /// Run only the rungs with index % N == I (I/N); then `--collect` makes the table.
        #[arg(long, value_name = "I/N", conflicts_with = "collect")]
        shard: Option<String>,
        /// Make tradeoff.csv and the chart from the runs already in OUT, running nothing. A
        /// rung with no run directory keeps its row of the tradeoff.csv already in OUT if its
        /// index, name and overrides match.
        #[arg(long)]
        collect: bool,
    },
    /// Where methods fail: stability and accuracy maps (a CSV and a chart each).
    #[command(subcommand)]
    Stability(StabilityCmd),
}

#[derive(Subcommand)]
enum StabilityCmd {
    /// DEM error against dt/t_c (elastic gas energy, binary-collision restitution) and the
    /// watchdog's trip point.
    Dem {
        #[arg(long)]
        out: PathBuf,
        /// dt/t_c values (comma-separated).
        #[arg(
            long,
            default_value = "0.005,0.01,0.02,0.05,0.1,0.15,0.2,0.3,0.5,0.7,1.0"
        )]
        dt_over_tc: String,
        /// Gas velocity scale (m/s): components uniform in ±speed/2.
        #[arg(long, default_value_t = 1.0)]
        speed: f64,
        /// Steps of the gas at each dt.
        #[arg(long, default_value_t = 4000)]
        steps: u64,
    },
    /// Servo tracking against kp × dt (kd = kp·0.01 s).
    ServoGains {
        #[arg(long)]
        out: PathBuf,
        /// Base scene.
        #[arg(long, default_value = "configs/vacuum.toml")]
        scene: PathBuf,
        /// kp values (N·m/rad, comma-separated).
        #[arg(long, default_value = "48,480,4800,48000")]
        kp: String,
        /// dt values (s, comma-separated).
        #[arg(long, default_value = "1e-5,3e-5,1e-4,3e-4,1e-3,3e-3,1e-2,3e-2")]
        dt: String,
        /// Overrides of every run (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE", default_values = ["time.duration_s=1.5"])]
        set: Vec<String>,
        /// Tracking rms (rad) above which a point counts as collapsed.
        #[arg(long, default_value_t = 0.05)]
        threshold_rad: f64,
    },
    /// Servo tracking against wave frequency × amplitude (speed/torque saturation).
    ServoSaturation {
        #[arg(long)]
        out: PathBuf,
        /// Base scene.
        #[arg(long, default_value = "configs/vacuum.toml")]
        scene: PathBuf,
        /// Frequencies (Hz, comma-separated).
        #[arg(long, default_value = "0.5,0.8,1,1.2,1.5,2,3")]
        frequency: String,
        /// A/λ values (comma-separated).
        #[arg(long, default_value = "0.1,0.2")]
        amplitude: String,
        /// Overrides of every run (repeatable).
        #[arg(
            long = "set",
            value_name = "KEY=VALUE",
            default_values = ["time.duration_s=3.0", "controller.ramp_s=1.0", "time.dt_s=5e-5"]
        )]
        set: Vec<String>,
        /// Tracking rms (rad) above which a point counts as collapsed.
        #[arg(long, default_value_t = 0.05)]
        threshold_rad: f64,
    },
    /// Media (override sets, e.g. DEM and RFT) compared along axes of scene parameters.
    Media {
        /// Study file: base, [[media]] (name + overrides), [[axes]] (name, values, set).
        study: PathBuf,
        #[arg(long)]
        out: PathBuf,
    },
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
    /// Runs at a time (default: one per core when every run's medium is single-threaded —
    /// RFT, floor, vacuum — else 1). sweep.csv is the same, in run order, for any number.
    #[arg(long)]
    jobs: Option<usize>,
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
    /// An RFT scene (default: the paper scene with the swim-fitted rod law) at a ladder of
    /// time steps, one thread: simulated s per wall and CPU s, µs per step, the step's split,
    /// η and speed against the finest dt.
    Rft {
        /// Scene file (default: configs/paper-rft-rod-ends.toml with
        /// medium.coefficients="rft-swim-plastic6mm.toml").
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Override a scene value: key.path=value (repeatable), as in `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Time steps (s), comma-separated.
        #[arg(long, value_delimiter = ',', default_values_t = sandswim::bench::rft::DEFAULT_DTS)]
        dt: Vec<f64>,
        /// Also write the ladder as CSV to this file.
        #[arg(long)]
        csv: Option<PathBuf>,
    },
    /// A minimal articulated-body (Featherstone) step of the built-in 7-link chain: the floor
    /// a multibody step could reach (bench only; runs use the rapier multibody).
    Aba {
        /// Steps to time.
        #[arg(long, default_value_t = 200_000)]
        steps: u64,
        /// Time step (s).
        #[arg(long, default_value_t = 1e-3)]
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
    // under mpirun every rank runs the whole program (docs/lammps.md "Beyond one machine")
    if sandswim::parallel::launched_by_mpi() {
        if !cfg!(feature = "lammps") {
            eprintln!(
                "warning: started by an MPI launcher, but this sandswim was built without the \
                 \"lammps\" feature: every process runs the whole scene alone"
            );
        } else if let Err(e) = sandswim::parallel::init() {
            eprintln!("error: {e}");
            return ExitCode::from(e.exit_code() as u8);
        }
    }
    match dispatch(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let (rank, ranks) = (sandswim::parallel::rank(), sandswim::parallel::size());
            if ranks > 1 {
                eprintln!("error (MPI rank {rank} of {ranks}): {e}");
                // An error one rank found alone leaves the others waiting in a collective
                // call: end them all, after a moment in which the other ranks' own messages
                // (a collective error is reported by every rank) reach the terminal.
                std::thread::sleep(std::time::Duration::from_secs(1));
                sandswim::parallel::abort_others(e.exit_code());
            } else {
                eprintln!("error: {e}");
            }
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
            dry_run,
        } => {
            if dry_run {
                dry_run_step(scene, set)
            } else {
                run(scene, set, out, checkpoint_every)
            }
        }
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
        Command::Drag { spec, set, out } => drag(&spec, &set, &out),
        Command::CalibrateRft {
            from_swim,
            held_out,
            unbalanced,
            out,
            form,
            ..
        } if !from_swim.is_empty() => {
            calibrate_rft_from_swims(&from_swim, &held_out, &out, form, !unbalanced)
        }
        Command::CalibrateRft {
            spec,
            out,
            refit,
            form,
            ..
        } => calibrate_rft(spec.as_deref(), refit.as_deref(), &out, form),
        Command::Tradeoff {
            study,
            out,
            shard,
            collect,
        } => tradeoff(study, out, shard, collect),
        Command::Stability(c) => stability(c),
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
        Command::Bench(BenchCmd::Rft {
            scene,
            set,
            dt,
            csv,
        }) => {
            let rows = sandswim::bench::rft::bench_rft(&sandswim::bench::rft::RftBenchOptions {
                scene,
                set,
                dts: dt,
            })?;
            print!("{}", sandswim::bench::rft::table(&rows));
            if let Some(path) = csv {
                sandswim::bench::rft::write_csv(&path, &rows)?;
            }
            Ok(())
        }
        Command::Bench(BenchCmd::Aba { steps, dt }) => {
            let r = sandswim::bench::aba::bench_aba(steps, dt)?;
            println!(
                "articulated-body step ({} links, {} dofs), dt {:e} s: {} steps in {:.3} s wall, \
                 {} CPU\n  {:.3} µs per step (wall), {} per step (CPU)",
                r.links,
                r.dofs,
                r.dt_s,
                r.steps,
                r.wall_s,
                r.cpu_s.map_or("n/a".into(), |c| format!("{c:.3} s")),
                r.us_per_step,
                r.cpu_us_per_step
                    .map_or("n/a".into(), |c| format!("{c:.3} µs")),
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

fn drag(spec: &std::path::Path, set: &[String], out: &std::path::Path) -> sandswim::Result<()> {
    use sandswim::study::drag::{cases, run, spec::LoadedDragSpec};
    let l = LoadedDragSpec::load(spec, set)?;
    eprintln!(
        "sandswim: drag {} ({} cases), outputs in {}",
        spec.display(),
        cases(&l).len(),
        out.display()
    );
    let stop = interrupt_flag();
    let results = run(&l, out, Some(&stop))?;
    for r in &results {
        let (d, lift) = (r.drag(), r.lift());
        println!(
            "depth {} m, speed {} m/s: drag {:.4} ± {:.4} N, lift {:.4} ± {:.4} N",
            r.case.depth_m, r.case.speed_m_s, d.mean, d.std_error, lift.mean, lift.std_error
        );
    }
    Ok(())
}

fn calibrate_rft_from_swims(
    train: &[PathBuf],
    held_out: &[PathBuf],
    out: &std::path::Path,
    form: sandswim::study::rft_calibrate::Form,
    balance: bool,
) -> sandswim::Result<()> {
    use sandswim::study::rft_calibrate::swim_fit::calibrate_from_swims;
    eprintln!(
        "sandswim: fitting the RFT rod law ({form:?} form) to the link forces of {} swim(s), \
         coefficients to {}",
        train.len(),
        out.display()
    );
    let c = calibrate_from_swims(train, held_out, out, form, balance)?;
    let (l, f) = (c.fit.law, &c.fit);
    println!(
        "per length at {} m: C_S⊥ = {:.3} N/m, C_F⊥ = {:.3} N/m, γ₀ = {}, p⊥ = {:.1}; \
         C_F∥ = {:.3} N/m, C_S∥ = {:.3} N/m, p∥ = {:.1}; end faces {} m",
        l.reference_depth_m,
        l.c_s_perp_n_m,
        l.c_f_perp_n_m,
        l.gamma0,
        l.depth_exponent_perp,
        l.c_f_par_n_m,
        l.c_s_par_n_m,
        l.depth_exponent_par,
        l.end_face_width_m
    );
    println!(
        "fit: {} rows, residual rms {:.4} N, R² Fx {:.3}, Fy {:.3}, Tz/r_g {:.3}",
        f.rows, f.residual_rms_n, f.r2[0], f.r2[1], f.r2[2]
    );
    for (src, rms, r2) in &c.held_out {
        println!(
            "held out {src}: residual rms {rms:.4} N, R² Fx {:.3}, Fy {:.3}, Tz/r_g {:.3}",
            r2[0], r2[1], r2[2]
        );
    }
    println!("wrote {}", out.display());
    Ok(())
}

fn calibrate_rft(
    spec: Option<&std::path::Path>,
    refit: Option<&std::path::Path>,
    out: &std::path::Path,
    form: sandswim::study::rft_calibrate::Form,
) -> sandswim::Result<()> {
    use sandswim::medium::rft::{Law, LawUncertainty};
    use sandswim::study::rft_calibrate::{calibrate, refit as refit_file, LoadedSpec};
    let c = match (spec, refit) {
        (_, Some(file)) => {
            eprintln!(
                "sandswim: refitting RFT ({form:?} form) to the data of {}, coefficients to {}",
                file.display(),
                out.display()
            );
            refit_file(file, out, form)?
        }
        (Some(spec), None) => {
            let l = LoadedSpec::load(spec)?;
            eprintln!(
                "sandswim: calibrating RFT ({form:?} form) from {} ({} drags), coefficients to {}",
                spec.display(),
                l.rods().len(),
                out.display()
            );
            calibrate(&l, out, form)?
        }
        (None, None) => {
            return Err(sandswim::Error::input(
                "calibrate-rft: give SPEC.toml (run drags) or --refit FILE.toml (fit its data)",
            ))
        }
    };
    let coeffs = match (c.fit.law, c.fit.sigma) {
        (Law::Area(law), LawUncertainty::Area(s)) => format!(
            "C_S = {:.4e} ± {:.1e} N/m³, C_F = {:.4e} ± {:.1e} N/m³, γ₀ = {:.3} ± {:.3}",
            law.c_s_n_m3, s.c_s_n_m3, law.c_f_n_m3, s.c_f_n_m3, law.gamma0, s.gamma0
        ),
        (Law::Rod(l), LawUncertainty::Rod(s)) => format!(
            "per length at {} m: C_S⊥ = {:.3} ± {:.3} N/m, C_F⊥ = {:.3} ± {:.3} N/m, \
             γ₀ = {:.3} ± {:.3}, p⊥ = {:.3} ± {:.3};\n  C_F∥ = {:.3} ± {:.3} N/m, \
             C_S∥ = {:.3} ± {:.3} N/m, p∥ = {:.3} ± {:.3}",
            l.reference_depth_m,
            l.c_s_perp_n_m,
            s.c_s_perp_n_m,
            l.c_f_perp_n_m,
            s.c_f_perp_n_m,
            l.gamma0,
            s.gamma0,
            l.depth_exponent_perp,
            s.depth_exponent_perp,
            l.c_f_par_n_m,
            s.c_f_par_n_m,
            l.c_s_par_n_m,
            s.c_s_par_n_m,
            l.depth_exponent_par,
            s.depth_exponent_par
        ),
        _ => unreachable!("a fit's uncertainty has its law's form"),
    };
    println!(
        "done: {} points ({}-particle bed), {:.0} s wall\n  {coeffs}\n  residual rms {:.4} N\n  \
         coefficients: {}",
        c.measured.len(),
        c.particles,
        c.wall_s,
        c.fit.residual_rms_n,
        out.display()
    );
    Ok(())
}

fn sweep(a: SweepArgs) -> sandswim::Result<()> {
    use sandswim::study::sweep::{self, Shard, Sweep};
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
    let mut opts = sweep_opts(shard);
    opts.jobs = a.jobs.map(|j| j.max(1));
    let o = sweep::run_sweep(&sw, &out, &opts)?;
    println!("done: {} runs, table {}", o.runs, o.table.display());
    Ok(())
}

fn sweep_opts(
    shard: Option<sandswim::study::sweep::Shard>,
) -> sandswim::study::sweep::SweepOptions {
    sandswim::study::sweep::SweepOptions {
        shard,
        progress: std::io::stderr().is_terminal(),
        interrupt: Some(interrupt_flag()),
        // the studies built on sweeps (tradeoff, stability) time their runs: one at a time
        jobs: Some(1),
    }
}

fn tradeoff(
    study: PathBuf,
    out: PathBuf,
    shard: Option<String>,
    collect: bool,
) -> sandswim::Result<()> {
    use sandswim::study::tradeoff::{self, Tradeoff};
    let shard = shard
        .as_deref()
        .map(str::parse::<sandswim::study::sweep::Shard>)
        .transpose()?;
    let t = Tradeoff::load(&study)?;
    let table = if collect {
        tradeoff::collect(&t, &out)?
    } else {
        eprintln!(
            "sandswim: tradeoff {} ({} rungs), outputs in {}",
            study.display(),
            t.sweep.runs.len(),
            out.display()
        );
        match tradeoff::run(&t, &out, &sweep_opts(shard)) {
            Ok(Some(table)) => table,
            Ok(None) => {
                println!(
                    "shard done; when all shards are: sandswim tradeoff {} --out {} --collect",
                    study.display(),
                    out.display()
                );
                return Ok(());
            }
            Err(e) => {
                if out.join("tradeoff.csv").is_file() {
                    eprintln!(
                        "tradeoff.csv written with the failed rung(s): {}",
                        out.join("tradeoff.csv").display()
                    );
                }
                return Err(e);
            }
        }
    };
    let fmt = |v: Option<f64>| v.map_or("n/a".to_string(), |x| format!("{x:+.3}"));
    for r in &table.rungs {
        println!(
            "{:>2} {:<40} {:>10.3e} wall s/sim s  eta {:<8}  rel. error {}",
            r.index,
            r.name,
            r.wall_s_per_sim_s,
            r.eta.map_or("n/a".to_string(), |x| format!("{x:.4}")),
            if r.index == table.reference {
                "(reference)".to_string()
            } else {
                fmt(r.rel_err_eta)
            }
        );
    }
    println!("table: {}", table.csv.display());
    Ok(())
}

fn stability(c: StabilityCmd) -> sandswim::Result<()> {
    use sandswim::study::stability::{self, dem, media, servo};
    match c {
        StabilityCmd::Dem {
            out,
            dt_over_tc,
            speed,
            steps,
        } => {
            let ratios = stability::parse_list("--dt-over-tc", &dt_over_tc)?;
            if !(speed.is_finite() && speed > 0.0) || steps == 0 {
                return Err(sandswim::Error::input(format!(
                    "stability dem: --speed {speed} must be > 0 and --steps {steps} ≥ 1"
                )));
            }
            let m = dem::map(&ratios, speed, steps)?;
            dem::write(&m, &out)?;
            let first_trip = m.points.iter().find(|p| p.gas.tripped.is_some());
            println!(
                "t_c = {:.4e} s; reported stable limit dt/t_c = {}; first trip at dt/t_c = {}\n  table: {}",
                m.t_c,
                m.stable_limit_over_tc,
                first_trip.map_or("none".to_string(), |p| format!("{}", p.dt_over_tc)),
                out.join("stability-dem.csv").display()
            );
            Ok(())
        }
        StabilityCmd::ServoGains {
            out,
            scene,
            kp,
            dt,
            set,
            threshold_rad,
        } => {
            let kps = stability::parse_list("--kp", &kp)?;
            let dts = stability::parse_list("--dt", &dt)?;
            let spec = servo::ServoMapSpec {
                scene: &scene,
                set,
                threshold_rad,
            };
            let pts = servo::gains(&spec, &kps, &dts, &out, &sweep_opts(None))?;
            for p in &pts {
                println!(
                    "kp {:>8} dt {:>8.1e}: tracking rms {}{}",
                    p.a,
                    p.b,
                    p.run
                        .f("joint_tracking_rms_rad")
                        .map_or("n/a".into(), |x| format!("{x:.3e} rad")),
                    if p.collapsed { "  COLLAPSED" } else { "" }
                );
            }
            println!("table: {}", out.join("servo-gains.csv").display());
            Ok(())
        }
        StabilityCmd::ServoSaturation {
            out,
            scene,
            frequency,
            amplitude,
            set,
            threshold_rad,
        } => {
            let fs = stability::parse_list("--frequency", &frequency)?;
            let amps = stability::parse_list("--amplitude", &amplitude)?;
            let spec = servo::ServoMapSpec {
                scene: &scene,
                set,
                threshold_rad,
            };
            let pts = servo::saturation(&spec, &fs, &amps, &out, &sweep_opts(None))?;
            for p in &pts {
                println!(
                    "A/λ {:<5} f {:>5} Hz: speed demand {} rad/s, tracking rms {}{}",
                    p.b,
                    p.a,
                    p.run
                        .f("joint_amplitude_rad")
                        .map_or("n/a".into(), |th| format!(
                            "{:.2}",
                            2.0 * std::f64::consts::PI * p.a * th
                        )),
                    p.run
                        .f("joint_tracking_rms_rad")
                        .map_or("n/a".into(), |x| format!("{x:.3e} rad")),
                    if p.collapsed { "  COLLAPSED" } else { "" }
                );
            }
            println!("table: {}", out.join("servo-saturation.csv").display());
            Ok(())
        }
        StabilityCmd::Media { study, out } => {
            let pts = media::run(&study, &out, &sweep_opts(None))?;
            for p in &pts {
                println!(
                    "{} = {:<8} {:<12} eta {:<10} divergence {}",
                    p.axis,
                    p.x,
                    p.medium,
                    p.eta.map_or("n/a".into(), |x| format!("{x:.4}")),
                    p.divergence.map_or("n/a".into(), |x| format!("{x:+.3}"))
                );
            }
            println!("table: {}", out.join("media.csv").display());
            Ok(())
        }
    }
}

/// `sandswim run --dry-run`: the scene's step as the set-up resolves it.
fn dry_run_step(scene: Option<PathBuf>, set: Vec<String>) -> sandswim::Result<()> {
    let loaded = match &scene {
        Some(p) => LoadedScene::from_file(p, &set)?,
        None => LoadedScene::builtin_default(&set)?,
    };
    let step = sandswim::setup::resolve_time_step(&loaded)?;
    let json =
        serde_json::to_string_pretty(&step).map_err(|e| sandswim::Error::run(e.to_string()))?;
    println!("{json}");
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
    if loaded.scene.medium.kind() == "lammps" {
        sandswim::parallel::init()?;
    }
    let out_dir = out.unwrap_or_else(|| PathBuf::from("out").join(loaded.name()));
    // Under MPI rank 0 alone writes the outputs; the other ranks run the same robot and write
    // theirs into a scratch folder that is removed at the end.
    let rank = sandswim::parallel::rank();
    let (out_dir, scratch) = if rank > 0 {
        let d = std::env::temp_dir().join(format!("sandswim-rank{rank}-{}", std::process::id()));
        (d.clone(), Some(d))
    } else {
        (out_dir, None)
    };
    let opts = sandswim::run::RunOptions {
        progress: rank == 0 && std::io::stderr().is_terminal(),
        interrupt: Some(interrupt_flag()),
        checkpoint_every_s: checkpoint_every,
    };
    if rank == 0 {
        let ranks = sandswim::parallel::size();
        let on = if ranks > 1 {
            format!(" on {ranks} MPI ranks")
        } else {
            String::new()
        };
        eprintln!(
            "sandswim: running {} ({}){on}, outputs in {}",
            loaded.source,
            loaded.scene.medium.kind(),
            out_dir.display()
        );
    }
    let result = sandswim::run::run_scene(&loaded, &out_dir, &opts);
    if let Some(d) = scratch {
        let _ = std::fs::remove_dir_all(d);
        return result.map(|_| ());
    }
    report(&result?, &out_dir);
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
