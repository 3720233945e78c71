use clap::{Parser, Subcommand};
use sandswim::cli_dem;

#[derive(Parser)]
#[command(name = "sandswim", version, about)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Build and settle a DEM bed from a TOML spec.
    Bed(cli_dem::BedArgs),
    /// Benchmarks.
    #[command(subcommand)]
    Bench(BenchCmd),
}

#[derive(Subcommand)]
enum BenchCmd {
    /// DEM particle throughput.
    Dem(cli_dem::BenchDemArgs),
}

fn main() {
    let cli = Cli::parse();
    let r = match &cli.cmd {
        Cmd::Bed(a) => cli_dem::run_bed(a),
        Cmd::Bench(BenchCmd::Dem(a)) => cli_dem::run_bench(a),
    };
    if let Err(e) = r {
        eprintln!("error: {e}");
        std::process::exit(e.exit_code());
    }
}
