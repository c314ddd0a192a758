//! `W` independent `f64` values computed in lock step — what a generated kernel's batch body
//! is written in: every scalar of the straight-line code becomes a [`Lanes`], so one pass of
//! the code evaluates `W` states (structure of arrays). Compiled inside an AVX2 (`W = 4`)
//! or AVX-512 (`W = 8`) function, each operation is one vector instruction.
//!
//! Every operation is the one the scalar body performs, per lane — `mul_add` fused as in the
//! scalar bodies' AVX2/AVX-512 paths, [`sin_cos`] through
//! [`scalar::sin_cos_array`](crate::scalar::sin_cos_array), a lone `.sin()` as `f64::sin` — so
//! a batch result is bit-identical to the scalar kernel's at the same dispatch level.

// Index loops over the lanes read as the per-lane formulas do.
#![allow(clippy::needless_range_loop)]

use core::ops::{Add, Div, Mul, Neg, Sub};

/// `W` lanes of `f64` (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(transparent)]
pub struct Lanes<const W: usize>(pub [f64; W]);

impl<const W: usize> Lanes<W> {
    /// Every lane zero.
    pub const ZERO: Self = Lanes([0.0; W]);

    /// Every lane `x`.
    #[inline(always)]
    pub fn splat(x: f64) -> Self {
        Lanes([x; W])
    }

    /// `f` of each lane.
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Lanes(self.0.map(f))
    }

    /// `f` of each pair of lanes.
    #[inline(always)]
    pub fn zip(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let mut out = [0.0; W];
        for l in 0..W {
            out[l] = f(self.0[l], other.0[l]);
        }
        Lanes(out)
    }

    /// `a·b + c` per lane with one rounding (`f64::mul_add`): for code compiled with FMA
    /// enabled, as the scalar bodies' AVX2/AVX-512 paths are.
    #[inline(always)]
    pub fn mul_add(a: impl Into<Self>, b: impl Into<Self>, c: impl Into<Self>) -> Self {
        let (a, b, c) = (a.into(), b.into(), c.into());
        let mut out = [0.0; W];
        for l in 0..W {
            out[l] = a.0[l].mul_add(b.0[l], c.0[l]);
        }
        Lanes(out)
    }

    /// [`crate::scalar::mul_add`] per lane (fused only on FMA targets): what the small,
    /// inlined scalar kernels use.
    #[inline(always)]
    pub fn mul_add_portable(a: impl Into<Self>, b: impl Into<Self>, c: impl Into<Self>) -> Self {
        let (a, b, c) = (a.into(), b.into(), c.into());
        let mut out = [0.0; W];
        for l in 0..W {
            out[l] = crate::scalar::mul_add(a.0[l], b.0[l], c.0[l]);
        }
        Lanes(out)
    }

    /// Square root per lane.
    #[inline(always)]
    pub fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }
    /// Sine per lane (`f64::sin`, as a scalar body's lone `.sin()`).
    #[inline(always)]
    pub fn sin(self) -> Self {
        self.map(f64::sin)
    }
    /// Cosine per lane (`f64::cos`).
    #[inline(always)]
    pub fn cos(self) -> Self {
        self.map(f64::cos)
    }
    /// Tangent per lane.
    #[inline(always)]
    pub fn tan(self) -> Self {
        self.map(f64::tan)
    }
    /// `eˣ` per lane.
    #[inline(always)]
    pub fn exp(self) -> Self {
        self.map(f64::exp)
    }
    /// Natural logarithm per lane.
    #[inline(always)]
    pub fn ln(self) -> Self {
        self.map(f64::ln)
    }
    /// Absolute value per lane.
    #[inline(always)]
    pub fn abs(self) -> Self {
        self.map(f64::abs)
    }
    /// `selfᵉ` per lane.
    #[inline(always)]
    pub fn powf(self, e: impl Into<Self>) -> Self {
        self.zip(e.into(), f64::powf)
    }
    /// `atan2(self, x)` per lane.
    #[inline(always)]
    pub fn atan2(self, x: impl Into<Self>) -> Self {
        self.zip(x.into(), f64::atan2)
    }

    /// Lane `l` of each of `N` values: the structure-of-arrays form of `N`-vectors, one per
    /// lane (`states.len() == W`).
    #[inline(always)]
    pub fn gather<const N: usize>(states: &[[f64; N]]) -> [Self; N] {
        let mut out = [Self::ZERO; N];
        for (l, state) in states.iter().enumerate().take(W) {
            for i in 0..N {
                out[i].0[l] = state[i];
            }
        }
        out
    }

    /// The inverse of [`Lanes::gather`]: lane `l` of `values` into `states[l]`.
    #[inline(always)]
    pub fn scatter<const N: usize>(values: &[Self; N], states: &mut [[f64; N]]) {
        for (l, state) in states.iter_mut().enumerate().take(W) {
            for i in 0..N {
                state[i] = values[i].0[l];
            }
        }
    }
}

