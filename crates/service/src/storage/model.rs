//! Plain data passed across the [`Store`](super::Store) interface.

use serde::{Deserialize, Serialize};

/// Milliseconds since the Unix epoch.
pub type Millis = i64;

/// Current wall-clock time in [`Millis`].
pub fn now_millis() -> Millis {
    let d = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap_or_default();
    d.as_millis() as Millis
}

/// Where a run is in its life: pending → running → succeeded, failed or cancelled (a failed
/// or cancelled run can be put back to pending).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum RunState {
    /// Waiting to be claimed (from `available_at` on).
    Pending,
    /// Claimed by a worker that holds its lease.
    Running,
    /// Has a result, computed or reused.
    Succeeded,
    /// Failed for good: not retryable, or out of attempts.
    Failed,
    /// Its sweep was cancelled before it finished.
    Cancelled,
}

impl RunState {
    /// Every state, in the order of a run's life.
    pub const ALL: [RunState; 5] =
        [RunState::Pending, RunState::Running, RunState::Succeeded, RunState::Failed, RunState::Cancelled];

    /// The name in the `state` column and in the API.
    pub fn as_str(self) -> &'static str {
        match self {
            RunState::Pending => "pending",
            RunState::Running => "running",
            RunState::Succeeded => "succeeded",
            RunState::Failed => "failed",
            RunState::Cancelled => "cancelled",
        }
    }

    /// The state of a name, if it is one.
    pub fn parse(s: &str) -> Option<RunState> {
        RunState::ALL.into_iter().find(|st| st.as_str() == s)
    }

    /// Nothing more will happen to the run unless someone retries it.
    pub fn is_terminal(self) -> bool {
        matches!(self, RunState::Succeeded | RunState::Failed | RunState::Cancelled)
    }
}

/// A `state` column holding none of the [`RunState`] names (the schema's CHECK forbids it).
#[derive(Debug, thiserror::Error)]
#[error("stored data is corrupt: unknown run state {0:?}")]
pub struct UnknownRunState(pub String);

impl TryFrom<String> for RunState {
    type Error = UnknownRunState;

    fn try_from(s: String) -> Result<Self, Self::Error> {
        RunState::parse(&s).ok_or(UnknownRunState(s))
    }
}

/// A validated sweep with its expanded grid, ready to store.
#[derive(Clone, Debug)]
pub struct NewSweep {
    /// As submitted.
    pub name: String,
    /// The request body in canonical form (sorted keys, no white space).
    pub request_json: String,
    /// The resolved base scenario, as JSON.
    pub base_json: String,
    /// The expanded axes (name and values), as JSON.
    pub axes_json: String,
    /// The `Idempotency-Key` header, if one was sent.
    pub idempotency_key: Option<String>,
    /// SHA-256 of `request_json`: the same key with another body is a conflict.
    pub request_hash: String,
    /// Attempts each run may take before a retryable failure is final.
    pub max_attempts: u32,
    /// When it was submitted.
    pub created_at: Millis,
    /// One per grid point.
    pub runs: Vec<NewRun>,
    /// The validated refinement (`plan::refinement::RefineSpec`), as JSON; `None`: no refinement.
    pub refine_json: Option<String>,
}

/// One grid point of a new sweep.
#[derive(Clone, Debug)]
pub struct NewRun {
    /// Position in the grid (the last axis varies fastest).
    pub point_index: u32,
    /// The axis values of this point, `{"v": 20, "b": 0.5}`.
    pub params_json: String,
    /// The full scenario of this point.
    pub scenario_json: String,
    /// Content hash of the scenario and the code version: equal hashes share a result.
    pub scenario_hash: String,
    /// Refinement level: 0 for the initial grid.
    pub level: u32,
    /// The lattice point (`plan::refinement::PointId::key`) on a sweep with refinement: unique per sweep.
    pub point_key: Option<String>,
}

