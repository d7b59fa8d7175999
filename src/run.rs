//! `accrete run`: one collision end to end — load a scenario file or a preset, apply the
//! command-line overrides, run it through `accrete_runner` with progress on stderr, then
//! write `result.json`, `timeseries.csv`, VTK snapshots (`snapshot_*.vtu`, `snapshot.pvd`),
//! PNG images of the final density and the energy/Q(t) plot, and print a summary table.

mod files;
mod observer;
mod summary;

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicUsize};
use std::sync::Arc;

use accrete_output::View;
use accrete_runner::files::{result_document, FigureOptions, StoppedEarly};
use accrete_runner::profiles::Profile;
use accrete_runner::{RunFailure, RunResult};
use accrete_sph::{Scenario, SettledStop, StopRule};

use files::prepare_out;
use observer::CliObserver;

/// Arguments of `accrete run`.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// Scenario file (TOML, or JSON by extension); or give --preset NAME instead.
    #[arg(conflicts_with = "preset")]
    pub scenario: Option<PathBuf>,
    /// Run a named preset instead of a file (`accrete presets` lists them).
    #[arg(long)]
    pub preset: Option<String>,
    /// Output directory [default: run-NAME in the current directory]. It must be empty or
    /// not exist yet, unless --overwrite is given.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Delete an earlier run's files (result.json, failure.json, figures, snapshots) from
    /// the output directory before running.
    #[arg(long)]
    pub overwrite: bool,
    /// Worker threads [default: all cores]. Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Particles in the larger body (replaces the scenario's resolution).
    #[arg(long, allow_negative_numbers = true)]
    pub particles: Option<u64>,
    /// Simulated time after first contact at which the run ends [s].
    #[arg(long = "t-end", allow_negative_numbers = true)]
    pub t_end: Option<f64>,
    /// Simulated seconds between VTK snapshots; 0 writes none [default: t_end / 20].
    #[arg(long = "snapshot-every", allow_negative_numbers = true)]
    pub snapshot_every: Option<f64>,
    /// Run profile: `full` (the scenario as written), `skips` (mirror symmetry where exact
    /// and stop when settled) or `screening` (the skips, Courant 0.6 and individual time
    /// steps); see docs/benchmarks.md for what each costs in accuracy.
    #[arg(long)]
    pub profile: Option<Profile>,
    /// End the run as soon as the outcome has settled (the classifier's own test, with its
    /// default tolerances) instead of at t_end; same as `stop = { when = "settled" }`.
    #[arg(long = "stop-when-settled")]
    pub stop_when_settled: bool,
    /// Fixed colour range of the density images, in g/cm³ (`0.1,0.3`), so that runs can be
    /// compared [default: from the run's own densities].
    #[arg(long = "density-range", value_parser = parse_density_range, allow_hyphen_values = true)]
    pub density_range: Option<(f64, f64)>,
    /// Direction the final images are seen from: x, y, z or a vector a,b,c.
    #[arg(long, default_value = "z")]
    pub view: View,
    /// No progress bar or log lines.
    #[arg(long, short)]
    pub quiet: bool,
}

/// A failure of the command with its message; printed as `error: ...`.
struct CliError(String);

impl<E: std::fmt::Display> From<E> for CliError {
    fn from(e: E) -> Self {
        CliError(e.to_string())
    }
}

