//! The numeric constraint interface: `A(q, q̇, t) q̈ = b(q, q̇, t)` and its residuals.
//!
//! A constraint set has `m` rows, the first `h` holonomic (`Φ(q, t) = 0`), the rest
//! nonholonomic (`Ψ(q, q̇, t) = 0`, affine in `q̇`) — docs/theory.md §2. Generated constraint
//! types and the interpreter in `gendyn-codegen` implement [`Constraint`]; controllers take
//! `impl Constraint`. Layouts as in [`crate::algo`]: `A` is m×nv column-major.
//!
//! Parameters (`param("radius")` in the expression) and reference signals
//! (`reference("qd", i)`, whose value and first two time derivatives are given at call
//! time) are inputs of every evaluation, so changing them needs no rebuild.

use crate::dynamics::{check_input, check_output};
use crate::error::DynamicsError;

/// The state at which a constraint set is evaluated.
#[derive(Clone, Copy, Debug)]
pub struct ConstraintState<'a> {
    /// Joint coordinates, length nq (= nv without multi-coordinate joints).
    pub q: &'a [f64],
    /// Joint velocities, length nv.
    pub qd: &'a [f64],
    /// Time.
    pub t: f64,
    /// Parameter values, in the order of [`Constraint::parameter_name`].
    pub params: &'a [f64],
    /// Reference signal values, in the order of [`Constraint::reference_name`].
    pub reference: &'a [f64],
    /// Their first time derivatives.
    pub reference_d: &'a [f64],
    /// Their second time derivatives.
    pub reference_dd: &'a [f64],
}

impl<'a> ConstraintState<'a> {
    /// The state `(q, q̇, t)` with the set's parameter values and no reference signals (add
    /// them with [`ConstraintState::with_reference`]).
    pub fn new(q: &'a [f64], qd: &'a [f64], t: f64, params: &'a [f64]) -> Self {
        ConstraintState {
            q,
            qd,
            t,
            params,
            reference: &[],
            reference_d: &[],
            reference_dd: &[],
        }
    }
    /// The same state with the reference signals' values and their first two time
    /// derivatives (in the order of [`Constraint::reference_name`]).
    pub fn with_reference(
        self,
        reference: &'a [f64],
        reference_d: &'a [f64],
        reference_dd: &'a [f64],
    ) -> Self {
        ConstraintState {
            reference,
            reference_d,
            reference_dd,
            ..self
        }
    }
}

/// The values of a constraint set's `R` reference-signal components at one time, with two
/// time derivatives: the argument of a generated constraint type's typed `terms`
/// (`ReferenceSignals::default()` for a set without references).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceSignals<const R: usize> {
    /// The values, in the order of the type's `REFERENCES`.
    pub value: nalgebra::SVector<f64, R>,
    /// Their first time derivatives.
    pub rate: nalgebra::SVector<f64, R>,
    /// Their second time derivatives.
    pub acceleration: nalgebra::SVector<f64, R>,
}

impl<const R: usize> Default for ReferenceSignals<R> {
    /// All zero (what a set without references takes).
    fn default() -> Self {
        let zero = nalgebra::SVector::<f64, R>::zeros();
        ReferenceSignals {
            value: zero,
            rate: zero,
            acceleration: zero,
        }
    }
}

/// Where a constraint evaluation writes: the acceleration-level rows and the residuals.
#[derive(Debug)]
pub struct ConstraintTerms<'a> {
    /// `A`, m×nv column-major.
    pub a: &'a mut [f64],
    /// `b`, length m.
    pub b: &'a mut [f64],
    /// `Φ`, the holonomic residuals, length h.
    pub phi: &'a mut [f64],
    /// `Φ̇ = A_Φ q̇ + ∂Φ/∂t`, length h.
    pub phi_dot: &'a mut [f64],
    /// `Ψ`, the nonholonomic residuals, length m − h.
    pub psi: &'a mut [f64],
}

/// Where the optional derivatives are written.
#[derive(Debug)]
pub struct ConstraintDerivatives<'a> {
    /// `∂A/∂q`: (m·nv)×nv column-major; column `k` is `∂A/∂qₖ` flattened column-major.
    pub da_dq: &'a mut [f64],
    /// `∂b/∂q`, m×nv column-major.
    pub db_dq: &'a mut [f64],
    /// `∂b/∂q̇`, m×nv column-major.
    pub db_dqd: &'a mut [f64],
}

