//! The rules of every claim (see the module docs of [`super`]): which sweep
//! tests it, the rule's text as CLAIMS.md states it, and the rule itself.
//! The thresholds were written after the first sweep tables existed and
//! revised since (`git log crates/study/src/claims/`): not pre-registered.

use std::fmt::Write as _;
use std::path::Path;
use vdbench_types::portable;

use super::{fs, sig, Claim, Eval, Part, Rule, Stat, View, ABOUT_FACTOR, SLIGHT_FRACTION};

pub(super) const CASCADE: &str = "cascade";

/// Family-wise error rate of every multi-test rule (Holm).
pub(super) const ALPHA: f64 = 0.05;
/// Power at which the runs needed to resolve a rule are estimated.
pub(super) const POWER: f64 = 0.8;

/// One one-sided test of a rule: a per-seed paired difference whose mean
/// the claim says has sign `want` (+1 or −1).
pub(super) struct Test {
    /// What is tested, for the evidence.
    pub label: String,
    /// The paired difference (mean, sd, n).
    pub d: Stat,
    /// The sign the claim predicts.
    pub want: f64,
}

/// One-sided p-value of H0 "mean·want ≤ 0" (Student t, n − 1 dof).
pub(super) fn p_one_sided(d: &Stat, want: f64) -> f64 {
    let n = d.n as f64;
    if d.n < 2 || !(d.sd.is_finite() && d.mean.is_finite()) {
        return f64::NAN;
    }
    if d.sd == 0.0 {
        return if d.mean * want > 0.0 { 0.0 } else { 1.0 };
    }
    let t = want * d.mean / (d.sd / n.sqrt());
    // NaN for n − 1 ≤ 0 degrees of freedom (portable, issue 14).
    1.0 - portable::student_t_cdf(t, n - 1.0)
}

/// Holm-adjusted p-values (same order as `p`): the step-down
/// max_{j ≤ i} min(1, (m − j + 1) p_(j)) over the sorted p.
pub(super) fn holm(p: &[f64]) -> Vec<f64> {
    let m = p.len();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
    let mut adj = vec![f64::NAN; m];
    let mut running: f64 = 0.0;
    for (rank, &i) in order.iter().enumerate() {
        let a = ((m - rank) as f64 * p[i]).min(1.0);
        running = running.max(a);
        adj[i] = running;
    }
    adj
}

/// Runs per cell for a one-sided test at level `alpha` to detect the
/// observed mean with power [`POWER`]: ((z_{1−α} + z_power) sd / |mean|)².
/// `None` when the observed mean has the wrong sign (no run count helps).
pub(super) fn runs_needed(d: &Stat, want: f64, alpha: f64) -> Option<u64> {
    if d.mean * want <= 0.0 || !d.mean.is_finite() || !d.sd.is_finite() {
        return None;
    }
    let k = portable::normal_quantile(1.0 - alpha) + portable::normal_quantile(POWER);
    Some((portable::sq(k * d.sd / d.mean.abs())).ceil() as u64)
}

