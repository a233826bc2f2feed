//! Tests of sweep-file loading on the bundled sweeps and hand-written files.

use super::*;

fn base_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/sweeps")
}

fn load(text: &str) -> Result<SweepPlan, SweepError> {
    let src = SourceDoc::parse(text, "t.toml").expect("syntax");
    load_sweep_source(&src, &base_dir(), "t", &LoadOptions::default())
}

fn err(text: &str) -> String {
    match load(text) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => {
            let mut s = e.to_string();
            let mut cur: Option<&dyn std::error::Error> = std::error::Error::source(&e);
            while let Some(c) = cur {
                s.push_str(": ");
                s.push_str(&c.to_string());
                cur = c.source();
            }
            s
        }
    }
}

const HEAD: &str = "base = \"../straight.toml\"\nruns = 3\n";

#[test]
fn ranges_are_exact_decimals_without_drift() {
    let p = load(&format!(
        "{HEAD}[[axis]]\npath = \"estimators.cascade.beta\"\nrange = {{ start = 1.0, stop = 1.6, step = 0.05 }}\n"
    ))
    .expect("valid");
    let a = &p.axes[0];
    assert_eq!(a.values.len(), 13);
    assert_eq!(a.values[0], "1");
    assert_eq!(a.values[1], "1.05");
    assert_eq!(a.values[7], "1.35");
    assert_eq!(a.values[12], "1.6");
    // The doubles are those of the decimals, bit for bit.
    let n = a.numeric.as_ref().expect("numeric");
    assert_eq!(n[7].to_bits(), 1.35f64.to_bits());
    assert_eq!(n[2].to_bits(), 1.1f64.to_bits());
    // Accumulating 0.05 would have drifted: 1.0 + 0.05·7 summed ≠ 1.35.
    let drift = (0..7).fold(1.0f64, |x, _| x + 0.05);
    assert_ne!(drift.to_bits(), 1.35f64.to_bits());
    assert_eq!(
        p.cells[7].scenario.estimator_params.cascade.beta.get(),
        1.35
    );
}

#[test]
fn integer_ranges_stay_integers() {
    let p = load(&format!(
        "{HEAD}[[axis]]\npath = \"estimators.cascade.n\"\nrange = {{ start = 2, stop = 8, step = 3 }}\n"
    ))
    .expect("valid");
    assert_eq!(p.axes[0].values, ["2", "5", "8"]);
    assert_eq!(p.cells[2].scenario.estimator_params.cascade.n, 8);
}

#[test]
fn axes_multiply_first_outermost() {
    let p = load(&format!(
        "{HEAD}[[axis]]\npath = \"gnss.rate_hz\"\nvalues = [1, 2]\n[[axis]]\nname = \"profile\"\ncells = [\n  {{ label = \"sliding\", set = {{ \"estimators.cascade.gnss_gain.kind\" = \"sliding\" }} }},\n  {{ label = \"binary inf\", set = {{ \"estimators.cascade.gnss_gain.kind\" = \"binary\", \"estimators.cascade.gnss_gain.g_max\" = \"inf\" }} }},\n  {{ label = \"none\", set = {{ \"estimators.cascade.gnss_gain.kind\" = \"none\" }} }},\n]\n"
    ))
    .expect("valid");
    assert_eq!(p.cells.len(), 6);
    let params: Vec<String> = p
        .cells
        .iter()
        .map(|c| format!("{}/{}", c.params[0].1, c.params[1].1))
        .collect();
    assert_eq!(
        params,
        [
            "1/sliding",
            "1/binary inf",
            "1/none",
            "2/sliding",
            "2/binary inf",
            "2/none"
        ]
    );
    assert_eq!(p.cells[4].scenario.sim.gnss.rate_hz, 2.0);
    let g = &p.cells[4].scenario.estimator_params.cascade.gnss_gain;
    assert!(g.g_max.is_infinite(), "{g:?}");
    assert_eq!(p.cell_index(&[1, 1]), 4);
    assert_eq!(p.axes[1].numeric, None);
    assert_eq!(p.paired_axis, Some(0));
    // Common settings come from the base.
    assert_eq!(p.estimators, ["cascade", "naive-ca", "ins-ekf", "ins-rts"]);
    assert_eq!(p.metrics.len(), METRIC_NAMES.len());
    assert_eq!(p.name, "t");
}

#[test]
fn fixed_settings_apply_to_every_cell() {
    let p = load(&format!(
        "{HEAD}estimators = [\"cascade\", \"ins-ekf\"]\nwarmup_s = 5.0\nreference = \"ins-ekf\"\nset = {{ \"sim.duration_s\" = 30.0, \"metrics.steady_state_window_s\" = [10.0, 30.0] }}\n[[axis]]\npath = \"gnss.rate_hz\"\nvalues = [1, 4]\n"
    ))
    .expect("valid");
    for c in &p.cells {
        assert_eq!(c.scenario.sim.sim.duration_s, 30.0);
        assert_eq!(c.scenario.metrics.warmup_s, 5.0);
        assert_eq!(c.scenario.estimators.len(), 2);
    }
    assert_eq!(p.references, ["ins-ekf"]);
    assert_eq!(p.grid().cells.len(), 2);
}

