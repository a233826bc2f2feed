//! The SPEC §6 files of `vdbench run`, written row by row while the run
//! streams (issue 11: memory does not grow with the run length). Each file
//! is a temp file renamed into place at the end ([`AtomicWriter`]), so a
//! file on disk is always complete; rows use the same formatting as the
//! whole-file functions of [`vdbench_sweep::files`], so the bytes are the same.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use vdbench_sim::SimEvent;
use vdbench_sweep::{AtomicWriter, RunSink};
use vdbench_types::{CascadeDiagnostics, Estimate, GnssFix, ImuSample, Trace, TruthSample};

use vdbench_sweep::files as output;

/// One file being written, with its row counter for thinning.
struct Stream {
    w: AtomicWriter,
    rows: u64,
}

impl Stream {
    fn create(path: &Path, header: &str) -> Result<Self> {
        let mut w =
            AtomicWriter::create(path).with_context(|| format!("creating {}", path.display()))?;
        w.write_all(header.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        Ok(Self { w, rows: 0 })
    }

    /// Whether this row is written under `--write-every n` (rows 0, n, 2n, …).
    fn due(&mut self, every: u64) -> bool {
        let due = self.rows.is_multiple_of(every);
        self.rows += 1;
        due
    }
}

/// One estimator's two files.
struct EstimateFiles {
    csv: Stream,
    tum: Stream,
    cascade_columns: bool,
}

/// Everything the plots need, kept only with `--plot`.
#[derive(Debug, Default)]
pub struct Collected {
    /// Truth at every sample time.
    pub truth: Vec<TruthSample>,
    /// Every fix.
    pub gnss: Vec<GnssFix>,
    /// Every IMU sample.
    pub imu: Vec<ImuSample>,
    /// `(name, estimates)` per estimator.
    pub estimates: Vec<(String, Trace)>,
}

/// The files of one run, as a [`RunSink`]. The first write error is kept
/// (with its file) and stops all further writing; [`RunFiles::commit`]
/// returns it.
pub struct RunFiles {
    every: u64,
    truth: Stream,
    truth_tum: Stream,
    gnss: Stream,
    imu: Stream,
    estimates: Vec<EstimateFiles>,
    collected: Option<Collected>,
    error: Option<anyhow::Error>,
    line: String,
}

impl RunFiles {
    /// Opens the files in `out_dir` (and `out_dir/estimates/`) for the
    /// estimators `names`; every `every`-th row of each file is written
    /// (1 = all). With `collect`, every sample is also kept for plotting.
    pub fn create(out_dir: &Path, names: &[String], every: u64, collect: bool) -> Result<Self> {
        let est_dir = out_dir.join("estimates");
        std::fs::create_dir_all(&est_dir)
            .with_context(|| format!("creating output directory {}", est_dir.display()))?;
        let header = |h: &str| format!("{h}\n");
        let mut estimates = Vec::with_capacity(names.len());
        for name in names {
            let cascade_columns = name == "cascade";
            estimates.push(EstimateFiles {
                csv: Stream::create(
                    &est_dir.join(format!("{name}.csv")),
                    &output::estimates_header(cascade_columns),
                )?,
                tum: Stream::create(
                    &est_dir.join(format!("{name}.tum")),
                    &header(output::TUM_HEADER),
                )?,
                cascade_columns,
            });
        }
        Ok(Self {
            every: every.max(1),
            truth: Stream::create(&out_dir.join("truth.csv"), &header(output::TRUTH_HEADER))?,
            truth_tum: Stream::create(&out_dir.join("truth.tum"), &header(output::TUM_HEADER))?,
            gnss: Stream::create(&out_dir.join("gnss.csv"), &header(output::GNSS_HEADER))?,
            imu: Stream::create(&out_dir.join("imu.csv"), &header(output::IMU_HEADER))?,
            estimates,
            collected: collect.then(|| Collected {
                estimates: names
                    .iter()
                    .map(|n| (n.clone(), Trace::default()))
                    .collect(),
                ..Collected::default()
            }),
            error: None,
            line: String::with_capacity(512),
        })
    }

    /// Writes `self.line` to `stream`, keeping the first error.
    fn put(line: &mut String, stream: &mut Stream, error: &mut Option<anyhow::Error>) {
        if error.is_none() {
            if let Err(e) = stream.w.write_all(line.as_bytes()) {
                *error = Some(
                    anyhow::Error::new(e).context(format!("writing {}", stream.w.path().display())),
                );
            }
        }
        line.clear();
    }

