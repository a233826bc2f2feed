//! A cell of the resume store as a file, written and read run by run (issue 12):
//! neither side holds a JSON tree of the whole cell (several KiB per run)
//! or a second copy of its runs, only one run's JSON at a time.
//!
//! The format is that of the tree `{"format":1,"hash":…,"index":…,
//! "params":[…],"results":[run, …],"runs":…,"seed0":…}` (serde_json's maps
//! are sorted; each run is [`encode_run`]), byte for byte.

use std::fmt;
use std::io::{Read, Write};
use std::path::Path;

use serde::de::{DeserializeSeed, Error as _, IgnoredAny, MapAccess, SeqAccess, Visitor};
use serde_json::{json, Value};
use vdbench_atomicfile::AtomicWriter;

use crate::metrics::{Metrics, RunFailure, RunResult, METRIC_COUNT, METRIC_NAMES};

/// Writes a finished cell to the store atomically, run by run: the bytes of
/// `encode_cell(..).to_string()` (serde_json's maps are sorted: format,
/// hash, index, params, results, runs, seed0), without a copy of the cell
/// or a JSON tree of all its runs (that transient was several KiB per run).
pub(crate) fn write_cell<'r>(
    path: &Path,
    index: usize,
    params: &[(String, String)],
    hash: &str,
    runs: usize,
    seed0: u64,
    results: impl Iterator<Item = &'r RunResult>,
) -> std::io::Result<()> {
    let mut w = AtomicWriter::create(path)?;
    write!(w, "{{\"format\":1,\"hash\":")?;
    serde_json::to_writer(&mut w, hash)?;
    write!(w, ",\"index\":{index},\"params\":")?;
    serde_json::to_writer(&mut w, params)?;
    w.write_all(b",\"results\":[")?;
    for (i, r) in results.enumerate() {
        if i > 0 {
            w.write_all(b",")?;
        }
        serde_json::to_writer(&mut w, &encode_run(r))?;
    }
    write!(w, "],\"runs\":{runs},\"seed0\":{seed0}}}")?;
    w.commit()
}

/// Reads the runs of a stored cell from `reader`, one run's JSON at a time,
/// into a vector of exactly `runs` places; the file must have the key `hash`
/// and `runs` runs.
pub(crate) fn read_cell(
    reader: impl Read,
    hash: &str,
    runs: usize,
) -> Result<Vec<RunResult>, String> {
    let mut de = serde_json::Deserializer::from_reader(reader);
    let cell = StoredCell { hash, runs }
        .deserialize(&mut de)
        .map_err(|e| e.to_string())?;
    de.end().map_err(|e| e.to_string())?;
    Ok(cell)
}

/// The top-level object: checks `hash` and `runs`, decodes `results`.
struct StoredCell<'a> {
    hash: &'a str,
    runs: usize,
}

impl<'de> DeserializeSeed<'de> for StoredCell<'_> {
    type Value = Vec<RunResult>;

    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_map(self)
    }
}

impl<'de> Visitor<'de> for StoredCell<'_> {
    type Value = Vec<RunResult>;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a stored cell (a JSON object)")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let (mut hash_seen, mut runs_seen, mut results) = (false, false, None);
        while let Some(key) = map.next_key::<String>()? {
            match key.as_str() {
                "hash" => {
                    if map.next_value::<Value>()?.as_str() != Some(self.hash) {
                        return Err(A::Error::custom(format!("hash field is not {}", self.hash)));
                    }
                    hash_seen = true;
                }
                "runs" => {
                    if map.next_value::<Value>()?.as_u64() != Some(self.runs as u64) {
                        return Err(A::Error::custom(format!("runs field is not {}", self.runs)));
                    }
                    runs_seen = true;
                }
                "results" => {
                    let seed = RunsSeed {
                        expected: self.runs,
                        first: 0,
                    };
                    results = Some(match map.next_value_seed(seed)? {
                        Ok(r) => r,
                        Err(RunsError::Count(n)) => {
                            return Err(A::Error::custom(format!(
                                "{n} results, expected {}",
                                self.runs
                            )))
                        }
                        Err(RunsError::Run(e)) => return Err(A::Error::custom(e)),
                    });
                }
                _ => {
                    map.next_value::<IgnoredAny>()?;
                }
            }
        }
        if !hash_seen {
            return Err(A::Error::custom(format!("hash field is not {}", self.hash)));
        }
        if !runs_seen {
            return Err(A::Error::custom(format!("runs field is not {}", self.runs)));
        }
        results.ok_or_else(|| A::Error::custom("no results array"))
    }
}

