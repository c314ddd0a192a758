//! Joint-space motions in time: the [`JointReference`] trait (`t ↦ q_d, q̇_d, q̈_d`), which
//! tracking controllers follow and planners produce, [`reference_bounds`], the
//! `sup ‖q̇_d‖, sup ‖q̈_d‖` that robust-control analyses need, and [`JointTrajectory`], the
//! one sampled layout (simulation logs, resampled time-optimal motions, sampled
//! references).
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
    let identity: Vec<f64> = (0..n * n)
        .map(|k| if k % (n + 1) == 0 { 1.0 } else { 0.0 })
        .collect();
    weighted_reference_bounds(reference, dt, &identity)
}

/// `(sup ‖S q̇_d‖₂, sup ‖S q̈_d‖₂)` for an `nv × nv` matrix `S` (column-major), sampled like
/// [`reference_bounds`]. Errs where the reference cannot be sampled or `weight` has the
/// wrong size.
pub fn weighted_reference_bounds(
    reference: &dyn JointReference,
    dt: f64,
    weight: &[f64],
) -> Result<(f64, f64), DynamicsError> {
    let n = reference.nv();
    if weight.len() != n * n {
        return Err(DynamicsError::Dimension {
            name: "weight entries",
            got: weight.len(),
            expected: n * n,
        });
    }
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut v, mut a) = (0.0f64, 0.0f64);
    let weighted = |x: &[f64]| {
        (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| weight[j * n + i] * x[j])
                    .sum::<f64>()
                    .powi(2)
            })
            .sum::<f64>()
            .sqrt()
    };
    let steps = (reference.duration() / dt.max(1e-6)).ceil() as usize;
    for k in 0..=steps {
        let t = (k as f64 * dt).min(reference.duration());
        reference.sample(t, &mut q, &mut qd, &mut qdd)?;
        v = v.max(weighted(&qd));
        a = a.max(weighted(&qdd));
    }
    Ok((v, a))
}

/// The sample times of a motion of length `duration` at `rate` per second: `k / rate` for
/// `k = 0 … ⌊duration · rate⌋`, and `duration` itself if it is not one of them. A rate that
/// is not finite and > 0 gives `[0, duration]`.
pub fn sample_times(duration: f64, rate: f64) -> Vec<f64> {
    let steps = if rate > 0.0 && rate.is_finite() {
        (duration * rate).floor() as usize
    } else {
        0
    };
    let mut times = vec![0.0];
    times.extend((1..=steps).map(|k| k as f64 / rate));
    if times.last().is_none_or(|&t| t < duration) {
        times.push(duration);
    }
    times
}

/// A joint motion sampled in time — the one layout of simulation logs, resampled
/// time-optimal motions and sampled references: the times and, per sample, `q` (`nq`
/// values) and `q̇`, `q̈` (`nv` values each), stored sample-major (sample `k`'s `q̇` at
/// `[k·nv, (k+1)·nv)`). `nq = nv` unless the robot has free-flyer or spherical joints.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointTrajectory {
    nq: usize,
    nv: usize,
    t: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
}

impl JointTrajectory {
    /// No samples yet, `nv` coordinates (`nq = nv`).
    pub fn new(nv: usize) -> Self {
        JointTrajectory::on_configuration_space(nv, nv)
    }
    /// No samples yet, configurations of `nq` entries and velocities of `nv`.
    pub fn on_configuration_space(nq: usize, nv: usize) -> Self {
        JointTrajectory {
            nq,
            nv,
            ..Default::default()
        }
    }
    /// No samples yet, room for `samples` (`nq = nv`).
    pub fn with_capacity(nv: usize, samples: usize) -> Self {
        JointTrajectory {
            nq: nv,
            nv,
            t: Vec::with_capacity(samples),
            q: Vec::with_capacity(samples * nv),
            qd: Vec::with_capacity(samples * nv),
            qdd: Vec::with_capacity(samples * nv),
        }
    }
    /// Append a sample. Errs if `q` is not `nq` long or `q̇`, `q̈` not `nv` long.
    pub fn push(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> Result<(), DynamicsError> {
        for (name, x, n) in [
            ("q", q, self.nq),
            ("qd", qd, self.nv),
            ("qdd", qdd, self.nv),
        ] {
            if x.len() != n {
                return Err(DynamicsError::Dimension {
                    name,
                    got: x.len(),
                    expected: n,
                });
            }
        }
        self.t.push(t);
        self.q.extend_from_slice(q);
        self.qd.extend_from_slice(qd);
        self.qdd.extend_from_slice(qdd);
        Ok(())
    }
    /// `reference` sampled every `1/rate` seconds from 0, plus its end if that is not a
    /// sample. Errs on a rate that is not finite and > 0, more than 1e8 samples, or a
    /// sample the reference cannot give.
    pub fn from_reference(
        reference: &dyn JointReference,
        rate: f64,
    ) -> Result<Self, DynamicsError> {
        let duration = reference.duration();
        if !(rate.is_finite() && rate > 0.0 && duration * rate <= 1e8) {
            return Err(DynamicsError::InvalidArgument {
                name: "rate",
                reason: format!("must be finite and > 0 with at most 1e8 samples, got {rate}"),
            });
        }
        let n = reference.nv();
        let times = sample_times(duration, rate);
        let mut out = JointTrajectory::with_capacity(n, times.len());
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for t in times {
            reference.sample(t, &mut q, &mut qd, &mut qdd)?;
            out.push(t, &q, &qd, &qdd)?;
        }
        Ok(out)
    }
    /// Number of coordinates.
    pub fn nv(&self) -> usize {
        self.nv
    }
    /// Number of configuration entries per sample.
    pub fn nq(&self) -> usize {
        self.nq
    }
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// The sample times.
    pub fn times(&self) -> &[f64] {
        &self.t
    }
    /// `q` of sample `k`.
    pub fn q(&self, k: usize) -> &[f64] {
        &self.q[k * self.nq..(k + 1) * self.nq]
    }
    /// `q̇` of sample `k`.
    pub fn qd(&self, k: usize) -> &[f64] {
        &self.qd[k * self.nv..(k + 1) * self.nv]
    }
    /// `q̈` of sample `k`.
    pub fn qdd(&self, k: usize) -> &[f64] {
        &self.qdd[k * self.nv..(k + 1) * self.nv]
    }
    /// `(q, q̇, q̈)` of sample `k`.
    pub fn state(&self, k: usize) -> (&[f64], &[f64], &[f64]) {
        (self.q(k), self.qd(k), self.qdd(k))
    }
    /// Every `q`, sample-major (`len() · nq` values).
    pub fn positions(&self) -> &[f64] {
        &self.q
    }
    /// Every `q̇`, sample-major.
    pub fn velocities(&self) -> &[f64] {
        &self.qd
    }
    /// Every `q̈`, sample-major.
    pub fn accelerations(&self) -> &[f64] {
        &self.qdd
    }
}
