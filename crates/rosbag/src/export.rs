//! export (to do)
