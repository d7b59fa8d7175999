//! The HTTP API: one module per resource, the router and the bearer-token check here.

mod artifacts;
mod docs;
mod export;
mod figures;
mod health;
mod limits;
pub use limits::RequestLimits;
mod openapi;
pub use openapi::json as openapi_json;
mod outcomes;
mod query;
mod refined;
mod runs;
mod schemas;
#[cfg(test)]
mod shed_tests;
mod sweeps;
mod ui;
mod views;
mod vocabulary;

use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::{header, Method};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::Router;
use tokio::sync::{Notify, Semaphore};

use crate::config::Config;
use crate::error::{ApiError, ApiResult};
use crate::metrics::WorkerStats;
use crate::plan::SweepLimits;
use crate::storage::DynStore;

/// What every handler can reach.
#[derive(Clone)]
pub struct AppState {
    pub store: DynStore,
    /// What a sweep may ask for.
    pub sweep_limits: SweepLimits,
    pub token: Option<Arc<str>>,
    /// Poked after a submission or retry so idle workers look at once.
    pub wake: Arc<Notify>,
    pub stats: Arc<WorkerStats>,
    /// Where file artifacts are read from (`--artifact-dir`).
    pub artifact_dir: Option<Arc<std::path::Path>>,
    pub requests: RequestLimits,
    /// Export the database-wide gauges on `/metrics` (one node of several should).
    pub database_metrics: bool,
}

impl AppState {
    /// The state of [`router`] from the configuration.
    pub fn new(config: &Config, store: DynStore, wake: Arc<Notify>, stats: Arc<WorkerStats>) -> AppState {
        AppState {
            store,
            sweep_limits: SweepLimits {
                max_points: config.max_points,
                max_particles_per_run: config.max_particles_per_run,
                max_steps_per_run: config.max_steps_per_run,
                max_particle_steps_per_run: config.max_particle_steps_per_run,
                default_max_attempts: config.max_attempts,
            },
            token: config.token.as_deref().map(Arc::from),
            wake,
            stats,
            requests: RequestLimits {
                request_timeout: config.request_timeout(),
                body_timeout: config.body_timeout(),
                in_flight: Arc::new(Semaphore::new(config.max_concurrent_requests)),
                heavy: Arc::new(Semaphore::new(config.max_concurrent_heavy_requests)),
                allowed_origins: config.allowed_origins.iter().map(|o| o.trim().to_string()).collect(),
            },
            database_metrics: config.database_metrics,
            artifact_dir: config.work.artifact_dir.clone().map(Arc::from),
        }
    }
}

/// Every route of the service ([`openapi::routes`], where each is registered with its
/// description, so the OpenAPI document describes exactly these), behind the middleware.
pub fn router(state: AppState) -> Router {
    let (routes, _) = openapi::routes().split_for_parts();
    routes
        .fallback(no_route)
        .method_not_allowed_fallback(wrong_method)
        // Innermost first: load shedding (a request slot is only taken once the body is
        // in), the body deadline, the token (no body is read without it), the browser
        // checks, the time limit, and outermost JSON bodies for every error.
        .layer(middleware::from_fn_with_state(state.clone(), limits::shed_load))
        .layer(middleware::from_fn_with_state(state.clone(), limits::read_body))
        .layer(middleware::from_fn_with_state(state.clone(), require_token))
        .layer(middleware::from_fn_with_state(state.clone(), limits::browser_checks))
        .layer(middleware::from_fn_with_state(state.clone(), limits::time_limit))
        .layer(middleware::from_fn(limits::json_errors))
        .layer(middleware::from_fn_with_state(state.clone(), limits::count_responses))
        .with_state(state)
}

async fn no_route(method: Method, uri: axum::http::Uri) -> ApiError {
    ApiError::new(axum::http::StatusCode::NOT_FOUND, "no_route", format!("no route for {method} {}", uri.path()))
}

async fn wrong_method(method: Method, uri: axum::http::Uri) -> ApiError {
    ApiError::new(
        axum::http::StatusCode::METHOD_NOT_ALLOWED,
        "method_not_allowed",
        format!("{method} is not allowed on {}", uri.path()),
    )
}

/// Mutating requests need the bearer token when one is configured; reads stay open.
async fn require_token(State(state): State<AppState>, request: Request, next: Next) -> Response {
    if let (Some(token), true) = (&state.token, limits::mutating(request.method())) {
        let given =
            request.headers().get(header::AUTHORIZATION).and_then(|v| v.to_str().ok()).and_then(bearer_credentials);
        if !given.is_some_and(|g| constant_time_eq(g.as_bytes(), token.as_bytes())) {
            return ApiError::unauthorized().into_response();
        }
    }
    next.run(request).await
}

/// The credentials of `Authorization: Bearer TOKEN`; the scheme name is case-insensitive
/// (RFC 9110 §11.1), so `bearer` and `BEARER` count.
fn bearer_credentials(value: &str) -> Option<&str> {
    let (scheme, credentials) = value.trim().split_once(' ')?;
    scheme.eq_ignore_ascii_case("bearer").then(|| credentials.trim())
}

/// Comparison whose time does not depend on where the strings differ.
fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

/// Ids in paths: anything that is not a positive integer names no resource.
fn parse_id(raw: &str, what: &str) -> ApiResult<i64> {
    raw.parse::<i64>()
        .ok()
        .filter(|&id| id > 0)
        .ok_or_else(|| ApiError::not_found(format!("no {what} with id {raw:?}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn token_comparison() {
        assert!(constant_time_eq(b"secret", b"secret"));
        assert!(!constant_time_eq(b"secret", b"secreT"));
        assert!(!constant_time_eq(b"secret", b"secret2"));
    }

    #[test]
    fn bearer_scheme_is_case_insensitive() {
        assert_eq!(bearer_credentials("Bearer abc"), Some("abc"));
        assert_eq!(bearer_credentials("bearer abc"), Some("abc"));
        assert_eq!(bearer_credentials("BEARER  abc "), Some("abc"));
        assert_eq!(bearer_credentials("Basic abc"), None);
        assert_eq!(bearer_credentials("Bearer"), None);
    }

    #[test]
    fn ids() {
        assert_eq!(parse_id("12", "sweep"), Ok(12));
        assert!(parse_id("0", "sweep").is_err());
        assert!(parse_id("abc", "sweep").is_err());
        assert!(parse_id("-3", "run").is_err());
    }
}
