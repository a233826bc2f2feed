//! Every validation rule: the error names the dotted field, the value and the
//! allowed range in words.

use vdbench_sim::{
    simulate, GaussMarkovParams, ImuBiasParams, Outage, OutlierParams, SimError, SimScenario,
};

use crate::common::seg;

const POS: &str = "> 0 and finite";
const NONNEG: &str = ">= 0 and finite";
const FIN: &str = "finite";
const PROB: &str = "[0, 1]";

/// A scenario with every optional table on, two forcing segments and an
/// outage, so that every rule has something to act on; valid as is.
fn full() -> SimScenario {
    let mut sc = SimScenario {
        forcing: vec![
            seg(0.0, 10.0, 20.0, 0.0, 0.0),
            seg(5.0, 20.0, 0.0, 1.0, 1.0),
        ],
        ..SimScenario::default()
    };
    sc.gnss.gauss_markov = Some(GaussMarkovParams::default());
    sc.gnss.outages = vec![Outage {
        t_start_s: 3.0,
        t_end_s: 4.0,
    }];
    sc.gnss.outliers = Some(OutlierParams::default());
    sc.imu.bias = Some(ImuBiasParams::default());
    sc
}

type Mutation = fn(&mut SimScenario, f64);

fn gm(s: &mut SimScenario) -> &mut GaussMarkovParams {
    s.gnss.gauss_markov.as_mut().unwrap()
}
fn ol(s: &mut SimScenario) -> &mut OutlierParams {
    s.gnss.outliers.as_mut().unwrap()
}
fn bias(s: &mut SimScenario) -> &mut ImuBiasParams {
    s.imu.bias.as_mut().unwrap()
}

/// The fields that must be > 0 and finite.
fn positive() -> Vec<(&'static str, Mutation)> {
    vec![
        ("vehicle.mass_kg", |s, v| s.vehicle.mass_kg = v),
        ("vehicle.inertia_kgm2", |s, v| s.vehicle.inertia_kgm2 = v),
        ("gnss.rate_hz", |s, v| s.gnss.rate_hz = v),
        ("gnss.gauss_markov.tau_s", |s, v| gm(s).tau_s = v),
        ("imu.rate_hz", |s, v| s.imu.rate_hz = v),
        ("sim.dt_s", |s, v| s.sim.dt_s = v),
        ("sim.duration_s", |s, v| s.sim.duration_s = v),
    ]
}

/// The fields that must be >= 0 and finite.
fn non_negative() -> Vec<(&'static str, Mutation)> {
    vec![
        ("vehicle.damping_surge_nspm", |s, v| {
            s.vehicle.damping_surge_nspm = v
        }),
        ("vehicle.damping_sway_nspm", |s, v| {
            s.vehicle.damping_sway_nspm = v
        }),
        ("vehicle.damping_yaw_nmsprad", |s, v| {
            s.vehicle.damping_yaw_nmsprad = v
        }),
        ("forcing[1].t_start_s", |s, v| s.forcing[1].t_start_s = v),
        ("gnss.sigma_m", |s, v| s.gnss.sigma_m = v),
        ("gnss.gauss_markov.sigma_m", |s, v| gm(s).sigma_m = v),
        ("gnss.outliers.magnitude_m", |s, v| ol(s).magnitude_m = v),
        ("imu.heading_sigma_rad", |s, v| s.imu.heading_sigma_rad = v),
        ("imu.gyro_sigma_radps", |s, v| s.imu.gyro_sigma_radps = v),
        ("imu.accel_sigma_mps2", |s, v| s.imu.accel_sigma_mps2 = v),
        ("imu.bias.accel_bias_rw_mps2_per_sqrt_s", |s, v| {
            bias(s).accel_bias_rw_mps2_per_sqrt_s = v
        }),
        ("imu.bias.gyro_bias_rw_radps_per_sqrt_s", |s, v| {
            bias(s).gyro_bias_rw_radps_per_sqrt_s = v
        }),
    ]
}

/// The fields that take any finite value.
fn finite() -> Vec<(&'static str, Mutation)> {
    vec![
        ("forcing[0].fx_n", |s, v| s.forcing[0].fx_n = v),
        ("forcing[0].fy_n", |s, v| s.forcing[0].fy_n = v),
        ("forcing[1].mz_nm", |s, v| s.forcing[1].mz_nm = v),
        ("initial.x_m", |s, v| s.initial.x_m = v),
        ("initial.y_m", |s, v| s.initial.y_m = v),
        ("initial.psi_rad", |s, v| s.initial.psi_rad = v),
        ("initial.u_mps", |s, v| s.initial.u_mps = v),
        ("initial.v_mps", |s, v| s.initial.v_mps = v),
        ("initial.r_radps", |s, v| s.initial.r_radps = v),
        ("gnss.outages[0].t_start_s", |s, v| {
            s.gnss.outages[0].t_start_s = v
        }),
        ("imu.bias.accel_bias_mps2[0]", |s, v| {
            bias(s).accel_bias_mps2[0] = v
        }),
        ("imu.bias.accel_bias_mps2[1]", |s, v| {
            bias(s).accel_bias_mps2[1] = v
        }),
        ("imu.bias.gyro_bias_radps", |s, v| {
            bias(s).gyro_bias_radps = v
        }),
    ]
}

