//! `accrete bench`: the convergence benchmark (run time against error) and the long
//! stability stress tests. The work is in `accrete-bench`; this module parses arguments,
//! runs the cases and writes the files.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use accrete_bench::convergence::{self, Measurement};
use accrete_bench::{profiles, report, stability, time_bins};
use accrete_runner::profiles::Profile;
use accrete_sph::numerics::TimeBinning;
use accrete_sph::{SettledStop, StopRule};

#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    #[command(subcommand)]
    pub command: BenchCommand,
}

#[derive(clap::Subcommand, Debug)]
pub enum BenchCommand {
    /// Resolution ladder (and numerics variations) of one preset: CSV, markdown, PNG.
    Convergence(ConvergenceArgs),
    /// Long stability stress tests: sphere at rest, spinning sphere, jittered lattice,
    /// grid of extreme inputs.
    Stability(StabilityArgs),
    /// Kernel throughput (particle-steps/s) of the porous study material over whole runs.
    Throughput(ThroughputArgs),
    /// The run profiles (skips, screening) against the full settings on the study setups:
    /// class agreement, errors in Q and remnant density, wall time.
    Profiles(ProfilesArgs),
    /// What individual (block) time steps would save: the particles' own stable steps in
    /// power-of-two bins, sampled over whole runs of the given presets.
    TimeBins(TimeBinsArgs),
}

#[derive(clap::Args, Debug)]
pub struct TimeBinsArgs {
    /// Presets to run, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "study-v20-b0,study-v20-b0.8")]
    pub presets: Vec<String>,
    /// Particles per body.
    #[arg(long, default_value_t = 4000)]
    pub particles: u64,
    /// Run profile of the runs (full, skips, screening).
    #[arg(long, default_value = "full")]
    pub profile: Profile,
    /// Sample the bins every this many steps.
    #[arg(long, default_value_t = 50)]
    pub every: u64,
    /// Bin each particle no higher than its neighbours' wave bins as well
    /// (`numerics.time_bins.pair_signal`); the run itself keeps the global step.
    #[arg(long = "pair-signal")]
    pub pair_signal: bool,
    /// Worker threads [default: all cores].
    #[arg(long)]
    pub threads: Option<usize>,
    /// Output directory (time-bins.md, time-bins.json).
    #[arg(long, default_value = "bench-time-bins")]
    pub out: PathBuf,
}

#[derive(clap::Args, Debug)]
pub struct ThroughputArgs {
    /// Particles per body, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "4000,11500")]
    pub particles: Vec<u64>,
    /// Simulated time after contact [default: the preset's 0.662 s].
    #[arg(long = "t-end")]
    pub t_end: Option<f64>,
    /// Worker threads [default: all cores].
    #[arg(long)]
    pub threads: Option<usize>,
}

#[derive(clap::Args, Debug)]
pub struct ProfilesArgs {
    /// Presets to compare, comma separated [default: the study's ten setups].
    #[arg(long, value_delimiter = ',')]
    pub presets: Vec<String>,
    /// Particles per body.
    #[arg(long, default_value_t = 1000)]
    pub particles: u64,
    /// Profiles to compare with the full settings, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "skips,screening")]
    pub profiles: Vec<Profile>,
    /// Worker threads per run [default: all cores].
    #[arg(long)]
    pub threads: Option<usize>,
    /// Run the profiles with individual time steps up to 2^LEVEL global steps
    /// (`numerics.time_bins`, limiter one bin); the full runs keep the global step.
    #[arg(long = "time-bins", value_name = "LEVEL")]
    pub time_bins: Option<u32>,
    /// With --time-bins: each particle's bin also capped at its neighbours' wave bins
    /// (`numerics.time_bins.pair_signal`).
    #[arg(long = "pair-signal", requires = "time_bins")]
    pub pair_signal: bool,
    /// Output directory (runs are cached in OUT/runs).
    #[arg(long, default_value = "bench-profiles")]
    pub out: PathBuf,
    /// Reuse any run stored under OUT/runs with the same label, even from another code
    /// version (by default only runs of this code version and scenario are reused).
    #[arg(long = "reuse-runs")]
    pub reuse_runs: bool,
}

