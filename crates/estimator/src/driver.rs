//! Feeds time-ordered GNSS and IMU streams to any [`Estimator`].
//!
//! The merge rule (the [`Estimator`] contract): before each IMU sample, every
//! fix with `t ≤` that sample's time is delivered, so a fix that shares a
//! timestamp with an IMU sample enters that sample's iteration. Rows repeating
//! the previous row's timestamp of the same stream are dropped (real logs
//! repeat rows; a repeated IMU row would make dt = 0) and counted. Both
//! streams are checked *before* anything is delivered: a time going backwards
//! or a non-finite time is an error and the estimator sees nothing.

use crate::{CascadeDiagnostics, Estimate, Estimator, GnssFix, ImuSample};

/// What [`run_streams`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StreamReport {
    /// IMU samples delivered (`on_imu` calls).
    pub iterations: usize,
    /// Estimates forwarded to the sink (online ones plus those of `finish`).
    pub estimates: usize,
    /// GNSS rows dropped for repeating the previous row's timestamp.
    pub dropped_repeated_gnss: usize,
    /// IMU rows dropped for repeating the previous row's timestamp.
    pub dropped_repeated_imu: usize,
}

/// A stream that cannot be replayed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StreamError {
    /// Row `index` of `stream` (`"gnss"` or `"imu"`) is earlier than the row before it.
    #[error("{stream} row {index}: time goes backwards ({t_s} s after {t_prev_s} s)")]
    NotMonotonic {
        /// `"gnss"` or `"imu"`.
        stream: &'static str,
        /// Index of the offending row.
        index: usize,
        /// Time of the previous row \[s\].
        t_prev_s: f64,
        /// Time of the offending row \[s\].
        t_s: f64,
    },
    /// Row `index` of `stream` has a NaN or infinite time.
    #[error("{stream} row {index}: time is not finite ({t_s})")]
    NonFiniteTime {
        /// `"gnss"` or `"imu"`.
        stream: &'static str,
        /// Index of the offending row.
        index: usize,
        /// The offending time.
        t_s: f64,
    },
}

/// Checks one stream's times: finite and non-decreasing.
fn check_times(stream: &'static str, times: impl Iterator<Item = f64>) -> Result<(), StreamError> {
    let mut prev = f64::NEG_INFINITY;
    for (index, t_s) in times.enumerate() {
        if !t_s.is_finite() {
            return Err(StreamError::NonFiniteTime { stream, index, t_s });
        }
        if t_s < prev {
            return Err(StreamError::NotMonotonic {
                stream,
                index,
                t_prev_s: prev,
                t_s,
            });
        }
        prev = t_s;
    }
    Ok(())
}

/// Replays `gnss` and `imu` through `est` in time order, passing every
/// estimate to `sink`; calls [`Estimator::finish`] at the end and forwards its
/// estimates too. Fixes later than the last IMU sample are delivered before
/// `finish` (they cannot start an iteration). Allocation free apart from what
/// `finish` returns.
pub fn run_streams(
    est: &mut dyn Estimator,
    gnss: &[GnssFix],
    imu: &[ImuSample],
    sink: &mut dyn FnMut(&Estimate),
) -> Result<StreamReport, StreamError> {
    run_streams_diagnosed(est, gnss, imu, &mut |e, _| sink(e))
}

