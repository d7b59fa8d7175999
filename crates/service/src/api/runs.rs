//! `/api/v1/sweeps/{id}/runs` and `/api/v1/runs/{id}`: read runs, retry one.

use std::collections::HashMap;

use axum::extract::{Path, Query, State};
use axum::Json;
use serde_json::{json, Value};

use super::{parse_id, views, AppState};
use crate::error::{ApiError, ApiResult};
use crate::storage::{now_millis, RetryOutcome, RunState};

const DEFAULT_LIMIT: u32 = 100;
const MAX_LIMIT: u32 = 1000;

/// `?limit=` for paginated lists, from 1 to `max`.
pub(super) fn limit_param(q: &HashMap<String, String>, max: u32) -> ApiResult<u32> {
    match q.get("limit") {
        None => Ok(DEFAULT_LIMIT.min(max)),
        Some(raw) => raw
            .parse::<u32>()
            .ok()
            .filter(|n| (1..=max).contains(n))
            .ok_or_else(|| ApiError::invalid("limit", format!("must be an integer from 1 to {max}"))),
    }
}

pub async fn list(
    State(state): State<AppState>,
    Path(id): Path<String>,
    Query(q): Query<HashMap<String, String>>,
) -> ApiResult<Json<Value>> {
    let sweep_id = parse_id(&id, "sweep")?;
    let limit = limit_param(&q, MAX_LIMIT)?;
    let run_state = match q.get("state") {
        None => None,
        Some(s) => Some(RunState::parse(s).ok_or_else(|| {
            ApiError::invalid("state", "must be one of pending, running, succeeded, failed, cancelled")
        })?),
    };
    let after = match q.get("after") {
        None => None,
        Some(raw) => Some(raw.parse::<i64>().map_err(|_| ApiError::invalid("after", "must be a run id"))?),
    };
    if state.store.get_sweep(sweep_id).await?.is_none() {
        return Err(ApiError::not_found(format!("no sweep with id {sweep_id}")));
    }
    let rows = state.store.list_runs(sweep_id, run_state, limit, after).await?;
    let next = (rows.len() == limit as usize).then(|| rows.last().map(|r| r.id)).flatten();
    let runs: Vec<Value> = rows.iter().map(|r| views::run(r, false)).collect();
    Ok(Json(json!({ "runs": runs, "next_after": next })))
}

pub async fn get(State(state): State<AppState>, Path(id): Path<String>) -> ApiResult<Json<Value>> {
    let id = parse_id(&id, "run")?;
    let row = state.store.get_run(id).await?.ok_or_else(|| ApiError::not_found(format!("no run with id {id}")))?;
    Ok(Json(views::run(&row, true)))
}

pub async fn retry(State(state): State<AppState>, Path(id): Path<String>) -> ApiResult<Json<Value>> {
    let id = parse_id(&id, "run")?;
    match state.store.retry_run(id, now_millis()).await? {
        RetryOutcome::NotFound => Err(ApiError::not_found(format!("no run with id {id}"))),
        RetryOutcome::NotRetryable(s) => {
            Err(ApiError::conflict(format!("run {id} is {}; only failed or cancelled runs can be retried", s.as_str())))
        }
        RetryOutcome::Requeued => {
            state.wake.notify_waiters();
            Ok(Json(json!({ "id": id, "state": "pending" })))
        }
    }
}
