//! `/api/v1/runs/{id}/artifacts`: the files of a run's result — `result.json` and what the
//! worker rendered (final density PNGs, energy plot, time series CSV, final VTU). A run
//! that reused a cached result serves the files of the run that computed it.

use axum::extract::{Path, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::Serialize;

use super::views::ComputedBy;
use super::{parse_id, AppState};
use crate::error::{ApiError, ApiResult};
use crate::storage::{ArtifactInfo, ResultRow, RunRow};
use crate::work::artifacts::{self, JSON};

const RESULT_JSON: &str = "result.json";

async fn run_with_result(state: &AppState, raw: &str) -> ApiResult<(RunRow, Option<ResultRow>)> {
    let id = parse_id(raw, "run")?;
    let mut run = state.store.get_run(id).await?.ok_or_else(|| ApiError::not_found(format!("no run with id {id}")))?;
    let result = run.result.take();
    Ok((run, result))
}

/// The files of a run's result (`ArtifactList` in `api/openapi.json`).
#[derive(Debug, Serialize)]
pub struct ArtifactList {
    pub run_id: i64,
    /// `None` while the run has no result.
    pub computed_by: Option<ComputedBy>,
    pub artifacts: Vec<ArtifactEntry>,
}

/// One file, with where to download it.
#[derive(Debug, Serialize)]
pub struct ArtifactEntry {
    pub name: String,
    pub content_type: String,
    pub size: u64,
    pub content_encoding: Option<String>,
    pub url: String,
}

impl ArtifactEntry {
    fn new(run_id: i64, name: &str, content_type: &str, size: u64, encoding: Option<&str>) -> ArtifactEntry {
        ArtifactEntry {
            name: name.to_string(),
            content_type: content_type.to_string(),
            size,
            content_encoding: encoding.map(str::to_string),
            url: format!("/api/v1/runs/{run_id}/artifacts/{name}"),
        }
    }
}

pub async fn list(State(state): State<AppState>, Path(id): Path<String>) -> ApiResult<Json<ArtifactList>> {
    let (run, result) = run_with_result(&state, &id).await?;
    let Some(result) = result else {
        return Ok(Json(ArtifactList { run_id: run.id, computed_by: None, artifacts: Vec::new() }));
    };
    let size = result.record.result_json.len() as u64;
    let mut artifacts = vec![ArtifactEntry::new(run.id, RESULT_JSON, JSON, size, None)];
    let stored: Vec<ArtifactInfo> = state.store.list_artifacts(result.id).await?;
    artifacts.extend(
        stored
            .iter()
            .map(|a| ArtifactEntry::new(run.id, &a.name, &a.content_type, a.size, a.content_encoding.as_deref())),
    );
    let computed_by = Some(ComputedBy { run_id: result.run_id, attempt: result.attempt });
    Ok(Json(ArtifactList { run_id: run.id, computed_by, artifacts }))
}

pub async fn get(
    State(state): State<AppState>,
    Path((id, name)): Path<(String, String)>,
    headers: HeaderMap,
) -> ApiResult<Response> {
    let (run, result) = run_with_result(&state, &id).await?;
    let missing = || ApiError::not_found(format!("run {} has no artifact {name:?}", run.id));
    if !artifacts::valid_name(&name) {
        return Err(missing());
    }
    let result = result.ok_or_else(|| ApiError::not_found(format!("run {} has no result yet", run.id)))?;
    let disposition = |inline: bool| {
        let kind = if inline { "inline" } else { "attachment" };
        HeaderValue::from_str(&format!("{kind}; filename=\"run-{}-{name}\"", run.id))
            .unwrap_or(HeaderValue::from_static("attachment"))
    };
    if name == RESULT_JSON {
        let headers =
            [(header::CONTENT_TYPE, HeaderValue::from_static(JSON)), (header::CONTENT_DISPOSITION, disposition(false))];
        return Ok((headers, result.record.result_json).into_response());
    }
    let artifact = state.store.get_artifact(result.id, &name).await?.ok_or_else(missing)?;
    let info = artifact.info;
    let bytes = match (artifact.data, &info.path, &state.artifact_dir) {
        (Some(data), _, _) => data,
        (None, Some(path), Some(dir)) => {
            let (dir, path) = (dir.clone(), path.clone());
            tokio::task::spawn_blocking(move || artifacts::read_file(&dir, &path))
                .await
                .map_err(|e| internal(format!("reading the artifact failed: {e}")))?
                .map_err(|e| {
                    tracing::error!("artifact {name} of result {}: {e}", result.id);
                    ApiError::new(
                        StatusCode::GONE,
                        "artifact_missing",
                        format!("the file of artifact {name:?} is gone"),
                    )
                })?
        }
        (None, _, _) => {
            return Err(ApiError::new(
                StatusCode::GONE,
                "artifact_missing",
                format!(
                    "artifact {name:?} is kept in an artifact directory this server was not given (--artifact-dir)"
                ),
            ))
        }
    };
    let content_type =
        HeaderValue::from_str(&info.content_type).unwrap_or(HeaderValue::from_static("application/octet-stream"));
    let inline = info.content_type.starts_with("image/");
    let mut response_headers = HeaderMap::new();
    response_headers.insert(header::CONTENT_TYPE, content_type);
    response_headers.insert(header::CONTENT_DISPOSITION, disposition(inline));
    response_headers.insert(header::VARY, HeaderValue::from_static("accept-encoding"));
    let body = match info.content_encoding.as_deref() {
        Some("gzip") if accepts_gzip(&headers) => {
            response_headers.insert(header::CONTENT_ENCODING, HeaderValue::from_static("gzip"));
            bytes
        }
        Some("gzip") => tokio::task::spawn_blocking(move || artifacts::gunzip(&bytes))
            .await
            .map_err(|e| internal(format!("uncompressing failed: {e}")))?
            .map_err(|e| internal(format!("stored artifact {name:?} is not valid gzip: {e}")))?,
        _ => bytes,
    };
    Ok((response_headers, body).into_response())
}

fn internal(message: String) -> ApiError {
    ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, "internal", message)
}

fn accepts_gzip(headers: &HeaderMap) -> bool {
    headers.get_all(header::ACCEPT_ENCODING).iter().filter_map(|v| v.to_str().ok()).any(|v| {
        v.split(',').any(|part| {
            let mut it = part.split(';');
            let coding = it.next().unwrap_or("").trim();
            let refused = it.any(|p| matches!(p.trim(), "q=0" | "q=0.0" | "q=0.00" | "q=0.000"));
            (coding.eq_ignore_ascii_case("gzip") || coding == "*") && !refused
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gzip_negotiation() {
        let with = |v: &'static str| {
            let mut h = HeaderMap::new();
            h.insert(header::ACCEPT_ENCODING, HeaderValue::from_static(v));
            accepts_gzip(&h)
        };
        assert!(with("gzip, deflate, br"));
        assert!(with("br;q=1.0, gzip;q=0.8"));
        assert!(with("*"));
        assert!(!with("gzip;q=0"));
        assert!(!with("identity"));
        assert!(!accepts_gzip(&HeaderMap::new()));
    }
}
