//! End-to-end tests of the `accrete` binary, the service, the dashboard, the deployments,
//! the README and the published maps: one test binary with a module per subject.
//!
//! One binary rather than one per file because each of them compiled the same service, HTTP
//! client and async code again (50–70 s each at the test profile's optimisation, the larger
//! part of a cold CI build). Run one subject with `cargo test --test e2e readme::`.

mod browser_support;
mod cli_support;
mod service_support;

mod api_fuzz;
mod cli_hardening;
mod cli_run;
mod dashboard_browser;
mod deploy_manifests;
mod deploy_slurm;
mod published_maps;
mod python_client;
mod readme;
mod service_abuse;
mod service_artifacts;
mod service_connections;
mod service_crash;
mod service_export;
mod service_hardening;
mod service_inputs;
mod service_lifecycle;
mod service_pg_sweep;
mod service_refine;
mod service_sweep;
mod service_validation;
mod service_work;
