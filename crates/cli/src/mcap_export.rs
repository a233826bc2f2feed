//! `--mcap OUT.mcap` of `vdbench run` and `vdbench replay`: the run as a
//! Foxglove-viewable MCAP file (`vdbench_rosbag::export`). `run` streams it
//! while the run streams ([`McapSink`], beside the CSV files through
//! [`Tee`]); `replay` writes the first seed after the experiment
//! ([`write_replay`]). Written atomically (temp file + rename).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use vdbench_rosbag::export::ExportFile;
use vdbench_sim::SimEvent;
use vdbench_study::replay::Experiment;
use vdbench_sweep::RunSink;
use vdbench_types::Estimate;

/// Two sinks fed the same samples (the CSV files and the MCAP export).
pub struct Tee<'a> {
    first: &'a mut dyn RunSink,
    second: Option<&'a mut McapSink>,
}

impl<'a> Tee<'a> {
    /// `first`, and `second` when there is one.
    pub fn new(first: &'a mut dyn RunSink, second: Option<&'a mut McapSink>) -> Self {
        Self { first, second }
    }
}

impl RunSink for Tee<'_> {
    fn on_event(&mut self, event: &SimEvent) {
        self.first.on_event(event);
        if let Some(s) = self.second.as_mut() {
            s.on_event(event);
        }
    }

    fn on_estimate(&mut self, estimator: usize, e: &Estimate) {
        self.first.on_estimate(estimator, e);
        if let Some(s) = self.second.as_mut() {
            s.on_estimate(estimator, e);
        }
    }
}

/// The export of a simulated run, as a [`RunSink`] (constant memory: the
/// MCAP writer compresses and flushes chunk by chunk).
pub struct McapSink {
    file: ExportFile,
}

impl McapSink {
    /// Starts `path` for the estimators `names` (times from 0).
    pub fn create(path: &Path, names: &[String]) -> Result<Self> {
        let file = ExportFile::create(path, names, 0.0)?;
        Ok(Self { file })
    }

    /// Finishes the file and renames it into place.
    pub fn commit(self) -> Result<PathBuf> {
        Ok(self.file.commit()?)
    }
}

impl RunSink for McapSink {
    fn on_event(&mut self, event: &SimEvent) {
        self.file.with(|x| {
            x.truth(&event.truth)?;
            if let Some(g) = &event.gnss {
                x.gnss(g)?;
            }
            if let Some(m) = &event.imu {
                x.imu(m)?;
            }
            Ok(())
        });
    }

    fn on_estimate(&mut self, estimator: usize, e: &Estimate) {
        self.file.with(|x| x.estimate(estimator, e));
    }
}

/// Writes the first seed of a replay to `path`: the reference at the IMU
/// times, the degraded GNSS, the front end's IMU and every estimate, merged
/// in time order (at equal times: reference, GNSS, IMU, estimates), with
/// times `t0 + t` (the log's absolute clock).
pub fn write_replay(path: &Path, ex: &Experiment) -> Result<PathBuf> {
    let run = &ex.runs[0];
    let traces = run.traces.as_deref().unwrap_or(&[]);
    let names: Vec<String> = traces.iter().map(|(n, _)| n.clone()).collect();
    let mut file = ExportFile::create(path, &names, ex.first.t0_s)?;
    // (time, kind, estimator, index): kind 0 reference, 1 GNSS, 2 IMU, 3 estimate.
    let mut events: Vec<(f64, u8, usize, usize)> = Vec::new();
    events.extend(
        ex.reference_at_imu
            .iter()
            .enumerate()
            .map(|(i, s)| (s.t_s, 0, 0, i)),
    );
    events.extend(run.gnss.iter().enumerate().map(|(i, g)| (g.t_s, 1, 0, i)));
    events.extend(
        ex.first
            .imu
            .iter()
            .enumerate()
            .map(|(i, m)| (m.t_s, 2, 0, i)),
    );
    for (k, (_, est)) in traces.iter().enumerate() {
        events.extend(est.iter().enumerate().map(|(i, e)| (e.t_s, 3, k, i)));
    }
    events.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    for (_, kind, k, i) in events {
        file.with(|x| match kind {
            0 => x.truth(&ex.reference_at_imu[i]),
            1 => x.gnss(&run.gnss[i]),
            2 => x.imu(&ex.first.imu[i]),
            _ => x.estimate(k, &traces[k].1[i]),
        });
    }
    file.commit()
        .with_context(|| format!("writing the MCAP export {}", path.display()))
}
