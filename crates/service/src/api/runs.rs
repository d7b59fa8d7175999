//! `/api/v1/sweeps/{id}/runs` and `/api/v1/runs/{id}`: read runs, retry one.

use axum::extract::{Path, State};
use axum::Json;
use serde::Serialize;

use super::query::{self, ApiQuery, RunPageQuery};
use super::views::{RunPage, RunView};
use super::{parse_id, AppState};
use crate::error::{ApiError, ApiResult};
use crate::storage::{now_millis, RetryOutcome, RunState};

const MAX_LIMIT: u32 = 1000;

/// The answer to `POST /api/v1/runs/{id}/retry`: the run is pending again.
#[derive(Debug, Serialize)]
pub struct RunRequeued {
    pub id: i64,
    pub state: RunState,
}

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

pub async fn get(State(state): State<AppState>, Path(id): Path<String>) -> ApiResult<Json<RunView>> {
    let id = parse_id(&id, "run")?;
    let row = state.store.get_run(id).await?.ok_or_else(|| ApiError::not_found(format!("no run with id {id}")))?;
    Ok(Json(RunView::new(&row, true)))
}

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