    /// Renames every complete file into place and returns their paths and
    /// what was collected for plotting; the first write error instead, if any.
    pub fn commit(self) -> Result<(Vec<PathBuf>, Option<Collected>)> {
        if let Some(e) = self.error {
            return Err(e);
        }
        let mut streams = vec![self.truth, self.gnss, self.imu, self.truth_tum];
        for f in self.estimates {
            streams.push(f.csv);
            streams.push(f.tum);
        }
        let mut paths = Vec::with_capacity(streams.len());
        for s in streams {
            let path = s.w.path().to_path_buf();
            s.w.commit()
                .with_context(|| format!("writing {}", path.display()))?;
            paths.push(path);
        }
        Ok((paths, self.collected))
    }
}

impl RunSink for RunFiles {
    fn on_event(&mut self, event: &SimEvent) {
        let t = &event.truth;
        if let Some(c) = &mut self.collected {
            c.truth.push(*t);
            c.gnss.extend(event.gnss);
            c.imu.extend(event.imu);
        }
        if self.error.is_some() {
            return;
        }
        let every = self.every;
        if self.truth.due(every) {
            output::truth_row(&mut self.line, t);
            Self::put(&mut self.line, &mut self.truth, &mut self.error);
            output::tum_row(&mut self.line, t.t_s, t.x_m, t.y_m, t.psi_rad);
            Self::put(&mut self.line, &mut self.truth_tum, &mut self.error);
        }
        if let Some(g) = &event.gnss {
            if self.gnss.due(every) {
                output::gnss_row(&mut self.line, g);
                Self::put(&mut self.line, &mut self.gnss, &mut self.error);
            }
        }
        if let Some(m) = &event.imu {
            if self.imu.due(every) {
                output::imu_row(&mut self.line, m);
                Self::put(&mut self.line, &mut self.imu, &mut self.error);
            }
        }
    }

    fn on_estimate(&mut self, estimator: usize, e: &Estimate, diag: Option<&CascadeDiagnostics>) {
        if let Some(c) = &mut self.collected {
            if let Some((_, v)) = c.estimates.get_mut(estimator) {
                v.push(e, diag);
            }
        }
        let every = self.every;
        let Some(f) = self.estimates.get_mut(estimator) else {
            return;
        };
        if self.error.is_some() || !f.csv.due(every) {
            return;
        }
        output::estimate_row(&mut self.line, e, diag, f.cascade_columns);
        Self::put(&mut self.line, &mut f.csv, &mut self.error);
        output::tum_row(&mut self.line, e.t_s, e.x_m, e.y_m, e.psi_rad);
        Self::put(&mut self.line, &mut f.tum, &mut self.error);
    }
}

/// Exit 0 means every number is finite (issue 11): a diverged estimator,
/// or a scored metric that came out NaN, fails the run after its files
/// and table were written. A metric whose input the estimator never gave
/// (a left-out column of an external estimator: docs/PROTOCOL.md) is null,
/// not a failure; a failed estimator is reported by its own error.
pub fn check_finite(run: &vdbench_sweep::StreamedRun) -> Result<()> {
    let mut problems: Vec<String> = run.diverged.iter().map(ToString::to_string).collect();
    if !run.result.gnss_rmse_m.is_finite() {
        problems.push(format!(
            "GNSS RMSE is {} (no fix after the warm-up)",
            run.result.gnss_rmse_m
        ));
    }
    for (i, (name, m)) in run.result.per_estimator.iter().enumerate() {
        if run.diverged.iter().any(|d| &d.estimator == name) || run.result.failed(name) {
            continue;
        }
        let absent = run
            .lanes
            .get(i)
            .map_or(&[][..], |l| l.not_estimated.as_slice());
        let bad: Vec<&str> = CORE_METRICS
            .iter()
            .copied()
            .filter(|k| !absent.contains(k) && !m.get(k).is_some_and(f64::is_finite))
            .collect();
        if !bad.is_empty() {
            problems.push(format!("estimator {name}: {} not finite", bad.join(", ")));
        }
    }
    if problems.is_empty() {
        Ok(())
    } else {
        anyhow::bail!("the run is not all finite:\n  {}", problems.join("\n  "))
    }
}

/// The metrics every estimator has on every valid scenario (the others are
/// per estimator or need a steady-state window).
pub const CORE_METRICS: [&str; 6] = [
    "pos_rmse_m",
    "vel_rmse_mps",
    "heading_rmse_deg",
    "yaw_rate_rmse_dps",
    "nees_pos",
    "nees_vel",
];
