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
    #[inline(always)]
    fn zero() -> Self {
        Self::from_f64(0.0)
    }
    /// Multiplicative identity.
    #[inline(always)]
    fn one() -> Self {
        Self::from_f64(1.0)
    }
    /// `self · c` for a numeric constant `c`.
    #[inline(always)]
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

/// [`sin_cos`] of several angles at once, bit-identical to calling it per angle. On
/// x86-64 two angles go through each SSE2 lane pair (the scalar code does not vectorise on
/// its own); generated kernels call it once for all joint angles.
#[inline(always)]
pub fn sin_cos_array<const N: usize>(x: [f64; N]) -> ([f64; N], [f64; N]) {
    let (mut s, mut c) = ([0.0; N], [0.0; N]);
    if !x.iter().all(|v| in_reduction_range(*v)) {
        for i in 0..N {
            (s[i], c[i]) = sin_cos(x[i]);
        }
        return (s, c);
    }
    let mut i = 0;
    #[cfg(target_arch = "x86_64")]
    while i + 1 < N {
        let (sp, cp) = sin_cos_reduced_pair(x[i], x[i + 1]);
        (s[i], s[i + 1], c[i], c[i + 1]) = (sp[0], sp[1], cp[0], cp[1]);
        i += 2;
    }
    while i < N {
        (s[i], c[i]) = sin_cos_reduced(x[i]);
        i += 1;
    }
    (s, c)
}

/// Beyond this the three-part reduction loses accuracy; [`sin_cos`] defers to libm.
pub(crate) const TRIG_REDUCTION_LIMIT: f64 = 1e5;

/// Finite and within the reduction's accurate range (false for NaN).
#[inline(always)]
fn in_reduction_range(x: f64) -> bool {
    x.abs() < TRIG_REDUCTION_LIMIT
}

// Reduction by π/2 = P1 + P2 + P3 (fdlibm's pio2_1, pio2_2, pio2_3: 33 + 33 + 53 bits), and
// fdlibm's minimax coefficients of sin and cos on [−π/4, π/4], as published.
pub(crate) const FRAC_2_PI: f64 = core::f64::consts::FRAC_2_PI;
pub(crate) const P1: f64 = 1.570_796_326_734_125_6;
pub(crate) const P2: f64 = 6.077_100_506_506_192e-11;
pub(crate) const P3: f64 = 2.022_266_248_795_950_6e-21;
/// 1.5·2⁵²: adding it rounds to an integer, which then sits in the low mantissa bits.
pub(crate) const MAGIC: f64 = 6_755_399_441_055_744.0;
#[allow(clippy::excessive_precision)]
pub(crate) const SIN: [f64; 6] = [
    -1.666_666_666_666_663_2e-1,
    8.333_333_333_322_49e-3,
    -1.984_126_982_985_795e-4,
    2.755_731_370_707_007e-6,
    -2.505_076_025_340_686e-8,
    1.589_690_995_211_550_1e-10,
];
#[allow(clippy::excessive_precision)]
pub(crate) const COS: [f64; 6] = [
    4.166_666_666_666_66e-2,
    -1.388_888_888_887_411e-3,
    2.480_158_728_947_673e-5,
    -2.755_731_435_139_066e-7,
    2.087_572_321_298_175e-9,
    -1.135_964_755_778_819_5e-11,
];

