//! A run as an MCAP file Foxglove opens (`vdbench run|replay --mcap
//! OUT.mcap`): JSON messages on JSON-schema channels, the poses as
//! `foxglove.PoseInFrame` (the 3D panel draws them in frame `map`, ENU),
//! everything else as flat numeric fields the Plot panel plots directly.
//!
//! | topic | schema | fields |
//! |---|---|---|
//! | `/truth/pose` | `foxglove.PoseInFrame` | truth (or the replay's reference) |
//! | `/truth/state` | `vdbench.State` | `x_m, y_m, psi_rad, psi_deg, u_mps, v_mps, r_radps, r_dps, speed_mps` |
//! | `/gnss/pose` | `foxglove.PoseInFrame` | each fix the estimators saw (identity orientation) |
//! | `/gnss/fix` | `vdbench.GnssFix` | `x_m, y_m, sigma_m` (null: none) |
//! | `/imu` | `vdbench.Imu` | `ax_mps2, ay_mps2, r_radps, r_dps, psi_rad` |
//! | `/estimators/<name>/pose` | `foxglove.PoseInFrame` | the estimate |
//! | `/estimators/<name>/state` | `vdbench.State` | as the truth, plus `fresh_gnss` |
//! | `/estimators/<name>/covariance` | `vdbench.Covariance` | `pos_cov_m2` (2×2), `sigma_x_m, sigma_y_m, vel_cov_m2ps2`, `sigma_u_mps, sigma_v_mps, sigma_psi_deg, sigma_r_dps` |
//! | `/estimators/<name>/error` | `vdbench.Error` | against the truth at the same time: `pos_m, x_m, y_m, u_mps, v_mps, psi_deg, r_dps`, NEES `nees_pos` |
//! | `/estimators/<name>/diagnostics` | `vdbench.CascadeDiagnostics` | the cascade's `v_fd_mps, v_tr_mps, z_v_mps, var_v, gain_gnss, gain_imu, body_pos_m, body_state, body_var` |
//!
//! A channel is created at its first message: a topic without data (the
//! diagnostics of an estimator that has none) is not in the file. The error
//! of every estimate is against the truth at its own time, also for an
//! estimator that answers after the streams (`ins-rts`, an external
//! process). `/gnss/fix.sigma_m` is the fix's own σ, else the σ the
//! estimators assume.
//!
//! Log and header times are `t0 + t` in nanoseconds (t0 = 0 for a
//! simulated run, the log's absolute start for a replay). NaN is written
//! as `null` (JSON has no NaN; the Plot panel leaves a gap).

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};
use vdbench_types::portable;

use mcap::records::MessageHeader;
use serde_json::{json, Value};
use vdbench_types::{CascadeDiagnostics, Estimate, GnssFix, ImuSample, TruthSample};

use crate::RosbagError;

/// Schema names of the channels.
pub mod schema_name {
    /// Foxglove's pose with a frame and time.
    pub const POSE_IN_FRAME: &str = "foxglove.PoseInFrame";
    /// A planar state (truth or estimate).
    pub const STATE: &str = "vdbench.State";
    /// A GNSS fix in the map frame.
    pub const GNSS_FIX: &str = "vdbench.GnssFix";
    /// A planar IMU sample.
    pub const IMU: &str = "vdbench.Imu";
    /// An estimator's covariance.
    pub const COVARIANCE: &str = "vdbench.Covariance";
    /// An estimate's error against the truth.
    pub const ERROR: &str = "vdbench.Error";
    /// The cascade's diagnostics.
    pub const CASCADE_DIAGNOSTICS: &str = "vdbench.CascadeDiagnostics";
}

const POSE_IN_FRAME_SCHEMA: &str = r#"{"title":"foxglove.PoseInFrame","description":"A timestamped pose for an object or reference frame in 3D space","type":"object","properties":{"timestamp":{"type":"object","title":"time","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}},"frame_id":{"type":"string"},"pose":{"title":"foxglove.Pose","type":"object","properties":{"position":{"title":"foxglove.Vector3","type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},"orientation":{"title":"foxglove.Quaternion","type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}}}}}}"#;

/// A flat JSON schema: `t_s` and the named number fields (arrays allowed).
fn flat_schema(title: &str, numbers: &[&str], arrays: &[&str], booleans: &[&str]) -> String {
    let mut props = serde_json::Map::new();
    props.insert("t_s".into(), json!({"type": "number"}));
    for n in numbers {
        props.insert((*n).into(), json!({"type": ["number", "null"]}));
    }
    for a in arrays {
        props.insert(
            (*a).into(),
            json!({"type": "array", "items": {"type": ["number", "null", "array"]}}),
        );
    }
    for b in booleans {
        props.insert((*b).into(), json!({"type": "boolean"}));
    }
    json!({"title": title, "type": "object", "properties": props}).to_string()
}

