//! `vdbench replay --mcap OUT.mcap`: the first seed of a replay as a
//! Foxglove-viewable MCAP file (`vdbench_rosbag::export`), written
//! atomically.

use std::path::{Path, PathBuf};

use anyhow::Context;
use vdbench_rosbag::export::ExportFile;

use super::Experiment;

/// Writes the first seed of a replay to `path`: the reference at the IMU
/// times, the degraded GNSS, the front end's IMU and every estimate, merged
/// in time order (at equal times: reference, GNSS, IMU, estimates), with
/// times `t0 + t` (the log's absolute clock).
pub fn write_mcap(path: &Path, ex: &Experiment) -> anyhow::Result<PathBuf> {
    let run = &ex.runs[0];
    let traces = run.traces.as_deref().unwrap_or(&[]);
    let names: Vec<String> = traces.iter().map(|(n, _)| n.clone()).collect();
    let mut file = ExportFile::create(path, &names, ex.first.t0_s)?;
    // A fix without its own σ: the σ the estimators assume.
    file.with(|x| {
        x.set_gnss_sigma_m(ex.assumed.noise.gnss_sigma_m);
        Ok(())
    });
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
            _ => x.estimate(k, &traces[k].1[i], traces[k].1.diagnostics_of(i)),
        });
    }
    file.commit()
        .with_context(|| format!("writing the MCAP export {}", path.display()))
}
