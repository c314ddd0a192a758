//! The numeric dynamics interface shared by the generic model and generated robots.
//!
//! [`Dynamics`] takes and fills `f64` slices (layout in [`crate::algo`]: joint vectors of
//! length `nv`, matrices column-major) so that one trait serves any robot size without
//! nalgebra dimension generics. Controllers and TOPP take `&mut dyn Dynamics`; fixed-size
//! controllers check `nv() == N` once at construction. Implementations do not allocate.

use crate::algo::{self, JacobianFrame, Work};
use crate::configuration::checked_configuration;
use crate::constraint::check_result;
use crate::error::DynamicsError;
use crate::model::{JointLimits, Model};
use crate::spatial::Transform;
use nalgebra::{DMatrix, DVector};

/// Numeric rigid-body dynamics of one robot: `M(q) q̈ + h(q, q̇) = τ`, `h = C q̇ + g`
/// (no damping or friction: those are plant terms, see [`crate::model::Joint::damping`]).
pub trait Dynamics {
    /// Number of velocities (degrees of freedom): the length of `q̇`, `q̈`, `τ`.
    fn nv(&self) -> usize;
    /// Number of configuration entries: the length of `q` (`nv` unless the robot has a
    /// free-flyer or spherical joints).
    fn nq(&self) -> usize {
        self.nv()
    }
    /// Name of the joint that owns velocity entry `i`.
    fn joint_name(&self, i: usize) -> &str;
    /// Limits of the joint that owns velocity entry `i`.
    fn joint_limits(&self, i: usize) -> JointLimits;
    /// `M(q)`, nv×nv column-major.
    fn mass_matrix(&mut self, q: &[f64], m: &mut [f64]) -> Result<(), DynamicsError>;
    /// `h(q, q̇) = C(q, q̇) q̇ + g(q)`.
    fn nonlinear_effects(
        &mut self,
        q: &[f64],
        qd: &[f64],
        h: &mut [f64],
    ) -> Result<(), DynamicsError>;
    /// `g(q)`.
    fn gravity_torque(&mut self, q: &[f64], g: &mut [f64]) -> Result<(), DynamicsError>;
    /// `τ = M q̈ + h` (RNEA).
    fn inverse_dynamics(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        tau: &mut [f64],
    ) -> Result<(), DynamicsError>;
    /// `q̈ = M⁻¹ (τ − h)` (ABA). Errs if `M` is singular.
    fn forward_dynamics(
        &mut self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        qdd: &mut [f64],
    ) -> Result<(), DynamicsError>;
    /// The Christoffel-form Coriolis matrix, nv×nv column-major.
    fn coriolis_matrix(
        &mut self,
        q: &[f64],
        qd: &[f64],
        c: &mut [f64],
    ) -> Result<(), DynamicsError>;
    /// `M(q)` and `h(q, q̇)` in one call (what a tracking controller needs every step);
    /// generated robots with the fused kernel compute their shared kinematics once.
    fn mass_matrix_and_nonlinear_effects(
        &mut self,
        q: &[f64],
        qd: &[f64],
        m: &mut [f64],
        h: &mut [f64],
    ) -> Result<(), DynamicsError> {
        self.mass_matrix(q, m)?;
        self.nonlinear_effects(q, qd, h)
    }
    /// The configuration space when it is not a vector space (robots with free-flyer,
    /// spherical or planar joints): what simulators step `q` on (`configuration::integrate`).
    /// `None` (the default) means `q` and `q̇` are alike and `q` steps by adding.
    fn configuration_space(&self) -> Option<crate::configuration::Layout<'_>> {
        None
    }
    /// The centre of mass (root frame) at `q`, and its 3×nv Jacobian (column-major) when
    /// `jac` is given. Body 0, fixed to the world, is left out (as in Pinocchio). Generated
    /// robots have it with the `com` kernel; the default errs.
    fn center_of_mass(
        &mut self,
        q: &[f64],
        jac: Option<&mut [f64]>,
    ) -> Result<[f64; 3], DynamicsError> {
        let _ = (q, jac);
        Err(DynamicsError::KernelNotGenerated {
            robot: "this Dynamics implementation",
            kernel: "center_of_mass",
        })
    }
    /// `∂τ/∂q` and `∂τ/∂q̇` of inverse dynamics at `(q, q̇, q̈)`, each nv×nv column-major,
    /// `∂/∂q` along the tangent directions (Pinocchio's `computeRNEADerivatives`;
    /// `∂τ/∂q̈ = M`). The generic model and generated robots with the `rnea-derivatives`
    /// kernel have it; the default errs.
    fn inverse_dynamics_derivatives(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        dtau_dq: &mut [f64],
        dtau_dqd: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let _ = (q, qd, qdd, dtau_dq, dtau_dqd);
        Err(DynamicsError::KernelNotGenerated {
            robot: "this Dynamics implementation",
            kernel: "inverse_dynamics_derivatives",
        })
    }
    /// `∂q̈/∂q`, `∂q̈/∂q̇` and `∂q̈/∂τ = M⁻¹` of forward dynamics at `(q, q̇, τ)`, each
    /// nv×nv column-major, `∂/∂q` along the tangent directions (Pinocchio's
    /// `computeABADerivatives`). The generic model and generated robots with the
    /// `aba-derivatives` kernel have it; the default errs.
    fn forward_dynamics_derivatives(
        &mut self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        dqdd_dq: &mut [f64],
        dqdd_dqd: &mut [f64],
        minv: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let _ = (q, qd, tau, dqdd_dq, dqdd_dqd, minv);
        Err(DynamicsError::KernelNotGenerated {
            robot: "this Dynamics implementation",
            kernel: "forward_dynamics_derivatives",
        })
    }
    /// The directional derivative of the mass matrix `Σₖ ∂M/∂qₖ vₖ` at `q` along the tangent
    /// vector `v` (`Ṁ` for `v = q̇`), nv×nv column-major. The generic model (as `C + Cᵀ`,
    /// the Christoffel-form Coriolis matrix at `(q, v)`) and generated robots with the
    /// `mass-matrix-derivative` kernel have it; the default errs.
    fn mass_matrix_derivative(
        &mut self,
        q: &[f64],
        v: &[f64],
        dm: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let _ = (q, v, dm);
        Err(DynamicsError::KernelNotGenerated {
            robot: "this Dynamics implementation",
            kernel: "mass_matrix_derivative",
        })
    }
    /// The [`Model::dynamics_fingerprint`] of the model these dynamics compute, if known
    /// (the generic model computes it on each call — a hash over its parameters; generated
    /// robots return a constant).
    fn model_fingerprint(&self) -> Option<u64> {
        None
    }
    /// The path-dynamics coefficients of docs/theory.md §5 at `(γ, γ′, γ″)`: `a = M γ′`,
    /// `b = M γ″ + C(γ, γ′) γ′`, `c = g(γ)`, so that `τ = a s̈ + b ṡ² + c` along the path.
    /// The default takes three inverse-dynamics calls (`g`, RNEA at `(γ, 0, γ′)` and at
    /// `(γ, γ′, γ″)`, minus `g`); generated robots with the path kernel do it in one.
    fn path_coefficients(
        &mut self,
        q: &[f64],
        dq: &[f64],
        ddq: &[f64],
        a: &mut [f64],
        b: &mut [f64],
        c: &mut [f64],
    ) -> Result<(), DynamicsError> {
        self.gravity_torque(q, c)?;
        b.fill(0.0);
        self.inverse_dynamics(q, b, dq, a)?;
        self.inverse_dynamics(q, dq, ddq, b)?;
        for ((a, b), c) in a.iter_mut().zip(b.iter_mut()).zip(c.iter()) {
            *a -= c;
            *b -= c;
        }
        Ok(())
    }

    // Batch forms: the same quantity at `count` states stored one after another (`q` is
    // `count·nq` long, `q̇` `count·nv`, each `M` `nv²`, …). The defaults call the one-state
    // method per state; generated robots with the kernel's batch form (`Robot::batch`, no
    // quaternion joints) evaluate several states per pass over SIMD lanes, each result
    // bit-identical to the one-state call. Errors name the argument; a `NonFinite` or
    // `NonFiniteResult` index is into the whole batch slice (state = index / its width).

    /// [`Dynamics::mass_matrix`] at every state of the batch.
    fn mass_matrix_batch(&mut self, q: &[f64], m: &mut [f64]) -> Result<(), DynamicsError> {
        each_state::mass_matrix(self, q, m)
    }
    /// [`Dynamics::nonlinear_effects`] at every state of the batch.
    fn nonlinear_effects_batch(
        &mut self,
        q: &[f64],
        qd: &[f64],
        h: &mut [f64],
    ) -> Result<(), DynamicsError> {
        each_state::nonlinear_effects(self, q, qd, h)
    }
    /// [`Dynamics::gravity_torque`] at every state of the batch.
    fn gravity_torque_batch(&mut self, q: &[f64], g: &mut [f64]) -> Result<(), DynamicsError> {
        each_state::gravity_torque(self, q, g)
    }
    /// [`Dynamics::inverse_dynamics`] at every state of the batch.
    fn inverse_dynamics_batch(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        tau: &mut [f64],
    ) -> Result<(), DynamicsError> {
        each_state::inverse_dynamics(self, q, qd, qdd, tau)
    }
    /// [`Dynamics::forward_dynamics`] at every state of the batch.
    fn forward_dynamics_batch(
        &mut self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        qdd: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let (nq, nv) = (self.nq(), self.nv());
        for_each_state(
            [("q", q, nq), ("qd", qd, nv), ("tau", tau, nv)],
            [("qdd", qdd, nv)],
            |[q, qd, tau], [qdd]| self.forward_dynamics(q, qd, tau, qdd),
        )
    }
    /// [`Dynamics::path_coefficients`] at every state of the batch.
    fn path_coefficients_batch(
        &mut self,
        q: &[f64],
        dq: &[f64],
        ddq: &[f64],
        a: &mut [f64],
        b: &mut [f64],
        c: &mut [f64],
    ) -> Result<(), DynamicsError> {
        each_state::path_coefficients(self, q, dq, ddq, a, b, c)
    }
}

