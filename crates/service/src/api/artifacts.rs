//! `/api/v1/runs/{id}/artifacts`: the files of a run's result — `result.json` and what the
//! worker rendered (final density PNGs, energy plot, time series CSV, final VTU). A run
//! that reused a cached result serves the files of the run that computed it.

use axum::extract::{Path, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::Serialize;
use utoipa::ToSchema;

use super::schemas::BinaryFile;
use super::views::ComputedBy;
use super::{parse_id, AppState};
use crate::error::{ApiError, ApiResult, ErrorBody};
use crate::storage::{ArtifactInfo, ResultRow, RunRow};
use crate::work::artifacts::{self, JSON};

const RESULT_JSON: &str = "result.json";

async fn run_with_result(state: &AppState, raw: &str) -> ApiResult<(RunRow, Option<ResultRow>)> {
    let id = parse_id(raw, "run")?;
    let mut run = state.store.get_run(id).await?.ok_or_else(|| ApiError::not_found(format!("no run with id {id}")))?;
    let result = run.result.take();
    Ok((run, result))
}

/// The files of a run's result.
#[derive(Debug, Serialize, ToSchema)]
pub struct ArtifactList {
    pub run_id: i64,
    /// The run and attempt whose result (and files) this run shows; `null` while the run
    /// has no result
    #[schema(inline, required)]
    pub computed_by: Option<ComputedBy>,
    #[schema(inline)]
    pub artifacts: Vec<ArtifactEntry>,
}

/// One file, with where to download it.
#[derive(Debug, Serialize, ToSchema)]
pub struct ArtifactEntry {
    pub name: String,
    pub content_type: String,
    /// Stored bytes (compressed size when content_encoding is gzip)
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

/// The files of a run's result
///
/// `result.json` and what the worker rendered when it computed the result:
/// `final_density.png` (view along z), `final_density_y.png`, `final_density_x.png`,
/// `energy.png` (kinetic energy and Q(t)), `timeseries.csv`, `final.vtu` (final snapshot,
/// stored gzip-compressed). A run that reused a cached result lists the files of the run
/// that computed it (`computed_by`). Files over the server's `--artifact-max-bytes` are not
/// kept. Empty while the run has no result.
#[utoipa::path(
    get,
    path = "/api/v1/runs/{id}/artifacts",
    operation_id = "getRunsIdArtifacts",
    params(("id" = i64, Path, minimum = 1)),
    responses(
        (status = 200, description = "The artifacts", body = ArtifactList),
        (status = 404, description = "No such run", body = ErrorBody),
    )
)]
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

/// Download one artifact of a run
///
/// The file with its content type (`image/png`, `text/csv`, `application/json`,
/// `application/xml` for VTU). Images are served inline, other files as attachments named
/// `run-ID-NAME`. `final.vtu` is sent with `Content-Encoding: gzip` to clients that accept
/// gzip, and uncompressed otherwise.
#[utoipa::path(
    get,
    path = "/api/v1/runs/{id}/artifacts/{name}",
    operation_id = "getRunsIdArtifactsName",
    params(("id" = i64, Path, minimum = 1), ("name" = String, Path, pattern = "^[a-z0-9_.-]{1,64}$")),
    responses(
        (status = 200, description = "The file", content(
            (inline(BinaryFile) = "image/png"),
            (Object = "application/json"),
            (String = "text/csv"),
            (String = "application/xml"),
        )),
        (status = 404, description = "No such run, no result yet, or no such artifact", body = ErrorBody),
        (status = 410, description = "The artifact's file is missing from the artifact directory", body = ErrorBody),
    )
)]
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
