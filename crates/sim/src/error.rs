//! The simulator's typed error (no panic on user input; STYLE "Errors").

/// Why a scenario was refused.
///
/// Every variant carries the offending number and says, in words, which values
/// are allowed, so that the CLI can print it as-is next to the file position.
#[non_exhaustive]
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum SimError {
    /// A parameter is outside its allowed range.
    #[error("invalid {field} = {value}: allowed {allowed}")]
    InvalidParameter {
        /// Dotted path as in the scenario file, e.g. `"vehicle.mass_kg"`,
        /// `"forcing[2].t_end_s"`, `"gnss.rate_hz"`.
        field: String,
        /// The refused value (may be NaN or ±∞).
        value: f64,
        /// The allowed range in words, e.g. `"> 0 and finite"`, `"[0, 1]"`.
        allowed: String,
    },
}

impl SimError {
    /// Shorthand for [`SimError::InvalidParameter`].
    pub(crate) fn invalid(
        field: impl Into<String>,
        value: f64,
        allowed: impl Into<String>,
    ) -> Self {
        Self::InvalidParameter {
            field: field.into(),
            value,
            allowed: allowed.into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn message_names_field_value_and_range() {
        let e = SimError::invalid("vehicle.mass_kg", -1.0, "> 0 and finite");
        assert_eq!(
            e.to_string(),
            "invalid vehicle.mass_kg = -1: allowed > 0 and finite"
        );
    }
}
