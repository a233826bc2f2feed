//! Integration tests of vdbench-sweep (one test binary, one module per concern).

mod common;
mod coverage;
mod engine;
mod metrics_by_hand;
mod pipeline;
mod stream;
mod tune_known_optimum;
