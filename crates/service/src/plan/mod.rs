//! Sweep planning, the pure layer (no HTTP, no database, no async): a sweep request
//! checked field by field and expanded into grid points ([`sweep`]), what one point may
//! cost and the physical range of every scenario field ([`bounds`], [`ranges`]), and the
//! logic of adaptive refinement ([`refinement`]). It uses the runner's scenario tools
//! (presets, axes, content hashes) but never runs a simulation. Every error is a
//! [`PlanError`] naming the field to change; the HTTP layer turns it into a 422.

pub mod axis;
pub mod bounds;
pub mod ranges;
pub mod refinement;
pub mod sweep;
pub(crate) mod whole;

pub use axis::Axis;
pub use bounds::RunLimits;
pub use sweep::{Plan, Point, SweepLimits, SweepRequest};

/// A problem with one field: of the request (`axes[0].values[2]`) where planning reports
/// it, of the scenario (`setup.radii[0]`) where [`bounds`] and [`ranges`] do.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{field}: {problem}")]
pub struct PlanError {
    /// The field, as a JSON path of the request or a dotted scenario path.
    pub field: String,
    /// What is wrong with it.
    pub problem: String,
}

impl PlanError {
    /// A problem with `field`.
    pub fn new(field: impl Into<String>, problem: impl Into<String>) -> Self {
        PlanError { field: field.into(), problem: problem.into() }
    }
}
