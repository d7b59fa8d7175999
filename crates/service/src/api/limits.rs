//! Middleware that keeps the API available and its errors uniform: a time limit per
//! request (body included), load shedding with a fast 503, the browser checks for mutating
//! requests (JSON content type, no foreign `Origin`), and JSON bodies for the errors that
//! axum's extractors answer in plain text (413, a path that is not UTF-8, ...).

use std::sync::Arc;
use std::time::Duration;

use axum::extract::{Request, State};
use axum::http::{header, HeaderMap, HeaderValue, Method, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use tokio::sync::Semaphore;

use super::AppState;
use crate::error::ApiError;

/// Limits of the HTTP API (from the configuration).
#[derive(Clone)]
pub struct ApiLimits {
    pub request_timeout: Duration,
    /// Permits for requests served at once; none left means 503.
    pub in_flight: Arc<Semaphore>,
    /// Origins allowed to send mutating requests besides the service's own.
    pub allowed_origins: Arc<[String]>,
}

/// Seconds a shed client is asked to wait.
const RETRY_AFTER_SECONDS: &str = "1";

fn mutating(method: &Method) -> bool {
    !matches!(*method, Method::GET | Method::HEAD | Method::OPTIONS)
}

/// Answer 503 at once when the service is at its concurrency limit (instead of letting
/// requests queue for a database connection for half a minute). `/healthz` is exempt: it
/// touches nothing and must answer while the API is busy.
pub async fn shed_load(State(state): State<AppState>, request: Request, next: Next) -> Response {
    if request.uri().path() == "/healthz" {
        return next.run(request).await;
    }
    let Ok(permit) = state.api.in_flight.clone().try_acquire_owned() else {
        let mut response = ApiError::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "overloaded",
            "the service is at its request limit; retry shortly",
        )
        .into_response();
        response.headers_mut().insert(header::RETRY_AFTER, HeaderValue::from_static(RETRY_AFTER_SECONDS));
        return response;
    };
    let response = next.run(request).await;
    drop(permit);
    response
}

/// A request that takes longer than the limit (a slow body, a stuck database) is answered
/// 408 and its work dropped.
pub async fn time_limit(State(state): State<AppState>, request: Request, next: Next) -> Response {
    let limit = state.api.request_timeout;
    match tokio::time::timeout(limit, next.run(request)).await {
        Ok(response) => response,
        Err(_) => ApiError::new(
            StatusCode::REQUEST_TIMEOUT,
            "request_timeout",
            format!("the request was not complete within {} s", limit.as_secs_f64()),
        )
        .into_response(),
    }
}

/// Browsers send cross-site form posts with any content type and the attacker's `Origin`;
/// refuse those, so that a web page cannot submit or cancel sweeps with the user's access
/// to the service. Clients that send no `Origin` (curl, scripts) are not browsers.
pub async fn browser_checks(State(state): State<AppState>, request: Request, next: Next) -> Response {
    if mutating(request.method()) {
        let headers = request.headers();
        if let Some(origin) = headers.get(header::ORIGIN) {
            if !origin_allowed(origin, headers, &state.api.allowed_origins) {
                let shown = origin.to_str().unwrap_or("(not ASCII)");
                let mut e = ApiError::new(
                    StatusCode::FORBIDDEN,
                    "forbidden_origin",
                    format!("requests from origin {shown} may not change anything here (see --allowed-origins)"),
                );
                e.field = Some("Origin".into());
                return e.into_response();
            }
        }
        if has_body(headers) && !is_json(headers) {
            let mut e = ApiError::new(
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                "unsupported_media_type",
                "send the body as JSON with `Content-Type: application/json`",
            );
            e.field = Some("Content-Type".into());
            return e.into_response();
        }
    }
    next.run(request).await
}

fn has_body(headers: &HeaderMap) -> bool {
    let length = headers.get(header::CONTENT_LENGTH).and_then(|v| v.to_str().ok()).and_then(|v| v.parse::<u64>().ok());
    headers.contains_key(header::TRANSFER_ENCODING)
        || length.is_some_and(|n| n > 0)
        || headers.contains_key(header::CONTENT_TYPE)
}

/// `application/json`, optionally with parameters (`; charset=utf-8`), in any case.
pub fn is_json(headers: &HeaderMap) -> bool {
    headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.split(';').next())
        .is_some_and(|t| t.trim().eq_ignore_ascii_case("application/json"))
}