#[test]
fn errors_name_file_line_column() {
    let e = err(&format!(
        "{HEAD}[[axis]]\npath = \"gnss.rate\"\nvalues = [1]\n"
    ));
    assert!(
        e.starts_with("t.toml:4:8: axis[0].path = \"gnss.rate\": must be a scenario config path"),
        "{e}"
    );
    assert!(e.contains("gnss.rate_hz"), "{e}");
    let e = err(&format!("{HEAD}metrics = [\"vel_rmse_mps\", \"speed\"]\n"));
    assert!(
        e.starts_with("t.toml:3:28: metrics[1] = \"speed\": must be one of pos_rmse_m,"),
        "{e}"
    );
    let e = err(&format!(
        "{HEAD}[[axis]]\npath = \"estimators.cascade.beta\"\nrange = {{ start = 1.0, stop = 1.62, step = 0.05 }}\n"
    ));
    assert!(e.starts_with("t.toml:5:"), "{e}");
    assert!(e.contains("axis[0].range.stop"), "{e}");
    assert!(e.contains("whole number of steps"), "{e}");
    let e = err(&format!(
        "{HEAD}[[axis]]\npath = \"estimators.cascade.beta\"\nrange = {{ start = 1.0, stop = 1.6, step = -0.05 }}\n"
    ));
    assert!(e.contains("axis[0].range.step"), "{e}");
    assert!(e.contains("> 0"), "{e}");
    let e = err(&format!("{HEAD}speed = 3\n"));
    assert!(e.starts_with("t.toml:3:1: unknown key `speed`"), "{e}");
    let e = err(&format!(
        "{HEAD}[[axis]]\npath = \"gnss.rate_hz\"\nvalues = [1, -2]\n"
    ));
    assert!(
        e.starts_with("t.toml:5:14: axis[0].values[1] = -2: cell 1 (gnss.rate_hz = -2) is not a valid scenario"),
        "{e}"
    );
    assert!(e.contains("gnss.rate_hz = -2: must be > 0"), "{e}");
    let e = err(&format!(
        "{HEAD}[[axis]]\nname = \"p\"\ncells = [{{ label = \"a\", set = {{ \"gnss.rat\" = 1 }} }}]\n"
    ));
    assert!(
        e.starts_with(
            "t.toml:5:46: axis[0].cells[0].set.\"gnss.rat\" = 1: must be a scenario config path"
        ),
        "{e}"
    );
    let e = err(&format!("{HEAD}reference = \"bound\"\n"));
    assert!(
        e.contains("reference = \"bound\": must be one of the sweep's estimators"),
        "{e}"
    );
    let e = err("base = \"../nowhere.toml\"\nruns = 1\n");
    assert!(
        e.starts_with("t.toml:1:8: base = \"../nowhere.toml\""),
        "{e}"
    );
    let e = err(&format!(
        "{HEAD}[[axis]]\npath = \"gnss.rate_hz\"\nvalues = [1, 1.0]\n"
    ));
    assert!(e.contains("distinct"), "{e}");
    let e = err(&format!("{HEAD}[[axis]]\npath = \"gnss.rate_hz\"\n"));
    assert!(
        e.contains("exactly one of `values`, `range` or `cells`"),
        "{e}"
    );
    let e = err("base = \"../straight.toml\"\nruns = 0\n");
    assert!(
        e.starts_with("t.toml:2:8: runs = 0: must be an integer in 1..="),
        "{e}"
    );
}

#[test]
fn a_path_is_set_in_one_place_only() {
    let e = err(&format!(
        "{HEAD}set = {{ \"gnss.rate_hz\" = 2 }}\n[[axis]]\npath = \"gnss.rate_hz\"\nvalues = [1, 4]\n"
    ));
    assert!(
        e.starts_with("t.toml:3:26: set.\"gnss.rate_hz\" = 2: must be a path no axis sets (axis[0] sets `gnss.rate_hz`)"),
        "{e}"
    );
    let e = err(&format!(
        "{HEAD}[[axis]]\npath = \"gnss.rate_hz\"\nvalues = [1]\n[[axis]]\nname = \"p\"\ncells = [{{ label = \"x\", set = {{ \"gnss.rate_hz\" = 2 }} }}]\n"
    ));
    assert!(e.contains("axis[1].cells[0].label"), "{e}");
    assert!(e.contains("axis[0] sets `gnss.rate_hz` too"), "{e}");
}

#[test]
fn normalise_removes_dot_dot() {
    assert_eq!(
        normalise(Path::new("scenarios/sweeps/../straight.toml")),
        Path::new("scenarios/straight.toml")
    );
    assert_eq!(normalise(Path::new("../a/./b")), Path::new("../a/b"));
}
