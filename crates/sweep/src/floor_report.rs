//! The true floor (causal CRB, [`crate::floor`]) in `run` output:
//! the floor row and each estimator's efficiency floor² / MSE under the
//! metrics table, and the `crb` block of metrics.json.

use crate::floor::{efficiencies, is_smoother, Floor, BELOW_FLOOR_NOTE, FLOOR_METRICS};
use crate::Metrics;
use serde_json::{json, Value};
use std::io::Write;

/// Column titles of [`FLOOR_METRICS`] (those of the `run` metrics table).
const TITLES: [&str; 5] = ["pos m", "DR m", "vel m/s", "ψ °", "r °/s"];

fn num(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

fn fmt(v: f64, decimals: usize) -> String {
    if v.is_finite() {
        format!("{v:.decimals$}")
    } else {
        "-".to_string()
    }
}

/// The `crb` block of metrics.json: the floor per metric, the samples it
/// averages, what it leaves out, and each estimator's efficiency with the
/// metrics below the floor.
pub fn crb_json(floor: &Floor, per_estimator: &[(String, Metrics)]) -> Value {
    let mut est = serde_json::Map::new();
    for (name, m) in per_estimator {
        let e = efficiencies(floor, name, [m]);
        est.insert(
            name.clone(),
            json!({
                "efficiency": e.values.iter().map(|(k, v)| ((*k).to_string(), num(*v)))
                    .collect::<serde_json::Map<_, _>>(),
                "below_floor": e.below_floor,
            }),
        );
    }
    let s = &floor.summary;
    json!({
        "what": "causal Cramér–Rao bound of the run's deterministic unknowns (initial pose and \
                 twist, each forcing piece's Fx, Fy, Mz) from the data up to each time, with the \
                 known vehicle model, switch times and white sensor noise; RMS over the scored \
                 samples where identifiable",
        "floor": FLOOR_METRICS.iter().map(|&k| (k.to_string(), num(floor.get(k).unwrap_or(f64::NAN))))
            .collect::<serde_json::Map<_, _>>(),
        "floor_smoothed": FLOOR_METRICS.iter()
            .map(|&k| (k.to_string(), num(Floor::value(&floor.smoothed, k).unwrap_or(f64::NAN))))
            .collect::<serde_json::Map<_, _>>(),
        "smoothers": "ins-rts looks ahead, so its efficiency is against floor_smoothed (all the run's data)",
        "n_samples": s.n_samples,
        "n_unidentified": s.n_unidentified,
        "ignored_error_processes": floor.ignored,
        "estimators": est,
    })
}

/// Adds `key: value` as the last member of the JSON object `text` (as the
/// output module writes it), keeping the other members' order.
pub fn with_block(text: &str, key: &str, value: &Value) -> String {
    let Ok(Value::Object(_)) = serde_json::from_str::<Value>(text) else {
        return text.to_string();
    };
    let body = text.trim_end();
    let Some(head) = body.strip_suffix('}') else {
        return text.to_string();
    };
    let block = serde_json::to_string_pretty(value)
        .unwrap_or_default()
        .replace('\n', "\n  ");
    let head = head.trim_end();
    let sep = if head.ends_with('{') { "" } else { "," };
    format!("{head}{sep}\n  {key:?}: {block}\n}}\n")
}

/// The floor row (aligned with the metrics table's first five columns) and
/// the efficiency table, with a note when a row is below the floor.
pub fn write_floor_rows(
    out: &mut impl Write,
    floor: &Floor,
    per_estimator: &[(String, Metrics)],
) -> std::io::Result<()> {
    write!(out, "{:<10}", "floor CRB")?;
    for k in FLOOR_METRICS {
        write!(out, " {:>9}", fmt(floor.get(k).unwrap_or(f64::NAN), 3))?;
    }
    let s = &floor.summary;
    writeln!(
        out,
        "   (causal Cramér–Rao bound of the run's unknowns; {} samples, {} not yet identifiable)",
        s.n_samples, s.n_unidentified
    )?;
    if per_estimator.iter().any(|(n, _)| is_smoother(n)) {
        write!(out, "{:<10}", "floor all")?;
        for k in FLOOR_METRICS {
            write!(
                out,
                " {:>9}",
                fmt(Floor::value(&floor.smoothed, k).unwrap_or(f64::NAN), 3)
            )?;
        }
        writeln!(
            out,
            "   (the same from all the run's data: binds the smoother ins-rts)"
        )?;
    }
    if !floor.ignored.is_empty() {
        writeln!(
            out,
            "          the floor models white sensor noise only; it leaves out {} (optimistic)",
            floor.ignored.join(", ")
        )?;
    }
    write!(out, "{:<10}", "efficiency")?;
    for t in TITLES {
        write!(out, " {t:>9}")?;
    }
    writeln!(out, "   (floor² / MSE; 1 = efficient, * = below the floor)")?;
    let mut any_below = false;
    for (name, m) in per_estimator {
        let e = efficiencies(floor, name, [m]);
        write!(out, "{name:<10}")?;
        for (k, v) in &e.values {
            let star = if e.below_floor.contains(k) { "*" } else { "" };
            write!(out, " {:>9}", format!("{}{star}", fmt(*v, 3)))?;
        }
        writeln!(out)?;
        any_below |= !e.below_floor.is_empty();
    }
    if any_below {
        writeln!(out, "* {BELOW_FLOOR_NOTE}")?;
    }
    Ok(())
}

/// One sweep cell for [`sweep_tables`]: its `(axis, value)` pairs, the
/// simulated scenario and the metrics warm-up (s).
pub struct FloorCell<'a> {
    /// The cell's `(axis path, value text)` pairs.
    pub params: &'a [(String, String)],
    /// What the cell simulates.
    pub scenario: &'a vdbench_sim::SimScenario,
    /// The metrics warm-up (s).
    pub warmup_s: f64,
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The sweep's `crb.csv` and its Markdown section: per cell and estimator,
/// the floor that binds it (causal; all-data for `ins-rts`) and the
/// efficiency floor² / MSE with the MSE the mean over runs of RMSE², and the
/// metrics below the floor. `cells[i]` describes `result` cell `index == i`.
pub fn sweep_tables(
    cells: &[FloorCell<'_>],
    result: &crate::GridResult,
) -> Result<(String, String), vdbench_sim::SimError> {
    let param_names: Vec<&str> = cells
        .first()
        .map(|c| c.params.iter().map(|(k, _)| k.as_str()).collect())
        .unwrap_or_default();
    let mut csv: Vec<String> = param_names.iter().map(|p| csv_field(p)).collect();
    csv.push("estimator".into());
    for k in FLOOR_METRICS {
        csv.push(format!("floor_{k}"));
        csv.push(format!("efficiency_{k}"));
    }
    csv.extend(["below_floor".to_string(), "n_runs".to_string()]);
    let mut csv = csv.join(",") + "\n";
    let mut md = String::from(
        "\n## Floor (causal Cramér–Rao bound of the cell's deterministic unknowns) and efficiency floor² / MSE\n\n\
         MSE = mean over runs of RMSE²; `ins-rts` (a smoother) is held to the all-data floor; \
         * = below the floor.\n\n",
    );
    let head: Vec<String> = param_names
        .iter()
        .map(|p| p.to_string())
        .chain(
            [
                "estimator",
                "pos floor m",
                "pos eff",
                "vel floor m/s",
                "vel eff",
                "ψ floor °",
                "ψ eff",
            ]
            .map(String::from),
        )
        .collect();
    md.push_str(&format!(
        "| {} |\n|{}\n",
        head.join(" | "),
        "---|".repeat(head.len())
    ));
    let mut any_below = false;
    for cell in &result.cells {
        let Some(c) = cells.get(cell.index) else {
            continue;
        };
        let floor = crate::floor::floor_of(c.scenario, c.warmup_s)?;
        let names: Vec<String> = cell
            .runs
            .first()
            .map(|r| r.per_estimator.iter().map(|(n, _)| n.clone()).collect())
            .unwrap_or_default();
        for (j, name) in names.iter().enumerate() {
            let runs = cell
                .runs
                .iter()
                .filter_map(|r| r.per_estimator.get(j).map(|(_, m)| m));
            let e = efficiencies(&floor, name, runs);
            let summary = floor.for_estimator(name);
            let mut row: Vec<String> = c.params.iter().map(|(_, v)| csv_field(v)).collect();
            row.push(csv_field(name));
            for (k, v) in &e.values {
                let f = Floor::value(summary, k).unwrap_or(f64::NAN);
                row.push(if f.is_finite() {
                    format!("{f}")
                } else {
                    String::new()
                });
                row.push(if v.is_finite() {
                    format!("{v}")
                } else {
                    String::new()
                });
            }
            row.push(e.below_floor.join(";"));
            row.push(cell.runs.len().to_string());
            csv.push_str(&(row.join(",") + "\n"));
            let star = |k: &str| if e.below_floor.contains(&k) { "*" } else { "" };
            let eff = |i: usize| format!("{}{}", fmt(e.values[i].1, 3), star(e.values[i].0));
            let mut md_row: Vec<String> = c.params.iter().map(|(_, v)| v.clone()).collect();
            md_row.extend([
                name.clone(),
                fmt(summary.pos_rmse_m, 3),
                eff(0),
                fmt(summary.vel_rmse_mps, 3),
                eff(2),
                fmt(summary.heading_rmse_deg, 3),
                eff(3),
            ]);
            md.push_str(&format!("| {} |\n", md_row.join(" | ")));
            any_below |= !e.below_floor.is_empty();
        }
    }
    if any_below {
        md.push_str(&format!("\n\\* {BELOW_FLOOR_NOTE}.\n"));
    }
    Ok((csv, md))
}

#[cfg(test)]
mod tests {
    use super::*;
    use vdbench_sim::floor::FloorSummary;

    fn summary() -> FloorSummary {
        FloorSummary {
            pos_rmse_m: 1.0,
            dr_rmse_m: 2.0,
            vel_rmse_mps: 0.5,
            vel_u_rmse_mps: 0.4,
            vel_v_rmse_mps: 0.3,
            heading_rmse_deg: 1.0,
            yaw_rate_rmse_dps: 1.0,
            n_samples: 3,
            n_unidentified: 1,
        }
    }

    fn floor() -> Floor {
        Floor {
            summary: summary(),
            smoothed: FloorSummary {
                pos_rmse_m: 0.1,
                ..summary()
            },
            ignored: vec!["imu.bias"],
        }
    }

    #[test]
    fn block_is_appended_keeping_the_order() {
        let text = "{\n  \"b\": 1,\n  \"a\": 2\n}\n";
        let got = with_block(text, "crb", &json!({"x": 1}));
        assert_eq!(
            got,
            "{\n  \"b\": 1,\n  \"a\": 2,\n  \"crb\": {\n    \"x\": 1\n  }\n}\n"
        );
        let v: Value = serde_json::from_str(&got).unwrap();
        assert_eq!(v["crb"]["x"], 1);
    }

    #[test]
    fn rows_flag_an_estimator_below_the_floor() {
        let mut good = Metrics::nan();
        good.pos_rmse_m = 2.0; // efficiency 1/4
        let mut lucky = Metrics::nan();
        lucky.pos_rmse_m = 0.5; // efficiency 4: below the floor
        let per = vec![("a".to_string(), good), ("b".to_string(), lucky)];
        let mut out = Vec::new();
        write_floor_rows(&mut out, &floor(), &per).unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert!(
            lines[0].starts_with("floor CRB      1.000     2.000     0.500"),
            "{text}"
        );
        assert!(lines[1].contains("leaves out imu.bias"), "{text}");
        assert!(lines[3].starts_with("a              0.250 "), "{text}");
        assert!(lines[4].starts_with("b             4.000* "), "{text}");
        assert!(lines[5].starts_with("* below the floor"), "{text}");
        let j = crb_json(&floor(), &per);
        assert_eq!(j["estimators"]["b"]["below_floor"][0], "pos_rmse_m");
        assert_eq!(j["floor"]["dr_rmse_m"], 2.0);
        assert_eq!(j["n_unidentified"], 1);
    }
}
