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
