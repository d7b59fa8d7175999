//! `accrete export` and `accrete import`: a sweep's portable file (`accrete_service::transfer`)
//! out of one database and into another (SQLite or PostgreSQL), so a map can be computed
//! over several machines, sessions or cluster jobs, and published.

use std::path::PathBuf;
use std::process::ExitCode;

use accrete_service::config::database_url;
use accrete_service::storage::{self, now_millis};
use accrete_service::transfer;

#[derive(clap::Args)]
pub struct ExportArgs {
    /// The sweep's id.
    pub sweep: i64,
    /// Output file; `.gz` at the end compresses it [default: standard output].
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Database: `sqlite://PATH`, a plain file path, or `postgres://USER@HOST/DB`.
    #[arg(long, env = "ACCRETE_DATABASE_URL", default_value = "sqlite://accrete.db")]
    pub database_url: String,
}

#[derive(clap::Args)]
pub struct ImportArgs {
    /// Export files, or directories of `*.jsonl` / `*.jsonl.gz` files.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Database: `sqlite://PATH`, a plain file path, or `postgres://USER@HOST/DB`.
    #[arg(long, env = "ACCRETE_DATABASE_URL", default_value = "sqlite://accrete.db")]
    pub database_url: String,
}

fn runtime() -> std::io::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_current_thread().enable_all().build()
}

pub fn export(args: ExportArgs) -> ExitCode {
    let done = runtime().map_err(|e| e.to_string()).and_then(|rt| {
        rt.block_on(async {
            let store = storage::connect(&database_url(&args.database_url)).await.map_err(|e| e.to_string())?;
            let (sweep, runs) = store
                .export_sweep(args.sweep)
                .await
                .map_err(|e| e.to_string())?
                .ok_or_else(|| format!("no sweep with id {}", args.sweep))?;
            let text = transfer::write(&sweep, &runs, now_millis()).map_err(|e| e.to_string())?;
            match &args.out {
                None => {
                    use std::io::Write;
                    std::io::stdout().write_all(text.as_bytes()).map_err(|e| format!("standard output: {e}"))
                }
                Some(path) => {
                    let gzip = path.extension().is_some_and(|e| e == "gz");
                    let bytes = transfer::encode(&text, gzip).map_err(|e| e.to_string())?;
                    // Written beside and renamed: a reader never sees half a file.
                    let partial = path.with_extension("partial");
                    std::fs::write(&partial, &bytes)
                        .and_then(|()| std::fs::rename(&partial, path))
                        .map_err(|e| format!("{}: {e}", path.display()))?;
                    let done = runs.iter().filter(|r| r.result.is_some()).count();
                    eprintln!(
                        "sweep {}: {} runs ({done} with results) written to {}",
                        args.sweep,
                        runs.len(),
                        path.display()
                    );
                    Ok(())
                }
            }
        })
    });
    finish(done)
}

pub fn import(args: ImportArgs) -> ExitCode {
    let done = runtime().map_err(|e| e.to_string()).and_then(|rt| {
        rt.block_on(async {
            let store = storage::connect(&database_url(&args.database_url)).await.map_err(|e| e.to_string())?;
            for path in &args.files {
                let files = transfer::files_in(path).map_err(|e| format!("{}: {e}", path.display()))?;
                if files.is_empty() {
                    return Err(format!("{}: no *.jsonl or *.jsonl.gz files", path.display()));
                }
                for file in files {
                    let (parsed, r) = transfer::import_file(&store, &file).await.map_err(|e| e.to_string())?;
                    println!(
                        "{}: sweep {} ({}){}: {} runs added, {} completed, {} unchanged; {} results added",
                        file.display(),
                        r.sweep_id,
                        parsed.sweep.name,
                        if r.created { ", new" } else { "" },
                        r.runs_added,
                        r.runs_completed,
                        r.runs_unchanged,
                        r.results_added
                    );
                    if parsed.model_version != accrete_runner::model_version() {
                        println!(
                            "  note: computed with model {}, this build is model {}: its results are shown, \
                             but a sweep submitted with this build computes its points anew",
                            parsed.model_version,
                            accrete_runner::model_version()
                        );
                    }
                }
            }
            Ok(())
        })
    });
    finish(done)
}

fn finish(done: Result<(), String>) -> ExitCode {
    match done {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