#[inline(always)]
#[allow(clippy::excessive_precision)]
fn sin_cos_reduced(x: f64) -> (f64, f64) {
    // The coefficients are written out (they equal `SIN` and `COS`): measured, the generic
    // path is ~30% slower when this function reads them from the arrays instead.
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

/// [`sin_cos_reduced`] of two angles in SSE2 lanes: the same operations in the same order,
/// so the results are bit-identical.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn sin_cos_reduced_pair(x0: f64, x1: f64) -> ([f64; 2], [f64; 2]) {
    use core::arch::x86_64::*;
    // SAFETY: SSE2 is part of the x86-64 baseline; every intrinsic here is SSE2.
    unsafe {
        let splat = |v: f64| _mm_set1_pd(v);
        let x = _mm_set_pd(x1, x0);
        let shifted = _mm_add_pd(_mm_mul_pd(x, splat(FRAC_2_PI)), splat(MAGIC));
        let k = _mm_sub_pd(shifted, splat(MAGIC));
        let quadrant = _mm_castpd_si128(shifted);
        let r = _mm_sub_pd(
            _mm_sub_pd(
                _mm_sub_pd(x, _mm_mul_pd(k, splat(P1))),
                _mm_mul_pd(k, splat(P2)),
            ),
            _mm_mul_pd(k, splat(P3)),
        );
        let z = _mm_mul_pd(r, r);
        let horner = |c: &[f64; 6]| {
            let mut p = splat(c[5]);
            for &ci in c[..5].iter().rev() {
                p = _mm_add_pd(splat(ci), _mm_mul_pd(z, p));
            }
            p
        };
        let sin_r = _mm_add_pd(r, _mm_mul_pd(_mm_mul_pd(r, z), horner(&SIN)));
        let hz = _mm_mul_pd(splat(0.5), z);
        let one = splat(1.0);
        let w = _mm_sub_pd(one, hz);
        let tail = _mm_add_pd(
            _mm_sub_pd(_mm_sub_pd(one, w), hz),
            _mm_mul_pd(_mm_mul_pd(z, z), horner(&COS)),
        );
        let cos_r = _mm_add_pd(w, tail);
        let one_i = _mm_set1_epi64x(1);
        let two_i = _mm_set1_epi64x(2);
        let swap = _mm_castsi128_pd(_mm_sub_epi64(
            _mm_setzero_si128(),
            _mm_and_si128(quadrant, one_i),
        ));
        let a = _mm_or_pd(_mm_and_pd(swap, cos_r), _mm_andnot_pd(swap, sin_r));
        let b = _mm_or_pd(_mm_and_pd(swap, sin_r), _mm_andnot_pd(swap, cos_r));
        let sin_sign = _mm_castsi128_pd(_mm_slli_epi64::<62>(_mm_and_si128(quadrant, two_i)));
        let cos_sign = _mm_castsi128_pd(_mm_slli_epi64::<62>(_mm_and_si128(
            _mm_add_epi64(quadrant, one_i),
            two_i,
        )));
        let (mut s, mut c) = ([0.0; 2], [0.0; 2]);
        _mm_storeu_pd(s.as_mut_ptr(), _mm_xor_pd(a, sin_sign));
        _mm_storeu_pd(c.as_mut_ptr(), _mm_xor_pd(b, cos_sign));
        (s, c)
    }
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

/// How a generated kernel body evaluates `a·b + c`. Each large kernel has one body, generic
/// over this, instantiated with [`PortableMulAdd`] for the portable entry point and with
/// [`FusedMulAdd`] inside the `#[target_feature(enable = "fma", …)]` entry points (where the
/// inlined body is compiled with FMA).
pub trait MulAdd {
    /// `a·b + c`.
    fn mul_add(a: f64, b: f64, c: f64) -> f64;
}

/// [`mul_add`]: fused when the build targets FMA, else a plain multiply and add (exactly
/// what the generic path computes).
#[derive(Clone, Copy, Debug)]
pub struct PortableMulAdd;

impl MulAdd for PortableMulAdd {
    #[inline(always)]
    fn mul_add(a: f64, b: f64, c: f64) -> f64 {
        mul_add(a, b, c)
    }
}

/// `f64::mul_add`, one rounding. Only for code compiled with FMA enabled (a
/// `#[target_feature]` function or an FMA target): elsewhere it is a slow library call.
#[derive(Clone, Copy, Debug)]
pub struct FusedMulAdd;

impl MulAdd for FusedMulAdd {
    #[inline(always)]
    fn mul_add(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }
}

/// The x86-64 feature level generated kernels dispatch on.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum X86Level {
    /// SSE2 only (the x86-64 baseline): the portable kernel body.
    Baseline,
    /// AVX2 and FMA.
    Avx2Fma,
    /// AVX2, FMA, AVX-512F and AVX-512VL (32 vector registers).
    Avx512,
}

/// This CPU's [`X86Level`], detected once (the standard library caches the CPUID bits).
#[cfg(target_arch = "x86_64")]
#[inline]
pub fn x86_level() -> X86Level {
    use std::is_x86_feature_detected as has;
    if !(has!("avx2") && has!("fma")) {
        X86Level::Baseline
    } else if has!("avx512f") && has!("avx512vl") {
        X86Level::Avx512
    } else {
        X86Level::Avx2Fma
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
        // The lane-pair path is bit-identical to the scalar one, in every quadrant.
        let xs: [f64; 7] = [0.3, -2.0, 7.5, -4.1, 3.2, -0.7, 100.25];
        for shift in 0..50 {
            let ys = xs.map(|x| x + 0.37 * shift as f64);
            let (s, c) = super::sin_cos_array(ys);
            for i in 0..7 {
                assert_eq!((s[i].to_bits(), c[i].to_bits()), {
                    let (a, b) = super::sin_cos(ys[i]);
                    (a.to_bits(), b.to_bits())
                });
            }
        }
    }
}
