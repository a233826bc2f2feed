//! `results/CLAIMS.md`: every claim of SPEC §8 with the sweep that tests
//! it, the numbers with their 95 % CIs (read from the sweeps' `table.csv`,
//! `paired.csv` and `axis_paired.csv`) and a verdict computed by a rule
//! written here and stated in the file.
//!
//! Each claim is split into **parts**, each a rule on one sweep's tables at
//! the thesis defaults. Parts that fail at the defaults are evaluated again
//! on their *condition sweep* (`cond_*`): the same axis crossed with a
//! `condition` axis that changes one thing the thesis does not pin down —
//! the vehicle time constant (mass), the body filter's process noise Q, the
//! GNSS gain's G_max, the GNSS noise model (white vs Gauss–Markov) and the
//! GNSS accuracy. Verdicts:
//!
//! * **holds** — every part holds at the defaults;
//! * **holds only when …** — some part fails at the defaults, and under
//!   each listed condition every part holds;
//! * **holds in part** — some parts hold at the defaults and no single
//!   swept condition makes all of them hold;
//! * **does not hold** — no part holds at the defaults and no condition
//!   makes the claim hold;
//! * **not evaluated** — a table is missing.
//!
//! The thresholds are written below, next to each rule, and were fixed
//! before the sweeps were run; nothing is tuned to make a claim hold.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use vdbench_sweep::write_atomic;

/// Arguments of `vdbench claims`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = "\
Reads <TABLES>/<sweep>/table.csv, paired.csv and axis_paired.csv as written by
`vdbench sweep` and writes the claims report.

Example:
  vdbench claims --tables results/tables --out results/CLAIMS.md")]
pub struct ClaimsArgs {
    /// Folder with one sub-folder of tables per sweep.
    #[arg(long, default_value = "results/tables", value_name = "DIR")]
    pub tables: PathBuf,
    /// The report to write.
    #[arg(long, default_value = "results/CLAIMS.md", value_name = "FILE")]
    pub out: PathBuf,
}

/// Runs the command.
pub fn run(args: &ClaimsArgs) -> Result<()> {
    write_claims(&args.tables, &args.out)?;
    writeln!(std::io::stdout(), "wrote {}", args.out.display())?;
    Ok(())
}

/// Mean and 95 % CI of one table row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stat {
    /// Mean over the runs (or of the per-seed differences).
    pub mean: f64,
    /// Lower end of the 95 % CI.
    pub ci_low: f64,
    /// Upper end of the 95 % CI.
    pub ci_high: f64,
    /// Runs used.
    pub n: usize,
}

impl Stat {
    /// Whether the CI contains `x`.
    pub fn ci_contains(&self, x: f64) -> bool {
        self.ci_low <= x && x <= self.ci_high
    }
}

/// `mean [low, high]` with 4 significant digits.
fn fs(s: &Stat) -> String {
    format!("{} [{}, {}]", sig(s.mean), sig(s.ci_low), sig(s.ci_high))
}

fn sig(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".into();
    }
    let e = x.abs().log10().floor() as i32;
    if (-3..6).contains(&e) {
        format!("{:.*}", (3 - e).max(0) as usize, x)
    } else {
        format!("{x:.3e}")
    }
}

/// One row of a long-format table.
#[derive(Debug, Clone)]
struct Rec {
    params: Vec<String>,
    estimator: String,
    reference: Option<String>,
    metric: String,
    s: Stat,
}

/// The tables of one sweep.
#[derive(Debug, Clone, Default)]
struct SweepTables {
    params: Vec<String>,
    table: Vec<Rec>,
    paired: Vec<Rec>,
    axis_paired: Vec<Rec>,
    runs: Option<u64>,
}

/// Which file of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Table,
    Paired,
    AxisPaired,
}

