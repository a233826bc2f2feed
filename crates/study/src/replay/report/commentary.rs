//! The report's commentary: fixed caveats of the method, and statements
//! computed from the numbers.

use std::fmt::Write as _;

use super::ReportContext;
use crate::replay::{GradeChoice, HeadingChoice};

/// The report's commentary: fixed caveats of the method, and statements
/// computed from the numbers.
pub(super) fn commentary(ctx: &ReportContext<'_>) -> String {
    let mut s = String::new();
    rankings(ctx, &mut s);
    inputs(ctx, &mut s);
    caveats(ctx, &mut s);
    s
}

/// Rankings, the comparison with the raw fixes and with `ins-ekf`, and the sway.
fn rankings(ctx: &ReportContext<'_>, s: &mut String) {
    let mc = ctx.mc;
    let mean = |e: &str, m: &str| mc.get(e, m).map_or(f64::NAN, |x| x.mean);
    let list = |f: &dyn Fn(&str) -> Option<String>| -> Vec<String> {
        mc.per_estimator.iter().filter_map(|(n, _)| f(n)).collect()
    };
    // Ranking by dead-reckoning error and by velocity error.
    let mut by = |metric: &str, title: &str| {
        let mut v: Vec<(&str, f64)> = mc
            .per_estimator
            .iter()
            .map(|(n, _)| (n.as_str(), mean(n, metric)))
            .filter(|(_, x)| x.is_finite())
            .collect();
        v.sort_by(|a, b| a.1.total_cmp(&b.1));
        let list: Vec<String> = v.iter().map(|(n, x)| format!("{n} {x:.3}")).collect();
        let _ = writeln!(s, "* **{title}**, best first: {}.", list.join(", "));
    };
    by("dr_rmse_m", "Dead-reckoning position error (m)");
    by("vel_rmse_mps", "Velocity error (m/s)");
    by("vel_u_rmse_mps", "Surge error (m/s)");
    let gnss = mc.gnss_rmse_m.mean;
    let ratio = |n: &str| {
        let p = mean(n, "pos_rmse_m");
        format!("{n} {:.0} %", 100.0 * p / gnss)
    };
    let worse = list(&|n| (mean(n, "pos_rmse_m") >= gnss).then(|| ratio(n)));
    let better = list(&|n| (mean(n, "pos_rmse_m") < gnss).then(|| ratio(n)));
    let _ = writeln!(
        s,
        "* **Against the fixes they fuse** (raw GNSS RMSE {gnss:.3} m; position error as a share of it): \
         better — {}; no better — {}.",
        if better.is_empty() { "none".into() } else { better.join(", ") },
        if worse.is_empty() { "none".into() } else { worse.join(", ") },
    );
    if mc.per_estimator.iter().any(|(n, _)| n == "ins-ekf") {
        let rows = list(&|n| {
            if n == "ins-ekf" {
                return None;
            }
            let d = mc.paired(n, "ins-ekf", "vel_rmse_mps")?;
            let du = mc.paired(n, "ins-ekf", "vel_u_rmse_mps")?;
            d.ci_low
                .is_finite()
                .then(|| format!("{n} {:+.3} (surge {:+.3})", d.mean, du.mean))
        });
        if !rows.is_empty() {
            let _ = writeln!(
                s,
                "* **Velocity against `ins-ekf`**, paired over the same seeds (mean Δ `vel_rmse_mps`, negative = better; \
                 the CIs are in the paired table): {}.",
                rows.join(", ")
            );
        }
    }
    let _ = writeln!(
        s,
        "* **Sway is zero by construction.** The reference heading is the RTK course (ψ = atan2(v_n, v_e) above 1 m/s), \
         so the reference body velocity is (|v|, 0): `vel_v_rmse_mps` measures the estimated sway itself, not an error \
         against a measured sway, and a car's real sideslip (a few tenths of a m/s in tight turns) is counted as error \
         in neither direction. `vel_u_rmse_mps` (surge) is the comparable velocity error."
    );
    let sway = list(&|n| {
        let (vu, vv) = (mean(n, "vel_u_rmse_mps"), mean(n, "vel_v_rmse_mps"));
        (vv > vu).then(|| format!("{n} ({vv:.2} vs {vu:.2} m/s)"))
    });
    if !sway.is_empty() {
        let _ = writeln!(
            s,
            "* **Estimated sway exceeds the surge error** (RMS sideways speed vs surge error) for: {}. The reference \
             has no sway and a car's real sideslip is at most a few tenths of a m/s, so most of this is error.",
            sway.join(", ")
        );
    }
}

