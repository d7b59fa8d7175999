//! `accrete serve` (HTTP API and workers) and `accrete work` (workers only, no HTTP), both
//! from `accrete-service`.

use std::future::Future;
use std::io::IsTerminal;
use std::process::ExitCode;

use accrete_service::{Config, StartError, WorkConfig};

#[derive(clap::Args)]
pub struct ServeArgs {
    #[command(flatten)]
    config: Config,
}

#[derive(clap::Args)]
pub struct WorkArgs {
    #[command(flatten)]
    config: WorkConfig,
}

pub fn serve(args: ServeArgs) -> ExitCode {
    block_on(accrete_service::serve(args.config))
}

pub fn work(args: WorkArgs) -> ExitCode {
    block_on(accrete_service::work(args.config))
}

/// Logs to stderr (`RUST_LOG` refines them; default: info; colours only on a terminal, not
/// in Slurm log files or container logs), then run `service` on a multi-threaded runtime
/// until it returns.
fn block_on(service: impl Future<Output = Result<(), StartError>>) -> ExitCode {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info,sqlx=warn"));
    let ansi = std::io::stderr().is_terminal();
    tracing_subscriber::fmt().with_env_filter(filter).with_ansi(ansi).with_writer(std::io::stderr).init();
    let runtime = match tokio::runtime::Builder::new_multi_thread().enable_all().build() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("error: cannot start the async runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    match runtime.block_on(service) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
