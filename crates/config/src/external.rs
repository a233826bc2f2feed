//! `[estimators.external.<name>]`: estimators in other processes, speaking
//! the line protocol of docs/PROTOCOL.md (crate `vdbench-external`).
//!
//! ```toml
//! [estimators.external.my-kf]
//! command = ["python3", "examples/external/cv_kf.py"]  # program + arguments, no shell
//! timeout_s = 60        # per run, start to exit (default 60)
//! cwd = "."             # working directory, relative to this file's directory
//!                       # (default: vdbench's own)
//! ```
//!
//! Once declared, `my-kf` is an estimator name like `cascade`: in
//! `estimators.run`, `--estimators`, sweep files and replay's `--config`.

use super::error::ConfigError;
use super::source::SourceDoc;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use vdbench_estimator::resolved::ESTIMATOR_NAMES;
use vdbench_estimator::CustomEstimator;
use vdbench_external::{ExternalSpec, DEFAULT_TIMEOUT_S};

/// One `[estimators.external.<name>]` table.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ExternalTable {
    /// Program and arguments, run without a shell.
    pub command: Vec<String>,
    /// Per-run timeout \[s\] (default [`DEFAULT_TIMEOUT_S`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timeout_s: Option<f64>,
    /// Working directory of the process, relative to the scenario file's
    /// directory (default: vdbench's own).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cwd: Option<String>,
}

/// Whether `name` can name an external estimator: a safe file name that
/// is not a built-in estimator's.
fn check_name(src: &SourceDoc, name: &str) -> Result<(), ConfigError> {
    let key = format!("estimators.external.{name}");
    let safe = !name.is_empty()
        && name.len() <= 64
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        && !name.starts_with('-');
    if !safe {
        return Err(src.invalid_value(
            &key,
            format!("{name:?}"),
            "a name of 1–64 letters, digits, `-` and `_` (it names output files)",
        ));
    }
    if ESTIMATOR_NAMES.contains(&name) {
        return Err(src.invalid_value(
            &key,
            format!("{name:?}"),
            format!(
                "a name that is not a built-in estimator's ({})",
                ESTIMATOR_NAMES.join(", ")
            ),
        ));
    }
    Ok(())
}

/// Validates every external table and builds its estimator configuration,
/// in name order; `scenario` goes into the protocol header.
pub fn resolve(
    src: &SourceDoc,
    tables: &BTreeMap<String, ExternalTable>,
    scenario: &str,
) -> Result<Vec<CustomEstimator>, ConfigError> {
    let mut out = Vec::with_capacity(tables.len());
    for (name, t) in tables {
        check_name(src, name)?;
        let key = |k: &str| format!("estimators.external.{name}.{k}");
        if t.command.is_empty() || t.command[0].trim().is_empty() {
            return Err(src.invalid_value(
                &key("command"),
                "[]",
                "a non-empty array: the program, then its arguments",
            ));
        }
        let timeout_s = t.timeout_s.unwrap_or(DEFAULT_TIMEOUT_S);
        if !(timeout_s.is_finite() && timeout_s > 0.0) {
            return Err(src.invalid_value(&key("timeout_s"), timeout_s, "a finite number > 0 (s)"));
        }
        let spec = ExternalSpec {
            name: name.clone(),
            command: t.command.clone(),
            cwd: t.cwd.as_deref().map(|c| cwd_of(src, c)),
            timeout_s,
            scenario: scenario.to_string(),
        };
        out.push(CustomEstimator::new(name.clone(), spec));
    }
    Ok(out)
}

/// `cwd` as written, relative to the scenario file's directory (as a sweep
/// file's `base` is to the sweep file): the same file works from any
/// directory vdbench is started in (issue 26).
fn cwd_of(src: &SourceDoc, cwd: &str) -> std::path::PathBuf {
    let p = std::path::Path::new(cwd);
    if p.is_absolute() {
        return p.to_path_buf();
    }
    match std::path::Path::new(src.file()).parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.join(p),
        _ => p.to_path_buf(),
    }
}

/// The external estimator names a scenario document declares, without
/// validating anything (to accept them on the command line before loading).
pub fn declared_names(src: &SourceDoc) -> Vec<String> {
    src.document()
        .get("estimators")
        .and_then(|e| e.get("external"))
        .and_then(|x| x.as_table_like())
        .map(|t| t.iter().map(|(k, _)| k.to_string()).collect())
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::super::load_scenario_str;

    fn scenario(extra: &str) -> String {
        let base = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/straight.toml"
        ))
        .expect("straight.toml");
        format!("{base}\n{extra}")
    }

    #[test]
    fn a_declared_external_runs_by_name() {
        let s = load_scenario_str(
            &scenario(
                "[estimators.external.my-kf]\ncommand = [\"python3\", \"kf.py\"]\ntimeout_s = 5\n",
            )
            .replace(
                "run = [\"cascade\", \"naive-ca\", \"ins-ekf\", \"ins-rts\"]",
                "run = [\"ins-ekf\", \"my-kf\"]",
            ),
            "s.toml",
        );
        let s = match s {
            Ok(s) => s,
            Err(e) => panic!("{e}"),
        };
        let names: Vec<&str> = s.estimators.iter().map(|e| e.name()).collect();
        assert_eq!(names, ["ins-ekf", "my-kf"]);
        let text = format!("{:?}", s.estimators[1]);
        assert!(
            text.contains("python3") && text.contains("timeout_s=5"),
            "{text}"
        );
    }

    #[test]
    fn bad_tables_are_positioned_errors() {
        for (table, needle) in [
            (
                "[estimators.external.my-kf]\ncommand = []\n",
                "estimators.external.my-kf.command",
            ),
            (
                "[estimators.external.my-kf]\ncommand = [\"x\"]\ntimeout_s = -1\n",
                "estimators.external.my-kf.timeout_s",
            ),
            (
                "[estimators.external.cascade]\ncommand = [\"x\"]\n",
                "built-in",
            ),
            (
                "[estimators.external.\"a b\"]\ncommand = [\"x\"]\n",
                "letters, digits",
            ),
            (
                "[estimators.external.k]\ncommand = [\"x\"]\nshell = true\n",
                "shell",
            ),
        ] {
            let err = load_scenario_str(&scenario(table), "s.toml").map(|_| ());
            let msg = err.err().map(|e| e.to_string()).unwrap_or_default();
            assert!(msg.contains(needle), "{table}: {msg}");
            assert!(msg.contains("s.toml:"), "positioned: {msg}");
        }
    }
}