pub fn run(args: RunArgs) -> ExitCode {
    match execute(&args) {
        Ok(code) => code,
        Err(CliError(message)) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}

/// Read and validate a scenario file, then apply the overrides; errors name the file,
/// the field and the problem.
fn load_file(path: &Path, particles: Option<u64>, t_end: Option<f64>) -> Result<Scenario, CliError> {
    let mut scenario = Scenario::from_path(path).map_err(|e| CliError(format!("{}: {e}", path.display())))?;
    if scenario.name.is_empty() {
        scenario.name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    }
    apply_overrides(&mut scenario, particles, t_end);
    scenario.validate().map_err(|e| CliError(format!("{} (with command-line overrides): {e}", path.display())))?;
    Ok(scenario)
}

fn apply_overrides(scenario: &mut Scenario, particles: Option<u64>, t_end: Option<f64>) {
    if let Some(n) = particles {
        scenario.resolution.particles = Some(n);
        scenario.resolution.spacing = None;
    }
    if let Some(t) = t_end {
        scenario.t_end = t;
    }
}

/// The scenario with the profile and the stop flag applied, validated again.
fn load(args: &RunArgs) -> Result<Scenario, CliError> {
    let mut scenario = load_scenario(args)?;
    if args.profile.is_none() && !args.stop_when_settled {
        return Ok(scenario);
    }
    if let Some(profile) = args.profile {
        profile.apply(&mut scenario);
    }
    if args.stop_when_settled && scenario.stop.is_end_time() {
        scenario.stop = StopRule::Settled(SettledStop::default());
    }
    scenario.validate().map_err(|e| CliError(format!("with --profile / --stop-when-settled: {e}")))?;
    Ok(scenario)
}

fn load_scenario(args: &RunArgs) -> Result<Scenario, CliError> {
    match (&args.preset, &args.scenario) {
        (Some(name), _) => {
            accrete_runner::presets::resolve(name, args.particles, args.t_end).map_err(|e| {
                // An unknown name is reported as such; a bad override names its field.
                if e.field == "preset" {
                    CliError(e.problem)
                } else {
                    CliError(format!("preset {name} (with command-line overrides): {e}"))
                }
            })
        }
        (None, Some(path)) => load_file(path, args.particles, args.t_end),
        (None, None) => Err(CliError(
            "nothing to run: give a scenario file (e.g. scenarios/study-v20-b0.toml) or --preset NAME \
             (`accrete presets` lists them)"
                .into(),
        )),
    }
}

fn execute(args: &RunArgs) -> Result<ExitCode, CliError> {
    check_args(args)?;
    let scenario = load(args)?;
    let name = if scenario.name.is_empty() { "scenario".to_string() } else { scenario.name.clone() };
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from(format!("run-{name}")));
    prepare_out(&out, args.overwrite)?;
    let snapshot_every = match args.snapshot_every {
        Some(0.0) => None,
        Some(t) => Some(t),
        None => Some(scenario.t_end / 20.0),
    };
    if !args.quiet {
        // accrete_runner::RunOptions takes None for "one per core"; this is for the log line.
        let threads = args.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
        eprintln!(
            "accrete {}: running {name} for {} s after contact on {threads} thread(s), writing to {}",
            env!("CARGO_PKG_VERSION"),
            scenario.t_end,
            out.display()
        );
    }
    let cancel = AtomicBool::new(false);
    let mut obs = observer(args, &out, &scenario, snapshot_every, &cancel)?;
    let options = accrete_runner::RunOptions { threads: args.threads };
    let outcome = accrete_runner::run(&scenario, &options, &mut obs, &cancel);
    obs.finish();
    if let Ok(result) = &outcome {
        obs.label_final_fragments(result);
    }

    let figures = write_figures(&out, &name, &obs, args, &scenario);
    let mut written = vec![];
    let (code, table) = write_outcome(&out, outcome, &obs, &mut written)?;
    let figures_ok = match figures {
        Ok(files) => {
            written.extend(files);
            true
        }
        Err(CliError(message)) => {
            eprintln!("error: {message}");
            false
        }
    };
    if obs.snapshot_count() > 0 {
        written.push(format!("snapshot.pvd + {} snapshot_*.vtu", obs.snapshot_count()));
    }
    let text = match &table {
        Ok(result) => summary::result_table(&name, result, &out, &written),
        Err(failure) => summary::failure_table(&name, failure, &out, &written),
    };
    println!("{text}");
    if let Some(e) = &obs.error {
        eprintln!("error: snapshots: {e}");
        return Ok(ExitCode::FAILURE);
    }
    Ok(if figures_ok { code } else { ExitCode::FAILURE })
}

/// The numeric arguments that clap cannot check.
fn check_args(args: &RunArgs) -> Result<(), CliError> {
    if let Some(t) = args.snapshot_every {
        if !(t.is_finite() && t >= 0.0) {
            return Err(CliError(format!("--snapshot-every: must be a number >= 0, got {t}")));
        }
    }
    if args.threads == Some(0) {
        return Err(CliError("--threads: must be at least 1".into()));
    }
    Ok(())
}

/// The observer of the run: progress as asked, stop on signals, and the state at t = 0 as
/// the first snapshot (the kernel calls observers only after steps).
fn observer<'a>(
    args: &RunArgs,
    out: &Path,
    scenario: &Scenario,
    snapshot_every: Option<f64>,
    cancel: &'a AtomicBool,
) -> Result<CliObserver<'a>, CliError> {
    let stop_signal = stop_on_signals()?;
    let mut obs = CliObserver::new(out.to_path_buf(), scenario, snapshot_every, cancel).stop_on(stop_signal);
    if args.quiet {
        obs = obs.quiet();
    }
    if snapshot_every.is_some() {
        // The state at t = 0 as the kernel builds it (rest density, initial velocities).
        let built = accrete_sph::setup::build(scenario);
        let h = scenario.numerics.smoothing_length_factor * built.spacing;
        let solid_density = accrete_runner::files::solid_density(scenario);
        obs.write_initial(&observer::particles_snapshot(&built.particles, 0.0, h, solid_density));
    }
    Ok(obs)
}

