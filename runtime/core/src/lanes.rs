//! Several independent `f64` values computed in lock step — what a generated kernel's batch
//! body is written in: the body is generic over a [`Lane`] type, every scalar of the
//! straight-line code becomes one such value, so one pass of the code evaluates
//! [`Lane::WIDTH`] states (structure of arrays).
//!
//! Three lane types implement it:
//! - [`F64x4`] (x86-64): one AVX `__m256d`, four states; used inside AVX2 + FMA functions;
//! - [`F64x8`] (x86-64): one AVX-512 `__m512d`, eight states; used inside AVX-512 functions;
//! - [`Lanes<W>`]: a plain `[f64; W]`, operation by operation per lane, for every other target.
//!
//! The two vector types are also [`crate::Scalar`]s, so the generic algorithms run over
//! lanes as well (`algo::lanes`: the generic model's batch methods).
//!
//! The vector types hold a vector register's value, so their arithmetic is one vector
//! instruction per operation from the start: the compiler has nothing to re-vectorise (the
//! plain arrays of an earlier design were split into scalars and, in bodies of thousands of
//! statements, mostly left scalar). Their operations call `core::arch` intrinsics through
//! `#[inline(always)]` functions, and are only ever run inside functions compiled with
//! the instructions enabled (`#[target_feature]`, dispatched once on
//! [`crate::scalar::x86_level`]) or on targets that have them.
//!
//! Every operation is the one the scalar body performs, per lane — `mul_add` fused as in the
//! scalar bodies' AVX2/AVX-512 paths, [`Lane::sin_cos`] the same reduction and polynomials
//! as [`crate::scalar::sin_cos`] in the same order, a lone `.sin()` as `f64::sin` — so a batch
//! result is bit-identical to the scalar kernel's at the same dispatch level.

// Index loops over the lanes read as the per-lane formulas do.
#![allow(clippy::needless_range_loop)]

use core::fmt::Debug;
use core::ops::{Add, Div, Mul, Neg, Sub};

