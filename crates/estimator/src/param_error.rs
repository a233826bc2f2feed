//! The one error type for estimator parameters: every estimator's
//! `validate`, [`crate::SensorNoise::validate`] and
//! [`crate::EstimatorConfig::check`] return it, so callers map one type.

/// A parameter outside its allowed range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParamError {
    /// `field` (a dotted path, e.g. `"gnss_gain.g_max"`, `"body_q.density[3]"`)
    /// has `value`, which is outside `allowed`.
    #[error("{field} = {value} is out of range (allowed: {allowed})")]
    OutOfRange {
        /// Dotted path of the offending field.
        field: String,
        /// The rejected value.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
}

pub(crate) fn out_of_range(
    field: impl Into<String>,
    value: f64,
    allowed: &'static str,
) -> ParamError {
    ParamError::OutOfRange {
        field: field.into(),
        value,
        allowed,
    }
}

pub(crate) fn check_nonneg(field: impl Into<String>, v: f64) -> Result<(), ParamError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(out_of_range(field, v, "finite and >= 0"))
    }
}

pub(crate) fn check_positive(field: impl Into<String>, v: f64) -> Result<(), ParamError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(out_of_range(field, v, "finite and > 0"))
    }
}
