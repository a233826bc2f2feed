//! Progress on stderr and Ctrl-C for the Monte Carlo commands (`sweep`,
//! `calibrate-bias`, `reproduce`'s sweep step): one bar per grid and a
//! process-wide Ctrl-C flag the engine polls through its cancel flag.

use std::io::{IsTerminal as _, Write as _};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use vdbench_sweep::Progress;

/// Set by Ctrl-C; every running sweep checks it after each run.
static CTRL_C: AtomicBool = AtomicBool::new(false);

/// Installs the Ctrl-C handler once per process: the first Ctrl-C asks the
/// sweeps to stop after the runs in flight, the second quits at once.
pub fn install_ctrl_c() {
    static INSTALLED: OnceLock<bool> = OnceLock::new();
    INSTALLED.get_or_init(|| {
        ctrlc::set_handler(|| {
            if CTRL_C.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
            // A failed stderr must not panic inside the handler.
            let _ = writeln!(
                std::io::stderr(),
                "\nstopping after the runs in flight (finished cells are kept); Ctrl-C again quits now"
            );
        })
        .is_ok()
    });
}

/// The progress of a Monte Carlo grid on stderr, fed from the engine's
/// [`Progress`] callback: on a terminal a bar (runs, cells, runs/s, ETA);
/// otherwise (a log file, Slurm, nohup) a plain line every few seconds
/// (`VDBENCH_PROGRESS_EVERY_S`, default 10) and one at the end, so that a
/// log shows a long sweep moving (issue 26). It also turns Ctrl-C (and the
/// testing aid `stop_after_cells`) into the engine's cancel flag.
pub struct RunProgress {
    bar: Option<ProgressBar>,
    prefix: String,
    /// Runs of earlier grids shown on the same bar.
    offset: AtomicU64,
    highest: AtomicU64,
    total: AtomicU64,
    /// When the rate is measured from, and the runs done then (loaded
    /// cells are not work done now); the last plain line's time.
    clock: Mutex<Clock>,
    stop_after_cells: Option<usize>,
}

struct Clock {
    start: Option<(Instant, u64)>,
    last_line: Instant,
    cells: (usize, usize),
}

/// Seconds between plain progress lines off a terminal.
fn line_every() -> Duration {
    std::env::var("VDBENCH_PROGRESS_EVERY_S")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .filter(|v| v.is_finite() && *v >= 0.0)
        .map_or(Duration::from_secs(10), Duration::from_secs_f64)
}

/// `1 h 02 min`, `3 min 05 s`, `12 s`.
fn fmt_duration(s: f64) -> String {
    if !s.is_finite() {
        return "?".into();
    }
    let s = s.round() as u64;
    match s {
        0..=59 => format!("{s} s"),
        60..=3599 => format!("{} min {:02} s", s / 60, s % 60),
        _ => format!("{} h {:02} min", s / 3600, (s % 3600) / 60),
    }
}

/// A rate with 2 significant figures or 1 decimal: `0.52`, `3.4`, `120`.
fn fmt_rate(r: f64) -> String {
    if !r.is_finite() {
        "?".into()
    } else if r < 1.0 {
        format!("{r:.2}")
    } else if r < 100.0 {
        format!("{r:.1}")
    } else {
        format!("{r:.0}")
    }
}

