//! The cascade's measurement preprocessing (SPEC §3.2–§3.5): GNSS into the
//! discrete-time body frame, the forward difference of the moving mean, the
//! trapezoidal integration of acceleration and their combination. Plain
//! functions on numbers, so that each equation has a hand-worked test.

use super::params::{Combination, TrapezoidFrame, VelocityGain, MAX_WINDOW_N};
use vdbench_types::body_from_map;

/// The body-frame increment between two fixes (SPEC §3.2, eqs 15–19):
/// Δb = l·(cos(α − ψ_ref), sin(α − ψ_ref)) with l = |p_i − p_{i−1}|,
/// α = atan2(Δy, Δx) — computed as the equal R(ψ_ref)ᵀ(p_i − p_{i−1}), which
/// needs no atan2 and is exact for l = 0.
pub fn body_increment(psi_ref_rad: f64, prev_map_m: [f64; 2], cur_map_m: [f64; 2]) -> [f64; 2] {
    body_from_map(
        psi_ref_rad,
        [cur_map_m[0] - prev_map_m[0], cur_map_m[1] - prev_map_m[1]],
    )
}

const RING_CAP: usize = MAX_WINDOW_N + 1;

/// The last n + 1 body-frame positions b_i with their fix times, in a fixed
/// ring buffer (no allocation; capacity [`MAX_WINDOW_N`] + 1).
#[derive(Debug, Clone, Copy)]
pub struct FixRing {
    t_s: [f64; RING_CAP],
    b_m: [[f64; 2]; RING_CAP],
    /// Index where the next entry goes.
    head: usize,
    len: usize,
}

impl Default for FixRing {
    fn default() -> Self {
        Self {
            t_s: [f64::NAN; RING_CAP],
            b_m: [[f64::NAN; 2]; RING_CAP],
            head: 0,
            len: 0,
        }
    }
}

impl FixRing {
    /// Appends b_i taken at fix time `t_s`, dropping the oldest when full.
    pub fn push(&mut self, t_s: f64, b_m: [f64; 2]) {
        self.t_s[self.head] = t_s;
        self.b_m[self.head] = b_m;
        self.head = (self.head + 1) % RING_CAP;
        self.len = (self.len + 1).min(RING_CAP);
    }

    /// Number of stored fixes.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no fix is stored.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The forward difference of the moving mean (SPEC §3.3, eqs 35–36): with
    /// the last n + 1 positions all inner terms of the two means cancel, so
    /// v_fd = (b_i − b_{i−n}) / (t_i − t_{i−n}). Returns (v_fd [m/s], span
    /// t_i − t_{i−n} \[s\]), or `None` before n + 1 fixes exist (or for n outside
    /// 1..=[`MAX_WINDOW_N`]).
    ///
    /// **Decision:** the span is the measured time between the two fixes, which
    /// equals the SPEC's n·T for a regular sensor and stays right when a fix
    /// is missing.
    pub fn forward_difference(&self, n: usize) -> Option<([f64; 2], f64)> {
        if n == 0 || n > MAX_WINDOW_N || self.len < n + 1 {
            return None;
        }
        let newest = (self.head + RING_CAP - 1) % RING_CAP;
        let oldest = (self.head + RING_CAP - 1 - n) % RING_CAP;
        let span = self.t_s[newest] - self.t_s[oldest];
        if span.is_nan() || span <= 0.0 {
            return None;
        }
        let (bn, bo) = (self.b_m[newest], self.b_m[oldest]);
        Some(([(bn[0] - bo[0]) / span, (bn[1] - bo[1]) / span], span))
    }
}

/// Variance of the forward difference per axis (SPEC §3.3, eq 36/67):
/// var_fd = 2·σ_g²·G_g / span², span = t_i − t_{i−n} (= n·T).
///
/// Only the two end positions remain after the cancellation, each with
/// variance σ_g²·G_g. β (a bias correction) does not scale it.
pub fn forward_difference_variance(gnss_sigma_m: f64, gain_gnss: f64, span_s: f64) -> f64 {
    2.0 * gnss_sigma_m * gnss_sigma_m * gain_gnss / (span_s * span_s)
}

