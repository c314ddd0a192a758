//! The posture objective: a secondary torque the projector keeps off the tracked rows.

// Index loops over small matrices read as the formulas do.
#![allow(clippy::needless_range_loop)]

use crate::linalg;
use gendyn_core::dynamics::check_input;
use gendyn_core::error::DynamicsError;

/// A posture PD secondary torque `τ₀ = M (kp (q_rest − q) − kd q̇)` (gains in 1/s², 1/s,
/// so one choice suits any robot), applied through the projector so it cannot disturb the
/// tracked rows. Without a secondary objective a redundant arm drifts in the null space.
#[derive(Clone, Debug, PartialEq)]
pub struct Posture {
    /// The rest posture (`None`: damping only).
    pub rest: Option<Vec<f64>>,
    /// Stiffness (1/s²).
    pub kp: f64,
    /// Damping (1/s).
    pub kd: f64,
}

impl Posture {
    /// Posture damping only: `kd = 10 /s`, no stiffness (the default of the examples).
    pub fn damping() -> Posture {
        Posture {
            rest: None,
            kp: 0.0,
            kd: 10.0,
        }
    }
    /// A critically damped pull to `rest`: `kp = 25 /s²`, `kd = 10 /s` (ω = 5 rad/s).
    pub fn pd(rest: Vec<f64>) -> Posture {
        Posture {
            rest: Some(rest),
            kp: 25.0,
            kd: 10.0,
        }
    }
    /// Errs unless the gains are finite and ≥ 0 and the rest posture has `n` finite entries.
    pub fn check(&self, n: usize) -> Result<(), DynamicsError> {
        for (name, v) in [("posture kp", self.kp), ("posture kd", self.kd)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(DynamicsError::InvalidArgument {
                    name,
                    reason: format!("must be finite and ≥ 0, got {v}"),
                });
            }
        }
        if let Some(rest) = &self.rest {
            if rest.len() != n {
                return Err(DynamicsError::Dimension {
                    name: "posture rest",
                    got: rest.len(),
                    expected: n,
                });
            }
            check_input("posture rest", rest, n)?;
        }
        Ok(())
    }
    /// The acceleration `w = kp (q_rest − q) − kd q̇` (so `τ₀ = M w`).
    pub fn acceleration(&self, q: &[f64], qd: &[f64], w: &mut [f64]) {
        for i in 0..q.len() {
            let pull = self.rest.as_ref().map_or(0.0, |r| self.kp * (r[i] - q[i]));
            w[i] = pull - self.kd * qd[i];
        }
    }
    /// `τ₀` at `(q, q̇)` for mass matrix `M` (n×n column-major); `work` has length n.
    pub fn torque(
        &self,
        mass_matrix: &[f64],
        q: &[f64],
        qd: &[f64],
        work: &mut [f64],
        tau0: &mut [f64],
    ) {
        let n = q.len();
        for i in 0..n {
            let pull = self.rest.as_ref().map_or(0.0, |r| self.kp * (r[i] - q[i]));
            work[i] = pull - self.kd * qd[i];
        }
        tau0[..n].iter_mut().for_each(|x| *x = 0.0);
        for (k, wk) in work.iter().enumerate().take(n) {
            linalg::axpy(*wk, &mass_matrix[n * k..n * (k + 1)], tau0);
        }
    }
}