fn read_long(path: &Path, with_reference: bool) -> Result<(Vec<String>, Vec<Rec>)> {
    let mut rdr =
        csv::Reader::from_path(path).with_context(|| format!("reading {}", path.display()))?;
    let header: Vec<String> = rdr
        .headers()
        .with_context(|| format!("reading {}", path.display()))?
        .iter()
        .map(String::from)
        .collect();
    let est = header
        .iter()
        .position(|h| h == "estimator")
        .with_context(|| format!("{}: no `estimator` column", path.display()))?;
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .with_context(|| format!("{}: no `{name}` column", path.display()))
    };
    let (metric, mean, lo, hi, n) = (
        col("metric")?,
        col("mean")?,
        col("ci_low")?,
        col("ci_high")?,
        col("n")?,
    );
    let reference = if with_reference {
        Some(col("reference")?)
    } else {
        None
    };
    let mut rows = Vec::new();
    for (i, rec) in rdr.records().enumerate() {
        let rec = rec.with_context(|| format!("{}: row {}", path.display(), i + 2))?;
        let num = |c: usize| -> Result<f64> {
            rec.get(c)
                .unwrap_or("")
                .parse::<f64>()
                .with_context(|| format!("{}: row {}: not a number", path.display(), i + 2))
        };
        rows.push(Rec {
            params: (0..est)
                .map(|c| rec.get(c).unwrap_or("").to_string())
                .collect(),
            estimator: rec.get(est).unwrap_or("").to_string(),
            reference: reference.map(|c| rec.get(c).unwrap_or("").to_string()),
            metric: rec.get(metric).unwrap_or("").to_string(),
            s: Stat {
                mean: num(mean)?,
                ci_low: num(lo)?,
                ci_high: num(hi)?,
                n: rec.get(n).unwrap_or("0").parse().unwrap_or(0),
            },
        });
    }
    Ok((header[..est].to_vec(), rows))
}

fn load_sweep_tables(dir: &Path) -> Result<SweepTables> {
    let (params, table) = read_long(&dir.join("table.csv"), false)?;
    let optional = |name: &str, r: bool| -> Result<Vec<Rec>> {
        let p = dir.join(name);
        if p.exists() {
            Ok(read_long(&p, r)?.1)
        } else {
            Ok(Vec::new())
        }
    };
    let runs = std::fs::read_to_string(dir.join("meta.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v.get("runs").and_then(serde_json::Value::as_u64));
    Ok(SweepTables {
        params,
        table,
        paired: optional("paired.csv", true)?,
        axis_paired: optional("axis_paired.csv", false)?,
        runs,
    })
}

/// A sweep's tables restricted to some parameter values (a condition).
#[derive(Clone, Copy)]
struct View<'a> {
    t: &'a SweepTables,
    fixed: &'a [(String, String)],
}

impl View<'_> {
    fn matches(&self, r: &Rec, sel: &[(&str, &str)]) -> bool {
        let ok = |col: &str, val: &str| {
            self.t
                .params
                .iter()
                .position(|p| p == col)
                .is_some_and(|i| r.params[i] == val)
        };
        self.fixed.iter().all(|(c, v)| ok(c, v)) && sel.iter().all(|(c, v)| ok(c, v))
    }

    fn find(
        &self,
        kind: Kind,
        sel: &[(&str, &str)],
        est: &str,
        reference: Option<&str>,
        metric: &str,
    ) -> Result<Stat, String> {
        let rows = match kind {
            Kind::Table => &self.t.table,
            Kind::Paired => &self.t.paired,
            Kind::AxisPaired => &self.t.axis_paired,
        };
        rows.iter()
            .find(|r| {
                r.estimator == est
                    && r.metric == metric
                    && r.reference.as_deref() == reference
                    && self.matches(r, sel)
            })
            .map(|r| r.s)
            .ok_or_else(|| {
                let mut what = format!("{metric} of {est}");
                if let Some(r) = reference {
                    what.push_str(&format!(" − {r}"));
                }
                let at: Vec<String> = self
                    .fixed
                    .iter()
                    .map(|(c, v)| format!("{c} = {v}"))
                    .chain(sel.iter().map(|(c, v)| format!("{c} = {v}")))
                    .collect();
                format!("no {kind:?} row for {what} at {}", at.join(", "))
            })
    }

    fn stat(&self, col: &str, val: &str, est: &str, metric: &str) -> Result<Stat, String> {
        self.find(Kind::Table, &[(col, val)], est, None, metric)
    }

    /// `cell(col = val) − cell(col = first value)`, per seed.
    fn along(&self, col: &str, val: &str, est: &str, metric: &str) -> Result<Stat, String> {
        self.find(Kind::AxisPaired, &[(col, val)], est, None, metric)
    }

    /// `est − reference` per seed, at `col = val`.
    fn versus(
        &self,
        col: &str,
        val: &str,
        est: &str,
        reference: &str,
        metric: &str,
    ) -> Result<Stat, String> {
        self.find(Kind::Paired, &[(col, val)], est, Some(reference), metric)
    }

    /// Values of `col` in table order.
    fn values(&self, col: &str) -> Vec<String> {
        let Some(i) = self.t.params.iter().position(|p| p == col) else {
            return Vec::new();
        };
        let mut out: Vec<String> = Vec::new();
        for r in &self.t.table {
            if self.matches(r, &[]) && !out.contains(&r.params[i]) {
                out.push(r.params[i].clone());
            }
        }
        out
    }
}