/// What [`SweepStore::add_refined_points`](super::SweepStore::add_refined_points) did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RefineWrite {
    /// Points stored (`reused` of them with a known result, already succeeded).
    Added {
        /// Runs stored.
        runs: u64,
        /// Of which answered from a stored result.
        reused: u64,
    },
    /// No points to add: refinement is marked finished.
    Finished,
    /// The sweep changed since it was read (runs added, queued, cancelled) or refinement
    /// is over: nothing written.
    Stale,
}

/// What storing a sweep did.
#[derive(Clone, Debug, PartialEq)]
pub enum Created {
    /// Stored now.
    New {
        /// The new sweep.
        sweep_id: i64,
        /// Runs stored, one per grid point.
        runs: u64,
        /// Runs stored as succeeded with a result already known for their scenario hash.
        reused: u64,
    },
    /// The idempotency key was seen before with the same request.
    Existing {
        /// The sweep first stored with the key.
        sweep_id: i64,
    },
    /// The idempotency key was seen before with a different request.
    KeyConflict {
        /// The sweep first stored with the key.
        sweep_id: i64,
    },
}

/// Runs per state. The database counts in signed integers; a negative count fails to decode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, sqlx::FromRow, utoipa::ToSchema)]
#[schema(description = "Runs per state")]
pub struct StateCounts {
    /// Waiting to be claimed.
    #[sqlx(try_from = "i64")]
    pub pending: u64,
    /// Claimed by a worker.
    #[sqlx(try_from = "i64")]
    pub running: u64,
    /// With a result.
    #[sqlx(try_from = "i64")]
    pub succeeded: u64,
    /// Failed for good.
    #[sqlx(try_from = "i64")]
    pub failed: u64,
    /// Cancelled with their sweep.
    #[sqlx(try_from = "i64")]
    pub cancelled: u64,
}

impl StateCounts {
    /// All runs.
    pub fn total(&self) -> u64 {
        self.pending + self.running + self.succeeded + self.failed + self.cancelled
    }
}

/// A stored sweep with what its runs add up to.
#[derive(Clone, Debug, sqlx::FromRow)]
pub struct SweepRow {
    /// The sweep id.
    pub id: i64,
    /// As submitted.
    pub name: String,
    /// The resolved base scenario, as JSON.
    pub base_json: String,
    /// The expanded axes, as JSON.
    pub axes_json: String,
    /// Attempts each run may take.
    #[sqlx(try_from = "i64")]
    pub max_attempts: u32,
    /// When it was submitted.
    pub created_at: Millis,
    /// When it was cancelled, if it was.
    pub cancelled_at: Option<Millis>,
    /// Its runs per state.
    #[sqlx(flatten)]
    pub counts: StateCounts,
    /// Σ progress of runs computed here (not reused), each in [0, 1].
    pub work_done: f64,
    /// Σ (1 − progress) over pending and running runs.
    pub work_left: f64,
    /// When its first run started.
    pub first_started_at: Option<Millis>,
    /// When its last run finished.
    pub last_finished_at: Option<Millis>,
    /// Its refinement (`plan::refinement::RefineSpec` as JSON), if it has one.
    pub refine_json: Option<String>,
    /// When refinement found nothing more to add.
    pub refined_at: Option<Millis>,
    /// Runs added by refinement (level > 0).
    #[sqlx(try_from = "i64")]
    pub refined_points: u64,
}

/// A stored result, as joined to a run (the columns that clash with the run's are renamed):
/// the record and which attempt of which run wrote it, when.
#[derive(Clone, Debug, sqlx::FromRow)]
pub struct ResultRow {
    /// The result id.
    #[sqlx(rename = "result_id")]
    pub id: i64,
    /// The result itself.
    #[sqlx(flatten)]
    pub record: ResultRecord,
    /// The run whose attempt computed it (another run, when this one reused it).
    #[sqlx(rename = "result_run_id")]
    pub run_id: i64,
    /// That run's attempt.
    #[sqlx(rename = "result_attempt")]
    pub attempt: i64,
    /// When it was stored.
    #[sqlx(rename = "result_created_at")]
    pub created_at: Millis,
}