/// A value of [`Lane::WIDTH`] `f64` lanes, with the arithmetic of a generated kernel body
/// (see the module docs). Bodies generic over it also bound `f64: Add<L, Output = L>` (and
/// `Sub`, `Mul`, `Div`), the operations with a constant on the left (under that bound an
/// `f64 * f64` resolves to it and fails to compile: generated bodies have none, their
/// constants are folded).
pub trait Lane:
    Copy
    + Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + From<f64>
{
    /// How many states one value carries.
    const WIDTH: usize;
    /// Every lane zero.
    const ZERO: Self;

    /// Every lane `x`.
    fn splat(x: f64) -> Self {
        Self::from(x)
    }
    /// The lanes as an array (`WIDTH` entries; the rest of `[f64; 8]` zero).
    fn to_array(self) -> [f64; 8];
    /// The value whose lanes are the first `WIDTH` entries of `a`.
    fn from_array(a: [f64; 8]) -> Self;

    /// `f` of each lane.
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let mut a = self.to_array();
        for l in 0..Self::WIDTH {
            a[l] = f(a[l]);
        }
        Self::from_array(a)
    }
    /// `f` of each pair of lanes.
    #[inline(always)]
    fn zip(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let (mut a, b) = (self.to_array(), other.to_array());
        for l in 0..Self::WIDTH {
            a[l] = f(a[l], b[l]);
        }
        Self::from_array(a)
    }

    /// `a·b + c` per lane with one rounding (`f64::mul_add`): for code compiled with FMA
    /// enabled, as the scalar bodies' AVX2/AVX-512 paths are.
    fn mul_add(a: impl Into<Self>, b: impl Into<Self>, c: impl Into<Self>) -> Self;
    /// [`crate::scalar::mul_add`] per lane (fused only on FMA targets): what the small,
    /// inlined scalar kernels use.
    #[inline(always)]
    fn mul_add_portable(a: impl Into<Self>, b: impl Into<Self>, c: impl Into<Self>) -> Self {
        let (a, b, c) = (a.into(), b.into(), c.into());
        if cfg!(target_feature = "fma") {
            Self::mul_add(a, b, c)
        } else {
            a * b + c
        }
    }
    /// Square root per lane (correctly rounded, as `f64::sqrt`).
    fn sqrt(self) -> Self;
    /// Absolute value per lane.
    fn abs(self) -> Self;
    /// `(sin x, cos x)` per lane, bit-identical to [`crate::scalar::sin_cos`] per lane.
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        sin_cos_per_lane(self)
    }
    /// Sine per lane (`f64::sin`, as a scalar body's lone `.sin()`).
    #[inline(always)]
    fn sin(self) -> Self {
        self.map(f64::sin)
    }
    /// Cosine per lane (`f64::cos`).
    #[inline(always)]
    fn cos(self) -> Self {
        self.map(f64::cos)
    }
    /// Tangent per lane.
    #[inline(always)]
    fn tan(self) -> Self {
        self.map(f64::tan)
    }
    /// `eˣ` per lane.
    #[inline(always)]
    fn exp(self) -> Self {
        self.map(f64::exp)
    }
    /// Natural logarithm per lane.
    #[inline(always)]
    fn ln(self) -> Self {
        self.map(f64::ln)
    }
    /// `selfᵉ` per lane.
    #[inline(always)]
    fn powf(self, e: impl Into<Self>) -> Self {
        self.zip(e.into(), f64::powf)
    }
    /// `atan2(self, x)` per lane.
    #[inline(always)]
    fn atan2(self, x: impl Into<Self>) -> Self {
        self.zip(x.into(), f64::atan2)
    }

    /// Lane `l` of each of `N` values from `states[l]`: the structure-of-arrays form of
    /// `N`-vectors, one per lane (`states.len() >= WIDTH`; the first `WIDTH` are read).
    #[inline(always)]
    fn gather<const N: usize>(states: &[[f64; N]]) -> [Self; N] {
        let states = &states[..Self::WIDTH];
        core::array::from_fn(|i| {
            let mut a = [0.0; 8];
            for l in 0..Self::WIDTH {
                a[l] = states[l][i];
            }
            Self::from_array(a)
        })
    }
    /// The inverse of [`Lane::gather`]: lane `l` of `values` into `states[l]`.
    #[inline(always)]
    fn scatter<const N: usize>(values: &[Self; N], states: &mut [[f64; N]]) {
        let states = &mut states[..Self::WIDTH];
        for i in 0..N {
            let a = values[i].to_array();
            for l in 0..Self::WIDTH {
                states[l][i] = a[l];
            }
        }
    }
}

/// [`crate::scalar::sin_cos`] lane by lane (the default [`Lane::sin_cos`], and the vector
/// types' fallback beyond the reduction's range).
#[inline(always)]
pub fn sin_cos_per_lane<L: Lane>(x: L) -> (L, L) {
    let (mut s, mut c) = ([0.0; 8], [0.0; 8]);
    let a = x.to_array();
    for l in 0..L::WIDTH {
        (s[l], c[l]) = crate::scalar::sin_cos(a[l]);
    }
    (L::from_array(s), L::from_array(c))
}

/// [`Lane::sin_cos`] of several lane values (what a kernel's one `sin_cos_array` over its
/// joint angles becomes in its batch body).
#[inline(always)]
pub fn sin_cos_array<L: Lane, const N: usize>(x: [L; N]) -> ([L; N], [L; N]) {
    let (mut s, mut c) = ([L::ZERO; N], [L::ZERO; N]);
    for i in 0..N {
        (s[i], c[i]) = x[i].sin_cos();
    }
    (s, c)
}

/// `W` lanes of `f64` as a plain array, each operation per lane: the [`Lane`] of targets
/// without the x86-64 vector types.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(transparent)]
pub struct Lanes<const W: usize>(pub [f64; W]);