/// The outcome of one rule on one view.
#[derive(Debug, Clone, PartialEq)]
struct Eval {
    holds: bool,
    evidence: Vec<String>,
}

type Rule = Box<dyn Fn(&View) -> Result<Eval, String>>;

struct Part {
    id: &'static str,
    rule_text: String,
    sweep: &'static str,
    cond_sweep: Option<&'static str>,
    rule: Rule,
}

struct Claim {
    number: u32,
    statement: &'static str,
    note: &'static str,
    parts: Vec<Part>,
    /// More evidence read from the tables folder (not part of the verdict).
    extra: Option<fn(&Path) -> String>,
}

/// The column of the condition axis in every `cond_*` sweep.
pub const CONDITION_COLUMN: &str = "condition";
/// The condition label that reproduces the thesis defaults.
pub const DEFAULTS_LABEL: &str = "defaults";
/// "About x" in claim 5: at most this factor times x.
pub const ABOUT_FACTOR: f64 = 1.2;
/// "Slightly" in claim 4: a relative difference below this.
pub const SLIGHT_FRACTION: f64 = 0.05;

const CASCADE: &str = "cascade";

/// A number at one axis value, with its evidence text.
type ValueAt<'a> = dyn Fn(&View, &str) -> Result<(f64, String), String> + 'a;

/// Strictly monotone means along `values` (`increasing` or decreasing) of
/// `f(value)`; evidence lists each.
fn monotone(
    v: &View,
    col: &str,
    values: &[&str],
    increasing: bool,
    f: &ValueAt<'_>,
) -> Result<Eval, String> {
    let mut xs = Vec::new();
    let mut ev = Vec::new();
    for val in values {
        let (x, text) = f(v, val)?;
        xs.push(x);
        ev.push(format!("{col} = {val}: {text}"));
    }
    let holds = xs
        .windows(2)
        .all(|w| if increasing { w[1] > w[0] } else { w[1] < w[0] });
    Ok(Eval {
        holds,
        evidence: ev,
    })
}