/// `result.json` (marked as stopped early after a signal) or `failure.json`; returns the
/// exit status and what the summary table shows.
fn write_outcome(
    out: &Path,
    outcome: Result<RunResult, RunFailure>,
    obs: &CliObserver,
    written: &mut Vec<String>,
) -> Result<(ExitCode, Result<RunResult, RunFailure>), CliError> {
    match outcome {
        Ok(result) => {
            let stopped = obs.stopped.map(|(signal, time, planned_time)| StoppedEarly {
                signal: signal_name(signal),
                time,
                planned_time,
            });
            write_json(&out.join("result.json"), &result_document(&result, stopped.as_ref())?)?;
            written.push("result.json".to_string());
            if let Some(s) = &stopped {
                eprintln!(
                    "stopped early by {} at t = {:.5} s: result.json describes the state reached",
                    s.signal, s.time
                );
            }
            // Stopped by a signal: the exit status says the run did not reach its end.
            let code = if stopped.is_some() { ExitCode::from(STOPPED_EXIT) } else { ExitCode::SUCCESS };
            Ok((code, Ok(result)))
        }
        Err(failure) => {
            write_json(&out.join("failure.json"), &failure)?;
            eprintln!("error: the run failed: {failure}");
            written.push("failure.json".to_string());
            Ok((ExitCode::FAILURE, Err(failure)))
        }
    }
}

/// Exit status of a run stopped by SIGTERM or SIGINT (the shell's 128 + SIGTERM).
const STOPPED_EXIT: u8 = 143;

/// The first SIGTERM or SIGINT (a Slurm time limit, Ctrl-C) sets the returned number and
/// the run stops cleanly after its current step; a second one ends the process at once.
fn stop_on_signals() -> Result<Arc<AtomicUsize>, CliError> {
    let signal = Arc::new(AtomicUsize::new(0));
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGINT, SIGTERM};
        let again = Arc::new(AtomicBool::new(false));
        for sig in [SIGTERM, SIGINT] {
            signal_hook::flag::register_conditional_shutdown(sig, 1, again.clone())?;
            signal_hook::flag::register(sig, again.clone())?;
            signal_hook::flag::register_usize(sig, signal.clone(), sig as usize)?;
        }
    }
    Ok(signal)
}

fn signal_name(signal: usize) -> String {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGINT, SIGTERM};
        match signal as i32 {
            SIGTERM => return "SIGTERM".into(),
            SIGINT => return "SIGINT".into(),
            _ => {}
        }
    }
    format!("signal {signal}")
}

fn parse_density_range(text: &str) -> Result<(f64, f64), String> {
    let (lo, hi) = text.split_once(',').ok_or("give two densities in g/cm³ as LOW,HIGH, e.g. 0.1,0.3")?;
    let number = |s: &str| s.trim().parse::<f64>().map_err(|_| format!("{s:?} is not a number"));
    let (lo, hi) = (number(lo)?, number(hi)?);
    if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi > lo) {
        return Err(format!("need 0 <= LOW < HIGH, got {lo},{hi}"));
    }
    Ok((lo, hi))
}

fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<(), CliError> {
    let text = serde_json::to_string_pretty(value)?;
    std::fs::write(path, text + "\n").map_err(|e| CliError(format!("cannot write {}: {e}", path.display())))
}

/// The time series (CSV and plot) and the final-state images; returns the file names.
fn write_figures(
    out: &Path,
    name: &str,
    obs: &CliObserver,
    args: &RunArgs,
    scenario: &Scenario,
) -> Result<Vec<String>, CliError> {
    let opts = FigureOptions {
        name: name.to_string(),
        view: args.view,
        // A fixed range (--density-range, in g/cm³) makes figures of several runs comparable.
        density_range: args.density_range.map(|(lo, hi)| (lo * 1000.0, hi * 1000.0)),
        initial_density: scenario.material.initial_density(),
    };
    Ok(accrete_runner::files::write_figures(out, &obs.collected, &opts)?)
}
