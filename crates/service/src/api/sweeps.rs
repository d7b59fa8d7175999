//! `/api/v1/sweeps`: submit, list, read, cancel, retry failed runs; and the presets.

use axum::body::Bytes;
use axum::extract::{Path, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::Serialize;
use serde_json::Value;
use sha2::{Digest, Sha256};
use utoipa::ToSchema;

use super::query::{self, ApiQuery, SweepPageQuery};
use super::views::{SweepPage, SweepView};
use super::{parse_id, AppState};
use crate::error::{ApiError, ApiResult, ErrorBody};
use crate::plan::axis::params_json;
use crate::plan::{Plan, SweepRequest};
use crate::storage::{now_millis, Created, NewRun, NewSweep};

const IDEMPOTENCY_HEADER: &str = "idempotency-key";
pub(super) const MAX_KEY_LEN: usize = 255;
/// A page of sweeps carries each sweep's run counts: keep pages small enough to be cheap.
pub(super) const MAX_SWEEPS_PER_PAGE: u32 = 100;

/// The answer to a submission; `reused` only for a new sweep.
#[derive(Debug, Serialize, ToSchema)]
pub struct SweepCreated {
    pub id: i64,
    pub runs: u64,
    /// Points answered from stored results
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub reused: Option<u64>,
    pub replayed: bool,
}

/// The answer to `POST /api/v1/sweeps/{id}/cancel`.
#[derive(Debug, Serialize, ToSchema)]
pub struct SweepCancelled {
    pub id: i64,
    /// Pending runs now cancelled.
    pub cancelled: u64,
    /// Running runs asked to stop.
    pub stopping: u64,
}

/// The answer to `POST /api/v1/sweeps/{id}/retry-failed`.
#[derive(Debug, Serialize, ToSchema)]
pub struct FailedRequeued {
    pub id: i64,
    pub requeued: u64,
}

/// Submit a sweep
///
/// Validates the whole request (422 naming the field; nothing stored on error), expands the
/// cartesian grid of the axes, and stores the sweep with all its runs in one transaction.
/// Grid points whose scenario hash already has a result reuse it. With an
/// `Idempotency-Key` header, resubmitting the same body returns the same sweep (200); the
/// same key with another body is a 409.
#[utoipa::path(
    post,
    path = "/api/v1/sweeps",
    operation_id = "createSweep",
    params((
        "Idempotency-Key" = Option<String>, Header, nullable = false, min_length = 1, max_length = 255,
        pattern = r"^[\x20-\x7e]*[\x21-\x7e][\x20-\x7e]*$",
        description = "1 to 255 visible ASCII characters (spaces inside allowed; leading and trailing spaces are ignored)"
    )),
    request_body = SweepRequest,
    responses(
        (status = 201, description = "Stored", body = SweepCreated),
        (status = 200, description = "Idempotent replay", body = SweepCreated),
        (status = 400, description = "Malformed JSON or header", body = ErrorBody),
        (status = 409, description = "Idempotency-Key reused with another body", body = ErrorBody),
        (status = 422, description = "Invalid request; `field` names the offending field", body = ErrorBody),
    )
)]
pub async fn create(State(state): State<AppState>, headers: HeaderMap, body: Bytes) -> ApiResult<Response> {
    let key = idempotency_key(&headers)?;
    let request = parse(&body)?;
    let limits = state.sweep_limits;
    // Expanding and hashing a large grid is CPU work: keep it off the async threads.
    let plan = tokio::task::spawn_blocking(move || request.plan(&limits))
        .await
        .map_err(|e| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, "internal", format!("planning failed: {e}")))??;
    let sweep = new_sweep(&body, key, plan)?;
    let created = state.store.create_sweep(sweep).await?;
    let (status, body) = match created {
        Created::New { sweep_id, runs, reused } => {
            // A grid answered wholly from stored results refines at once.
            if reused == runs {
                crate::work::refinement_step::advance(&state.store, sweep_id).await?;
            }
            state.wake.notify_waiters();
            (StatusCode::CREATED, SweepCreated { id: sweep_id, runs, reused: Some(reused), replayed: false })
        }
        Created::Existing { sweep_id } => {
            let runs = state.store.get_sweep(sweep_id).await?.map_or(0, |s| s.counts.total());
            (StatusCode::OK, SweepCreated { id: sweep_id, runs, reused: None, replayed: true })
        }
        Created::KeyConflict { sweep_id } => {
            let mut e = ApiError::conflict(format!(
                "Idempotency-Key was already used for sweep {sweep_id} with a different request body"
            ));
            e.field = Some("Idempotency-Key".into());
            return Err(e);
        }
    };
    let location = format!("/api/v1/sweeps/{}", body.id);
    Ok((status, [(header::LOCATION, location)], Json(body)).into_response())
}

