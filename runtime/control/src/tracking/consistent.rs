//! Starting on the constraints, and the stacked reference form of the constrained motion.

// Index loops over small matrices read as the formulas do.
#![allow(clippy::needless_range_loop)]

use gendyn_core::constraint::{Constraint, ConstraintBuffers, ConstraintState};
use gendyn_core::dynamics::check_input;
use gendyn_core::error::DynamicsError;

/// Move `(q, q̇)` onto the constraint manifold at time `state.t`: Newton on `Φ(q, t) = 0`
/// with the minimum-norm (Moore–Penrose) step `Δq = −A_Φ⁺ Φ`, until `‖Φ‖∞ ≤ tolerance`,
/// then the minimum change of `q̇` making `A q̇ = −∂Φ/∂t` (holonomic rows, `Φ̇ = 0`) and
/// `Ψ = 0` (nonholonomic rows) hold. `state.q`, `state.qd` are ignored; the other fields
/// (time, parameters, references) are used. Returns the Newton iterations taken. Not for
/// the real-time path (it allocates and uses an SVD).
pub fn consistent_state(
    constraint: &mut dyn Constraint,
    state: &ConstraintState<'_>,
    q: &mut [f64],
    qd: &mut [f64],
    tolerance: f64,
    max_iterations: usize,
) -> Result<usize, DynamicsError> {
    consistent_state_weighted(constraint, state, q, qd, None, tolerance, max_iterations)
}

/// [`consistent_state`] with per-coordinate weights `w` (positive): each step minimises
/// `Σ wᵢ Δqᵢ²` (and `Σ wᵢ Δq̇ᵢ²`), i.e. `Δq = −W⁻¹Aᵀ(A W⁻¹ Aᵀ)⁺ Φ` — large weights keep
/// those joints still (e.g. the diagonal of `M` for the kinetic-energy metric).
pub fn consistent_state_weighted(
    constraint: &mut dyn Constraint,
    state: &ConstraintState<'_>,
    q: &mut [f64],
    qd: &mut [f64],
    weights: Option<&[f64]>,
    tolerance: f64,
    max_iterations: usize,
) -> Result<usize, DynamicsError> {
    use nalgebra::{DMatrix, DVector};
    let (n, m, h) = (
        constraint.nv(),
        constraint.rows(),
        constraint.holonomic_rows(),
    );
    if let Some(w) = weights {
        check_input("weights", w, n)?;
        if let Some(index) = w.iter().position(|x| *x <= 0.0) {
            return Err(DynamicsError::InvalidArgument {
                name: "weights",
                reason: format!("must be > 0; entry {index} is {}", w[index]),
            });
        }
    }
    // With S = W^{-1/2}: Δq = −S (A S)⁺ Φ is the weighted minimum-norm step.
    let scale: Vec<f64> = (0..n)
        .map(|k| weights.map_or(1.0, |w| 1.0 / w[k].sqrt()))
        .collect();
    let s = &scale;
    let mut out = ConstraintBuffers::new(constraint);
    let mut eval = |q: &[f64], qd: &[f64], out: &mut ConstraintBuffers| {
        let s = ConstraintState { q, qd, ..*state };
        constraint.evaluate(&s, &mut out.terms())
    };
    let mut iterations = 0;
    loop {
        eval(q, qd, &mut out)?;
        let worst = out.phi.iter().fold(0.0f64, |w, x| w.max(x.abs()));
        if worst <= tolerance {
            break;
        }
        if iterations == max_iterations {
            return Err(DynamicsError::NotConverged {
                what: "projection of q onto Φ(q, t) = 0",
                residual: worst,
            });
        }
        let a = DMatrix::from_fn(h, n, |i, k| out.a[i + m * k] * s[k]);
        let step = a
            .pseudo_inverse(1e-12)
            .map_err(|_| DynamicsError::NotConverged {
                what: "pseudo-inverse of ∂Φ/∂q",
                residual: worst,
            })?
            * DVector::from_column_slice(&out.phi);
        for k in 0..n {
            q[k] -= s[k] * step[k];
        }
        iterations += 1;
    }
    // Velocity level: r = [Φ̇; Ψ] is affine in q̇ with matrix A.
    let r = DVector::from_iterator(m, out.phi_dot.iter().chain(&out.psi).copied());
    if m > 0 {
        let a = DMatrix::from_fn(m, n, |i, k| out.a[i + m * k] * s[k]);
        let step = a
            .pseudo_inverse(1e-12)
            .map_err(|_| DynamicsError::NotConverged {
                what: "pseudo-inverse of A",
                residual: r.amax(),
            })?
            * r;
        for k in 0..n {
            qd[k] -= s[k] * step[k];
        }
    }
    Ok(iterations)
}

/// Explicit constrained motion with non-ideal constraint forces `F_ni` (docs/theory.md §4,
/// the exact-tracking paper's eq. 29), in the stacked form `q̈ = M̂⁺ [(I − A⁺A)(Q + F_ni); b]` with
/// `M̂ = [(I − A⁺A) M; A]`, `Q = τ − h`. The reference form (SVD, allocates); the real-time
/// form is the [`TrackingLaw`](super::TrackingLaw) with `P = M` and `τ₀ = F_ni` (its
/// [`acceleration`](super::TrackingLaw::acceleration) is `a + M^{-1/2} B⁺ (b − A a) +
/// M^{-1/2} (I − B⁺B) M^{-1/2} F_ni`), and tests show the two agree. `M̂` has full column rank
/// whenever `M` is positive definite, so the paper's η term vanishes.
#[allow(clippy::too_many_arguments)]
pub fn constrained_acceleration_stacked(
    n: usize,
    m: usize,
    mass_matrix: &[f64],
    h: &[f64],
    tau: &[f64],
    a: &[f64],
    b: &[f64],
    f_ni: &[f64],
    qdd: &mut [f64],
) -> Result<(), DynamicsError> {
    use nalgebra::{DMatrix, DVector};
    check_input("M", mass_matrix, n * n)?;
    check_input("h", h, n)?;
    check_input("tau", tau, n)?;
    check_input("A", a, m * n)?;
    check_input("b", b, m)?;
    check_input("F_ni", f_ni, n)?;
    gendyn_core::dynamics::check_output("qdd", qdd, n)?;
    let mm = DMatrix::from_column_slice(n, n, mass_matrix);
    let am = DMatrix::from_column_slice(m, n, a);
    let not_converged = |what| DynamicsError::NotConverged {
        what,
        residual: f64::NAN,
    };
    let ap = am
        .clone()
        .pseudo_inverse(1e-12)
        .map_err(|_| not_converged("pseudo-inverse of A"))?;
    let proj = DMatrix::identity(n, n) - &ap * &am;
    let mut mhat = DMatrix::zeros(n + m, n);
    mhat.view_mut((0, 0), (n, n)).copy_from(&(&proj * &mm));
    mhat.view_mut((n, 0), (m, n)).copy_from(&am);
    let q = DVector::from_column_slice(tau) - DVector::from_column_slice(h)
        + DVector::from_column_slice(f_ni);
    let mut rhs = DVector::zeros(n + m);
    rhs.rows_mut(0, n).copy_from(&(&proj * q));
    rhs.rows_mut(n, m).copy_from(&DVector::from_column_slice(b));
    let x = mhat
        .pseudo_inverse(1e-12)
        .map_err(|_| not_converged("pseudo-inverse of M̂"))?
        * rhs;
    qdd.copy_from_slice(x.as_slice());
    match qdd.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(DynamicsError::NonFiniteResult { name: "qdd", index }),
    }
}
