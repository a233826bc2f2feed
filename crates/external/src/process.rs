//! One external process per run, speaking [`crate::protocol`].
//!
//! [`ExternalEstimator`] implements [`Estimator`], so the driver, the
//! pipeline and the sweep engine run it like a built-in filter. The driver's
//! calls never block: `on_gnss`/`on_imu` append lines to a buffer that a
//! writer thread feeds to the process's stdin; a reader thread parses its
//! stdout; a third thread keeps the tail of its stderr. `finish` closes
//! stdin and waits — at most until the per-run deadline — for the reply,
//! then checks it (one row per IMU sample, at that sample's time) and the
//! exit status. Any failure kills the process and is reported through
//! [`Estimator::take_failure`] as a message with the seed, the stdout line
//! and the stderr tail; the estimates of a failed run are never scored.

use std::collections::VecDeque;
use std::io::{BufRead, BufReader, Read, Write};
use std::path::PathBuf;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use vdbench_estimator::{Estimator, EstimatorFactory, RunInfo, SensorNoise};
use vdbench_types::{CascadeDiagnostics, Estimate, GnssFix, ImuSample, Trace};

use crate::columns::{EstimateColumns, Row};
use crate::protocol;

/// Default per-run timeout \[s\]: generous for a Python filter on a
/// several-minute drive, short enough that a hung process does not stall a
/// sweep for long.
pub const DEFAULT_TIMEOUT_S: f64 = 60.0;

/// Input is handed to the writer thread in chunks of about this size \[bytes\].
const CHUNK_BYTES: usize = 64 * 1024;
/// How much of stderr is kept for error messages \[bytes\].
const STDERR_TAIL_BYTES: usize = 2048;
/// The estimate time must equal the IMU sample's time within this \[s\]
/// (docs/PROTOCOL.md: echo `t_s` as received; 1 ns leaves room for a
/// reader that does not round-trip doubles exactly).
pub const TIME_TOLERANCE_S: f64 = 1e-9;
/// The start of the message of a process that closed stdout without a header.
const NO_HEADER: &str = "stdout ended before the header line of estimate columns";
/// How long a process that closed stdout early is given to exit \[s\].
const EXIT_GRACE: Duration = Duration::from_secs(2);

/// An external estimator as declared in a scenario file
/// (`[estimators.external.<name>]`): how to start it, where, and how long a
/// run may take. Implements [`EstimatorFactory`]: every run gets its own
/// process.
#[derive(Debug, Clone, PartialEq)]
pub struct ExternalSpec {
    /// Output name (files, tables, errors).
    pub name: String,
    /// Program and arguments (no shell): `["python3", "my_kf.py"]`.
    pub command: Vec<String>,
    /// Working directory of the process (`None`: vdbench's own).
    pub cwd: Option<PathBuf>,
    /// Wall-clock limit of one run, start to exit \[s\].
    pub timeout_s: f64,
    /// Scenario name for the header when the run does not give one.
    pub scenario: String,
}

impl ExternalSpec {
    /// A spec with the default timeout, run in vdbench's working directory.
    pub fn new(name: impl Into<String>, command: Vec<String>) -> Self {
        Self {
            name: name.into(),
            command,
            cwd: None,
            timeout_s: DEFAULT_TIMEOUT_S,
            scenario: String::new(),
        }
    }
}

impl EstimatorFactory for ExternalSpec {
    fn build(&self, noise: &SensorNoise, run: &RunInfo) -> Box<dyn Estimator> {
        let mut run = run.clone();
        if run.scenario.is_empty() {
            run.scenario.clone_from(&self.scenario);
        }
        Box::new(ExternalEstimator::start(self, noise, &run))
    }

    fn describe(&self) -> String {
        format!(
            "external protocol={} command={:?} cwd={:?} timeout_s={}",
            protocol::PROTOCOL_VERSION,
            self.command,
            self.cwd,
            self.timeout_s
        )
    }
}

/// What the reader thread found on stdout: every row (`None` = no estimate
/// for that sample) or the first bad line.
type Reply = Result<Vec<Option<Row>>, String>;

/// A running process and its three helper threads.
struct Running {
    child: Child,
    /// Input chunks for the writer thread; dropped to close stdin.
    input: Option<Sender<Vec<u8>>>,
    writer: Option<JoinHandle<()>>,
    reply: Receiver<Reply>,
    stderr_tail: Arc<Mutex<VecDeque<u8>>>,
    stderr_done: Receiver<()>,
}

