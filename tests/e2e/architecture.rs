//! ARCHITECTURE.md stays true: every repository path it names exists,
//! every function of its SPEC §3 equation index is defined in the file the
//! row names, the crate dependencies are those of its crate graph (from
//! `cargo metadata`), and no crate has an import loop between its modules
//! ([`crate::module_graph`]).

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use crate::module_graph::ModuleGraph;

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

/// One row of ARCHITECTURE.md's crate graph: layer, crate, its normal and
/// build dependencies, its further dev-dependencies (workspace crates).
struct CrateRow {
    layer: u32,
    name: String,
    deps: BTreeSet<String>,
    dev: BTreeSet<String>,
}

/// The back-quoted names of a table cell, with the `vdbench-` prefix put
/// back where the table drops it (`known`: the workspace's packages).
fn crate_names(cell: &str, known: &BTreeSet<String>) -> BTreeSet<String> {
    cell.split('`')
        .skip(1)
        .step_by(2)
        .map(|n| {
            if known.contains(n) {
                n.to_string()
            } else {
                format!("vdbench-{n}")
            }
        })
        .collect()
}

/// The crate graph table of ARCHITECTURE.md ("## Crate graph").
fn crate_graph_table(known: &BTreeSet<String>) -> Vec<CrateRow> {
    let text = architecture();
    let section = text
        .split("## Crate graph")
        .nth(1)
        .and_then(|s| s.split("\n## ").next())
        .expect("ARCHITECTURE.md has a `## Crate graph` section")
        .to_string();
    let mut rows = Vec::new();
    for line in section.lines().filter(|l| l.starts_with("| ")) {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let Some(layer) = cells[1]
            .split_whitespace()
            .next()
            .and_then(|n| n.parse().ok())
        else {
            continue;
        };
        let name = cells[2].trim_matches('`').to_string();
        rows.push(CrateRow {
            layer,
            name,
            deps: crate_names(cells[3], known),
            dev: crate_names(cells[4], known),
        });
    }
    rows
}

/// Every workspace package's workspace dependencies from `cargo metadata`:
/// (normal and build, dev-only).
fn workspace_dependencies() -> BTreeMap<String, (BTreeSet<String>, BTreeSet<String>)> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = std::process::Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(repo_root())
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "cargo metadata: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).expect("metadata JSON");
    let packages = meta["packages"].as_array().expect("packages");
    let names: BTreeSet<String> = packages
        .iter()
        .map(|p| p["name"].as_str().unwrap().to_string())
        .collect();
    let mut graph = BTreeMap::new();
    for p in packages {
        let (mut deps, mut dev) = (BTreeSet::new(), BTreeSet::new());
        for d in p["dependencies"].as_array().unwrap() {
            let name = d["name"].as_str().unwrap().to_string();
            if !names.contains(&name) {
                continue;
            }
            match d["kind"].as_str() {
                Some("dev") => dev.insert(name),
                _ => deps.insert(name),
            };
        }
        let dev = dev.difference(&deps).cloned().collect();
        graph.insert(p["name"].as_str().unwrap().to_string(), (deps, dev));
    }
    graph
}

