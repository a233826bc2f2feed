use super::*;

#[test]
fn estimator_fields_in_radians_map_to_degree_keys() {
    let deg = 180.0 / std::f64::consts::PI;
    assert_eq!(
        file_key_of_estimator_field("estimators.cascade", "p0.heading_sigma_rad"),
        ("estimators.cascade.p0.heading_sigma_deg".to_string(), deg)
    );
    assert_eq!(
        file_key_of_estimator_field("estimators.cascade", "p0.yaw_accel_sigma_radps2"),
        (
            "estimators.cascade.p0.yaw_accel_sigma_dps2".to_string(),
            deg
        )
    );
    assert_eq!(
        file_key_of_estimator_field("estimators.ins-ekf", "gyro_bias_rw_radps_per_sqrt_s"),
        (
            "estimators.ins-ekf.gyro_bias_rw_dps_per_sqrt_s".to_string(),
            deg
        )
    );
    assert_eq!(
        file_key_of_estimator_field("estimators.cascade", "body_q.density[3]"),
        ("estimators.cascade.body_q.density[3]".to_string(), 1.0)
    );
}

/// The improvement variants' TOML strings (crate README of
/// vdbench-estimator, "Variants"): each maps to its enum value, left out
/// they are the thesis defaults, and a wrong string names the allowed ones.
#[test]
fn cascade_variant_strings_map_to_the_enums() {
    let load = |body: &str| {
        super::super::load_scenario_str(
            &format!("name = \"x\"\n[estimators.cascade]\n{body}"),
            "f.toml",
        )
    };
    let p = load(
        "body_frame = \"rotating\"\nvelocity_gain = \"fresh_only\"\n\
         hybrid_twist_variance = \"body_posterior_per_fix\"\n",
    )
    .unwrap()
    .estimator_params
    .cascade;
    assert_eq!(p.body_frame, BodyFrame::Rotating);
    assert_eq!(p.velocity_gain, VelocityGain::FreshOnly);
    assert_eq!(
        p.hybrid_twist_variance,
        HybridTwistVariance::BodyPosteriorPerFix
    );
    for (text, want) in [
        ("same_as_gnss", VelocityGain::SameAsGnss),
        ("fresh_then_trapezoid", VelocityGain::FreshThenTrapezoid),
        ("never", VelocityGain::Never),
    ] {
        let p = load(&format!("velocity_gain = \"{text}\"\n")).unwrap();
        assert_eq!(p.estimator_params.cascade.velocity_gain, want, "{text}");
    }
    for (text, want) in [
        ("pseudo_measurement", HybridTwistVariance::PseudoMeasurement),
        ("body_posterior", HybridTwistVariance::BodyPosterior),
    ] {
        let p = load(&format!("hybrid_twist_variance = \"{text}\"\n")).unwrap();
        assert_eq!(
            p.estimator_params.cascade.hybrid_twist_variance, want,
            "{text}"
        );
    }
    let p = load("body_frame = \"thesis\"\n").unwrap();
    assert_eq!(p.estimator_params.cascade, CascadeParams::default());
    let e = load("body_frame = \"rotating_frame\"\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("must be one of thesis, rotating"), "{e}");
    let e = load("velocity_gain = \"fresh\"\n").unwrap_err().to_string();
    assert!(
        e.contains("same_as_gnss, fresh_only, fresh_then_trapezoid, never"),
        "{e}"
    );
}

/// scenarios/variants/cascade_improved_*.toml spell out
/// `CascadeParams::improved()`.
#[test]
fn improved_scenario_files_are_the_preset() {
    for (name, text) in [
        (
            "straight",
            include_str!("../../../../scenarios/variants/cascade_improved_straight.toml"),
        ),
        (
            "circle",
            include_str!("../../../../scenarios/variants/cascade_improved_circle.toml"),
        ),
        (
            "forward_backward_forward",
            include_str!(
                "../../../../scenarios/variants/cascade_improved_forward_backward_forward.toml"
            ),
        ),
    ] {
        let s = super::super::load_scenario_str(text, "f.toml").unwrap();
        assert_eq!(
            s.estimator_params.cascade,
            CascadeParams::improved(),
            "{name}"
        );
        assert_eq!(s.name, format!("cascade_improved_{name}"));
    }
}

#[test]
fn gain_tables_start_from_their_kind() {
    let t = GainTable {
        kind: Some(ProfileKind::Binary),
        g_max: Some(GMax(f64::INFINITY)),
        ..Default::default()
    };
    let g = gain(&Some(t), GainProfile::sliding_default());
    assert_eq!(
        g,
        GainProfile {
            g_max: f64::INFINITY,
            ..GainProfile::binary_default()
        }
    );
    let t = GainTable {
        c_half: Some(0.2),
        ..Default::default()
    };
    let g = gain(&Some(t), GainProfile::sliding_default());
    assert_eq!(
        g,
        GainProfile {
            c_half: 0.2,
            ..GainProfile::sliding_default()
        }
    );
    assert_eq!(gain(&None, GainProfile::none()), GainProfile::none());
}

/// A test-only estimator added the way a built-in one is (its code plus one
/// registry entry, ARCHITECTURE.md "Adding an estimator"): it holds the last
/// fix. Config, the pipeline and the driver take it without a line changed.
/// The top-level fields of a `{:#?}` rendering, each with its text.
fn debug_fields(pretty: &str) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = Vec::new();
    for line in pretty.lines().skip(1) {
        match line.strip_prefix("    ") {
            Some(rest) if !rest.starts_with(' ') && rest.contains(": ") => {
                let (k, v) = rest.split_once(": ").unwrap_or((rest, ""));
                out.push((k.to_string(), v.to_string()));
            }
            _ => {
                if let Some(last) = out.last_mut() {
                    last.1.push_str(line);
                }
            }
        }
    }
    out
}