/// Trapezoidal integration of acceleration (SPEC §3.4, eq 39):
/// v_tr = v̂_{k−1} + ½(a_{k−1} + a_k)·dt, anchored at the body filter's previous
/// velocity estimate `v_prev_mps` (the thesis explains why not the previous
/// pseudo-measurement: an accelerometer bias would integrate without bound).
///
/// [`TrapezoidFrame::Rotating`] adds the rotating-frame terms
/// (u̇ = a_x + r v, v̇ = a_y − r u) with r = ½(r_{k−1} + r_k) from the gyro and
/// (u, v) = v̂_{k−1} at both ends of the interval.
pub fn trapezoid(
    frame: TrapezoidFrame,
    v_prev_mps: [f64; 2],
    a_prev_mps2: [f64; 2],
    a_cur_mps2: [f64; 2],
    r_prev_radps: f64,
    r_cur_radps: f64,
    dt_s: f64,
) -> [f64; 2] {
    let mut du = 0.5 * (a_prev_mps2[0] + a_cur_mps2[0]);
    let mut dv = 0.5 * (a_prev_mps2[1] + a_cur_mps2[1]);
    if frame == TrapezoidFrame::Rotating {
        let r = 0.5 * (r_prev_radps + r_cur_radps);
        du += r * v_prev_mps[1];
        dv -= r * v_prev_mps[0];
    }
    [v_prev_mps[0] + du * dt_s, v_prev_mps[1] + dv * dt_s]
}

/// Variance of the trapezoid per axis (SPEC §3.5): var_tr = P_vv,k−1 + ½·dt²·σ_a²
/// (two accelerometer samples, each weighted dt/2).
pub fn trapezoid_variance(p_vel_prev: f64, accel_sigma_mps2: f64, dt_s: f64) -> f64 {
    p_vel_prev + 0.5 * dt_s * dt_s * accel_sigma_mps2 * accel_sigma_mps2
}

/// Combines one axis of the two pseudo-measurements (SPEC §3.5). Returns
/// (z_v, var_v).
///
/// * [`Combination::Mean`] (eqs 43–44): z_v = ½(v_fd + v_tr), var_v = ½·var_fd.
/// * [`Combination::InverseVariance`] (eqs 41–42): the product of the two
///   Gaussians; an infinite var_fd (GNSS row rejected) leaves z_v = v_tr.
///
/// Without a forward difference (before n + 1 fixes: `v_fd` NaN) there is no
/// pseudo-measurement: both results are NaN and the rows are skipped (SPEC
/// §3.3). **Decision:** without a trapezoid (NaN accelerometer sample) both
/// rules fall back to v_fd alone with var_fd.
pub fn combine(rule: Combination, v_fd: f64, var_fd: f64, v_tr: f64, var_tr: f64) -> (f64, f64) {
    if !v_fd.is_finite() {
        return (f64::NAN, f64::NAN);
    }
    if !(v_tr.is_finite() && var_tr.is_finite()) {
        return (v_fd, var_fd);
    }
    match rule {
        Combination::Mean => (0.5 * (v_fd + v_tr), 0.5 * var_fd),
        Combination::InverseVariance => {
            let (w_fd, w_tr) = (1.0 / var_fd, 1.0 / var_tr);
            let var = 1.0 / (w_fd + w_tr);
            ((v_fd * w_fd + v_tr * w_tr) * var, var)
        }
    }
}

