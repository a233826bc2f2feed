//! WORK IN PROGRESS (skeleton): the Riccati bound.
