//! Configuration errors: every one names the file, line, column and key, and
//! says which values are allowed (SPEC §7).

/// A configuration file or override that cannot be used.
///
/// The `Display` form is the message the user sees, e.g.
/// `scenarios/bad.toml:7:11: vehicle.mass_kg = -3: must be > 0 (kg)`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{file}: cannot read the file: {message}")]
    Io {
        /// The path as given.
        file: String,
        /// The operating system's reason.
        message: String,
    },
    /// The text is not valid TOML.
    #[error("{file}:{line}:{column}: TOML syntax error: {message}")]
    Syntax {
        /// File name.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column (characters).
        column: usize,
        /// The parser's explanation.
        message: String,
    },
    /// A key that the schema does not have.
    #[error(
        "{file}:{line}:{column}: unknown key `{key}`; allowed keys here: {}",
        list(allowed)
    )]
    UnknownKey {
        /// File name.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// Dotted path of the unknown key.
        key: String,
        /// The keys allowed in that table.
        allowed: Vec<String>,
    },
    /// A required key is absent.
    #[error("{file}:{line}:{column}: {key}: required key is missing")]
    MissingKey {
        /// File name.
        file: String,
        /// 1-based line (of the table that lacks the key).
        line: usize,
        /// 1-based column.
        column: usize,
        /// Dotted path of the missing key.
        key: String,
    },
    /// A value of the wrong TOML type (a string where a number belongs, …).
    #[error("{file}:{line}:{column}: {key} = {value}: wrong type: expected {expected}")]
    WrongType {
        /// File name.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// Dotted path.
        key: String,
        /// The value as written.
        value: String,
        /// What the key accepts.
        expected: String,
    },
    /// A value of the right type outside its allowed range.
    #[error("{file}:{line}:{column}: {key} = {value}{}: must be {allowed}", if *defaulted { " (default)" } else { "" })]
    InvalidValue {
        /// File name.
        file: String,
        /// 1-based line (of the value, or of the nearest written ancestor
        /// when the key was left at its default).
        line: usize,
        /// 1-based column.
        column: usize,
        /// Dotted path, e.g. `forcing[1].t_end_s`.
        key: String,
        /// The value as written (or the default's value).
        value: String,
        /// The allowed range, in words with units.
        allowed: String,
        /// The key is not written in the file: its default is what is wrong
        /// (it conflicts with another key).
        defaulted: bool,
    },
    /// An override (`--set`, a sweep axis) names a path the schema lacks.
    #[error("unknown config path `{path}`; valid paths: {}", list(valid))]
    UnknownPath {
        /// The path as given.
        path: String,
        /// Every valid path (array indices written `[]`).
        valid: Vec<String>,
    },
    /// An override path that exists but cannot be set as given (index out
    /// of range, malformed `KEY=VALUE`, a value where a table belongs).
    #[error("override `{path}`: {message}")]
    BadOverride {
        /// The path or `KEY=VALUE` text as given.
        path: String,
        /// Why it cannot be applied.
        message: String,
    },
}

fn list(items: &[String]) -> String {
    if items.is_empty() {
        "(none)".to_string()
    } else {
        items.join(", ")
    }
}

impl ConfigError {
    /// The dotted key the error is about, if it concerns one key.
    pub fn key(&self) -> Option<&str> {
        match self {
            Self::UnknownKey { key, .. }
            | Self::MissingKey { key, .. }
            | Self::WrongType { key, .. }
            | Self::InvalidValue { key, .. } => Some(key),
            Self::UnknownPath { path, .. } | Self::BadOverride { path, .. } => Some(path),
            Self::Io { .. } | Self::Syntax { .. } => None,
        }
    }
}
