//! ARCHITECTURE.md stays true: every repository path it names exists, and
//! every function of its SPEC §3 equation index is defined in the file the
//! row names.

use std::path::Path;

fn repo_root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn architecture() -> String {
    std::fs::read_to_string(repo_root().join("ARCHITECTURE.md")).expect("ARCHITECTURE.md")
}

/// The back-quoted spans of `text` that look like repository paths.
fn named_paths(text: &str) -> Vec<String> {
    text.split('`')
        .skip(1)
        .step_by(2)
        .filter(|s| {
            ["crates/", "tests/", "scenarios/", "results/"]
                .iter()
                .any(|p| s.starts_with(p))
                && !s.contains(' ')
                && !s.contains('<')
        })
        .map(|s| s.trim_end_matches('/').to_string())
        .collect()
}

/// Named but git-ignored scratch output (ARCHITECTURE.md says so).
const SCRATCH: [&str; 1] = ["results/runs"];

#[test]
fn every_path_named_in_architecture_md_exists() {
    let text = architecture();
    let paths = named_paths(&text);
    assert!(paths.len() > 20, "too few paths found: {paths:?}");
    let missing: Vec<&String> = paths
        .iter()
        .filter(|p| !SCRATCH.contains(&p.as_str()) && !repo_root().join(p).exists())
        .collect();
    assert!(
        missing.is_empty(),
        "ARCHITECTURE.md names missing paths: {missing:?}"
    );
}

#[test]
fn every_equation_function_is_in_its_file() {
    let text = architecture();
    let index = text
        .split("## Where each equation of SPEC §3 lives")
        .nth(1)
        .expect("the equation index section");
    let mut rows = 0;
    for line in index.lines().filter(|l| l.starts_with("| §3")) {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let (files, functions) = (named_paths(cells[3]), cells[4]);
        let sources: String = files
            .iter()
            .map(|f| std::fs::read_to_string(repo_root().join(f)).unwrap_or_default())
            .collect();
        for f in functions.split('`').skip(1).step_by(2) {
            let name = f.rsplit("::").next().unwrap_or(f);
            assert!(
                sources.contains(&format!("fn {name}("))
                    || sources.contains(&format!("fn {name}<")),
                "{line}: `fn {name}` is not in {files:?}"
            );
        }
        rows += 1;
    }
    assert!(rows >= 10, "only {rows} rows in the equation index");
}

/// Every `.rs` file under `dir`, recursively.
fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            if p.file_name().is_some_and(|n| n != "target") {
                rust_files(&p, out);
            }
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// Determinism (issue 24): every proptest block runs a fixed seed's cases,
/// so a failure reproduces on any machine and a pass means the same cases.
#[test]
fn every_proptest_block_has_a_fixed_seed() {
    let mut files = Vec::new();
    for dir in ["crates", "tests", "examples"] {
        rust_files(&repo_root().join(dir), &mut files);
    }
    let mut unfixed = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let blocks = text.matches("proptest! {").count();
        let seeds = text.matches("RngSeed::Fixed(").count();
        if blocks > seeds && !f.ends_with("tests/e2e/architecture.rs") {
            unfixed.push(format!(
                "{}: {blocks} blocks, {seeds} fixed seeds",
                f.display()
            ));
        }
    }
    assert!(files.len() > 100, "{} files read", files.len());
    assert!(
        unfixed.is_empty(),
        "proptest blocks without RngSeed::Fixed:\n{}",
        unfixed.join("\n")
    );
}