/// A set of constraint rows on one robot. Implementations do not allocate per call.
pub trait Constraint {
    /// Name of the set (as given to the Builder or the macro).
    fn name(&self) -> &str;
    /// Number of velocity coordinates of the robot (the columns of `A`).
    fn nv(&self) -> usize;
    /// Number of configuration entries of the robot (the length of `state.q`): `nv` unless
    /// the robot has a free-flyer or other multi-coordinate joints.
    fn nq(&self) -> usize {
        self.nv()
    }
    /// Number of rows `m`.
    fn rows(&self) -> usize;
    /// Number of holonomic rows `h` (they come first).
    fn holonomic_rows(&self) -> usize;
    /// Number of parameters.
    fn parameter_count(&self) -> usize;
    /// Name of parameter `i`.
    fn parameter_name(&self, i: usize) -> &str;
    /// Number of reference-signal components.
    fn reference_count(&self) -> usize;
    /// Name of reference component `i` (`"qd[0]"`).
    fn reference_name(&self, i: usize) -> &str;
    /// Evaluate `A`, `b`, `Φ`, `Φ̇`, `Ψ`. Errs on wrong lengths, non-finite inputs, and
    /// non-finite results (e.g. `sqrt` of a negative number in the expression).
    fn evaluate(
        &mut self,
        state: &ConstraintState<'_>,
        out: &mut ConstraintTerms<'_>,
    ) -> Result<(), DynamicsError>;
    /// Evaluate the terms and, where the implementation can (a generated constraint type
    /// with the fused kernel), also its robot's `M` (nv×nv column-major) and `h` at the same
    /// state from the same kinematics. Returns whether `m` and `h` were written; the default
    /// evaluates the terms only.
    fn evaluate_with_dynamics(
        &mut self,
        state: &ConstraintState<'_>,
        out: &mut ConstraintTerms<'_>,
        m: &mut [f64],
        h: &mut [f64],
    ) -> Result<bool, DynamicsError> {
        let _ = (m, h);
        self.evaluate(state, out)?;
        Ok(false)
    }
    /// For an implementation whose [`Constraint::evaluate_with_dynamics`] writes `M` and
    /// `h`: the [`crate::Model::dynamics_fingerprint`] of the model they are computed for
    /// (`None`, the default, when it writes none).
    fn dynamics_fingerprint(&self) -> Option<u64> {
        None
    }
    /// Evaluate `∂A/∂q`, `∂b/∂q`, `∂b/∂q̇` (if generated).
    fn derivatives(
        &mut self,
        state: &ConstraintState<'_>,
        out: &mut ConstraintDerivatives<'_>,
    ) -> Result<(), DynamicsError>;
}

/// Check the lengths and finiteness of a state and the lengths of the outputs; used by
/// every implementation of [`Constraint`].
pub fn check_state(c: &dyn Constraint, s: &ConstraintState<'_>) -> Result<(), DynamicsError> {
    check_input("q", s.q, c.nq())?;
    check_input("qd", s.qd, c.nv())?;
    check_input("t", std::slice::from_ref(&s.t), 1)?;
    check_input("params", s.params, c.parameter_count())?;
    let r = c.reference_count();
    check_input("reference", s.reference, r)?;
    check_input("reference_d", s.reference_d, r)?;
    check_input("reference_dd", s.reference_dd, r)
}

/// A [`ConstraintState`] viewed as the fixed-size arguments of a generated constraint
/// type's kernels (`N` coordinates, `P` parameters, `R` reference components; no copy).
#[derive(Clone, Copy, Debug)]
pub struct StateViews<'a, const N: usize, const P: usize, const R: usize> {
    /// `q`.
    pub q: &'a nalgebra::SVector<f64, N>,
    /// `q̇`.
    pub qd: &'a nalgebra::SVector<f64, N>,
    /// `t`.
    pub t: f64,
    /// The parameters.
    pub params: &'a nalgebra::SVector<f64, P>,
    /// The reference values.
    pub reference: &'a nalgebra::SVector<f64, R>,
    /// Their first time derivatives.
    pub reference_d: &'a nalgebra::SVector<f64, R>,
    /// Their second time derivatives.
    pub reference_dd: &'a nalgebra::SVector<f64, R>,
}

/// The checks of [`check_state`] (same order, same errors) for fixed sizes, returning the
/// state viewed in place: what generated [`Constraint`] implementations call.
#[inline]
pub fn checked_state_views<'a, const N: usize, const P: usize, const R: usize>(
    s: &ConstraintState<'a>,
) -> Result<StateViews<'a, N, P, R>, DynamicsError> {
    use crate::dynamics::checked_vector;
    let q = checked_vector::<N>("q", s.q)?;
    let qd = checked_vector::<N>("qd", s.qd)?;
    check_input("t", std::slice::from_ref(&s.t), 1)?;
    Ok(StateViews {
        q,
        qd,
        t: s.t,
        params: checked_vector::<P>("params", s.params)?,
        reference: checked_vector::<R>("reference", s.reference)?,
        reference_d: checked_vector::<R>("reference_d", s.reference_d)?,
        reference_dd: checked_vector::<R>("reference_dd", s.reference_dd)?,
    })
}

