//! Integration tests of vdbench-replay: one binary, one module per concern.
// std math is fine in tests: only production code must give the same bits
// on every machine (issue 14, clippy.toml).
#![allow(clippy::disallowed_methods)]

mod gnss_readers;
mod in_motion;
mod inputs;
mod malformed;
mod real_drive;
mod synthetic_drive;