/// An estimator that runs in another process (see the [module docs](self)).
pub struct ExternalEstimator {
    name: String,
    seed: Option<u64>,
    timeout: Duration,
    deadline: Instant,
    running: Option<Running>,
    /// The spec and header until the process is started (lazily, at the
    /// first sample, so that the timeout counts from when its run begins).
    pending: Option<(ExternalSpec, String)>,
    buf: Vec<u8>,
    /// Time of every IMU sample sent, and whether a fix came since the previous one.
    imu_sent: Vec<(f64, bool)>,
    fix_since_imu: bool,
    failure: Option<String>,
    /// The diagnostics of what `finish` returned (`z_v_*` columns), until taken.
    finish_diagnostics: Vec<CascadeDiagnostics>,
}

impl std::fmt::Debug for ExternalEstimator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ExternalEstimator")
            .field("name", &self.name)
            .field("seed", &self.seed)
            .field("running", &self.running.is_some())
            .field("failure", &self.failure)
            .finish()
    }
}

fn stdin_writer(mut stdin: ChildStdin, chunks: Receiver<Vec<u8>>) {
    for chunk in chunks {
        // A process that exits early closes its stdin: the reply (or the
        // exit status) tells what happened, so the rest is dropped.
        if stdin.write_all(&chunk).is_err() {
            return;
        }
    }
    let _ = stdin.flush();
}

fn stdout_reader(stdout: impl Read) -> Reply {
    let mut lines = BufReader::new(stdout).lines();
    let header = match lines.next() {
        None => return Err(NO_HEADER.into()),
        Some(Err(e)) => return Err(format!("stdout line 1: {e}")),
        Some(Ok(h)) => h,
    };
    let columns =
        EstimateColumns::parse(&header).map_err(|e| format!("stdout line 1 (header): {e}"))?;
    let mut rows = Vec::new();
    for (i, line) in lines.enumerate() {
        let n = i + 2;
        let line = line.map_err(|e| format!("stdout line {n}: {e}"))?;
        let row = columns
            .parse_row(&line, true)
            .map_err(|e| format!("stdout line {n}: {e}: {}", clip(&line)))?;
        rows.push(row);
    }
    Ok(rows)
}

fn stderr_keeper(mut stderr: impl Read, tail: &Mutex<VecDeque<u8>>) {
    let mut buf = [0u8; 4096];
    while let Ok(n) = stderr.read(&mut buf) {
        if n == 0 {
            break;
        }
        let mut t = tail.lock().unwrap_or_else(|p| p.into_inner());
        t.extend(&buf[..n]);
        let excess = t.len().saturating_sub(STDERR_TAIL_BYTES);
        t.drain(..excess);
    }
}

/// A line shortened for an error message.
fn clip(line: &str) -> String {
    const MAX: usize = 120;
    if line.chars().count() <= MAX {
        format!("{line:?}")
    } else {
        let head: String = line.chars().take(MAX).collect();
        format!("{head:?}…")
    }
}

impl ExternalEstimator {
    /// An estimator that starts `spec`'s process at its first sample (or at
    /// `finish`) and sends it the header. A process that cannot start makes
    /// the estimator ignore its input and report the reason from
    /// [`Estimator::take_failure`].
    pub fn start(spec: &ExternalSpec, noise: &SensorNoise, run: &RunInfo) -> Self {
        let timeout = Duration::from_secs_f64(spec.timeout_s.clamp(0.001, 1e9));
        Self {
            name: spec.name.clone(),
            seed: run.seed,
            timeout,
            deadline: Instant::now() + timeout,
            running: None,
            pending: Some((spec.clone(), protocol::header(noise, run))),
            buf: Vec::with_capacity(CHUNK_BYTES + 256),
            imu_sent: Vec::new(),
            fix_since_imu: false,
            failure: None,
            finish_diagnostics: Vec::new(),
        }
    }

    /// Starts the process if it has not been started; true while it runs.
    fn ensure_started(&mut self) -> bool {
        if let Some((spec, header)) = self.pending.take() {
            match spawn(&spec) {
                Ok(r) => {
                    self.running = Some(r);
                    self.deadline = Instant::now() + self.timeout;
                    self.buf.extend_from_slice(header.as_bytes());
                }
                Err(msg) => self.failure = Some(self.context(&msg, "")),
            }
        }
        self.running.is_some()
    }

    /// "seed S: what" plus the stderr tail, if any.
    fn context(&self, what: &str, stderr_tail: &str) -> String {
        let seed = self
            .seed
            .map_or_else(|| "no seed".to_string(), |s| format!("seed {s}"));
        let mut msg = format!("{seed}: {what}");
        let tail = stderr_tail.trim_end();
        if tail.is_empty() {
            msg.push_str(" (stderr was empty)");
        } else {
            msg.push_str("; tail of its stderr:\n");
            for line in tail.lines() {
                msg.push_str("  | ");
                msg.push_str(line);
                msg.push('\n');
            }
            msg.pop();
        }
        msg
    }

