//! A portable standard-normal sampler (issue 14): the same seed gives the same
//! bits on every machine.
//!
//! `rand_distr::StandardNormal` takes `ln` and `exp` from the platform C
//! library in its tail and wedge branches, so its draws may differ in the last
//! bit between nodes. [`PortableNormal`] is the same 256-layer ziggurat
//! (Marsaglia & Tsang 2000 in Doornik's 2005 "ZIGNOR" form, the layout
//! `rand_distr` 0.4 uses), with its table computed once, at first use, by
//! [`crate::portable`] (pure-Rust libm) and every branch on that math:
//!
//! * R = 3.654152885361009 (the start of the tail), V = 0.00492867323399
//!   (the area of each layer); f(x) = exp(−x²/2);
//! * x₀ = V / f(R), x₁ = R, xᵢ = √(−2 ln(V / xᵢ₋₁ + f(xᵢ₋₁))) for i = 2…255,
//!   x₂₅₆ = 0; fᵢ = f(xᵢ);
//! * one draw: w = `next_u64`; layer i = w & 0xff; u = (w >> 12 as the 52
//!   mantissa bits of a number in \[2, 4)) − 3 ∈ \[−1, 1); x = u·xᵢ. Accept
//!   if |x| < xᵢ₊₁ (≈ 99 % of draws: one u64, one multiply, one compare).
//!   Else for i = 0 the tail (Marsaglia 1964): repeat a = ln(U₁)/R,
//!   b = ln(U₂) with U open-(0, 1) until −2b ≥ a², return sign(u)·(R − a).
//!   Else the wedge: accept if fᵢ₊₁ + (fᵢ − fᵢ₊₁)·U < f(x) with U a 53-bit
//!   uniform in \[0, 1), otherwise start over with a new `next_u64`.
//!
//! Uniforms: U\[0,1) = (w >> 11)·2⁻⁵³, open U(0,1) = ((w >> 11) + ½)·2⁻⁵³,
//! each from one `next_u64`.
//!
//! Speed trade-off (BENCHMARKS.md, issue 14): the ziggurat keeps
//! `rand_distr`'s cost, about one u64 per draw, and needs libm only in the
//! 1 % slow branches. Box–Muller on libm would be simpler to state but costs
//! two u64, one `ln`, one `sqrt` and one `cos` per draw (or caches the second
//! value, which couples consecutive draws of a stream). The table (2 × 257
//! f64, 4 KiB) is built once per process behind a `OnceLock`; reading it is
//! one atomic load.

use std::sync::OnceLock;

use rand::distributions::Distribution;
use rand::Rng;

use crate::portable;

/// Start of the ziggurat's tail (Doornik 2005, 256 layers).
pub const ZIGGURAT_R: f64 = 3.654_152_885_361_009;
/// Area of each of the 256 ziggurat layers (Doornik 2005).
pub const ZIGGURAT_V: f64 = 0.004_928_673_233_99;

/// The ziggurat's layer edges xᵢ and densities fᵢ = exp(−xᵢ²/2), i = 0…256.
#[derive(Debug)]
pub struct ZigguratTable {
    /// Layer edges, decreasing from x₀ = V/f(R) to x₂₅₆ = 0.
    pub x: [f64; 257],
    /// Unnormalised density at each edge, increasing to f₂₅₆ = 1.
    pub f: [f64; 257],
}

fn density(x: f64) -> f64 {
    portable::exp(-0.5 * x * x)
}

impl ZigguratTable {
    fn build() -> Self {
        let mut x = [0.0; 257];
        x[0] = ZIGGURAT_V / density(ZIGGURAT_R);
        x[1] = ZIGGURAT_R;
        for i in 2..256 {
            x[i] = (-2.0 * portable::ln(ZIGGURAT_V / x[i - 1] + density(x[i - 1]))).sqrt();
        }
        // x₂₅₆ = 0 by definition: V/x₂₅₅ + f(x₂₅₅) is 1 only up to the 12
        // digits of V, and its logarithm may round to either side of 0.
        x[256] = 0.0;
        let mut f = [0.0; 257];
        for (fi, &xi) in f.iter_mut().zip(&x) {
            *fi = density(xi);
        }
        Self { x, f }
    }

    /// The process-wide table, built at first use.
    pub fn get() -> &'static Self {
        static TABLE: OnceLock<ZigguratTable> = OnceLock::new();
        TABLE.get_or_init(Self::build)
    }
}

/// The standard normal N(0, 1), portable bit for bit (algorithm in the module
/// docs). Use as `rng.sample(PortableNormal)`; scale by σ for N(0, σ²).
#[derive(Debug, Clone, Copy, Default)]
pub struct PortableNormal;

/// A uniform in \[0, 1) with 53 random bits, from one `next_u64`.
fn uniform_53<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A uniform in the open interval (0, 1), from one `next_u64`.
fn uniform_open<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    ((rng.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

/// The tail beyond R (Marsaglia 1964), on the side of `u`'s sign.
#[cold]
fn tail<R: Rng + ?Sized>(rng: &mut R, u: f64) -> f64 {
    loop {
        let a = portable::ln(uniform_open(rng)) / ZIGGURAT_R;
        let b = portable::ln(uniform_open(rng));
        if -2.0 * b >= a * a {
            return if u < 0.0 {
                a - ZIGGURAT_R
            } else {
                ZIGGURAT_R - a
            };
        }
    }
}

impl Distribution<f64> for PortableNormal {
    #[inline]
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        let t = ZigguratTable::get();
        loop {
            let bits = rng.next_u64();
            let i = (bits & 0xff) as usize;
            // 52 mantissa bits under the exponent of 2.0: a number in [2, 4).
            let u = f64::from_bits((bits >> 12) | 0x4000_0000_0000_0000) - 3.0;
            let x = u * t.x[i];
            if x.abs() < t.x[i + 1] {
                return x;
            }
            if i == 0 {
                return tail(rng, u);
            }
            if t.f[i + 1] + (t.f[i] - t.f[i + 1]) * uniform_53(rng) < density(x) {
                return x;
            }
        }
    }
}

#[cfg(test)]
#[path = "normal_tests.rs"]
mod tests;
