//! `accrete serve`: the sweep service (HTTP API and workers) from `accrete-service`.

use std::io::IsTerminal;
use std::process::ExitCode;

use accrete_service::Config;

#[derive(clap::Args)]
pub struct ServeArgs {
    #[command(flatten)]
    config: Config,
}

pub fn serve(args: ServeArgs) -> ExitCode {
    // Logs go to stderr; `RUST_LOG` refines them (default: info).
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info,sqlx=warn"));
    // Colours only on a terminal: a log redirected to a file or journald stays plain text.
    let ansi = std::io::stderr().is_terminal();
    tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).with_ansi(ansi).init();
    let runtime = match tokio::runtime::Builder::new_multi_thread().enable_all().build() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("error: cannot start the async runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    match runtime.block_on(accrete_service::serve(args.config)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
