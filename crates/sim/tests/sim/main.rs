//! Integration tests of vdbench-sim (SPEC §2), one binary with modules.

mod common;
mod determinism;
mod dynamics;
mod properties;
mod sensors;
mod validation;