/// Same origin (the `Origin`'s host and port are the `Host` the request was sent to) or
/// one of the configured origins.
fn origin_allowed(origin: &HeaderValue, headers: &HeaderMap, allowed: &[String]) -> bool {
    let Ok(origin) = origin.to_str() else { return false };
    let origin = origin.trim().trim_end_matches('/');
    if allowed.iter().any(|a| a.trim_end_matches('/').eq_ignore_ascii_case(origin)) {
        return true;
    }
    let authority = origin.strip_prefix("http://").or_else(|| origin.strip_prefix("https://"));
    let host = headers.get(header::HOST).and_then(|h| h.to_str().ok());
    matches!((authority, host), (Some(a), Some(h)) if a.eq_ignore_ascii_case(h))
}

/// Count every response by status (for `accrete_http_requests_total`).
pub async fn count_responses(State(state): State<AppState>, request: Request, next: Next) -> Response {
    let response = next.run(request).await;
    state.stats.http_response(response.status().as_u16());
    response
}

/// Most axum rejections (body too large, a path that is not UTF-8, a bad query) answer in
/// plain text; give them the service's JSON error body, keeping status and message.
pub async fn json_errors(request: Request, next: Next) -> Response {
    let mut response = next.run(request).await;
    let status = response.status();
    if matches!(status, StatusCode::PAYLOAD_TOO_LARGE | StatusCode::REQUEST_TIMEOUT) {
        // The body was not read to its end, so the server closes the connection after
        // this answer; say so, or a client's pool reuses a connection that is going away.
        response.headers_mut().insert(header::CONNECTION, HeaderValue::from_static("close"));
    }
    let json = response
        .headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.starts_with("application/json"));
    if !(status.is_client_error() || status.is_server_error()) || json {
        return response;
    }
    let (parts, body) = response.into_parts();
    // These bodies are a line of text from axum; anything longer is cut.
    let text = match axum::body::to_bytes(body, 4096).await {
        Ok(bytes) => String::from_utf8_lossy(&bytes).into_owned(),
        Err(_) => String::new(),
    };
    let code = match status {
        StatusCode::PAYLOAD_TOO_LARGE => "payload_too_large",
        StatusCode::BAD_REQUEST => "bad_request",
        StatusCode::UNSUPPORTED_MEDIA_TYPE => "unsupported_media_type",
        StatusCode::UNPROCESSABLE_ENTITY => "invalid_request",
        StatusCode::REQUEST_TIMEOUT => "request_timeout",
        s if s.is_server_error() => "internal",
        _ => "client_error",
    };
    let message = if text.trim().is_empty() { status.canonical_reason().unwrap_or("error").to_string() } else { text };
    let mut error = ApiError::new(status, code, message.trim().to_string()).into_response();
    for (name, value) in parts.headers.iter() {
        if name != header::CONTENT_TYPE && name != header::CONTENT_LENGTH {
            error.headers_mut().insert(name.clone(), value.clone());
        }
    }
    error
}

#[cfg(test)]
mod tests {
    use super::*;

    fn headers(pairs: &[(&'static str, &'static str)]) -> HeaderMap {
        let mut h = HeaderMap::new();
        for (k, v) in pairs {
            h.insert(*k, HeaderValue::from_static(v));
        }
        h
    }

    #[test]
    fn origins() {
        let h = headers(&[("host", "127.0.0.1:8080")]);
        let own = HeaderValue::from_static("http://127.0.0.1:8080");
        let foreign = HeaderValue::from_static("https://evil.example");
        assert!(origin_allowed(&own, &h, &[]));
        assert!(!origin_allowed(&foreign, &h, &[]));
        assert!(origin_allowed(&foreign, &h, &["https://evil.example/".to_string()]));
        assert!(!origin_allowed(&HeaderValue::from_static("null"), &h, &[]));
    }

    #[test]
    fn json_content_types() {
        assert!(is_json(&headers(&[("content-type", "application/json")])));
        assert!(is_json(&headers(&[("content-type", "Application/JSON; charset=utf-8")])));
        assert!(!is_json(&headers(&[("content-type", "text/plain")])));
        assert!(!is_json(&headers(&[])));
    }
}
