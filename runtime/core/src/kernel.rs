//! Output storage of generated kernels.
//!
//! A generated kernel body writes each of its outputs exactly once, into *slots*
//! (`[MaybeUninit<f64>; N]`, column-major). Its two entry points wrap the same body: the
//! typed function hands it the uninitialised storage of the value it returns (so the
//! kernel writes straight into the caller's result: no zeroing, no copy — a copy of a
//! result just written stalls on store forwarding, measured 23 ns on Panda's `M`), and the
//! `_into` function hands it a caller's array (what the slice-based `Dynamics`
//! implementations use).

use nalgebra::SMatrix;
use std::mem::MaybeUninit;

/// The output slots of one part of a kernel's result.
pub type Slots<const N: usize> = [MaybeUninit<f64>; N];

/// The slots of a fixed-size matrix (or vector) being built: `N = R·C`, column-major.
#[inline(always)]
pub fn matrix_slots<const R: usize, const C: usize, const N: usize>(
    m: &mut MaybeUninit<SMatrix<f64, R, C>>,
) -> &mut Slots<N> {
    const { assert!(R * C == N) };
    // SAFETY: `SMatrix<f64, R, C>` is `#[repr(C)]` around `ArrayStorage`, which is
    // `#[repr(transparent)]` over `[[f64; R]; C]`: the same size and alignment as
    // `[f64; N]` (asserted above), so as `MaybeUninit` slots (no validity requirement).
    unsafe { &mut *m.as_mut_ptr().cast::<Slots<N>>() }
}

/// The slots of an array being built (a transform's 12 numbers).
#[inline(always)]
pub fn array_slots<const N: usize>(a: &mut MaybeUninit<[f64; N]>) -> &mut Slots<N> {
    // SAFETY: `MaybeUninit<[f64; N]>` and `[MaybeUninit<f64>; N]` have the same layout.
    unsafe { &mut *a.as_mut_ptr().cast::<Slots<N>>() }
}

/// A caller's initialised array as kernel slots, to be overwritten in place.
///
/// # Safety
/// Only initialised values may be written through the result (`MaybeUninit::write` of an
/// `f64`): writing `MaybeUninit::uninit()` would leave `x` uninitialised. Generated
/// kernel bodies only call `write`.
#[inline(always)]
pub unsafe fn slots_of<const N: usize>(x: &mut [f64; N]) -> &mut Slots<N> {
    // SAFETY: same layout; the caller upholds that only initialised values are written.
    unsafe { &mut *(x as *mut [f64; N]).cast::<Slots<N>>() }
}

/// A fixed-size array viewed as the nalgebra vector generated kernels take (no copy).
#[inline(always)]
pub fn vector_ref<const N: usize>(x: &[f64; N]) -> &nalgebra::SVector<f64, N> {
    // SAFETY: `SVector<f64, N>` is `#[repr(C)]` around `ArrayStorage<f64, N, 1>`, which is
    // `#[repr(transparent)]` over `[[f64; N]; 1]`: the layout of `[f64; N]`, and every
    // value of one is a valid value of the other.
    unsafe { &*(x as *const [f64; N]).cast::<nalgebra::SVector<f64, N>>() }
}