const STATE_FIELDS: [&str; 9] = [
    "x_m",
    "y_m",
    "psi_rad",
    "psi_deg",
    "u_mps",
    "v_mps",
    "r_radps",
    "r_dps",
    "speed_mps",
];

/// The channels of one estimator, each created at its first message (an
/// estimator without diagnostics has no diagnostics channel, issue 26).
#[derive(Debug, Clone)]
struct EstimatorChannels {
    name: String,
    /// pose, state, covariance, error, diagnostics.
    ids: [Option<u16>; 5],
}

/// The kinds of estimator channel: (topic suffix, index in `ids`).
const POSE: usize = 0;
const STATE: usize = 1;
const COVARIANCE: usize = 2;
const ERROR: usize = 3;
const DIAGNOSTICS: usize = 4;
const SUFFIXES: [&str; 5] = ["pose", "state", "covariance", "error", "diagnostics"];

/// Schema ids, for channels created on first use.
#[derive(Debug, Clone, Copy)]
struct Schemas {
    pose: u16,
    state: u16,
    fix: u16,
    imu: u16,
    cov: u16,
    err: u16,
    diag: u16,
}

/// An export being written: call the methods in time order (a truth sample
/// before the estimates of its time, so their error is against it).
pub struct Export<W: Write + Seek> {
    w: mcap::Writer<W>,
    t0_s: f64,
    schemas: Schemas,
    estimators: Vec<EstimatorChannels>,
    sequence: u32,
    last_truth: Option<TruthSample>,
    counts: BTreeMap<u16, u64>,
    topics: BTreeMap<String, u16>,
    /// σ of a fix that carries none (the σ the estimators assume).
    gnss_sigma_m: Option<f64>,
}

fn num(v: f64) -> Value {
    // serde_json writes a non-finite f64 as null.
    json!(v)
}

fn wrap_deg(rad: f64) -> f64 {
    vdbench_types::wrap_angle(rad).to_degrees()
}

impl<W: Write + Seek> Export<W> {
    /// Starts an export for estimators `names` (spec order); times are
    /// written as `t0_s + t`.
    pub fn new(out: W, names: &[String], t0_s: f64) -> Result<Self, mcap::McapError> {
        let mut w = mcap::WriteOptions::new()
            .profile("")
            .library(concat!("vdbench-rosbag ", env!("CARGO_PKG_VERSION")))
            .compression(Some(mcap::Compression::Zstd))
            .create(out)?;
        let pose_schema = w.add_schema(
            schema_name::POSE_IN_FRAME,
            "jsonschema",
            POSE_IN_FRAME_SCHEMA.as_bytes(),
        )?;
        let state_schema = w.add_schema(
            schema_name::STATE,
            "jsonschema",
            flat_schema(schema_name::STATE, &STATE_FIELDS, &[], &["fresh_gnss"]).as_bytes(),
        )?;
        let fix_schema = w.add_schema(
            schema_name::GNSS_FIX,
            "jsonschema",
            flat_schema(schema_name::GNSS_FIX, &["x_m", "y_m", "sigma_m"], &[], &[]).as_bytes(),
        )?;
        let imu_schema = w.add_schema(
            schema_name::IMU,
            "jsonschema",
            flat_schema(
                schema_name::IMU,
                &["ax_mps2", "ay_mps2", "r_radps", "r_dps", "psi_rad"],
                &[],
                &[],
            )
            .as_bytes(),
        )?;
        let cov_schema = w.add_schema(
            schema_name::COVARIANCE,
            "jsonschema",
            flat_schema(
                schema_name::COVARIANCE,
                &[
                    "sigma_x_m",
                    "sigma_y_m",
                    "sigma_u_mps",
                    "sigma_v_mps",
                    "sigma_psi_deg",
                    "sigma_r_dps",
                ],
                &["pos_cov_m2", "vel_cov_m2ps2"],
                &[],
            )
            .as_bytes(),
        )?;
        let err_schema = w.add_schema(
            schema_name::ERROR,
            "jsonschema",
            flat_schema(
                schema_name::ERROR,
                &[
                    "pos_m", "x_m", "y_m", "u_mps", "v_mps", "psi_deg", "r_dps", "nees_pos",
                ],
                &[],
                &[],
            )
            .as_bytes(),
        )?;
        let diag_schema = w.add_schema(
            schema_name::CASCADE_DIAGNOSTICS,
            "jsonschema",
            flat_schema(
                schema_name::CASCADE_DIAGNOSTICS,
                &["var_v", "gain_gnss", "gain_imu"],
                &[
                    "v_fd_mps",
                    "v_tr_mps",
                    "z_v_mps",
                    "body_pos_m",
                    "body_state",
                    "body_var",
                ],
                &[],
            )
            .as_bytes(),
        )?;
        let estimators = names
            .iter()
            .map(|n| EstimatorChannels {
                name: n.clone(),
                ids: [None; 5],
            })
            .collect();
        Ok(Self {
            w,
            t0_s,
            schemas: Schemas {
                pose: pose_schema,
                state: state_schema,
                fix: fix_schema,
                imu: imu_schema,
                cov: cov_schema,
                err: err_schema,
                diag: diag_schema,
            },
            estimators,
            sequence: 0,
            last_truth: None,
            counts: BTreeMap::new(),
            topics: BTreeMap::new(),
            gnss_sigma_m: None,
        })
    }