/// Every test must hold (Holm over the tests at a family-wise [`ALPHA`]):
/// holds when all are significant in the claimed direction; refuted when
/// some is significant the other way; otherwise not resolved, with the runs
/// needed for the weakest test at the Bonferroni level α/m (conservative).
pub(super) fn all_hold(tests: &[Test]) -> Eval {
    let m = tests.len().max(1);
    let p_for: Vec<f64> = tests.iter().map(|t| p_one_sided(&t.d, t.want)).collect();
    let p_against: Vec<f64> = tests.iter().map(|t| p_one_sided(&t.d, -t.want)).collect();
    let (adj_for, adj_against) = (holm(&p_for), holm(&p_against));
    let mut evidence = Vec::new();
    for (i, t) in tests.iter().enumerate() {
        evidence.push(format!(
            "{}: {} (sd {}, n = {}); Holm-adjusted one-sided p = {}",
            t.label,
            fs(&t.d),
            sig(t.d.sd),
            t.d.n,
            sig(adj_for[i])
        ));
    }
    let confirmed = adj_for.iter().all(|&p| p <= ALPHA);
    let refuted = adj_against.iter().any(|&p| p <= ALPHA);
    let unresolved = if confirmed || refuted {
        None
    } else {
        let alpha_m = ALPHA / m as f64;
        Some(
            tests
                .iter()
                .zip(&adj_for)
                .filter(|(_, &p)| p.is_nan() || p > ALPHA)
                .map(|(t, _)| runs_needed(&t.d, t.want, alpha_m))
                .try_fold(0u64, |acc, n| n.map(|n| acc.max(n))),
        )
    };
    if refuted {
        for (t, p) in tests.iter().zip(&adj_against) {
            if *p <= ALPHA {
                evidence.push(format!(
                    "refuted: {} goes against the claim (Holm-adjusted p = {})",
                    t.label,
                    sig(*p)
                ));
            }
        }
    }
    Eval {
        holds: confirmed,
        evidence,
        unresolved,
    }
}

/// A trend along `values` of `col`: each consecutive step's per-seed paired
/// difference (`steps_paired.csv`) has sign `want` (+1 increasing, −1
/// decreasing), judged by [`all_hold`].
fn trend(v: &View, col: &str, values: &[&str], metric: &str, want: f64) -> Result<Eval, String> {
    let mut tests = Vec::new();
    for w in values.windows(2) {
        let d = v.step(col, w[1], CASCADE, metric)?;
        tests.push(Test {
            label: format!("{metric}({col} = {}) − {metric}({col} = {})", w[1], w[0]),
            d,
            want,
        });
    }
    let mut e = all_hold(&tests);
    for val in values {
        let s = v.stat(col, val, CASCADE, metric)?;
        e.evidence
            .push(format!("{col} = {val}: {metric} {}", fs(&s)));
    }
    Ok(e)
}

/// |1 − vel_ss_ratio| decreasing along `values`: per step, the per-seed
/// ratio difference must point toward 1 from the earlier level's mean (for
/// means below 1 the ratio must rise). Judged by [`all_hold`].
fn ss_error_trend(v: &View, col: &str, values: &[&str]) -> Result<Eval, String> {
    let mut tests = Vec::new();
    for w in values.windows(2) {
        let before = v.stat(col, w[0], CASCADE, "vel_ss_ratio")?;
        let d = v.step(col, w[1], CASCADE, "vel_ss_ratio")?;
        tests.push(Test {
            label: format!(
                "vel_ss_ratio({col} = {}) − vel_ss_ratio({col} = {})",
                w[1], w[0]
            ),
            d,
            want: if before.mean < 1.0 { 1.0 } else { -1.0 },
        });
    }
    let mut e = all_hold(&tests);
    for val in values {
        let (_, text) = ss_error(v, col, val)?;
        e.evidence.push(format!("{col} = {val}: {text}"));
    }
    Ok(e)
}

const RATE: &str = "gnss.rate_hz";
const RATES: [&str; 4] = ["1", "2", "4", "8"];
const N: &str = "estimators.cascade.n";
const NS: [&str; 4] = ["2", "4", "8", "16"];
const BETA: &str = vdbench_estimator::registry::CASCADE_BETA_KEY;
const WARMUP: &str = "metrics.warmup_s";
const PROFILE: &str = "profile";
/// The cells claims 4–6 compare, by name: G_max = 10, the thesis value.
const SLIDING: &str = "sliding 10";
const BINARY: &str = "binary 10";
/// Their names on `cond_gain_profile_circle`, whose conditions include
/// G_max itself, so its cells are named by the profile alone (G_max = 10
/// unless the condition changes it).
const SLIDING_ANY_G_MAX: &str = "sliding";
const BINARY_ANY_G_MAX: &str = "binary";

/// Every claim of SPEC §8, in order.
pub(super) fn claims() -> Vec<Claim> {
    vec![
        claim_1(),
        claim_2(),
        claim_3(),
        claim_4(),
        claim_5(),
        claim_6(),
    ]
}

