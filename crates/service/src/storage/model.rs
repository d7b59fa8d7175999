//! Plain data passed across the [`Store`](super::Store) interface.

pub use accrete_runner::FailureKind;
use serde::{Deserialize, Serialize};

/// Milliseconds since the Unix epoch.
pub type Millis = i64;

/// Current wall-clock time in [`Millis`].
pub fn now_millis() -> Millis {
    let d = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap_or_default();
    d.as_millis() as Millis
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunState {
    Pending,
    Running,
    Succeeded,
    Failed,
    Cancelled,
}

impl RunState {
    pub const ALL: [RunState; 5] =
        [RunState::Pending, RunState::Running, RunState::Succeeded, RunState::Failed, RunState::Cancelled];

    pub fn as_str(self) -> &'static str {
        match self {
            RunState::Pending => "pending",
            RunState::Running => "running",
            RunState::Succeeded => "succeeded",
            RunState::Failed => "failed",
            RunState::Cancelled => "cancelled",
        }
    }

    pub fn parse(s: &str) -> Option<RunState> {
        RunState::ALL.into_iter().find(|st| st.as_str() == s)
    }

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
    pub name: String,
    pub request_json: String,
    pub base_json: String,
    pub axes_json: String,
    pub idempotency_key: Option<String>,
    pub request_hash: String,
    pub max_attempts: u32,
    pub created_at: Millis,
    pub runs: Vec<NewRun>,
}

