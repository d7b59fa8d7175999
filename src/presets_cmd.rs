//! `accrete presets`: the named scenarios `accrete run --preset NAME` accepts.

use std::process::ExitCode;

pub fn list() -> ExitCode {
    let presets = accrete_runner::presets::list();
    let width = presets.iter().map(|p| p.name.len()).max().unwrap_or(0);
    for p in &presets {
        println!("{:<width$}  {}", p.name, p.description);
    }
    println!();
    println!("Each is scenarios/NAME.toml in the repository: copy one and edit it, then `accrete run FILE.toml`.");
    println!("Run one with `accrete run --preset NAME [--particles N] [--t-end SECONDS]`.");
    ExitCode::SUCCESS
}
