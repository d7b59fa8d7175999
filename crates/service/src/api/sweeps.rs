//! `/api/v1/sweeps`: submit, list, read, cancel, retry failed runs; and the presets.

use std::collections::HashMap;

use axum::body::Bytes;
use axum::extract::{Path, Query, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde_json::{json, Value};
use sha2::{Digest, Sha256};

use super::{parse_id, views, AppState};
use crate::error::{ApiError, ApiResult};
use crate::spec::{self, Plan};
use crate::storage::{now_millis, Created, NewRun, NewSweep};

const IDEMPOTENCY_HEADER: &str = "idempotency-key";
const MAX_KEY_LEN: usize = 255;
/// A page of sweeps carries each sweep's run counts: keep pages small enough to be cheap.
const MAX_SWEEPS_PER_PAGE: u32 = 100;

pub async fn create(State(state): State<AppState>, headers: HeaderMap, body: Bytes) -> ApiResult<Response> {
    let key = idempotency_key(&headers)?;
    let request = spec::parse(&body)?;
    let limits = state.limits;
    // Expanding and hashing a large grid is CPU work: keep it off the async threads.
    let plan = tokio::task::spawn_blocking(move || request.plan(&limits))
        .await
        .map_err(|e| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, "internal", format!("planning failed: {e}")))??;
    let sweep = new_sweep(&body, key, plan)?;
    let created = state.store.create_sweep(sweep).await?;
    let (status, id, body) = match created {
        Created::New { sweep_id, runs, reused } => {
            state.wake.notify_waiters();
            (
                StatusCode::CREATED,
                sweep_id,
                json!({ "id": sweep_id, "runs": runs, "reused": reused, "replayed": false }),
            )
        }
        Created::Existing { sweep_id } => {
            let runs = state.store.get_sweep(sweep_id).await?.map_or(0, |s| s.counts.total());
            (StatusCode::OK, sweep_id, json!({ "id": sweep_id, "runs": runs, "replayed": true }))
        }
        Created::KeyConflict { sweep_id } => {
            let mut e = ApiError::conflict(format!(
                "Idempotency-Key was already used for sweep {sweep_id} with a different request body"
            ));
            e.field = Some("Idempotency-Key".into());
            return Err(e);
        }
    };
    let location = format!("/api/v1/sweeps/{id}");
    Ok((status, [(header::LOCATION, location)], Json(body)).into_response())
}

fn idempotency_key(headers: &HeaderMap) -> ApiResult<Option<String>> {
    let Some(raw) = headers.get(IDEMPOTENCY_HEADER) else { return Ok(None) };
    let bad = |problem: &str| {
        let mut e = ApiError::new(StatusCode::BAD_REQUEST, "invalid_header", format!("Idempotency-Key: {problem}"));
        e.field = Some("Idempotency-Key".into());
        e
    };
    let key = raw.to_str().map_err(|_| bad("must be visible ASCII"))?.trim();
    if key.is_empty() || key.len() > MAX_KEY_LEN {
        return Err(bad(&format!("must be 1 to {MAX_KEY_LEN} characters")));
    }
    Ok(Some(key.to_string()))
}

fn new_sweep(body: &[u8], idempotency_key: Option<String>, plan: Plan) -> ApiResult<NewSweep> {
    let internal = |e: serde_json::Error| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, "internal", e.to_string());
    // Canonical form (sorted keys, no whitespace): the same request hashes the same however
    // it was formatted. `spec::parse` accepted the body, so this only fails on a client's
    // oddity (a number out of f64 range in an ignored spot): a 400, never a 500.
    let canonical: Value =
        serde_json::from_slice(body).map_err(|e| ApiError::bad_json("body", format!("malformed JSON: {e}")))?;
    let request_json = canonical.to_string();
    let request_hash = format!("{:x}", Sha256::digest(request_json.as_bytes()));
    let runs = plan
        .points
        .iter()
        .enumerate()
        .map(|(k, p)| {
            Ok(NewRun {
                point_index: k as u32,
                params_json: spec::params_json(&plan.axes, &p.values).to_string(),
                scenario_json: serde_json::to_string(&p.scenario).map_err(internal)?,
                scenario_hash: p.hash.clone(),
            })
        })
        .collect::<ApiResult<Vec<_>>>()?;
    Ok(NewSweep {
        name: plan.name,
        request_json,
        base_json: serde_json::to_string(&plan.base).map_err(internal)?,
        axes_json: serde_json::to_string(&plan.axes).map_err(internal)?,
        idempotency_key,
        request_hash,
        max_attempts: plan.max_attempts,
        created_at: now_millis(),
        runs,
    })
}

pub async fn list(State(state): State<AppState>, Query(q): Query<HashMap<String, String>>) -> ApiResult<Json<Value>> {
    let limit = super::runs::limit_param(&q, MAX_SWEEPS_PER_PAGE)?;
    let before = match q.get("before") {
        None => None,
        Some(raw) => Some(raw.parse::<i64>().map_err(|_| ApiError::invalid("before", "must be a sweep id"))?),
    };
    let rows = state.store.list_sweeps(limit, before).await?;
    let next = (rows.len() == limit as usize).then(|| rows.last().map(|r| r.id)).flatten();
    let sweeps: Vec<Value> = rows.iter().map(|r| views::sweep(r, false)).collect();
    Ok(Json(json!({ "sweeps": sweeps, "next_before": next })))
}

pub async fn get(State(state): State<AppState>, Path(id): Path<String>) -> ApiResult<Json<Value>> {
    let id = parse_id(&id, "sweep")?;
    let row = state.store.get_sweep(id).await?.ok_or_else(|| ApiError::not_found(format!("no sweep with id {id}")))?;
    Ok(Json(views::sweep(&row, true)))
}

pub async fn cancel(State(state): State<AppState>, Path(id): Path<String>) -> ApiResult<Json<Value>> {
    let id = parse_id(&id, "sweep")?;
    let counts = state
        .store
        .cancel_sweep(id, now_millis())
        .await?
        .ok_or_else(|| ApiError::not_found(format!("no sweep with id {id}")))?;
    Ok(Json(json!({ "id": id, "cancelled": counts.cancelled, "stopping": counts.stopping })))
}

pub async fn retry_failed(State(state): State<AppState>, Path(id): Path<String>) -> ApiResult<Json<Value>> {
    let id = parse_id(&id, "sweep")?;
    let n = state
        .store
        .retry_failed(id, now_millis())
        .await?
        .ok_or_else(|| ApiError::not_found(format!("no sweep with id {id}")))?;
    if n > 0 {
        state.wake.notify_waiters();
    }
    Ok(Json(json!({ "id": id, "requeued": n })))
}

pub async fn presets() -> Json<Value> {
    Json(json!({ "presets": crate::engine::presets() }))
}