/// (field, mutation, bad values, allowed text): each field of a class above
/// with that class's bad values, then the rules with bounds of their own.
fn rules() -> Vec<(&'static str, Mutation, Vec<f64>, String)> {
    let nan = f64::NAN;
    let inf = f64::INFINITY;
    let classes = [
        (positive(), vec![0.0, -1.0, nan, inf, -inf], POS),
        (non_negative(), vec![-0.1, nan, inf, -inf], NONNEG),
        (finite(), vec![nan, inf, -inf], FIN),
    ];
    let mut rules: Vec<_> = classes
        .into_iter()
        .flat_map(|(fields, bad, allowed)| {
            fields
                .into_iter()
                .map(move |(field, mutate)| (field, mutate, bad.clone(), allowed.to_string()))
        })
        .collect();
    rules.extend(own_bounds());
    rules
}

/// The rules whose allowed range is not one of the classes'.
fn own_bounds() -> Vec<(&'static str, Mutation, Vec<f64>, String)> {
    let nan = f64::NAN;
    let inf = f64::INFINITY;
    vec![
        (
            "forcing[1].t_end_s",
            |s, v| s.forcing[1].t_end_s = v,
            vec![5.0, 4.0, nan, inf],
            "> forcing[1].t_start_s (= 5) and finite".into(),
        ),
        (
            "gnss.outages[0].t_end_s",
            |s, v| s.gnss.outages[0].t_end_s = v,
            vec![3.0, 2.0, nan, inf],
            "> gnss.outages[0].t_start_s (= 3) and finite".into(),
        ),
        (
            "gnss.outliers.probability",
            |s, v| ol(s).probability = v,
            vec![-0.1, 1.5, nan, inf],
            PROB.into(),
        ),
        // Cross-field rules.
        (
            "sim.dt_s",
            |s, v| s.sim.dt_s = v,
            vec![0.051, 0.5],
            "<= 1 / imu.rate_hz (= 0.05 s, one IMU period)".into(),
        ),
        (
            "sim.dt_s",
            |s, v| {
                s.gnss.rate_hz = 200.0;
                s.imu.rate_hz = 100.0;
                s.sim.dt_s = v
            },
            vec![0.006, 0.01],
            "<= 1 / gnss.rate_hz (= 0.005 s, one GNSS period)".into(),
        ),
        (
            "sim.duration_s",
            |s, v| s.sim.duration_s = v,
            vec![0.999, 0.5, 1e-9],
            ">= 1 / gnss.rate_hz (= 1 s, one GNSS period)".into(),
        ),
        (
            "sim.duration_s",
            |s, v| {
                s.gnss.rate_hz = 100.0;
                s.imu.rate_hz = 100.0;
                s.sim.dt_s = 0.01;
                s.sim.duration_s = v
            },
            vec![1e5 + 1.0, 1e300],
            "<= 1e7 / gnss.rate_hz (= 100000 s, at most 1e7 GNSS samples)".into(),
        ),
        (
            "sim.duration_s",
            |s, v| s.sim.duration_s = v,
            vec![500_001.0],
            "<= 1e7 / imu.rate_hz (= 500000 s, at most 1e7 IMU samples)".into(),
        ),
        (
            "sim.dt_s",
            |s, v| {
                s.sim.duration_s = 100_000.0;
                s.sim.dt_s = v
            },
            vec![1e-5, 5e-5],
            ">= sim.duration_s / 1e9 (= 0.0001 s, at most 1e9 steps)".into(),
        ),
    ]
}

#[test]
fn the_full_scenario_is_valid() {
    assert_eq!(full().validate(), Ok(()));
}

#[test]
fn every_rule_names_field_value_and_allowed_range() {
    for (field, mutate, values, allowed) in rules() {
        for v in values {
            let mut sc = full();
            mutate(&mut sc, v);
            let err = sc.validate().expect_err(&format!("{field} = {v} accepted"));
            let SimError::InvalidParameter {
                field: f,
                value,
                allowed: a,
            } = &err
            else {
                panic!("unexpected error {err:?}");
            };
            assert_eq!(f, field, "for {field} = {v}: {err}");
            assert_eq!(a, &allowed, "for {field} = {v}");
            assert!(
                value.to_bits() == v.to_bits(),
                "{field}: value {value} vs {v}"
            );
            let msg = err.to_string();
            assert!(msg.contains(field) && msg.contains(&allowed), "{msg}");
            // simulate validates first and returns the same error.
            let sim_err = simulate(&sc, 0).map(|_| ()).expect_err("simulate accepted");
            assert_eq!(sim_err.to_string(), msg);
        }
    }
}

#[test]
fn boundary_values_that_are_allowed() {
    let ok: Vec<(&str, Mutation, f64)> = vec![
        ("damping 0", |s, v| s.vehicle.damping_surge_nspm = v, 0.0),
        ("forcing t_start 0", |s, v| s.forcing[1].t_start_s = v, 0.0),
        ("σ = 0", |s, v| s.gnss.sigma_m = v, 0.0),
        ("probability 0", |s, v| ol(s).probability = v, 0.0),
        ("probability 1", |s, v| ol(s).probability = v, 1.0),
        (
            "negative outage start",
            |s, v| s.gnss.outages[0].t_start_s = v,
            -2.0,
        ),
        ("dt = IMU period", |s, v| s.sim.dt_s = v, 0.05),
        ("duration = GNSS period", |s, v| s.sim.duration_s = v, 1.0),
        ("negative bias", |s, v| bias(s).gyro_bias_radps = v, -0.5),
        (
            "forcing beyond the run",
            |s, v| s.forcing[1].t_end_s = v,
            1e6,
        ),
    ];
    for (what, mutate, v) in ok {
        let mut sc = full();
        mutate(&mut sc, v);
        assert_eq!(sc.validate(), Ok(()), "{what}");
    }
}
