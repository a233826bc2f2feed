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
        "{file}:{line}:{column}: unknown key `{key}`;{} allowed keys here: {}",
        suggestion(key.rsplit('.').next().unwrap_or(key), allowed),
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
    #[error(
        "unknown config path `{path}`;{} {}",
        suggestion(path, valid),
        nearby_paths(path, valid)
    )]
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

/// The candidate closest to `word` if it is close enough to be a typo:
/// Jaro similarity > 0.7, clap's own rule for misspelt subcommands.
pub fn did_you_mean<'c>(word: &str, candidates: &'c [String]) -> Option<&'c str> {
    candidates
        .iter()
        .map(|c| (strsim::jaro(word, c), c))
        .filter(|(score, _)| *score > 0.7)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, c)| c.as_str())
}

/// What to tell about an unknown `path`: a suggestion if one is close, and
/// the valid paths next to it (not all of them).
pub fn path_hint(path: &str, valid: &[String]) -> String {
    format!("{} {}", suggestion(path, valid), nearby_paths(path, valid))
        .trim_start()
        .to_string()
}

/// ` did you mean `x`?` or nothing.
fn suggestion(word: &str, candidates: &[String]) -> String {
    did_you_mean(word, candidates).map_or_else(String::new, |c| format!(" did you mean `{c}`?"))
}

/// The valid paths next to an unknown one: those under its longest valid
/// parent (`gnss.rat_hz` → the keys of `gnss`), or the top-level keys; not
/// all of the several hundred paths.
fn nearby_paths(path: &str, valid: &[String]) -> String {
    let mut parent = path;
    let under: Vec<String> = loop {
        let Some((p, _)) = parent.rsplit_once('.') else {
            break valid.iter().filter(|v| !v.contains('.')).cloned().collect();
        };
        parent = p;
        let prefix = format!("{p}.");
        let children: Vec<String> = valid
            .iter()
            .filter(|v| {
                v.strip_prefix(&prefix)
                    .is_some_and(|rest| !rest.contains('.'))
            })
            .cloned()
            .collect();
        if !children.is_empty() {
            break children;
        }
    };
    if under.iter().any(|u| u.contains('.')) {
        format!("valid paths under `{parent}`: {}", list(&under))
    } else {
        format!("valid top-level keys: {}", list(&under))
    }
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

/// The unit of a file key, read from its suffix (SI units in key names), for
/// error messages: `vehicle.mass_kg` → `kg`. `None` for unitless keys.
pub fn unit_of_key(key: &str) -> Option<&'static str> {
    let last = key.rsplit('.').next().unwrap_or(key);
    let last = last.split('[').next().unwrap_or(last);
    // Longest suffixes first: `_nmsprad` before `_rad`, `_mps2` before `_s`.
    const UNITS: [(&str, &str); 19] = [
        ("_mps2_per_sqrt_s", "m/s²/√s"),
        ("_radps2", "rad/s²"),
        ("_dps2", "°/s²"),
        ("_dps_per_sqrt_s", "°/s/√s"),
        ("_nmsprad", "N·m·s/rad"),
        ("_nspm", "N·s/m"),
        ("_kgm2", "kg·m²"),
        ("_mps2", "m/s²"),
        ("_mps", "m/s"),
        ("_dps", "°/s"),
        ("_deg", "°"),
        ("_rad", "rad"),
        ("_hz", "Hz"),
        ("_kg", "kg"),
        ("_nm", "N·m"),
        ("_n", "N"),
        ("_m", "m"),
        ("_s", "s"),
        ("_m2", "m²"),
    ];
    UNITS
        .iter()
        .find(|(suffix, _)| last.ends_with(suffix))
        .map(|(_, unit)| *unit)
}

/// "`allowed` (unit)" for a key with a unit, else `allowed`.
pub fn with_unit(key: &str, allowed: &str) -> String {
    match unit_of_key(key) {
        // An allowed text that ends in a parenthesis already gives its unit.
        Some(u) if !allowed.ends_with(')') => format!("{allowed} ({u})"),
        _ => allowed.to_string(),
    }
}
