//! The skips as a user gets them: stop when settled and mirror symmetry chosen
//! automatically, through `accrete_runner::run` on the study's head-on case at a test
//! resolution (300 particles per body).

use std::sync::atomic::AtomicBool;

use accrete_runner::profiles::Profile;
use accrete_runner::{presets, run, EndReason, RunOptions, RunResult};
use accrete_sph::{Scenario, SettledStop, StopRule};

fn head_on(t_end: Option<f64>) -> Scenario {
    presets::resolve("study-v20-b0", Some(300), t_end).unwrap()
}

fn go(scenario: &Scenario) -> RunResult {
    run(scenario, &RunOptions { threads: Some(2) }, &mut (), &AtomicBool::new(false)).unwrap()
}

/// A run stopped as settled is classified as settled (the stop and the classifier use one
/// test on the same samples), ends at a sample time inside [min_fraction · t_end, t_end),
/// and has the class of the run to t_end. At 300 particles per body the grazing case
/// (b = 1.2 m) bounces and its parts fly apart freely after ~0.23 s of the 0.662 s; the
/// head-on case rings in contact until the end and is not stopped.
#[test]
fn stop_when_settled_agrees_with_the_classifier() {
    let full_scenario = presets::resolve("study-v20-b1.2", Some(300), None).unwrap();
    let mut stopping = full_scenario.clone();
    stopping.stop = StopRule::Settled(SettledStop::default());
    let (full, early) = (go(&full_scenario), go(&stopping));
    eprintln!(
        "full: {:?} Q {:.5} steps {}; stopped: {:?} at {:?} s, Q {:.5} steps {}",
        full.outcome.class,
        full.q,
        full.diagnostics.steps,
        early.outcome.class,
        early.ended.time_after_contact,
        early.q,
        early.diagnostics.steps
    );
    assert_eq!(full.ended.reason, EndReason::EndTime);
    assert_eq!(early.ended.reason, EndReason::Settled);
    let at = early.ended.time_after_contact.unwrap();
    assert!(at >= 0.25 * stopping.t_end && at < stopping.t_end, "stopped at {at}");
    let last_sample = early.motion_history.last().unwrap().time_after_contact;
    assert!((last_sample - at).abs() < 1e-12, "the stop comes right after a sample ({last_sample} vs {at})");
    assert_eq!(
        early.outcome.settled,
        Some(true),
        "stopped as settled, classified as settled: {:?}",
        early.outcome.settledness
    );
    assert_eq!(early.outcome.class, full.outcome.class);
    assert!(early.diagnostics.steps < full.diagnostics.steps);
    assert_eq!(early.analysis.settle.energy_change_fraction, SettledStop::default().energy_change_fraction);
}

/// The service's and the command line's observers keep the final state (for the density
/// figures and the final snapshot) when the run ends; a run stopped as settled ends on the
/// step that asked for the stop, and the observer must know that step is the last.
#[test]
fn a_run_stopped_as_settled_keeps_its_final_state() {
    struct Keeper(accrete_runner::files::Collector);
    impl accrete_sph::Observer for Keeper {
        fn on_step(&mut self, sim: &accrete_sph::Simulation) {
            self.0.on_step(sim, sim.is_finished() || sim.stop_was_requested());
        }
    }
    let mut scenario = presets::resolve("study-v20-b1.2", Some(300), None).unwrap();
    scenario.stop = StopRule::Settled(SettledStop::default());
    let mut keeper = Keeper(accrete_runner::files::Collector::new(&scenario));
    let result = run(&scenario, &RunOptions { threads: Some(2) }, &mut keeper, &AtomicBool::new(false)).unwrap();
    assert_eq!(result.ended.reason, EndReason::Settled);
    let state = keeper.0.final_state.expect("the final state of a run stopped as settled");
    assert!(
        (state.time - result.diagnostics.final_time).abs() < 1e-12,
        "{} vs {}",
        state.time,
        result.diagnostics.final_time
    );
}

/// Still approaching at t_end: nothing settles, so the rule changes nothing.
#[test]
fn a_run_that_cannot_settle_runs_to_t_end() {
    let mut scenario = head_on(Some(0.05));
    scenario.stop = StopRule::Settled(SettledStop::default());
    let result = go(&scenario);
    assert_eq!(result.ended.reason, EndReason::EndTime);
    assert_eq!(result.outcome.settled, Some(false));
    assert!((result.ended.time_after_contact.unwrap() - 0.05).abs() < 1e-9);
}

/// `symmetry = "auto"` on the head-on case integrates a quarter of the particles (the
/// contact plane and the plane of motion) and gives the full run's Q, steps and class back
/// to the round-off bound of the kernel's own mirror tests (only the summation order
/// differs).
#[test]
fn auto_symmetry_quarters_the_work_of_a_head_on_run() {
    let full_scenario = head_on(Some(0.03));
    let mut auto = full_scenario.clone();
    Profile::Skips.apply(&mut auto);
    auto.stop = StopRule::EndTime;
    let (full, half) = (go(&full_scenario), go(&auto));
    assert_eq!(full.diagnostics.particles, half.diagnostics.particles);
    assert_eq!(full.diagnostics.steps, half.diagnostics.steps);
    assert!((full.q - half.q).abs() < 1e-9, "Q {} vs {}", full.q, half.q);
    assert_eq!(full.outcome.class, half.outcome.class);
}