/// The body as a sweep request; errors name the JSON path of the problem.
fn parse(body: &[u8]) -> ApiResult<SweepRequest> {
    let de = &mut serde_json::Deserializer::from_slice(body);
    let parsed: Result<SweepRequest, _> = serde_path_to_error::deserialize(&mut *de);
    let request = parsed.map_err(|e| {
        let path = e.path().to_string();
        let inner = e.inner();
        // `?`: where reading stopped has no path (the text is not JSON there).
        let field = if path == "." || path == "?" || path.is_empty() { "body".to_string() } else { path };
        if inner.is_syntax() || inner.is_eof() {
            let place = format!("line {}, column {}", inner.line(), inner.column());
            ApiError::bad_json(field, format!("malformed JSON: the body is not valid JSON at {place}"))
        } else {
            ApiError::invalid(field, crate::words::plain(&inner.to_string()))
        }
    })?;
    // One JSON document: `{...}{}` or `{...} x` is not a request.
    de.end().map_err(|_| ApiError::bad_json("body", "the body has more after the request object"))?;
    Ok(request)
}

fn idempotency_key(headers: &HeaderMap) -> ApiResult<Option<String>> {
    let Some(raw) = headers.get(IDEMPOTENCY_HEADER) else { return Ok(None) };
    let bad = |problem: &str| {
        let mut e = ApiError::new(StatusCode::BAD_REQUEST, "invalid_header", format!("Idempotency-Key: {problem}"));
        e.field = Some("Idempotency-Key".into());
        e
    };
    // Visible ASCII and spaces only: `to_str` also lets a tab through.
    let key = raw.to_str().ok().filter(|k| k.bytes().all(|b| (0x20..=0x7e).contains(&b)));
    let key = key.ok_or_else(|| bad("must be visible ASCII (and spaces)"))?.trim();
    if key.is_empty() || key.len() > MAX_KEY_LEN {
        return Err(bad(&format!("must be 1 to {MAX_KEY_LEN} characters")));
    }
    Ok(Some(key.to_string()))
}

fn new_sweep(body: &[u8], idempotency_key: Option<String>, plan: Plan) -> ApiResult<NewSweep> {
    let internal = |e: serde_json::Error| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, "internal", e.to_string());
    // Canonical form (sorted keys, no whitespace): the same request hashes the same however
    // it was formatted. [`parse`] accepted the body, so this only fails on a client's
    // oddity (a number out of f64 range in an ignored spot): a 400, never a 500.
    let canonical: Value = serde_json::from_slice(body)
        .map_err(|_| ApiError::bad_json("body", "the body holds a number JSON allows but this service cannot read"))?;
    let request_json = canonical.to_string();
    let request_hash = format!("{:x}", Sha256::digest(request_json.as_bytes()));
    let runs = plan
        .points
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let point_key = match &plan.refine {
                Some(r) => Some(r.initial_id(&plan.axes, &p.values).map(|id| id.key()).ok_or_else(|| {
                    ApiError::new(
                        StatusCode::INTERNAL_SERVER_ERROR,
                        "internal",
                        "grid point off the refinement lattice",
                    )
                })?),
                None => None,
            };
            Ok(NewRun {
                point_index: k as u32,
                params_json: params_json(&plan.axes, &p.values).to_string(),
                scenario_json: serde_json::to_string(&p.scenario).map_err(internal)?,
                scenario_hash: p.hash.clone(),
                level: 0,
                point_key,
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
        refine_json: plan.refine.as_ref().map(serde_json::to_string).transpose().map_err(internal)?,
    })
}

/// List sweeps (newest first)
#[utoipa::path(
    get,
    path = "/api/v1/sweeps",
    operation_id = "listSweeps",
    params(SweepPageQuery),
    responses(
        (status = 200, description = "A page of sweeps", body = inline(SweepPage)),
        (status = 422, description = "Bad query parameter", body = ErrorBody),
    )
)]
pub async fn list(State(state): State<AppState>, ApiQuery(q): ApiQuery<SweepPageQuery>) -> ApiResult<Json<SweepPage>> {
    let limit = query::limit(q.limit, MAX_SWEEPS_PER_PAGE)?;
    let rows = state.store.list_sweeps(limit, query::cursor(q.before, "before")?).await?;
    let next_before = (rows.len() == limit as usize).then(|| rows.last().map(|r| r.id)).flatten();
    let sweeps = rows.iter().map(|r| SweepView::new(r, false)).collect();
    Ok(Json(SweepPage { sweeps, next_before }))
}

/// A sweep: status, counts per state, progress, elapsed time and ETA
#[utoipa::path(
    get,
    path = "/api/v1/sweeps/{id}",
    operation_id = "getSweep",
    params(("id" = i64, Path, minimum = 1)),
    responses(
        (status = 200, description = "The sweep", body = SweepView),
        (status = 404, description = "No such resource", body = ErrorBody),
    )
)]
pub async fn get(State(state): State<AppState>, Path(id): Path<String>) -> ApiResult<Json<SweepView>> {
    let id = parse_id(&id, "sweep")?;
    let row = state.store.get_sweep(id).await?.ok_or_else(|| ApiError::not_found(format!("no sweep with id {id}")))?;
    Ok(Json(SweepView::new(&row, true)))
}

