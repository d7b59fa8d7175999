//! Solid-body SPH for porous, elastic-plastic ice agglomerates.
//!
//! This crate owns the simulation core and nothing else: particles (structure of arrays),
//! the smoothing kernel, the neighbour search, one module per physical term (continuity,
//! corrected velocity gradient, Jaumann stress rate, Sirono equation of state, von Mises
//! plasticity, momentum with artificial viscosity), the adaptive integrators, close-packed
//! sphere setup, per-step diagnostics, and the [`Scenario`] that defines a run. It does no
//! I/O and has no async: a service or CLI drives it through [`Simulation::run`] with an
//! [`Observer`] for progress and an `AtomicBool` for cancellation. The physics follows
//! `docs/model.md`.

pub mod builders;
pub mod diagnostics;
pub mod kernel;
pub mod material;
pub mod neighbours;
pub mod numerics;
pub mod particles;
pub mod scenario;
pub mod setup;
pub mod simulation;
pub mod skips;
pub mod terms;
mod validate;

mod symmetry;

pub use diagnostics::Diagnostics;
pub use diagnostics::StepLimit;
pub use material::{Branch, Material, MaterialSpec};
pub use particles::Particles;
pub use scenario::{Scenario, ScenarioError};
pub use simulation::{
    FailureKind, Observer, Progress, RunSummary, Simulation, SimulationError, TimeBins, ENERGY_GAIN_LIMIT,
};
pub use skips::{SettledStop, StopRule, Symmetry};
