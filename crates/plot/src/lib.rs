//! WORK IN PROGRESS (skeleton).