/// The fields of `got` equal to those of `default` (none, when every key
/// reached its field).
fn unset_fields<T: std::fmt::Debug>(got: &T, default: &T) -> Vec<String> {
    let d = debug_fields(&format!("{default:#?}"));
    let g = debug_fields(&format!("{got:#?}"));
    assert_eq!(d.len(), g.len());
    d.iter()
        .zip(&g)
        .filter(|(a, b)| a == b)
        .map(|(a, _)| a.0.clone())
        .collect()
}

/// `resolve_*` start from the estimator's `Default` and write the keys over
/// it, so a key missing from an `overlay!` list would silently keep its
/// default: every key set to a value that is not its default must change
/// every field.
#[test]
fn every_key_reaches_its_field() {
    let text = "name = \"x\"\n\
        [estimators.cascade]\n\
        gnss_gain = { kind = \"binary\", g_max = 7 }\n\
        imu_gain = { kind = \"sliding\", g_max = 7 }\n\
        psi_ref = \"midpoint\"\nn = 3\nbeta = 1.2\ntrapezoid_frame = \"rotating\"\n\
        combination = \"inverse_variance\"\nbody_model = \"second_order\"\n\
        body_frame = \"rotating\"\nvelocity_gain = \"never\"\n\
        hybrid_twist_variance = \"body_posterior\"\nhybrid_model = \"ekf_jacobian\"\n\
        rate = \"gnss\"\nbody_q = { density = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5] }\n\
        hybrid_q = { density = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5] }\n\
        p0 = { position_sigma_m = 1.5, heading_sigma_deg = 3, velocity_sigma_mps = 2, \
               yaw_rate_sigma_dps = 4, accel_sigma_mps2 = 0.5, yaw_accel_sigma_dps2 = 7 }\n\
        update_path = \"dense\"\ngate = { chi2 = 9 }\n\
        [estimators.naive-ca]\n\
        model = \"second_order\"\n\
        process_noise = { jerk_psd = [0.5, 0.5, 0.5] }\n\
        gnss_gain = { kind = \"binary\", g_max = 7 }\n\
        imu_gain = { kind = \"sliding\", g_max = 7 }\n\
        init_vel_sigma_mps = 3.3\ninit_yaw_accel_sigma_dps2 = 3.3\n\
        unknown_heading_sigma_deg = 33\ngate = { chi2 = 9 }\n\
        [estimators.ins-ekf]\n\
        bias_states = \"accel_and_gyro\"\ninit_vel_sigma_mps = 3.3\n\
        unknown_heading_sigma_deg = 33\naccel_bias_init_sigma_mps2 = 0.33\n\
        gyro_bias_init_sigma_dps = 3.3\naccel_bias_rw_mps2_per_sqrt_s = 0.033\n\
        gyro_bias_rw_dps_per_sqrt_s = 0.033\ngate = { chi2 = 9 }\n\
        [estimators.es-ins]\n\
        attitude = \"level\"\nimu_noise = \"sensor\"\n\
        accel_noise_density_mps2_per_sqrt_hz = 0.033\ngyro_noise_density_dps_per_sqrt_hz = 0.33\n\
        bias_states = false\naccel_bias_init_sigma_mps2 = 0.033\ngyro_bias_init_sigma_dps = 0.33\n\
        accel_bias_rw_mps2_per_sqrt_s = 0.0033\ngyro_bias_rw_dps_per_sqrt_s = 0.0033\n\
        init_vel_sigma_mps = 3.3\ninit_tilt_sigma_deg = 3.3\nunknown_heading_sigma_deg = 33\n\
        gnss_vel_sigma_mps = 0.33\ngate = { chi2 = 9 }\nnhc = true\nnhc_sigma_mps = 0.33\n\
        constraint_interval_s = 0.33\nzupt = true\nzupt_sigma_mps = 0.033\nzupt_window_s = 0.33\n\
        zupt_max_accel_std_mps2 = 0.033\nzupt_max_gyro_dps = 3.3\nzupt_max_speed_mps = 0.33\n\
        vertical_vel_sigma_mps = 3.3\nheading_updates = \"always\"\ngravity_mps2 = 9.81\n";
    let p = crate::load_scenario_str(text, "f.toml")
        .unwrap()
        .estimator_params;
    let d = ResolvedEstimators::default();
    assert_eq!(unset_fields(&p.cascade, &d.cascade), Vec::<String>::new());
    assert_eq!(
        unset_fields(&p.cascade.p0, &d.cascade.p0),
        Vec::<String>::new()
    );
    assert_eq!(unset_fields(&p.naive_ca, &d.naive_ca), Vec::<String>::new());
    assert_eq!(unset_fields(&p.ins_ekf, &d.ins_ekf), Vec::<String>::new());
    assert_eq!(unset_fields(&p.es_ins, &d.es_ins), Vec::<String>::new());
}

