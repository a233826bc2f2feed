//! Integration tests of vdbench-sim (SPEC §2), one binary with modules.
// std math is fine in tests: only production code must give the same bits
// on every machine (issue 14, clippy.toml).
#![allow(clippy::disallowed_methods)]

mod common;
mod determinism;
mod dynamics;
mod properties;
mod sensors;
mod validation;
