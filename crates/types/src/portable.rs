//! Portable transcendental functions: the same bits on every machine (issue 14).
//!
//! `f64::sin`, `exp`, `ln`, `atan2`, `powf`, … in std call the platform's C
//! library, whose last bit differs between glibc versions, musl, macOS and
//! CPUs, so two nodes of one sweep could disagree. Every function here calls
//! the [`libm`] crate instead: a pure-Rust port of musl's libm built only from
//! IEEE-754 additions, multiplications, divisions and square roots (Rust never
//! contracts `a * b + c` into an FMA on its own), so its result is a function
//! of the input bits alone. libm's architecture-specific paths are `sqrt` and
//! `fma` only, both correctly rounded by IEEE-754, hence identical too.
//!
//! `sqrt`, `abs`, `floor`, `ceil`, `round`, `%`/`rem_euclid`, `mul_add`,
//! `min`/`max` are exactly specified by IEEE-754 and may stay std calls.
//! `powi` is not (it lowers to compiler-rt's `__powidf2` or to an
//! optimiser-chosen product): use [`sq`] or [`powi`], whose multiplication
//! order is fixed here.
//!
//! The workspace `clippy.toml` forbids the std methods in production code and
//! points here; nalgebra is built with its `libm-force` feature, so its
//! rotations, quaternion exponentials and norms run on the same libm.
//!
//! Check: `nm -u target/release/vdbench` lists the C-library math the binary
//! still imports. On 2026-12-16 that was `pow` (indicatif's progress-bar ETA)
//! and `hypotf` (plotters' dashed lines, pixels only): no result number.

/// sin x (x in radians).
#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

/// cos x (x in radians).
#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// (sin x, cos x), as `f64::sin_cos` returns them.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

/// tan x (x in radians).
#[inline]
pub fn tan(x: f64) -> f64 {
    libm::tan(x)
}

/// asin x in \[−π/2, π/2\].
#[inline]
pub fn asin(x: f64) -> f64 {
    libm::asin(x)
}

/// acos x in \[0, π\].
#[inline]
pub fn acos(x: f64) -> f64 {
    libm::acos(x)
}

/// atan x in (−π/2, π/2).
#[inline]
pub fn atan(x: f64) -> f64 {
    libm::atan(x)
}

/// The angle of (x, y) in (−π, π], argument order as `y.atan2(x)`.
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}

/// eˣ.
#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// 2ˣ.
#[inline]
pub fn exp2(x: f64) -> f64 {
    libm::exp2(x)
}

/// eˣ − 1, accurate near 0.
#[inline]
pub fn exp_m1(x: f64) -> f64 {
    libm::expm1(x)
}

/// Natural logarithm ln x.
#[inline]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}

/// ln(1 + x), accurate near 0.
#[inline]
pub fn ln_1p(x: f64) -> f64 {
    libm::log1p(x)
}

/// log₁₀ x.
#[inline]
pub fn log10(x: f64) -> f64 {
    libm::log10(x)
}

/// log₂ x.
#[inline]
pub fn log2(x: f64) -> f64 {
    libm::log2(x)
}

/// xʸ.
#[inline]
pub fn powf(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}

/// sinh x.
#[inline]
pub fn sinh(x: f64) -> f64 {
    libm::sinh(x)
}

/// cosh x.
#[inline]
pub fn cosh(x: f64) -> f64 {
    libm::cosh(x)
}

/// tanh x.
#[inline]
pub fn tanh(x: f64) -> f64 {
    libm::tanh(x)
}

/// √(x² + y²) without overflow or underflow in the squares.
#[inline]
pub fn hypot(x: f64, y: f64) -> f64 {
    libm::hypot(x, y)
}

/// ∛x.
#[inline]
pub fn cbrt(x: f64) -> f64 {
    libm::cbrt(x)
}

/// x², as the single product `x * x` (what `x.powi(2)` means, without
/// leaving the lowering to compiler-rt or the optimiser).
#[inline]
pub fn sq(x: f64) -> f64 {
    x * x
}

/// xⁿ by binary exponentiation with a fixed multiplication order (square
/// the base, multiply into the result at each set bit of |n|, lowest bit
/// first); for n < 0 the reciprocal of x^|n|. `powi(x, 0)` is 1, also for
/// NaN, as `f64::powi` gives.
pub fn powi(x: f64, n: i32) -> f64 {
    let mut k = n.unsigned_abs();
    let mut base = x;
    let mut acc = 1.0;
    while k > 0 {
        if k & 1 == 1 {
            acc *= base;
        }
        k >>= 1;
        if k > 0 {
            base *= base;
        }
    }
    if n < 0 {
        1.0 / acc
    } else {
        acc
    }
}

/// Φ(z), the standard normal CDF, through libm's `erfc` (accurate in both
/// tails).
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * libm::erfc(-z * std::f64::consts::FRAC_1_SQRT_2)
}

