//! A logged closed-loop run held against the analysis' predictions (step 6 of the
//! [module docs](super)): `V(t)` along the run under `V_bound(t)`, `‖e(t)‖` under
//! `√(2 V_bound(t)/k_p,min)`, and when `‖e‖` entered its ultimate bound for good.

use super::analysis::comparison_bound;
use super::{DcalAnalysis, SampledBound};
use crate::reference::JointReference;
use gendyn_core::dynamics::Dynamics;
use gendyn_core::error::DynamicsError;
use gendyn_core::trajectory::JointTrajectory;
use nalgebra::{SMatrix, SVector};

/// Relative slack of the comparisons (rounding in `V` and in the bound's exponential).
const SLACK: f64 = 1e-9;

/// How a run compares with the bounds of a [`DcalAnalysis`].
#[derive(Clone, Debug, PartialEq)]
pub struct BoundCheck {
    /// `V(t_k) = ½ r_kᵀ M(q_k) r_k + ½ e_kᵀ K_p e_k` at the logged times, with the plant's `M`.
    pub v: Vec<f64>,
    /// `‖e(t_k)‖` (rad).
    pub error: Vec<f64>,
    /// The bound on `‖e(t_k)‖` from the level of `V`: `√(2 V_bound(t_k) / k_p,min)`.
    pub error_bound: Vec<f64>,
    /// `V(t_k) ≤ V_bound(t_k)` at every logged time.
    pub v_bound_held: bool,
    /// `‖e(t_k)‖ ≤ error_bound[k]` at every logged time.
    pub error_bound_held: bool,
    /// The first logged time from which `‖e‖` stays inside the ultimate error bound
    /// `√(2ε/(c·k_p,min))` (`None`: it is outside at the last logged time).
    pub entered_at: Option<f64>,
    /// `max V/V_bound` over the second half of the run: how much of the bound the ultimate
    /// motion uses.
    pub v_ratio: f64,
}

impl<const N: usize> DcalAnalysis<N> {
    /// Check the logged motion of a run of the law on `plant` (whose `M` enters `V`)
    /// following `reference`. `V(0)` is the run's own first value. Errs on a run of another
    /// size or without samples, or when the plant's `M` cannot be evaluated.
    pub fn check_run(
        &self,
        plant: &mut dyn Dynamics,
        reference: &dyn JointReference,
        run: &JointTrajectory,
    ) -> Result<BoundCheck, DynamicsError> {
        self.check_against((self.decay, self.gains.eps), plant, reference, run)
    }

    /// [`Self::check_run`] against the sampled-data bound of a loop run behind a zero-order
    /// hold (step 7): `V` under [`SampledBound::v_bound`], `‖e‖` under its error bound, the
    /// ultimate bound [`SampledBound::ultimate_error_bound`].
    pub fn check_sampled_run(
        &self,
        sampled: &SampledBound,
        plant: &mut dyn Dynamics,
        reference: &dyn JointReference,
        run: &JointTrajectory,
    ) -> Result<BoundCheck, DynamicsError> {
        self.check_against((sampled.decay, sampled.epsilon), plant, reference, run)
    }

    /// The run against `V(t) ≤ V(0)e^{−ct} + (ε/c)(1 − e^{−ct})` for `(c, ε) = bound`.
    fn check_against(
        &self,
        (decay, eps): (f64, f64),
        plant: &mut dyn Dynamics,
        reference: &dyn JointReference,
        run: &JointTrajectory,
    ) -> Result<BoundCheck, DynamicsError> {
        for (name, got) in [
            ("plant coordinates", plant.nv()),
            ("reference coordinates", reference.nv()),
            ("run coordinates", run.nv()),
        ] {
            if got != N {
                return Err(DynamicsError::Dimension {
                    name,
                    got,
                    expected: N,
                });
            }
        }
        if run.is_empty() {
            return Err(DynamicsError::InvalidArgument {
                name: "run",
                reason: "has no logged samples".into(),
            });
        }
        let lambda = self.gains.lambda;
        let (mut q_d, mut qd_d, mut qdd_d) = (
            SVector::<f64, N>::zeros(),
            SVector::<f64, N>::zeros(),
            SVector::<f64, N>::zeros(),
        );
        let mut m = SMatrix::<f64, N, N>::zeros();
        let (samples, times) = (run.len(), run.times());
        let (mut v, mut error) = (Vec::with_capacity(samples), Vec::with_capacity(samples));
        for (k, &t) in times.iter().enumerate() {
            reference.sample(
                t,
                q_d.as_mut_slice(),
                qd_d.as_mut_slice(),
                qdd_d.as_mut_slice(),
            )?;
            let e = q_d - SVector::<f64, N>::from_column_slice(run.q(k));
            let r = qd_d - SVector::<f64, N>::from_column_slice(run.qd(k)) + e * lambda;
            plant.mass_matrix(run.q(k), m.as_mut_slice())?;
            v.push(self.lyapunov(&m, &e, &r));
            error.push(e.norm());
        }
        let (v0, t_end) = (v[0], times[samples - 1]);
        let within = |x: f64, bound: f64| x <= bound * (1.0 + SLACK) + 1e-15;
        let mut v_bound_held = true;
        let mut v_ratio = 0.0f64;
        let v_bound = |t: f64| comparison_bound(decay, eps, t, v0);
        for (&v_k, &t) in v.iter().zip(times) {
            let bound = v_bound(t);
            v_bound_held &= within(v_k, bound);
            if t >= 0.5 * t_end && bound > 0.0 {
                v_ratio = v_ratio.max(v_k / bound);
            }
        }
        let error_bound: Vec<f64> = times
            .iter()
            .map(|&t| (2.0 * v_bound(t) / self.kp_min).sqrt())
            .collect();
        let ultimate = (2.0 * eps / (decay * self.kp_min)).sqrt();
        let error_bound_held = error.iter().zip(&error_bound).all(|(e, b)| within(*e, *b));
        Ok(BoundCheck {
            entered_at: entered_for_good(times, &error, ultimate),
            v,
            error,
            error_bound,
            v_bound_held,
            error_bound_held,
            v_ratio,
        })
    }
}

/// The first time `t[k]` from which every `values[k..]` is `≤ bound` (`None` if the last
/// one is not).
pub fn entered_for_good(t: &[f64], values: &[f64], bound: f64) -> Option<f64> {
    match values.iter().rposition(|x| *x > bound) {
        None => t.first().copied(),
        Some(k) if k + 1 < t.len() => Some(t[k + 1]),
        Some(_) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::entered_for_good;

    #[test]
    fn entered_for_good_is_the_first_time_after_the_last_excursion() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        assert_eq!(
            entered_for_good(&t, &[5.0, 0.5, 2.0, 0.5, 0.1], 1.0),
            Some(3.0)
        );
        assert_eq!(
            entered_for_good(&t, &[0.5, 0.5, 0.2, 0.5, 0.1], 1.0),
            Some(0.0)
        );
        assert_eq!(entered_for_good(&t, &[0.5, 0.5, 0.2, 0.5, 1.1], 1.0), None);
        assert_eq!(entered_for_good(&[], &[], 1.0), None);
    }
}
