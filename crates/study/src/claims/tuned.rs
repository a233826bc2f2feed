//! Every claim at the second process-noise choice (issue 17): the parts'
//! rules on the `cond_q_*` twin of each part's sweep — the same axes, runs
//! and seeds crossed with a `condition` axis whose `defaults` cell is the Q
//! of `examples/tune_q.rs` and whose other cell is the Q chosen by `vdbench
//! tune` with leave-one-scenario-out cross-validation.
//!
//! The verdict at the tuned Q is judged on the parts alone (no condition
//! sweep exists at the tuned Q, so there is no "holds only when …"): holds,
//! holds in part, does not hold, not resolved, or not evaluated when a
//! `cond_q_*` table does not cover a part (it is missing, has no tuned
//! cell, or lacks the file the rule reads); the reason is then written out,
//! never filled in.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use super::{Claim, Eval, SweepTables, Verdict, View, CONDITION_COLUMN, DEFAULTS_LABEL};

/// The prefix of a sweep's tuned-Q twin: `gnss_rate` → `cond_q_gnss_rate`.
pub const TUNED_Q_PREFIX: &str = "cond_q_";

/// The tuned-Q twin of sweep `sweep`.
pub fn tuned_sweep(sweep: &str) -> String {
    format!("{TUNED_Q_PREFIX}{sweep}")
}

/// What the tuned-Q evaluation found for one part.
struct PartAtTunedQ {
    sweep: String,
    label: Option<String>,
    result: Result<Eval, String>,
}

/// The non-default condition labels of a `cond_q_*` table, in table order.
fn tuned_labels(t: &SweepTables) -> Vec<String> {
    let all = View { t, fixed: &[] };
    all.values(CONDITION_COLUMN)
        .into_iter()
        .filter(|l| l != DEFAULTS_LABEL)
        .collect()
}

fn evaluate_part(
    p: &super::Part,
    cache: &BTreeMap<&str, Result<SweepTables, String>>,
) -> PartAtTunedQ {
    let sweep = tuned_sweep(p.sweep);
    let not_covered = |why: String| PartAtTunedQ {
        sweep: sweep.clone(),
        label: None,
        result: Err(why),
    };
    let t = match cache.get(sweep.as_str()) {
        None => return not_covered(format!("no table `{sweep}`")),
        Some(Err(e)) => return not_covered(format!("table `{sweep}` not available: {e}")),
        Some(Ok(t)) => t,
    };
    let labels = tuned_labels(t);
    let [label] = labels.as_slice() else {
        return not_covered(format!(
            "`{sweep}` should have one `{CONDITION_COLUMN}` cell besides `{DEFAULTS_LABEL}`, \
             it has {}",
            labels.len()
        ));
    };
    let fixed = vec![(CONDITION_COLUMN.to_string(), label.clone())];
    let result = (p.rule)(&View { t, fixed: &fixed }).map_err(|why| {
        if t.steps_paired.is_empty() && why.contains("StepsPaired") {
            format!(
                "{why}: `{sweep}` has no steps_paired.csv (its table predates the file); \
                 rerun `{}` to cover this part",
                super::command_of(&sweep)
            )
        } else {
            why
        }
    });
    PartAtTunedQ {
        sweep,
        label: Some(label.clone()),
        result,
    }
}

/// The verdict of a claim from its parts alone (no condition rescue).
fn parts_verdict(c: &Claim, parts: &[PartAtTunedQ], runs: Option<u64>) -> Verdict {
    if let Some((p, why)) = c
        .parts
        .iter()
        .zip(parts)
        .find_map(|(p, r)| r.result.as_ref().err().map(|e| (p, e)))
    {
        return Verdict::NotEvaluated(format!("part {} not covered: {why}", p.id));
    }
    let evals: Vec<&Eval> = parts
        .iter()
        .filter_map(|r| r.result.as_ref().ok())
        .collect();
    if evals.iter().all(|e| e.holds) {
        return Verdict::Holds;
    }
    let failing = || -> Vec<String> {
        c.parts
            .iter()
            .zip(&evals)
            .filter(|(_, e)| !e.holds)
            .map(|(p, _)| p.id.to_string())
            .collect()
    };
    if evals.iter().all(|e| e.holds || e.unresolved.is_some()) {
        let needed = evals
            .iter()
            .filter(|e| !e.holds)
            .map(|e| e.unresolved.flatten())
            .try_fold(0u64, |acc, n| n.map(|n| acc.max(n)));
        return Verdict::NotResolved {
            runs,
            parts: failing(),
            needed,
        };
    }
    let held: Vec<String> = c
        .parts
        .iter()
        .zip(&evals)
        .filter(|(_, e)| e.holds)
        .map(|(p, _)| p.id.to_string())
        .collect();
    if held.is_empty() {
        Verdict::DoesNotHold
    } else {
        Verdict::HoldsInPart(held)
    }
}

/// The claim's verdict at the tuned Q and its Markdown: a verdict line and
/// each part's outcome and evidence there.
pub(super) fn evaluate_tuned(
    c: &Claim,
    cache: &BTreeMap<&str, Result<SweepTables, String>>,
) -> (Verdict, String, String) {
    let parts: Vec<PartAtTunedQ> = c.parts.iter().map(|p| evaluate_part(p, cache)).collect();
    let runs = parts.iter().find_map(|r| {
        cache
            .get(r.sweep.as_str())
            .and_then(|t| t.as_ref().ok())
            .and_then(|t| t.runs)
    });
    let v = parts_verdict(c, &parts, runs);
    let label = parts.iter().find_map(|r| r.label.clone());
    let at = label.map_or_else(String::new, |l| format!(" (`{l}`)"));
    let line = format!(
        "**At the tuned Q{at}: {v}** (each part's rule on the tuned cells of its `cond_q_*` \
         sweep; no condition sweep at the tuned Q).\n\n"
    );
    let mut body = format!("At the tuned Q{at}, part by part:\n\n");
    for (p, r) in c.parts.iter().zip(&parts) {
        match &r.result {
            Ok(e) => {
                let outcome = e.outcome();
                let _ = writeln!(
                    body,
                    "* ({}) on `{}`: **{outcome}** — {}",
                    p.id,
                    r.sweep,
                    e.evidence.join("; ")
                );
            }
            Err(why) => {
                let _ = writeln!(body, "* ({}): not covered — {why}", p.id);
            }
        }
    }
    body.push('\n');
    (v, line, body)
}
