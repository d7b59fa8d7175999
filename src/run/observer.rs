//! The CLI's observer of a running simulation: progress (bar or log lines), VTK snapshots
//! at a fixed simulated-time cadence, the energy time series, and the final state.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use accrete_output::{OutputError, OwnedSnapshot, SnapshotSeries};
use accrete_runner::files::{self, snapshot_of, Collector};
use accrete_runner::RunResult;
use accrete_sph::{Observer, Progress, Simulation};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Steps of the progress bar (it shows the fraction of `t_end` done after contact).
const BAR_LENGTH: u64 = 10_000;
/// Wall time between plain log lines when stderr is not a terminal.
const LOG_INTERVAL: Duration = Duration::from_secs(10);

enum Reporter {
    Bar(ProgressBar),
    Log { last: Instant, last_fraction: f64 },
    Quiet,
}

/// Watches a run; everything it writes goes under the output directory.
pub struct CliObserver<'a> {
    particles: usize,
    started: Instant,
    reporter: Reporter,
    /// Porosity is 1 − ρ/ρ_s; `None` for a solid (non-porous) material.
    solid_density: Option<f64>,
    snapshots: Option<SnapshotSeries>,
    snapshot_every: f64,
    next_snapshot: f64,
    /// The time series and the final state, for the run's files.
    pub collected: Collector,
    t_end: f64,
    /// First output failure; the run is cancelled through `cancel` when one happens.
    pub error: Option<OutputError>,
    cancel: &'a AtomicBool,
    /// Number of a signal (SIGTERM, SIGINT) asking to stop; 0 while none came.
    stop_signal: Arc<AtomicUsize>,
    /// (signal, simulated time, planned end time) once the run was stopped by a signal.
    pub stopped: Option<(usize, f64, Option<f64>)>,
}

impl<'a> CliObserver<'a> {
    /// `snapshot_every`: simulated seconds between `.vtu` snapshots, `None` for none.
    pub fn new(
        out: PathBuf,
        scenario: &accrete_sph::Scenario,
        snapshot_every: Option<f64>,
        cancel: &'a AtomicBool,
    ) -> Self {
        let reporter = if std::io::stderr().is_terminal() {
            let bar = ProgressBar::with_draw_target(Some(BAR_LENGTH), ProgressDrawTarget::stderr_with_hz(4));
            bar.set_style(
                ProgressStyle::with_template(
                    "{spinner} [{elapsed_precise}] {bar:32.cyan/blue} {percent:>3}% {msg}  ETA {eta}",
                )
                .expect("static template is valid")
                .progress_chars("=> "),
            );
            Reporter::Bar(bar)
        } else {
            Reporter::Log { last: Instant::now(), last_fraction: 0.0 }
        };
        CliObserver {
            particles: 0,
            started: Instant::now(),
            reporter,
            solid_density: files::solid_density(scenario),
            snapshots: snapshot_every.map(|_| SnapshotSeries::new(out, "snapshot", accrete_output::Encoding::Binary)),
            snapshot_every: snapshot_every.unwrap_or(f64::INFINITY),
            next_snapshot: 0.0,
            collected: Collector::new(scenario),
            t_end: scenario.t_end,
            error: None,
            cancel,
            stop_signal: Arc::new(AtomicUsize::new(0)),
            stopped: None,
        }
    }

    /// Stop the run cleanly (with a result of the state reached) once `signal` is non-zero.
    pub fn stop_on(mut self, signal: Arc<AtomicUsize>) -> Self {
        self.stop_signal = signal;
        self
    }

    /// Turn progress output off (tests, `--quiet`).
    pub fn quiet(mut self) -> Self {
        self.reporter = Reporter::Quiet;
        self
    }

    /// Write the state before the first step as the first snapshot (the kernel calls
    /// observers only after steps).
    pub fn write_initial(&mut self, snap: &OwnedSnapshot) {
        if let Some(series) = self.snapshots.as_mut() {
            match series.write(&snap.view()) {
                Ok(_) => self.next_snapshot = snap.time + self.snapshot_every,
                Err(e) => self.fail(e),
            }
        }
    }

    /// Give the final state its particles' fragments (found by the analysis after the
    /// run) and write the last snapshot again with them.
    pub fn label_final_fragments(&mut self, result: &RunResult) {
        let Some(state) = self.collected.final_state.as_mut() else { return };
        files::label_fragments(state, result);
        if let Some(series) = self.snapshots.as_mut() {
            if let Err(e) = series.rewrite_last(&state.view()) {
                if self.error.is_none() {
                    self.error = Some(e);
                }
            }
        }
    }