/// Check the lengths of [`ConstraintTerms`].
pub fn check_terms(c: &dyn Constraint, o: &ConstraintTerms<'_>) -> Result<(), DynamicsError> {
    let (n, m, h) = (c.nv(), c.rows(), c.holonomic_rows());
    check_output("A", o.a, m * n)?;
    check_output("b", o.b, m)?;
    check_output("phi", o.phi, h)?;
    check_output("phi_dot", o.phi_dot, h)?;
    check_output("psi", o.psi, m - h)
}

/// Check the lengths of [`ConstraintDerivatives`].
pub fn check_derivatives(
    c: &dyn Constraint,
    o: &ConstraintDerivatives<'_>,
) -> Result<(), DynamicsError> {
    let (n, m) = (c.nv(), c.rows());
    check_output("dA_dq", o.da_dq, m * n * n)?;
    check_output("db_dq", o.db_dq, m * n)?;
    check_output("db_dqd", o.db_dqd, m * n)
}

/// Err with the first non-finite entry of a result (zeroing the outputs is the caller's
/// choice; nothing half-valid is returned as `Ok`).
pub fn check_result(name: &'static str, x: &[f64]) -> Result<(), DynamicsError> {
    // One pass without early exit (it vectorises); the position only when it fails.
    if x.iter().fold(true, |ok, v| ok & v.is_finite()) {
        return Ok(());
    }
    let index = x.iter().position(|v| !v.is_finite()).unwrap_or(0);
    Err(DynamicsError::NonFiniteResult { name, index })
}

/// Copy a result into its output and check it is finite (what every implementation does
/// with each part of its result).
pub fn copy_checked(name: &'static str, dst: &mut [f64], src: &[f64]) -> Result<(), DynamicsError> {
    dst.copy_from_slice(src);
    check_result(name, dst)
}

/// Owned buffers for one constraint set's terms (allocate once, evaluate many times).
#[derive(Clone, Debug, PartialEq)]
pub struct ConstraintBuffers {
    /// `A`, m×nv column-major.
    pub a: Vec<f64>,
    /// `b`.
    pub b: Vec<f64>,
    /// `Φ`.
    pub phi: Vec<f64>,
    /// `Φ̇`.
    pub phi_dot: Vec<f64>,
    /// `Ψ`.
    pub psi: Vec<f64>,
}

impl ConstraintBuffers {
    /// Zeroed buffers sized for `c`.
    pub fn new(c: &dyn Constraint) -> Self {
        let (n, m, h) = (c.nv(), c.rows(), c.holonomic_rows());
        ConstraintBuffers {
            a: vec![0.0; m * n],
            b: vec![0.0; m],
            phi: vec![0.0; h],
            phi_dot: vec![0.0; h],
            psi: vec![0.0; m - h],
        }
    }
    /// The buffers as the output of [`Constraint::evaluate`].
    pub fn terms(&mut self) -> ConstraintTerms<'_> {
        ConstraintTerms {
            a: &mut self.a,
            b: &mut self.b,
            phi: &mut self.phi,
            phi_dot: &mut self.phi_dot,
            psi: &mut self.psi,
        }
    }
    /// Baumgarte-stabilised right-hand side (docs/theory.md §2):
    /// `b − 2α Φ̇ − β² Φ` on holonomic rows, `b − γ Ψ` on nonholonomic rows (all zero: `b`).
    pub fn stabilised_b(&self, alpha: f64, beta: f64, gamma: f64, out: &mut [f64]) {
        let h = self.phi.len();
        for (i, o) in out.iter_mut().enumerate().take(self.b.len()) {
            *o = if i < h {
                self.b[i] - 2.0 * alpha * self.phi_dot[i] - beta * beta * self.phi[i]
            } else {
                self.b[i] - gamma * self.psi[i - h]
            };
        }
    }
}

/// Owned buffers for the derivatives.
#[derive(Clone, Debug, PartialEq)]
pub struct DerivativeBuffers {
    /// `∂A/∂q`, (m·nv)×nv.
    pub da_dq: Vec<f64>,
    /// `∂b/∂q`, m×nv.
    pub db_dq: Vec<f64>,
    /// `∂b/∂q̇`, m×nv.
    pub db_dqd: Vec<f64>,
}

impl DerivativeBuffers {
    /// Zeroed buffers sized for `c`.
    pub fn new(c: &dyn Constraint) -> Self {
        let (n, m) = (c.nv(), c.rows());
        DerivativeBuffers {
            da_dq: vec![0.0; m * n * n],
            db_dq: vec![0.0; m * n],
            db_dqd: vec![0.0; m * n],
        }
    }
    /// The buffers as the output of [`Constraint::derivatives`].
    pub fn terms(&mut self) -> ConstraintDerivatives<'_> {
        ConstraintDerivatives {
            da_dq: &mut self.da_dq,
            db_dq: &mut self.db_dq,
            db_dqd: &mut self.db_dqd,
        }
    }
}