/// Φ⁻¹(p), the standard normal quantile: −∞ at 0, +∞ at 1, NaN outside
/// \[0, 1\]. Bisection of the upper tail ½ erfc(z/√2) down to adjacent
/// floats, so the result is a function of the bits of `p` only.
pub fn normal_quantile(p: f64) -> f64 {
    quantile_by_bisection(p, |z| 0.5 * libm::erfc(z * std::f64::consts::FRAC_1_SQRT_2))
}

/// The upper tail P(T > t) of Student's t for t ≥ 0: ½ I_x(ν/2, ½) with
/// x = ν/(ν + t²) (Abramowitz & Stegun 26.7.1).
fn student_t_upper_tail(t: f64, dof: f64) -> f64 {
    0.5 * beta_regularized(0.5 * dof, 0.5, dof / (dof + t * t))
}

/// P(T ≤ t) for Student's t with `dof` > 0 degrees of freedom (NaN
/// otherwise). Relative accuracy about 1e-13 for ν up to 10⁴ (the
/// log-gamma difference in the incomplete beta loses digits beyond).
pub fn student_t_cdf(t: f64, dof: f64) -> f64 {
    if dof.is_nan() || dof <= 0.0 || t.is_nan() {
        return f64::NAN;
    }
    if t.is_infinite() {
        return if t > 0.0 { 1.0 } else { 0.0 };
    }
    let tail = student_t_upper_tail(t.abs(), dof);
    if t > 0.0 {
        1.0 - tail
    } else {
        tail
    }
}

/// The `p` quantile of Student's t with `dof` > 0 degrees of freedom: −∞ at
/// 0, +∞ at 1, NaN for p outside \[0, 1\] or dof ≤ 0. Bisection of the
/// upper tail down to adjacent floats.
pub fn student_t_quantile(p: f64, dof: f64) -> f64 {
    if dof.is_nan() || dof <= 0.0 {
        return f64::NAN;
    }
    quantile_by_bisection(p, |t| student_t_upper_tail(t, dof))
}