impl<const W: usize> Lane for Lanes<W> {
    const WIDTH: usize = {
        assert!(W >= 1 && W <= 8, "Lanes<W> has 1 to 8 lanes");
        W
    };
    const ZERO: Self = Lanes([0.0; W]);
    #[inline(always)]
    fn to_array(self) -> [f64; 8] {
        let mut a = [0.0; 8];
        a[..W].copy_from_slice(&self.0);
        a
    }
    #[inline(always)]
    fn from_array(a: [f64; 8]) -> Self {
        Lanes(core::array::from_fn(|l| a[l]))
    }
    #[inline(always)]
    fn mul_add(a: impl Into<Self>, b: impl Into<Self>, c: impl Into<Self>) -> Self {
        let (a, b, c) = (a.into(), b.into(), c.into());
        Lanes(core::array::from_fn(|l| a.0[l].mul_add(b.0[l], c.0[l])))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(f64::abs)
    }
}

impl<const W: usize> From<f64> for Lanes<W> {
    #[inline(always)]
    fn from(x: f64) -> Self {
        Lanes([x; W])
    }
}

/// The four operators of a lane type (each with the lane type or an `f64` on either side)
/// and its negation, from per-lane binary operations `$op(a, b)` and negation `$neg(a)`.
macro_rules! lane_operators {
    ($generic:tt $lane:ty, $neg:expr, $(($trait:ident, $method:ident, $op:expr)),*) => {
        $(lane_operators!(@one $generic $lane, $trait, $method, $op);)*
        lane_operators!(@neg $generic $lane, $neg);
    };
    (@neg [$($generic:tt)*] $lane:ty, $neg:expr) => {
        impl<$($generic)*> core::ops::Neg for $lane {
            type Output = Self;
            #[inline(always)]
            fn neg(self) -> Self {
                $neg(self)
            }
        }
    };
    (@one [$($generic:tt)*] $lane:ty, $trait:ident, $method:ident, $op:expr) => {
        impl<$($generic)*> core::ops::$trait for $lane {
            type Output = Self;
            #[inline(always)]
            fn $method(self, rhs: Self) -> Self {
                $op(self, rhs)
            }
        }
        impl<$($generic)*> core::ops::$trait<f64> for $lane {
            type Output = Self;
            #[inline(always)]
            fn $method(self, rhs: f64) -> Self {
                $op(self, <$lane>::from(rhs))
            }
        }
        impl<$($generic)*> core::ops::$trait<$lane> for f64 {
            type Output = $lane;
            #[inline(always)]
            fn $method(self, rhs: $lane) -> $lane {
                $op(<$lane>::from(self), rhs)
            }
        }
    };
}

lane_operators!(
    [const W: usize] Lanes<W>,
    |a: Lanes<W>| a.map(|x| -x),
    (Add, add, |a: Lanes<W>, b| a.zip(b, |x, y| x + y)),
    (Sub, sub, |a: Lanes<W>, b| a.zip(b, |x, y| x - y)),
    (Mul, mul, |a: Lanes<W>, b| a.zip(b, |x, y| x * y)),
    (Div, div, |a: Lanes<W>, b| a.zip(b, |x, y| x / y))
);

/// A vector lane type as a [`crate::Scalar`], so the generic (model-driven) algorithms run
/// over `WIDTH` states at once (the generic model's batch methods): the same `+ − × ÷`, `√`
/// and [`Lane::sin_cos`] per lane as the `f64` scalar, so each lane's result is the
/// one-state call's, bit for bit.
#[cfg(target_arch = "x86_64")]
macro_rules! lane_scalar {
    ($lane:ty) => {
        impl core::ops::AddAssign for $lane {
            #[inline(always)]
            fn add_assign(&mut self, o: Self) {
                *self = *self + o;
            }
        }
        impl core::ops::SubAssign for $lane {
            #[inline(always)]
            fn sub_assign(&mut self, o: Self) {
                *self = *self - o;
            }
        }
        impl core::ops::MulAssign for $lane {
            #[inline(always)]
            fn mul_assign(&mut self, o: Self) {
                *self = *self * o;
            }
        }
        impl crate::Scalar for $lane {
            #[inline(always)]
            fn from_f64(x: f64) -> Self {
                <$lane>::from(x)
            }
            #[inline(always)]
            fn sin_cos(self) -> (Self, Self) {
                Lane::sin_cos(self)
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                Lane::sqrt(self)
            }
        }
    };
}

#[cfg(target_arch = "x86_64")]
lane_scalar!(F64x4);
#[cfg(target_arch = "x86_64")]
lane_scalar!(F64x8);

