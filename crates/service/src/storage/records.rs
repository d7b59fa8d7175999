//! What an export holds and an import writes: the stored columns of a sweep and its runs as
//! they are (the `transfer` module above storage is the file format around them).

use super::{Millis, ResultRecord, RunState};

/// A sweep as [`SweepStore::export_sweep`](super::SweepStore::export_sweep) reads it and
/// [`SweepStore::import_sweep`](super::SweepStore::import_sweep) writes it: the stored
/// columns as they are, so that an import reproduces the sweep exactly (`transfer` is
/// the file format around it).
#[derive(Clone, Debug, PartialEq, sqlx::FromRow)]
pub struct SweepRecord {
    /// As submitted.
    pub name: String,
    /// The request body in canonical form.
    pub request_json: String,
    /// SHA-256 of `request_json`.
    pub request_hash: String,
    /// The resolved base scenario, as JSON.
    pub base_json: String,
    /// The expanded axes, as JSON.
    pub axes_json: String,
    /// The key it was submitted with, if any.
    pub idempotency_key: Option<String>,
    /// Attempts each run may take.
    #[sqlx(try_from = "i64")]
    pub max_attempts: u32,
    /// When it was submitted: with `request_hash`, what identifies it in every database.
    pub created_at: Millis,
    /// When it was cancelled, if it was.
    pub cancelled_at: Option<Millis>,
    /// Its refinement as JSON, if it has one.
    pub refine_json: Option<String>,
    /// When refinement found nothing more to add.
    pub refined_at: Option<Millis>,
}

/// One run of an exported sweep, with its result when it has one.
#[derive(Clone, Debug, sqlx::FromRow)]
pub struct RunRecord {
    /// Its position in the sweep's grid.
    pub point_index: i64,
    /// Its axis values, as JSON.
    pub params_json: String,
    /// Its full scenario, as JSON.
    pub scenario_json: String,
    /// Content hash of the scenario and the model version that computed (or would compute) it.
    pub scenario_hash: String,
    /// `running` is exported as it was; an import stores it as `pending` (its lease
    /// belonged to a worker of the other database).
    #[sqlx(try_from = "String")]
    pub state: RunState,
    /// Its result was computed by another run with the same scenario hash.
    pub reused: bool,
    /// When it reached its final state.
    pub finished_at: Option<Millis>,
    /// The kind, message and diagnostics (JSON) of its last failure.
    pub error_kind: Option<String>,
    /// See `error_kind`.
    pub error_message: Option<String>,
    /// See `error_kind`.
    pub error_json: Option<String>,
    /// Refinement level: 0 for the initial grid.
    pub level: i64,
    /// The lattice point on a sweep with refinement.
    pub point_key: Option<String>,
    /// Its result, when it has one.
    #[sqlx(skip)]
    pub result: Option<ResultRecord>,
}

/// What an import changed; importing the same file again changes nothing.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct ImportReport {
    /// The sweep the runs are in (created now, or the one imported before).
    pub sweep_id: i64,
    /// Whether the sweep was created by this import.
    pub created: bool,
    /// Results stored now (the others were already in the database).
    pub results_added: u64,
    /// Runs stored now.
    pub runs_added: u64,
    /// Runs that were already stored without a result and now have the imported one.
    pub runs_completed: u64,
    /// Runs left as they were (already stored, with a result or with nothing newer).
    pub runs_unchanged: u64,
}