/// The cascade's steady-state error |1 − mean vel_ss_ratio| at one axis value.
fn ss_error(v: &View, col: &str, val: &str) -> Result<(f64, String), String> {
    let s = v.stat(col, val, CASCADE, "vel_ss_ratio")?;
    Ok((
        (1.0 - s.mean).abs(),
        format!(
            "vel_ss_ratio {} (|1 − mean| = {})",
            fs(&s),
            sig((1.0 - s.mean).abs())
        ),
    ))
}

/// Claim 3: the β grid around 1.35.
fn beta_rule() -> Rule {
    Box::new(|v: &View| {
        let s = v.stat(BETA, "1.35", CASCADE, "vel_ss_ratio")?;
        let s1 = v.stat(BETA, "1", CASCADE, "vel_ss_ratio")?;
        let betas = v.values(BETA);
        let mut containing = Vec::new();
        let mut best_rmse: Option<(String, f64)> = None;
        let mut prev: Option<(f64, f64)> = None;
        let mut crossing = None;
        for b in &betas {
            let r = v.stat(BETA, b, CASCADE, "vel_ss_ratio")?;
            let e = v.stat(BETA, b, CASCADE, "vel_rmse_mps")?;
            if r.ci_contains(1.0) {
                containing.push(b.clone());
            }
            if best_rmse.as_ref().is_none_or(|(_, m)| e.mean < *m) {
                best_rmse = Some((b.clone(), e.mean));
            }
            let x: f64 = b.parse().unwrap_or(f64::NAN);
            if let Some((px, py)) = prev {
                if crossing.is_none() && (py - 1.0) * (r.mean - 1.0) <= 0.0 && py != r.mean {
                    crossing = Some(px + (x - px) * (1.0 - py) / (r.mean - py));
                }
            }
            prev = Some((x, r.mean));
        }
        let mut ev = vec![
            format!("β = 1: vel_ss_ratio {}", fs(&s1)),
            format!("β = 1.35: vel_ss_ratio {}", fs(&s)),
            match crossing {
                Some(c) => {
                    format!("mean vel_ss_ratio crosses 1 at β ≈ {c:.3} (linear interpolation)")
                }
                None => "mean vel_ss_ratio does not cross 1 on the grid".into(),
            },
            format!(
                "β whose ratio CI contains 1: {}",
                if containing.is_empty() {
                    "none".to_string()
                } else {
                    containing.join(", ")
                }
            ),
        ];
        if let Some((b, m)) = best_rmse {
            ev.push(format!("lowest mean vel_rmse_mps at β = {b} ({})", sig(m)));
        }
        Ok(Eval {
            unresolved: None,
            holds: s.ci_contains(1.0),
            evidence: ev,
        })
    })
}

/// Claim 5 at one default cell of a sweep.
fn accuracy_rule(col: &'static str, val: fn(&View) -> String) -> Rule {
    Box::new(move |v: &View| {
        let val = val(v);
        let dr = v.stat(col, &val, CASCADE, "dr_rmse_m")?;
        let vel = v.stat(col, &val, CASCADE, "vel_rmse_mps")?;
        let gnss = v.stat(col, &val, CASCADE, "gnss_rmse_m")?;
        let holds = dr.ci_high <= ABOUT_FACTOR && vel.ci_high <= ABOUT_FACTOR;
        Ok(Eval {
            unresolved: None,
            holds,
            evidence: vec![
                format!("dr_rmse_m {} (raw GNSS {})", fs(&dr), fs(&gnss)),
                format!("vel_rmse_mps {}", fs(&vel)),
                format!(
                    "relative reading: DR error − raw GNSS error = {} m",
                    sig(dr.mean - gnss.mean)
                ),
            ],
        })
    })
}

