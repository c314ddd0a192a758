//! The DCAL-like robust tracking law of `shared/dcal.md` (seed 002, second paper; issue 9,
//! first piece): PD on the tracking error plus the nominal dynamics evaluated on the
//! **desired** trajectory, a nonlinear term growing with the error, and a smooth robust term,
//!
//! ```text
//! e = q_d − q,  ė = q̇_d − q̇,  r = ė + λ e,
//! τ = Y_d θ₀ + K_v r + K_p e + k_n ‖e‖² r + ρ² r / (ρ ‖r‖ + ε),
//! Y_d θ₀ = M₀(q_d) q̈_d + C₀(q_d, q̇_d) q̇_d + g₀(q_d)  (= RNEA₀(q_d, q̇_d, q̈_d)).
//! ```
//!
//! `Y_d θ₀` depends on the reference only, so it can be precomputed along it
//! ([`DcalLaw::control_with_compensation`]) or evaluated on line through any [`Dynamics`]
//! ([`DcalLaw::control`]). Nominal friction `F₀(q̇_d)` is the caller's to add to the
//! compensation (the runtime's dynamics carry none, DESIGN.md §4). The gain conditions,
//! `ρ` from an uncertainty box and the ultimate bound are the rest of issue 9.
//!
//! Fixed size (`N` coordinates), allocation-free per step.

use crate::dynamics::Dynamics;
use crate::error::DynamicsError;
use nalgebra::{SMatrix, SVector};

/// Gains of [`DcalLaw`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DcalGains<const N: usize> {
    /// `K_p`, symmetric positive definite.
    pub kp: SMatrix<f64, N, N>,
    /// `K_v`, symmetric positive definite.
    pub kv: SMatrix<f64, N, N>,
    /// `λ > 0` of the filtered error `r = ė + λ e` (scalar: the analysis needs `K_p λ` SPD).
    pub lambda: f64,
    /// `k_n ≥ 0`, the gain of `‖e‖² r`.
    pub kn: f64,
    /// `ρ ≥ 0`, the bound on the mismatch the robust term covers.
    pub rho: f64,
    /// `ε > 0`, the boundary layer of the robust term.
    pub eps: f64,
}

impl<const N: usize> DcalGains<N> {
    /// Diagonal gains: `K_p = kp I`, `K_v = kv I`.
    pub fn diagonal(kp: f64, kv: f64, lambda: f64, kn: f64, rho: f64, eps: f64) -> Self {
        DcalGains {
            kp: SMatrix::identity() * kp,
            kv: SMatrix::identity() * kv,
            lambda,
            kn,
            rho,
            eps,
        }
    }
}

/// The parts of one control step, for analysis and plots.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DcalStep<const N: usize> {
    /// `e = q_d − q`.
    pub e: SVector<f64, N>,
    /// `r = ė + λ e`.
    pub r: SVector<f64, N>,
    /// The commanded torque.
    pub tau: SVector<f64, N>,
}

/// The DCAL-like law for a robot with `N` coordinates.
#[derive(Clone, Debug)]
pub struct DcalLaw<const N: usize> {
    gains: DcalGains<N>,
}

fn is_spd<const N: usize>(m: &SMatrix<f64, N, N>) -> bool {
    (m - m.transpose()).amax() <= 1e-12 * m.amax().max(1.0) && m.cholesky().is_some()
}

impl<const N: usize> DcalLaw<N> {
    /// Check the gains (`K_p`, `K_v` SPD, `λ > 0`, `k_n, ρ ≥ 0`, `ε > 0`, all finite) and the
    /// robot's size.
    pub fn new(robot: &dyn Dynamics, gains: DcalGains<N>) -> Result<Self, DynamicsError> {
        if robot.nv() != N {
            return Err(DynamicsError::Dimension {
                name: "robot coordinates (DcalLaw<N>)",
                got: robot.nv(),
                expected: N,
            });
        }
        for (name, m) in [("K_p", &gains.kp), ("K_v", &gains.kv)] {
            if !m.iter().all(|x| x.is_finite()) || !is_spd(m) {
                return Err(DynamicsError::NotPositiveDefinite { name, column: 0 });
            }
        }
        let scalars = [
            ("lambda", gains.lambda, gains.lambda > 0.0),
            ("k_n", gains.kn, gains.kn >= 0.0),
            ("rho", gains.rho, gains.rho >= 0.0),
            ("epsilon", gains.eps, gains.eps > 0.0),
        ];
        for (name, v, ok) in scalars {
            if !(ok && v.is_finite()) {
                return Err(DynamicsError::NonFinite { name, index: 0 });
            }
        }
        Ok(DcalLaw { gains })
    }

    /// The gains.
    pub fn gains(&self) -> &DcalGains<N> {
        &self.gains
    }

    /// One step with the compensation `Y_d θ₀` given (precomputed along the reference).
    #[allow(clippy::too_many_arguments)]
    pub fn control_with_compensation(
        &self,
        compensation: &SVector<f64, N>,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        q_des: &SVector<f64, N>,
        qd_des: &SVector<f64, N>,
    ) -> DcalStep<N> {
        let g = &self.gains;
        let e = q_des - q;
        let r = (qd_des - qd) + e * g.lambda;
        let robust = if g.rho > 0.0 {
            r * (g.rho * g.rho / (g.rho * r.norm() + g.eps))
        } else {
            SVector::zeros()
        };
        let tau = compensation + g.kv * r + g.kp * e + r * (g.kn * e.norm_squared()) + robust;
        DcalStep { e, r, tau }
    }

    /// One step with `Y_d θ₀ = RNEA(q_d, q̇_d, q̈_d)` of `nominal` (generated or generic).
    pub fn control(
        &self,
        nominal: &mut dyn Dynamics,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        q_des: &SVector<f64, N>,
        qd_des: &SVector<f64, N>,
        qdd_des: &SVector<f64, N>,
    ) -> Result<DcalStep<N>, DynamicsError> {
        let mut comp = SVector::<f64, N>::zeros();
        nominal.inverse_dynamics(
            q_des.as_slice(),
            qd_des.as_slice(),
            qdd_des.as_slice(),
            comp.as_mut_slice(),
        )?;
        let step = self.control_with_compensation(&comp, q, qd, q_des, qd_des);
        if let Some(i) = step.tau.iter().position(|x| !x.is_finite()) {
            return Err(DynamicsError::NonFiniteResult {
                name: "DCAL torque",
                index: i,
            });
        }
        Ok(step)
    }
}
