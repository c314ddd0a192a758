//! The two classical joint-space tracking laws every other controller is measured against
//! (`gendyn compare` runs them beside the exact and robust laws):
//!
//! - PD with gravity compensation, `τ = K_p e + K_v ė + g₀(q)`, `e = q_d − q`: no model of
//!   the inertia or Coriolis terms, so its error grows with the reference's speed;
//! - computed torque, `τ = M₀(q)(q̈_d + 2ω ė + ω² e) + h₀(q, q̇)`: the nominal model
//!   inverted, so on an exact model every joint's error obeys `ë + 2ω ė + ω² e = 0`
//!   (critically damped at `ω`).
//!
//! Fixed size (`N` coordinates) over any [`Dynamics`] (generic model or generated robot),
//! allocation-free per step; results are checked finite.

use gendyn_core::constraint::check_result;
use gendyn_core::dynamics::Dynamics;
use gendyn_core::error::DynamicsError;
use nalgebra::{DMatrix, SMatrix, SVector};

fn check_size<const N: usize>(
    robot: &dyn Dynamics,
    law: &'static str,
) -> Result<(), DynamicsError> {
    if robot.nv() != N {
        return Err(DynamicsError::Dimension {
            name: law,
            got: robot.nv(),
            expected: N,
        });
    }
    Ok(())
}

/// PD on the joint error plus the nominal gravity torque: `τ = K_p e + K_v ė + g₀(q)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PdGravityLaw<const N: usize> {
    kp: SMatrix<f64, N, N>,
    kv: SMatrix<f64, N, N>,
}

impl<const N: usize> PdGravityLaw<N> {
    /// Check the gains (finite, symmetric, positive semi-definite: `K_p + K_v` positive
    /// definite, so the unloaded loop is stable) and the robot's size.
    pub fn new(
        robot: &dyn Dynamics,
        kp: SMatrix<f64, N, N>,
        kv: SMatrix<f64, N, N>,
    ) -> Result<Self, DynamicsError> {
        check_size::<N>(robot, "robot coordinates (PdGravityLaw<N>)")?;
        for (name, m) in [("K_p", &kp), ("K_v", &kv)] {
            let symmetric = (m - m.transpose()).amax() <= 1e-12 * m.amax().max(1.0);
            let psd = m.iter().all(|x| x.is_finite())
                && symmetric
                && DMatrix::from_column_slice(N, N, m.as_slice())
                    .symmetric_eigenvalues()
                    .min()
                    >= -1e-12 * m.amax().max(1.0);
            if !psd {
                return Err(DynamicsError::InvalidArgument {
                    name,
                    reason: "must be finite, symmetric and positive semi-definite".into(),
                });
            }
        }
        if (kp + kv).cholesky().is_none() {
            return Err(DynamicsError::InvalidArgument {
                name: "K_p + K_v",
                reason: "must be positive definite (some joint has neither stiffness nor damping)"
                    .into(),
            });
        }
        Ok(PdGravityLaw { kp, kv })
    }

    /// Isotropic gains `K_p = kp I`, `K_v = kv I`.
    pub fn diagonal(robot: &dyn Dynamics, kp: f64, kv: f64) -> Result<Self, DynamicsError> {
        Self::new(robot, SMatrix::identity() * kp, SMatrix::identity() * kv)
    }

    /// The gains `(K_p, K_v)`.
    pub fn gains(&self) -> (&SMatrix<f64, N, N>, &SMatrix<f64, N, N>) {
        (&self.kp, &self.kv)
    }

    /// The torque at `(q, q̇)` for the desired `(q_d, q̇_d)`, with `g₀` from `nominal`.
    pub fn control(
        &self,
        nominal: &mut dyn Dynamics,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        q_des: &SVector<f64, N>,
        qd_des: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>, DynamicsError> {
        let mut tau = SVector::<f64, N>::zeros();
        nominal.gravity_torque(q.as_slice(), tau.as_mut_slice())?;
        tau += self.kp * (q_des - q) + self.kv * (qd_des - qd);
        check_result("PD torque", tau.as_slice())?;
        Ok(tau)
    }
}

/// Computed torque at bandwidth `ω`: `τ = M₀(q)(q̈_d + 2ω ė + ω² e) + h₀(q, q̇)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ComputedTorqueLaw<const N: usize> {
    omega: f64,
}

impl<const N: usize> ComputedTorqueLaw<N> {
    /// Check `ω` (finite, > 0) and the robot's size.
    pub fn new(robot: &dyn Dynamics, omega: f64) -> Result<Self, DynamicsError> {
        check_size::<N>(robot, "robot coordinates (ComputedTorqueLaw<N>)")?;
        if !(omega.is_finite() && omega > 0.0) {
            return Err(DynamicsError::InvalidArgument {
                name: "omega",
                reason: format!("must be finite and > 0 rad/s, got {omega}"),
            });
        }
        Ok(ComputedTorqueLaw { omega })
    }

    /// The closed-loop bandwidth `ω` (rad/s).
    pub fn omega(&self) -> f64 {
        self.omega
    }

    /// The torque at `(q, q̇)` for the desired `(q_d, q̇_d, q̈_d)`, with `M₀`, `h₀` from
    /// `nominal`.
    pub fn control(
        &self,
        nominal: &mut dyn Dynamics,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        q_des: &SVector<f64, N>,
        qd_des: &SVector<f64, N>,
        qdd_des: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>, DynamicsError> {
        let (mut m, mut h) = (SMatrix::<f64, N, N>::zeros(), SVector::<f64, N>::zeros());
        nominal.mass_matrix_and_nonlinear_effects(
            q.as_slice(),
            qd.as_slice(),
            m.as_mut_slice(),
            h.as_mut_slice(),
        )?;
        let w = self.omega;
        let tau = m * (qdd_des + (qd_des - qd) * (2.0 * w) + (q_des - q) * (w * w)) + h;
        check_result("computed torque", tau.as_slice())?;
        Ok(tau)
    }
}
