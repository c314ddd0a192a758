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

impl Scalar for f64 {
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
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
