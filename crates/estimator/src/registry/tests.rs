use super::*;
use crate::resolved::{DEFAULT_RUN, ESTIMATOR_NAMES};
use crate::{driver, GnssFix, ImuSample, SensorNoise};

#[test]
fn names_and_defaults_come_from_the_entries() {
    let r = Registry::builtin();
    assert_eq!(r.names(), ESTIMATOR_NAMES.to_vec());
    assert_eq!(
        ESTIMATOR_NAMES,
        ["cascade", "naive-ca", "ins-ekf", "ins-rts", "es-ins"]
    );
    assert_eq!(DEFAULT_RUN, ["cascade", "naive-ca", "ins-ekf", "ins-rts"]);
    assert!(r.is_offline("ins-rts") && !r.is_offline("ins-ekf") && !r.is_offline("x"));
    // A named variant has its base filter's timing.
    assert!(r.is_offline("ins-rts-bias") && !r.is_offline("ins-ekf-bias"));
    assert!(!r.is_offline("cascade-b1.35") && !r.is_offline("es-ins-nozupt"));
    let base = ResolvedEstimators::default();
    for e in r.entries() {
        // Every entry's configuration carries its name, and names its table.
        assert_eq!((e.config)(&base).name(), e.name);
        assert!(e.table.is_some(), "{}", e.name);
        assert_eq!((e.config)(&base).is_offline(), e.timing == Timing::Offline);
    }
}

#[test]
fn es_ins_variants_doc_spells_the_ablations() {
    let doc = Registry::builtin()
        .get("es-ins")
        .map(|e| e.variants_doc)
        .unwrap();
    let suffixes: Vec<&str> = crate::ES_INS_ABLATIONS.iter().map(|(s, _)| *s).collect();
    assert_eq!(doc, format!("es-ins{{{}}}", suffixes.join(",")));
}

#[test]
fn variants_resolve_and_refuse_like_before() {
    let r = Registry::builtin();
    let base = ResolvedEstimators::default();
    match r.resolve("cascade-b1.35", &base) {
        Ok(EstimatorConfig::Cascade(p)) => assert_eq!(p.beta.get(), 1.35),
        other => panic!("{other:?}"),
    }
    for bad in [
        "cascade-bx",
        "cascade-b-1",
        "cascade-binf",
        "cascade-b1-bias",
    ] {
        assert!(
            matches!(r.resolve(bad, &base), Err(VariantError::Invalid(m)) if m.contains("β must be")),
            "{bad}"
        );
    }
    for unknown in ["kalman", "naive-ca-bias", "es-ins-nope", "es-ins-bias"] {
        assert_eq!(
            r.resolve(unknown, &base),
            Err(VariantError::Unknown),
            "{unknown}"
        );
    }
    assert!(matches!(
        r.resolve("ins-rts-bias", &base),
        Ok(EstimatorConfig::InsRts(_))
    ));
    assert!(matches!(
        r.resolve("es-ins-nogate", &base),
        Ok(EstimatorConfig::EsIns(p)) if p.gate.chi2 == f64::INFINITY
    ));
}

use super::testing::HOLD_FIX;

#[test]
fn a_registered_entry_resolves_by_name_and_runs_through_the_driver() {
    let r = Registry::builtin().with(HOLD_FIX);
    assert_eq!(r.names().last(), Some(&"hold-fix"));
    let base = ResolvedEstimators::default();
    let config = r.resolve("hold-fix", &base).unwrap();
    assert!(Registry::builtin().resolve("hold-fix", &base).is_err());
    let mut est = config.try_build(&SensorNoise::default()).unwrap();
    let fix = |t_s: f64, x_m: f64| GnssFix::position(t_s, x_m, -x_m);
    let imu: Vec<ImuSample> = (0..40)
        .map(|i| driver::still_imu(0.05 * f64::from(i)))
        .collect();
    let mut out = Vec::new();
    driver::run_streams(&mut *est, &[fix(0.0, 1.0), fix(1.0, 2.0)], &imu, &mut |e| {
        out.push(*e)
    })
    .unwrap();
    assert_eq!(out.len(), 40);
    assert_eq!((out[0].x_m, out[39].x_m, out[39].y_m), (1.0, 2.0, -2.0));
}

#[test]
#[should_panic(expected = "registered twice")]
fn a_name_registers_once() {
    let _ = Registry::builtin().with(EstimatorEntry {
        name: "cascade",
        ..HOLD_FIX
    });
}
