//! `/api/v1/sweeps/{id}/export`: the sweep's portable file (`crate::transfer`), its spec and
//! every run with its result as JSON lines, for `accrete import` into another database.

use axum::extract::{Path, State};
use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};

use super::{parse_id, AppState};
use crate::error::{ApiError, ApiResult, ErrorBody};
use crate::storage::now_millis;
use crate::transfer;

/// Export a sweep as one portable file
///
/// The sweep's request and every run with its scenario, state and result (the typed
/// columns and the full result.json), as JSON lines: a header line (format `accrete-sweep`,
/// format_version 1, the code and model versions, the sweep as stored, the number of run
/// lines) and one line per run in grid order. `accrete import FILE` loads it into any
/// database (SQLite or PostgreSQL), idempotently; see docs/maps/README.md.
#[utoipa::path(
    get,
    path = "/api/v1/sweeps/{id}/export",
    operation_id = "exportSweep",
    params(("id" = i64, Path, minimum = 1)),
    responses(
        (status = 200, description = "The export file (also named in Content-Disposition)",
            content_type = "application/x-ndjson", body = String),
        (status = 404, description = "No such sweep", body = ErrorBody),
    )
)]
pub async fn get(State(state): State<AppState>, Path(id): Path<String>) -> ApiResult<Response> {
    let id = parse_id(&id, "sweep")?;
    let (sweep, runs) =
        state.store.export_sweep(id).await?.ok_or_else(|| ApiError::not_found(format!("no sweep with id {id}")))?;
    let text = transfer::write(&sweep, &runs, now_millis())
        .map_err(|e| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, "corrupt", e.to_string()))?;
    let mut response = text.into_response();
    let headers = response.headers_mut();
    headers.insert(header::CONTENT_TYPE, HeaderValue::from_static("application/x-ndjson"));
    let disposition = format!("attachment; filename=\"sweep-{id}.jsonl\"");
    headers.insert(header::CONTENT_DISPOSITION, HeaderValue::from_str(&disposition).expect("ASCII header"));
    Ok(response)
}
