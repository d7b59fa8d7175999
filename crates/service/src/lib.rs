//! accrete-service: the sweep service. An HTTP API (axum) accepts parameter sweeps,
//! stores them with their grid points in a database (SQLite by default, PostgreSQL for
//! several machines), and workers run every point through the SPH kernel via
//! `accrete-runner`, reporting results and outcome maps.
//!
//! Layers, each using only those below it:
//! - HTTP, on top: `api` (one module per resource, the router, request limits, the views),
//!   [`error`] (how every failure answers), [`http`] (the accept loop: connection cap and
//!   header timeout);
//! - processes: [`server`] (`accrete serve`: the HTTP server beside this process's workers)
//!   and [`node`] (`accrete work`: workers alone), both on `lifecycle` (start-up errors,
//!   spawning the workers, signals, drain at shutdown);
//! - work: [`work`] (the queue's claim, heartbeat, rescue and retry; the workers; the
//!   engine, the only module that runs a simulation; artifacts; the refinement step);
//! - [`transfer`] (the export file of a sweep) and [`metrics`] (the `/metrics` text and
//!   this process's counters);
//! - storage: [`storage`] (all SQL, behind the [`storage::Store`] trait);
//! - planning, pure: [`plan`] (sweep requests, what a run may cost, the physical range of
//!   every field, the logic of adaptive refinement; errors are [`plan::PlanError`]);
//! - below everything: [`config`] (every setting) and two helpers for messages (`numbers`,
//!   `words`).

mod api;
pub mod config;
pub mod error;
pub mod http;
mod lifecycle;
pub mod metrics;
pub mod node;
pub mod numbers;
pub mod plan;
pub mod server;
pub mod storage;
pub mod transfer;
mod words;
pub mod work;

pub use config::{Config, WorkConfig};
pub use lifecycle::StartError;
pub use node::{work, WorkerNode};
pub use server::{router, serve, Service};

/// The OpenAPI document served at `/api/openapi.json` (generated from the API's handlers and
/// types; `api/openapi.json` in the repository is a copy a test keeps current).
pub fn openapi_json() -> String {
    api::openapi_json()
}