impl RunProgress {
    /// Progress for `total_runs` runs, labelled `prefix`.
    pub fn new(prefix: &str, total_runs: u64, stop_after_cells: Option<usize>) -> Self {
        install_ctrl_c();
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = ProgressBar::with_draw_target(Some(total_runs), ProgressDrawTarget::stderr());
            let style = ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} runs, {msg}")
                .map(|s| s.progress_chars("=> "))
                .unwrap_or_else(|_| ProgressStyle::default_bar());
            bar.set_style(style);
            bar.set_prefix(prefix.to_string());
            bar.set_message("starting");
            bar
        });
        Self {
            bar,
            prefix: prefix.to_string(),
            offset: AtomicU64::new(0),
            highest: AtomicU64::new(0),
            total: AtomicU64::new(total_runs),
            clock: Mutex::new(Clock {
                start: None,
                last_line: Instant::now(),
                cells: (0, 0),
            }),
            stop_after_cells,
        }
    }

    /// Counts `runs` more as done by earlier grids (for a bar spanning
    /// several grids).
    pub fn advance(&self, runs: u64) {
        self.offset.fetch_add(runs, Ordering::SeqCst);
    }

    /// Adds `runs` to the bar's length (work found on the way).
    pub fn extend(&self, runs: u64) {
        self.total.fetch_add(runs, Ordering::SeqCst);
        if let Some(bar) = &self.bar {
            bar.inc_length(runs);
        }
    }

    /// "cells 3/10, 2.4 runs/s, ETA 1 min 05 s" at `pos` runs done.
    fn status(&self, clock: &Clock, pos: u64) -> String {
        let total = self.total.load(Ordering::SeqCst);
        let mut s = format!("cells {}/{}", clock.cells.0, clock.cells.1);
        if let Some((t, base)) = clock.start {
            let secs = t.elapsed().as_secs_f64();
            let done = pos.saturating_sub(base);
            if secs > 0.0 && done > 0 {
                let rate = done as f64 / secs;
                s.push_str(&format!(
                    ", {} runs/s, ETA {}",
                    fmt_rate(rate),
                    fmt_duration(total.saturating_sub(pos) as f64 / rate)
                ));
            }
        }
        s
    }

    /// The engine's callback: moves the bar (never backwards: snapshots
    /// from different workers may arrive out of order), prints a plain
    /// line when one is due, and sets `cancel` after Ctrl-C or once
    /// `stop_after_cells` cells are complete.
    pub fn update(&self, p: Progress, cancel: &AtomicBool) {
        let pos = self.offset.load(Ordering::SeqCst) + p.runs_done as u64;
        let pos = self.highest.fetch_max(pos, Ordering::SeqCst).max(pos);
        {
            let mut clock = self.clock.lock().unwrap_or_else(|e| e.into_inner());
            if clock.start.is_none() {
                // Loaded cells are not work done now: measure the rate from here.
                clock.start = Some((Instant::now(), pos));
            }
            clock.cells = (p.cells_done, p.cells_total);
            let status = self.status(&clock, pos);
            match &self.bar {
                Some(bar) => {
                    bar.set_position(pos);
                    bar.set_message(status);
                }
                None if clock.last_line.elapsed() >= line_every() => {
                    clock.last_line = Instant::now();
                    let total = self.total.load(Ordering::SeqCst);
                    let _ = writeln!(
                        std::io::stderr(),
                        "{}: {pos}/{total} runs, {status}",
                        self.prefix
                    );
                }
                None => {}
            }
        }
        if CTRL_C.load(Ordering::SeqCst) || self.stop_after_cells.is_some_and(|k| p.cells_done >= k)
        {
            cancel.store(true, Ordering::SeqCst);
        }
    }

    /// Removes the bar; off a terminal, a last line with the elapsed time.
    pub fn finish(&self) {
        match &self.bar {
            Some(bar) => bar.finish_and_clear(),
            None => {
                let clock = self.clock.lock().unwrap_or_else(|e| e.into_inner());
                if let Some((t, _)) = clock.start {
                    let pos = self.highest.load(Ordering::SeqCst);
                    let total = self.total.load(Ordering::SeqCst);
                    let _ = writeln!(
                        std::io::stderr(),
                        "{}: {pos}/{total} runs, cells {}/{}, done in {}",
                        self.prefix,
                        clock.cells.0,
                        clock.cells.1,
                        fmt_duration(t.elapsed().as_secs_f64())
                    );
                }
            }
        }
    }
}

/// The number of CPUs (1 if unknown).
pub fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Whether Ctrl-C was pressed since the process started.
pub fn ctrl_c_pressed() -> bool {
    CTRL_C.load(Ordering::SeqCst)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_and_rates_read_plainly() {
        assert_eq!(fmt_duration(12.4), "12 s");
        assert_eq!(fmt_duration(185.0), "3 min 05 s");
        assert_eq!(fmt_duration(3720.0), "1 h 02 min");
        assert_eq!(fmt_rate(0.5234), "0.52");
        assert_eq!(fmt_rate(3.4567), "3.5");
        assert_eq!(fmt_rate(123.4), "123");
    }
}