fn claims() -> Vec<Claim> {
    const RATE: &str = "gnss.rate_hz";
    const RATES: [&str; 4] = ["1", "2", "4", "8"];
    const N: &str = "estimators.cascade.n";
    const NS: [&str; 4] = ["2", "4", "8", "16"];
    const BETA: &str = "estimators.cascade.beta";
    const WARMUP: &str = "metrics.warmup_s";
    const PROFILE: &str = "profile";

    let ss_error = |v: &View, col: &str, val: &str| -> Result<(f64, String), String> {
        let s = v.stat(col, val, CASCADE, "vel_ss_ratio")?;
        Ok((
            (1.0 - s.mean).abs(),
            format!(
                "vel_ss_ratio {} (|1 − mean| = {})",
                fs(&s),
                sig((1.0 - s.mean).abs())
            ),
        ))
    };
    let mean_of = |metric: &'static str| {
        move |v: &View, col: &str, val: &str| -> Result<(f64, String), String> {
            let s = v.stat(col, val, CASCADE, metric)?;
            Ok((s.mean, format!("{metric} {}", fs(&s))))
        }
    };

    // Claim 3: the β grid around 1.35.
    let beta_rule = || -> Rule {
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
                holds: s.ci_contains(1.0),
                evidence: ev,
            })
        })
    };

    // Claims 5 and 6 at one default cell of a sweep.
    let accuracy_rule = |col: &'static str, val: fn(&View) -> String| -> Rule {
        Box::new(move |v: &View| {
            let val = val(v);
            let dr = v.stat(col, &val, CASCADE, "dr_rmse_m")?;
            let vel = v.stat(col, &val, CASCADE, "vel_rmse_mps")?;
            let gnss = v.stat(col, &val, CASCADE, "gnss_rmse_m")?;
            let holds = dr.ci_high <= ABOUT_FACTOR && vel.ci_high <= ABOUT_FACTOR;
            Ok(Eval {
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
    };
    let beats_rule = |col: &'static str, val: fn(&View) -> String| -> Rule {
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
                holds,
                evidence: ev,
            })
        })
    };
    fn one(_: &View) -> String {
        "1".into()
    }
    fn first_profile(v: &View) -> String {
        v.values("profile").first().cloned().unwrap_or_default()
    }

    vec![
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
                        Ok(Eval { holds: s.ci_high < 1.0, evidence: vec![format!("1 Hz: vel_ss_ratio {}", fs(&s))] })
                    }),
                },
                Part {
                    id: "b",
                    rule_text: "|1 − mean vel_ss_ratio| decreases at every step 1 → 2 → 4 → 8 Hz".into(),
                    sweep: "gnss_rate",
                    cond_sweep: Some("cond_gnss_rate"),
                    rule: Box::new(move |v: &View| monotone(v, RATE, &RATES, false, &|v, x| ss_error(v, RATE, x))),
                },
                Part {
                    id: "c",
                    rule_text: "mean pseudo_vel_rmse_mps increases at every step 1 → 2 → 4 → 8 Hz".into(),
                    sweep: "gnss_rate",
                    cond_sweep: Some("cond_gnss_rate"),
                    rule: Box::new(move |v: &View| {
                        let f = mean_of("pseudo_vel_rmse_mps");
                        monotone(v, RATE, &RATES, true, &|v, x| f(v, RATE, x))
                    }),
                },
            ],
            extra: None,
        },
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
                    rule_text: "straight: mean pseudo_vel_rmse_mps decreases at every step n = 2 → 4 → 8 → 16".into(),
                    sweep: "moving_mean_n",
                    cond_sweep: Some("cond_moving_mean_n"),
                    rule: Box::new(move |v: &View| {
                        let f = mean_of("pseudo_vel_rmse_mps");
                        monotone(v, N, &NS, false, &|v, x| f(v, N, x))
                    }),
                },
                Part {
                    id: "b",
                    rule_text: "straight: |1 − mean vel_ss_ratio| decreases at every step n = 2 → 4 → 8 → 16".into(),
                    sweep: "moving_mean_n",
                    cond_sweep: Some("cond_moving_mean_n"),
                    rule: Box::new(move |v: &View| monotone(v, N, &NS, false, &|v, x| ss_error(v, N, x))),
                },
                Part {
                    id: "c",
                    rule_text: "forward-backward-forward: the cascade's vel_rmse_mps at n = 16 exceeds n = 2 \
                                (per-seed paired difference, 95 % CI above 0)".into(),
                    sweep: "moving_mean_n_fbf",
                    cond_sweep: Some("cond_moving_mean_n_fbf"),
                    rule: Box::new(|v: &View| {
                        let d = v.along(N, "16", CASCADE, "vel_rmse_mps")?;
                        Ok(Eval { holds: d.ci_low > 0.0, evidence: vec![format!("vel_rmse_mps(n = 16) − vel_rmse_mps(n = 2) = {}", fs(&d))] })
                    }),
                },
                Part {
                    id: "d",
                    rule_text: "forward-backward-forward: n = 2 has the lowest mean vel_rmse_mps of n = 2, 4, 8, 16".into(),
                    sweep: "moving_mean_n_fbf",
                    cond_sweep: Some("cond_moving_mean_n_fbf"),
                    rule: Box::new(move |v: &View| {
                        let mut ev = Vec::new();
                        let mut means = Vec::new();
                        for n in NS {
                            let s = v.stat(N, n, CASCADE, "vel_rmse_mps")?;
                            ev.push(format!("n = {n}: vel_rmse_mps {}", fs(&s)));
                            means.push(s.mean);
                        }
                        let holds = means[1..].iter().all(|&m| m > means[0]);
                        Ok(Eval { holds, evidence: ev })
                    }),
                },
            ],
            extra: None,
        },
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
        },
        Claim {
            number: 4,
            statement: "On the circle the velocity estimate is worst at the start; the sliding profile \
                        smooths GNSS jumps slightly compared with the binary one.",
            note: "\"Smooths the jumps\" has no SPEC §5 metric; what is measurable is its effect on \
                   the position and velocity errors (the thesis: \"without significantly impacting \
                   the output\"). Profiles compared per seed at G_max = 10, the thesis value.",
            parts: vec![
                Part {
                    id: "a",
                    rule_text: "the cascade's vel_rmse_mps over 20–60 s is below that over 0–60 s \
                                (per-seed paired difference, 95 % CI below 0)".into(),
                    sweep: "circle_start",
                    cond_sweep: Some("cond_circle_start"),
                    rule: Box::new(|v: &View| {
                        let d = v.along(WARMUP, "20", CASCADE, "vel_rmse_mps")?;
                        let all = v.stat(WARMUP, "0", CASCADE, "vel_rmse_mps")?;
                        let late = v.stat(WARMUP, "20", CASCADE, "vel_rmse_mps")?;
                        Ok(Eval {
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
                    rule_text: "sliding is not worse in position: the per-seed paired difference \
                                pos_rmse_m(binary) − pos_rmse_m(sliding) has a mean ≥ 0".into(),
                    sweep: "gain_profile_circle",
                    cond_sweep: Some("cond_gain_profile_circle"),
                    rule: Box::new(|v: &View| {
                        let vals = v.values(PROFILE);
                        let binary = vals.get(1).cloned().ok_or("no second profile value")?;
                        let d = v.along(PROFILE, &binary, CASCADE, "pos_rmse_m")?;
                        Ok(Eval {
                            // along = binary − sliding (sliding is the first value).
                            holds: d.mean >= 0.0,
                            evidence: vec![format!("pos_rmse_m({binary}) − pos_rmse_m({}) = {}", vals[0], fs(&d))],
                        })
                    }),
                },
                Part {
                    id: "c",
                    rule_text: format!(
                        "the effect is slight: |binary − sliding| < {:.0} % of binary's mean for \
                         pos_rmse_m and vel_rmse_mps",
                        100.0 * SLIGHT_FRACTION
                    ),
                    sweep: "gain_profile_circle",
                    cond_sweep: Some("cond_gain_profile_circle"),
                    rule: Box::new(|v: &View| {
                        let vals = v.values(PROFILE);
                        let binary = vals.get(1).cloned().ok_or("no second profile value")?;
                        let mut holds = true;
                        let mut ev = Vec::new();
                        for m in ["pos_rmse_m", "vel_rmse_mps"] {
                            let d = v.along(PROFILE, &binary, CASCADE, m)?;
                            let b = v.stat(PROFILE, &binary, CASCADE, m)?;
                            let s = v.stat(PROFILE, &vals[0], CASCADE, m)?;
                            let rel = d.mean.abs() / b.mean;
                            holds &= rel < SLIGHT_FRACTION;
                            ev.push(format!(
                                "{m}: sliding {}, binary {}, binary − sliding {} ({:.1} %)",
                                fs(&s),
                                fs(&b),
                                fs(&d),
                                100.0 * d.mean / b.mean
                            ));
                        }
                        Ok(Eval { holds, evidence: ev })
                    }),
                },
            ],
            extra: None,
        },
        Claim {
            number: 5,
            statement: "Dead-reckoning position error stays within about 1 m of the pose measurements \
                        and velocity error within about 1 m/s.",
            note: "Read as SPEC §5 reads the thesis headline (DR error 0.4–1.2 m, velocity 0.1–0.8 m/s \
                   on real data): the cascade's dr_rmse_m and vel_rmse_mps, each with its 95 % CI \
                   at most 1.2 (\"about 1\": within 20 %). The relative reading (DR error minus the raw \
                   GNSS error) is shown too. Each table's bound.csv gives the ins-ekf limit.",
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
                    rule: accuracy_rule(PROFILE, first_profile),
                },
            ],
            extra: None,
        },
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
                    rule: beats_rule(PROFILE, first_profile),
                },
            ],
            extra: None,
        },
    ]
}