/// Layers (issue 24): the crate dependencies are exactly those the crate
/// graph of ARCHITECTURE.md draws, every one into a lower layer, and no
/// dev-dependency makes a loop.
#[test]
fn crate_dependencies_are_the_layers_architecture_md_draws() {
    let actual = workspace_dependencies();
    let known: BTreeSet<String> = actual.keys().cloned().collect();
    let table = crate_graph_table(&known);
    let mut problems = Vec::new();
    let table_names: BTreeSet<String> = table.iter().map(|r| r.name.clone()).collect();
    for n in known.difference(&table_names) {
        problems.push(format!(
            "{n}: a workspace crate with no row in the crate graph"
        ));
    }
    let layer: BTreeMap<&str, u32> = table.iter().map(|r| (r.name.as_str(), r.layer)).collect();
    for row in &table {
        let Some((deps, dev)) = actual.get(&row.name) else {
            problems.push(format!(
                "{}: in the crate graph, not in the workspace",
                row.name
            ));
            continue;
        };
        for (verb, found, listed) in [("depend", deps, &row.deps), ("dev-depend", dev, &row.dev)] {
            for d in found.difference(listed) {
                problems.push(format!(
                    "{} {verb}s on {d}: not in the crate graph",
                    row.name
                ));
            }
            for d in listed.difference(found) {
                problems.push(format!(
                    "{} does not {verb} on {d}, which the crate graph lists",
                    row.name
                ));
            }
        }
        for d in &row.deps {
            if layer.get(d.as_str()).is_some_and(|&l| l >= row.layer) {
                problems.push(format!(
                    "{} (layer {}) depends on {d} (layer {}): not a lower layer",
                    row.name,
                    row.layer,
                    layer[d.as_str()]
                ));
            }
        }
    }
    // A dev-dependency on a crate that depends on this one (through normal
    // dependencies) builds two copies of this crate into the tests.
    let above = |from: &str| {
        let mut seen = BTreeSet::new();
        let mut todo = vec![from.to_string()];
        while let Some(c) = todo.pop() {
            if let Some((deps, _)) = actual.get(&c) {
                for d in deps {
                    if seen.insert(d.clone()) {
                        todo.push(d.clone());
                    }
                }
            }
        }
        seen
    };
    for (name, (_, dev)) in &actual {
        for d in dev {
            if above(d).contains(name) {
                problems.push(format!(
                    "{name} dev-depends on {d}, which depends on {name}"
                ));
            }
        }
    }
    assert!(
        table.len() >= 10,
        "only {} rows in the crate graph",
        table.len()
    );
    assert!(
        problems.is_empty(),
        "ARCHITECTURE.md's crate graph and cargo metadata differ:\n{}",
        problems.join("\n")
    );
}

/// Every crate root of the workspace: `src/lib.rs` and `src/main.rs` of
/// each member (a binary's modules are a crate of their own).
fn crate_roots() -> Vec<std::path::PathBuf> {
    let mut roots = Vec::new();
    for dir in ["crates", "examples", "examples/external"] {
        for e in std::fs::read_dir(repo_root().join(dir)).unwrap().flatten() {
            for root in ["src/lib.rs", "src/main.rs"] {
                let p = e.path().join(root);
                if p.exists() {
                    roots.push(p);
                }
            }
        }
    }
    roots.sort();
    roots
}

/// Import loops that are known and left to another change, as
/// `crate root: module, module` (the loop's sibling modules, sorted). The
/// test fails when one of them is gone, so that it leaves this list too.
/// Empty since issue 24 ("thin2"): what `sweep` and `sweep merge` share
/// moved below both (cli's sweep_outputs), tune's replay groups into study.
const KNOWN_LOOPS: [&str; 0] = [];

/// No import loop inside a crate (issue 24): the sibling modules of every
/// crate form no cycle (ARCHITECTURE.md, "Crate graph").
#[test]
fn no_crate_has_an_import_loop_between_its_modules() {
    let mut found = Vec::new();
    let mut modules = 0;
    for root in crate_roots() {
        let g = ModuleGraph::read(&root);
        modules += g.modules.len();
        let base = root.parent().unwrap();
        let label = root
            .strip_prefix(repo_root())
            .unwrap_or(&root)
            .display()
            .to_string();
        for l in g.sibling_loops() {
            let names: Vec<String> = l.iter().map(|&m| g.module_name(m)).collect();
            let key = format!("{label}: {}", names.join(", "));
            let why: Vec<String> = g
                .loop_evidence(&l)
                .into_iter()
                .map(|(a, b, p)| format!("    {} → {}: {p}", g.name(a, base), g.name(b, base)))
                .collect();
            found.push((key, why));
        }
    }
    assert!(modules > 150, "only {modules} modules read");
    let unexpected: Vec<String> = found
        .iter()
        .filter(|(k, _)| !KNOWN_LOOPS.contains(&k.as_str()))
        .map(|(k, why)| format!("{k}\n{}", why.join("\n")))
        .collect();
    let gone: Vec<&&str> = KNOWN_LOOPS
        .iter()
        .filter(|k| !found.iter().any(|(f, _)| f == **k))
        .collect();
    assert!(
        unexpected.is_empty(),
        "import loops between modules (move the shared items into the lower module):\n{}",
        unexpected.join("\n")
    );
    assert!(
        gone.is_empty(),
        "loops no longer there, remove them from KNOWN_LOOPS: {gone:?}"
    );
}

