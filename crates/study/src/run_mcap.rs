//! `vdbench run --mcap OUT.mcap`: a simulated run as a Foxglove-viewable
//! MCAP file (`vdbench_rosbag::export`), fed as a streamed
//! [`RunSink`] beside the run's CSV files (`sweep::stream::Tee`) and
//! written atomically. The replay's export is [`crate::replay::mcap`].

// The errors are vdbench_rosbag's, as large as that crate allows them.
#![allow(clippy::result_large_err)]

use std::path::{Path, PathBuf};

use vdbench_rosbag::export::ExportFile;
use vdbench_rosbag::RosbagError;
use vdbench_sim::SimEvent;
use vdbench_sweep::{RunSink, Scored};
use vdbench_types::{CascadeDiagnostics, Estimate};

/// The export of a simulated run, as a [`RunSink`] (constant memory: the
/// MCAP writer compresses and flushes chunk by chunk).
pub struct McapSink {
    file: ExportFile,
}

impl McapSink {
    /// Starts `path` for the estimators `names` (times from 0); a fix
    /// without its own σ is written with `gnss_sigma_m` (the scenario's).
    pub fn create(path: &Path, names: &[String], gnss_sigma_m: f64) -> Result<Self, RosbagError> {
        let mut file = ExportFile::create(path, names, 0.0)?;
        file.with(|x| {
            x.set_gnss_sigma_m(gnss_sigma_m);
            Ok(())
        });
        Ok(Self { file })
    }

    /// Finishes the file and renames it into place.
    pub fn commit(self) -> Result<PathBuf, RosbagError> {
        self.file.commit()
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

    fn on_estimate(&mut self, estimator: usize, e: &Estimate, diag: Option<&CascadeDiagnostics>) {
        self.file.with(|x| x.estimate(estimator, e, diag));
    }

    fn on_scored_estimate(&mut self, estimator: usize, s: Scored<'_>) {
        self.file
            .with(|x| x.estimate_against(estimator, s.estimate, s.diagnostics, s.truth));
    }
}
