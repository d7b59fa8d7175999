//! `accrete`: the command line on top of the workspace crates. Each subcommand lives in
//! its own module; this file only parses arguments and dispatches.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod bench;
mod presets_cmd;
mod run;
mod serve;
mod transfer_cmd;

#[derive(Parser)]
#[command(name = "accrete", version, about = "SPH collisions of porous ice agglomerates, run as parameter sweeps")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print the scenario after defaults and validation (TOML).
    Check {
        /// Scenario file (TOML or JSON).
        scenario: std::path::PathBuf,
    },
    /// Run one collision end to end and write results, snapshots and figures.
    Run(run::RunArgs),
    /// List the named scenarios that `run --preset` accepts.
    Presets,
    /// Benchmarks: `bench convergence` (run time against error), `bench stability` (long
    /// stress cases), `bench throughput` (particle-steps/s), `bench profiles` (skips and
    /// screening against full runs), `bench time-bins` (what block time steps would save).
    Bench(bench::BenchArgs),
    /// Start the sweep service: HTTP API and workers (see crates/service/README.md).
    Serve(serve::ServeArgs),
    /// Workers only, no HTTP listener: claim and compute runs from a shared database
    /// (cluster jobs, worker pods); SIGTERM/SIGINT give running claims back at once.
    Work(serve::WorkArgs),
    /// Write a sweep's spec and results as one portable file (JSON lines).
    Export(transfer_cmd::ExportArgs),
    /// Load exported sweeps into a database (SQLite or PostgreSQL); safe to repeat.
    Import(transfer_cmd::ImportArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Check { scenario } => check(&scenario),
        Command::Run(args) => run::run(args),
        Command::Presets => presets_cmd::list(),
        Command::Bench(args) => bench::bench(args),
        Command::Serve(args) => serve::serve(args),
        Command::Work(args) => serve::work(args),
        Command::Export(args) => transfer_cmd::export(args),
        Command::Import(args) => transfer_cmd::import(args),
    }
}

fn check(path: &std::path::Path) -> ExitCode {
    match accrete_sph::Scenario::from_path(path) {
        Ok(s) => {
            print!("{}", s.to_toml_string());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {}: {e}", path.display());
            ExitCode::FAILURE
        }
    }
}