/// Claim 6 at one default cell of a sweep.
fn beats_rule(col: &'static str, val: fn(&View) -> String) -> Rule {
    Box::new(move |v: &View| {
        let val = val(v);
        let mut holds = true;
        let mut ev = Vec::new();
        for m in ["pos_rmse_m", "vel_rmse_mps"] {
            let d = v.versus(col, &val, CASCADE, "naive-ca", m)?;
            holds &= d.ci_high < 0.0;
            ev.push(format!("{m}: cascade − naive-ca = {}", fs(&d)));
        }
        for m in ["pos_rmse_m", "vel_rmse_mps"] {
            if let Ok(d) = v.versus(col, &val, CASCADE, "ins-ekf", m) {
                ev.push(format!(
                    "(not in the verdict) {m}: cascade − ins-ekf = {}",
                    fs(&d)
                ));
            }
        }
        Ok(Eval {
            unresolved: None,
            holds,
            evidence: ev,
        })
    })
}

fn one(_: &View) -> String {
    "1".into()
}

/// The cell called `name` or, where the sweep names its cells by profile
/// alone (a condition sweep), `fallback`; the error names what there is.
fn profile_cell(v: &View, name: &str, fallback: &str) -> Result<String, String> {
    v.value_named(PROFILE, name)
        .or_else(|e| v.value_named(PROFILE, fallback).map_err(|_| e))
}

/// The sliding-profile cell at G_max = 10, found by name.
fn sliding_profile(v: &View) -> String {
    profile_cell(v, SLIDING, SLIDING_ANY_G_MAX).unwrap_or_else(|e| e)
}

/// (sliding value, binary value, per-seed binary − sliding) of `metric`,
/// with both cells found by name. `along` is cell − the first value of the
/// axis, so the first value must be the sliding one.
fn binary_minus_sliding(v: &View, metric: &str) -> Result<(String, String, Stat), String> {
    let sliding = profile_cell(v, SLIDING, SLIDING_ANY_G_MAX)?;
    let binary = profile_cell(v, BINARY, BINARY_ANY_G_MAX)?;
    if v.values(PROFILE).first() != Some(&sliding) {
        return Err(format!(
            "the paired baseline of `{PROFILE}` is not the sliding cell `{sliding}`"
        ));
    }
    let d = v.along(PROFILE, &binary, CASCADE, metric)?;
    Ok((sliding, binary, d))
}

/// A CI rule on an interval: holds when the 95 % CI lies inside (lo, hi),
/// refuted when it lies wholly outside, else not resolved, with the runs
/// needed to shrink the half-width below the mean's distance to the nearer
/// bound (the half-width scales as 1/√n) when the mean is inside.
pub(super) fn within(d: Stat, lo: f64, hi: f64, evidence: Vec<String>) -> Eval {
    let holds = d.ci_low > lo && d.ci_high < hi;
    let refuted = d.ci_high <= lo || d.ci_low >= hi;
    let unresolved = (!holds && !refuted).then(|| {
        let room = (d.mean - lo).min(hi - d.mean);
        let half = 0.5 * (d.ci_high - d.ci_low);
        (room > 0.0 && half.is_finite() && d.n > 0)
            .then(|| (portable::sq(half / room) * d.n as f64).ceil() as u64)
    });
    Eval {
        holds,
        evidence,
        unresolved,
    }
}

/// Both sub-rules: holds if both hold, refuted if either is, else not
/// resolved (runs needed: the larger estimate).
fn both(parts: Vec<Eval>) -> Eval {
    let holds = parts.iter().all(|e| e.holds);
    let refuted = parts.iter().any(|e| !e.holds && e.unresolved.is_none());
    let unresolved = (!holds && !refuted).then(|| {
        parts
            .iter()
            .filter(|e| !e.holds)
            .map(|e| e.unresolved.flatten())
            .try_fold(0u64, |acc, n| n.map(|n| acc.max(n)))
    });
    Eval {
        holds,
        evidence: parts.into_iter().flat_map(|e| e.evidence).collect(),
        unresolved,
    }
}