/// The commands of `calibrate-bias` whose output claim 3 quotes.
const CALIBRATIONS: [&str; 2] = ["forward_backward_forward", "straight"];

fn calibrate_command(scenario: &str) -> String {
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
            fs(&Stat { mean: d("mean"), ci_low: d("ci_low"), ci_high: d("ci_high"), n: 0 }),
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

/// A claim's verdict.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// Every part holds at the defaults.
    Holds,
    /// Every part holds under each of these conditions, not at the defaults.
    HoldsOnlyWhen(Vec<String>),
    /// Some parts hold at the defaults (their ids).
    HoldsInPart(Vec<String>),
    /// No part holds and no condition makes the claim hold.
    DoesNotHold,
    /// A table is missing or incomplete.
    NotEvaluated(String),
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Holds => write!(f, "holds"),
            Self::HoldsOnlyWhen(c) => write!(f, "holds only when {}", c.join("; or ")),
            Self::HoldsInPart(p) => write!(f, "holds in part (part {} only)", p.join(", ")),
            Self::DoesNotHold => write!(f, "does not hold"),
            Self::NotEvaluated(why) => write!(f, "not evaluated ({why})"),
        }
    }
}

fn command_of(sweep: &str) -> String {
    format!("cargo run --release -p vdbench -- sweep scenarios/sweeps/{sweep}.toml --jobs 2")
}

