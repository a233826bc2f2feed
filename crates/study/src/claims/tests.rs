//! Tests of the claims tables reader and rules, on hand-written tables.

use super::rules::*;
use super::*;

fn write(dir: &Path, name: &str, text: &str) {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join(name), text).unwrap();
}

const HEAD: &str = "estimator,metric,mean,std,median,ci_low,ci_high,n,n_nan\n";

/// steps_paired rows at 2, 4, 8 Hz: per-seed ratio steps and pseudo-noise
/// steps, each with sd 0.01 over 200 runs (so ±0.01 steps are decided).
fn step_rows(prefix: &str, ratio: [f64; 3], pseudo: [f64; 3]) -> String {
    let mut s = String::new();
    for (i, r) in ["2", "4", "8"].iter().enumerate() {
        for (m, x) in [
            ("vel_ss_ratio", ratio[i]),
            ("pseudo_vel_rmse_mps", pseudo[i]),
        ] {
            s.push_str(&format!(
                "{prefix}{r},cascade,{m},{x},0.01,{x},{},{},200,0\n",
                x - 0.0014,
                x + 0.0014
            ));
        }
    }
    s
}

fn stat(mean: f64, sd: f64, n: usize) -> Stat {
    let half = 1.96 * sd / (n as f64).sqrt();
    Stat {
        mean,
        ci_low: mean - half,
        ci_high: mean + half,
        n,
        sd,
        n_nan: 0,
    }
}

#[test]
fn holm_p_values_and_runs_needed_by_hand() {
    // Sorted 0.01, 0.03, 0.04 → 3·0.01, max(0.03, 2·0.03), max(0.06, 0.04).
    let adj = holm(&[0.01, 0.04, 0.03]);
    assert_eq!(adj, vec![0.03, 0.06, 0.06]);
    // t = 1/(1/√4) = 2 with 3 dof: P(T > 2) = 0.069663.
    let p = p_one_sided(&stat(1.0, 1.0, 4), 1.0);
    assert!((p - 0.069663).abs() < 1e-5, "{p}");
    assert!((p_one_sided(&stat(1.0, 1.0, 4), -1.0) - (1.0 - 0.069663)).abs() < 1e-5);
    // ((z_0.95 + z_0.8) · 1 / 0.1)² = (1.64485 + 0.84162)² · 100 = 618.3 → 619.
    assert_eq!(runs_needed(&stat(0.1, 1.0, 50), 1.0, 0.05), Some(619));
    assert_eq!(runs_needed(&stat(-0.1, 1.0, 50), 1.0, 0.05), None);
}

#[test]
fn all_hold_confirms_refutes_or_leaves_unresolved() {
    let t = |mean: f64| Test {
        label: format!("step {mean}"),
        d: stat(mean, 1.0, 100),
        want: 1.0,
    };
    // t = 10 each: every step significant after Holm.
    let e = all_hold(&[t(1.0), t(1.0), t(1.0)]);
    assert!(e.holds && e.unresolved.is_none());
    // One step at t = −10: refuted.
    let e = all_hold(&[t(1.0), t(-1.0)]);
    assert!(!e.holds && e.unresolved.is_none());
    assert!(
        e.evidence.iter().any(|l| l.starts_with("refuted: step -1")),
        "{:?}",
        e.evidence
    );
    // One step at t = 1 (p ≈ 0.16): not resolved; runs at α/2 = 0.025:
    // ((1.95996 + 0.84162) · 1 / 0.1)² = 784.9 → 785.
    let e = all_hold(&[t(1.0), t(0.1)]);
    assert_eq!(e.unresolved, Some(Some(785)));
    // A step that goes the wrong way but not significantly: no run count helps.
    let e = all_hold(&[t(1.0), t(-0.1)]);
    assert_eq!(e.unresolved, Some(None));
}