#[derive(Clone, Debug)]
pub struct NewRun {
    pub point_index: u32,
    pub params_json: String,
    pub scenario_json: String,
    pub scenario_hash: String,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Created {
    /// Stored now.
    New { sweep_id: i64, runs: u64, reused: u64 },
    /// The idempotency key was seen before with the same request.
    Existing { sweep_id: i64 },
    /// The idempotency key was seen before with a different request.
    KeyConflict { sweep_id: i64 },
}

/// Runs per state. The database counts in signed integers; a negative count fails to decode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, sqlx::FromRow)]
pub struct StateCounts {
    #[sqlx(try_from = "i64")]
    pub pending: u64,
    #[sqlx(try_from = "i64")]
    pub running: u64,
    #[sqlx(try_from = "i64")]
    pub succeeded: u64,
    #[sqlx(try_from = "i64")]
    pub failed: u64,
    #[sqlx(try_from = "i64")]
    pub cancelled: u64,
}

impl StateCounts {
    pub fn total(&self) -> u64 {
        self.pending + self.running + self.succeeded + self.failed + self.cancelled
    }
}

#[derive(Clone, Debug, sqlx::FromRow)]
pub struct SweepRow {
    pub id: i64,
    pub name: String,
    pub base_json: String,
    pub axes_json: String,
    #[sqlx(try_from = "i64")]
    pub max_attempts: u32,
    pub created_at: Millis,
    pub cancelled_at: Option<Millis>,
    #[sqlx(flatten)]
    pub counts: StateCounts,
    /// Σ progress of runs computed here (not reused), each in [0, 1].
    pub work_done: f64,
    /// Σ (1 − progress) over pending and running runs.
    pub work_left: f64,
    pub first_started_at: Option<Millis>,
    pub last_finished_at: Option<Millis>,
}

/// A stored result, as joined to a run (the columns that clash with the run's are renamed):
/// the record and which attempt of which run wrote it, when.
#[derive(Clone, Debug, sqlx::FromRow)]
pub struct ResultRow {
    #[sqlx(rename = "result_id")]
    pub id: i64,
    #[sqlx(flatten)]
    pub record: ResultRecord,
    #[sqlx(rename = "result_run_id")]
    pub run_id: i64,
    #[sqlx(rename = "result_attempt")]
    pub attempt: i64,
    #[sqlx(rename = "result_created_at")]
    pub created_at: Millis,
}

#[derive(Clone, Debug, sqlx::FromRow)]
pub struct RunRow {
    pub id: i64,
    pub sweep_id: i64,
    pub point_index: i64,
    pub params_json: String,
    pub scenario_json: String,
    pub scenario_hash: String,
    #[sqlx(try_from = "String")]
    pub state: RunState,
    pub attempt: i64,
    pub failures: i64,
    pub max_attempts: i64,
    pub available_at: Millis,
    pub lease_until: Option<Millis>,
    pub worker_id: Option<String>,
    pub heartbeat_at: Option<Millis>,
    pub cancel_requested: bool,
    pub progress: f64,
    pub started_at: Option<Millis>,
    pub finished_at: Option<Millis>,
    pub reused: bool,
    pub error_kind: Option<String>,
    pub error_message: Option<String>,
    pub error_json: Option<String>,
    /// Decoded from the same joined row when the run has a result.
    #[sqlx(skip)]
    pub result: Option<ResultRow>,
}

/// One grid point of an outcome map.
#[derive(Clone, Debug, sqlx::FromRow)]
pub struct OutcomeCell {
    pub run_id: i64,
    pub point_index: i64,
    pub params_json: String,
    #[sqlx(try_from = "String")]
    pub state: RunState,
    pub class: Option<String>,
    pub q: Option<f64>,
    pub fragment_count: Option<i64>,
    pub largest_remnant_mass_fraction: Option<f64>,
    pub largest_remnant_density: Option<f64>,
    pub sub_label: Option<String>,
    /// Whether the outcome had settled at t_end (`None`: not assessed).
    pub settled: Option<bool>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct CancelCounts {
    /// Pending runs now cancelled.
    pub cancelled: u64,
    /// Running runs asked to stop.
    pub stopping: u64,
}

#[derive(Clone, Debug, PartialEq)]
pub enum RetryOutcome {
    NotFound,
    /// Only failed and cancelled runs can be retried.
    NotRetryable(RunState),
    Requeued,
}

/// A run handed to a worker.
#[derive(Clone, Debug, sqlx::FromRow)]
pub struct Claim {
    pub run_id: i64,
    pub sweep_id: i64,
    pub attempt: i64,
    pub failures: i64,
    pub max_attempts: i64,
    pub scenario_json: String,
    pub scenario_hash: String,
}

impl Claim {
    pub fn lease(&self) -> Lease {
        Lease { run_id: self.run_id, attempt: self.attempt }
    }
}

/// The fencing pair: a run and the attempt that holds it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, sqlx::FromRow)]
pub struct Lease {
    pub run_id: i64,
    pub attempt: i64,
}

/// A running run found by the rescuer or start-up recovery.
#[derive(Clone, Debug, sqlx::FromRow)]
pub struct LeaseInfo {
    #[sqlx(flatten)]
    pub lease: Lease,
    pub failures: i64,
    pub max_attempts: i64,
    pub worker_id: Option<String>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HeartbeatReply {
    Held { cancel_requested: bool },
    Lost,
}

/// A computed result: the typed columns that outcome maps read, plus the full JSON. What a
/// worker stores, and what a [`ResultRow`] carries.
#[derive(Clone, Debug, sqlx::FromRow)]
pub struct ResultRecord {
    pub scenario_hash: String,
    pub code_version: String,
    pub class: String,
    pub q: f64,
    pub fragment_count: i64,
    pub largest_remnant_mass_fraction: f64,
    pub largest_remnant_density: f64,
    pub wall_seconds: f64,
    pub particle_steps_per_second: f64,
    pub result_json: String,
    pub sub_label: Option<String>,
    pub settled: Option<bool>,
}

#[derive(Clone, Debug)]
pub enum Completion {
    Computed(ResultRecord),
    /// Another run already computed this scenario hash.
    Reused {
        result_id: i64,
    },
}

/// A failed attempt, as the queue records it (the kind goes into the text column
/// `error_kind`).
#[derive(Clone, Debug, PartialEq)]
pub struct FailureRecord {
    pub kind: FailureKind,
    pub message: String,
    pub diagnostics_json: Option<String>,
}

#[derive(Clone, Debug, Default, sqlx::FromRow)]
pub struct MetricsSnapshot {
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
    pub content_type: String,
    /// `Some("gzip")` when the stored bytes are compressed.
    pub content_encoding: Option<String>,
    pub body: ArtifactBody,
}

/// Where an artifact's bytes are kept.
#[derive(Clone, Debug, PartialEq)]
pub enum ArtifactBody {
    /// In the database (the default).
    Bytes(Vec<u8>),
    /// A file under the artifact directory: its relative path and size in bytes.
    File { path: String, size: u64 },
}

impl NewArtifact {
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
    pub name: String,
    pub content_type: String,
    pub content_encoding: Option<String>,
    /// Stored bytes (the compressed size for gzip).
    #[sqlx(try_from = "i64")]
    pub size: u64,
    pub created_at: Millis,
    /// Relative path under the artifact directory; `None` when the bytes are in the database.
    pub path: Option<String>,
}

/// A stored artifact with its bytes, when they are in the database.
#[derive(Clone, Debug, PartialEq, sqlx::FromRow)]
pub struct Artifact {
    #[sqlx(flatten)]
    pub info: ArtifactInfo,
    pub data: Option<Vec<u8>>,
}