/// Writes the claims report for the tables under `tables_dir` to `out_path`.
pub fn write_claims(tables_dir: &Path, out_path: &Path) -> Result<()> {
    let text = claims_markdown(tables_dir)?;
    if let Some(dir) = out_path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    write_atomic(out_path, text.as_bytes())
        .with_context(|| format!("writing {}", out_path.display()))
}

/// The report as text (see the module docs).
pub fn claims_markdown(tables_dir: &Path) -> Result<String> {
    let claims = claims();
    let mut cache: BTreeMap<&str, Result<SweepTables, String>> = BTreeMap::new();
    for c in &claims {
        for p in &c.parts {
            for s in std::iter::once(p.sweep).chain(p.cond_sweep) {
                cache.entry(s).or_insert_with(|| {
                    load_sweep_tables(&tables_dir.join(s)).map_err(|e| format!("{e:#}"))
                });
            }
        }
    }
    let mut md = String::new();
    md.push_str("# Thesis claims (SPEC §8), tested\n\n");
    md.push_str(
        "Generated by `vdbench claims` (`crates/cli/src/claims.rs`) from the sweep tables in \
         `results/tables/`; do not edit by hand. Each claim is split into parts, each with a rule \
         stated below; numbers are mean [95 % CI] over the Monte Carlo runs, differences are per \
         seed (common random numbers). Parts that fail at the thesis defaults are re-evaluated on \
         a condition sweep (`cond_*`: the same axis × one changed condition: vehicle time \
         constant, process noise Q, G_max, GNSS noise model, GNSS accuracy).\n\n",
    );
    md.push_str(
        "Verdicts: **holds** (every part at the defaults); **holds only when …** (under each listed \
         condition every part holds); **holds in part** (some parts at the defaults, no single \
         condition makes all hold); **does not hold**; **not evaluated** (a table is missing). \
         Thresholds were fixed before the sweeps ran.\n\n",
    );
    md.push_str("| claim | verdict |\n|---|---|\n");
    let mut sections = String::new();
    for c in &claims {
        let (verdict, section) = evaluate(c, &cache, tables_dir);
        let _ = writeln!(md, "| {} | {} |", c.number, verdict);
        sections.push_str(&section);
    }
    md.push('\n');
    md.push_str(&sections);
    md.push_str("\n## Reproduce\n\n");
    let mut sweeps: Vec<&str> = cache.keys().copied().collect();
    sweeps.sort_unstable();
    md.push_str("```sh\n");
    for s in sweeps {
        let _ = writeln!(md, "{}", command_of(s));
    }
    for sc in CALIBRATIONS {
        let _ = writeln!(md, "{}", calibrate_command(sc));
    }
    md.push_str("cargo run --release -p vdbench -- claims --tables results/tables --out results/CLAIMS.md\n```\n");
    Ok(md)
}

