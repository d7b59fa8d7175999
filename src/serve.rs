//! `accrete serve`: the sweep service (HTTP API and workers) from `accrete-service`.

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
    tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).init();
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