#[test]
fn within_by_hand() {
    let ev = Vec::new;
    // CI [−0.0196, 0.0196] inside ±0.05: holds.
    assert!(within(stat(0.0, 0.1, 100), -0.05, 0.05, ev()).holds);
    // CI [0.0804, 0.1196] wholly above 0.05: refuted.
    let e = within(stat(0.1, 0.1, 100), -0.05, 0.05, ev());
    assert!(!e.holds && e.unresolved.is_none());
    // Mean 0.03, half-width 0.0392, room 0.02: (0.0392/0.02)² · 100 = 384.2 → 385.
    let e = within(stat(0.03, 0.2, 100), -0.05, 0.05, ev());
    assert_eq!(e.unresolved, Some(Some(385)));
}

#[test]
fn rows_with_nan_runs_short_counts_or_bad_counts_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let row = |n: &str, n_nan: &str| {
        format!("gnss.rate_hz,{HEAD}1,cascade,vel_ss_ratio,0.9,0.1,0.9,0.88,0.92,{n},{n_nan}\n")
    };
    write(d.path(), "meta.json", "{\"runs\": 200}");
    write(d.path(), "table.csv", &row("198", "2"));
    let t = load_sweep_tables(d.path()).unwrap();
    let v = View { t: &t, fixed: &[] };
    let e = v
        .stat("gnss.rate_hz", "1", "cascade", "vel_ss_ratio")
        .unwrap_err();
    assert!(e.contains("NaN in 2 of 200 runs"), "{e}");
    write(d.path(), "table.csv", &row("150", "0"));
    let t = load_sweep_tables(d.path()).unwrap();
    let v = View { t: &t, fixed: &[] };
    let e = v
        .stat("gnss.rate_hz", "1", "cascade", "vel_ss_ratio")
        .unwrap_err();
    assert!(e.contains("n = 150 but the sweep has 200 runs"), "{e}");
    write(d.path(), "table.csv", &row("2x0", "0"));
    let e = format!("{:#}", load_sweep_tables(d.path()).unwrap_err());
    assert!(e.contains("n = \"2x0\" is not a run count"), "{e}");
    write(d.path(), "table.csv", &row("200", "0"));
    write(d.path(), "meta.json", "{\"runs\": \"many\"}");
    let e = format!("{:#}", load_sweep_tables(d.path()).unwrap_err());
    assert!(e.contains("is not a run count"), "{e}");
}

#[test]
fn profile_cells_are_found_by_name() {
    let d = tempfile::tempdir().unwrap();
    let body = |first: &str, second: &str| {
        format!(
            "profile,{HEAD}{first},cascade,pos_rmse_m,3,0.1,3,2.9,3.1,200,0\n\
             {second},cascade,pos_rmse_m,3,0.1,3,2.9,3.1,200,0\n"
        )
    };
    write(d.path(), "table.csv", &body("sliding 10", "binary 10"));
    write(
        d.path(),
        "axis_paired.csv",
        &format!("profile,{HEAD}binary 10,cascade,pos_rmse_m,0.01,0.1,0.01,-0.004,0.024,200,0\n"),
    );
    let t = load_sweep_tables(d.path()).unwrap();
    let v = View { t: &t, fixed: &[] };
    assert_eq!(v.value_named("profile", "binary 10").unwrap(), "binary 10");
    assert!(v
        .value_named("profile", "binary 1")
        .unwrap_err()
        .contains("there are: sliding 10, binary 10"));
    let c = &claims()[3];
    // Part (b): CI [−0.004, 0.024] above −5 % of 3 = −0.15: holds.
    let e = (c.parts[1].rule)(&v).unwrap();
    assert!(e.holds, "{:?}", e.evidence);
    // Reordered so that the baseline is the binary cell: refused, not misread.
    write(d.path(), "table.csv", &body("binary 10", "sliding 10"));
    let t = load_sweep_tables(d.path()).unwrap();
    let v = View { t: &t, fixed: &[] };
    let e = (c.parts[1].rule)(&v).unwrap_err();
    assert!(e.contains("is not the sliding cell"), "{e}");
    // A condition sweep names its cells by profile alone (its conditions
    // change G_max): found under those names; a wrong name lists the first.
    write(d.path(), "table.csv", &body("sliding", "binary"));
    write(
        d.path(),
        "axis_paired.csv",
        &format!("profile,{HEAD}binary,cascade,pos_rmse_m,0.01,0.1,0.01,-0.004,0.024,200,0\n"),
    );
    let t = load_sweep_tables(d.path()).unwrap();
    let v = View { t: &t, fixed: &[] };
    let e = (c.parts[1].rule)(&v).unwrap();
    assert!(e.holds, "{:?}", e.evidence);
    write(d.path(), "table.csv", &body("sliding 100", "binary 100"));
    let t = load_sweep_tables(d.path()).unwrap();
    let v = View { t: &t, fixed: &[] };
    let e = (c.parts[1].rule)(&v).unwrap_err();
    assert!(e.contains("no `profile` value `sliding 10`"), "{e}");
}

