//! Helpers shared by the end-to-end tests.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

/// The workspace root (scenario paths are relative to it).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A bundled scenario file.
pub fn scenario(name: &str) -> PathBuf {
    root().join("scenarios").join(name)
}

/// A fresh temporary directory under Cargo's per-target test scratch space.
pub fn tempdir() -> tempfile::TempDir {
    let base = Path::new(env!("CARGO_TARGET_TMPDIR"));
    std::fs::create_dir_all(base).expect("scratch dir");
    tempfile::Builder::new()
        .prefix("vdbench-e2e-")
        .tempdir_in(base)
        .expect("tempdir")
}

/// What one invocation of the binary did.
pub struct Run {
    /// Exit code (None if killed by a signal).
    pub code: Option<i32>,
    /// Captured stdout.
    pub stdout: String,
    /// Captured stderr.
    pub stderr: String,
}

impl From<Output> for Run {
    fn from(o: Output) -> Self {
        Self {
            code: o.status.code(),
            stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
            stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
        }
    }
}

/// Runs `vdbench args…` in the workspace root.
pub fn vdbench<I, S>(args: I) -> Run
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    Command::new(env!("CARGO_BIN_EXE_vdbench"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("the vdbench binary runs")
        .into()
}

/// Asserts a failed run: exit code 2 (bad input) unless `code` says
/// otherwise, the message on stderr, no panic. Returns stderr.
pub fn assert_fails(r: &Run, code: i32) -> &str {
    assert!(
        !r.stderr.contains("panicked"),
        "vdbench panicked:\n{}",
        r.stderr
    );
    assert_eq!(
        r.code,
        Some(code),
        "stderr:\n{}\nstdout:\n{}",
        r.stderr,
        r.stdout
    );
    assert!(!r.stderr.trim().is_empty(), "no message on stderr");
    &r.stderr
}

/// Asserts success and returns stdout.
pub fn assert_ok(r: &Run) -> &str {
    assert_eq!(
        r.code,
        Some(0),
        "stderr:\n{}\nstdout:\n{}",
        r.stderr,
        r.stdout
    );
    &r.stdout
}

/// `vdbench run SCENARIO --seed SEED --out OUT`.
pub fn run_seeded(scenario: &Path, seed: u64, out: &Path) -> Run {
    vdbench([
        "run".as_ref(),
        scenario.as_os_str(),
        "--seed".as_ref(),
        seed.to_string().as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ])
}

/// The output directory of `vdbench run scenarios/straight.toml --seed 1`,
/// produced once and shared by the tests that only read it.
pub fn straight_seed1() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("e2e-straight-seed1");
        let _ = std::fs::remove_dir_all(&dir);
        let r = vdbench([
            "run".as_ref(),
            scenario("straight.toml").as_os_str(),
            "--seed".as_ref(),
            "1".as_ref(),
            "--out".as_ref(),
            dir.as_os_str(),
        ]);
        assert_ok(&r);
        dir
    })
}

/// Reads a file as text.
pub fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// 1-based (line, column) of the first occurrence of `needle` in `text`,
/// counted in characters — an oracle independent of the TOML parser.
pub fn pos_of(text: &str, needle: &str) -> (usize, usize) {
    let i = text
        .find(needle)
        .unwrap_or_else(|| panic!("`{needle}` not in:\n{text}"));
    let before = &text[..i];
    let line = before.matches('\n').count() + 1;
    let col = before[before.rfind('\n').map_or(0, |j| j + 1)..]
        .chars()
        .count()
        + 1;
    (line, col)
}