/// A stored run, with its result when it has one.
#[derive(Clone, Debug, sqlx::FromRow)]
pub struct RunRow {
    /// The run id.
    pub id: i64,
    /// Its sweep.
    pub sweep_id: i64,
    /// Its position in the sweep's grid.
    pub point_index: i64,
    /// Its axis values, as JSON.
    pub params_json: String,
    /// Its full scenario, as JSON.
    pub scenario_json: String,
    /// Content hash of the scenario and the code version.
    pub scenario_hash: String,
    /// Where it is in its life.
    #[sqlx(try_from = "String")]
    pub state: RunState,
    /// Claims so far: the fencing token of the current lease.
    pub attempt: i64,
    /// Attempts that ended in a retryable failure since the last manual retry.
    pub failures: i64,
    /// Attempts it may take.
    pub max_attempts: i64,
    /// When it may be claimed (later than now while backing off).
    pub available_at: Millis,
    /// While running: when the lease runs out unless a heartbeat extends it.
    pub lease_until: Option<Millis>,
    /// The worker holding it (`node:pid:index`), or the last one for a failed run.
    pub worker_id: Option<String>,
    /// The last heartbeat.
    pub heartbeat_at: Option<Millis>,
    /// Its sweep was cancelled while it ran: the worker stops at its next heartbeat.
    pub cancel_requested: bool,
    /// Fraction of the simulated time done, from the heartbeats.
    pub progress: f64,
    /// When the current or last attempt started.
    pub started_at: Option<Millis>,
    /// When it reached its final state.
    pub finished_at: Option<Millis>,
    /// Its result was computed by another run with the same scenario hash.
    pub reused: bool,
    /// The kind of the last failure ([`FailureKind::as_str`](super::FailureKind::as_str)).
    pub error_kind: Option<String>,
    /// What the last failure said.
    pub error_message: Option<String>,
    /// The kernel's diagnostics of the last failure, as JSON.
    pub error_json: Option<String>,
    /// Refinement level: 0 for the initial grid.
    pub level: i64,
    /// Decoded from the same joined row when the run has a result.
    #[sqlx(skip)]
    pub result: Option<ResultRow>,
}

/// One grid point of an outcome map.
#[derive(Clone, Debug, sqlx::FromRow)]
pub struct OutcomeCell {
    /// The run at this point.
    pub run_id: i64,
    /// Its position in the grid.
    pub point_index: i64,
    /// Its axis values, as JSON.
    pub params_json: String,
    /// The run's state.
    #[sqlx(try_from = "String")]
    pub state: RunState,
    /// The outcome class, once there is a result.
    pub class: Option<String>,
    /// Q, the kinetic-energy ratio.
    pub q: Option<f64>,
    /// Resolved fragments.
    pub fragment_count: Option<i64>,
    /// Mass of the largest fragment over the total.
    pub largest_remnant_mass_fraction: Option<f64>,
    /// Mean density of the largest fragment [kg/m³].
    pub largest_remnant_density: Option<f64>,
    /// The finer label, e.g. `perfect_sticking`.
    pub sub_label: Option<String>,
    /// Whether the outcome had settled at t_end (`None`: not assessed).
    pub settled: Option<bool>,
    /// Refinement level: 0 for the initial grid.
    pub level: i64,
    /// The lattice point on a sweep with refinement.
    pub point_key: Option<String>,
}

/// What cancelling a sweep did.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct CancelCounts {
    /// Pending runs now cancelled.
    pub cancelled: u64,
    /// Running runs asked to stop.
    pub stopping: u64,
}

/// What a manual retry of a run did.
#[derive(Clone, Debug, PartialEq)]
pub enum RetryOutcome {
    /// No such run.
    NotFound,
    /// Only failed and cancelled runs can be retried.
    NotRetryable(RunState),
    /// Back in the queue with a fresh retry budget.
    Requeued,
}