impl<const W: usize> From<f64> for Lanes<W> {
    #[inline(always)]
    fn from(x: f64) -> Self {
        Lanes::splat(x)
    }
}

/// `(sin x, cos x)` per lane, bit-identical to [`crate::scalar::sin_cos`] per lane.
#[inline(always)]
pub fn sin_cos<const W: usize>(x: Lanes<W>) -> (Lanes<W>, Lanes<W>) {
    let (s, c) = crate::scalar::sin_cos_array(x.0);
    (Lanes(s), Lanes(c))
}

/// [`sin_cos`] of several lane values (what a kernel's one `sin_cos_array` over its joint
/// angles becomes in its batch body).
#[inline(always)]
pub fn sin_cos_array<const W: usize, const N: usize>(
    x: [Lanes<W>; N],
) -> ([Lanes<W>; N], [Lanes<W>; N]) {
    let (mut s, mut c) = ([Lanes::ZERO; N], [Lanes::ZERO; N]);
    for i in 0..N {
        (s[i], c[i]) = sin_cos(x[i]);
    }
    (s, c)
}

macro_rules! lane_operator {
    ($trait:ident, $method:ident, $op:tt) => {
        impl<const W: usize> $trait for Lanes<W> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, rhs: Self) -> Self {
                self.zip(rhs, |a, b| a $op b)
            }
        }
        impl<const W: usize> $trait<f64> for Lanes<W> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, rhs: f64) -> Self {
                self.map(|a| a $op rhs)
            }
        }
        impl<const W: usize> $trait<Lanes<W>> for f64 {
            type Output = Lanes<W>;
            #[inline(always)]
            fn $method(self, rhs: Lanes<W>) -> Lanes<W> {
                rhs.map(|b| self $op b)
            }
        }
    };
}

lane_operator!(Add, add, +);
lane_operator!(Sub, sub, -);
lane_operator!(Mul, mul, *);
lane_operator!(Div, div, /);

impl<const W: usize> Neg for Lanes<W> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|a| -a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_lane_is_the_scalar_operation() {
        let a = Lanes([0.3, -1.2, 2.5, 7.0]);
        let b = Lanes([1.5, 0.25, -3.0, 1e-3]);
        for l in 0..4 {
            let (x, y) = (a.0[l], b.0[l]);
            assert_eq!((a + b).0[l], x + y);
            assert_eq!((a - 2.0).0[l], x - 2.0);
            assert_eq!((2.0 * b).0[l], 2.0 * y);
            assert_eq!((a / b).0[l], x / y);
            assert_eq!((-a).0[l], -x);
            assert_eq!(Lanes::mul_add(a, b, 0.5).0[l], x.mul_add(y, 0.5));
            assert_eq!(a.sin().0[l], x.sin());
            assert_eq!(sin_cos(a).0 .0[l], crate::scalar::sin_cos(x).0);
            assert_eq!(sin_cos(a).1 .0[l], crate::scalar::sin_cos(x).1);
            assert_eq!(b.abs().sqrt().0[l], y.abs().sqrt());
            assert_eq!(a.atan2(b).0[l], x.atan2(y));
        }
        let states = [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0], [7.0, 8.0]];
        let soa = Lanes::<4>::gather(&states);
        assert_eq!(soa[1].0, [2.0, 4.0, 6.0, 8.0]);
        let mut back = [[0.0; 2]; 4];
        Lanes::scatter(&soa, &mut back);
        assert_eq!(back, states);
    }
}
