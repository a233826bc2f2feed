//! Experiment (b) of issue 10: does the filter know how wrong it is while
//! the GNSS is out? The share of its estimates inside a GNSS outage whose
//! position error lies inside its own 3σ ellipse (eᵀ P⁻¹ e ≤ 9).

use std::fmt::Write as _;
use vdbench_types::portable;
use vdbench_types::{Trace, TruthSample};

use vdbench_replay::interpolate_truth as interpolate_reference;

/// One estimator's containment over the outages.
#[derive(Debug, Clone, PartialEq)]
pub struct Containment {
    /// The estimator's output name.
    pub estimator: String,
    /// Estimates inside an outage (and the reference).
    pub n: usize,
    /// Of these, the share with eᵀ P⁻¹ e ≤ k² (k = 3).
    pub inside: f64,
    /// The largest position error inside the outages \[m\].
    pub max_error_m: f64,
}

/// The containment of every estimator of `traces` over `outages_s`
/// ([t0, t1) seconds), against `reference`; k = 3σ.
pub fn containment(
    traces: &[(String, Trace)],
    reference: &[TruthSample],
    outages_s: &[(f64, f64)],
) -> Vec<Containment> {
    traces
        .iter()
        .map(|(name, est)| {
            let (mut n, mut inside, mut max_e) = (0usize, 0usize, 0.0f64);
            for e in est {
                if !outages_s.iter().any(|&(a, b)| e.t_s >= a && e.t_s < b) {
                    continue;
                }
                let Some(t) = interpolate_reference(reference, e.t_s) else {
                    continue;
                };
                let d = [e.x_m - t.x_m, e.y_m - t.y_m];
                let [[a, b], [_, c]] = e.pos_cov;
                let det = a * c - b * b;
                n += 1;
                max_e = max_e.max(portable::hypot(d[0], d[1]));
                if det > 0.0 {
                    let q = (c * d[0] * d[0] - 2.0 * b * d[0] * d[1] + a * d[1] * d[1]) / det;
                    if q <= 9.0 {
                        inside += 1;
                    }
                }
            }
            Containment {
                estimator: name.clone(),
                n,
                inside: if n > 0 {
                    inside as f64 / n as f64
                } else {
                    f64::NAN
                },
                max_error_m: max_e,
            }
        })
        .collect()
}

/// The Markdown section of [`containment`] (first seed).
pub fn containment_markdown(rows: &[Containment], outages_s: &[(f64, f64)], seed: u64) -> String {
    let mut s = String::new();
    let spans: Vec<String> = outages_s
        .iter()
        .map(|(a, b)| format!("[{a}, {b}) s"))
        .collect();
    let _ = writeln!(
        s,
        "\n## GNSS outage: error inside the filter's own 3σ\n\nSeed {seed}, every estimate inside the outage {}: the share whose position error e satisfies eᵀP⁻¹e ≤ 9 (its 3σ ellipse; target ≥ 95 %), and the largest error.\n\n| estimator | estimates | inside 3σ | max error m |\n|---|---|---|---|",
        spans.join(", ")
    );
    for r in rows {
        let _ = writeln!(
            s,
            "| `{}` | {} | {:.1} % | {:.2} |",
            r.estimator,
            r.n,
            100.0 * r.inside,
            r.max_error_m
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use vdbench_types::Estimate;

    #[test]
    fn counts_only_outage_estimates_against_their_own_ellipse() {
        let mut e = Estimate::nan(0.0);
        e.pos_cov = [[1.0, 0.0], [0.0, 4.0]];
        let truth: Vec<TruthSample> = (0..=10)
            .map(|k| TruthSample {
                t_s: k as f64,
                ..TruthSample::default()
            })
            .collect();
        // x error 2 (q = 4, inside), y error 7 (q = 49/4 > 9, outside), and
        // one estimate outside the outage that would fail.
        let mk = |t: f64, x: f64, y: f64| Estimate {
            t_s: t,
            x_m: x,
            y_m: y,
            ..e
        };
        let est = vec![mk(1.0, 2.0, 0.0), mk(2.0, 0.0, 7.0), mk(8.0, 100.0, 0.0)];
        let r = containment(&[("f".into(), est.into())], &truth, &[(0.5, 5.0)]);
        assert_eq!(r[0].n, 2);
        assert_eq!(r[0].inside, 0.5);
        assert_eq!(r[0].max_error_m, 7.0);
    }
}