fn claim_1() -> Claim {
    Claim {
        number: 1,
        statement: "At 1 Hz GNSS the velocity pseudo-measurement and estimate underestimate the \
                        steady-state velocity (vel_ss_ratio < 1); the error shrinks at 2, 4, 8 Hz \
                        while pseudo-measurement noise grows.",
        note: "Tested on the cascade's estimate (SPEC §5 has no steady-state ratio of the \
                   pseudo-measurement itself); pseudo-measurement noise is measured by \
                   pseudo_vel_rmse_mps, which also contains its bias.",
        parts: vec![
            Part {
                id: "a",
                rule_text: "at 1 Hz the 95 % CI of the cascade's vel_ss_ratio lies below 1".into(),
                sweep: "gnss_rate",
                cond_sweep: Some("cond_gnss_rate"),
                rule: Box::new(|v: &View| {
                    let s = v.stat(RATE, "1", CASCADE, "vel_ss_ratio")?;
                    Ok(Eval {
                        unresolved: None,
                        holds: s.ci_high < 1.0,
                        evidence: vec![format!("1 Hz: vel_ss_ratio {}", fs(&s))],
                    })
                }),
            },
            Part {
                id: "b",
                rule_text: "|1 − vel_ss_ratio| decreases at every step 1 → 2 → 4 → 8 Hz (per-seed \
                            paired steps, one-sided t tests, Holm over the steps at 5 %)"
                    .into(),
                sweep: "gnss_rate",
                cond_sweep: Some("cond_gnss_rate"),
                rule: Box::new(move |v: &View| ss_error_trend(v, RATE, &RATES)),
            },
            Part {
                id: "c",
                rule_text:
                    "pseudo_vel_rmse_mps increases at every step 1 → 2 → 4 → 8 Hz (per-seed \
                            paired steps, Holm at 5 %)"
                        .into(),
                sweep: "gnss_rate",
                cond_sweep: Some("cond_gnss_rate"),
                rule: Box::new(move |v: &View| trend(v, RATE, &RATES, "pseudo_vel_rmse_mps", 1.0)),
            },
        ],
        extra: None,
    }
}

fn claim_2() -> Claim {
    Claim {
            number: 2,
            statement: "Larger n lowers the pseudo-measurement variance and the steady-state error \
                        but slows the response; n = 2 is the best balance at 1 Hz.",
            note: "Variance and steady-state error on straight (thesis Figs 17–19); response and \
                   balance on forward-backward-forward, whose reversals are what a slow response \
                   costs (the thesis argues for a transient robot).",
            parts: vec![
                Part {
                    id: "a",
                    rule_text: "straight: pseudo_vel_rmse_mps decreases at every step n = 2 → 4 → 8 → 16 (per-seed paired steps, Holm at 5 %)".into(),
                    sweep: "moving_mean_n",
                    cond_sweep: Some("cond_moving_mean_n"),
                    rule: Box::new(move |v: &View| trend(v, N, &NS, "pseudo_vel_rmse_mps", -1.0)),
                },
                Part {
                    id: "b",
                    rule_text: "straight: |1 − vel_ss_ratio| decreases at every step n = 2 → 4 → 8 → 16 (per-seed paired steps, Holm at 5 %)".into(),
                    sweep: "moving_mean_n",
                    cond_sweep: Some("cond_moving_mean_n"),
                    rule: Box::new(move |v: &View| ss_error_trend(v, N, &NS)),
                },
                Part {
                    id: "c",
                    rule_text: "forward-backward-forward: the cascade's vel_rmse_mps at n = 16 exceeds n = 2 \
                                (per-seed paired difference, 95 % CI above 0)".into(),
                    sweep: "moving_mean_n_fbf",
                    cond_sweep: Some("cond_moving_mean_n_fbf"),
                    rule: Box::new(|v: &View| {
                        let d = v.along(N, "16", CASCADE, "vel_rmse_mps")?;
                        Ok(Eval { unresolved: None, holds: d.ci_low > 0.0, evidence: vec![format!("vel_rmse_mps(n = 16) − vel_rmse_mps(n = 2) = {}", fs(&d))] })
                    }),
                },
                Part {
                    id: "d",
                    rule_text: "forward-backward-forward: n = 2 has the lowest vel_rmse_mps of n = 2, 4, 8, 16 (per-seed paired differences to n = 2, Holm at 5 %)".into(),
                    sweep: "moving_mean_n_fbf",
                    cond_sweep: Some("cond_moving_mean_n_fbf"),
                    rule: Box::new(move |v: &View| {
                        let mut tests = Vec::new();
                        for n in &NS[1..] {
                            tests.push(Test {
                                label: format!("vel_rmse_mps(n = {n}) − vel_rmse_mps(n = 2)"),
                                d: v.along(N, n, CASCADE, "vel_rmse_mps")?,
                                want: 1.0,
                            });
                        }
                        Ok(all_hold(&tests))
                    }),
                },
            ],
            extra: None,
        }
}