#[test]
fn tables_are_read_with_their_parameter_columns() {
    let d = tempfile::tempdir().unwrap();
    write(
        d.path(),
        "table.csv",
        &format!("gnss.rate_hz,{HEAD}1,cascade,vel_ss_ratio,0.9,0.1,0.9,0.88,0.92,200,0\n2,cascade,vel_ss_ratio,NaN,NaN,NaN,NaN,NaN,0,200\n"),
    );
    let t = load_sweep_tables(d.path()).unwrap();
    assert_eq!(t.params, ["gnss.rate_hz"]);
    let v = View { t: &t, fixed: &[] };
    let s = v
        .stat("gnss.rate_hz", "1", "cascade", "vel_ss_ratio")
        .unwrap();
    assert_eq!((s.mean, s.ci_low, s.ci_high, s.n), (0.9, 0.88, 0.92, 200));
    // A row whose runs are all NaN is not data: refused with the count.
    let e = v
        .stat("gnss.rate_hz", "2", "cascade", "vel_ss_ratio")
        .unwrap_err();
    assert!(e.contains("NaN in 200 of 200 runs"), "{e}");
    assert!(v
        .stat("gnss.rate_hz", "4", "cascade", "vel_ss_ratio")
        .is_err());
    assert_eq!(v.values("gnss.rate_hz"), ["1", "2"]);
}

