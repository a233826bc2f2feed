//! Integration tests of vdbench-replay: one binary, one module per concern.

mod malformed;
mod real_drive;
mod synthetic_drive;