fn claim_3() -> Claim {
    Claim {
            number: 3,
            statement: "β = 1.35 best compensates the steady-state error (1 Hz GNSS, 20 Hz IMU), on \
                        forward-backward-forward and on straight.",
            note: "`vdbench calibrate-bias` gives the β that minimises the velocity RMSE with a \
                   bootstrap CI (a different objective, reported in the evidence when its output \
                   is in the tables folder).",
            parts: vec![
                Part {
                    id: "a",
                    rule_text: "forward-backward-forward: the 95 % CI of the cascade's vel_ss_ratio at β = 1.35 contains 1".into(),
                    sweep: "beta_fbf",
                    cond_sweep: Some("cond_beta_fbf"),
                    rule: beta_rule(),
                },
                Part {
                    id: "b",
                    rule_text: "straight: the 95 % CI of the cascade's vel_ss_ratio at β = 1.35 contains 1".into(),
                    sweep: "beta_straight",
                    cond_sweep: Some("cond_beta_straight"),
                    rule: beta_rule(),
                },
            ],
            extra: Some(calibration_evidence),
        }
}

fn claim_4() -> Claim {
    Claim {
        number: 4,
        statement:
            "On the circle the velocity estimate is worst at the start; the sliding profile \
                        smooths GNSS jumps slightly compared with the binary one.",
        note: "\"Smooths the jumps\" has no SPEC §5 metric; what is measurable is its effect on \
                   the position and velocity errors (the thesis: \"without significantly impacting \
                   the output\"). Profiles compared per seed at G_max = 10, the thesis value.",
        parts: vec![
            Part {
                id: "a",
                rule_text: "the cascade's vel_rmse_mps over 20–60 s is below that over 0–60 s \
                                (per-seed paired difference, 95 % CI below 0)"
                    .into(),
                sweep: "circle_start",
                cond_sweep: Some("cond_circle_start"),
                rule: Box::new(|v: &View| {
                    let d = v.along(WARMUP, "20", CASCADE, "vel_rmse_mps")?;
                    let all = v.stat(WARMUP, "0", CASCADE, "vel_rmse_mps")?;
                    let late = v.stat(WARMUP, "20", CASCADE, "vel_rmse_mps")?;
                    Ok(Eval { unresolved: None,
                        holds: d.ci_high < 0.0,
                        evidence: vec![
                            format!("0–60 s: vel_rmse_mps {}", fs(&all)),
                            format!("20–60 s: vel_rmse_mps {}", fs(&late)),
                            format!("difference (20–60 s − 0–60 s) {}", fs(&d)),
                        ],
                    })
                }),
            },
            Part {
                id: "b",
                rule_text: format!(
                    "sliding is not worse in position (non-inferiority): the 95 % CI of the \
                     per-seed difference pos_rmse_m(binary) − pos_rmse_m(sliding) lies above \
                     −{:.0} % of binary's mean (refuted when it lies below; else not resolved)",
                    100.0 * SLIGHT_FRACTION
                ),
                sweep: "gain_profile_circle",
                cond_sweep: Some("cond_gain_profile_circle"),
                rule: Box::new(|v: &View| {
                    let (sliding, binary, d) = binary_minus_sliding(v, "pos_rmse_m")?;
                    let b = v.stat(PROFILE, &binary, CASCADE, "pos_rmse_m")?;
                    let margin = SLIGHT_FRACTION * b.mean;
                    let evidence = vec![format!(
                        "pos_rmse_m({binary}) − pos_rmse_m({sliding}) = {} (margin −{} m)",
                        fs(&d),
                        sig(margin)
                    )];
                    Ok(within(d, -margin, f64::INFINITY, evidence))
                }),
            },
            Part {
                id: "c",
                rule_text: format!(
                    "the effect is slight: the 95 % CI of the per-seed binary − sliding lies within \
                     ±{:.0} % of binary's mean for pos_rmse_m and vel_rmse_mps (refuted when a CI \
                     lies wholly outside; else not resolved)",
                    100.0 * SLIGHT_FRACTION
                ),
                sweep: "gain_profile_circle",
                cond_sweep: Some("cond_gain_profile_circle"),
                rule: Box::new(|v: &View| {
                    let mut parts = Vec::new();
                    for m in ["pos_rmse_m", "vel_rmse_mps"] {
                        let (sliding, binary, d) = binary_minus_sliding(v, m)?;
                        let b = v.stat(PROFILE, &binary, CASCADE, m)?;
                        let s = v.stat(PROFILE, &sliding, CASCADE, m)?;
                        let margin = SLIGHT_FRACTION * b.mean;
                        let ev = vec![format!(
                            "{m}: sliding {}, binary {}, binary − sliding {} ({:.1} %)",
                            fs(&s),
                            fs(&b),
                            fs(&d),
                            100.0 * d.mean / b.mean
                        )];
                        parts.push(within(d, -margin, margin, ev));
                    }
                    Ok(both(parts))
                }),
            },
        ],
        extra: None,
    }
}