/// The quantities one iteration's velocity pseudo-measurement is built from
/// (one axis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PseudoInputs {
    /// Whether a fresh fix arrived this iteration (v_fd was just recomputed).
    pub fresh: bool,
    /// The held forward difference β·v_fd [m/s] (NaN before n + 1 fixes).
    pub v_fd_mps: f64,
    /// Its span t_i − t_{i−n} \[s\].
    pub span_s: f64,
    /// The trapezoid v_tr [m/s].
    pub v_tr_mps: f64,
    /// Its variance var_tr [(m/s)²].
    pub var_tr: f64,
    /// GNSS σ_g \[m\].
    pub gnss_sigma_m: f64,
    /// The GNSS rows' covariance gain G_g of this iteration.
    pub gain_gnss: f64,
}

/// One axis of the velocity pseudo-measurement (z_v, var_v) under the
/// velocity-gain variant `gain` and the combination rule `rule` (SPEC §3.3,
/// §3.5; crate README "Variants"). NaN results mean "no velocity row".
///
/// * [`VelocityGain::SameAsGnss`] (thesis): var_fd = 2σ_g²G_g/span², then
///   [`combine`], every iteration.
/// * [`VelocityGain::FreshOnly`]: on the fresh iteration var_fd =
///   2σ_g²/span² (G = 1), then [`combine`]; otherwise none.
/// * [`VelocityGain::FreshThenTrapezoid`]: the fresh iteration as
///   `FreshOnly`; otherwise (v_tr, var_tr) once a forward difference exists
///   (none before n + 1 fixes, as for every rule).
/// * [`VelocityGain::Never`]: none, ever.
pub fn velocity_pseudo(gain: VelocityGain, rule: Combination, inp: &PseudoInputs) -> (f64, f64) {
    let g_fd = match gain {
        VelocityGain::Never => return (f64::NAN, f64::NAN),
        VelocityGain::SameAsGnss => inp.gain_gnss,
        VelocityGain::FreshOnly | VelocityGain::FreshThenTrapezoid if inp.fresh => 1.0,
        VelocityGain::FreshOnly => return (f64::NAN, f64::NAN),
        VelocityGain::FreshThenTrapezoid => {
            return if inp.v_fd_mps.is_finite() && inp.v_tr_mps.is_finite() {
                (inp.v_tr_mps, inp.var_tr)
            } else {
                (f64::NAN, f64::NAN)
            };
        }
    };
    let var_fd = forward_difference_variance(inp.gnss_sigma_m, g_fd, inp.span_s);
    combine(rule, inp.v_fd_mps, var_fd, inp.v_tr_mps, inp.var_tr)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::FRAC_PI_2;
    use vdbench_types::portable;

    /// Quarter turn: heading north (ψ = 90°), the robot moves 3 m north and
    /// 1 m east. In its body frame that is 3 m forward and 1 m to the right
    /// (y = −1, body y points left).
    #[test]
    fn map_to_body_quarter_turn() {
        let db = body_increment(FRAC_PI_2, [10.0, 20.0], [11.0, 23.0]);
        assert_relative_eq!(db[0], 3.0, epsilon = 1e-12);
        assert_relative_eq!(db[1], -1.0, epsilon = 1e-12);
        // Same via the thesis's l, α form (eqs 15–19).
        let (l, alpha) = (10f64.sqrt(), portable::atan2(3f64, 1.0));
        assert_relative_eq!(db[0], l * portable::cos(alpha - FRAC_PI_2), epsilon = 1e-12);
        assert_relative_eq!(db[1], l * portable::sin(alpha - FRAC_PI_2), epsilon = 1e-12);
    }

    /// n = 2, fixes at t = 0, 1, 2 s with b = (0, 0), (1.9, 0.2), (4.1, −0.2):
    /// v_fd = (4.1, −0.2)/2 = (2.05, −0.1); var_fd = 2·2.5²·1/2² = 3.125.
    #[test]
    fn forward_difference_by_hand() {
        let mut ring = FixRing::default();
        ring.push(0.0, [0.0, 0.0]);
        ring.push(1.0, [1.9, 0.2]);
        assert!(ring.forward_difference(2).is_none(), "needs n + 1 fixes");
        ring.push(2.0, [4.1, -0.2]);
        let (v, span) = ring.forward_difference(2).unwrap();
        assert_relative_eq!(v[0], 2.05, epsilon = 1e-15);
        assert_relative_eq!(v[1], -0.1, epsilon = 1e-15);
        assert_eq!(span, 2.0);
        assert_relative_eq!(forward_difference_variance(2.5, 1.0, span), 3.125);
        // G_g = 10 (fresh fix) scales it tenfold.
        assert_relative_eq!(forward_difference_variance(2.5, 10.0, span), 31.25);
        // n = 1 uses the last two: (2.2, −0.4)/1.
        let (v1, _) = ring.forward_difference(1).unwrap();
        assert_relative_eq!(v1[0], 2.2, epsilon = 1e-15);
        assert_relative_eq!(v1[1], -0.4, epsilon = 1e-15);
        // Out-of-range n is None, not a panic.
        assert!(ring.forward_difference(0).is_none());
        assert!(ring.forward_difference(MAX_WINDOW_N + 1).is_none());
    }

    #[test]
    fn ring_wraps_around() {
        let mut ring = FixRing::default();
        for i in 0..200 {
            ring.push(i as f64, [2.0 * i as f64, -(i as f64)]);
        }
        assert_eq!(ring.len(), MAX_WINDOW_N + 1);
        let (v, span) = ring.forward_difference(MAX_WINDOW_N).unwrap();
        assert_eq!(span, MAX_WINDOW_N as f64);
        assert_relative_eq!(v[0], 2.0);
        assert_relative_eq!(v[1], -1.0);
    }

    /// v̂ = (1, 0.5), a = (0.2, −0.4) then (0.6, 0.0), dt = 0.05:
    /// body frame: (1 + 0.4·0.05, 0.5 − 0.2·0.05) = (1.02, 0.49).
    /// Rotating, r = 0.1 then 0.3 (mean 0.2): u adds 0.2·0.5·0.05 = 0.005,
    /// v subtracts 0.2·1·0.05 = 0.01 → (1.025, 0.48).
    #[test]
    fn trapezoid_by_hand_both_frames() {
        let step = |frame| trapezoid(frame, [1.0, 0.5], [0.2, -0.4], [0.6, 0.0], 0.1, 0.3, 0.05);
        let body = step(TrapezoidFrame::Body);
        assert_relative_eq!(body[0], 1.02, epsilon = 1e-15);
        assert_relative_eq!(body[1], 0.49, epsilon = 1e-15);
        let rot = step(TrapezoidFrame::Rotating);
        assert_relative_eq!(rot[0], 1.025, epsilon = 1e-15);
        assert_relative_eq!(rot[1], 0.48, epsilon = 1e-15);
        // var_tr = 0.04 + ½·0.05²·0.6² = 0.04 + 0.00045.
        assert_relative_eq!(
            trapezoid_variance(0.04, 0.6, 0.05),
            0.04045,
            epsilon = 1e-15
        );
    }

    /// v_fd = 2.0 (var 3.125), v_tr = 1.0 (var 0.125).
    /// Mean: z = 1.5, var = 1.5625. Inverse variance: weights 0.32 and 8,
    /// var = 1/8.32 = 0.120192…, z = (0.64 + 8)/8.32 = 1.038461….
    #[test]
    fn combination_rules_by_hand() {
        let (z, var) = combine(Combination::Mean, 2.0, 3.125, 1.0, 0.125);
        assert_relative_eq!(z, 1.5);
        assert_relative_eq!(var, 1.5625);
        let (z, var) = combine(Combination::InverseVariance, 2.0, 3.125, 1.0, 0.125);
        assert_relative_eq!(var, 1.0 / 8.32, epsilon = 1e-15);
        assert_relative_eq!(z, 8.64 / 8.32, epsilon = 1e-15);
        // Rejected GNSS (var_fd = inf): inverse variance keeps the trapezoid,
        // the mean's variance is infinite (row dropped by the Kalman core).
        let (z, var) = combine(Combination::InverseVariance, 2.0, f64::INFINITY, 1.0, 0.125);
        assert_eq!((z, var), (1.0, 0.125));
        assert_eq!(
            combine(Combination::Mean, 2.0, f64::INFINITY, 1.0, 0.125).1,
            f64::INFINITY
        );
        // No forward difference yet: no pseudo-measurement.
        let (z, var) = combine(Combination::Mean, f64::NAN, f64::NAN, 1.0, 0.125);
        assert!(z.is_nan() && var.is_nan());
        // No trapezoid: v_fd alone.
        assert_eq!(
            combine(Combination::Mean, 2.0, 3.125, f64::NAN, 0.125),
            (2.0, 3.125)
        );
    }

    /// v_fd = 2.0 over a 2 s span, σ_g = 2.5, v_tr = 1.0 (var 0.125):
    /// var_fd = 2·6.25·G/4 = 3.125·G.
    /// Thesis (SameAsGnss) follows G_g: fresh (G = 10) → (1.5, 15.625),
    /// held (G = 1) → (1.5, 1.5625). FreshOnly: fresh at G = 1 whatever G_g
    /// → (1.5, 1.5625), held → none. FreshThenTrapezoid: held → (1.0, 0.125).
    /// Never: none.
    #[test]
    fn velocity_gain_variants_by_hand() {
        let inp = |fresh: bool, gain_gnss: f64| PseudoInputs {
            fresh,
            v_fd_mps: 2.0,
            span_s: 2.0,
            v_tr_mps: 1.0,
            var_tr: 0.125,
            gnss_sigma_m: 2.5,
            gain_gnss,
        };
        let m = Combination::Mean;
        let none = |(z, v): (f64, f64)| z.is_nan() && v.is_nan();
        let vp = velocity_pseudo;
        assert_eq!(
            vp(VelocityGain::SameAsGnss, m, &inp(true, 10.0)),
            (1.5, 15.625)
        );
        assert_eq!(
            vp(VelocityGain::SameAsGnss, m, &inp(false, 1.0)),
            (1.5, 1.5625)
        );
        assert_eq!(
            vp(VelocityGain::FreshOnly, m, &inp(true, 10.0)),
            (1.5, 1.5625)
        );
        assert!(none(vp(VelocityGain::FreshOnly, m, &inp(false, 1.0))));
        let ftt = VelocityGain::FreshThenTrapezoid;
        assert_eq!(vp(ftt, m, &inp(true, 10.0)), (1.5, 1.5625));
        assert_eq!(vp(ftt, m, &inp(false, 1.0)), (1.0, 0.125));
        assert_eq!(vp(ftt, m, &inp(false, f64::INFINITY)), (1.0, 0.125));
        for g in [VelocityGain::Never, ftt, VelocityGain::FreshOnly] {
            // Before n + 1 fixes (v_fd NaN) no rule has a pseudo-measurement.
            let early = PseudoInputs {
                v_fd_mps: f64::NAN,
                ..inp(false, 1.0)
            };
            assert!(none(vp(g, m, &early)), "{g:?}");
        }
        assert!(none(vp(VelocityGain::Never, m, &inp(true, 1.0))));
        // The combination rule still applies on the fresh iteration:
        // inverse variance of (2.0, 3.125) and (1.0, 0.125), as above.
        let (z, var) = vp(
            VelocityGain::FreshOnly,
            Combination::InverseVariance,
            &inp(true, 10.0),
        );
        assert_relative_eq!(var, 1.0 / 8.32, epsilon = 1e-15);
        assert_relative_eq!(z, 8.64 / 8.32, epsilon = 1e-15);
    }
}