mod added_estimator {
    use crate::{load_scenario_str, load_scenario_str_in};
    use vdbench_estimator::registry::testing::HOLD_FIX;
    use vdbench_estimator::registry::Registry;
    fn straight_running(run: &str) -> String {
        let text = include_str!("../../../../scenarios/straight.toml");
        let line = r#"run = ["cascade", "naive-ca", "ins-ekf", "ins-rts"]"#;
        assert!(text.contains(line));
        text.replace(line, &format!("run = {run}"))
    }

    #[test]
    fn a_registered_estimator_validates_from_toml_and_runs_through_the_driver() {
        let text = straight_running(r#"["hold-fix", "cascade"]"#);
        let registry = Registry::builtin().with(HOLD_FIX);
        let s = load_scenario_str_in(&text, "straight.toml", &registry).unwrap();
        let names: Vec<&str> = s.estimators.iter().map(|e| e.name()).collect();
        assert_eq!(names, ["hold-fix", "cascade"]);
        let traces = vdbench_sweep::pipeline::run_once_with_traces(&s.run_spec(), 7).unwrap();
        let (name, estimates) = &traces.estimates[0];
        assert_eq!(name, "hold-fix");
        let fixes = &traces.sim.gnss;
        assert!(!estimates.is_empty());
        let last = estimates.last().unwrap();
        let fix = fixes.iter().rev().find(|f| f.t_s <= last.t_s).unwrap();
        assert_eq!((last.x_m, last.y_m), (fix.x_m, fix.y_m));
    }

    #[test]
    fn without_its_entry_the_name_is_refused_with_the_registry_names() {
        let text = straight_running(r#"["hold-fix"]"#);
        let err = load_scenario_str(&text, "straight.toml")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("one of cascade, naive-ca, ins-ekf, ins-rts, es-ins"),
            "{err}"
        );
        let registry = Registry::builtin().with(HOLD_FIX);
        let err = load_scenario_str_in(&straight_running(r#"["nope"]"#), "s.toml", &registry)
            .unwrap_err()
            .to_string();
        assert!(err.contains("es-ins, hold-fix"), "{err}");
    }
}
