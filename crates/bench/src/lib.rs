//! Benchmarks that tell a user what a resolution costs and how wrong it is, and the stress
//! tests that show the kernel stays stable.
//!
//! This crate owns:
//! - [`convergence`]: a resolution ladder of one scenario and numerics variations at a
//!   fixed resolution, each run through [`accrete_runner::run`]; errors against the finest
//!   run and a Richardson estimate of the converged value ([`richardson`]);
//! - [`stability`]: long stress cases (sphere at rest, spinning sphere, jittered lattice,
//!   a grid of extreme inputs) with the numbers they reach;
//! - [`profiles`]: the run profiles (skips, screening) against the full settings, and the
//!   kernel's throughput;
//! - [`time_bins`]: what individual (block) time steps would save on a run;
//! - [`report`]: CSV and markdown tables of the above (plots through `accrete-output`).
//!
//! The command line (`accrete bench ...`) is a thin layer over this crate; the numbers it
//! produced are in `docs/benchmarks.md`.

pub mod convergence;
pub mod profiles;
pub mod report;
pub mod richardson;
pub mod stability;
pub mod time_bins;