#[cfg(target_arch = "x86_64")]
pub use x86::{F64x4, F64x8};

/// The lane type of the batch kernels' path for builds whose target has FMA (no run-time
/// dispatch): the widest vector the target has.
#[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
pub type TargetLanes = F64x8;
/// The lane type of the batch kernels' path for builds whose target has FMA (no run-time
/// dispatch): the widest vector the target has.
#[cfg(all(
    target_arch = "x86_64",
    target_feature = "fma",
    not(target_feature = "avx512f")
))]
pub type TargetLanes = F64x4;
/// The lane type of the batch kernels' path for builds whose target has FMA (no run-time
/// dispatch): four plain lanes.
#[cfg(not(target_arch = "x86_64"))]
pub type TargetLanes = Lanes<4>;

#[cfg(target_arch = "x86_64")]
mod x86 {
    //! The x86-64 vector lane types. Their intrinsics need AVX (+ FMA for `mul_add`) or
    //! AVX-512F: every operation is `#[inline(always)]` and is only run inlined into
    //! functions compiled with those features (see the module docs of `lanes`).
    // SAFETY (every `unsafe` block of this module): the intrinsics need the target
    // features above, which every caller has (the types are only used inside
    // `#[target_feature]` functions chosen by run-time detection, or on targets that
    // have them); loads and stores go through arrays of the vector's size.

    use super::Lane;
    use crate::scalar::{FRAC_2_PI, MAGIC, P1, P2, P3, TRIG_REDUCTION_LIMIT};
    use core::arch::x86_64::*;
    use core::ops::{Add, Mul, Sub};

    /// The integer-lane steps of the sine/cosine reduction: from the reduced sine and
    /// cosine and the bits of `x·2/π + 1.5·2⁵²` (the quadrant in the low bits), swap the two
    /// where the quadrant is odd and set the signs — what [`crate::scalar::sin_cos`] does
    /// with `to_bits`, per lane.
    trait Quadrant: Lane {
        fn apply_quadrant(shifted: Self, sin_r: Self, cos_r: Self) -> (Self, Self);
        fn all_in_reduction_range(self) -> bool;
    }

    /// [`crate::scalar::sin_cos`]'s reduction and polynomials on every lane, the same
    /// operations in the same order (bit-identical per lane), for arguments within the
    /// reduction's range; otherwise lane by lane through the scalar function.
    #[inline(always)]
    #[allow(clippy::excessive_precision)]
    fn sin_cos_vector<L: Quadrant>(x: L) -> (L, L)
    where
        f64: Add<L, Output = L> + Sub<L, Output = L> + Mul<L, Output = L>,
    {
        if !x.all_in_reduction_range() {
            return super::sin_cos_per_lane(x);
        }
        let shifted = x * FRAC_2_PI + MAGIC;
        let k = shifted - MAGIC;
        let r = ((x - k * P1) - k * P2) - k * P3;
        let z = r * r;
        let sin_r = r + r * z * horner(&crate::scalar::SIN, z);
        let hz = 0.5 * z;
        let w = 1.0 - hz;
        let cos_r = w + (((1.0 - w) - hz) + z * z * horner(&crate::scalar::COS, z));
        L::apply_quadrant(shifted, sin_r, cos_r)
    }

    /// `c₀ + z(c₁ + z(… + z c₅))`, the scalar polynomials' order. A function, not a
    /// closure, so that it is always inlined (a closure left out of line in a large body
    /// would call each intrinsic).
    #[inline(always)]
    fn horner<L: Lane>(c: &[f64; 6], z: L) -> L
    where
        f64: Add<L, Output = L>,
    {
        let mut p = L::splat(c[5]);
        for &ci in c[..5].iter().rev() {
            p = ci + z * p;
        }
        p
    }

    /// Four `f64` lanes in one AVX register (see the module docs of `lanes`).
    #[derive(Clone, Copy, Debug)]
    #[repr(transparent)]
    pub struct F64x4(__m256d);

    impl From<f64> for F64x4 {
        #[inline(always)]
        fn from(x: f64) -> Self {
            F64x4(unsafe { _mm256_set1_pd(x) })
        }
    }