    /// The σ written for a fix that carries none (`/gnss/fix.sigma_m`): the
    /// σ the estimators assume for it.
    pub fn set_gnss_sigma_m(&mut self, sigma_m: f64) {
        self.gnss_sigma_m = sigma_m.is_finite().then_some(sigma_m);
    }

    /// The channel of `topic`, created at its first message.
    fn channel(&mut self, schema: u16, topic: &str) -> Result<u16, mcap::McapError> {
        if let Some(&id) = self.topics.get(topic) {
            return Ok(id);
        }
        let id = self
            .w
            .add_channel(schema, topic, "json", &BTreeMap::new())?;
        self.topics.insert(topic.to_owned(), id);
        Ok(id)
    }

    /// Estimator `i`'s channel of kind `k` (POSE … DIAGNOSTICS).
    fn estimator_channel(&mut self, i: usize, k: usize) -> Result<u16, mcap::McapError> {
        if let Some(id) = self.estimators[i].ids[k] {
            return Ok(id);
        }
        let s = self.schemas;
        let schema = [s.pose, s.state, s.cov, s.err, s.diag][k];
        let topic = format!("/estimators/{}/{}", self.estimators[i].name, SUFFIXES[k]);
        let id = self.channel(schema, &topic)?;
        self.estimators[i].ids[k] = Some(id);
        Ok(id)
    }

    /// Nanoseconds of `t0 + t_s` (clamped at 0; NaN → 0).
    fn ns(&self, t_s: f64) -> u64 {
        let ns = ((self.t0_s + t_s) * 1e9).round();
        if ns.is_finite() && ns > 0.0 {
            ns as u64
        } else {
            0
        }
    }

    fn put(&mut self, channel: u16, t_s: f64, v: &Value) -> Result<(), mcap::McapError> {
        let ns = self.ns(t_s);
        self.sequence = self.sequence.wrapping_add(1);
        *self.counts.entry(channel).or_insert(0) += 1;
        let data = serde_json::to_vec(v).unwrap_or_default();
        self.w.write_to_known_channel(
            &MessageHeader {
                channel_id: channel,
                sequence: self.sequence,
                log_time: ns,
                publish_time: ns,
            },
            &data,
        )
    }

