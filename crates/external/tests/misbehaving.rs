//! The external protocol against well- and ill-behaved processes: a correct
//! one reproduces the same filter run in-process bit for bit; one that cannot
//! start, crashes, hangs, prints garbage, too few rows, too many rows, rows at
//! the wrong time or non-finite values fails the run with a message naming
//! the estimator, the seed, the stdout line and the tail of its stderr.

use std::time::Instant;
use vdbench_estimator::{CustomEstimator, Estimator, EstimatorConfig};
use vdbench_external::ExternalSpec;
use vdbench_sweep::pipeline::{run_once, score_estimators, PipelineError, RunSpec};
use vdbench_sweep::MetricsConfig;
use vdbench_types::{Estimate, GnssFix, ImuSample};

/// Python that reads the header, then answers every IMU line with the last
/// fix's position, the AHRS heading, zero velocity and the gyro rate; `t_s`
/// alone before the first fix. `{BODY}` is replaced to misbehave.
const HOLD_LAST_FIX: &str = r#"
import sys
for line in sys.stdin:
    if line.strip() == "end_header":
        break
out = sys.stdout
out.write("t_s,x_m,y_m,psi_rad,u_mps,v_mps,r_radps\n")
fix = None
n = 0
for line in sys.stdin:
    f = line.rstrip("\n").split(",")
    if f[0] == "g":
        fix = (float(f[2]), float(f[3]))
    elif f[0] == "i":
        n += 1
        {BODY}
        if fix is None:
            out.write(f[1] + "\n")
        else:
            out.write("%r,%r,%r,%r,0.0,0.0,%r\n" % (float(f[1]), fix[0], fix[1], float(f[2]), float(f[3])))
"#;

/// The same filter in Rust.
#[derive(Default)]
struct HoldLastFix {
    fix: Option<(f64, f64)>,
    fresh: bool,
}

impl Estimator for HoldLastFix {
    fn name(&self) -> &str {
        "hold"
    }
    fn on_gnss(&mut self, fix: &GnssFix) {
        self.fix = Some((fix.x_m, fix.y_m));
        self.fresh = true;
    }
    fn on_imu(&mut self, imu: &ImuSample) -> Option<Estimate> {
        let (x, y) = self.fix?;
        let mut e = Estimate::nan(imu.t_s);
        (e.x_m, e.y_m, e.psi_rad, e.u_mps, e.v_mps, e.r_radps) =
            (x, y, imu.psi_rad, 0.0, 0.0, imu.r_radps);
        e.fresh_gnss = std::mem::take(&mut self.fresh);
        Some(e)
    }
}

fn python(body: &str) -> Vec<String> {
    vec![
        "python3".into(),
        "-c".into(),
        HOLD_LAST_FIX.replace("{BODY}", body),
    ]
}

fn spec_with(command: Vec<String>, timeout_s: f64) -> RunSpec {
    let mut scenario = vdbench_sim::presets::straight();
    scenario.sim.duration_s = 5.0;
    let mut ext = ExternalSpec::new("my-kf", command);
    ext.timeout_s = timeout_s;
    RunSpec::matched(
        scenario,
        vec![EstimatorConfig::Custom(CustomEstimator::new("my-kf", ext))],
        MetricsConfig::default(),
    )
}

/// The failure message of a run that must fail.
fn failure(command: Vec<String>, timeout_s: f64, seed: u64) -> String {
    match run_once(&spec_with(command, timeout_s), seed) {
        Err(e @ PipelineError::EstimatorFailed { .. }) => e.to_string(),
        other => panic!("expected an estimator failure, got {other:?}"),
    }
}

fn assert_contains(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "`{p}` missing from:\n{msg}");
    }
}

#[test]
fn a_correct_process_reproduces_the_in_process_filter_bit_for_bit() {
    let spec = spec_with(python(""), 30.0);
    let external = run_once(&spec, 3).expect("the run succeeds");
    let sim = vdbench_sim::simulate(&spec.scenario, 3).expect("simulates");
    let mut hold = HoldLastFix::default();
    let internal = score_estimators(
        &sim.truth,
        &sim.gnss,
        &sim.imu,
        &mut [&mut hold as &mut dyn Estimator],
        &spec.metrics,
    )
    .expect("scores");
    let (a, b) = (&external.per_estimator[0].1, &internal.per_estimator[0].1);
    assert!(a.pos_rmse_m.is_finite() && a.pos_rmse_m > 0.0);
    // fresh_gnss is derived by vdbench for a process that does not print it.
    assert!(a.dr_rmse_m.is_finite());
    for ((name, x), (_, y)) in a.iter().zip(b.iter()) {
        assert!(
            x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
            "{name}: external {x} vs in-process {y}"
        );
    }
}

