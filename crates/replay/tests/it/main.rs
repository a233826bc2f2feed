//! Integration tests of vdbench-replay: one binary, one module per concern.

mod in_motion;
mod inputs;
mod malformed;
mod real_drive;
mod synthetic_drive;
