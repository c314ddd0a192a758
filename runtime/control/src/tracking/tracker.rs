//! One complete control step over [`Dynamics`] and [`Constraint`], configured once.

use super::law::{Secondary, TrackingLaw, TrackingOptions};
use super::posture::Posture;
use gendyn_core::constraint::{Constraint, ConstraintBuffers, ConstraintState};
use gendyn_core::dynamics::Dynamics;
use gendyn_core::error::DynamicsError;
use nalgebra::{Const, Dim, Dyn};

/// Baumgarte stabilisation gains: holonomic errors obey `Φ̈ + 2αΦ̇ + β²Φ = 0`,
/// nonholonomic ones `Ψ̇ + γΨ = 0` (docs/theory.md §3). All zero ([`Baumgarte::OFF`], the
/// default): the continuous-time law needs none. For a sampled loop take them critically
/// damped well below the sampling rate ([`Baumgarte::for_sample_rate`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Baumgarte {
    /// `α` (1/s), the velocity gain of the holonomic rows.
    pub alpha: f64,
    /// `β` (1/s), the position gain of the holonomic rows.
    pub beta: f64,
    /// `γ` (1/s), the gain of the nonholonomic rows.
    pub gamma: f64,
}

impl Baumgarte {
    /// No stabilisation.
    pub const OFF: Baumgarte = Baumgarte {
        alpha: 0.0,
        beta: 0.0,
        gamma: 0.0,
    };

    /// `α = β = γ = ω`: a holonomic error decays as `(1 + ωt) e^{−ωt}`, a nonholonomic one
    /// as `e^{−ωt}`.
    pub fn critically_damped(omega: f64) -> Baumgarte {
        Baumgarte {
            alpha: omega,
            beta: omega,
            gamma: omega,
        }
    }

    /// Critically damped with a time constant of 50 control periods, `ω = rate / 50`
    /// (20 /s at 1 kHz: an error decays in about a quarter of a second).
    pub fn for_sample_rate(rate_hz: f64) -> Baumgarte {
        Baumgarte::critically_damped(rate_hz / 50.0)
    }

    fn check(&self) -> Result<(), DynamicsError> {
        for (name, v) in [
            ("Baumgarte alpha", self.alpha),
            ("Baumgarte beta", self.beta),
            ("Baumgarte gamma", self.gamma),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(DynamicsError::InvalidArgument {
                    name,
                    reason: format!("must be finite and ≥ 0 (1/s), got {v}"),
                });
            }
        }
        Ok(())
    }
}

/// How a [`Tracker`] runs, fixed when it is built.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackerOptions {
    /// The law's weighting, damping and rank tolerance.
    pub law: TrackingOptions,
    /// Baumgarte stabilisation (default [`Baumgarte::OFF`]).
    pub baumgarte: Baumgarte,
    /// Secondary objective (default: [`Posture::damping`]).
    pub posture: Option<Posture>,
    /// Apply `h = C q̇ + g` as the known torque (`τ_known = h`, so `Q = 0`): the law then
    /// compensates gravity and Coriolis in the null space too, and a posture objective holds
    /// the redundant joints instead of fighting gravity (default false: `τ_known = 0`, the
    /// minimal control of the exact-tracking paper, under which a redundant arm sags in its
    /// null space).
    pub compensate_null_space: bool,
    /// Take `M` and `h` from the constraint's fused kernel when it has one (a generated
    /// constraint type built with `OptionalKernel::ConstraintWithDynamics`), sharing the
    /// kinematics with `A`, `b` (default false: `M`, `h` come from the `Dynamics`). Only
    /// valid when the controller's robot *is* the model the constraint was generated for:
    /// [`Tracker::control`] compares their `dynamics_fingerprint`s and errs
    /// (`DynamicsError::FusedModelMismatch`) otherwise, instead of using another model's
    /// `M`, `h`.
    pub fused_kernels: bool,
}

impl Default for TrackerOptions {
    fn default() -> Self {
        TrackerOptions {
            law: TrackingOptions::default(),
            baumgarte: Baumgarte::OFF,
            posture: Some(Posture::damping()),
            compensate_null_space: false,
            fused_kernels: false,
        }
    }
}

/// A complete control step over the runtime's traits: evaluates `M`, `h` ([`Dynamics`]) and
/// `A`, `b`, `Φ`, `Φ̇`, `Ψ` ([`Constraint`]), applies optional Baumgarte stabilisation and
/// a [`Posture`], and runs the [`TrackingLaw`], as its [`TrackerOptions`] say. Buffers are
/// allocated once in `new`; sizes known at run time (`Tracker`) or at compile time
/// (`Tracker<Const<7>, Const<3>>`, every loop bound a constant).
#[derive(Clone, Debug)]
pub struct Tracker<N: Dim = Dyn, M: Dim = Dyn> {
    law: TrackingLaw<N, M>,
    baumgarte: Baumgarte,
    posture: Option<Posture>,
    compensate_null_space: bool,
    fused_kernels: bool,
    mass: Vec<f64>,
    h: Vec<f64>,
    terms: ConstraintBuffers,
    b: Vec<f64>,
    work: Vec<f64>,
    tau: Vec<f64>,
}