/// [`run_streams`] passing every estimate's diagnostics beside it
/// ([`Estimator::diagnostics`], [`Estimator::take_finish_diagnostics`]).
pub fn run_streams_diagnosed(
    est: &mut dyn Estimator,
    gnss: &[GnssFix],
    imu: &[ImuSample],
    sink: &mut dyn FnMut(&Estimate, Option<&CascadeDiagnostics>),
) -> Result<StreamReport, StreamError> {
    check_times("gnss", gnss.iter().map(|f| f.t_s))?;
    check_times("imu", imu.iter().map(|s| s.t_s))?;
    let mut report = StreamReport::default();
    let mut g = 0;
    let mut last_gnss_t = f64::NAN;
    let mut deliver_gnss = |est: &mut dyn Estimator, fix: &GnssFix, report: &mut StreamReport| {
        if fix.t_s == last_gnss_t {
            report.dropped_repeated_gnss += 1;
        } else {
            last_gnss_t = fix.t_s;
            est.on_gnss(fix);
        }
    };
    let mut last_imu_t = f64::NAN;
    for sample in imu {
        if sample.t_s == last_imu_t {
            report.dropped_repeated_imu += 1;
            continue;
        }
        last_imu_t = sample.t_s;
        while g < gnss.len() && gnss[g].t_s <= sample.t_s {
            deliver_gnss(est, &gnss[g], &mut report);
            g += 1;
        }
        report.iterations += 1;
        if let Some(e) = est.on_imu(sample) {
            sink(&e, est.diagnostics());
            report.estimates += 1;
        }
    }
    for fix in &gnss[g..] {
        deliver_gnss(est, fix, &mut report);
    }
    let finished = est.finish();
    let diags = est.take_finish_diagnostics();
    for (i, e) in finished.iter().enumerate() {
        sink(e, diags.get(i));
        report.estimates += 1;
    }
    Ok(report)
}

/// A sample of a level IMU at rest facing map x (zero heading, yaw rate and
/// specific force): what the crate's tests feed where only the fixes matter.
#[cfg(test)]
pub(crate) fn still_imu(t_s: f64) -> ImuSample {
    ImuSample {
        t_s,
        psi_rad: 0.0,
        r_radps: 0.0,
        ax_mps2: 0.0,
        ay_mps2: 0.0,
        imu3d: None,
    }
}

