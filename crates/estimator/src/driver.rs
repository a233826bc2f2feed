//! WORK IN PROGRESS (skeleton): feeds streams to an estimator.