/// The batch methods' defaults, one state at a time (also what [`ModelDynamics`] falls
/// back to where its lane form does not apply).
mod each_state {
    use super::{for_each_state, Dynamics, DynamicsError};

    pub(super) fn mass_matrix<D: Dynamics + ?Sized>(
        d: &mut D,
        q: &[f64],
        m: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let (nq, nv) = (d.nq(), d.nv());
        for_each_state([("q", q, nq)], [("M", m, nv * nv)], |[q], [m]| {
            d.mass_matrix(q, m)
        })
    }

    pub(super) fn nonlinear_effects<D: Dynamics + ?Sized>(
        d: &mut D,
        q: &[f64],
        qd: &[f64],
        h: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let (nq, nv) = (d.nq(), d.nv());
        for_each_state(
            [("q", q, nq), ("qd", qd, nv)],
            [("h", h, nv)],
            |[q, qd], [h]| d.nonlinear_effects(q, qd, h),
        )
    }

    pub(super) fn gravity_torque<D: Dynamics + ?Sized>(
        d: &mut D,
        q: &[f64],
        g: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let (nq, nv) = (d.nq(), d.nv());
        for_each_state([("q", q, nq)], [("g", g, nv)], |[q], [g]| {
            d.gravity_torque(q, g)
        })
    }