/// Checks estimate `e` of iteration `k` of a stream without an AHRS heading
/// (ψ NaN): the filter starts at ψ = 0 with variance π² (the heading
/// unknown) and its state stays finite.
#[cfg(test)]
pub(crate) fn assert_nan_heading_estimate(k: usize, e: &Estimate) {
    if k == 0 {
        assert_eq!(e.psi_rad, 0.0);
        approx::assert_relative_eq!(e.psi_var, std::f64::consts::PI * std::f64::consts::PI);
    }
    for v in [
        e.x_m,
        e.y_m,
        e.psi_rad,
        e.u_mps,
        e.v_mps,
        e.ax_mps2,
        e.psi_var,
        e.vel_cov[1][1],
    ] {
        assert!(v.is_finite(), "k = {k}: {e:?}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Records the order of calls; emits an estimate per IMU sample after the
    /// first fix, and two more from `finish`.
    #[derive(Default)]
    struct Recorder {
        log: Vec<(char, f64)>,
        seen_fix: bool,
    }

    impl Estimator for Recorder {
        fn name(&self) -> &str {
            "recorder"
        }
        fn on_gnss(&mut self, fix: &GnssFix) {
            self.log.push(('g', fix.t_s));
            self.seen_fix = true;
        }
        fn on_imu(&mut self, imu: &ImuSample) -> Option<Estimate> {
            self.log.push(('i', imu.t_s));
            self.seen_fix.then(|| Estimate::nan(imu.t_s))
        }
        fn finish(&mut self) -> Vec<Estimate> {
            self.log.push(('f', f64::NAN));
            vec![Estimate::nan(100.0), Estimate::nan(101.0)]
        }
    }

    fn fix(t_s: f64) -> GnssFix {
        GnssFix {
            t_s,
            x_m: 0.0,
            y_m: 0.0,
            vel_enu_mps: None,
            sigma_m: None,
        }
    }

    use super::still_imu as imu;

    fn run(
        gnss: &[GnssFix],
        imus: &[ImuSample],
    ) -> (Recorder, Vec<f64>, Result<StreamReport, StreamError>) {
        let mut rec = Recorder::default();
        let mut out = Vec::new();
        let r = run_streams(&mut rec, gnss, imus, &mut |e| out.push(e.t_s));
        (rec, out, r)
    }

    #[test]
    fn merges_fixes_before_samples_at_or_after_them() {
        let gnss = [fix(0.0), fix(0.12), fix(0.2), fix(0.5)];
        let imus = [imu(0.0), imu(0.1), imu(0.2), imu(0.3)];
        let (rec, out, r) = run(&gnss, &imus);
        let order: Vec<(char, f64)> = rec.log.iter().filter(|(c, _)| *c != 'f').copied().collect();
        assert_eq!(
            order,
            vec![
                ('g', 0.0),
                ('i', 0.0),
                ('i', 0.1),
                ('g', 0.12),
                ('g', 0.2),
                ('i', 0.2),
                ('i', 0.3),
                ('g', 0.5), // after the last sample, before finish
            ]
        );
        assert_eq!(rec.log.last().unwrap().0, 'f');
        assert_eq!(
            out,
            vec![0.0, 0.1, 0.2, 0.3, 100.0, 101.0],
            "finish's estimates forwarded"
        );
        assert_eq!(
            r.unwrap(),
            StreamReport {
                iterations: 4,
                estimates: 6,
                dropped_repeated_gnss: 0,
                dropped_repeated_imu: 0
            }
        );
    }

    #[test]
    fn repeated_rows_are_dropped_and_counted() {
        let gnss = [fix(0.0), fix(0.0), fix(1.0), fix(1.0), fix(1.0)];
        let imus = [imu(0.0), imu(0.5), imu(0.5), imu(1.0)];
        let (rec, _, r) = run(&gnss, &imus);
        let r = r.unwrap();
        assert_eq!(r.dropped_repeated_gnss, 3);
        assert_eq!(r.dropped_repeated_imu, 1);
        assert_eq!(r.iterations, 3);
        assert_eq!(rec.log.iter().filter(|(c, _)| *c == 'g').count(), 2);
        assert_eq!(rec.log.iter().filter(|(c, _)| *c == 'i').count(), 3);
    }

    #[test]
    fn time_going_backwards_is_an_error_before_any_delivery() {
        let (rec, out, r) = run(&[fix(0.0), fix(2.0), fix(1.5)], &[imu(0.0)]);
        assert_eq!(
            r.unwrap_err(),
            StreamError::NotMonotonic {
                stream: "gnss",
                index: 2,
                t_prev_s: 2.0,
                t_s: 1.5
            }
        );
        assert!(rec.log.is_empty() && out.is_empty());
        let (_, _, r) = run(&[fix(0.0)], &[imu(0.0), imu(0.1), imu(0.05)]);
        assert_eq!(
            r.unwrap_err(),
            StreamError::NotMonotonic {
                stream: "imu",
                index: 2,
                t_prev_s: 0.1,
                t_s: 0.05
            }
        );
    }

    #[test]
    fn non_finite_times_are_errors() {
        let (_, _, r) = run(&[fix(0.0), fix(f64::NAN)], &[imu(0.0)]);
        assert!(matches!(
            r.unwrap_err(),
            StreamError::NonFiniteTime { stream: "gnss", index: 1, t_s } if t_s.is_nan()
        ));
        let (rec, _, r) = run(&[fix(0.0)], &[imu(f64::INFINITY)]);
        assert_eq!(
            r.unwrap_err(),
            StreamError::NonFiniteTime {
                stream: "imu",
                index: 0,
                t_s: f64::INFINITY
            }
        );
        assert!(rec.log.is_empty());
        let msg = StreamError::NotMonotonic {
            stream: "imu",
            index: 3,
            t_prev_s: 1.0,
            t_s: 0.5,
        }
        .to_string();
        assert!(msg.contains("imu row 3") && msg.contains("0.5"), "{msg}");
    }

    #[test]
    fn empty_streams_still_finish() {
        let (rec, out, r) = run(&[], &[]);
        assert_eq!(rec.log.len(), 1);
        assert_eq!(rec.log[0].0, 'f');
        assert_eq!(out.len(), 2);
        assert_eq!(
            r.unwrap(),
            StreamReport {
                iterations: 0,
                estimates: 2,
                ..Default::default()
            }
        );
    }
}
