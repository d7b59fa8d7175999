//! accrete-service: the sweep service. An HTTP API (axum) accepts parameter sweeps,
//! stores them with their grid points in a database (SQLite by default, PostgreSQL for
//! several machines), and workers run every point through the SPH kernel via
//! `accrete-runner`, reporting results and outcome maps.
//!
//! Layout: [`config`] (every setting), [`artifacts`] (figures and snapshot kept per run),
//! [`storage`] (all SQL, behind the [`storage::Store`] trait), [`queue`] (claim, heartbeat,
//! rescue, retry), [`worker`], [`node`] (a process's workers and rescuer, also alone for
//! `accrete work`), [`engine`] (the only caller of the runner), [`spec`] (sweep requests),
//! [`bounds`] and [`ranges`] (what a run may cost, and
//! the physical range of every field), `api` (one module per resource), [`http`] (connection
//! limits and timeouts) and [`server`] (start-up and shutdown).

mod api;
pub mod artifacts;
pub mod bounds;
pub mod config;
pub mod engine;
pub mod error;
pub mod http;
pub mod metrics;
pub mod node;
pub mod numbers;
pub mod queue;
pub mod ranges;
pub mod refine;
pub mod refiner;
pub mod server;
pub mod spec;
pub mod storage;
pub mod transfer;
mod words;
pub mod worker;

pub use config::{Config, WorkConfig};
pub use node::{work, WorkerNode};
pub use server::{router, serve, Service, StartError};

/// The OpenAPI description served at `/api/openapi.json`.
pub const OPENAPI_JSON: &str = api::OPENAPI_JSON;