    fn send_chunk(&mut self, force: bool) {
        if self.buf.len() < CHUNK_BYTES && !force {
            return;
        }
        if let Some(tx) = self.running.as_ref().and_then(|r| r.input.as_ref()) {
            // A send error means the writer stopped (the process closed its
            // stdin); finish() reports the cause.
            let _ = tx.send(std::mem::replace(
                &mut self.buf,
                Vec::with_capacity(CHUNK_BYTES + 256),
            ));
        } else {
            self.buf.clear();
        }
    }

    /// Closes stdin, waits for the reply and the exit, and checks both.
    fn collect(&mut self) -> Result<Trace, String> {
        self.send_chunk(true);
        let Some(mut r) = self.running.take() else {
            return Err("the process is not running".into());
        };
        drop(r.input.take()); // end of input: the writer closes stdin
        let remaining = |deadline: Instant| deadline.saturating_duration_since(Instant::now());
        let timeout_msg = || {
            format!(
                "no complete answer within the timeout of {} s (it hangs, or the run needs a \
                 larger timeout_s); killed",
                self.timeout.as_secs_f64()
            )
        };
        let reply = match r.reply.recv_timeout(remaining(self.deadline)) {
            Ok(reply) => reply,
            Err(RecvTimeoutError::Timeout) => Err(timeout_msg()),
            Err(RecvTimeoutError::Disconnected) => Err("the stdout reader stopped".into()),
        };
        // stdout is closed (or we give up): the process should exit now.
        let status = match &reply {
            Ok(_) => wait_until(&mut r.child, self.deadline),
            // It closed stdout without a header: it is exiting, and its exit
            // status is most of the story (issue 26). A short wait only.
            Err(e) if e.starts_with(NO_HEADER) => {
                wait_until(&mut r.child, self.deadline.min(Instant::now() + EXIT_GRACE))
            }
            Err(_) => None,
        };
        let reply = match (reply, status) {
            (Err(e), Some(s)) if e.starts_with(NO_HEADER) => Err(format!(
                "{e}; the process exited with {s}{}",
                if s.success() {
                    " (it wrote nothing on stdout)"
                } else {
                    ""
                }
            )),
            (Err(e), None) if e.starts_with(NO_HEADER) => {
                Err(format!("{e}; the process has not exited (killed)"))
            }
            (reply, _) => reply,
        };
        if status.is_none() {
            let _ = r.child.kill();
            let _ = r.child.wait();
        }
        if let Some(w) = r.writer.take() {
            let _ = w.join();
        }
        // The process is gone; give its stderr a moment to drain.
        let _ = r.stderr_done.recv_timeout(Duration::from_millis(500));
        let tail = {
            let t = r.stderr_tail.lock().unwrap_or_else(|p| p.into_inner());
            String::from_utf8_lossy(&t.iter().copied().collect::<Vec<u8>>()).into_owned()
        };
        let fail = |what: String| self.context(&what, &tail);
        let rows = reply.map_err(fail)?;
        match status {
            None => return Err(fail(timeout_msg())),
            Some(s) if !s.success() => {
                return Err(fail(format!(
                    "the process failed ({s}) after {} estimate rows",
                    rows.len()
                )))
            }
            Some(_) => {}
        }
        self.check_rows(rows).map_err(fail)
    }

    /// One row per IMU sample, at its time; fills `fresh_gnss` when the
    /// process did not (the driver's rule: a fix arrived since the last sample).
    fn check_rows(&self, rows: Vec<Option<Row>>) -> Result<Trace, String> {
        let n_imu = self.imu_sent.len();
        if rows.len() < n_imu {
            return Err(format!(
                "too few estimate rows: stdout ended after line {} with {} rows for {n_imu} IMU \
                 samples (one row per `i` line, `t_s` alone for no estimate)",
                rows.len() + 1,
                rows.len()
            ));
        }
        if rows.len() > n_imu {
            return Err(format!(
                "too many estimate rows: {} rows for {n_imu} IMU samples (stdout line {} is \
                 the first extra one)",
                rows.len(),
                n_imu + 2
            ));
        }
        let mut out = Trace::default();
        out.estimates.reserve(n_imu);
        for (i, (row, &(t_imu, fresh))) in rows.into_iter().zip(&self.imu_sent).enumerate() {
            let Some((mut e, diag)) = row else { continue };
            if (e.t_s - t_imu).abs() > TIME_TOLERANCE_S {
                return Err(format!(
                    "stdout line {}: t_s = {} but IMU sample {} was at t = {t_imu} s (rows must \
                     come in input order, one per `i` line)",
                    i + 2,
                    e.t_s,
                    i + 1
                ));
            }
            e.t_s = t_imu;
            e.fresh_gnss |= fresh;
            out.push(&e, diag.as_ref());
        }
        Ok(out)
    }
}

