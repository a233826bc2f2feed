//! The `vdbench` command line (skeleton).
fn main() {}