/// Claim 1 on hand-made tables: the rule's three parts, then a
/// condition that rescues the failing one.
#[test]
fn claim_one_verdicts_follow_the_rules() {
    let d = tempfile::tempdir().unwrap();
    let rows = |prefix: &str, ratios: [f64; 4], pseudo: [f64; 4]| -> String {
        let mut s = String::new();
        for (i, r) in ["1", "2", "4", "8"].iter().enumerate() {
            s.push_str(&format!(
                "{prefix}{r},cascade,vel_ss_ratio,{},0,0,{},{},200,0\n",
                ratios[i],
                ratios[i] - 0.01,
                ratios[i] + 0.01
            ));
            s.push_str(&format!(
                "{prefix}{r},cascade,pseudo_vel_rmse_mps,{},0,0,{},{},200,0\n",
                pseudo[i],
                pseudo[i] - 0.01,
                pseudo[i] + 0.01
            ));
        }
        s
    };
    // (a) and (b) hold, (c) fails: noise falls at 8 Hz.
    write(
        &d.path().join("gnss_rate"),
        "table.csv",
        &format!(
            "gnss.rate_hz,{HEAD}{}",
            rows("", [0.8, 0.9, 0.95, 0.97], [1.0, 2.0, 3.0, 2.5])
        ),
    );
    write(
        &d.path().join("gnss_rate"),
        "steps_paired.csv",
        &format!(
            "gnss.rate_hz,{HEAD}{}",
            step_rows("", [0.1, 0.05, 0.02], [1.0, 1.0, -0.5])
        ),
    );
    let tables = d.path();
    let c = &claims()[0];
    let mut cache = BTreeMap::new();
    cache.insert(
        "gnss_rate",
        load_sweep_tables(&tables.join("gnss_rate")).map_err(|e| e.to_string()),
    );
    cache.insert("cond_gnss_rate", Err("missing".to_string()));
    let (v, text) = evaluate(c, &cache, tables);
    assert_eq!(v, Verdict::HoldsInPart(vec!["a".into(), "b".into()]));
    assert!(
        text.contains("1 Hz: vel_ss_ratio 0.8000 [0.7900, 0.8100]"),
        "{text}"
    );
    // A condition under which every part holds.
    write(
        &d.path().join("cond_gnss_rate"),
        "table.csv",
        &format!(
            "condition,gnss.rate_hz,{HEAD}{}{}",
            rows("defaults,", [0.8, 0.9, 0.95, 0.97], [1.0, 2.0, 3.0, 2.5]),
            rows("τ = 1 s,", [0.8, 0.9, 0.95, 0.97], [1.0, 2.0, 3.0, 4.0])
        ),
    );
    write(
        &d.path().join("cond_gnss_rate"),
        "steps_paired.csv",
        &format!(
            "condition,gnss.rate_hz,{HEAD}{}{}",
            step_rows("defaults,", [0.1, 0.05, 0.02], [1.0, 1.0, -0.5]),
            step_rows("τ = 1 s,", [0.1, 0.05, 0.02], [1.0, 1.0, 1.0])
        ),
    );
    cache.insert(
        "cond_gnss_rate",
        load_sweep_tables(&tables.join("cond_gnss_rate")).map_err(|e| e.to_string()),
    );
    let (v, text) = evaluate(c, &cache, tables);
    assert_eq!(v, Verdict::HoldsOnlyWhen(vec!["τ = 1 s".into()]));
    assert!(text.contains("| τ = 1 s | ✓ | ✓ | ✓ |"), "{text}");
    assert!(text.contains("| defaults | ✓ | ✓ | ✗ |"), "{text}");
    // (a) fails everywhere → no rescue; (b), (c) hold → in part.
    write(
        &d.path().join("gnss_rate"),
        "table.csv",
        &format!(
            "gnss.rate_hz,{HEAD}{}",
            rows("", [1.1, 1.05, 1.02, 1.01], [1.0, 2.0, 3.0, 4.0])
        ),
    );
    write(
        &d.path().join("gnss_rate"),
        "steps_paired.csv",
        &format!(
            "gnss.rate_hz,{HEAD}{}",
            step_rows("", [-0.05, -0.03, -0.01], [1.0, 1.0, 1.0])
        ),
    );
    cache.insert(
        "gnss_rate",
        load_sweep_tables(&tables.join("gnss_rate")).map_err(|e| e.to_string()),
    );
    cache.insert("cond_gnss_rate", Err("missing".to_string()));
    let (v, _) = evaluate(c, &cache, tables);
    assert_eq!(v, Verdict::HoldsInPart(vec!["b".into(), "c".into()]));
}

#[test]
fn a_missing_table_is_not_evaluated() {
    let d = tempfile::tempdir().unwrap();
    let md = claims_markdown(d.path()).unwrap();
    assert!(md.contains("| 1 | not evaluated ("), "{md}");
    assert!(
        md.contains("| not evaluated (part a not covered: table `cond_q_gnss_rate` not available"),
        "{md}"
    );
    assert!(md.contains("| 6 | not evaluated ("), "{md}");
}

#[test]
fn significant_digits() {
    assert_eq!(sig(0.95912), "0.9591");
    assert_eq!(sig(12.3456), "12.35");
    assert_eq!(sig(-0.0012341), "-0.001234");
    assert_eq!(
        fs(&Stat {
            mean: 1.0,
            ci_low: 0.5,
            ci_high: 1.5,
            n: 2,
            sd: 0.1,
            n_nan: 0,
        }),
        "1.000 [0.5000, 1.500]"
    );
}