/// Waits for the process to exit until `deadline`; `None` if it did not.
fn wait_until(child: &mut Child, deadline: Instant) -> Option<std::process::ExitStatus> {
    let mut pause = Duration::from_micros(200);
    loop {
        match child.try_wait() {
            Ok(Some(s)) => return Some(s),
            Ok(None) if Instant::now() < deadline => {
                std::thread::sleep(pause);
                pause = (pause * 2).min(Duration::from_millis(20));
            }
            _ => return None,
        }
    }
}

fn spawn(spec: &ExternalSpec) -> Result<Running, String> {
    let (program, args) = spec
        .command
        .split_first()
        .ok_or_else(|| "cannot start: the command is empty".to_string())?;
    let mut cmd = Command::new(program);
    cmd.args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    if let Some(dir) = &spec.cwd {
        cmd.current_dir(dir);
    }
    let mut child = cmd.spawn().map_err(|e| {
        let dir = spec
            .cwd
            .as_ref()
            .map_or_else(String::new, |d| format!(" in {}", d.display()));
        format!("cannot start {:?}{dir}: {e}", spec.command)
    })?;
    let missing = || "cannot start: a pipe of the process is missing".to_string();
    let stdin = child.stdin.take().ok_or_else(missing)?;
    let stdout = child.stdout.take().ok_or_else(missing)?;
    let stderr = child.stderr.take().ok_or_else(missing)?;
    let (tx, rx) = mpsc::channel::<Vec<u8>>();
    let writer = std::thread::Builder::new()
        .name(format!("{}-stdin", spec.name))
        .spawn(move || stdin_writer(stdin, rx))
        .map_err(|e| format!("cannot start the stdin thread: {e}"))?;
    let (reply_tx, reply) = mpsc::channel();
    std::thread::Builder::new()
        .name(format!("{}-stdout", spec.name))
        .spawn(move || {
            let _ = reply_tx.send(stdout_reader(stdout));
        })
        .map_err(|e| format!("cannot start the stdout thread: {e}"))?;
    let stderr_tail = Arc::new(Mutex::new(VecDeque::with_capacity(STDERR_TAIL_BYTES)));
    let (done_tx, stderr_done) = mpsc::channel();
    let tail = Arc::clone(&stderr_tail);
    std::thread::Builder::new()
        .name(format!("{}-stderr", spec.name))
        .spawn(move || {
            stderr_keeper(stderr, &tail);
            let _ = done_tx.send(());
        })
        .map_err(|e| format!("cannot start the stderr thread: {e}"))?;
    Ok(Running {
        child,
        input: Some(tx),
        writer: Some(writer),
        reply,
        stderr_tail,
        stderr_done,
    })
}

impl Estimator for ExternalEstimator {
    fn name(&self) -> &str {
        &self.name
    }

    fn on_gnss(&mut self, fix: &GnssFix) {
        if self.ensure_started() {
            protocol::write_gnss(&mut self.buf, fix);
            self.fix_since_imu = true;
            self.send_chunk(false);
        }
    }

    /// Sends the sample; the estimates come back from `finish` (the
    /// process answers as fast as it likes, not in lock-step).
    fn on_imu(&mut self, imu: &ImuSample) -> Option<Estimate> {
        if self.ensure_started() {
            protocol::write_imu(&mut self.buf, imu);
            self.imu_sent
                .push((imu.t_s, std::mem::take(&mut self.fix_since_imu)));
            self.send_chunk(false);
        }
        None
    }

    fn finish(&mut self) -> Vec<Estimate> {
        if !self.ensure_started() {
            return Vec::new();
        }
        match self.collect() {
            Ok(trace) => {
                self.finish_diagnostics = trace.diagnostics;
                trace.estimates
            }
            Err(msg) => {
                self.failure = Some(msg);
                Vec::new()
            }
        }
    }

    fn take_failure(&mut self) -> Option<String> {
        self.failure.take()
    }

    fn take_finish_diagnostics(&mut self) -> Vec<CascadeDiagnostics> {
        std::mem::take(&mut self.finish_diagnostics)
    }
}

impl Drop for ExternalEstimator {
    /// An estimator dropped before `finish` (a run abandoned on another
    /// error) must not leave its process behind.
    fn drop(&mut self) {
        if let Some(mut r) = self.running.take() {
            let _ = r.child.kill();
            let _ = r.child.wait();
        }
    }
}
