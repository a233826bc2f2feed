//! Progress on stderr and Ctrl-C for the Monte Carlo commands (`sweep`,
//! `calibrate-bias`, `reproduce`'s sweep step): one bar per grid and a
//! process-wide Ctrl-C flag the engine polls through its cancel flag.

use std::io::Write as _;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::OnceLock;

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

/// The progress bar of a Monte Carlo grid on stderr (hidden when stderr is
/// not a terminal): runs done, cells done, runs/s and ETA, fed from the
/// engine's [`Progress`] callback. It also turns Ctrl-C (and the testing
/// aid `stop_after_cells`) into the engine's cancel flag.
pub struct RunProgress {
    bar: ProgressBar,
    /// Runs of earlier grids shown on the same bar.
    offset: AtomicU64,
    highest: AtomicU64,
    first: AtomicBool,
    stop_after_cells: Option<usize>,
}

impl RunProgress {
    /// A bar for `total_runs` runs, labelled `prefix`.
    pub fn new(prefix: &str, total_runs: u64, stop_after_cells: Option<usize>) -> Self {
        install_ctrl_c();
        let bar = ProgressBar::with_draw_target(Some(total_runs), ProgressDrawTarget::stderr());
        let style = ProgressStyle::with_template(
            "{prefix} [{bar:30}] {pos}/{len} runs, {msg}, {per_sec}, ETA {eta}",
        )
        .map(|s| s.progress_chars("=> "))
        .unwrap_or_else(|_| ProgressStyle::default_bar());
        bar.set_style(style);
        bar.set_prefix(prefix.to_string());
        Self {
            bar,
            offset: AtomicU64::new(0),
            highest: AtomicU64::new(0),
            first: AtomicBool::new(true),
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
        self.bar.inc_length(runs);
    }

    /// The engine's callback: moves the bar (never backwards: snapshots
    /// from different workers may arrive out of order) and sets `cancel`
    /// after Ctrl-C or once `stop_after_cells` cells are complete.
    pub fn update(&self, p: Progress, cancel: &AtomicBool) {
        let pos = self.offset.load(Ordering::SeqCst) + p.runs_done as u64;
        let pos = self.highest.fetch_max(pos, Ordering::SeqCst).max(pos);
        self.bar.set_position(pos);
        self.bar
            .set_message(format!("cells {}/{}", p.cells_done, p.cells_total));
        if self.first.swap(false, Ordering::SeqCst) {
            // Loaded cells are not work done now: measure the rate from here.
            self.bar.reset_eta();
        }
        if CTRL_C.load(Ordering::SeqCst) || self.stop_after_cells.is_some_and(|k| p.cells_done >= k)
        {
            cancel.store(true, Ordering::SeqCst);
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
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