impl Tracker {
    /// Size the buffers for `robot` and `constraint` (sizes known at run time); errs if
    /// their `nv` differ or an option is out of range.
    pub fn new(
        robot: &dyn Dynamics,
        constraint: &dyn Constraint,
        options: TrackerOptions,
    ) -> Result<Self, DynamicsError> {
        Tracker::with_sizes(
            Dyn(robot.nv()),
            Dyn(constraint.rows()),
            robot,
            constraint,
            options,
        )
    }
}

impl<const N: usize, const M: usize> Tracker<Const<N>, Const<M>> {
    /// Sizes fixed at compile time; errs unless `robot.nv() == N` and `constraint.rows() == M`.
    pub fn fixed(
        robot: &dyn Dynamics,
        constraint: &dyn Constraint,
        options: TrackerOptions,
    ) -> Result<Self, DynamicsError> {
        if robot.nv() != N {
            return Err(DynamicsError::Dimension {
                name: "robot coordinates",
                got: robot.nv(),
                expected: N,
            });
        }
        if constraint.rows() != M {
            return Err(DynamicsError::Dimension {
                name: "constraint rows",
                got: constraint.rows(),
                expected: M,
            });
        }
        Tracker::with_sizes(Const, Const, robot, constraint, options)
    }
}

impl<N: Dim, M: Dim> Tracker<N, M> {
    fn with_sizes(
        size_n: N,
        size_m: M,
        robot: &dyn Dynamics,
        constraint: &dyn Constraint,
        options: TrackerOptions,
    ) -> Result<Self, DynamicsError> {
        let n = robot.nv();
        if robot.nq() != n {
            return Err(DynamicsError::InvalidArgument {
                name: "robot",
                reason: format!(
                    "has a configuration of {} entries for {n} velocities (a floating base or ball joints); exact tracking runs on robots whose coordinates are a vector space",
                    robot.nq()
                ),
            });
        }
        if constraint.nv() != n {
            return Err(DynamicsError::Dimension {
                name: "constraint coordinates",
                got: constraint.nv(),
                expected: n,
            });
        }
        options.baumgarte.check()?;
        if let Some(p) = &options.posture {
            p.check(n)?;
        }
        let m = constraint.rows();
        Ok(Tracker {
            law: TrackingLaw::with_sizes(size_n, size_m, options.law)?,
            baumgarte: options.baumgarte,
            posture: options.posture,
            compensate_null_space: options.compensate_null_space,
            fused_kernels: options.fused_kernels,
            mass: vec![0.0; n * n],
            h: vec![0.0; n],
            terms: ConstraintBuffers::new(constraint),
            b: vec![0.0; m],
            work: vec![0.0; n],
            tau: vec![0.0; n],
        })
    }

    /// The torque `τ` making the constraint hold at `state` (`state.q`, `state.qd` are the
    /// robot's state). No allocation.
    pub fn control(
        &mut self,
        robot: &mut dyn Dynamics,
        constraint: &mut dyn Constraint,
        state: &ConstraintState<'_>,
    ) -> Result<&[f64], DynamicsError> {
        // With `fused_kernels`, a generated set may also supply M and h (same kinematics).
        let have_dynamics = if self.fused_kernels {
            if let Some(constraint_model) = constraint.dynamics_fingerprint() {
                let robot_model = robot.model_fingerprint();
                if robot_model != Some(constraint_model) {
                    return Err(DynamicsError::FusedModelMismatch {
                        constraint: constraint.name().to_string(),
                        constraint_model,
                        robot_model: robot_model.map_or("none".into(), |f| format!("{f:#018x}")),
                    });
                }
            }
            constraint.evaluate_with_dynamics(
                state,
                &mut self.terms.terms(),
                &mut self.mass,
                &mut self.h,
            )?
        } else {
            constraint.evaluate(state, &mut self.terms.terms())?;
            false
        };
        if !have_dynamics {
            robot.mass_matrix_and_nonlinear_effects(
                state.q,
                state.qd,
                &mut self.mass,
                &mut self.h,
            )?;
        }
        let Baumgarte { alpha, beta, gamma } = self.baumgarte;
        self.terms.stabilised_b(alpha, beta, gamma, &mut self.b);
        let secondary = match &self.posture {
            Some(p) => {
                p.acceleration(state.q, state.qd, &mut self.work);
                Secondary::Acceleration(&self.work)
            }
            None => Secondary::None,
        };
        // M, h come from a Dynamics implementation that checked q, q̇; A, b from a checked
        // Constraint evaluation: only lengths are re-checked (the torque always is).
        let tau_known = self.compensate_null_space.then_some(&self.h[..]);
        self.law.run(
            &self.mass,
            &self.h,
            tau_known,
            &self.terms.a,
            &self.b,
            None,
            secondary,
            &mut self.tau,
            false,
        )?;
        Ok(&self.tau)
    }

    /// The Baumgarte gains.
    pub fn baumgarte(&self) -> Baumgarte {
        self.baumgarte
    }
    /// The secondary objective.
    pub fn posture(&self) -> Option<&Posture> {
        self.posture.as_ref()
    }
    /// The law (its parts, residual, rank after the last call).
    pub fn law(&self) -> &TrackingLaw<N, M> {
        &self.law
    }
    /// The constraint terms of the last call.
    pub fn terms(&self) -> &ConstraintBuffers {
        &self.terms
    }
}
