//! Middleware that keeps the API available and its errors uniform: a time limit per
//! request, a much shorter deadline for its body (read before any request slot is taken,
//! so slow bodies hold none), load shedding with a fast 503 and a separate pool for the
//! heavy map, figure and download routes, the browser checks for mutating requests (JSON
//! content type, `Origin` and `Host` of this service), and JSON bodies for the errors that
//! axum's extractors answer in plain text (413, a path that is not UTF-8, ...).

use std::net::IpAddr;
use std::sync::Arc;
use std::time::Duration;

use axum::body::Body;
use axum::extract::{Request, State};
use axum::http::{header, HeaderMap, HeaderValue, Method, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use tokio::sync::Semaphore;

use super::AppState;
use crate::error::ApiError;

/// Largest request body: what axum's `Bytes` extractor allows by default.
pub const MAX_BODY_BYTES: usize = 2 * 1024 * 1024;

/// What the API serves at once and how long it waits (from the configuration).
#[derive(Clone)]
pub struct RequestLimits {
    pub request_timeout: Duration,
    /// Time a client has to send the whole body once its headers are in.
    pub body_timeout: Duration,
    /// Permits for writes and small reads served at once; none left means 503.
    pub in_flight: Arc<Semaphore>,
    /// Permits for the heavy reads (outcome maps, figures, downloads), kept apart so that
    /// a flood of them cannot refuse writes and small reads.
    pub heavy: Arc<Semaphore>,
    /// Origins allowed to send mutating requests besides the service's own.
    pub allowed_origins: Arc<[String]>,
}

/// Seconds a shed client is asked to wait.
const RETRY_AFTER_SECONDS: &str = "1";

/// Requests that change something: they need the token and pass the browser checks.
pub(super) fn mutating(method: &Method) -> bool {
    !matches!(*method, Method::GET | Method::HEAD | Method::OPTIONS)
}

/// Routes whose answers are large or costly to make: outcome maps in every format, sweep
/// exports and artifact downloads.
fn is_heavy(path: &str) -> bool {
    path.ends_with("/outcomes")
        || path.ends_with("/export")
        || path.ends_with("/outcomes.svg")
        || path.ends_with("/outcomes.png")
        || path.contains("/artifacts/")
}

/// The route load shedding leaves alone.
pub(super) const UNSHED_PATH: &str = "/healthz";

/// Answer 503 at once when the request's pool is at its limit (instead of letting requests
/// queue for a database connection for half a minute). `/healthz` is exempt: it touches
/// nothing and must answer while the API is busy.
pub async fn shed_load(State(state): State<AppState>, request: Request, next: Next) -> Response {
    let path = request.uri().path();
    if path == UNSHED_PATH {
        return next.run(request).await;
    }
    let pool = if is_heavy(path) { &state.requests.heavy } else { &state.requests.in_flight };
    let Ok(permit) = pool.clone().try_acquire_owned() else {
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

/// A request that takes longer than the limit (a stuck database) is answered 408 and its
/// work dropped.
pub async fn time_limit(State(state): State<AppState>, request: Request, next: Next) -> Response {
    let limit = state.requests.request_timeout;
    match tokio::time::timeout(limit, next.run(request)).await {
        Ok(response) => response,
        Err(_) => timeout_error(format!("the request was not complete within {} s", limit.as_secs_f64())),
    }
}

fn timeout_error(message: String) -> Response {
    ApiError::new(StatusCode::REQUEST_TIMEOUT, "request_timeout", message).into_response()
}

/// Read the whole body within the body deadline before the request goes on: a client that
/// drips its body is answered 408 soon, and holds no request slot meanwhile (load
/// shedding comes after this). Runs after the token check, so without the token nobody's
/// body is read at all.
pub async fn read_body(State(state): State<AppState>, request: Request, next: Next) -> Response {
    if !mutating(request.method()) {
        return next.run(request).await;
    }
    let (parts, body) = request.into_parts();
    let limit = state.requests.body_timeout;
    let bytes = match tokio::time::timeout(limit, axum::body::to_bytes(body, MAX_BODY_BYTES)).await {
        Err(_) => return timeout_error(format!("the request body was not complete within {} s", limit.as_secs_f64())),
        Ok(Err(_)) => {
            return ApiError::new(
                StatusCode::PAYLOAD_TOO_LARGE,
                "payload_too_large",
                format!("the request body is larger than {MAX_BODY_BYTES} bytes, or was cut off"),
            )
            .into_response()
        }
        Ok(Ok(bytes)) => bytes,
    };
    next.run(Request::from_parts(parts, Body::from(bytes))).await
}

/// Browsers send cross-site form posts with any content type and the attacker's `Origin`;
/// refuse those, so that a web page cannot submit or cancel sweeps with the user's access
/// to the service. Clients that send no `Origin` (curl, scripts) are not browsers.
pub async fn browser_checks(State(state): State<AppState>, request: Request, next: Next) -> Response {
    if mutating(request.method()) {
        let headers = request.headers();
        if let Err(problem) = origin_check(headers, &state.requests.allowed_origins) {
            let mut e = ApiError::new(
                StatusCode::FORBIDDEN,
                "forbidden_origin",
                format!("{problem}: this request may not change anything here (see --allowed-origins)"),
            );
            e.field = Some("Origin".into());
            return e.into_response();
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

/// An origin or a `Host` as (scheme, host, port), lower case, with the scheme's default
/// port filled in. `None` for anything else (`null`, a path, no host).
fn parse_origin(text: &str) -> Option<(String, String, u16)> {
    let text = text.trim().trim_end_matches('/').to_ascii_lowercase();
    let (scheme, authority) = text.split_once("://")?;
    let default = match scheme {
        "http" => 80,
        "https" => 443,
        _ => return None,
    };
    let (host, port) = split_authority(authority, default)?;
    Some((scheme.to_string(), host, port))
}

/// `host[:port]` or `[v6][:port]`.
fn split_authority(authority: &str, default_port: u16) -> Option<(String, u16)> {
    if authority.is_empty() || authority.contains(['/', '@', '?', '#', ' ']) {
        return None;
    }
    let (host, port) = if authority.starts_with('[') {
        let end = authority.find(']')?;
        let rest = &authority[end + 1..];
        (&authority[..=end], if rest.is_empty() { None } else { Some(rest.strip_prefix(':')?) })
    } else {
        match authority.split_once(':') {
            Some((h, p)) => (h, Some(p)),
            None => (authority, None),
        }
    };
    let port = match port {
        Some(p) => p.parse().ok()?,
        None => default_port,
    };
    (!host.is_empty()).then(|| (host.to_ascii_lowercase(), port))
}

/// Names no DNS rebinding can give this service: IP literals and `localhost`. A page on
/// any other name that reaches us (a rebound name) is someone else's page.
fn unrebindable(host: &str) -> bool {
    host == "localhost" || host.trim_start_matches('[').trim_end_matches(']').parse::<IpAddr>().is_ok()
}

/// Requests without `Origin` are not from a browser and pass. Otherwise exactly one
/// `Origin` must be one of the configured origins, or this service's own: plain `http`
/// (this service speaks no TLS), the same host and port as the `Host` the request was
/// sent to, and that host an IP address or `localhost`, so a DNS name rebound to this
/// address (`rebind.evil.example`) is refused.
fn origin_check(headers: &HeaderMap, allowed: &[String]) -> Result<(), String> {
    let mut origins = headers.get_all(header::ORIGIN).iter();
    let Some(origin) = origins.next() else { return Ok(()) };
    if origins.next().is_some() {
        return Err("more than one Origin header".into());
    }
    let shown = origin.to_str().unwrap_or("(not ASCII)");
    let refused = || format!("requests from origin {shown} are refused");
    let parsed = origin.to_str().ok().and_then(parse_origin).ok_or_else(refused)?;
    if allowed.iter().filter_map(|a| parse_origin(a)).any(|a| a == parsed) {
        return Ok(());
    }
    let host = headers.get(header::HOST).and_then(|h| h.to_str().ok()).and_then(|h| split_authority(h, 80));
    let (scheme, origin_host, origin_port) = parsed;
    match host {
        Some((h, p)) if scheme == "http" && h == origin_host && p == origin_port && unrebindable(&h) => Ok(()),
        _ => Err(refused()),
    }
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

    fn check(pairs: &[(&'static str, &'static str)], allowed: &[&str]) -> bool {
        let mut h = HeaderMap::new();
        for (k, v) in pairs {
            h.append(*k, HeaderValue::from_static(v));
        }
        let allowed: Vec<String> = allowed.iter().map(|s| s.to_string()).collect();
        origin_check(&h, &allowed).is_ok()
    }

    #[test]
    fn origins() {
        let host = ("host", "127.0.0.1:8080");
        assert!(check(&[host], &[]), "no Origin: not a browser");
        assert!(check(&[host, ("origin", "http://127.0.0.1:8080")], &[]));
        assert!(check(&[("host", "localhost:8080"), ("origin", "http://LOCALHOST:8080/")], &[]));
        assert!(check(&[("host", "[::1]:8080"), ("origin", "http://[::1]:8080")], &[]));
        assert!(check(&[("host", "127.0.0.1"), ("origin", "http://127.0.0.1:80")], &[]), "default port");
        assert!(!check(&[host, ("origin", "https://evil.example")], &[]));
        assert!(check(&[host, ("origin", "https://evil.example")], &["https://evil.example/"]));
        assert!(!check(&[host, ("origin", "null")], &[]));
        assert!(!check(&[host, ("origin", "https://127.0.0.1:8080")], &[]), "the scheme counts");
        assert!(!check(&[host, ("origin", "http://127.0.0.1:9090")], &[]), "the port counts");
        // DNS rebinding: Host and Origin agree, but the name is not this service's.
        let rebound = [("host", "rebind.evil.example:8080"), ("origin", "http://rebind.evil.example:8080")];
        assert!(!check(&rebound, &[]));
        assert!(check(&rebound, &["http://rebind.evil.example:8080"]), "unless configured");
        let two = [host, ("origin", "http://127.0.0.1:8080"), ("origin", "https://evil.example")];
        assert!(!check(&two, &[]), "every Origin header counts");
    }

    #[test]
    fn heavy_routes() {
        assert!(is_heavy("/api/v1/sweeps/3/outcomes"));
        assert!(is_heavy("/api/v1/sweeps/3/outcomes.png"));
        assert!(is_heavy("/api/v1/sweeps/3/export"));
        assert!(is_heavy("/api/v1/runs/3/artifacts/final.vtu"));
        assert!(!is_heavy("/api/v1/runs/3/artifacts"));
        assert!(!is_heavy("/api/v1/sweeps"));
    }

    #[test]
    fn json_content_types() {
        assert!(is_json(&headers(&[("content-type", "application/json")])));
        assert!(is_json(&headers(&[("content-type", "Application/JSON; charset=utf-8")])));
        assert!(!is_json(&headers(&[("content-type", "text/plain")])));
        assert!(!is_json(&headers(&[])));
    }
}
