//! Adaptive covariance-gain profiles (SPEC §3.1; thesis §3.2, eqs 25–27).
//!
//! A filter iterates faster than its slowest sensor, so most iterations see a
//! *held* sample. Multiplying that sensor's measurement-noise row by a gain
//! G(Δt) ≥ 1 (eq 27: R' = R·G) lowers the weight of a stale sample instead of
//! feeding the same number to the filter at full weight (the "staircase" of the
//! thesis's Figure 7).
//!
//! * [`ProfileKind::Sliding`] — eq 25: a smoothing ramp from G_max down to 1,
//!   a scaling ramp from 1 back up to G_max, then the rejected region at G_max.
//!   The thesis uses it for the GNSS rows.
//! * [`ProfileKind::Binary`] — G = 1 on the iteration a sample arrives, G_max
//!   otherwise (the thesis's IMU rows; equal to a sliding profile with
//!   t1 = t2 = 0, which is how the thesis describes it).
//! * [`ProfileKind::None`] — G = 1 always: a held sample is reused at full
//!   weight every iteration (the unmitigated staircase of Figure 7).
//!
//! # An infinite G_max
//!
//! SPEC §3.1 allows `g_max = inf`, meaning "rows in the rejected region are
//! dropped" (true update limiting: an infinite variance makes the Kalman core
//! skip the row). Read literally, eq 25 would then give ∞·2^(…) = ∞ in the
//! smoothing and scaling regions too and drop *every* row, fresh samples
//! included, so the ramps need a definition of their own.
//!
//! **Decision:** with an infinite G_max the ramps are flattened to 1: the
//! profile becomes an acceptance window — G = 1 for 0 ≤ Δt < t1 + t2, row
//! dropped afterwards. For the binary kind this is exactly the thesis's
//! "update limiting" (G = 1 on a fresh sample, the row dropped otherwise). The
//! finite-G_max curve is unchanged; in particular G(0) = G_max there, as the
//! thesis's worked values require (a fresh fix enters at G_max and is trusted
//! fully only from the next iteration on).

use crate::param_error::check_nonneg;
use crate::ParamError;
use vdbench_types::portable;

/// Which covariance-gain curve a sensor's rows follow (SPEC §3.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum ProfileKind {
    /// Eq 25: smoothing, scaling and rejected regions.
    Sliding,
    /// G = 1 when a fresh sample arrived this iteration, G_max otherwise.
    Binary,
    /// G = 1 always (no mitigation; thesis Figure 7).
    None,
}

/// A covariance-gain profile: the curve and its four designer constants (eq 26).
///
/// The windows scale with the sensor period T: t1 = `c_smooth`·T,
/// t2 = `c_scale`·T, half lives h1 = `c_half`·t1 and h2 = `c_half`·t2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainProfile {
    /// The curve.
    pub kind: ProfileKind,
    /// Maximum gain G_max (dimensionless, ≥ 1). May be `f64::INFINITY`: rows in
    /// the rejected region are then dropped and the ramps are flattened to 1
    /// (see the module docs). Thesis default 10.
    pub g_max: f64,
    /// Length of the smoothing region as a fraction of the sensor period
    /// (t1 = c_smooth·T). Thesis default 0.15.
    pub c_smooth: f64,
    /// Length of the scaling region as a fraction of the sensor period
    /// (t2 = c_scale·T). Thesis default 0.1.
    pub c_scale: f64,
    /// Half life of each ramp as a fraction of its region's length
    /// (h1 = c_half·t1, h2 = c_half·t2). Thesis default 0.1.
    pub c_half: f64,
}

impl Default for GainProfile {
    /// The thesis's GNSS profile, [`GainProfile::sliding_default`].
    fn default() -> Self {
        Self::sliding_default()
    }
}

impl GainProfile {
    /// The thesis's sliding profile (eq 26 defaults): G_max = 10,
    /// c_smooth = 0.15, c_scale = 0.1, c_half = 0.1. Used for the GNSS rows.
    pub fn sliding_default() -> Self {
        Self {
            kind: ProfileKind::Sliding,
            g_max: 10.0,
            c_smooth: 0.15,
            c_scale: 0.1,
            c_half: 0.1,
        }
    }

