//! One accrete run end to end: the named presets (`scenarios/*.toml`), sweep axes applied
//! to a scenario, running a scenario through the SPH kernel on its own thread pool with
//! progress, cancellation and panic isolation, and the serialisable [`RunResult`] /
//! [`RunFailure`] that `result.json` and the service store — identified by the code version
//! and the scenario's content hash — and, in [`files`], the files of a run, written one way
//! for `accrete run` and the service's workers. The physics is the kernel's (`accrete-sph`), the
//! science the analysis crate's (`accrete-analysis`); this crate only joins them.

pub mod axes;
pub mod evidence;
pub mod files;
mod identity;
pub mod presets;
pub mod profiles;
mod result;
mod run;

pub use accrete_sph::{Observer, Progress, Scenario, ScenarioError};
pub use identity::{canonical_json, code_version, model_version, scenario_hash};
pub use presets::PresetInfo;
pub use result::{EndReason, EnergyBudget, FailureKind, Remnant, RunDiagnostics, RunEnd, RunFailure, RunResult};
pub use run::{run, run_with_analysis, AnalysisOptions, RunOptions};