/// The module graph reader finds the loops it is meant to find.
#[test]
fn the_module_graph_reader_sees_paths_in_use_trees_and_code() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path();
    let write = |p: &str, t: &str| {
        let p = src.join(p);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, t).unwrap();
    };
    write(
        "lib.rs",
        "mod a;\nmod b;\nmod c;\npub use b::Bee;\n// crate::c::nothing in a comment\n",
    );
    write(
        "a.rs",
        "use crate::{Bee, c::{self, *}};\nfn f() -> Bee { let _ = \"crate::b::X\"; todo!() }\n",
    );
    write(
        "b/mod.rs",
        "mod inner;\npub struct Bee;\n#[cfg(test)]\nmod tests { use crate::a::*; }\n",
    );
    write("b/inner.rs", "fn g() { super::super::a::f(); }\n");
    write("c.rs", "pub struct Sea;\n");
    let g = ModuleGraph::read(&src.join("lib.rs"));
    let loops: Vec<Vec<String>> = g
        .sibling_loops()
        .iter()
        .map(|l| l.iter().map(|&m| g.module_name(m)).collect())
        .collect();
    assert_eq!(loops, [vec!["a".to_string(), "b".to_string()]]);
    let name = |f: usize| g.name(f, src);
    let edges: BTreeSet<(String, String)> =
        g.edges.iter().map(|&(a, b)| (name(a), name(b))).collect();
    for e in [
        ("a.rs", "b/mod.rs"),
        ("a.rs", "c.rs"),
        ("b/inner.rs", "a.rs"),
        ("lib.rs", "b/mod.rs"),
    ] {
        assert!(
            edges.contains(&(e.0.to_string(), e.1.to_string())),
            "{e:?} not in {edges:?}"
        );
    }
    assert!(
        !edges.contains(&("b/mod.rs".to_string(), "a.rs".to_string())),
        "a test module's use is no edge"
    );
}

/// Longest a function may be outside tests (STYLE: "no function over
/// ~120 lines"; issue 24).
const MAX_FUNCTION_LINES: usize = 120;

/// No function over [`MAX_FUNCTION_LINES`] lines in the workspace's code
/// (tests, test-only files and benches aside), counted from `fn` to the
/// closing brace of its body.
#[test]
fn no_function_is_longer_than_the_style_allows() {
    let mut files = Vec::new();
    for dir in ["crates", "examples"] {
        rust_files(&repo_root().join(dir), &mut files);
    }
    let code_files: Vec<_> = files
        .into_iter()
        .filter(|p| {
            let rel = p.strip_prefix(repo_root()).unwrap_or(p);
            let in_tests = rel
                .components()
                .any(|c| matches!(c.as_os_str().to_str(), Some("tests" | "benches")));
            let test_file = rel
                .file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.ends_with("tests.rs"));
            !(in_tests || test_file)
        })
        .collect();
    assert!(
        code_files.len() > 150,
        "only {} files read",
        code_files.len()
    );
    let mut long = Vec::new();
    for p in &code_files {
        let text = std::fs::read_to_string(p).unwrap();
        for (name, line, n) in crate::module_graph::long_functions(&text, MAX_FUNCTION_LINES) {
            long.push(format!("{}:{line}: fn {name}: {n} lines", p.display()));
        }
    }
    assert!(
        long.is_empty(),
        "functions over {MAX_FUNCTION_LINES} lines (split them into named steps):\n{}",
        long.join("\n")
    );
}

/// The function-length scan counts a body from `fn` to its closing brace,
/// skips braces in strings and comments, and leaves test items out.
#[test]
fn the_function_length_scan_counts_bodies_not_strings() {
    let body = "    let x = 1;\n".repeat(5);
    let text = format!(
        "fn short() {{\n    let y = 2;\n}}\n\nfn tricky(a: [u8; 4]) -> u8 {{\n    let s = \"}}}}\"; // }}\n{body}    a[0]\n}}\n\
         #[cfg(test)]\nmod tests {{\n    fn long() {{\n{body}{body}    }}\n}}\n"
    );
    let long = crate::module_graph::long_functions(&text, 6);
    assert_eq!(long, vec![("tricky".to_string(), 5, 9)], "{text}");
    assert!(crate::module_graph::long_functions(&text, 9).is_empty());
}