/// A computed result: the typed columns that outcome maps read, plus the full JSON. What a
/// worker stores, and what a [`ResultRow`] carries.
#[derive(Clone, Debug, sqlx::FromRow)]
pub struct ResultRecord {
    /// The scenario it is the result of.
    pub scenario_hash: String,
    /// The code that computed it.
    pub code_version: String,
    /// The outcome class (`sticking`, `bouncing`, …).
    pub class: String,
    /// Q = E_kin(end) / E_kin(start) in the centre-of-mass frame (NaN if nothing moved).
    pub q: f64,
    /// Resolved fragments (the full counts are in the JSON).
    pub fragment_count: i64,
    /// Mass of the largest fragment over the total.
    pub largest_remnant_mass_fraction: f64,
    /// Mean density of the largest fragment [kg/m³].
    pub largest_remnant_density: f64,
    /// Wall time of the computation [s].
    pub wall_seconds: f64,
    /// Particles × steps per wall-clock second.
    pub particle_steps_per_second: f64,
    /// The full `result.json`.
    pub result_json: String,
    /// The finer label, e.g. `perfect_sticking`.
    pub sub_label: Option<String>,
    /// Whether the outcome had settled at t_end (`None`: not assessed).
    pub settled: Option<bool>,
}

/// How a run succeeded.
#[derive(Clone, Debug)]
pub enum Completion {
    /// This attempt computed the result.
    Computed(ResultRecord),
    /// Another run already computed this scenario hash.
    Reused {
        /// That run's result.
        result_id: i64,
    },
}

/// The database-wide gauges of `/metrics`.
#[derive(Clone, Debug, Default, sqlx::FromRow)]
pub struct MetricsSnapshot {
    /// Runs per state.
    #[sqlx(flatten)]
    pub counts: StateCounts,
    /// Pending runs available to claim now.
    #[sqlx(try_from = "i64")]
    pub queue_depth: u64,
    /// Computed results stored (one per scenario hash).
    #[sqlx(try_from = "i64")]
    pub results: u64,
}

/// A file rendered at the end of a computed run, stored with its result.
#[derive(Clone, Debug, PartialEq)]
pub struct NewArtifact {
    /// File name, e.g. `final_density.png` (`[a-z0-9_.-]`, unique per result).
    pub name: String,
    /// Its media type, e.g. `image/png`.
    pub content_type: String,
    /// `Some("gzip")` when the stored bytes are compressed.
    pub content_encoding: Option<String>,
    /// The bytes, or where they are.
    pub body: ArtifactBody,
}

/// Where an artifact's bytes are kept.
#[derive(Clone, Debug, PartialEq)]
pub enum ArtifactBody {
    /// In the database (the default).
    Bytes(Vec<u8>),
    /// A file under the artifact directory.
    File {
        /// Relative to the artifact directory.
        path: String,
        /// In bytes.
        size: u64,
    },
}

impl NewArtifact {
    /// Stored bytes.
    pub fn size(&self) -> u64 {
        match &self.body {
            ArtifactBody::Bytes(b) => b.len() as u64,
            ArtifactBody::File { size, .. } => *size,
        }
    }
}

/// A stored artifact without its bytes.
#[derive(Clone, Debug, PartialEq, sqlx::FromRow)]
pub struct ArtifactInfo {
    /// File name, unique per result.
    pub name: String,
    /// Its media type.
    pub content_type: String,
    /// `Some("gzip")` when the stored bytes are compressed.
    pub content_encoding: Option<String>,
    /// Stored bytes (the compressed size for gzip).
    #[sqlx(try_from = "i64")]
    pub size: u64,
    /// When it was stored.
    pub created_at: Millis,
    /// Relative path under the artifact directory; `None` when the bytes are in the database.
    pub path: Option<String>,
}

/// A stored artifact with its bytes, when they are in the database.
#[derive(Clone, Debug, PartialEq, sqlx::FromRow)]
pub struct Artifact {
    /// What it is.
    #[sqlx(flatten)]
    pub info: ArtifactInfo,
    /// The bytes, when they are in the database (`None`: a file, see `info.path`).
    pub data: Option<Vec<u8>>,
}
