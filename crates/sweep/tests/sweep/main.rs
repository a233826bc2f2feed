//! Integration tests of vdbench-sweep (one test binary, one module per concern).
// std math and rand_distr are fine in tests: only production code must give the same bits
// on every machine (issue 14, clippy.toml).
#![allow(clippy::disallowed_methods, clippy::disallowed_types)]

mod common;
mod coverage;
mod engine;
mod metrics_by_hand;
mod pipeline;
mod stream;
mod tune_known_optimum;
