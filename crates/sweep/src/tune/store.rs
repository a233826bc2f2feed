//! The resume store of a tuning run: `DIR/evals.json`, every (candidate,
//! item) objective value computed so far, written atomically after each
//! batch. Values are stored as their f64 bit patterns (hex), so a resumed run
//! gives back the very bits (NaN included) and hence the same report.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use super::Item;
use vdbench_atomicfile::write_atomic;

/// A computed value's key: the candidate's bit patterns and the item.
pub type EvalKey = (Vec<u64>, Item);

/// Why the store cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StoreError {
    /// Reading or writing failed.
    #[error("tune store {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The IO error.
        source: std::io::Error,
    },
    /// The file is not a store of this problem.
    #[error("tune store {} is unusable ({reason}); delete it or run without --resume", path.display())]
    Unusable {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

/// The store file in `dir`.
pub fn store_file(dir: &Path) -> PathBuf {
    dir.join("evals.json")
}

/// Loads the values of `dir`'s store; an absent file is an empty store.
pub fn load(dir: &Path, fingerprint: &str) -> Result<HashMap<EvalKey, f64>, StoreError> {
    let path = store_file(dir);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(HashMap::new()),
        Err(source) => return Err(StoreError::Io { path, source }),
    };
    let bad = |reason: String| StoreError::Unusable {
        path: path.clone(),
        reason,
    };
    let v: Value = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    if v.get("fingerprint").and_then(Value::as_str) != Some(fingerprint) {
        return Err(bad(
            "it was written for another problem (data, estimator, parameters or objective differ)"
                .into(),
        ));
    }
    let evals = v
        .get("evals")
        .and_then(Value::as_array)
        .ok_or_else(|| bad("no evals array".into()))?;
    let hex = |v: &Value| v.as_str().and_then(|s| u64::from_str_radix(s, 16).ok());
    let mut out = HashMap::with_capacity(evals.len());
    for (i, e) in evals.iter().enumerate() {
        let parse = || -> Option<(EvalKey, f64)> {
            let c: Option<Vec<u64>> = e.get("c")?.as_array()?.iter().map(hex).collect();
            let group = usize::try_from(e.get("g")?.as_u64()?).ok()?;
            let run = usize::try_from(e.get("r")?.as_u64()?).ok()?;
            let value = f64::from_bits(hex(e.get("v")?)?);
            Some(((c?, Item { group, run }), value))
        };
        let (k, val) = parse().ok_or_else(|| bad(format!("entry {i} is malformed")))?;
        out.insert(k, val);
    }
    Ok(out)
}

/// Writes every value of `evals` to `dir`'s store (sorted, so the file does
/// not depend on the order of computation).
pub fn save(
    dir: &Path,
    fingerprint: &str,
    evals: &HashMap<EvalKey, f64>,
) -> Result<(), StoreError> {
    let path = store_file(dir);
    let io = |source| StoreError::Io {
        path: path.clone(),
        source,
    };
    std::fs::create_dir_all(dir).map_err(io)?;
    let mut keys: Vec<&EvalKey> = evals.keys().collect();
    keys.sort_by(|a, b| (&a.0, a.1.group, a.1.run).cmp(&(&b.0, b.1.group, b.1.run)));
    let entries: Vec<Value> = keys
        .into_iter()
        .map(|k| {
            let c: Vec<String> = k.0.iter().map(|b| format!("{b:016x}")).collect();
            json!({ "c": c, "g": k.1.group, "r": k.1.run, "v": format!("{:016x}", evals[k].to_bits()) })
        })
        .collect();
    let doc = json!({ "format": 1, "fingerprint": fingerprint, "evals": entries });
    write_atomic(&path, doc.to_string().as_bytes()).map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_keeps_bits_and_refuses_other_problems() {
        let dir = tempfile::tempdir().unwrap();
        let mut m = HashMap::new();
        m.insert((vec![1.5f64.to_bits()], Item { group: 1, run: 3 }), 0.25);
        m.insert(
            (vec![2.0f64.to_bits()], Item { group: 0, run: 0 }),
            f64::NAN,
        );
        save(dir.path(), "fp", &m).unwrap();
        let back = load(dir.path(), "fp").unwrap();
        assert_eq!(back.len(), 2);
        assert_eq!(
            back[&(vec![1.5f64.to_bits()], Item { group: 1, run: 3 })],
            0.25
        );
        assert!(back[&(vec![2.0f64.to_bits()], Item { group: 0, run: 0 })].is_nan());
        let e = load(dir.path(), "other").unwrap_err();
        assert!(e.to_string().contains("another problem"), "{e}");
        assert!(load(&dir.path().join("none"), "fp").unwrap().is_empty());
    }
}