    pub(super) fn inverse_dynamics<D: Dynamics + ?Sized>(
        d: &mut D,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        tau: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let (nq, nv) = (d.nq(), d.nv());
        for_each_state(
            [("q", q, nq), ("qd", qd, nv), ("qdd", qdd, nv)],
            [("tau", tau, nv)],
            |[q, qd, qdd], [tau]| d.inverse_dynamics(q, qd, qdd, tau),
        )
    }

    pub(super) fn path_coefficients<D: Dynamics + ?Sized>(
        d: &mut D,
        q: &[f64],
        dq: &[f64],
        ddq: &[f64],
        a: &mut [f64],
        b: &mut [f64],
        c: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let (nq, nv) = (d.nq(), d.nv());
        for_each_state(
            [("path", q, nq), ("path_d", dq, nv), ("path_dd", ddq, nv)],
            [("a", a, nv), ("b", b, nv), ("c", c, nv)],
            |[q, dq, ddq], [a, b, c]| d.path_coefficients(q, dq, ddq, a, b, c),
        )
    }
}

/// The number of states of a batch argument of `len` entries, `width` per state: errs
/// unless `len` is a multiple of `width`.
pub fn batch_count(name: &'static str, len: usize, width: usize) -> Result<usize, DynamicsError> {
    if width == 0 || !len.is_multiple_of(width) {
        return Err(DynamicsError::InvalidArgument {
            name,
            reason: format!(
                "has length {len}, not a whole number of states of {width} entries each"
            ),
        });
    }
    Ok(len / width)
}

/// `f` at every state of a batch: the states of each input (`(name, slice, width)`) and
/// output, one after another; the count from the first input, every other length checked
/// against it. A per-state `NonFinite`/`NonFiniteResult` index is made an index into its
/// whole batch slice.
pub fn for_each_state<const I: usize, const O: usize>(
    inputs: [(&'static str, &[f64], usize); I],
    mut outputs: [(&'static str, &mut [f64], usize); O],
    mut f: impl FnMut([&[f64]; I], [&mut [f64]; O]) -> Result<(), DynamicsError>,
) -> Result<(), DynamicsError> {
    let (first, len, width) = inputs.first().map_or(("", 0, 1), |i| (i.0, i.1.len(), i.2));
    let count = batch_count(first, len, width)?;
    for (name, x, w) in &inputs {
        algo::check_len(name, x, count * w)?;
    }
    for (name, x, w) in &outputs {
        algo::check_len(name, x, count * *w)?;
    }
    for k in 0..count {
        let ins = inputs.map(|(_, x, w)| &x[k * w..(k + 1) * w]);
        let outs = outputs
            .each_mut()
            .map(|(_, x, w)| &mut x[k * *w..(k + 1) * *w]);
        f(ins, outs).map_err(|e| {
            let offset = |name: &'static str, index: usize| {
                let width = inputs.iter().map(|i| (i.0, i.2));
                let w = width
                    .chain(outputs.iter().map(|o| (o.0, o.2)))
                    .find(|(n, _)| *n == name)
                    .map_or(0, |(_, w)| w);
                index + k * w
            };
            match e {
                DynamicsError::NonFinite { name, index } => DynamicsError::NonFinite {
                    name,
                    index: offset(name, index),
                },
                DynamicsError::NonFiniteResult { name, index } => DynamicsError::NonFiniteResult {
                    name,
                    index: offset(name, index),
                },
                e => e,
            }
        })?;
    }
    Ok(())
}

/// The states of a batch input as fixed-size arrays: length `count·N`, every entry finite
/// (what generated robots' batch methods call before their batch kernels).
#[inline]
pub fn checked_states<'a, const N: usize>(
    name: &'static str,
    x: &'a [f64],
    count: usize,
) -> Result<&'a [[f64; N]], DynamicsError> {
    check_input(name, x, count * N)?;
    Ok(x.as_chunks::<N>().0)
}

/// The states of a batch output as fixed-size arrays (length `count·N`).
#[inline]
pub fn checked_state_outputs<'a, const N: usize>(
    name: &'static str,
    x: &'a mut [f64],
    count: usize,
) -> Result<&'a mut [[f64; N]], DynamicsError> {
    check_output(name, x, count * N)?;
    Ok(x.as_chunks_mut::<N>().0)
}

