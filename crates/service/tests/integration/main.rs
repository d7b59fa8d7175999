//! Integration tests of the service crate: the API against its OpenAPI description, the
//! sweep validator under fuzzing, and the queue mechanics on both backends (the checks in
//! `queue_checks/` are written once against the `Store` trait). One test binary with a
//! module per subject, so the service's async code is compiled for tests once, not four
//! times. Run one subject with `cargo test -p accrete-service --test integration api_schemas::`.

mod queue_checks;

mod api_schemas;
mod fuzz_sweeps;
mod queue_postgres;
mod queue_sqlite;