    /// The thesis's binary profile: G = 1 on a fresh sample, G_max = 10
    /// otherwise (the window constants are zero, as the thesis sets t1 = t2 = 0).
    /// Used for the IMU rows.
    pub fn binary_default() -> Self {
        Self {
            kind: ProfileKind::Binary,
            g_max: 10.0,
            c_smooth: 0.0,
            c_scale: 0.0,
            c_half: 0.1,
        }
    }

    /// No mitigation: G = 1 always (thesis Figure 7).
    pub fn none() -> Self {
        Self {
            kind: ProfileKind::None,
            g_max: 1.0,
            c_smooth: 0.0,
            c_scale: 0.0,
            c_half: 0.1,
        }
    }

    /// The covariance gain G for a sample of age `age_s` from a sensor of
    /// period `period_s` (SPEC §3.1, eq 25).
    ///
    /// `age_s` is the time since the sensor's latest sample, 0 on the iteration
    /// in which it arrived; `fresh` says whether it arrived this iteration. The
    /// binary kind looks only at `fresh`; the sliding kind looks at `age_s`,
    /// except that with empty windows (t1 = t2 = 0) it *is* the binary kind, as
    /// the thesis defines it. A NaN age (no sample yet) falls in the rejected
    /// region. The result is ≥ 1 or `inf` (row dropped).
    pub fn gain(&self, age_s: f64, period_s: f64, fresh: bool) -> f64 {
        match self.kind {
            ProfileKind::None => 1.0,
            ProfileKind::Binary => self.binary(fresh),
            ProfileKind::Sliding => {
                let t1 = self.c_smooth * period_s;
                let t2 = self.c_scale * period_s;
                if (t1 + t2).is_nan() || t1 + t2 <= 0.0 {
                    return self.binary(fresh);
                }
                let dt = age_s.max(0.0); // NaN stays NaN and lands in the rejected region
                let infinite = self.g_max == f64::INFINITY;
                if dt < t1 {
                    // Smoothing region: max(G_max·2^(−Δt/h1), 1).
                    if infinite {
                        return 1.0;
                    }
                    let h1 = self.c_half * t1;
                    self.ramp(dt, h1)
                } else if dt < t1 + t2 {
                    // Scaling region: max(G_max·2^(−(t1 + t2 − Δt)/h2), 1).
                    if infinite {
                        return 1.0;
                    }
                    let h2 = self.c_half * t2;
                    self.ramp(t1 + t2 - dt, h2)
                } else {
                    // Rejected region.
                    self.g_max
                }
            }
        }
    }

    /// G_max·2^(−d/h), floored at 1; a zero half life makes the ramp a step
    /// (G_max at d = 0, 1 after).
    fn ramp(&self, d: f64, half_life: f64) -> f64 {
        let exponent = if d == 0.0 { 0.0 } else { d / half_life };
        (self.g_max * portable::exp2(-exponent)).max(1.0)
    }

    fn binary(&self, fresh: bool) -> f64 {
        if fresh {
            1.0
        } else {
            self.g_max
        }
    }

