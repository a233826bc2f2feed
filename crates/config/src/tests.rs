//! Unit tests of the scenario loader. The end-to-end tests (tests/e2e) run
//! every validation rule through the binary; these check the mapping itself.

use super::*;
use std::f64::consts::PI;

const STRAIGHT: &str = include_str!("../../../scenarios/straight.toml");

fn err(text: &str) -> String {
    match load_scenario_str(text, "f.toml") {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn straight_toml_spells_out_the_simulator_defaults() {
    // straight.toml writes every key at its default; the simulator's Default
    // is the straight scenario. Equal structs mean the file, the defaults
    // module and the simulator agree.
    let s = load_scenario_str(STRAIGHT, "straight.toml").unwrap();
    assert_eq!(s.name, "straight");
    assert_eq!(s.sim, SimScenario::default());
    assert_eq!(s.noise, SensorNoise::default());
    assert_eq!(s.metrics.warmup_s, 0.0);
    assert_eq!(s.metrics.steady_state_window_s, Some((20.0, 60.0)));
    let names: Vec<&str> = s.estimators.iter().map(|e| e.name()).collect();
    assert_eq!(names, ["cascade", "naive-ca", "ins-ekf", "ins-rts"]);
}

#[test]
fn left_out_keys_take_the_defaults_module_values() {
    let s = load_scenario_str("name = \"x\"\n", "f.toml").unwrap();
    let mut expected = SimScenario::default();
    expected.forcing.clear(); // defaults::FORCE_N: no segments
    assert_eq!(s.sim, expected);
    assert_eq!(s.sim.vehicle.mass_kg, defaults::MASS_KG);
    assert_eq!(s.sim.gnss.sigma_m, defaults::GNSS_SIGMA_M);
    assert_eq!(
        s.sim.imu.heading_sigma_rad,
        defaults::HEADING_SIGMA_DEG.to_radians()
    );
    assert_eq!(s.metrics, MetricsConfig::default());
    assert_eq!(s.description, "");
}

#[test]
fn degrees_in_the_file_become_radians() {
    let s = load_scenario_str(
        "name = \"x\"\n[initial]\npsi_deg = 90\nr_dps = -180\n[imu]\ngyro_sigma_dps = 1\n[imu.bias]\ngyro_dps = 45\ngyro_rw_dps_per_sqrt_s = 360\n",
        "f.toml",
    )
    .unwrap();
    assert_eq!(s.sim.initial.psi_rad, PI / 2.0);
    assert_eq!(s.sim.initial.r_radps, -PI);
    assert_eq!(s.sim.imu.gyro_sigma_radps, PI / 180.0);
    let b = s.sim.imu.bias.unwrap();
    assert_eq!(b.gyro_bias_radps, PI / 4.0);
    assert_eq!(b.gyro_bias_rw_radps_per_sqrt_s, 2.0 * PI);
    assert_eq!(b.accel_bias_mps2, [0.0, 0.0]);
}

#[test]
fn value_errors_name_file_line_column_key_value_and_range() {
    assert_eq!(
        err("name = \"x\"\n[vehicle]\nmass_kg = -3\n"),
        "f.toml:3:11: vehicle.mass_kg = -3: must be > 0 and finite (kg)"
    );
    // A degree key: the message shows the file's key and the literal as written.
    assert_eq!(
        err("name = \"x\"\n[imu]\nheading_sigma_deg = -1.5\n"),
        "f.toml:3:21: imu.heading_sigma_deg = -1.5: must be >= 0 and finite (°)"
    );
    assert_eq!(
        err("name = \"x\"\n[[forcing]]\nt_start_s = 0\nt_end_s = 1\n[[forcing]]\nt_start_s = 5\nt_end_s = 5\n"),
        "f.toml:7:11: forcing[1].t_end_s = 5: must be > forcing[1].t_start_s (= 5) and finite (s)"
    );
    assert_eq!(
        err("name = \"x\"\n[imu.bias]\naccel_y_mps2 = nan\n"),
        "f.toml:3:16: imu.bias.accel_y_mps2 = nan: must be finite (m/s²)"
    );
}

#[test]
fn a_default_in_conflict_is_reported_as_such() {
    // 2 kHz IMU: the default 1 ms step is longer than one IMU period.
    let e = err("name = \"x\"\n[imu]\nrate_hz = 2000\n");
    assert!(
        e.starts_with("f.toml:1:1: sim.dt_s = 0.001 (default): must be <= 1 / imu.rate_hz"),
        "{e}"
    );
}

#[test]
fn serde_errors_are_positioned_too() {
    assert_eq!(
        err("name = \"x\"\n[vehicle]\nmass_kg = \"heavy\"\n"),
        "f.toml:3:11: vehicle.mass_kg = \"heavy\": wrong type: expected a number"
    );
    let e = err("name = \"x\"\n[gnss]\nrate = 2\n");
    assert!(
        e.starts_with("f.toml:3:1: unknown key `gnss.rate`; did you mean `rate_hz`? allowed keys here: rate_hz, sigma_m, gauss_markov, outages, outliers"),
        "{e}"
    );
    assert_eq!(
        err("name = \"x\"\n[[gnss.outages]]\nt_start_s = 1\n"),
        "f.toml:2:1: gnss.outages[0].t_end_s: required key is missing"
    );
    assert_eq!(
        err("description = \"no name\"\n"),
        "f.toml:1:1: name: required key is missing"
    );
    assert_eq!(
        err("name = \"x\"\n[vehicle\n"),
        "f.toml:2:9: TOML syntax error: invalid table header expected `.`, `]`"
    );
}

#[test]
fn own_rules() {
    assert_eq!(
        err("name = \"a/b\"\n"),
        "f.toml:1:8: name = \"a/b\": must be 1–100 characters of A–Z, a–z, 0–9, '_', '-' or '.', not starting with '.' (it names the output directory)"
    );
    assert_eq!(
        err("name = \"x\"\n[metrics]\nsteady_state_window_s = [1.0]\n"),
        "f.toml:3:25: metrics.steady_state_window_s = [1.0]: must be an array of two numbers [start, end] (s)"
    );
    assert_eq!(
        err("name = \"x\"\n[metrics]\nsteady_state_window_s = [10.0, 70.0]\n"),
        "f.toml:3:32: metrics.steady_state_window_s[1] = 70.0: must be <= sim.duration_s (= 60 s)"
    );
    assert_eq!(
        err("name = \"x\"\n[metrics]\nwarmup_s = 60\n"),
        "f.toml:3:12: metrics.warmup_s = 60: must be < sim.duration_s (= 60 s)"
    );
    assert_eq!(
        err("name = \"x\"\n[estimators]\nrun = [\"cascade\", \"kalman\"]\n"),
        "f.toml:3:19: estimators.run[1] = \"kalman\": must be one of cascade, naive-ca, ins-ekf, ins-rts, es-ins"
    );
}

#[test]
fn overridden_documents_validate_with_positions() {
    let src = SourceDoc::parse(STRAIGHT, "straight.toml").unwrap();
    let mut doc = src.to_mut();
    apply_override(&mut doc, "gnss.rate_hz", toml_edit::Value::from(4)).unwrap();
    let s = load_scenario_doc(&doc, "straight.toml (with gnss.rate_hz=4)").unwrap();
    assert_eq!(s.sim.gnss.rate_hz, 4.0);
    assert_eq!(s.noise.gnss_rate_hz, 4.0);
    // A bad override is reported on the line of the key it replaced.
    apply_override(&mut doc, "vehicle.mass_kg", toml_edit::Value::from(-1.0)).unwrap();
    let e = load_scenario_doc(&doc, "straight.toml (with vehicle.mass_kg=-1)").unwrap_err();
    let line = STRAIGHT
        .lines()
        .position(|l| l.starts_with("mass_kg"))
        .unwrap()
        + 1;
    assert!(
        e.to_string().starts_with(&format!(
            "straight.toml (with vehicle.mass_kg=-1):{line}:11: vehicle.mass_kg = -1.0"
        )),
        "{e}"
    );
}

/// straight.toml's commented estimator block, uncommented: `# key` lines
/// become keys, `## prose` becomes a comment.
fn straight_with_estimator_block_uncommented() -> String {
    let start = STRAIGHT
        .find("# [estimators.cascade]")
        .expect("the commented estimator block");
    let mut text = STRAIGHT[..start].to_string();
    for line in STRAIGHT[start..].lines() {
        let line = line.strip_prefix('#').unwrap_or(line);
        text.push_str(line.strip_prefix(' ').unwrap_or(line));
        text.push('\n');
    }
    text
}

#[test]
fn straight_toml_commented_estimator_block_states_the_defaults() {
    use vdbench_estimator::cascade::{CascadeParams, InitialSigma};
    use vdbench_estimator::ins_ekf::InsEkfParams;
    use vdbench_estimator::naive_ca::NaiveCaParams;
    let text = straight_with_estimator_block_uncommented();
    let s = load_scenario_str(&text, "straight-uncommented.toml").unwrap();
    // The block must really have been parsed (not skipped as comments).
    assert!(s.file.estimators.cascade.p0.is_some(), "{text}");
    assert!(s.file.estimators.ins_ekf.bias_states.is_some());
    let mut p = s.estimator_params.clone();
    // Values written in degrees come back through a rad→deg→rad round trip:
    // equal to 1 ulp-ish, then pinned so the rest compares exactly.
    let close =
        |a: f64, b: f64| assert!((a - b).abs() <= 4.0 * f64::EPSILON * b.abs(), "{a} vs {b}");
    close(p.cascade.p0.yaw_accel_sigma_radps2, 1.0);
    p.cascade.p0.yaw_accel_sigma_radps2 = 1.0;
    close(p.naive_ca.init_yaw_accel_sigma_radps2, 1.0);
    p.naive_ca.init_yaw_accel_sigma_radps2 = 1.0;
    close(p.naive_ca.unknown_heading_sigma_rad, PI);
    p.naive_ca.unknown_heading_sigma_rad = PI;
    close(p.ins_ekf.unknown_heading_sigma_rad, PI);
    p.ins_ekf.unknown_heading_sigma_rad = PI;
    close(p.ins_ekf.gyro_bias_rw_radps_per_sqrt_s, 1e-4);
    p.ins_ekf.gyro_bias_rw_radps_per_sqrt_s = 1e-4;
    assert_eq!(p.cascade, CascadeParams::default());
    assert_eq!(p.cascade.p0.heading_sigma_rad, InitialSigma::FromSensor);
    assert_eq!(p.naive_ca, NaiveCaParams::default());
    assert_eq!(p.ins_ekf, InsEkfParams::default());
    // es-ins: its degree-valued keys round-trip to within a few ulp.
    let d = vdbench_estimator::es_ins::EsInsParams::default();
    assert!(
        s.file.estimators.es_ins.nhc.is_some(),
        "es-ins block parsed"
    );
    for (got, want) in [
        (
            &mut p.es_ins.gyro_bias_init_sigma_radps,
            d.gyro_bias_init_sigma_radps,
        ),
        (
            &mut p.es_ins.gyro_bias_rw_radps_per_sqrt_s,
            d.gyro_bias_rw_radps_per_sqrt_s,
        ),
        (&mut p.es_ins.init_tilt_sigma_rad, d.init_tilt_sigma_rad),
        (
            &mut p.es_ins.unknown_heading_sigma_rad,
            d.unknown_heading_sigma_rad,
        ),
        (&mut p.es_ins.zupt_max_gyro_radps, d.zupt_max_gyro_radps),
        (
            &mut p.es_ins.gyro_noise_density_radps_per_sqrt_hz,
            d.gyro_noise_density_radps_per_sqrt_hz,
        ),
    ] {
        close(*got, want);
        *got = want;
    }
    assert_eq!(p.es_ins, d);
    // And without the block: the same defaults, exactly.
    let plain = load_scenario_str(STRAIGHT, "straight.toml").unwrap();
    assert_eq!(plain.estimator_params.cascade, CascadeParams::default());
    assert_eq!(plain.estimator_params.ins_ekf, InsEkfParams::default());
    assert_eq!(
        plain.estimator_params.es_ins,
        vdbench_estimator::es_ins::EsInsParams::default()
    );
}

#[test]
fn es_ins_keys_map_and_bad_values_name_the_key() {
    use vdbench_estimator::es_ins::{Attitude, HeadingUpdates};
    let s = load_scenario_str(
        "name = \"x\"\n[estimators]\nrun = [\"es-ins\"]\n[estimators.es-ins]\nattitude = \"level\"\nnhc = true\nnhc_sigma_mps = 0.5\ngnss_gate_chi2 = inf\nheading_updates = \"never\"\nzupt_max_gyro_dps = 180\n",
        "f.toml",
    )
    .unwrap();
    let p = &s.estimator_params.es_ins;
    assert_eq!(p.attitude, Attitude::Level);
    assert!(p.nhc && !p.zupt);
    assert_eq!(p.nhc_sigma_mps, 0.5);
    assert_eq!(p.gate.chi2, f64::INFINITY);
    assert_eq!(p.heading_updates, HeadingUpdates::Never);
    assert!((p.zupt_max_gyro_radps - PI).abs() < 1e-12);
    let e = load_scenario_str(
        "name = \"x\"\n[estimators.es-ins]\nzupt_max_gyro_dps = -1\n",
        "f.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("f.toml:3:21: estimators.es-ins.zupt_max_gyro_dps = -1"),
        "{e}"
    );
    assert!(e.contains("finite and > 0"), "{e}");
    let e = load_scenario_str(
        "name = \"x\"\n[estimators.es-ins]\nattitude = \"4d\"\n",
        "f.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("f.toml:3:"), "{e}");
}

#[test]
fn es_ins_gate_old_and_new_spellings_give_the_same_filter() {
    use vdbench_estimator::es_ins::ES_INS_GATE;
    use vdbench_estimator::gate::GateParams;
    let load = |keys: &str| {
        load_scenario_str(
            &format!("name = \"x\"\n[estimators]\nrun = [\"es-ins\"]\n[estimators.es-ins]\n{keys}"),
            "f.toml",
        )
    };
    let old =
        load("gnss_gate_chi2 = 9.21\ngnss_reset_timeout_s = 2.5\ngnss_reset_min_rejections = 4\n")
            .unwrap();
    let new = load("gate = { chi2 = 9.21, reset_after_s = 2.5, min_rejections = 4 }\n").unwrap();
    let want = GateParams {
        chi2: 9.21,
        reset_after_s: 2.5,
        min_rejections: 4,
        ..ES_INS_GATE
    };
    assert_eq!(old.estimator_params.es_ins.gate, want);
    assert_eq!(old.estimator_params.es_ins, new.estimator_params.es_ins);
    assert_eq!(old.estimators, new.estimators);
    // Left-out keys take es-ins' own gate, not the shared default.
    let part = load("gate = { chi2 = 9.21 }\n").unwrap();
    assert_eq!(
        part.estimator_params.es_ins.gate,
        GateParams {
            chi2: 9.21,
            ..ES_INS_GATE
        }
    );
    // A parameter given both ways: an error on the old key, with its line.
    let e = load("gate = { chi2 = 9.21 }\ngnss_gate_chi2 = 13.8\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("f.toml:6:18: estimators.es-ins.gnss_gate_chi2 = 13.8"),
        "{e}"
    );
    assert!(e.contains("estimators.es-ins.gate.chi2"), "{e}");
    // A bad value names the key as the file spells it.
    let e = load("gate = { min_rejections = 0 }\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("estimators.es-ins.gate.min_rejections"), "{e}");
    let e = load("gnss_gate_chi2 = -1\n").unwrap_err().to_string();
    assert!(
        e.starts_with("f.toml:5:18: estimators.es-ins.gnss_gate_chi2 = -1"),
        "{e}"
    );
}

#[test]
fn estimator_keys_map_into_the_params() {
    use vdbench_estimator::cascade::{Combination, IterationRate};
    use vdbench_estimator::gain::{GainProfile, ProfileKind};
    let s = load_scenario_str(
        "name = \"x\"\n[estimators]\nrun = [\"cascade\", \"ins-rts\"]\n[estimators.cascade]\nbeta = 1.35\nn = 4\ncombination = \"inverse_variance\"\nrate = \"gnss\"\ngnss_gain = { kind = \"none\" }\nimu_gain = { g_max = \"inf\" }\n[estimators.ins-ekf]\nbias_states = \"accel_and_gyro\"\ngyro_bias_init_sigma_dps = 2\n",
        "f.toml",
    )
    .unwrap();
    let p = &s.estimator_params.cascade;
    assert_eq!(p.beta.get(), 1.35);
    assert_eq!(p.n, 4);
    assert_eq!(p.combination, Combination::InverseVariance);
    assert_eq!(p.rate, IterationRate::Gnss);
    assert_eq!(p.gnss_gain, GainProfile::none());
    assert_eq!(p.imu_gain.kind, ProfileKind::Binary);
    assert_eq!(p.imu_gain.g_max, f64::INFINITY);
    assert_eq!(
        s.estimator_params.ins_ekf.gyro_bias_init_sigma_radps,
        2f64.to_radians()
    );
    match &s.estimators[..] {
        [EstimatorConfig::Cascade(c), EstimatorConfig::InsRts(r)] => {
            assert_eq!(c, p);
            assert_eq!(r, &s.estimator_params.ins_ekf);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn estimator_errors_are_positioned() {
    assert_eq!(
        err("name = \"x\"\n[estimators.cascade]\nn = 0\n"),
        "f.toml:3:5: estimators.cascade.n = 0: must be an integer in 1..=64"
    );
    assert_eq!(
        err("name = \"x\"\n[estimators.cascade]\ncombination = \"average\"\n"),
        "f.toml:3:15: estimators.cascade.combination = \"average\": must be one of mean, inverse_variance"
    );
    assert_eq!(
        err("name = \"x\"\n[estimators.cascade.gnss_gain]\ng_max = 0.5\n"),
        "f.toml:3:9: estimators.cascade.gnss_gain.g_max = 0.5: must be g_max >= 1 (inf allowed: rejected rows are dropped)"
    );
    assert_eq!(
        err("name = \"x\"\n[estimators.cascade.gnss_gain]\ng_max = \"infinite\"\n"),
        "f.toml:3:9: estimators.cascade.gnss_gain.g_max = \"infinite\": wrong type: expected a number >= 1 or \"inf\""
    );
    assert_eq!(
        err("name = \"x\"\n[estimators.cascade.p0]\nheading_sigma_deg = -2\n"),
        "f.toml:3:21: estimators.cascade.p0.heading_sigma_deg = -2: must be finite and > 0 (°)"
    );
    assert_eq!(
        err("name = \"x\"\n[estimators.cascade]\nbody_q = { jerk_psd = [1.0, 1.0] }\n"),
        "f.toml:3:23: estimators.cascade.body_q.jerk_psd = [1.0, 1.0]: must be an array of exactly 3 numbers"
    );
    assert_eq!(
        err("name = \"x\"\n[estimators.ins-ekf]\nunknown_heading_sigma_deg = 0\n"),
        "f.toml:3:29: estimators.ins-ekf.unknown_heading_sigma_deg = 0: must be finite and > 0 (°)"
    );
    assert_eq!(
        err("name = \"x\"\n[gnss]\nsigma_m = 0\n"),
        "f.toml:3:11: gnss.sigma_m = 0: must be > 0 (m): the estimators weight measurements by 1/σ²"
    );
}

#[test]
fn the_thesis_scenario_files_equal_the_simulator_presets() {
    // vdbench_sim::presets documents that it equals these three files.
    let files = [
        ("straight", STRAIGHT),
        (
            "forward_backward_forward",
            include_str!("../../../scenarios/forward_backward_forward.toml"),
        ),
        ("circle", include_str!("../../../scenarios/circle.toml")),
    ];
    for ((name, text), (preset_name, preset)) in files
        .into_iter()
        .zip(vdbench_sim::presets::thesis_scenarios())
    {
        assert_eq!(name, preset_name);
        let s = load_scenario_str(text, &format!("{name}.toml")).unwrap();
        assert_eq!(s.sim, preset, "{name}.toml");
    }
}