/// Why a results array was refused.
#[derive(Debug)]
pub(crate) enum RunsError {
    /// It has this many runs, not the expected number.
    Count(usize),
    /// A run's JSON does not decode ([`decode_run`]'s message).
    Run(String),
}

/// A results array of `expected` runs, each decoded as it is read into a
/// vector of exactly `expected` places; run i is named `first + i` in
/// errors. A refused array is read to its end (skipping), so that the
/// caller can report the refusal rather than a syntax error.
pub(crate) struct RunsSeed {
    /// The number of runs the array must have.
    pub expected: usize,
    /// The number of the array's first run.
    pub first: usize,
}

impl<'de> DeserializeSeed<'de> for RunsSeed {
    type Value = Result<Vec<RunResult>, RunsError>;

    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_seq(self)
    }
}

impl<'de> Visitor<'de> for RunsSeed {
    type Value = Result<Vec<RunResult>, RunsError>;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "a results array of {} runs", self.expected)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut out = Vec::with_capacity(self.expected);
        while out.len() < self.expected {
            let Some(run) = seq.next_element::<Value>()? else {
                return Ok(Err(RunsError::Count(out.len())));
            };
            match decode_run(&run, self.first + out.len()) {
                Ok(r) => out.push(r),
                Err(e) => {
                    while seq.next_element::<IgnoredAny>()?.is_some() {}
                    return Ok(Err(RunsError::Run(e)));
                }
            }
        }
        let mut extra = 0;
        while seq.next_element::<IgnoredAny>()?.is_some() {
            extra += 1;
        }
        Ok(if extra == 0 {
            Ok(out)
        } else {
            Err(RunsError::Count(self.expected + extra))
        })
    }
}

/// JSON has no NaN or ∞: finite → number, NaN → null, ±∞ → "inf"/"-inf", so
/// a loaded cell gives back the very bits it stored.
pub(crate) fn encode_f64(x: f64) -> Value {
    match serde_json::Number::from_f64(x) {
        Some(n) => Value::Number(n),
        None if x.is_nan() => Value::Null,
        None if x > 0.0 => Value::String("inf".into()),
        None => Value::String("-inf".into()),
    }
}

pub(crate) fn decode_f64(v: &Value) -> Option<f64> {
    match v {
        Value::Null => Some(f64::NAN),
        Value::Number(n) => n.as_f64(),
        Value::String(s) if s == "inf" => Some(f64::INFINITY),
        Value::String(s) if s == "-inf" => Some(f64::NEG_INFINITY),
        _ => None,
    }
}

/// One run's metrics as JSON (exact: see [`encode_f64`]); shared by the
/// resume store and sweep shards.
pub(crate) fn encode_run(r: &RunResult) -> Value {
    let ests: Vec<Value> = r
        .per_estimator
        .iter()
        .map(|(name, m)| {
            let metrics: serde_json::Map<String, Value> = m
                .iter()
                .map(|(k, v)| (k.to_string(), encode_f64(v)))
                .collect();
            json!({ "name": name, "metrics": metrics })
        })
        .collect();
    let mut v = json!({ "gnss_rmse_m": encode_f64(r.gnss_rmse_m), "estimators": ests });
    // Only a --keep-going run has failures; without them the bytes are those
    // of the format before failures were recorded.
    if !r.failures.is_empty() {
        let failures: Vec<Value> = r
            .failures
            .iter()
            .map(|f| json!({ "estimator": f.estimator, "message": f.message }))
            .collect();
        v["failures"] = Value::Array(failures);
    }
    v
}