fn runs_text(t: &SweepTables) -> String {
    t.runs
        .map_or_else(String::new, |r| format!(", {r} runs per cell"))
}

/// Evaluates one claim; returns its verdict and its Markdown section.
fn evaluate(
    c: &Claim,
    cache: &BTreeMap<&str, Result<SweepTables, String>>,
    tables_dir: &Path,
) -> (Verdict, String) {
    let mut s = format!("\n## Claim {}\n\n> {}\n\n", c.number, c.statement);
    let _ = writeln!(s, "{}\n", c.note);
    let no_fixed: Vec<(String, String)> = Vec::new();
    let mut at_defaults: Vec<Result<Eval, String>> = Vec::new();
    for p in &c.parts {
        let r = match &cache[p.sweep] {
            Ok(t) => (p.rule)(&View {
                t,
                fixed: &no_fixed,
            }),
            Err(e) => Err(e.clone()),
        };
        at_defaults.push(r);
    }
    let mut body = String::new();
    let extra = c.extra.map(|f| f(tables_dir)).unwrap_or_default();
    for (p, r) in c.parts.iter().zip(&at_defaults) {
        let runs = cache[p.sweep].as_ref().map(runs_text).unwrap_or_default();
        let _ = writeln!(
            body,
            "**Part ({})** — rule: {}. Sweep `{}`{} (`{}`).",
            p.id,
            p.rule_text,
            p.sweep,
            runs,
            command_of(p.sweep)
        );
        match r {
            Ok(e) => {
                let _ = writeln!(
                    body,
                    "At the defaults: **{}**.\n",
                    if e.holds { "holds" } else { "does not hold" }
                );
                for line in &e.evidence {
                    let _ = writeln!(body, "* {line}");
                }
            }
            Err(why) => {
                let _ = writeln!(body, "Not evaluated: {why}.");
            }
        }
        body.push('\n');
    }
    body.push_str(&extra);
    if let Some(why) = at_defaults.iter().find_map(|r| r.as_ref().err()) {
        let v = Verdict::NotEvaluated(why.clone());
        let _ = write!(s, "**Verdict: {v}.**\n\n{body}");
        return (v, s);
    }
    let holds: Vec<bool> = at_defaults
        .iter()
        .map(|r| r.as_ref().is_ok_and(|e| e.holds))
        .collect();
    if holds.iter().all(|&h| h) {
        let v = Verdict::Holds;
        let _ = write!(s, "**Verdict: {v}.**\n\n{body}");
        return (v, s);
    }

    // Conditions: every part under every condition of its condition sweep.
    let mut labels: Vec<String> = Vec::new();
    let mut grid: Vec<Vec<Option<bool>>> = Vec::new(); // [part][label]
    let mut cond_notes = String::new();
    for p in &c.parts {
        if let Some(cs) = p.cond_sweep {
            match &cache[cs] {
                Ok(t) => {
                    let all = View {
                        t,
                        fixed: &no_fixed,
                    };
                    for l in all.values(CONDITION_COLUMN) {
                        if !labels.contains(&l) {
                            labels.push(l);
                        }
                    }
                }
                Err(e) => {
                    let _ = writeln!(cond_notes, "* condition sweep `{cs}` not available: {e}");
                }
            }
        }
        grid.push(Vec::new());
    }
    for (pi, p) in c.parts.iter().enumerate() {
        for l in &labels {
            let r = p
                .cond_sweep
                .and_then(|cs| cache[cs].as_ref().ok())
                .map(|t| {
                    let fixed = vec![(CONDITION_COLUMN.to_string(), l.clone())];
                    (p.rule)(&View { t, fixed: &fixed })
                });
            grid[pi].push(match r {
                Some(Ok(e)) => Some(e.holds),
                _ => None,
            });
        }
    }
    let rescuing: Vec<String> = labels
        .iter()
        .enumerate()
        .filter(|(_, l)| l.as_str() != DEFAULTS_LABEL)
        .filter(|(li, _)| {
            grid.iter()
                .all(|row| row.get(*li).copied().flatten() == Some(true))
        })
        .map(|(_, l)| l.clone())
        .collect();
    let held: Vec<String> = c
        .parts
        .iter()
        .zip(&holds)
        .filter(|(_, &h)| h)
        .map(|(p, _)| p.id.to_string())
        .collect();
    let v = if !rescuing.is_empty() {
        Verdict::HoldsOnlyWhen(rescuing)
    } else if !held.is_empty() {
        Verdict::HoldsInPart(held)
    } else {
        Verdict::DoesNotHold
    };
    let _ = write!(s, "**Verdict: {v}.**\n\n{body}");
    if !labels.is_empty() {
        let ids: Vec<String> = c.parts.iter().map(|p| format!("({})", p.id)).collect();
        let _ = writeln!(
            s,
            "Conditions (each part's rule on its `cond_*` sweep; ✓ holds, ✗ does not, – no data):\n"
        );
        let _ = writeln!(
            s,
            "| condition | {} |\n|---|{}",
            ids.join(" | "),
            "---|".repeat(ids.len())
        );
        for (li, l) in labels.iter().enumerate() {
            let marks: Vec<&str> = grid
                .iter()
                .map(|row| match row.get(li).copied().flatten() {
                    Some(true) => "✓",
                    Some(false) => "✗",
                    None => "–",
                })
                .collect();
            let _ = writeln!(s, "| {l} | {} |", marks.join(" | "));
        }
        s.push('\n');
    }
    s.push_str(&cond_notes);
    (v, s)
}

#[cfg(test)]
mod tests {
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
}