/// Issue 17: claim 1 at the tuned Q, judged on the tuned cells of
/// `cond_q_gnss_rate` (hand-made), next to its verdict at the default Q;
/// a `cond_q_*` table that cannot cover a part is named, not filled in.
#[test]
fn claim_one_at_the_tuned_q_is_judged_on_the_cond_q_tables() {
    let d = tempfile::tempdir().unwrap();
    let rows = |prefix: &str, ratios: [f64; 4], pseudo: [f64; 4]| -> String {
        let mut s = String::new();
        for (i, r) in ["1", "2", "4", "8"].iter().enumerate() {
            for (m, x) in [
                ("vel_ss_ratio", ratios[i]),
                ("pseudo_vel_rmse_mps", pseudo[i]),
            ] {
                s.push_str(&format!(
                    "{prefix}{r},cascade,{m},{x},0,0,{},{},200,0,0\n",
                    x - 0.01,
                    x + 0.01
                ));
            }
        }
        s
    };
    let head = "estimator,metric,mean,std,median,ci_low,ci_high,n,n_nan,n_failed\n";
    const TUNED: &str = "Q tuned (vdbench tune, issue 17)";
    // Default Q: (c) fails (noise falls at 8 Hz); tuned Q: every part holds.
    let default_rows = rows("defaults,", [0.8, 0.9, 0.95, 0.97], [1.0, 2.0, 3.0, 2.5]);
    let tuned_rows = rows(
        &format!("\"{TUNED}\","),
        [0.8, 0.9, 0.95, 0.97],
        [1.0, 2.0, 3.0, 4.0],
    );
    let cq = d.path().join("cond_q_gnss_rate");
    write(
        &cq,
        "table.csv",
        &format!("condition,gnss.rate_hz,{head}{default_rows}{tuned_rows}"),
    );
    write(
        &cq,
        "steps_paired.csv",
        &format!(
            "condition,gnss.rate_hz,{HEAD}{}{}",
            step_rows("defaults,", [0.1, 0.05, 0.02], [1.0, 1.0, -0.5]),
            step_rows(&format!("\"{TUNED}\","), [0.1, 0.05, 0.02], [1.0, 1.0, 1.0])
        ),
    );
    let c = &claims()[0];
    let mut cache = BTreeMap::new();
    cache.insert(
        "cond_q_gnss_rate",
        load_sweep_tables(&cq).map_err(|e| e.to_string()),
    );
    let (v, line, body) = tuned::evaluate_tuned(c, &cache);
    assert_eq!(v, Verdict::Holds);
    assert!(
        line.starts_with(&format!("**At the tuned Q (`{TUNED}`): holds**")),
        "{line}"
    );
    assert!(
        body.contains("* (c) on `cond_q_gnss_rate`: **holds** — "),
        "{body}"
    );
    // The tuned cells decide: with (c) failing there too, in part.
    write(
        &cq,
        "steps_paired.csv",
        &format!(
            "condition,gnss.rate_hz,{HEAD}{}",
            step_rows(
                &format!("\"{TUNED}\","),
                [0.1, 0.05, 0.02],
                [1.0, 1.0, -0.5]
            )
        ),
    );
    cache.insert(
        "cond_q_gnss_rate",
        load_sweep_tables(&cq).map_err(|e| e.to_string()),
    );
    let (v, _, _) = tuned::evaluate_tuned(c, &cache);
    assert_eq!(v, Verdict::HoldsInPart(vec!["a".into(), "b".into()]));
    // No steps_paired.csv: the trend parts are not covered, and say why.
    std::fs::remove_file(cq.join("steps_paired.csv")).unwrap();
    cache.insert(
        "cond_q_gnss_rate",
        load_sweep_tables(&cq).map_err(|e| e.to_string()),
    );
    let (v, _, body) = tuned::evaluate_tuned(c, &cache);
    let Verdict::NotEvaluated(why) = &v else {
        panic!("{v:?}")
    };
    assert!(
        why.starts_with("part b not covered: no StepsPaired row"),
        "{why}"
    );
    assert!(
        why.contains("`cond_q_gnss_rate` has no steps_paired.csv"),
        "{why}"
    );
    assert!(
        body.contains("* (a) on `cond_q_gnss_rate`: **holds**"),
        "{body}"
    );
    // No tuned cell, or no table at all: not covered.
    write(
        &cq,
        "table.csv",
        &format!("condition,gnss.rate_hz,{head}{default_rows}"),
    );
    cache.insert(
        "cond_q_gnss_rate",
        load_sweep_tables(&cq).map_err(|e| e.to_string()),
    );
    let (v, _, _) = tuned::evaluate_tuned(c, &cache);
    assert!(
        v.to_string().contains("besides `defaults`, it has 0"),
        "{v}"
    );
    cache.clear();
    let (v, _, _) = tuned::evaluate_tuned(c, &cache);
    assert!(v.to_string().contains("no table `cond_q_gnss_rate`"), "{v}");
}
