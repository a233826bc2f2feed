//! Tests of the claims tables reader and rules, on hand-written tables.

use super::rules::*;
use super::*;

fn write(dir: &Path, name: &str, text: &str) {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join(name), text).unwrap();
}

const HEAD: &str = "estimator,metric,mean,std,median,ci_low,ci_high,n,n_nan\n";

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
    assert!(v
        .stat("gnss.rate_hz", "2", "cascade", "vel_ss_ratio")
        .unwrap()
        .mean
        .is_nan());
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
            n: 2
        }),
        "1.000 [0.5000, 1.500]"
    );
}
