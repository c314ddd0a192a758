//! The scalar trait every rigid-body algorithm is written over.
//!
//! One implementation of each algorithm serves two instantiations: `f64` (the generic,
//! model-driven numeric path) and the symbolic handle of `gendyn-codegen` (the code
//! generator runs the very same functions to build an expression graph). The trait is our
//! own rather than nalgebra's `RealField` on purpose: it has no comparisons, because
//! comparisons mean nothing on a symbolic value. Algorithms must therefore be branch-free in
//! the scalar; structure (joint types, tree shape) comes from the `f64` model.

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// A real scalar: `f64`, or a symbolic expression handle.
///
/// Constants enter through [`Scalar::from_f64`]; the symbolic implementation turns them
/// into constant nodes that its graph folds (`x·0 = 0`, `x·1 = x`, …), which is where the
/// specialisation of generated code comes from.
pub trait Scalar:
    Copy
    + Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
{
    /// Lift a numeric constant.
    fn from_f64(x: f64) -> Self;
    /// `(sin x, cos x)`, computed together (one shared node symbolically).
    fn sin_cos(self) -> (Self, Self);
    /// Square root.
    fn sqrt(self) -> Self;

    /// Additive identity.
    #[inline]
    fn zero() -> Self {
        Self::from_f64(0.0)
    }
    /// Multiplicative identity.
    #[inline]
    fn one() -> Self {
        Self::from_f64(1.0)
    }
    /// `self · c` for a numeric constant `c`.
    #[inline]
    fn scale(self, c: f64) -> Self {
        self * Self::from_f64(c)
    }
}

/// `(sin x, cos x)` for `f64`, faster than `f64::sin_cos` (two libm calls) and within an
/// ulp of it: Cody–Waite reduction by π/2 (three-part constant, accurate for |x| < 10⁵),
/// fdlibm's minimax kernels on [−π/4, π/4], branch-free quadrant selection. Larger or
/// non-finite arguments go to `f64::sin_cos`. The generic path and generated kernels both
/// use it, so they compute identical values.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if !in_reduction_range(x) {
        return f64::sin_cos(x);
    }
    sin_cos_reduced(x)
}

/// [`sin_cos`] of several angles at once. Branch-free per lane, so the compiler vectorises
/// it (2 lanes with SSE2, 4 with AVX2); generated kernels call it once for all joint angles.
#[inline(always)]
pub fn sin_cos_array<const N: usize>(x: [f64; N]) -> ([f64; N], [f64; N]) {
    let (mut s, mut c) = ([0.0; N], [0.0; N]);
    if !x.iter().all(|v| in_reduction_range(*v)) {
        for i in 0..N {
            (s[i], c[i]) = sin_cos(x[i]);
        }
    } else {
        for i in 0..N {
            (s[i], c[i]) = sin_cos_reduced(x[i]);
        }
    }
    (s, c)
}

/// Beyond this the three-part reduction loses accuracy; [`sin_cos`] defers to libm.
const TRIG_REDUCTION_LIMIT: f64 = 1e5;

/// Finite and within the reduction's accurate range (false for NaN).
#[inline(always)]
fn in_reduction_range(x: f64) -> bool {
    x.abs() < TRIG_REDUCTION_LIMIT
}

#[inline(always)]
#[allow(clippy::excessive_precision)] // fdlibm's coefficients, as published
fn sin_cos_reduced(x: f64) -> (f64, f64) {
    const FRAC_2_PI: f64 = core::f64::consts::FRAC_2_PI;
    // π/2 = P1 + P2 + P3 (fdlibm's pio2_1, pio2_2, pio2_3: 33 + 33 + 53 bits).
    const P1: f64 = 1.570_796_326_734_125_6;
    const P2: f64 = 6.077_100_506_506_192e-11;
    const P3: f64 = 2.022_266_248_795_950_6e-21;
    // 1.5·2⁵²: adding it rounds to an integer, which then sits in the low mantissa bits.
    const MAGIC: f64 = 6_755_399_441_055_744.0;
    let shifted = x * FRAC_2_PI + MAGIC;
    let k = shifted - MAGIC;
    let quadrant = shifted.to_bits();
    let r = ((x - k * P1) - k * P2) - k * P3;
    let z = r * r;
    let sin_r = r + r
        * z
        * (-1.666_666_666_666_663_2e-1
            + z * (8.333_333_333_322_49e-3
                + z * (-1.984_126_982_985_795e-4
                    + z * (2.755_731_370_707_007e-6
                        + z * (-2.505_076_025_340_686e-8 + z * 1.589_690_995_211_550_1e-10)))));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let cos_r = w
        + (((1.0 - w) - hz)
            + z * z
                * (4.166_666_666_666_66e-2
                    + z * (-1.388_888_888_887_411e-3
                        + z * (2.480_158_728_947_673e-5
                            + z * (-2.755_731_435_139_066e-7
                                + z * (2.087_572_321_298_175e-9
                                    + z * -1.135_964_755_778_819_5e-11))))));
    let swap = quadrant & 1 != 0;
    let a = if swap { cos_r } else { sin_r };
    let b = if swap { sin_r } else { cos_r };
    let sin_sign = (quadrant & 2) << 62;
    let cos_sign = (quadrant.wrapping_add(1) & 2) << 62;
    (
        f64::from_bits(a.to_bits() ^ sin_sign),
        f64::from_bits(b.to_bits() ^ cos_sign),
    )
}

/// `a·b + c`, fused (one rounding) when the target has FMA (`-C target-cpu=native` on
/// most x86-64 and all aarch64 machines), else a plain multiply and add. Generated kernels
/// use it for every product that feeds a single sum; without FMA they compute exactly
/// what the generic path computes.
#[inline(always)]
pub fn mul_add(a: f64, b: f64, c: f64) -> f64 {
    #[cfg(target_feature = "fma")]
    {
        a.mul_add(b, c)
    }
    #[cfg(not(target_feature = "fma"))]
    {
        a * b + c
    }
}

impl Scalar for f64 {
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        sin_cos(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn zero() -> Self {
        0.0
    }
    #[inline(always)]
    fn one() -> Self {
        1.0
    }
    #[inline(always)]
    fn scale(self, c: f64) -> Self {
        self * c
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn fast_sin_cos_is_within_an_ulp_of_libm() {
        let mut worst = 0.0f64;
        for i in 0..400_001 {
            let x = -200.0 + i as f64 * 1e-3;
            let (s, c) = super::sin_cos(x);
            // against the pure-Rust libm (independent of the platform's)
            worst = worst
                .max((s - libm::sin(x)).abs())
                .max((c - libm::cos(x)).abs());
        }
        assert!(worst <= 2.3e-16, "worst {worst:e}");
        for x in [0.0, -0.0, 1e-300, 1e5, -3e7, f64::MAX] {
            let (s, c) = super::sin_cos(x);
            assert!(
                (s - x.sin()).abs() <= 2.3e-16 && (c - x.cos()).abs() <= 2.3e-16,
                "{x}"
            );
        }
        let (s, c) = super::sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
        let xs = [0.3, -2.0, 7.5, 1e6, -0.0];
        let (s, c) = super::sin_cos_array(xs);
        for i in 0..5 {
            assert_eq!((s[i], c[i]), super::sin_cos(xs[i]));
        }
        let (s, c) = super::sin_cos_array([0.3, -2.0, 7.5]);
        for (i, x) in [0.3f64, -2.0, 7.5].into_iter().enumerate() {
            assert_eq!((s[i], c[i]), super::sin_cos(x));
        }
    }
}