#[derive(clap::Args, Debug)]
pub struct ConvergenceArgs {
    /// Preset to run (`accrete presets` lists them).
    #[arg(long, default_value = "study-v20-b0")]
    pub preset: String,
    /// Particles per (larger) body of the ladder's runs, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "500,1000,2000,4000,8000,11500")]
    pub particles: Vec<u64>,
    /// Simulated time after contact [default: the preset's].
    #[arg(long = "t-end")]
    pub t_end: Option<f64>,
    /// Worker threads per run [default: all cores].
    #[arg(long)]
    pub threads: Option<usize>,
    /// Output directory.
    #[arg(long, default_value = "bench-convergence")]
    pub out: PathBuf,
    /// Also run the numerics variations at this particle count per body.
    #[arg(long = "variations-at")]
    pub variations_at: Option<u64>,
    /// Skip the ladder (only the variations).
    #[arg(long = "no-ladder")]
    pub no_ladder: bool,
    /// Also run every ladder resolution with "stop when settled" and compare.
    #[arg(long)]
    pub settle: bool,
    /// Also run every ladder resolution with individual time steps up to 2^LEVEL global
    /// steps (`numerics.time_bins.max_level`) and compare them with the global step.
    #[arg(long = "time-bins", value_name = "LEVEL")]
    pub time_bins: Option<u32>,
    /// Reuse any run stored under OUT/runs with the same label, even from another code
    /// version (by default only runs of this code version and scenario are reused).
    #[arg(long = "reuse-runs")]
    pub reuse_runs: bool,
}

#[derive(clap::Args, Debug)]
pub struct StabilityArgs {
    /// Output directory.
    #[arg(long, default_value = "bench-stability")]
    pub out: PathBuf,
    /// Particles of the single-sphere cases.
    #[arg(long, default_value_t = 500)]
    pub particles: u64,
    /// Revolutions of the spinning sphere.
    #[arg(long, default_value_t = 4.0)]
    pub revolutions: f64,
    /// Steps of the sphere at rest.
    #[arg(long = "rest-steps", default_value_t = 10_000)]
    pub rest_steps: u64,
    /// Worker threads [default: all cores].
    #[arg(long)]
    pub threads: Option<usize>,
    /// Particles in the larger body of the extreme-input grid.
    #[arg(long = "grid-particles", default_value_t = 300)]
    pub grid_particles: u64,
    /// Skip the extreme-input grid.
    #[arg(long = "no-grid")]
    pub no_grid: bool,
}

pub fn bench(args: BenchArgs) -> ExitCode {
    let outcome = match args.command {
        BenchCommand::Convergence(a) => convergence_cmd(&a),
        BenchCommand::Stability(a) => stability_cmd(&a),
        BenchCommand::Throughput(a) => throughput_cmd(&a),
        BenchCommand::Profiles(a) => profiles_cmd(&a),
        BenchCommand::TimeBins(a) => time_bins_cmd(&a),
    };
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}

fn write(path: &Path, text: &str) -> Result<(), String> {
    std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    eprintln!("wrote {}", path.display());
    Ok(())
}

/// CSV, markdown and plot of a set of runs against `reference`.
fn write_set(
    out: &Path,
    stem: &str,
    title: &str,
    runs: &[Measurement],
    reference: &Measurement,
    ladder: bool,
) -> Result<String, String> {
    let errors = convergence::errors_against(runs, reference, ladder);
    write(&out.join(format!("{stem}.csv")), &report::measurements_csv(runs, &errors))?;
    let md = report::measurements_markdown(runs, &errors);
    write(&out.join(format!("{stem}.md")), &md)?;
    let png = out.join(format!("{stem}.png"));
    match report::error_plot(&png, title, runs, &errors) {
        Ok(()) => eprintln!("wrote {}", png.display()),
        Err(e) => eprintln!("no plot {}: {e}", png.display()),
    }
    Ok(md)
}

