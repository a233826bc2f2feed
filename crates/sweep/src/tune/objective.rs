//! The objective of a tuning run: one number per run, from its [`Metrics`],
//! lower is better.

use std::fmt;
use std::str::FromStr;

use crate::metrics::{metric_index, Metrics, METRIC_NAMES};

/// What `tune` minimises, per run; the score of a candidate on a set of
/// runs is the mean of the per-run values.
#[derive(Debug, Clone, PartialEq)]
pub enum Objective {
    /// One metric, e.g. `vel_rmse_mps`.
    Metric(String),
    /// A weighted sum Σ wᵢ·metricᵢ, e.g. `vel_rmse_mps + 0.1*pos_rmse_m`
    /// (weights > 0 and finite).
    Weighted(Vec<(f64, String)>),
    /// |metric − dof| per run, for a NEES metric and its ideal value, e.g.
    /// `|nees_vel - 2|` (consistency rather than accuracy).
    NeesDistance {
        /// The NEES metric (`nees_pos` or `nees_vel`).
        metric: String,
        /// Its ideal value (the dof; 2 for the planar NEES of SPEC §5).
        dof: f64,
    },
}

/// A text that is not an objective.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("objective `{text}`: {reason} (forms: METRIC, `W*METRIC + W*METRIC`, `|nees_pos - 2|`; metrics: {})", METRIC_NAMES.join(", "))]
pub struct ObjectiveError {
    /// The text given.
    pub text: String,
    /// What is wrong with it.
    pub reason: String,
}

fn known(name: &str, text: &str) -> Result<String, ObjectiveError> {
    if metric_index(name).is_some() {
        Ok(name.to_string())
    } else {
        Err(ObjectiveError {
            text: text.to_string(),
            reason: format!("unknown metric `{name}`"),
        })
    }
}

impl FromStr for Objective {
    type Err = ObjectiveError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let t = text.trim();
        let err = |reason: &str| ObjectiveError {
            text: text.to_string(),
            reason: reason.to_string(),
        };
        if let Some(inner) = t.strip_prefix('|').and_then(|r| r.strip_suffix('|')) {
            let (m, dof) = inner
                .split_once('-')
                .ok_or_else(|| err("expected |METRIC - DOF|"))?;
            let metric = known(m.trim(), text)?;
            if !metric.starts_with("nees_") {
                return Err(err("|… − dof| takes a NEES metric (nees_pos, nees_vel)"));
            }
            let dof: f64 = dof.trim().parse().map_err(|_| err("DOF is not a number"))?;
            if !(dof.is_finite() && dof > 0.0) {
                return Err(err("DOF must be > 0 and finite"));
            }
            return Ok(Objective::NeesDistance { metric, dof });
        }
        let terms: Vec<&str> = t.split('+').map(str::trim).collect();
        if terms.len() == 1 && !terms[0].contains('*') {
            return Ok(Objective::Metric(known(terms[0], text)?));
        }
        let mut out = Vec::with_capacity(terms.len());
        for term in terms {
            let (w, m) = match term.split_once('*') {
                Some((w, m)) => {
                    let w: f64 = w
                        .trim()
                        .parse()
                        .map_err(|_| err("a weight is not a number"))?;
                    (w, m.trim())
                }
                None => (1.0, term),
            };
            if !(w.is_finite() && w > 0.0) {
                return Err(err("weights must be > 0 and finite"));
            }
            out.push((w, known(m, text)?));
        }
        Ok(Objective::Weighted(out))
    }
}

impl fmt::Display for Objective {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Objective::Metric(m) => write!(f, "{m}"),
            Objective::Weighted(terms) => {
                let parts: Vec<String> = terms.iter().map(|(w, m)| format!("{w}*{m}")).collect();
                write!(f, "{}", parts.join(" + "))
            }
            Objective::NeesDistance { metric, dof } => write!(f, "|{metric} - {dof}|"),
        }
    }
}

impl Objective {
    /// The per-run value (NaN when a metric it needs is NaN).
    pub fn value(&self, m: &Metrics) -> f64 {
        let get = |name: &str| m.get(name).unwrap_or(f64::NAN);
        match self {
            Objective::Metric(name) => get(name),
            Objective::Weighted(terms) => terms.iter().map(|(w, n)| w * get(n)).sum(),
            Objective::NeesDistance { metric, dof } => (get(metric) - dof).abs(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn metrics() -> Metrics {
        let mut v = [f64::NAN; crate::metrics::METRIC_COUNT];
        v[metric_index("vel_rmse_mps").unwrap()] = 0.5;
        v[metric_index("pos_rmse_m").unwrap()] = 2.0;
        v[metric_index("nees_vel").unwrap()] = 7.5;
        Metrics::from_values(v)
    }

    #[test]
    fn forms_parse_and_evaluate_by_hand() {
        let m = metrics();
        let o: Objective = "vel_rmse_mps".parse().unwrap();
        assert_eq!(o.value(&m), 0.5);
        let o: Objective = "vel_rmse_mps + 0.25*pos_rmse_m".parse().unwrap();
        assert_eq!(o.value(&m), 0.5 + 0.5);
        assert_eq!(o.to_string(), "1*vel_rmse_mps + 0.25*pos_rmse_m");
        let o: Objective = "|nees_vel - 2|".parse().unwrap();
        assert_eq!(o.value(&m), 5.5);
        let o: Objective = "heading_rmse_deg".parse().unwrap();
        assert!(o.value(&m).is_nan());
    }

    #[test]
    fn bad_objectives_say_why() {
        for (text, why) in [
            ("vel_rmse", "unknown metric `vel_rmse`"),
            ("-1*vel_rmse_mps", "weights must be > 0"),
            ("x*vel_rmse_mps", "a weight is not a number"),
            ("|vel_rmse_mps - 2|", "takes a NEES metric"),
            ("|nees_vel - 0|", "DOF must be > 0"),
        ] {
            let e = text.parse::<Objective>().unwrap_err();
            assert!(e.to_string().contains(why), "{text}: {e}");
        }
    }
}
