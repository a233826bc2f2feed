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
