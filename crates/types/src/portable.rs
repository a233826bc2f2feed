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
}