    /// Checks the constants: G_max ≥ 1 (∞ allowed), c_smooth, c_scale,
    /// c_half finite and ≥ 0. `field` prefixes the field name in the error
    /// (e.g. `"gnss_gain"` gives `"gnss_gain.g_max"`).
    pub fn validate(&self, field: &str) -> Result<(), ParamError> {
        if self.g_max.is_nan() || self.g_max < 1.0 {
            return Err(ParamError::OutOfRange {
                field: format!("{field}.g_max"),
                value: self.g_max,
                allowed: "g_max >= 1 (inf allowed: rejected rows are dropped)",
            });
        }
        for (name, v) in [
            ("c_smooth", self.c_smooth),
            ("c_scale", self.c_scale),
            ("c_half", self.c_half),
        ] {
            check_nonneg(format!("{field}.{name}"), v)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// SPEC §3.1 worked values: 1 Hz GNSS seen by a 20 Hz filter, defaults.
    #[test]
    fn sliding_default_worked_values() {
        let g = GainProfile::sliding_default();
        let ages = [0.0, 0.05, 0.10, 0.15, 0.20, 0.25, 0.30];
        let expected = [10.0, 1.0, 1.0, 1.0, 1.0, 10.0, 10.0];
        for (age, want) in ages.iter().zip(expected) {
            assert_eq!(g.gain(*age, 1.0, *age == 0.0), want, "age {age}");
        }
        // The same ages as a 20 Hz filter computes them from timestamps.
        for k in 0..7u32 {
            let age = (20 * 3 + k) as f64 / 20.0 - 3.0;
            assert_eq!(
                g.gain(age, 1.0, k == 0),
                expected[k as usize],
                "k {k} age {age}"
            );
        }
    }

    /// Hand values off the clamp: t1 = 0.15, h1 = 0.015, t2 = 0.1, h2 = 0.01.
    #[test]
    fn sliding_ramps_by_hand() {
        let g = GainProfile::sliding_default();
        // Smoothing: 10·2^(−0.015/0.015) = 5.
        assert!((g.gain(0.015, 1.0, false) - 5.0).abs() < 1e-12);
        // Scaling: 10·2^(−(0.25 − 0.24)/0.01) = 5.
        assert!((g.gain(0.24, 1.0, false) - 5.0).abs() < 1e-9);
        // 2 Hz GNSS halves every window: t1 = 0.075, h1 = 0.0075 → 10·2^(−1) = 5.
        assert!((g.gain(0.0075, 0.5, false) - 5.0).abs() < 1e-12);
        // NaN age (no sample yet) is rejected.
        assert_eq!(g.gain(f64::NAN, 1.0, false), 10.0);
    }

    #[test]
    fn binary_and_none() {
        let b = GainProfile::binary_default();
        assert_eq!(b.gain(0.0, 0.05, true), 1.0);
        assert_eq!(b.gain(0.05, 0.05, false), 10.0);
        assert_eq!(
            b.gain(0.0, 1.0, false),
            10.0,
            "binary looks at freshness only"
        );
        let n = GainProfile::none();
        for age in [0.0, 0.1, 0.5, 10.0] {
            assert_eq!(n.gain(age, 1.0, age == 0.0), 1.0);
        }
        // A sliding profile with empty windows is the binary one (thesis §3.2).
        let s0 = GainProfile {
            c_smooth: 0.0,
            c_scale: 0.0,
            ..GainProfile::sliding_default()
        };
        assert_eq!(s0.gain(0.0, 1.0, true), 1.0);
        assert_eq!(s0.gain(0.5, 1.0, false), 10.0);
    }

    #[test]
    fn infinite_g_max_is_an_acceptance_window() {
        let s = GainProfile {
            g_max: f64::INFINITY,
            ..GainProfile::sliding_default()
        };
        assert_eq!(s.gain(0.0, 1.0, true), 1.0);
        assert_eq!(s.gain(0.2, 1.0, false), 1.0);
        assert_eq!(s.gain(0.25, 1.0, false), f64::INFINITY);
        let b = GainProfile {
            g_max: f64::INFINITY,
            ..GainProfile::binary_default()
        };
        assert_eq!(b.gain(0.0, 1.0, true), 1.0);
        assert_eq!(b.gain(0.05, 1.0, false), f64::INFINITY);
    }

    #[test]
    fn validation_names_the_field() {
        let bad = GainProfile {
            g_max: 0.5,
            ..GainProfile::sliding_default()
        };
        let err = bad.validate("gnss_gain").unwrap_err();
        assert!(matches!(&err, ParamError::OutOfRange { field, value, .. }
            if field == "gnss_gain.g_max" && *value == 0.5));
        let bad = GainProfile {
            c_half: -1.0,
            ..GainProfile::sliding_default()
        };
        assert!(matches!(bad.validate("g").unwrap_err(),
            ParamError::OutOfRange { field, .. } if field == "g.c_half"));
        assert!(GainProfile {
            g_max: f64::NAN,
            ..GainProfile::none()
        }
        .validate("g")
        .is_err());
        assert!(GainProfile {
            g_max: f64::INFINITY,
            ..GainProfile::none()
        }
        .validate("g")
        .is_ok());
    }
}
