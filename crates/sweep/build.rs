//! Captures the code's provenance for meta.json files and the resume store's
//! key (issue 12): the git revision, whether the tree had uncommitted
//! changes (and a hash of them), and the rustc version. A checkout without
//! `.git` or without a `git` binary gets "unknown" (set
//! `VDBENCH_GIT_REVISION` to name the revision of such a build).

use std::process::Command;

fn run(cmd: &str, args: &[&str]) -> Option<String> {
    let out = Command::new(cmd).args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).into_owned())
}

/// FNV-1a 64 (as the resume store's hash).
fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn main() {
    println!("cargo:rerun-if-env-changed=VDBENCH_GIT_REVISION");
    // Any source, manifest or lock change can change the dirty state.
    for p in [
        "../../crates",
        "../../Cargo.toml",
        "../../Cargo.lock",
        "../../tests",
    ] {
        println!("cargo:rerun-if-changed={p}");
    }
    if let Some(dir) = run("git", &["rev-parse", "--absolute-git-dir"]) {
        let dir = dir.trim();
        println!("cargo:rerun-if-changed={dir}/HEAD");
        println!("cargo:rerun-if-changed={dir}/index");
    }
    let revision = std::env::var("VDBENCH_GIT_REVISION")
        .ok()
        .or_else(|| run("git", &["rev-parse", "HEAD"]).map(|s| s.trim().to_string()));
    // Tracked changes and untracked (not ignored) files count as dirty.
    let status = run(
        "git",
        &["status", "--porcelain", "--untracked-files=normal"],
    );
    let diff = run("git", &["diff", "HEAD"]);
    let (dirty, dirty_hash) = match (&revision, status, diff) {
        (Some(_), Some(status), Some(diff)) => {
            let d = !status.trim().is_empty();
            let h = if d {
                format!("{:016x}", fnv1a64(format!("{status}\n{diff}").as_bytes()))
            } else {
                String::new()
            };
            (if d { "true" } else { "false" }, h)
        }
        _ => ("unknown", String::new()),
    };
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let rustc_version =
        run(&rustc, &["--version"]).map_or("unknown".into(), |s| s.trim().to_string());
    println!(
        "cargo:rustc-env=VDBENCH_GIT_REVISION={}",
        revision.as_deref().unwrap_or("unknown")
    );
    println!("cargo:rustc-env=VDBENCH_GIT_DIRTY={dirty}");
    println!("cargo:rustc-env=VDBENCH_GIT_DIRTY_HASH={dirty_hash}");
    println!("cargo:rustc-env=VDBENCH_RUSTC_VERSION={rustc_version}");
}