fn claim_5() -> Claim {
    Claim {
            number: 5,
            statement: "Dead-reckoning position error stays within about 1 m of the pose measurements \
                        and velocity error within about 1 m/s.",
            note: "Read as SPEC §5 reads the thesis headline (DR error 0.4–1.2 m, velocity 0.1–0.8 m/s \
                   on real data): the cascade's dr_rmse_m and vel_rmse_mps, each with its 95 % CI \
                   at most 1.2 (\"about 1\": within 20 %). The relative reading (DR error minus the raw \
                   GNSS error) is shown too. Each table's bound.csv gives the ins-ekf model steady state and crb.csv the true floor (causal CRB) with each estimator's efficiency.",
            parts: vec![
                Part {
                    id: "a",
                    rule_text: "straight (1 Hz): dr_rmse_m and vel_rmse_mps CI high ≤ 1.2".into(),
                    sweep: "gnss_rate",
                    cond_sweep: Some("cond_gnss_rate"),
                    rule: accuracy_rule(RATE, one),
                },
                Part {
                    id: "b",
                    rule_text: "forward-backward-forward (β = 1): dr_rmse_m and vel_rmse_mps CI high ≤ 1.2".into(),
                    sweep: "beta_fbf",
                    cond_sweep: Some("cond_beta_fbf"),
                    rule: accuracy_rule(BETA, one),
                },
                Part {
                    id: "c",
                    rule_text: "circle (sliding, G_max = 10): dr_rmse_m and vel_rmse_mps CI high ≤ 1.2".into(),
                    sweep: "gain_profile_circle",
                    cond_sweep: Some("cond_gain_profile_circle"),
                    rule: accuracy_rule(PROFILE, sliding_profile),
                },
            ],
            extra: None,
        }
}