fn convergence_cmd(a: &ConvergenceArgs) -> Result<(), String> {
    let base = accrete_runner::presets::resolve(&a.preset, None, a.t_end).map_err(|e| e.to_string())?;
    let cache = a.out.join("runs");
    let reuse = if a.reuse_runs { convergence::Reuse::SameLabel } else { convergence::Reuse::SameHash };
    std::fs::create_dir_all(&cache).map_err(|e| format!("cannot create {}: {e}", cache.display()))?;
    let mut sorted = a.particles.clone();
    sorted.sort_unstable();
    let mut ladder = Vec::new();
    if !a.no_ladder {
        for spec in convergence::ladder(&base, &sorted) {
            eprintln!("ladder {} {}", a.preset, spec.label);
            ladder.push(convergence::measure_run(&spec, a.threads, Some(&cache), reuse));
        }
        let reference = convergence::finest(&ladder).ok_or("no run of the ladder succeeded")?.clone();
        let title = format!("{}: error against wall time (reference {})", a.preset, reference.label);
        let md = write_set(&a.out, "convergence", &title, &ladder, &reference, true)?;
        println!("{md}");
        if a.settle {
            let mut settled = Vec::new();
            for mut spec in convergence::ladder(&base, &sorted) {
                eprintln!("settle {} {}", a.preset, spec.label);
                spec.scenario.stop = StopRule::Settled(SettledStop::default());
                spec.label = format!("{} settled", spec.label);
                settled.push(convergence::measure_run(&spec, a.threads, Some(&cache), reuse));
            }
            let mut both: Vec<Measurement> = Vec::new();
            for (full, early) in ladder.iter().zip(settled) {
                both.push(full.clone());
                both.push(early);
            }
            let title = format!("{}: stop when settled against fixed end time", a.preset);
            println!("{}", write_set(&a.out, "settle", &title, &both, &reference, false)?);
        }
        if let Some(level) = a.time_bins {
            let mut both: Vec<Measurement> = Vec::new();
            for (global, mut spec) in ladder.iter().zip(convergence::ladder(&base, &sorted)) {
                eprintln!("time bins {} {}", a.preset, spec.label);
                spec.scenario.numerics.time_bins.max_level = level;
                spec.label = format!("{} bins 2^{level}", spec.label);
                both.push(global.clone());
                both.push(convergence::measure_run(&spec, a.threads, Some(&cache), reuse));
            }
            let title = format!("{}: individual time steps (up to 2^{level}) against the global step", a.preset);
            println!("{}", write_set(&a.out, "time-bins", &title, &both, &reference, false)?);
        }
    }
    if let Some(n) = a.variations_at {
        let mut runs = Vec::new();
        for spec in convergence::numerics_variations(&base, n) {
            eprintln!("variation {} {} at N={n}", a.preset, spec.label);
            runs.push(convergence::measure_run(&spec, a.threads, Some(&cache), reuse));
        }
        let baseline = runs[0].clone();
        let title = format!("{}: numerics variations at N={n} against the baseline", a.preset);
        println!("{}", write_set(&a.out, "variations", &title, &runs, &baseline, false)?);
        if let Some(reference) = convergence::finest(&ladder).filter(|r| r.particles_per_body > n) {
            let title = format!("{}: numerics variations at N={n} against {}", a.preset, reference.label);
            let reference = reference.clone();
            println!("{}", write_set(&a.out, "variations-vs-reference", &title, &runs, &reference, false)?);
        }
    }
    Ok(())
}

fn stability_cmd(a: &StabilityArgs) -> Result<(), String> {
    std::fs::create_dir_all(&a.out).map_err(|e| format!("cannot create {}: {e}", a.out.display()))?;
    let options = stability::StabilityOptions {
        particles: a.particles,
        revolutions: a.revolutions,
        rest_steps: a.rest_steps,
        grid_particles: a.grid_particles,
        grid: !a.no_grid,
    };
    let report = stability::run_all(&options, a.threads).map_err(|e| e.to_string())?;
    let json = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
    write(&a.out.join("stability.json"), &json)?;
    let md = stability::markdown(&report);
    write(&a.out.join("stability.md"), &md)?;
    println!("{md}");
    Ok(())
}

fn throughput_cmd(a: &ThroughputArgs) -> Result<(), String> {
    let runs = profiles::throughput(&a.particles, a.t_end, a.threads)?;
    if let Some(failed) = runs.iter().find_map(|m| m.failure.as_ref()) {
        return Err(format!("a run failed: {failed}"));
    }
    println!("{}", profiles::throughput_markdown(&runs));
    Ok(())
}

fn time_bins_cmd(a: &TimeBinsArgs) -> Result<(), String> {
    let mut reports = Vec::new();
    for preset in &a.presets {
        let base = accrete_runner::presets::resolve(preset, None, None).map_err(|e| e.to_string())?;
        eprintln!("time bins {preset} N={}", a.particles);
        let mut run = profiles::spec(&base, preset, a.particles, a.profile);
        if a.pair_signal {
            run.scenario.numerics.time_bins.pair_signal = true;
            run.label.push_str("-signal");
        }
        reports.push(time_bins::measure(&run, a.every, a.threads)?);
    }
    std::fs::create_dir_all(&a.out).map_err(|e| format!("cannot create {}: {e}", a.out.display()))?;
    let json = serde_json::to_string_pretty(&reports).map_err(|e| e.to_string())?;
    write(&a.out.join("time-bins.json"), &json)?;
    let md = time_bins::markdown(&reports);
    write(&a.out.join("time-bins.md"), &md)?;
    println!("{md}");
    Ok(())
}

fn profiles_cmd(a: &ProfilesArgs) -> Result<(), String> {
    let presets: Vec<String> = if a.presets.is_empty() { profiles::study_presets() } else { a.presets.clone() };
    let cache = a.out.join("runs");
    std::fs::create_dir_all(&cache).map_err(|e| format!("cannot create {}: {e}", cache.display()))?;
    let reuse = if a.reuse_runs { convergence::Reuse::SameLabel } else { convergence::Reuse::SameHash };
    let bins =
        a.time_bins.map(|max_level| TimeBinning { max_level, pair_signal: a.pair_signal, ..TimeBinning::default() });
    let rows = profiles::compare(&presets, a.particles, &a.profiles, bins, a.threads, Some(&cache), reuse)?;
    let md = profiles::markdown(&rows);
    write(&a.out.join("profiles.md"), &md)?;
    println!("{md}");
    Ok(())
}