/// The `p` quantile of a distribution symmetric about 0 given its upper
/// tail `sf` on \[0, ∞): solves sf(x) = min(p, 1 − p) (1 − p is exact for
/// p ≥ ½) by bracketing \[0, 2ᵏ\] and halving until the bracket holds two
/// adjacent floats; negative below ½, so q(1 − p) = −q(p) exactly.
fn quantile_by_bisection(p: f64, sf: impl Fn(f64) -> f64) -> f64 {
    if !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p == 0.5 {
        return 0.0;
    }
    let (tail, sign) = if p > 0.5 { (1.0 - p, 1.0) } else { (p, -1.0) };
    if tail == 0.0 {
        return sign * f64::INFINITY;
    }
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    while sf(hi) > tail {
        lo = hi;
        hi *= 2.0;
        if hi.is_infinite() {
            return sign * f64::INFINITY;
        }
    }
    loop {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if sf(mid) > tail {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    sign * hi
}

/// I_x(a, b), the regularised incomplete beta function, by the continued
/// fraction of Numerical Recipes §6.4 (modified Lentz), on whichever of
/// x, 1 − x converges fast.
fn beta_regularized(a: f64, b: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front =
        libm::lgamma(a + b) - libm::lgamma(a) - libm::lgamma(b) + a * ln(x) + b * ln_1p(-x);
    let front = exp(ln_front);
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_continued_fraction(a, b, x) / a
    } else {
        1.0 - front * beta_continued_fraction(b, a, 1.0 - x) / b
    }
}

fn beta_continued_fraction(a: f64, b: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let guard = |v: f64| if v.abs() < TINY { TINY } else { v };
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 / guard(1.0 - qab * x / qap);
    let mut h = d;
    for m in 1..=500 {
        let m = f64::from(m);
        let m2 = 2.0 * m;
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 / guard(1.0 + aa * d);
        c = guard(1.0 + aa / c);
        h *= d * c;
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 / guard(1.0 + aa * d);
        c = guard(1.0 + aa / c);
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() < 1e-16 {
            break;
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, LN_2, PI};

    #[test]
    fn exact_values_at_special_points() {
        assert_eq!(sin(0.0), 0.0);
        assert_eq!(cos(0.0), 1.0);
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(ln(1.0), 0.0);
        assert_eq!(exp2(10.0), 1024.0);
        assert_eq!(log10(1000.0), 3.0);
        assert_eq!(log2(8.0), 3.0);
        assert_eq!(powf(2.0, 0.5), 2f64.sqrt());
        assert_eq!(hypot(3.0, 4.0), 5.0);
        assert_eq!(cbrt(27.0), 3.0);
        assert_eq!(atan2(0.0, -1.0), PI);
        assert_eq!(atan2(1.0, 0.0), FRAC_PI_2);
        assert_eq!(atan2(1.0, 1.0), FRAC_PI_4);
        assert_eq!(ln(2.0), LN_2);
    }

    #[test]
    fn hand_computed_values() {
        // sin(π/6) = 1/2, cos(π/3) = 1/2, e¹ = e, tanh/sinh/cosh at ln 2
        // (sinh = 3/4, cosh = 5/4, tanh = 3/5), asin/acos/atan at 1/2, 1.
        let close =
            |a: f64, b: f64| assert!((a - b).abs() <= 2.0 * f64::EPSILON * b.abs(), "{a} vs {b}");
        close(sin(PI / 6.0), 0.5);
        close(cos(PI / 3.0), 0.5);
        close(tan(FRAC_PI_4), 1.0);
        close(exp(1.0), std::f64::consts::E);
        close(sinh(LN_2), 0.75);
        close(cosh(LN_2), 1.25);
        close(tanh(LN_2), 0.6);
        close(asin(0.5), PI / 6.0);
        close(acos(0.5), PI / 3.0);
        close(atan(1.0), FRAC_PI_4);
        close(exp_m1(1e-10), 1e-10 + 5e-21);
        close(ln_1p(1e-10), 1e-10 - 5e-21);
        let (s, c) = sin_cos(0.7);
        assert_eq!((s, c), (sin(0.7), cos(0.7)));
    }

    #[test]
    fn powi_is_repeated_multiplication_in_a_fixed_order() {
        assert_eq!(sq(1.5), 2.25);
        assert_eq!(powi(3.0, 0), 1.0);
        assert_eq!(powi(f64::NAN, 0), 1.0);
        assert_eq!(powi(3.0, 1), 3.0);
        assert_eq!(powi(3.0, 4), 81.0);
        assert_eq!(powi(2.0, -3), 0.125);
        assert_eq!(powi(10.0, 15), 1e15);
        assert_eq!(powi(10.0, -2), 1.0 / 100.0);
        // x⁵ = x · (x²)² exactly in that order.
        let x = 1.1;
        assert_eq!(powi(x, 5), x * ((x * x) * (x * x)));
        assert_eq!(powi(-2.0, 3), -8.0);
        assert_eq!(powi(2.0, i32::MIN), 0.0);
    }

    #[test]
    fn normal_quantiles_and_cdf_match_tables() {
        // mpmath at 30 digits: √2 erfinv(2p − 1) and ncdf(1).
        let close =
            |a: f64, b: f64, rel: f64| assert!((a - b).abs() <= rel * b.abs(), "{a} vs {b}");
        close(normal_quantile(0.975), 1.959963984540054, 1e-14);
        close(normal_quantile(0.8), 0.8416212335729143, 1e-14);
        close(normal_quantile(1e-10), -6.361340902404056, 1e-13);
        assert_eq!(normal_quantile(0.5), 0.0);
        assert_eq!(normal_quantile(1.0 - 0.975), -normal_quantile(0.975));
        assert_eq!(normal_quantile(1.0), f64::INFINITY);
        assert_eq!(normal_quantile(0.0), f64::NEG_INFINITY);
        assert!(normal_quantile(1.5).is_nan() && normal_quantile(f64::NAN).is_nan());
        close(normal_cdf(1.0), 0.8413447460685429, 1e-15);
        assert_eq!(normal_cdf(0.0), 0.5);
    }

    #[test]
    fn student_t_matches_closed_forms_and_tables() {
        let close =
            |a: f64, b: f64, rel: f64| assert!((a - b).abs() <= rel * b.abs(), "{a} vs {b}");
        // ν = 1 is Cauchy: F(t) = ½ + atan(t)/π, q(p) = tan(π(p − ½)).
        close(student_t_cdf(1.0, 1.0), 0.75, 1e-15);
        close(student_t_quantile(0.975, 1.0), tan(PI * 0.475), 1e-13);
        // ν = 2: q(p) = (2p − 1) √(2 / (4p(1 − p))).
        let p: f64 = 0.975;
        close(
            student_t_quantile(p, 2.0),
            (2.0 * p - 1.0) * (2.0 / (4.0 * p * (1.0 - p))).sqrt(),
            1e-13,
        );
        // mpmath at 40 digits (findroot of betainc): q(0.975) for ν = 3, 9, 199.
        close(student_t_quantile(0.975, 3.0), 3.1824463052837086, 1e-13);
        close(student_t_quantile(0.975, 9.0), 2.262157162798205, 1e-13);
        close(student_t_quantile(0.975, 199.0), 1.9719565442517535, 1e-13);
        assert_eq!(
            student_t_quantile(1.0 - 0.975, 9.0),
            -student_t_quantile(0.975, 9.0)
        );
        close(student_t_quantile(0.975, 1e4), 1.960201239890626, 1e-12);
        // The far lower tail keeps its digits (p itself, not 1 − p, is solved).
        close(student_t_quantile(1e-12, 9.0), -51.41491602328223, 1e-12);
        assert!(student_t_quantile(0.975, 0.0).is_nan());
        assert!(student_t_cdf(1.0, -1.0).is_nan());
        assert_eq!(student_t_cdf(f64::INFINITY, 3.0), 1.0);
    }
}