    /// Snapshots written so far.
    pub fn snapshot_count(&self) -> usize {
        self.snapshots.as_ref().map_or(0, |s| s.entries().len())
    }

    /// Stop the progress bar so later output is not overdrawn.
    pub fn finish(&mut self) {
        if let Reporter::Bar(bar) = &self.reporter {
            bar.finish_and_clear();
        }
    }

    fn fail(&mut self, e: OutputError) {
        if self.error.is_none() {
            self.error = Some(e);
        }
        // Keep the output and the run consistent: a run whose snapshots cannot be
        // written is stopped rather than silently finished without them.
        self.cancel.store(true, Ordering::Relaxed);
    }

    fn rate(&self, step: u64) -> f64 {
        let wall = self.started.elapsed().as_secs_f64();
        if wall > 0.0 {
            step as f64 * self.particles as f64 / wall
        } else {
            0.0
        }
    }
}

pub use accrete_runner::files::particles_snapshot;

impl Observer for CliObserver<'_> {
    fn on_step(&mut self, sim: &Simulation) {
        if self.particles == 0 {
            self.particles = sim.particles().len();
        }
        let signal = self.stop_signal.load(Ordering::Relaxed);
        if signal != 0 && self.stopped.is_none() {
            // The kernel ends after this step and returns its summary: the result then
            // describes the state reached (marked as stopped early in result.json).
            sim.request_stop();
            let planned = sim.contact_time().map(|tc| tc + self.t_end);
            self.stopped = Some((signal, sim.time(), planned));
        }
        // A settled stop is asked for by the runner before this observer sees the step.
        let finished = sim.is_finished() || sim.stop_was_requested() || self.stopped.is_some();
        self.collected.on_step(sim, finished);
        // The t = 0 state is written by `write_initial` before the run; the cadence goes on
        // from there.
        let due = (sim.time() >= self.next_snapshot || finished) && self.error.is_none();
        if let (true, Some(series)) = (due, self.snapshots.as_mut()) {
            let snap = match (finished, &self.collected.final_state) {
                (true, Some(state)) => state.clone(),
                _ => snapshot_of(sim, self.solid_density),
            };
            if let Err(e) = series.write(&snap.view()) {
                self.fail(e);
            }
            // Cadence counted from the start; a long step may skip a slot, never bunch up.
            while self.next_snapshot <= sim.time() {
                self.next_snapshot += self.snapshot_every;
            }
        }
    }

    fn on_progress(&mut self, p: &Progress) {
        let rate = self.rate(p.step);
        let after = match p.contact_time {
            Some(tc) => format!("{:.4}/{:.4} s after contact", p.time - tc, p.t_end),
            None => "before contact".to_string(),
        };
        match &mut self.reporter {
            Reporter::Bar(bar) => {
                bar.set_position((p.fraction * BAR_LENGTH as f64) as u64);
                bar.set_message(format!(
                    "t = {:.4} s ({after}) · step {} · {} particle-steps/s",
                    p.time,
                    p.step,
                    si(rate)
                ));
            }
            Reporter::Log { last, last_fraction } => {
                let done = p.fraction >= 1.0;
                if last.elapsed() >= LOG_INTERVAL || (done && *last_fraction < 1.0) {
                    let wall = self.started.elapsed().as_secs_f64();
                    let eta = if p.fraction > 0.0 && !done {
                        format!("ETA {:.0} s", wall * (1.0 - p.fraction) / p.fraction)
                    } else {
                        String::new()
                    };
                    eprintln!(
                        "[{wall:8.1} s] {:5.1} %  step {}  t = {:.5} s ({after})  dt = {:.2e} s  {} particle-steps/s  {eta}",
                        100.0 * p.fraction,
                        p.step,
                        p.time,
                        p.dt,
                        si(rate)
                    );
                    *last = Instant::now();
                    *last_fraction = p.fraction;
                }
            }
            Reporter::Quiet => {}
        }
    }
}

/// 1234567 → "1.23 M".
pub fn si(x: f64) -> String {
    if x >= 1e9 {
        format!("{:.2} G", x / 1e9)
    } else if x >= 1e6 {
        format!("{:.2} M", x / 1e6)
    } else if x >= 1e3 {
        format!("{:.1} k", x / 1e3)
    } else {
        format!("{x:.0}")
    }
}