    fn pose(&self, t_s: f64, x: f64, y: f64, psi: f64) -> Value {
        let ns = self.ns(t_s);
        let half = if psi.is_finite() { 0.5 * psi } else { 0.0 };
        json!({
            "timestamp": {"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000},
            "frame_id": "map",
            "pose": {
                "position": {"x": num(x), "y": num(y), "z": 0.0},
                "orientation": {"x": 0.0, "y": 0.0, "z": portable::sin(half), "w": portable::cos(half)},
            }
        })
    }

    fn state(
        t_s: f64,
        x: f64,
        y: f64,
        psi: f64,
        u: f64,
        v: f64,
        r: f64,
    ) -> serde_json::Map<String, Value> {
        let vals = [
            x,
            y,
            psi,
            wrap_deg(psi),
            u,
            v,
            r,
            r.to_degrees(),
            portable::hypot(u, v),
        ];
        let mut m = serde_json::Map::new();
        m.insert("t_s".into(), num(t_s));
        for (k, val) in STATE_FIELDS.iter().zip(vals) {
            m.insert((*k).into(), num(val));
        }
        m
    }

    /// A truth (or reference) sample.
    pub fn truth(&mut self, s: &TruthSample) -> Result<(), mcap::McapError> {
        let p = self.pose(s.t_s, s.x_m, s.y_m, s.psi_rad);
        let ch = self.channel(self.schemas.pose, "/truth/pose")?;
        self.put(ch, s.t_s, &p)?;
        let st = Value::Object(Self::state(
            s.t_s, s.x_m, s.y_m, s.psi_rad, s.u_mps, s.v_mps, s.r_radps,
        ));
        let ch = self.channel(self.schemas.state, "/truth/state")?;
        self.put(ch, s.t_s, &st)?;
        self.last_truth = Some(*s);
        Ok(())
    }

    /// A GNSS fix the estimators saw.
    pub fn gnss(&mut self, f: &GnssFix) -> Result<(), mcap::McapError> {
        let p = self.pose(f.t_s, f.x_m, f.y_m, 0.0);
        let ch = self.channel(self.schemas.pose, "/gnss/pose")?;
        self.put(ch, f.t_s, &p)?;
        let sigma = f.sigma_m.or(self.gnss_sigma_m);
        let v = json!({"t_s": num(f.t_s), "x_m": num(f.x_m), "y_m": num(f.y_m), "sigma_m": sigma.map_or(Value::Null, num)});
        let ch = self.channel(self.schemas.fix, "/gnss/fix")?;
        self.put(ch, f.t_s, &v)
    }

    /// An IMU sample.
    pub fn imu(&mut self, m: &ImuSample) -> Result<(), mcap::McapError> {
        let v = json!({
            "t_s": num(m.t_s), "ax_mps2": num(m.ax_mps2), "ay_mps2": num(m.ay_mps2),
            "r_radps": num(m.r_radps), "r_dps": num(m.r_radps.to_degrees()), "psi_rad": num(m.psi_rad),
        });
        let ch = self.channel(self.schemas.imu, "/imu")?;
        self.put(ch, m.t_s, &v)
    }

    /// Estimate `e` of estimator number `i` (spec order): pose, state,
    /// covariance, the error against the last truth sample when it has the
    /// same time, and the cascade's diagnostics `diag` when it has them.
    pub fn estimate(
        &mut self,
        i: usize,
        e: &Estimate,
        diag: Option<&CascadeDiagnostics>,
    ) -> Result<(), mcap::McapError> {
        let truth = self.last_truth.filter(|t| (t.t_s - e.t_s).abs() <= 1e-9);
        self.estimate_against(i, e, diag, truth.as_ref())
    }

    /// [`Export::estimate`] with the error against `truth` (the truth at
    /// the estimate's time, as the metrics score it; `None`: no error
    /// message): for estimates that arrive after the streams (a smoother,
    /// an external process), whose time is long past the last truth sample.
    pub fn estimate_against(
        &mut self,
        i: usize,
        e: &Estimate,
        diag: Option<&CascadeDiagnostics>,
        truth: Option<&TruthSample>,
    ) -> Result<(), mcap::McapError> {
        if i >= self.estimators.len() {
            return Ok(());
        }
        let p = self.pose(e.t_s, e.x_m, e.y_m, e.psi_rad);
        let ch = self.estimator_channel(i, POSE)?;
        self.put(ch, e.t_s, &p)?;
        let mut st = Self::state(e.t_s, e.x_m, e.y_m, e.psi_rad, e.u_mps, e.v_mps, e.r_radps);
        st.insert("fresh_gnss".into(), json!(e.fresh_gnss));
        let ch = self.estimator_channel(i, STATE)?;
        self.put(ch, e.t_s, &Value::Object(st))?;
        let sd = |v: f64| v.max(0.0).sqrt();
        let cov = json!({
            "t_s": num(e.t_s),
            "pos_cov_m2": e.pos_cov.map(|r| r.map(num)),
            "vel_cov_m2ps2": e.vel_cov.map(|r| r.map(num)),
            "sigma_x_m": num(sd(e.pos_cov[0][0])), "sigma_y_m": num(sd(e.pos_cov[1][1])),
            "sigma_u_mps": num(sd(e.vel_cov[0][0])), "sigma_v_mps": num(sd(e.vel_cov[1][1])),
            "sigma_psi_deg": num(sd(e.psi_var).to_degrees()), "sigma_r_dps": num(sd(e.r_var).to_degrees()),
        });
        let ch = self.estimator_channel(i, COVARIANCE)?;
        self.put(ch, e.t_s, &cov)?;
        if let Some(t) = truth {
            let (dx, dy) = (e.x_m - t.x_m, e.y_m - t.y_m);
            let [[a, b], [c, d]] = e.pos_cov;
            let det = a * d - b * c;
            // NEES of the position: [dx dy] P⁻¹ [dx dy]ᵀ (SPEC §5).
            let nees = (d * dx * dx - (b + c) * dx * dy + a * dy * dy) / det;
            let err = json!({
                "t_s": num(e.t_s), "pos_m": num(portable::hypot(dx, dy)), "x_m": num(dx), "y_m": num(dy),
                "u_mps": num(e.u_mps - t.u_mps), "v_mps": num(e.v_mps - t.v_mps),
                "psi_deg": num(wrap_deg(e.psi_rad - t.psi_rad)),
                "r_dps": num((e.r_radps - t.r_radps).to_degrees()), "nees_pos": num(nees),
            });
            let ch = self.estimator_channel(i, ERROR)?;
            self.put(ch, e.t_s, &err)?;
        }
        if let Some(c) = diag {
            let d = json!({
                "t_s": num(e.t_s), "v_fd_mps": c.v_fd_mps.map(num), "v_tr_mps": c.v_tr_mps.map(num),
                "z_v_mps": c.z_v_mps.map(num), "var_v": num(c.var_v), "gain_gnss": num(c.gain_gnss),
                "gain_imu": num(c.gain_imu), "body_pos_m": c.body_pos_m.map(num),
                "body_state": c.body_state.map(num), "body_var": c.body_var.map(num),
            });
            let ch = self.estimator_channel(i, DIAGNOSTICS)?;
            self.put(ch, e.t_s, &d)?;
        }
        Ok(())
    }

    /// Messages written so far on `topic` (0 for a topic not in the export).
    pub fn count(&self, topic: &str) -> u64 {
        self.topics
            .get(topic)
            .and_then(|id| self.counts.get(id))
            .copied()
            .unwrap_or(0)
    }

    /// Writes the summary and returns the output.
    pub fn finish(mut self) -> Result<W, mcap::McapError> {
        self.w.finish()?;
        Ok(self.w.into_inner())
    }
}

/// An export into a file, written atomically: into a temp file beside it,
/// renamed into place by [`ExportFile::commit`] (removed if dropped).
pub struct ExportFile {
    export: Option<Export<BufWriter<File>>>,
    tmp: PathBuf,
    path: PathBuf,
    error: Option<RosbagError>,
    committed: bool,
}

impl ExportFile {
    /// Creates `path`'s temp file and starts the export.
    pub fn create(path: &Path, names: &[String], t0_s: f64) -> Result<Self, RosbagError> {
        let mut tmp_name = path.file_name().unwrap_or_default().to_os_string();
        tmp_name.push(format!(".{}.tmp", std::process::id()));
        let tmp = path.with_file_name(tmp_name);
        let io = |source| RosbagError::Io {
            file: path.to_path_buf(),
            source,
        };
        let file = File::create(&tmp).map_err(io)?;
        let export =
            Export::new(BufWriter::new(file), names, t0_s).map_err(|e| mcap_write(path, &e))?;
        Ok(Self {
            export: Some(export),
            tmp,
            path: path.to_path_buf(),
            error: None,
            committed: false,
        })
    }

