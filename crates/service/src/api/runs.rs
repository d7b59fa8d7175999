//! `/api/v1/sweeps/{id}/runs` and `/api/v1/runs/{id}`: read runs, retry one.

use axum::extract::{Path, State};
use axum::Json;
use serde::Serialize;
use utoipa::openapi::schema::{ObjectBuilder, Type};
use utoipa::ToSchema;

use super::query::{self, ApiQuery, RunPageQuery};
use super::schemas::typed;
use super::views::{RunPage, RunView};
use super::{parse_id, AppState};
use crate::error::{ApiError, ApiResult, ErrorBody};
use crate::storage::{now_millis, RetryOutcome, RunState};

pub(super) const MAX_LIMIT: u32 = 1000;

/// The answer to `POST /api/v1/runs/{id}/retry`: the run is pending again.
#[derive(Debug, Serialize, ToSchema)]
pub struct RunRequeued {
    pub id: i64,
    #[schema(schema_with = pending)]
    pub state: RunState,
}

/// `state` of a retried run: always `pending`.
fn pending() -> ObjectBuilder {
    typed(Type::String).enum_values(Some([RunState::Pending.as_str()]))
}

/// Runs of a sweep (paginated, by id)
#[utoipa::path(
    get,
    path = "/api/v1/sweeps/{id}/runs",
    operation_id = "listSweepRuns",
    params(("id" = i64, Path, minimum = 1), RunPageQuery),
    responses(
        (status = 200, description = "A page of runs", body = inline(RunPage)),
        (status = 404, description = "No such resource", body = ErrorBody),
        (status = 422, description = "Bad query parameter", body = ErrorBody),
    )
)]
pub async fn list(
    State(state): State<AppState>,
    Path(id): Path<String>,
    ApiQuery(q): ApiQuery<RunPageQuery>,
) -> ApiResult<Json<RunPage>> {
    let sweep_id = parse_id(&id, "sweep")?;
    let limit = query::limit(q.limit, MAX_LIMIT)?;
    if state.store.get_sweep(sweep_id).await?.is_none() {
        return Err(ApiError::not_found(format!("no sweep with id {sweep_id}")));
    }
    let rows = state.store.list_runs(sweep_id, q.state, limit, query::cursor(q.after, "after")?).await?;
    let next_after = (rows.len() == limit as usize).then(|| rows.last().map(|r| r.id)).flatten();
    let runs = rows.iter().map(|r| RunView::new(r, false)).collect();
    Ok(Json(RunPage { runs, next_after }))
}

/// A run: parameters, state, attempts, progress, full result or failure
#[utoipa::path(
    get,
    path = "/api/v1/runs/{id}",
    operation_id = "getRun",
    params(("id" = i64, Path, minimum = 1)),
    responses(
        (status = 200, description = "The run", body = RunView),
        (status = 404, description = "No such resource", body = ErrorBody),
    )
)]
pub async fn get(State(state): State<AppState>, Path(id): Path<String>) -> ApiResult<Json<RunView>> {
    let id = parse_id(&id, "run")?;
    let row = state.store.get_run(id).await?.ok_or_else(|| ApiError::not_found(format!("no run with id {id}")))?;
    Ok(Json(RunView::new(&row, true)))
}

/// Re-queue a failed or cancelled run
#[utoipa::path(
    post,
    path = "/api/v1/runs/{id}/retry",
    operation_id = "retryRun",
    params(("id" = i64, Path, minimum = 1)),
    responses(
        (status = 200, description = "Re-queued", body = inline(RunRequeued)),
        (status = 409, description = "The run is not failed or cancelled", body = ErrorBody),
        (status = 404, description = "No such resource", body = ErrorBody),
    )
)]
pub async fn retry(State(state): State<AppState>, Path(id): Path<String>) -> ApiResult<Json<RunRequeued>> {
    let id = parse_id(&id, "run")?;
    match state.store.retry_run(id, now_millis()).await? {
        RetryOutcome::NotFound => Err(ApiError::not_found(format!("no run with id {id}"))),
        RetryOutcome::NotRetryable(s) => {
            Err(ApiError::conflict(format!("run {id} is {}; only failed or cancelled runs can be retried", s.as_str())))
        }
        RetryOutcome::Requeued => {
            state.wake.notify_waiters();
            Ok(Json(RunRequeued { id, state: RunState::Pending }))
        }
    }
}