/// The generic (model-driven) numeric path: a [`Model`] and its [`Work`] buffers.
/// Allocation-free per call once constructed; checks lengths and finiteness of inputs, and
/// of results (a finite input can overflow, e.g. `q̇ = 1e308`: the call then errs with
/// [`DynamicsError::NonFiniteResult`] naming the result).
#[derive(Clone, Debug)]
pub struct ModelDynamics {
    model: Model,
    work: Work<f64>,
    /// The checked configuration with its quaternions normalised (models with quaternion
    /// joints only).
    q_unit: Vec<f64>,
    /// `q̈` and `M` (then its Cholesky factor) of the forward-dynamics derivatives, sized on
    /// their first call.
    qdd_scratch: Vec<f64>,
    mass_scratch: DMatrix<f64>,
    /// The lane form of the algorithms, for the batch methods (made on the first batch
    /// call; `None` inside where the CPU has no lane form).
    lanes: Option<Option<algo::lanes::LaneWork>>,
}

/// Check an input slice: length `n` and every entry finite. Used by every implementation
/// of [`Dynamics`], generated ones included.
#[inline]
pub fn check_input(name: &'static str, x: &[f64], n: usize) -> Result<(), DynamicsError> {
    algo::check_len(name, x, n)?;
    if all_finite(x) {
        Ok(())
    } else {
        Err(first_non_finite(name, x))
    }
}

/// Every entry finite: one pass without early exit, which vectorises.
#[inline(always)]
fn all_finite(x: &[f64]) -> bool {
    x.iter().fold(true, |ok, v| ok & v.is_finite())
}

#[cold]
#[inline(never)]
fn first_non_finite(name: &'static str, x: &[f64]) -> DynamicsError {
    let index = x.iter().position(|v| !v.is_finite()).unwrap_or(0);
    DynamicsError::NonFinite { name, index }
}

#[cold]
#[inline(never)]
fn wrong_length(name: &'static str, got: usize, expected: usize) -> DynamicsError {
    DynamicsError::Dimension {
        name,
        got,
        expected,
    }
}

/// A checked input as a fixed-size vector: length `N`, every entry finite — the checks of
/// [`check_input`], and the slice viewed as the typed argument (no copy) (what generated robots'
/// [`Dynamics`] implementations call before their typed kernels).
#[inline]
pub fn checked_vector<'a, const N: usize>(
    name: &'static str,
    x: &'a [f64],
) -> Result<&'a nalgebra::SVector<f64, N>, DynamicsError> {
    let Ok(a) = <&[f64; N]>::try_from(x) else {
        return Err(wrong_length(name, x.len(), N));
    };
    if all_finite(a) {
        Ok(crate::kernel::vector_ref(a))
    } else {
        Err(first_non_finite(name, x))
    }
}

/// A checked output slice as a fixed-size array (length `N`), to copy a typed result into.
#[inline]
pub fn checked_output<'a, const N: usize>(
    name: &'static str,
    x: &'a mut [f64],
) -> Result<&'a mut [f64; N], DynamicsError> {
    let got = x.len();
    <&mut [f64; N]>::try_from(x).map_err(|_| wrong_length(name, got, N))
}

/// The joint whose articulated-body pivot `Dᵢ` vanished (relative to the largest), if any:
/// `M` is singular there. A vanishing pivot poisons its ancestors' pivots with NaN, so this
/// reports the deepest finite vanishing one, else the first non-finite.
pub fn singular_pivot(pivots: &[f64]) -> Option<usize> {
    let scale = pivots
        .iter()
        .filter(|d| d.is_finite())
        .fold(0.0f64, |a, &d| a.max(d.abs()));
    pivots
        .iter()
        .rposition(|&d| d.is_finite() && d <= 1e-12 * scale)
        .or_else(|| pivots.iter().position(|d| !d.is_finite()))
}