    lane_operators!(
        [] F64x4,
        |a: F64x4| F64x4(unsafe { _mm256_xor_pd(a.0, _mm256_set1_pd(-0.0)) }),
        (Add, add, |a: F64x4, b: F64x4| F64x4(unsafe { _mm256_add_pd(a.0, b.0) })),
        (Sub, sub, |a: F64x4, b: F64x4| F64x4(unsafe { _mm256_sub_pd(a.0, b.0) })),
        (Mul, mul, |a: F64x4, b: F64x4| F64x4(unsafe { _mm256_mul_pd(a.0, b.0) })),
        (Div, div, |a: F64x4, b: F64x4| F64x4(unsafe { _mm256_div_pd(a.0, b.0) }))
    );

    impl Lane for F64x4 {
        const WIDTH: usize = 4;
        const ZERO: Self = F64x4(unsafe { core::mem::transmute::<[f64; 4], __m256d>([0.0; 4]) });
        #[inline(always)]
        fn to_array(self) -> [f64; 8] {
            let mut a = [0.0; 8];
            unsafe { _mm256_storeu_pd(a.as_mut_ptr(), self.0) };
            a
        }
        #[inline(always)]
        fn from_array(a: [f64; 8]) -> Self {
            F64x4(unsafe { _mm256_loadu_pd(a.as_ptr()) })
        }
        #[inline(always)]
        fn mul_add(a: impl Into<Self>, b: impl Into<Self>, c: impl Into<Self>) -> Self {
            F64x4(unsafe { _mm256_fmadd_pd(a.into().0, b.into().0, c.into().0) })
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            F64x4(unsafe { _mm256_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn abs(self) -> Self {
            F64x4(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
        }
        #[inline(always)]
        fn sin_cos(self) -> (Self, Self) {
            sin_cos_vector(self)
        }
        #[inline(always)]
        fn gather<const N: usize>(states: &[[f64; N]]) -> [Self; N] {
            let states = &states[..4];
            let mut out = [Self::ZERO; N];
            for b in (0..N).step_by(4) {
                let mask = mask4(N - b);
                let rows: [__m256d; 4] = core::array::from_fn(|l| unsafe {
                    // At least `min(4, N − b)` entries from `b` on; the mask covers no more.
                    _mm256_maskload_pd(states[l][b..].as_ptr(), mask)
                });
                for (j, v) in transpose4(rows).into_iter().enumerate().take(N - b) {
                    out[b + j] = F64x4(v);
                }
            }
            out
        }
        #[inline(always)]
        fn scatter<const N: usize>(values: &[Self; N], states: &mut [[f64; N]]) {
            let states = &mut states[..4];
            for b in (0..N).step_by(4) {
                let mask = mask4(N - b);
                let columns =
                    core::array::from_fn(|j| values.get(b + j).map_or(Self::ZERO.0, |v| v.0));
                for (l, row) in transpose4(columns).into_iter().enumerate() {
                    // As in `gather`: the mask covers only entries of `states[l]`.
                    unsafe { _mm256_maskstore_pd(states[l][b..].as_mut_ptr(), mask, row) };
                }
            }
        }
    }

    /// The AVX mask of the first `min(4, k)` lanes (sign bit set).
    #[inline(always)]
    fn mask4(k: usize) -> __m256i {
        let on = |l: usize| if l < k { -1i64 } else { 0 };
        unsafe { _mm256_set_epi64x(on(3), on(2), on(1), on(0)) }
    }

    /// Lane `l` of entry `j` into lane `j` of entry `l` (a 4 × 4 transpose).
    #[inline(always)]
    fn transpose4(v: [__m256d; 4]) -> [__m256d; 4] {
        unsafe {
            let t0 = _mm256_unpacklo_pd(v[0], v[1]);
            let t1 = _mm256_unpackhi_pd(v[0], v[1]);
            let t2 = _mm256_unpacklo_pd(v[2], v[3]);
            let t3 = _mm256_unpackhi_pd(v[2], v[3]);
            [
                _mm256_permute2f128_pd::<0x20>(t0, t2),
                _mm256_permute2f128_pd::<0x20>(t1, t3),
                _mm256_permute2f128_pd::<0x31>(t0, t2),
                _mm256_permute2f128_pd::<0x31>(t1, t3),
            ]
        }
    }

    /// Lane `l` of entry `j` into lane `j` of entry `l` (an 8 × 8 transpose: pairs, then
    /// 128-bit blocks twice).
    #[inline(always)]
    fn transpose8(v: [__m512d; 8]) -> [__m512d; 8] {
        unsafe {
            let t: [__m512d; 8] = core::array::from_fn(|i| {
                let (a, b) = (v[i & !1], v[i | 1]);
                if i % 2 == 0 {
                    _mm512_unpacklo_pd(a, b)
                } else {
                    _mm512_unpackhi_pd(a, b)
                }
            });
            // Even lanes from t0, t2, t4, t6; odd lanes from t1, t3, t5, t7.
            let mut out = [_mm512_setzero_pd(); 8];
            for odd in 0..2 {
                let (a, b, c, d) = (t[odd], t[2 + odd], t[4 + odd], t[6 + odd]);
                let s0 = _mm512_shuffle_f64x2::<0x44>(a, b);
                let s1 = _mm512_shuffle_f64x2::<0xEE>(a, b);
                let s2 = _mm512_shuffle_f64x2::<0x44>(c, d);
                let s3 = _mm512_shuffle_f64x2::<0xEE>(c, d);
                out[odd] = _mm512_shuffle_f64x2::<0x88>(s0, s2);
                out[2 + odd] = _mm512_shuffle_f64x2::<0xDD>(s0, s2);
                out[4 + odd] = _mm512_shuffle_f64x2::<0x88>(s1, s3);
                out[6 + odd] = _mm512_shuffle_f64x2::<0xDD>(s1, s3);
            }
            out
        }
    }

    impl Quadrant for F64x4 {
        #[inline(always)]
        fn apply_quadrant(shifted: Self, sin_r: Self, cos_r: Self) -> (Self, Self) {
            unsafe {
                let quadrant = _mm256_castpd_si256(shifted.0);
                let one = _mm256_set1_epi64x(1);
                let two = _mm256_set1_epi64x(2);
                // All ones where the quadrant is odd.
                let swap = _mm256_castsi256_pd(_mm256_sub_epi64(
                    _mm256_setzero_si256(),
                    _mm256_and_si256(quadrant, one),
                ));
                let a = _mm256_blendv_pd(sin_r.0, cos_r.0, swap);
                let b = _mm256_blendv_pd(cos_r.0, sin_r.0, swap);
                let sin_sign = _mm256_slli_epi64::<62>(_mm256_and_si256(quadrant, two));
                let cos_sign =
                    _mm256_slli_epi64::<62>(_mm256_and_si256(_mm256_add_epi64(quadrant, one), two));
                (
                    F64x4(_mm256_xor_pd(a, _mm256_castsi256_pd(sin_sign))),
                    F64x4(_mm256_xor_pd(b, _mm256_castsi256_pd(cos_sign))),
                )
            }
        }
        #[inline(always)]
        fn all_in_reduction_range(self) -> bool {
            unsafe {
                let inside =
                    _mm256_cmp_pd::<_CMP_LT_OQ>(self.abs().0, _mm256_set1_pd(TRIG_REDUCTION_LIMIT));
                _mm256_movemask_pd(inside) == 0b1111
            }
        }
    }

    /// Eight `f64` lanes in one AVX-512 register (see the module docs of `lanes`).
    #[derive(Clone, Copy, Debug)]
    #[repr(transparent)]
    pub struct F64x8(__m512d);

    impl From<f64> for F64x8 {
        #[inline(always)]
        fn from(x: f64) -> Self {
            F64x8(unsafe { _mm512_set1_pd(x) })
        }
    }

    /// `a ^ b` on the bits (AVX-512F has no `xor_pd`; that is AVX-512DQ).
    #[inline(always)]
    fn xor512(a: __m512d, b: __m512i) -> __m512d {
        unsafe { _mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(a), b)) }
    }

    lane_operators!(
        [] F64x8,
        |a: F64x8| F64x8(xor512(a.0, unsafe { _mm512_set1_epi64(i64::MIN) })),
        (Add, add, |a: F64x8, b: F64x8| F64x8(unsafe { _mm512_add_pd(a.0, b.0) })),
        (Sub, sub, |a: F64x8, b: F64x8| F64x8(unsafe { _mm512_sub_pd(a.0, b.0) })),
        (Mul, mul, |a: F64x8, b: F64x8| F64x8(unsafe { _mm512_mul_pd(a.0, b.0) })),
        (Div, div, |a: F64x8, b: F64x8| F64x8(unsafe { _mm512_div_pd(a.0, b.0) }))
    );

    impl Lane for F64x8 {
        const WIDTH: usize = 8;
        const ZERO: Self = F64x8(unsafe { core::mem::transmute::<[f64; 8], __m512d>([0.0; 8]) });
        #[inline(always)]
        fn to_array(self) -> [f64; 8] {
            let mut a = [0.0; 8];
            unsafe { _mm512_storeu_pd(a.as_mut_ptr(), self.0) };
            a
        }
        #[inline(always)]
        fn from_array(a: [f64; 8]) -> Self {
            F64x8(unsafe { _mm512_loadu_pd(a.as_ptr()) })
        }
        #[inline(always)]
        fn mul_add(a: impl Into<Self>, b: impl Into<Self>, c: impl Into<Self>) -> Self {
            F64x8(unsafe { _mm512_fmadd_pd(a.into().0, b.into().0, c.into().0) })
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            F64x8(unsafe { _mm512_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn abs(self) -> Self {
            F64x8(unsafe { _mm512_abs_pd(self.0) })
        }
        #[inline(always)]
        fn sin_cos(self) -> (Self, Self) {
            sin_cos_vector(self)
        }
        #[inline(always)]
        fn gather<const N: usize>(states: &[[f64; N]]) -> [Self; N] {
            let states = &states[..8];
            let mut out = [Self::ZERO; N];
            for b in (0..N).step_by(8) {
                let mask = mask8(N - b);
                let rows: [__m512d; 8] = core::array::from_fn(|l| unsafe {
                    // At least `min(8, N − b)` entries from `b` on; the mask covers no more.
                    _mm512_maskz_loadu_pd(mask, states[l][b..].as_ptr())
                });
                for (j, v) in transpose8(rows).into_iter().enumerate().take(N - b) {
                    out[b + j] = F64x8(v);
                }
            }
            out
        }
        #[inline(always)]
        fn scatter<const N: usize>(values: &[Self; N], states: &mut [[f64; N]]) {
            let states = &mut states[..8];
            for b in (0..N).step_by(8) {
                let mask = mask8(N - b);
                let columns =
                    core::array::from_fn(|j| values.get(b + j).map_or(Self::ZERO.0, |v| v.0));
                for (l, row) in transpose8(columns).into_iter().enumerate() {
                    // As in `gather`: the mask covers only entries of `states[l]`.
                    unsafe { _mm512_mask_storeu_pd(states[l][b..].as_mut_ptr(), mask, row) };
                }
            }
        }
    }

    /// The AVX-512 mask of the first `min(8, k)` lanes.
    #[inline(always)]
    fn mask8(k: usize) -> __mmask8 {
        if k >= 8 {
            0xff
        } else {
            (1u8 << k) - 1
        }
    }

    impl Quadrant for F64x8 {
        #[inline(always)]
        fn apply_quadrant(shifted: Self, sin_r: Self, cos_r: Self) -> (Self, Self) {
            unsafe {
                let quadrant = _mm512_castpd_si512(shifted.0);
                let one = _mm512_set1_epi64(1);
                let two = _mm512_set1_epi64(2);
                let odd = _mm512_test_epi64_mask(quadrant, one);
                let a = _mm512_mask_blend_pd(odd, sin_r.0, cos_r.0);
                let b = _mm512_mask_blend_pd(odd, cos_r.0, sin_r.0);
                let sin_sign = _mm512_slli_epi64::<62>(_mm512_and_si512(quadrant, two));
                let cos_sign =
                    _mm512_slli_epi64::<62>(_mm512_and_si512(_mm512_add_epi64(quadrant, one), two));
                (F64x8(xor512(a, sin_sign)), F64x8(xor512(b, cos_sign)))
            }
        }
        #[inline(always)]
        fn all_in_reduction_range(self) -> bool {
            unsafe {
                _mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.abs().0, _mm512_set1_pd(TRIG_REDUCTION_LIMIT))
                    == 0xff
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `2y` outside the bound `f64: Mul<L>` (under it, `f64 * f64` would resolve to it).
    fn twice(y: f64) -> f64 {
        2.0 * y
    }

    /// Each operation of a lane type, lane by lane, against the scalar operation (bit for
    /// bit), with angles inside and outside the trigonometric reduction's range.
    fn each_lane_is_the_scalar_operation<L: Lane>()
    where
        f64: Mul<L, Output = L>,
    {
        let xs = [0.3, -1.2, 2.5, 7.0, -0.0, 1e-300, 3.0e4, -123.25];
        let ys = [1.5, 0.25, -3.0, 1e-3, 2.0, -7.5, 0.125, 1e5 + 1.0];
        let a = L::from_array(xs);
        let b = L::from_array(ys);
        let lane = |v: L, l: usize| v.to_array()[l];
        for l in 0..L::WIDTH {
            let (x, y) = (xs[l], ys[l]);
            assert_eq!(lane(a + b, l).to_bits(), (x + y).to_bits());
            assert_eq!(lane(a - 2.0, l).to_bits(), (x - 2.0).to_bits());
            assert_eq!(lane(2.0 * b, l).to_bits(), twice(y).to_bits());
            assert_eq!(lane(a / b, l).to_bits(), (x / y).to_bits());
            assert_eq!(lane(-a, l).to_bits(), (-x).to_bits());
            assert_eq!(lane(L::mul_add(a, b, 0.5), l), x.mul_add(y, 0.5));
            assert_eq!(lane(a.sin(), l), x.sin());
            for v in [a, b] {
                let (s, c) = v.sin_cos();
                let (ss, cs) = crate::scalar::sin_cos(v.to_array()[l]);
                assert_eq!(lane(s, l).to_bits(), ss.to_bits(), "sin lane {l}");
                assert_eq!(lane(c, l).to_bits(), cs.to_bits(), "cos lane {l}");
            }
            assert_eq!(lane(b.abs().sqrt(), l), y.abs().sqrt());
            assert_eq!(lane(a.atan2(b), l), x.atan2(y));
        }
        // Eleven entries: whole blocks of 4 and 8 lanes and a remainder.
        let states: Vec<[f64; 11]> = (0..L::WIDTH)
            .map(|l| core::array::from_fn(|i| (100 * l + i) as f64))
            .collect();
        let soa = L::gather(&states);
        for l in 0..L::WIDTH {
            for i in 0..11 {
                assert_eq!(lane(soa[i], l), (100 * l + i) as f64);
            }
        }
        let mut back = vec![[f64::NAN; 11]; L::WIDTH + 1];
        L::scatter(&soa, &mut back);
        assert!(
            back[L::WIDTH].iter().all(|x| x.is_nan()),
            "a state past the lanes kept"
        );
        back.pop();
        assert_eq!(back, states);
    }

    #[test]
    fn plain_lanes_are_the_scalar_operations() {
        each_lane_is_the_scalar_operation::<Lanes<4>>();
        each_lane_is_the_scalar_operation::<Lanes<8>>();
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn vector_lanes_are_the_scalar_operations() {
        #[target_feature(enable = "avx2,fma")]
        fn avx2() {
            each_lane_is_the_scalar_operation::<F64x4>();
        }
        #[target_feature(enable = "avx2,fma,avx512f,avx512vl")]
        fn avx512() {
            each_lane_is_the_scalar_operation::<F64x8>();
        }
        match crate::scalar::x86_level() {
            crate::scalar::X86Level::Avx512 => unsafe {
                avx2();
                avx512();
            },
            crate::scalar::X86Level::Avx2Fma => unsafe { avx2() },
            crate::scalar::X86Level::Baseline => {}
        }
    }
}