/// The inverse of [`encode_run`]; `i` names the run in errors.
pub(crate) fn decode_run(r: &Value, i: usize) -> Result<RunResult, String> {
    let gnss_rmse_m = r
        .get("gnss_rmse_m")
        .and_then(decode_f64)
        .ok_or_else(|| format!("run {i}: bad gnss_rmse_m"))?;
    let ests = r
        .get("estimators")
        .and_then(Value::as_array)
        .ok_or_else(|| format!("run {i}: no estimators array"))?;
    let mut per_estimator = Vec::with_capacity(ests.len());
    for e in ests {
        let name = e
            .get("name")
            .and_then(Value::as_str)
            .ok_or_else(|| format!("run {i}: estimator without a name"))?;
        let mut vals = [f64::NAN; METRIC_COUNT];
        for (slot, metric) in vals.iter_mut().zip(METRIC_NAMES) {
            *slot = e
                .get("metrics")
                .and_then(|m| m.get(metric))
                .and_then(decode_f64)
                .ok_or_else(|| format!("run {i}, {name}: bad or missing {metric}"))?;
        }
        per_estimator.push((name.to_string(), Metrics::from_values(vals)));
    }
    let mut failures = Vec::new();
    if let Some(list) = r.get("failures") {
        for f in list
            .as_array()
            .ok_or_else(|| format!("run {i}: failures is not an array"))?
        {
            let text = |key: &str| {
                f.get(key)
                    .and_then(Value::as_str)
                    .map(String::from)
                    .ok_or_else(|| format!("run {i}: a failure without {key}"))
            };
            let estimator = text("estimator")?;
            if !per_estimator.iter().any(|(n, _)| *n == estimator) {
                return Err(format!(
                    "run {i}: failure of unknown estimator {estimator:?}"
                ));
            }
            failures.push(RunFailure {
                estimator,
                message: text("message")?,
            });
        }
    }
    Ok(RunResult {
        gnss_rmse_m,
        per_estimator,
        failures,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::Metrics;

    fn run(x: f64) -> RunResult {
        let mut m = Metrics::nan();
        m.vel_rmse_mps = x;
        RunResult {
            gnss_rmse_m: x,
            per_estimator: vec![("ins-ekf".into(), m)],
            failures: Vec::new(),
        }
    }

    /// A cell of `n` runs as its file's text.
    fn text(hash: &str, runs_field: usize, n: usize) -> String {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("c.json");
        let runs: Vec<RunResult> = (0..n).map(|i| run(i as f64 * 0.1)).collect();
        let written = write_cell(&path, 0, &[], hash, runs_field, 1, runs.iter());
        assert!(written.is_ok(), "{written:?}");
        std::fs::read_to_string(&path).unwrap_or_default()
    }

    #[test]
    fn a_cell_reads_back_into_exactly_its_runs() {
        let cell = read_cell(text("ab", 3, 3).as_bytes(), "ab", 3).expect("reads");
        assert_eq!((cell.len(), cell.capacity()), (3, 3));
        assert_eq!(cell[2].gnss_rmse_m.to_bits(), (2.0f64 * 0.1).to_bits());
        assert_eq!(cell[2].per_estimator[0].1.vel_rmse_mps, 2.0 * 0.1);
    }

    #[test]
    fn a_wrong_key_count_or_trailing_text_is_an_error() {
        let err = |t: &str, runs| {
            read_cell(t.as_bytes(), "ab", runs)
                .err()
                .unwrap_or_default()
        };
        assert!(err(&text("ba", 3, 3), 3).starts_with("hash field is not ab"));
        assert!(err(&text("ab", 4, 3), 3).starts_with("runs field is not 3"));
        assert!(err(&text("ab", 3, 2), 3).starts_with("2 results, expected 3"));
        assert!(err(&text("ab", 3, 5), 3).starts_with("5 results, expected 3"));
        assert!(!err(&(text("ab", 3, 3) + "x"), 3).is_empty());
        assert!(!err("{\"hash\": 1", 3).is_empty());
        assert!(err("{\"hash\":\"ab\",\"runs\":3}", 3).starts_with("no results array"));
    }
}
