//! Joint-space motions in time: the [`JointReference`] trait (`t ↦ q_d, q̇_d, q̈_d`), which
//! tracking controllers follow and planners produce, and [`reference_bounds`], the
//! `sup ‖q̇_d‖, sup ‖q̈_d‖` that robust-control analyses need.
//!
//! Outside `[0, duration]` a reference holds its end values (`q` at the nearer end, the
//! velocity and acceleration of that end).

use crate::error::DynamicsError;

/// A desired joint motion.
pub trait JointReference {
    /// Number of coordinates.
    fn nv(&self) -> usize;
    /// Its length in time (s).
    fn duration(&self) -> f64;
    /// `q_d(t)`, `q̇_d(t)`, `q̈_d(t)` into slices of length [`JointReference::nv`]. Errs
    /// ([`DynamicsError::Reference`]) where the reference has no value; the outputs are
    /// then unspecified.
    fn sample(
        &self,
        t: f64,
        q: &mut [f64],
        qd: &mut [f64],
        qdd: &mut [f64],
    ) -> Result<(), DynamicsError>;
}

/// `(sup ‖q̇_d‖₂, sup ‖q̈_d‖₂)` over `[0, duration]`, sampled every `dt` seconds (and at the
/// end). Errs where the reference cannot be sampled.
pub fn reference_bounds(
    reference: &dyn JointReference,
    dt: f64,
) -> Result<(f64, f64), DynamicsError> {
    let n = reference.nv();
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut v, mut a) = (0.0f64, 0.0f64);
    let steps = (reference.duration() / dt.max(1e-6)).ceil() as usize;
    for k in 0..=steps {
        let t = (k as f64 * dt).min(reference.duration());
        reference.sample(t, &mut q, &mut qd, &mut qdd)?;
        v = v.max(qd.iter().map(|x| x * x).sum::<f64>().sqrt());
        a = a.max(qdd.iter().map(|x| x * x).sum::<f64>().sqrt());
    }
    Ok((v, a))
}