/// Cancel a sweep
///
/// Pending runs are cancelled; running runs stop at their next step.
#[utoipa::path(
    post,
    path = "/api/v1/sweeps/{id}/cancel",
    operation_id = "cancelSweep",
    params(("id" = i64, Path, minimum = 1)),
    responses(
        (status = 200, description = "Cancelled", body = inline(SweepCancelled)),
        (status = 404, description = "No such resource", body = ErrorBody),
    )
)]
pub async fn cancel(State(state): State<AppState>, Path(id): Path<String>) -> ApiResult<Json<SweepCancelled>> {
    let id = parse_id(&id, "sweep")?;
    let counts = state
        .store
        .cancel_sweep(id, now_millis())
        .await?
        .ok_or_else(|| ApiError::not_found(format!("no sweep with id {id}")))?;
    Ok(Json(SweepCancelled { id, cancelled: counts.cancelled, stopping: counts.stopping }))
}

/// Re-queue every failed run of a sweep
#[utoipa::path(
    post,
    path = "/api/v1/sweeps/{id}/retry-failed",
    operation_id = "retryFailedRuns",
    params(("id" = i64, Path, minimum = 1)),
    responses(
        (status = 200, description = "Re-queued", body = inline(FailedRequeued)),
        (status = 404, description = "No such resource", body = ErrorBody),
    )
)]
pub async fn retry_failed(State(state): State<AppState>, Path(id): Path<String>) -> ApiResult<Json<FailedRequeued>> {
    let id = parse_id(&id, "sweep")?;
    let n = state
        .store
        .retry_failed(id, now_millis())
        .await?
        .ok_or_else(|| ApiError::not_found(format!("no sweep with id {id}")))?;
    if n > 0 {
        state.wake.notify_waiters();
    }
    Ok(Json(FailedRequeued { id, requeued: n }))
}

/// The named base scenarios.
#[derive(Debug, Serialize, ToSchema)]
pub struct PresetList {
    #[schema(inline)]
    pub presets: Vec<Preset>,
}

/// A named base scenario (`base.preset` of a sweep request).
#[derive(Debug, Serialize, ToSchema)]
pub struct Preset {
    pub name: String,
    pub description: String,
}

/// Named base scenarios (as `accrete presets`)
#[utoipa::path(
    get,
    path = "/api/v1/presets",
    operation_id = "listPresets",
    responses((status = 200, description = "Presets", body = inline(PresetList)))
)]
pub async fn presets() -> Json<PresetList> {
    let presets = accrete_runner::presets::list()
        .into_iter()
        .map(|p| Preset { name: p.name, description: p.description })
        .collect();
    Json(PresetList { presets })
}

#[cfg(test)]
mod tests {
    use axum::http::{HeaderMap, HeaderValue};

    fn key(value: &'static [u8]) -> Result<Option<String>, String> {
        let mut h = HeaderMap::new();
        h.insert(super::IDEMPOTENCY_HEADER, HeaderValue::from_bytes(value).unwrap());
        super::idempotency_key(&h).map_err(|e| e.message)
    }

    /// Found by schemathesis: a tab passed `to_str` though the schema's pattern forbids it.
    #[test]
    fn idempotency_keys_are_visible_ascii_and_spaces() {
        assert_eq!(key(b" run 1 "), Ok(Some("run 1".into())));
        assert!(key(b"a\tb").is_err());
        assert!(key(b"   ").is_err());
    }

    /// Found by schemathesis: a field beside `"when": "end_time"` was silently ignored.
    #[test]
    fn end_time_takes_no_other_fields() {
        let body = |stop: &str| {
            format!(
                r#"{{"name": "s", "base": {{"preset": "study-v20-b0", "stop": {stop}}}, "axes": [{{"name": "v", "values": [10]}}]}}"#
            )
        };
        let err = super::parse(body(r#"{"when": "end_time", "x": 42}"#).as_bytes()).unwrap_err();
        assert_eq!(err.field.as_deref(), Some("base.stop"), "{err:?}");
        assert!(err.message.contains("unknown field `x`"), "{}", err.message);
        assert!(super::parse(body(r#"{"when": "end_time"}"#).as_bytes()).is_ok());
        assert!(super::parse(body(r#"{"when": "settled", "min_fraction": 0.5}"#).as_bytes()).is_ok());
        let err = super::parse(body(r#"{"when": "settled", "y": 1}"#).as_bytes()).unwrap_err();
        assert_eq!(err.field.as_deref(), Some("base.stop"), "{err:?}");
    }
}