    /// Runs `f` on the export unless an earlier write failed (the first
    /// error is kept for [`ExportFile::commit`]).
    pub fn with(
        &mut self,
        f: impl FnOnce(&mut Export<BufWriter<File>>) -> Result<(), mcap::McapError>,
    ) {
        if self.error.is_some() {
            return;
        }
        if let Some(e) = self.export.as_mut() {
            if let Err(err) = f(e) {
                self.error = Some(mcap_write(&self.path, &err));
            }
        }
    }

    /// Finishes the file and renames it into place; the first write error
    /// instead, if any.
    pub fn commit(mut self) -> Result<PathBuf, RosbagError> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        let io = |source| RosbagError::Io {
            file: self.path.clone(),
            source,
        };
        if let Some(export) = self.export.take() {
            let w = export.finish().map_err(|e| mcap_write(&self.path, &e))?;
            let file = w.into_inner().map_err(|e| io(e.into_error()))?;
            file.sync_all().map_err(io)?;
        }
        std::fs::rename(&self.tmp, &self.path).map_err(io)?;
        self.committed = true;
        Ok(self.path.clone())
    }
}

impl Drop for ExportFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

fn mcap_write(path: &Path, e: &mcap::McapError) -> RosbagError {
    RosbagError::Write {
        file: path.to_path_buf(),
        detail: e.to_string(),
    }
}