#[test]
fn a_program_that_cannot_start() {
    let msg = failure(vec!["/no/such/estimator-binary".into()], 5.0, 4);
    assert_contains(
        &msg,
        &["my-kf", "seed 4", "cannot start", "estimator-binary"],
    );
}

#[test]
fn a_crash_reports_the_exit_status_and_stderr() {
    let body = "if n == 20:\n            sys.stderr.write('Traceback: boom at sample 20\\n'); out.flush(); sys.exit(3)";
    let msg = failure(python(body), 30.0, 5);
    assert_contains(
        &msg,
        &["my-kf", "seed 5", "exit status: 3", "boom at sample 20"],
    );
}

#[test]
fn a_hang_is_killed_at_the_timeout() {
    let t0 = Instant::now();
    let body = "if n == 10:\n            import time; time.sleep(60)";
    let msg = failure(python(body), 1.0, 6);
    assert!(t0.elapsed().as_secs_f64() < 20.0, "killed promptly");
    assert_contains(&msg, &["my-kf", "seed 6", "timeout of 1 s"]);
}

#[test]
fn garbage_names_the_stdout_line() {
    let body = "if n == 7:\n            out.write('hello,world\\n')";
    let msg = failure(python(body), 30.0, 7);
    // Line 1 is the header, rows start at line 2: 6 good rows, then garbage.
    assert_contains(&msg, &["my-kf", "seed 7", "stdout line 8", "hello,world"]);
}

#[test]
fn a_bad_header_is_line_1() {
    let cmd = vec![
        "sh".into(),
        "-c".into(),
        "echo 'time,x,y'; cat >/dev/null".into(),
    ];
    let msg = failure(cmd, 30.0, 8);
    assert_contains(&msg, &["seed 8", "stdout line 1", "unknown column `time`"]);
}

#[test]
fn short_output_is_too_few_rows() {
    let body = "if n > 30:\n            continue";
    let msg = failure(python(body), 30.0, 9);
    assert_contains(
        &msg,
        &[
            "seed 9",
            "too few estimate rows",
            "30 rows for 101 IMU samples",
        ],
    );
}

#[test]
fn extra_rows_are_too_many() {
    let body = "if n == 3:\n            out.write(f[1] + '\\n')";
    let msg = failure(python(body), 30.0, 10);
    assert_contains(&msg, &["too many estimate rows", "102 rows for 101"]);
}

#[test]
fn a_row_at_the_wrong_time() {
    let body = "if n == 5:\n            f[1] = '123.0'";
    let msg = failure(python(body), 30.0, 11);
    assert_contains(&msg, &["stdout line 6", "t_s = 123", "IMU sample 5"]);
}

#[test]
fn non_finite_values_are_refused() {
    let body = "if n == 12 and fix is not None:\n            fix = (float('inf'), fix[1])";
    let msg = failure(python(body), 30.0, 12);
    assert_contains(&msg, &["seed 12", "not finite", "x_m", "inf"]);
}

#[test]
fn a_failed_run_leaves_the_next_one_intact() {
    // The same spec fails for one seed and succeeds for another: nothing of
    // the failed process leaks into a later run.
    let body = "if n == 10 and '\\nseed=13' in HEADER:\n            sys.exit(1)";
    let script = python(body);
    let mut script_text = script[2].clone();
    script_text = script_text.replacen(
        "for line in sys.stdin:\n    if line.strip() == \"end_header\":\n        break",
        "HEADER = ''\nfor line in sys.stdin:\n    HEADER += line\n    if line.strip() == \"end_header\":\n        break",
        1,
    );
    let cmd = vec!["python3".into(), "-c".into(), script_text];
    let spec = spec_with(cmd, 30.0);
    assert!(run_once(&spec, 13).is_err());
    let ok = run_once(&spec, 14).expect("seed 14 runs");
    let good = run_once(&spec_with(python(""), 30.0), 14).expect("runs");
    assert_eq!(
        ok.per_estimator[0].1.pos_rmse_m.to_bits(),
        good.per_estimator[0].1.pos_rmse_m.to_bits()
    );
}