fn claim_6() -> Claim {
    Claim {
            number: 6,
            statement: "The cascade beats a single map-frame estimator (naive-ca). Not a thesis claim \
                        but the question its users ask: how does it compare with ins-ekf?",
            note: "Verdict on cascade vs naive-ca only; cascade − ins-ekf is reported beside it.",
            parts: vec![
                Part {
                    id: "a",
                    rule_text: "straight (1 Hz): cascade − naive-ca per seed has a 95 % CI below 0 for pos_rmse_m and vel_rmse_mps".into(),
                    sweep: "gnss_rate",
                    cond_sweep: Some("cond_gnss_rate"),
                    rule: beats_rule(RATE, one),
                },
                Part {
                    id: "b",
                    rule_text: "forward-backward-forward (β = 1): the same".into(),
                    sweep: "beta_fbf",
                    cond_sweep: Some("cond_beta_fbf"),
                    rule: beats_rule(BETA, one),
                },
                Part {
                    id: "c",
                    rule_text: "circle (sliding, G_max = 10): the same".into(),
                    sweep: "gain_profile_circle",
                    cond_sweep: Some("cond_gain_profile_circle"),
                    rule: beats_rule(PROFILE, sliding_profile),
                },
            ],
            extra: None,
        }
}

/// The commands of `calibrate-bias` whose output claim 3 quotes.
pub(super) const CALIBRATIONS: [&str; 2] = ["forward_backward_forward", "straight"];

pub(super) fn calibrate_command(scenario: &str) -> String {
    format!(
        "cargo run --release -p vdbench -- calibrate-bias scenarios/{scenario}.toml --jobs 2 \
         --out results/tables/calibrate_{scenario}"
    )
}

/// Claim 3's extra evidence: `calibrate-bias` (β minimising the velocity
/// RMSE) on both scenarios, from `calibrate_<scenario>/calibration.json`.
fn calibration_evidence(tables_dir: &Path) -> String {
    let mut s = String::from(
        "`vdbench calibrate-bias` (objective: mean velocity RMSE, not the steady-state ratio; \
         not part of the verdict):\n\n",
    );
    for sc in CALIBRATIONS {
        let path = tables_dir
            .join(format!("calibrate_{sc}"))
            .join("calibration.json");
        let v: Option<serde_json::Value> = std::fs::read_to_string(&path)
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok());
        let Some(v) = v else {
            let _ = writeln!(
                s,
                "* {sc}: no `{}` (run `{}`)",
                path.display(),
                calibrate_command(sc)
            );
            continue;
        };
        let f = |k: &str| {
            v.get(k)
                .and_then(serde_json::Value::as_f64)
                .unwrap_or(f64::NAN)
        };
        let pair = |k: &str, i: usize| {
            v.get(k)
                .and_then(|a| a.get(i))
                .and_then(serde_json::Value::as_f64)
                .unwrap_or(f64::NAN)
        };
        let d = |k: &str| {
            v.get("thesis_minus_star_vel_rmse_mps")
                .and_then(|o| o.get(k))
                .and_then(serde_json::Value::as_f64)
                .unwrap_or(f64::NAN)
        };
        let _ = writeln!(
            s,
            "* {sc} ({} runs per β): β* = {:.3}{}, 95 % CI [{:.3}, {:.3}] (bootstrap); velocity RMSE \
             at β = 1.35 minus at β* = {} m/s; {} (`{}`)",
            v.get("runs").and_then(serde_json::Value::as_u64).unwrap_or(0),
            f("beta_star"),
            if v.get("at_grid_edge").and_then(serde_json::Value::as_bool) == Some(true) {
                format!(
                    " (on the edge of the searched grid {} … {}: the RMSE still falls past it)",
                    pair("grid", 0),
                    pair("grid", 1)
                )
            } else {
                String::new()
            },
            pair("beta_ci", 0),
            pair("beta_ci", 1),
            fs(&Stat { mean: d("mean"), ci_low: d("ci_low"), ci_high: d("ci_high"), n: 0, sd: f64::NAN, n_nan: 0 }),
            match f("ss_ratio_unity_beta") {
                x if x.is_nan() => "mean vel_ss_ratio does not cross 1 on its grid".to_string(),
                x => format!("mean vel_ss_ratio = 1 at β ≈ {x:.3}"),
            },
            calibrate_command(sc)
        );
    }
    s.push('\n');
    s
}
