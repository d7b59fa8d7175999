//! What the queue's operations on the [`Store`](super::Store) take and return: claims and
//! their leases (the fencing pair), heartbeat answers, and failed attempts with the kinds
//! of failure an attempt can have. The kinds are the queue's: the runner's own, and the
//! three only the service produces (a result it cannot store, a lease that expired, a
//! process that died); `work::queue::retry` decides which are tried again.

/// A run handed to a worker.
#[derive(Clone, Debug, sqlx::FromRow)]
pub struct Claim {
    /// The run claimed.
    pub run_id: i64,
    /// Its sweep.
    pub sweep_id: i64,
    /// This claim's attempt: the fencing token.
    pub attempt: i64,
    /// Retryable failures before this attempt.
    pub failures: i64,
    /// Attempts the run may take.
    pub max_attempts: i64,
    /// The scenario to compute.
    pub scenario_json: String,
    /// Its content hash.
    pub scenario_hash: String,
}

impl Claim {
    /// The lease this claim holds.
    pub fn lease(&self) -> Lease {
        Lease { run_id: self.run_id, attempt: self.attempt }
    }
}

/// The fencing pair: a run and the attempt that holds it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, sqlx::FromRow)]
pub struct Lease {
    /// The run.
    pub run_id: i64,
    /// The attempt that holds it.
    pub attempt: i64,
}

/// A running run found by the rescuer or start-up recovery.
#[derive(Clone, Debug, sqlx::FromRow)]
pub struct LeaseInfo {
    /// The run and the attempt seen running.
    #[sqlx(flatten)]
    pub lease: Lease,
    /// Retryable failures before this attempt.
    pub failures: i64,
    /// Attempts the run may take.
    pub max_attempts: i64,
    /// The worker that held it.
    pub worker_id: Option<String>,
}

/// The answer to a heartbeat.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HeartbeatReply {
    /// The lease is still ours and was extended.
    Held {
        /// The run's sweep was cancelled: stop at the next step.
        cancel_requested: bool,
    },
    /// Another attempt owns the run now (or it is no longer running): stop writing.
    Lost,
}

/// A failed attempt, as the queue records it (the kind goes into the text column
/// `error_kind`).
#[derive(Clone, Debug, PartialEq)]
pub struct FailureRecord {
    /// What kind of failure.
    pub kind: FailureKind,
    /// What went wrong, for a person.
    pub message: String,
    /// The kernel's diagnostics (step, time, last state), as JSON.
    pub diagnostics_json: Option<String>,
}

/// Why an attempt at a run failed, stored under its snake_case name in `error_kind` (and
/// shown so by the API and `/metrics`). The first seven are the runner's
/// ([`accrete_runner::FailureKind`]); the last three only the service produces.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FailureKind {
    /// The scenario does not validate, or a setting contradicts it.
    InvalidScenario,
    /// A value of the kernel (or of the analysis) became NaN or infinite.
    NonFinite,
    /// The adaptive time step fell below its floor.
    TimeStepCollapse,
    /// A density grew without bound.
    RunawayDensity,
    /// The kinetic energy grew past the energy put in: a numerical instability.
    EnergyGain,
    /// The run was asked to stop.
    Cancelled,
    /// The run's code panicked, or its thread pool could not be built.
    Panic,
    /// The run finished, but its result cannot be stored (a value the database refuses,
    /// such as an undefined Q).
    InvalidResult,
    /// The rescuer: the worker stopped heartbeating before its lease ran out.
    LeaseExpired,
    /// At start-up: the previous process of this node left the attempt running.
    WorkerLost,
}

impl FailureKind {
    /// The kinds only the service produces (after the runner's seven).
    const OWN: [FailureKind; 3] = [FailureKind::LeaseExpired, FailureKind::WorkerLost, FailureKind::InvalidResult];

    /// Every kind: the runner's, then the service's own (the OpenAPI document lists their
    /// names).
    pub fn all() -> impl Iterator<Item = FailureKind> {
        accrete_runner::FailureKind::ALL.into_iter().map(FailureKind::from).chain(Self::OWN)
    }

    /// The snake_case name, as stored.
    pub fn as_str(self) -> &'static str {
        match self {
            FailureKind::InvalidScenario => "invalid_scenario",
            FailureKind::NonFinite => "non_finite",
            FailureKind::TimeStepCollapse => "time_step_collapse",
            FailureKind::RunawayDensity => "runaway_density",
            FailureKind::EnergyGain => "energy_gain",
            FailureKind::Cancelled => "cancelled",
            FailureKind::Panic => "panic",
            FailureKind::InvalidResult => "invalid_result",
            FailureKind::LeaseExpired => "lease_expired",
            FailureKind::WorkerLost => "worker_lost",
        }
    }
}

impl From<accrete_runner::FailureKind> for FailureKind {
    fn from(kind: accrete_runner::FailureKind) -> Self {
        use accrete_runner::FailureKind as Run;
        match kind {
            Run::InvalidScenario => FailureKind::InvalidScenario,
            Run::NonFinite => FailureKind::NonFinite,
            Run::TimeStepCollapse => FailureKind::TimeStepCollapse,
            Run::RunawayDensity => FailureKind::RunawayDensity,
            Run::EnergyGain => FailureKind::EnergyGain,
            Run::Cancelled => FailureKind::Cancelled,
            Run::Panic => FailureKind::Panic,
        }
    }
}

impl std::fmt::Display for FailureKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::FailureKind;

    /// Stored rows and exports name failures by these strings: they must never change.
    #[test]
    fn stored_names_are_the_ones_databases_hold() {
        for kind in accrete_runner::FailureKind::ALL {
            assert_eq!(FailureKind::from(kind).as_str(), kind.as_str());
        }
        let own = [FailureKind::InvalidResult, FailureKind::LeaseExpired, FailureKind::WorkerLost];
        assert_eq!(own.map(FailureKind::as_str), ["invalid_result", "lease_expired", "worker_lost"]);
    }
}