/// What the estimators were fed: heading, grade, accelerometer bias, stops.
fn inputs(ctx: &ReportContext<'_>, s: &mut String) {
    let mc = ctx.mc;
    let mean = |e: &str, m: &str| mc.get(e, m).map_or(f64::NAN, |x| x.mean);
    let list = |f: &dyn Fn(&str) -> Option<String>| -> Vec<String> {
        mc.per_estimator.iter().filter_map(|(n, _)| f(n)).collect()
    };
    let _ = writeln!(
        s,
        "* **The reference heading is the course.** Scoring ψ against it charges any sideslip to the estimator; \
         below 1 m/s the course is held, so the heading error at stops reflects the last course."
    );
    let input_psi_deg = ctx.facts.heading_error_rms_rad.to_degrees();
    match ctx.heading {
        HeadingChoice::Gyro => {
            let _ = writeln!(
                s,
                "* **Heading input.** The log has no AHRS: the estimators get the bias-corrected gyro integrated and seeded once \
                 from the GNSS course ({input_psi_deg:.2}° RMS from the reference while moving). Its error is a slow drift, not \
                 the white noise the estimators model with σ = {:.1}°.",
                ctx.assumed.noise.heading_sigma_rad.to_degrees()
            );
        }
        HeadingChoice::Reference => {
            let _ = writeln!(
                s,
                "* **Heading input (semi-synthetic).** The estimators get the reference heading plus white noise of the σ \
                 they assume ({input_psi_deg:.2}° RMS from the reference while moving)."
            );
        }
    }
    let lag = list(&|n| {
        let psi = mean(n, "heading_rmse_deg");
        (psi.is_finite() && input_psi_deg.is_finite() && psi > 2.0 * input_psi_deg).then(|| {
            format!(
                "{n} ({psi:.2}°, yaw rate {:.2} °/s)",
                mean(n, "yaw_rate_rmse_dps")
            )
        })
    });
    if !lag.is_empty() {
        let _ = writeln!(
            s,
            "* **Heading lag.** Heading error more than twice that of the heading input: {}. These filters smooth ψ and \
             r more than the vehicle's yaw dynamics allow (the gyro reaches {:.1} °/s on this log).",
            lag.join(", "),
            ctx.facts.max_yaw_rate_radps.to_degrees()
        );
    }
    let _ = writeln!(
        s,
        "* **Road grade.** {}",
        match ctx.grade {
            GradeChoice::None => "Not compensated: the planar model has no pitch, so on a grade θ the levelled forward \
                specific force carries g·sin θ, which the planar estimators integrate as acceleration (`es-ins` \
                mechanises in 3D and removes gravity with its own attitude).",
            GradeChoice::Reference => "ORACLE: compensated with g·sin θ from the reference's vertical velocity; \
                without it a grade θ puts g·sin θ into the planar estimators' a_x.",
        }
    );
    if !ctx.ablation.is_empty() {
        let _ = writeln!(
            s,
            "* **Ablation.** The table above reruns the same seeds with one choice flipped each ({} variants).",
            ctx.ablation.len()
        );
    }
    let _ = writeln!(
        s,
        "* **An accelerometer bias the static start does not show.** While driving straight the levelled IMU reads \
         a_x {:+.3} and a_y {:+.3} m/s² more than the reference acceleration (mean over {} samples) — most likely road \
         camber and a vehicle attitude different from where the levelling was taken. Estimators without bias states \
         integrate it; `ins-ekf-bias` / `ins-rts-bias` carry accelerometer and gyro bias states.",
        ctx.facts.straight_bias_mps2[0], ctx.facts.straight_bias_mps2[1], ctx.facts.straight_samples
    );
    let _ = writeln!(
        s,
        "* **Stops on slopes.** At the stops after the start ({:.1} s in all) the levelled IMU reads a_x {:+.3}, \
         a_y {:+.3} m/s² on average: a car standing on a slope reads g·sin θ, and no grade compensation applies at \
         rest (the grade is taken from the velocity). {}",
        ctx.facts.stop_duration_s,
        ctx.facts.stop_mean_mps2[0],
        ctx.facts.stop_mean_mps2[1],
        if ctx.with_zupt.is_empty() {
            "None of the estimators run has a zero-velocity update, so each stop becomes a velocity drift \
             (visible in the velocity figure of `--plot`)."
                .to_string()
        } else {
            format!(
                "{} detect stops from the IMU and apply a zero-velocity update; the others integrate each stop \
                 as a velocity drift.",
                ctx.with_zupt.join(", ")
            )
        }
    );
}