/// Check an output slice's length.
#[inline]
pub fn check_output(name: &'static str, x: &[f64], n: usize) -> Result<(), DynamicsError> {
    algo::check_len(name, x, n)
}

/// Check velocity-sized inputs (length `nv`, finite).
fn check_velocities(model: &Model, args: &[(&'static str, &[f64])]) -> Result<(), DynamicsError> {
    for &(name, x) in args {
        check_input(name, x, model.nv())?;
    }
    Ok(())
}

impl ModelDynamics {
    /// Wrap a model, allocating its work buffers once.
    pub fn new(model: Model) -> Self {
        let work = Work::new(&model);
        let q_unit = vec![0.0; model.nq()];
        ModelDynamics {
            model,
            work,
            q_unit,
            qdd_scratch: Vec::new(),
            mass_scratch: DMatrix::zeros(0, 0),
            lanes: None,
        }
    }
    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// `kernel` at every state of a batch over SIMD lanes, if that applies: the CPU has a
    /// lane form, every joint has one coordinate, the lengths fit, the inputs are finite.
    /// `true` when it ran and every result is finite (the mass matrix: the entries
    /// [`algo::check_mass_matrix`] reads); `false` leaves the caller to go state by state.
    fn lane_batch(
        &mut self,
        kernel: algo::lanes::LaneKernel,
        inputs: [&[f64]; 3],
        outputs: [&mut [f64]; 3],
    ) -> bool {
        let (win, wout) = (
            kernel.input_widths(&self.model),
            kernel.output_widths(&self.model),
        );
        let count = inputs[0].len() / win[0].max(1);
        let fits = |len: usize, width: usize| len == count * width;
        if win[0] == 0
            || count == 0
            || !self.model.is_one_coordinate_per_joint()
            || !(0..3).all(|k| fits(inputs[k].len(), win[k]) && fits(outputs[k].len(), wout[k]))
            || !inputs.iter().all(|x| all_finite(x))
        {
            return false;
        }
        let lanes = self
            .lanes
            .get_or_insert_with(|| algo::lanes::LaneWork::for_this_cpu(&self.model));
        let Some(lanes) = lanes else {
            return false;
        };
        let [y0, y1, y2] = outputs;
        lanes.run(
            &self.model,
            kernel,
            inputs,
            [&mut *y0, &mut *y1, &mut *y2],
            count,
        );
        if kernel == algo::lanes::LaneKernel::MassMatrix {
            let nn = wout[0];
            y0.chunks(nn.max(1))
                .all(|m| algo::check_mass_matrix(&self.model, "M", m).is_ok())
        } else {
            [&*y0, &*y1, &*y2].iter().all(|x| all_finite(x))
        }
    }
    /// Change the model's parameters (e.g. add a payload). Its structure (joints and their
    /// kinds) must stay as it is: the buffers are sized for it.
    pub fn model_mut(&mut self) -> &mut Model {
        &mut self.model
    }
    /// Placement of a link (root frame) at `q`.
    pub fn link_placement(
        &mut self,
        q: &[f64],
        link: &str,
    ) -> Result<Transform<f64>, DynamicsError> {
        let f = self.frame(link)?;
        let q = checked_configuration(&self.model, q, &mut self.q_unit)?;
        algo::forward_kinematics(&self.model, &mut self.work, q)?;
        algo::frame_placement(&self.model, &self.work, f)
    }
    /// 6×nv Jacobian (column-major, rows `[v; ω]`) of the point `offset` (link
    /// coordinates) of `link` at `q`, in `reference`.
    pub fn link_jacobian(
        &mut self,
        q: &[f64],
        link: &str,
        offset: [f64; 3],
        reference: JacobianFrame,
        jac: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let f = self.frame(link)?;
        let q = checked_configuration(&self.model, q, &mut self.q_unit)?;
        algo::forward_kinematics(&self.model, &mut self.work, q)?;
        algo::frame_jacobian(&self.model, &self.work, f, offset, reference, jac)
    }
    /// `J̇ q̇` of the point `offset` (link coordinates) of `link` at `(q, q̇)`, in
    /// `LOCAL_WORLD_ALIGNED` (`[a; α]`): the point's classical acceleration and the link's
    /// angular acceleration when `q̈ = 0` (the `b = −J̇ q̇` of a contact row).
    pub fn link_classical_acceleration(
        &mut self,
        q: &[f64],
        qd: &[f64],
        link: &str,
        offset: [f64; 3],
    ) -> Result<[f64; 6], DynamicsError> {
        let f = self.frame(link)?;
        let q = checked_configuration(&self.model, q, &mut self.q_unit)?;
        check_velocities(&self.model, &[("qd", qd)])?;
        algo::motion_kinematics(&self.model, &mut self.work, q, qd)?;
        Ok(algo::frame_classical_acceleration(&self.model, &self.work, f, offset)?.to_array())
    }
    /// `J̇_c q̇`: the centre of mass's acceleration at `(q, q̇)` when `q̈ = 0` (root-frame
    /// axes; the `b` of a centre-of-mass task is `c̈_d − J̇_c q̇`).
    pub fn center_of_mass_classical_acceleration(
        &mut self,
        q: &[f64],
        qd: &[f64],
    ) -> Result<[f64; 3], DynamicsError> {
        let q = checked_configuration(&self.model, q, &mut self.q_unit)?;
        check_velocities(&self.model, &[("qd", qd)])?;
        algo::motion_kinematics(&self.model, &mut self.work, q, qd)?;
        Ok(algo::center_of_mass_classical_acceleration(&self.model, &self.work)?.0)
    }
    /// The centroidal momentum matrix `A_G` (6×nv column-major, `[linear; angular]` at the
    /// centre of mass, root-frame axes; Pinocchio's `ccrba`) at `q`; returns the centre of
    /// mass.
    pub fn centroidal_momentum_matrix(
        &mut self,
        q: &[f64],
        ag: &mut [f64],
    ) -> Result<[f64; 3], DynamicsError> {
        let q = checked_configuration(&self.model, q, &mut self.q_unit)?;
        Ok(algo::centroidal_momentum_matrix(&self.model, &mut self.work, q, ag)?.0)
    }
    /// The centroidal momentum `h_G = A_G v` (`[linear; angular]` at the centre of mass,
    /// root-frame axes) at `(q, v)`.
    pub fn centroidal_momentum(&mut self, q: &[f64], v: &[f64]) -> Result<[f64; 6], DynamicsError> {
        let q = checked_configuration(&self.model, q, &mut self.q_unit)?;
        check_velocities(&self.model, &[("v", v)])?;
        let (h, _) = algo::centroidal_momentum(&self.model, &mut self.work, q, v)?;
        Ok(h.to_array())
    }
    /// `∂τ/∂q` and `∂τ/∂q̇` of inverse dynamics at `(q, q̇, q̈)`, each nv×nv column-major,
    /// `∂τ/∂q` in the tangent space (Pinocchio's `computeRNEADerivatives`; `∂τ/∂q̈ = M`).
    pub fn inverse_dynamics_derivatives(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        dtau_dq: &mut [f64],
        dtau_dqd: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let q = checked_configuration(&self.model, q, &mut self.q_unit)?;
        check_velocities(&self.model, &[("qd", qd), ("qdd", qdd)])?;
        algo::rnea_derivatives(&self.model, &mut self.work, q, qd, qdd, dtau_dq, dtau_dqd)?;
        check_result("dtau_dq", dtau_dq)?;
        check_result("dtau_dqd", dtau_dqd)
    }
    /// `∂q̈/∂q`, `∂q̈/∂q̇` and `∂q̈/∂τ = M⁻¹` of forward dynamics at `(q, q̇, τ)` as owned
    /// matrices ([`Dynamics::forward_dynamics_derivatives`] into new buffers). Allocates (for
    /// tools, not control loops).
    pub fn forward_dynamics_derivatives_owned(
        &mut self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
    ) -> Result<[DMatrix<f64>; 3], DynamicsError> {
        let n = self.model.nv();
        let [mut dq, mut dv, mut minv] = [(); 3].map(|()| DMatrix::zeros(n, n));
        Dynamics::forward_dynamics_derivatives(
            self,
            q,
            qd,
            tau,
            dq.as_mut_slice(),
            dv.as_mut_slice(),
            minv.as_mut_slice(),
        )?;
        Ok([dq, dv, minv])
    }
    /// Kinetic energy at `(q, q̇)`.
    pub fn kinetic_energy(&mut self, q: &[f64], qd: &[f64]) -> Result<f64, DynamicsError> {
        let q = checked_configuration(&self.model, q, &mut self.q_unit)?;
        check_velocities(&self.model, &[("qd", qd)])?;
        let e = algo::kinetic_energy(&self.model, &mut self.work, q, qd)?;
        check_result("kinetic_energy", &[e]).map(|()| e)
    }
    /// Potential energy at `q`.
    pub fn potential_energy(&mut self, q: &[f64]) -> Result<f64, DynamicsError> {
        let q = checked_configuration(&self.model, q, &mut self.q_unit)?;
        let e = algo::potential_energy(&self.model, &mut self.work, q)?;
        check_result("potential_energy", &[e]).map(|()| e)
    }
    /// `M(q)` as a new matrix (allocates; for tools, not control loops).
    pub fn mass_matrix_owned(&mut self, q: &[f64]) -> Result<DMatrix<f64>, DynamicsError> {
        let n = self.model.nv();
        let mut m = DMatrix::zeros(n, n);
        self.mass_matrix(q, m.as_mut_slice())?;
        Ok(m)
    }
    /// `τ = RNEA(q, q̇, q̈)` as a new vector (allocates; for tools, not control loops).
    pub fn inverse_dynamics_owned(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> Result<DVector<f64>, DynamicsError> {
        let mut t = DVector::zeros(self.model.nv());
        self.inverse_dynamics(q, qd, qdd, t.as_mut_slice())?;
        Ok(t)
    }
    fn frame(&self, link: &str) -> Result<usize, DynamicsError> {
        self.model
            .frame_index(link)
            .ok_or_else(|| DynamicsError::UnknownLink(link.to_string()))
    }
}

impl Dynamics for ModelDynamics {
    fn nv(&self) -> usize {
        self.model.nv()
    }
    fn nq(&self) -> usize {
        self.model.nq()
    }
    fn model_fingerprint(&self) -> Option<u64> {
        Some(self.model.dynamics_fingerprint())
    }
    fn configuration_space(&self) -> Option<crate::configuration::Layout<'_>> {
        (!self.model.is_one_coordinate_per_joint()).then(|| self.model.layout())
    }
    fn center_of_mass(
        &mut self,
        q: &[f64],
        jac: Option<&mut [f64]>,
    ) -> Result<[f64; 3], DynamicsError> {
        let q = checked_configuration(&self.model, q, &mut self.q_unit)?;
        let c = match jac {
            Some(j) => algo::center_of_mass_jacobian(&self.model, &mut self.work, q, j)?,
            None => algo::center_of_mass(&self.model, &mut self.work, q)?,
        };
        Ok(c.0)
    }
    fn joint_name(&self, i: usize) -> &str {
        &self.model.joints()[self.model.velocity_joint(i)].name
    }
    fn joint_limits(&self, i: usize) -> JointLimits {
        self.model.joints()[self.model.velocity_joint(i)].limits
    }
    fn mass_matrix(&mut self, q: &[f64], m: &mut [f64]) -> Result<(), DynamicsError> {
        let q = checked_configuration(&self.model, q, &mut self.q_unit)?;
        algo::crba(&self.model, &mut self.work, q, m)?;
        algo::check_mass_matrix(&self.model, "M", m)
    }
    fn nonlinear_effects(
        &mut self,
        q: &[f64],
        qd: &[f64],
        h: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let q = checked_configuration(&self.model, q, &mut self.q_unit)?;
        check_velocities(&self.model, &[("qd", qd)])?;
        algo::nonlinear_effects(&self.model, &mut self.work, q, qd, h)?;
        check_result("h", h)
    }
    fn gravity_torque(&mut self, q: &[f64], g: &mut [f64]) -> Result<(), DynamicsError> {
        let q = checked_configuration(&self.model, q, &mut self.q_unit)?;
        algo::gravity_torque(&self.model, &mut self.work, q, g)?;
        check_result("g", g)
    }
    fn inverse_dynamics(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        tau: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let q = checked_configuration(&self.model, q, &mut self.q_unit)?;
        check_velocities(&self.model, &[("qd", qd), ("qdd", qdd)])?;
        algo::rnea(&self.model, &mut self.work, q, qd, qdd, tau)?;
        check_result("tau", tau)
    }
    fn path_coefficients(
        &mut self,
        q: &[f64],
        dq: &[f64],
        ddq: &[f64],
        a: &mut [f64],
        b: &mut [f64],
        c: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let q = checked_configuration(&self.model, q, &mut self.q_unit)?;
        check_velocities(&self.model, &[("path_d", dq), ("path_dd", ddq)])?;
        algo::path_coefficients(&self.model, &mut self.work, q, dq, ddq, a, b, c)?;
        check_result("a", a)?;
        check_result("b", b)?;
        check_result("c", c)
    }
    // The batch methods below run over SIMD lanes (several states per pass, bit for bit
    // the one-state results) where the CPU has a lane form and every joint has one
    // coordinate; state by state otherwise, and on any bad input or non-finite result (so
    // that the error is the one-state call's).
    fn mass_matrix_batch(&mut self, q: &[f64], m: &mut [f64]) -> Result<(), DynamicsError> {
        let kernel = algo::lanes::LaneKernel::MassMatrix;
        if self.lane_batch(kernel, [q, &[], &[]], [m, &mut [], &mut []]) {
            return Ok(());
        }
        each_state::mass_matrix(self, q, m)
    }
    fn nonlinear_effects_batch(
        &mut self,
        q: &[f64],
        qd: &[f64],
        h: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let kernel = algo::lanes::LaneKernel::NonlinearEffects;
        if self.lane_batch(kernel, [q, qd, &[]], [h, &mut [], &mut []]) {
            return Ok(());
        }
        each_state::nonlinear_effects(self, q, qd, h)
    }
    fn gravity_torque_batch(&mut self, q: &[f64], g: &mut [f64]) -> Result<(), DynamicsError> {
        let kernel = algo::lanes::LaneKernel::GravityTorque;
        if self.lane_batch(kernel, [q, &[], &[]], [g, &mut [], &mut []]) {
            return Ok(());
        }
        each_state::gravity_torque(self, q, g)
    }
    fn inverse_dynamics_batch(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        tau: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let kernel = algo::lanes::LaneKernel::InverseDynamics;
        if self.lane_batch(kernel, [q, qd, qdd], [tau, &mut [], &mut []]) {
            return Ok(());
        }
        each_state::inverse_dynamics(self, q, qd, qdd, tau)
    }
    fn path_coefficients_batch(
        &mut self,
        q: &[f64],
        dq: &[f64],
        ddq: &[f64],
        a: &mut [f64],
        b: &mut [f64],
        c: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let kernel = algo::lanes::LaneKernel::PathCoefficients;
        if self.lane_batch(kernel, [q, dq, ddq], [a, b, c]) {
            return Ok(());
        }
        each_state::path_coefficients(self, q, dq, ddq, a, b, c)
    }
    fn forward_dynamics(
        &mut self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        qdd: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let q = checked_configuration(&self.model, q, &mut self.q_unit)?;
        check_velocities(&self.model, &[("qd", qd), ("tau", tau)])?;
        algo::aba(&self.model, &mut self.work, q, qd, tau, qdd)?;
        if let Some(i) = singular_pivot(self.work.aba_pivots()) {
            qdd.iter_mut().for_each(|x| *x = 0.0);
            return Err(DynamicsError::SingularInertia {
                joint: self.model.joints()[self.model.velocity_joint(i)]
                    .name
                    .clone(),
            });
        }
        check_result("qdd", qdd)
    }
    fn coriolis_matrix(
        &mut self,
        q: &[f64],
        qd: &[f64],
        c: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let q = checked_configuration(&self.model, q, &mut self.q_unit)?;
        check_velocities(&self.model, &[("qd", qd)])?;
        algo::coriolis_matrix(&self.model, &mut self.work, q, qd, c)?;
        check_result("C", c)
    }
    fn inverse_dynamics_derivatives(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        dtau_dq: &mut [f64],
        dtau_dqd: &mut [f64],
    ) -> Result<(), DynamicsError> {
        ModelDynamics::inverse_dynamics_derivatives(self, q, qd, qdd, dtau_dq, dtau_dqd)
    }
    /// `∂q̈/∂x = −M⁻¹ ∂RNEA/∂x` at `q̈ = ABA(q, q̇, τ)` (differentiating `M q̈ + h = τ` with `τ`
    /// fixed), `M⁻¹` from a Cholesky factor of `M` kept between calls (no allocation after
    /// the first call).
    fn forward_dynamics_derivatives(
        &mut self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        dqdd_dq: &mut [f64],
        dqdd_dqd: &mut [f64],
        minv: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let n = self.model.nv();
        for (name, out) in [
            ("dqdd_dq", &*dqdd_dq),
            ("dqdd_dqd", &*dqdd_dqd),
            ("Minv", &*minv),
        ] {
            check_output(name, out, n * n)?;
        }
        let mut qdd = std::mem::take(&mut self.qdd_scratch);
        qdd.resize(n, 0.0);
        let solved = self.forward_dynamics(q, qd, tau, &mut qdd).and_then(|()| {
            ModelDynamics::inverse_dynamics_derivatives(self, q, qd, &qdd, dqdd_dq, dqdd_dqd)
        });
        self.qdd_scratch = qdd;
        solved?;
        let mut m = std::mem::take(&mut self.mass_scratch);
        if m.nrows() != n {
            m = DMatrix::zeros(n, n);
        }
        self.mass_matrix(q, m.as_mut_slice())?;
        // ABA succeeded, so M is positive definite up to rounding.
        let factor = m.cholesky().ok_or(DynamicsError::NotPositiveDefinite {
            name: "M",
            column: 0,
        })?;
        for x in minv.iter_mut() {
            *x = 0.0;
        }
        for i in 0..n {
            minv[i + n * i] = 1.0;
        }
        for out in [&mut *dqdd_dq, &mut *dqdd_dqd] {
            for x in out.iter_mut() {
                *x = -*x;
            }
        }
        for out in [&mut *dqdd_dq, &mut *dqdd_dqd, &mut *minv] {
            factor.solve_mut(&mut nalgebra::DMatrixViewMut::from_slice(out, n, n));
        }
        self.mass_scratch = factor.unpack();
        check_result("dqdd_dq", dqdd_dq)?;
        check_result("dqdd_dqd", dqdd_dqd)?;
        check_result("Minv", minv)
    }
    fn mass_matrix_derivative(
        &mut self,
        q: &[f64],
        v: &[f64],
        dm: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let n = self.model.nv();
        self.coriolis_matrix(q, v, dm)?;
        for c in 0..n {
            for r in 0..=c {
                let s = dm[r + n * c] + dm[c + n * r];
                dm[r + n * c] = s;
                dm[c + n * r] = s;
            }
        }
        check_result("dM", dm)
    }
}