/// Consistency, IMU noise and what is semi-synthetic.
fn caveats(ctx: &ReportContext<'_>, s: &mut String) {
    let mc = ctx.mc;
    let mean = |e: &str, m: &str| mc.get(e, m).map_or(f64::NAN, |x| x.mean);
    let list = |f: &dyn Fn(&str) -> Option<String>| -> Vec<String> {
        mc.per_estimator.iter().filter_map(|(n, _)| f(n)).collect()
    };
    let nees = list(&|n| Some(format!("{n} {:.1}", mean(n, "nees_pos"))));
    let _ = writeln!(
        s,
        "* **Consistency.** Mean position NEES (ideal 2): {}. Above 2 the filter's covariance understates its \
         error — here because the real IMU error is neither white nor as small as assumed.",
        nees.join(", ")
    );
    let st = ctx.facts.static_noise;
    let _ = writeln!(
        s,
        "* **IMU noise.** At rest the 20 Hz stream's accelerometer σ is {} m/s² and the gyro σ {} °/s; while driving, the \
         accelerometer differs from the reference acceleration by {:.3} m/s² RMS (grade, vibration, lever arm, the \
         mount yaw's residual error, the reference's own differentiation noise) and the gyro by {:.3} °/s. The planar \
         model has no term for most of that, so a filter tuned to the at-rest σ over-trusts its IMU while moving.",
        st.map_or("-".into(), |x| format!("{:.4}", x.accel_sigma_mps2)),
        st.map_or("-".into(), |x| format!("{:.4}", x.gyro_sigma_radps.to_degrees())),
        ctx.facts.residual.accel_sigma_mps2,
        ctx.facts.residual.gyro_sigma_radps.to_degrees()
    );
    let gnss = match &ctx.data.gnss_source {
        vdbench_replay::GnssSource::AsRecorded => {
            "The GNSS is the receiver's own, as recorded.".to_string()
        }
        vdbench_replay::GnssSource::Degraded { .. } => format!(
            "The GNSS errors are simulated (white{} on a cm-level track), so the GNSS is better behaved than a real \
             single-frequency receiver (no multipath, no correlated error unless asked for).",
            if ctx.gnss_desc.contains("Gauss") { " plus Gauss–Markov" } else { "" }
        ),
    };
    let oracle = if ctx.oracle.is_empty() {
        "The mount, the levelling, the stops and the heading come from the robot's own data; the reference is read \
         by the scorer only."
            .to_string()
    } else {
        format!("ORACLE inputs: {}.", ctx.oracle.join(", "))
    };
    let _ = writeln!(
        s,
        "* **What is real.** {gnss} {oracle} The IMU, the vehicle motion and the timing are real."
    );
    let _ = writeln!(
        s,
        "* **Confidence intervals** cover the GNSS noise draw on this one drive; they say nothing about other drives, \
         vehicles or IMUs."
    );
}
