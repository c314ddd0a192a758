//! Exact tracking with an unactuated base and contacts: every torque that makes the task
//! rows hold while the contacts hold (docs/theory.md §3, "Robots in contact").
//!
//! The robot: `M q̈ + h = B τ + A_cᵀ λ` with `B` the actuation matrix (n×p; the rows of a
//! floating base are zero) and ideal contact rows `A_c q̈ = b_c` (m_c rows, forces `λ`). The
//! task: `A_t q̈ = b_t` (m_t rows). With `M = L Lᵀ` and
//!
//! ```text
//! Y = L⁻¹ A_cᵀ,  Z = L⁻¹ B,  V = L⁻¹ A_tᵀ,  u = L⁻¹ h,  G_c = YᵀY = A_c M⁻¹ A_cᵀ
//! ```
//!
//! the contact rows fix the force for any torque (Gauss's principle with the contacts as
//! the only constraints — the explicit equation of motion of the exact-tracking paper):
//!
//! ```text
//! λ(τ) = G_c⁺ (b_c + Yᵀu − YᵀZ τ)                      from A_c M⁻¹(Bτ − h + A_cᵀλ) = b_c
//! q̈(τ) = L⁻ᵀ (Z τ − u + Y λ(τ)) = q̈₀ + K τ,            K = L⁻ᵀ P Z,  P = I − Y G_c⁺ Yᵀ
//! ```
//!
//! (`P` is the orthogonal projector off the range of `Y`), so the task is linear in `τ`:
//!
//! ```text
//! A_t q̈ = b_t   ⇔   E τ = r,   E = A_t K = (P V)ᵀ Z,   r = b_t + Vᵀu − (YᵀV)ᵀ λ₀,   λ₀ = G_c⁺ (b_c + Yᵀu)
//! ```
//!
//! and with a torque weight `W = R Rᵀ` (symmetric positive definite, default `I`) every
//! exact tracking torque is
//!
//! ```text
//! τ = W⁻¹Eᵀ (E W⁻¹ Eᵀ)⁺ r + (I − W⁻¹Eᵀ (E W⁻¹ Eᵀ)⁺ E) τ₀
//! ```
//!
//! — the torque closest to the secondary torque `τ₀` in the `W` norm (`τ₀ = 0`: the
//! `W`-minimum torque). The null-space part moves the internal forces between the contacts
//! without disturbing the task; [`FrictionMargin`](super::FrictionMargin) picks it to keep
//! every contact force inside its friction cone. The task is *realisable with these
//! contacts* when `r` is in the range of `E`; otherwise the law returns the least-squares
//! torque and [`UnderactuatedLaw::consistency`] reports `‖E τ − r‖`. With every coordinate
//! actuated (`B = I`), no contact rows and `W = M⁻¹` it is [`TrackingLaw`](super::TrackingLaw)
//! with `P = M`.
//!
//! Numerics (no allocation after [`UnderactuatedLaw::new`]): `M = U Uᵀ` factored along the
//! tree of the velocities when [`UnderactuatedOptions::velocity_parents`] gives it
//! (`U = Ū D^½` from Featherstone's `LᵀDL`: no fill-in, every solve runs along a
//! coordinate's ancestors; the formulas above hold with `U` for `L`), dense otherwise; `[Y | V | u]` in one block
//! solve; Cholesky of `W`; `G_c⁺` (all right-hand sides in one block solve) and
//! `(E W⁻¹ Eᵀ)⁺` through the Gram solve of the tracking law (Cholesky when well
//! conditioned, a Jacobi eigendecomposition with a relative rank cut otherwise), so
//! redundant contact rows (four feet fixing a body) are normal input. Inputs are checked
//! for NaN first; no output is NaN.
//!
//! A generated robot can carry this law's regular case for one contact and task structure
//! as straight-line code (`gendyn_core::underactuated`, the Builder's `underactuated_law`):
//! [`UnderactuatedLaw::with_kernel`] runs it in place of the factorisations above whenever
//! the inputs fit its structure and every matrix it factors passes the Gram solve's rank
//! test (every pivot far above the rank tolerance), and runs the numeric law otherwise.
//! Its *determined form*, for rows that fix the motion (`m_c + m_t = n`, docs/theory.md §3),
//! takes `q̈` from the rows and `τ`, `λ` from the dynamics without `M⁻¹`; it forms no `E`,
//! `r` or `λ₀` ([`UnderactuatedLaw::task_matrix`] and its companions are `None` after
//! it). [`UnderactuatedLaw::run_rows_first`] runs it with `f = M q̈ + h` from the robot's
//! inverse dynamics at that `q̈`, so a control step needs no `M` at all.

// Index loops over small matrices read as the formulas do.
#![allow(clippy::needless_range_loop)]

use super::gram::{well_conditioned, GramSolver};
use super::law::Secondary;
use crate::linalg::{self, TreeFactor, TreeFactorError};
use gendyn_core::dynamics::check_input;
use gendyn_core::error::DynamicsError;
use gendyn_core::underactuated::{self, ZeroRuns};
use gendyn_core::{LawForm, UnderactuatedLawKernel};
use nalgebra::Dyn;

/// Where [`UnderactuatedLaw::weighted_min_norm`] writes.
#[derive(Clone, Copy)]
enum Target {
    Particular,
    Work,
}

/// Sizes and weighting of an [`UnderactuatedLaw`].
#[derive(Clone, Debug, PartialEq)]
pub struct UnderactuatedOptions {
    /// The torque weight `W` (p×p column-major, symmetric positive definite); `None`: `I`.
    pub torque_weight: Option<Vec<f64>>,
    /// Relative rank tolerance of the Gram solves (default 1e-10).
    pub rank_tolerance: f64,
    /// The tree of the velocity coordinates (`Model::velocity_parents`): `M` then factors
    /// along it without fill-in and every solve runs along the ancestors only (a leg's
    /// coordinates never touch another leg's). `M` must be zero outside the tree — an
    /// entry that is not is an error. `None` (default): `M` is factored dense.
    pub velocity_parents: Option<Vec<Option<usize>>>,
}

impl Default for UnderactuatedOptions {
    fn default() -> Self {
        UnderactuatedOptions {
            torque_weight: None,
            rank_tolerance: 1e-10,
            velocity_parents: None,
        }
    }
}

/// Whether the determined form's `SᵀS` is regular: its rows mix units (a foot's metres, a
/// task's radians), so its pivots are tested column by column, against each column's own
/// squared norm, by the Gram solve's test.
fn rows_regular(pivots: &[f64], diagonal: &[f64], tolerance: f64) -> bool {
    pivots
        .iter()
        .zip(diagonal)
        .all(|(&d, &norm)| norm > 0.0 && well_conditioned(d, norm, tolerance))
}

/// The underactuated exact-tracking law (see the module docs). Sizes fixed at construction:
/// `n` velocities, `p` actuators, `m_c` contact rows, `m_t` task rows.
#[derive(Clone, Debug)]
pub struct UnderactuatedLaw {
    n: usize,
    p: usize,
    mc: usize,
    mt: usize,
    tolerance: f64,
    /// Cholesky factor of `W` (None: identity).
    weight: Option<(Vec<f64>, Vec<f64>)>,
    /// `M = U Uᵀ` along the velocity tree.
    factor: TreeFactor,
    /// `[Y | V | u] = U⁻¹ [A_cᵀ | A_tᵀ | h]`, n rows of `m_c + m_t + 1`, row by row.
    x: Vec<f64>,
    /// `XᵀX` (square of `m_c + m_t + 1`, row by row): `G_c = YᵀY`, `YᵀV`, `Yᵀu`, `Vᵀu`.
    gram: Vec<f64>,
    actuation: Vec<f64>,
    gram_c: Vec<f64>,
    solver_c: GramSolver<Dyn>,
    /// `[λ₀ | W₁] = G_c⁺ [b_c + Yᵀu | YᵀV]` (m_c rows of `1 + m_t`).
    w1: Vec<f64>,
    /// `P V` (n rows of m_t), then `U⁻ᵀ P V`.
    pv: Vec<f64>,
    e: Vec<f64>,
    e_hat: Vec<f64>,
    gram_t: Vec<f64>,
    solver_t: GramSolver<Dyn>,
    lambda0: Vec<f64>,
    r: Vec<f64>,
    work_mt: Vec<f64>,
    work_p: Vec<f64>,
    work_n: Vec<f64>,
    work_mc: Vec<f64>,
    tau_particular: Vec<f64>,
    lambda: Vec<f64>,
    qdd: Vec<f64>,
    contact_residual: Vec<f64>,
    task_residual: Vec<f64>,
    consistency: f64,
    task_rank: usize,
    /// `I − N = Aᵀ C`: `Aᵀ = W⁻¹Êᵀ`-like (`R⁻ᵀÊᵀ`, p×m_t) and `C = G_t⁺ E` (m_t×p).
    rank_left: Vec<f64>,
    rank_right: Vec<f64>,
    /// `P Z Aᵀ` (n×m_t).
    pz_left: Vec<f64>,
    pz: Vec<f64>,
    f_mat: Vec<f64>,
    d_vec: Vec<f64>,
    gram_p: Vec<f64>,
    z_vec: Vec<f64>,
    solver_p: GramSolver<Dyn>,
    /// The generated law of this structure, and its output.
    kernel: Option<UnderactuatedLawKernel>,
    /// Where the kernel's inputs must be zero.
    kernel_zeros: ZeroRuns,
    kernel_out: Vec<f64>,
    /// The form of the generated law the last run took (`None`: the numeric law; then the
    /// factorisations are current).
    ran_generated: Option<LawForm>,
}

impl UnderactuatedLaw {
    /// Buffers for `n` velocities, `p` actuators, `m_c` contact and `m_t` task rows. Errs on
    /// `p = 0`, a torque weight of the wrong size, not symmetric positive definite, a rank
    /// tolerance outside `(0, 1)`, or velocity parents of the wrong length or numbered
    /// after their children.
    pub fn new(
        n: usize,
        p: usize,
        mc: usize,
        mt: usize,
        options: UnderactuatedOptions,
    ) -> Result<Self, DynamicsError> {
        if n == 0 || p == 0 {
            return Err(DynamicsError::InvalidArgument {
                name: "underactuated law",
                reason: format!("needs coordinates and actuators, got n = {n}, p = {p}"),
            });
        }
        let tol = options.rank_tolerance;
        if !(tol > 0.0 && tol < 1.0) {
            return Err(DynamicsError::InvalidArgument {
                name: "rank_tolerance",
                reason: format!("must be in (0, 1), got {tol}"),
            });
        }
        let weight = match options.torque_weight {
            None => None,
            Some(w) => {
                check_input("torque_weight", &w, p * p)?;
                let symmetric = (0..p).all(|i| {
                    (0..p).all(|j| {
                        (w[i + p * j] - w[j + p * i]).abs() <= 1e-12 * (1.0 + w[i + p * j].abs())
                    })
                });
                let mut factor = w.clone();
                let mut inv = vec![0.0; p];
                if !symmetric || linalg::cholesky(&mut factor, p, &mut inv).is_err() {
                    return Err(DynamicsError::InvalidArgument {
                        name: "torque_weight",
                        reason: "must be symmetric positive definite".into(),
                    });
                }
                Some((factor, inv))
            }
        };
        let factor = match &options.velocity_parents {
            None => TreeFactor::chain(n),
            Some(parents) if parents.len() != n => {
                return Err(DynamicsError::Dimension {
                    name: "velocity_parents",
                    got: parents.len(),
                    expected: n,
                })
            }
            Some(parents) => {
                TreeFactor::new(parents).map_err(|k| DynamicsError::InvalidArgument {
                    name: "velocity_parents",
                    reason: format!(
                        "coordinate {k}'s parent {:?} is not numbered before it",
                        parents[k]
                    ),
                })?
            }
        };
        let c = mc + mt + 1;
        Ok(UnderactuatedLaw {
            n,
            p,
            mc,
            mt,
            tolerance: tol,
            weight,
            factor,
            x: vec![0.0; n * c],
            gram: vec![0.0; c * c],
            actuation: vec![0.0; n * p],
            gram_c: vec![0.0; mc * mc],
            solver_c: GramSolver::new(Dyn(mc)),
            w1: vec![0.0; mc * (mt + 1)],
            pv: vec![0.0; n * mt],
            e: vec![0.0; mt * p],
            e_hat: vec![0.0; mt * p],
            gram_t: vec![0.0; mt * mt],
            solver_t: GramSolver::new(Dyn(mt)),
            lambda0: vec![0.0; mc],
            r: vec![0.0; mt],
            work_mt: vec![0.0; mt],
            work_p: vec![0.0; p],
            work_n: vec![0.0; n],
            work_mc: vec![0.0; mc],
            tau_particular: vec![0.0; p],
            lambda: vec![0.0; mc],
            qdd: vec![0.0; n],
            contact_residual: vec![0.0; mc],
            task_residual: vec![0.0; mt],
            consistency: 0.0,
            task_rank: 0,
            rank_left: vec![0.0; p * mt],
            rank_right: vec![0.0; mt * p],
            pz_left: vec![0.0; n * mt],
            pz: vec![0.0; n * p],
            f_mat: vec![0.0; n * p],
            d_vec: vec![0.0; n],
            gram_p: vec![0.0; p * p],
            z_vec: vec![0.0; p],
            solver_p: GramSolver::new(Dyn(p)),
            kernel: None,
            kernel_zeros: ZeroRuns::default(),
            kernel_out: Vec::new(),
            ran_generated: None,
        })
    }

    /// Run the generated law `kernel` (a robot's `UNDERACTUATED_LAWS` entry, e.g.
    /// `ShippedRobot::underactuated_law`) instead of the numeric factorisations whenever it
    /// applies: no secondary objective (`Secondary::None`), `B` the kernel's, `M`, `A_c`,
    /// `A_t` zero outside its structure, and the pivots of every matrix it factors above
    /// the rank tolerance (by the test the numeric solve applies; `G_c` and `G_t` for the
    /// regular form, `SᵀS`, `G` and `H` for the determined form). Otherwise — redundant
    /// contact rows, a task the actuators cannot fully move — the numeric law runs, so the
    /// results are the same either way, to rounding. Errs when the kernel's sizes are not
    /// the law's or a torque weight is set (the kernel is the `I`-weighted law).
    pub fn with_kernel(mut self, kernel: UnderactuatedLawKernel) -> Result<Self, DynamicsError> {
        let sizes = (self.n, self.p, self.mc, self.mt);
        if kernel.sizes != sizes {
            return Err(DynamicsError::InvalidArgument {
                name: "underactuated law kernel",
                reason: format!(
                    "generated for (n, p, m_c, m_t) = {:?}, the law has {sizes:?}",
                    kernel.sizes
                ),
            });
        }
        if self.weight.is_some() {
            return Err(DynamicsError::InvalidArgument {
                name: "underactuated law kernel",
                reason: "the generated law minimises the unweighted torque; \
                         build the law without torque_weight to use it"
                    .into(),
            });
        }
        self.kernel_out = vec![0.0; kernel.output_len()];
        self.kernel_zeros = ZeroRuns::of(&kernel);
        self.kernel = Some(kernel);
        Ok(self)
    }

    /// Whether the last [`UnderactuatedLaw::run`] took the generated law.
    pub fn ran_generated(&self) -> bool {
        self.ran_generated.is_some()
    }

    /// The form of the generated law the last [`UnderactuatedLaw::run`] took, if it took
    /// one.
    pub fn generated_form(&self) -> Option<LawForm> {
        self.ran_generated
    }

    /// The generated law's output (after `evaluate`) into the law's results when every
    /// factored matrix is regular; `false` (nothing written) otherwise.
    fn take_generated(&mut self, tau: &mut [f64]) -> bool {
        let (mt, tol) = (self.mt, self.tolerance);
        let Some(kernel) = &self.kernel else {
            return false;
        };
        // The numeric Gram solve's test on the squared Cholesky pivots `D`.
        let regular = |pivots: &[f64], trace: &[f64]| {
            let (least, trace) = (
                pivots.iter().fold(f64::INFINITY, |a, &d| a.min(d)),
                trace[0],
            );
            pivots.is_empty()
                || (least.is_finite() && trace > 0.0 && well_conditioned(least, trace, tol))
        };
        let finite = |parts: &[&[f64]]| parts.iter().all(|x| x.iter().all(|v| v.is_finite()));
        match kernel.form() {
            LawForm::Regular => {
                let [tau_k, lambda, qdd, lambda0, e, r, contact_pivots, contact_trace, task_pivots, task_trace] =
                    kernel.parts(&self.kernel_out);
                if !regular(contact_pivots, contact_trace)
                    || !regular(task_pivots, task_trace)
                    || !finite(&[tau_k, lambda, qdd])
                {
                    return false;
                }
                tau.copy_from_slice(tau_k);
                self.lambda.copy_from_slice(lambda);
                self.qdd.copy_from_slice(qdd);
                self.lambda0.copy_from_slice(lambda0);
                self.e.copy_from_slice(e);
                self.r.copy_from_slice(r);
            }
            LawForm::Determined => {
                let [tau_k, lambda, residual, force_pivots, force_trace, wrench_pivots, wrench_trace, qdd, rows_pivots, rows_diagonal] =
                    kernel.parts(&self.kernel_out);
                if !rows_regular(rows_pivots, rows_diagonal, tol)
                    || !regular(force_pivots, force_trace)
                    || !regular(wrench_pivots, wrench_trace)
                    || !finite(&[tau_k, lambda, qdd, residual])
                {
                    return false;
                }
                tau.copy_from_slice(tau_k);
                self.lambda.copy_from_slice(lambda);
                self.qdd.copy_from_slice(qdd);
                self.consistency = residual.iter().map(|d| d * d).sum::<f64>().sqrt();
            }
        }
        self.tau_particular.copy_from_slice(tau);
        self.task_rank = mt;
        self.ran_generated = Some(kernel.form());
        true
    }

    /// The law's determined form with the rows first, for a step that has the robot's
    /// inverse dynamics and so never needs `M`: `q̈` from `A_c q̈ = b_c`, `A_t q̈ = b_t`, then
    /// `inverse_dynamics(q̈, f)` writes `f = M q̈ + h` (the robot's RNEA at the state), then
    /// `τ` and `λ`. `Ok(true)` when it ran, with the results of [`Self::run`] with
    /// `Secondary::None`; `Ok(false)`, with nothing written, when it does not apply — no
    /// determined kernel attached ([`Self::with_kernel`]), `B`, `A_c` or `A_t` outside its
    /// structure, a pivot below the rank test, bad input — and then [`Self::run`] with `M`
    /// and `h` is the law (it names bad input). Errs only where `inverse_dynamics` errs.
    #[allow(clippy::too_many_arguments)]
    pub fn run_rows_first(
        &mut self,
        mut inverse_dynamics: impl FnMut(&[f64], &mut [f64]) -> Result<(), DynamicsError>,
        b_mat: &[f64],
        a_c: &[f64],
        b_c: &[f64],
        a_t: &[f64],
        b_t: &[f64],
        tau: &mut [f64],
    ) -> Result<bool, DynamicsError> {
        let (n, p, mc, mt) = (self.n, self.p, self.mc, self.mt);
        self.ran_generated = None;
        let Some(kernel) = self.kernel else {
            return Ok(false);
        };
        let Some(stages) = kernel.stages else {
            return Ok(false);
        };
        if tau.len() != p
            || b_c.len() != mc
            || b_t.len() != mt
            || !self.kernel_zeros.fit_rows(&kernel, b_mat, a_c, a_t)
        {
            return Ok(false);
        }
        let (forces, motion) = self
            .kernel_out
            .split_at_mut(underactuated::determined_forces_len(n, p, mc));
        if (stages.motion)(a_c, b_c, a_t, b_t, motion).is_err() {
            return Ok(false);
        }
        // The inverse dynamics runs only on a q̈ the rows fix well.
        let [qdd, pivots, diagonal] =
            underactuated::split_parts(motion, underactuated::determined_motion_part_lengths(n));
        if !rows_regular(pivots, diagonal, self.tolerance) || !qdd.iter().all(|x| x.is_finite()) {
            return Ok(false);
        }
        inverse_dynamics(qdd, &mut self.work_n)?;
        if (stages.forces)(&self.work_n, a_c, forces).is_err() || !self.take_generated(tau) {
            self.ran_generated = None;
            return Ok(false);
        }
        self.report(a_c, b_c, a_t, b_t, tau);
        Ok(true)
    }

    /// The torque `τ` (length p): the exact tracking torque that is `W`-closest to a
    /// secondary torque (`Secondary::Torque(τ₀)`), or whose motion is `M`-closest to a
    /// secondary acceleration (`Secondary::Acceleration(w)`: among the exact torques, the
    /// one with `‖q̈(τ) − w‖_M` least — a posture for the motion the task leaves free), or the
    /// `W`-minimum torque (`Secondary::None`). `m` (n×n), `b_mat` (`B`, n×p), `a_c` (m_c×n),
    /// `a_t` (m_t×n) are column-major. Errs on wrong lengths, NaN, `M` not positive
    /// definite, or `M` non-zero outside the velocity tree.
    #[allow(clippy::too_many_arguments)]
    pub fn run(
        &mut self,
        m: &[f64],
        h: &[f64],
        b_mat: &[f64],
        a_c: &[f64],
        b_c: &[f64],
        a_t: &[f64],
        b_t: &[f64],
        secondary: Secondary<'_>,
        tau: &mut [f64],
    ) -> Result<(), DynamicsError> {
        // The same operations in the same order either way (no contraction into FMA, no
        // reassociation): AVX2 only widens the row operations, the results are identical.
        #[cfg(target_arch = "x86_64")]
        if gendyn_core::scalar::x86_level() != gendyn_core::scalar::X86Level::Baseline {
            // SAFETY: this CPU has AVX2 and FMA (checked just above).
            return unsafe { self.run_avx2(m, h, b_mat, a_c, b_c, a_t, b_t, secondary, tau) };
        }
        self.run_body(m, h, b_mat, a_c, b_c, a_t, b_t, secondary, tau)
    }

    /// [`UnderactuatedLaw::run`] compiled for AVX2 (its helpers are inlined into it).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    #[allow(clippy::too_many_arguments)]
    unsafe fn run_avx2(
        &mut self,
        m: &[f64],
        h: &[f64],
        b_mat: &[f64],
        a_c: &[f64],
        b_c: &[f64],
        a_t: &[f64],
        b_t: &[f64],
        secondary: Secondary<'_>,
        tau: &mut [f64],
    ) -> Result<(), DynamicsError> {
        self.run_body(m, h, b_mat, a_c, b_c, a_t, b_t, secondary, tau)
    }

    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn run_body(
        &mut self,
        m: &[f64],
        h: &[f64],
        b_mat: &[f64],
        a_c: &[f64],
        b_c: &[f64],
        a_t: &[f64],
        b_t: &[f64],
        secondary: Secondary<'_>,
        tau: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let (n, p, mc, mt) = (self.n, self.p, self.mc, self.mt);
        self.ran_generated = None;
        // The generated law first: it checks its inputs' lengths and finiteness itself (an
        // error there leaves the checks below to name the input).
        if let (Some(kernel), Secondary::None) = (&self.kernel, &secondary) {
            if tau.len() == p
                && b_c.len() == mc
                && b_t.len() == mt
                && self.kernel_zeros.fit(kernel, m, b_mat, a_c, a_t)
                && (kernel.evaluate)(m, h, a_c, b_c, a_t, b_t, &mut self.kernel_out).is_ok()
                && self.take_generated(tau)
            {
                self.report(a_c, b_c, a_t, b_t, tau);
                return Ok(());
            }
        }
        check_input("M", m, n * n)?;
        check_input("h", h, n)?;
        check_input("B", b_mat, n * p)?;
        check_input("A_c", a_c, mc * n)?;
        check_input("b_c", b_c, mc)?;
        check_input("A_t", a_t, mt * n)?;
        check_input("b_t", b_t, mt)?;
        match secondary {
            Secondary::None => {}
            Secondary::Torque(t0) => check_input("tau0", t0, p)?,
            Secondary::Acceleration(w) => check_input("w", w, n)?,
        }
        gendyn_core::dynamics::check_output("tau", tau, p)?;
        let tol = self.tolerance;
        let c = mc + mt + 1;

        // M = U Uᵀ; [Y | V | u] = U⁻¹ [A_cᵀ | A_tᵀ | h]. Row k of the block is column k of
        // A_c and of A_t (contiguous in their column-major storage) and h_k.
        self.factor.factor(m).map_err(|e| match e {
            TreeFactorError::NotPositiveDefinite(column) => {
                DynamicsError::NotPositiveDefinite { name: "M", column }
            }
            TreeFactorError::OutsideTree(i, j) => DynamicsError::InvalidArgument {
                name: "M",
                reason: format!(
                    "entry ({i}, {j}) = {} is non-zero, but neither velocity is an ancestor \
                     of the other in velocity_parents",
                    m[i + n * j]
                ),
            },
        })?;
        for k in 0..n {
            let row = &mut self.x[c * k..c * (k + 1)];
            row[..mc].copy_from_slice(&a_c[mc * k..mc * (k + 1)]);
            row[mc..mc + mt].copy_from_slice(&a_t[mt * k..mt * (k + 1)]);
            row[c - 1] = h[k];
        }
        self.factor.solve_upper(&mut self.x, c);
        // B itself, not Z = U⁻¹B: every product with Z is taken as U⁻¹(B x) or (U⁻ᵀX)ᵀB,
        // which skips B's zeros (a floating base's rows, the selection of the joints).
        self.actuation.copy_from_slice(b_mat);

        // The parts of XᵀX the law reads (YᵀY, YᵀV, Yᵀu and Vᵀu: rows below m_c, and the
        // last column), as sums over the rows of X, skipping zeros (the rows of a leg are
        // zero in the other feet's columns).
        self.gram.iter_mut().for_each(|g| *g = 0.0);
        for k in 0..n {
            let row = &self.x[c * k..c * (k + 1)];
            for (i, &xi) in row[..mc].iter().enumerate() {
                if xi != 0.0 {
                    linalg::axpy(xi, &row[i..], &mut self.gram[c * i + i..c * (i + 1)]);
                }
            }
            for i in mc..mc + mt {
                self.gram[c * i + c - 1] += row[i] * row[c - 1];
            }
        }
        let g = |i: usize, j: usize| self.gram[c * i.min(j) + i.max(j)];

        // G_c = YᵀY, factored; [λ₀ | W₁] = G_c⁺ [b_c + Yᵀu | YᵀV] in one block solve.
        // Row i of the Gram block holds its entries from column i on: the lower triangle's
        // column i of G_c (column-major), then Yᵢᵀ V and Yᵢᵀ u — contiguous copies.
        let w = mt + 1;
        for i in 0..mc {
            let row = &self.gram[c * i..c * (i + 1)];
            self.gram_c[mc * i + i..mc * (i + 1)].copy_from_slice(&row[i..mc]);
            for j in i + 1..mc {
                self.gram_c[i + mc * j] = row[j];
            }
            let w1 = &mut self.w1[w * i..w * (i + 1)];
            w1[0] = b_c[i] + row[c - 1];
            w1[1..].copy_from_slice(&row[mc..mc + mt]);
        }
        if mc > 0 {
            self.solver_c.factor(&self.gram_c, 0.0, tol);
            self.solver_c.solve_rows(&mut self.w1, w, tol);
        }
        for i in 0..mc {
            self.lambda0[i] = self.w1[w * i];
        }

        // r = b_t + Vᵀu − (YᵀV)ᵀ λ₀; P V = V − Y W₁.
        for k in 0..mt {
            self.r[k] = b_t[k] + g(mc + k, c - 1)
                - (0..mc).map(|i| g(i, mc + k) * self.lambda0[i]).sum::<f64>();
        }
        for row in 0..n {
            let xr = &self.x[c * row..c * (row + 1)];
            let pv = &mut self.pv[mt * row..mt * (row + 1)];
            pv.copy_from_slice(&xr[mc..mc + mt]);
            for (i, &y) in xr[..mc].iter().enumerate() {
                if y != 0.0 {
                    linalg::axpy(-y, &self.w1[w * i + 1..w * (i + 1)], pv);
                }
            }
        }
        // E = (P V)ᵀ U⁻¹ B = (U⁻ᵀ P V)ᵀ B.
        self.factor.solve_upper_transpose(&mut self.pv, mt);
        self.e.iter_mut().for_each(|v| *v = 0.0);
        for j in 0..p {
            let ej = &mut self.e[mt * j..mt * (j + 1)];
            for (row, &b) in self.actuation[n * j..n * (j + 1)].iter().enumerate() {
                if b != 0.0 {
                    linalg::axpy(b, &self.pv[mt * row..mt * (row + 1)], ej);
                }
            }
        }
        // Ê = E R⁻ᵀ (row k: R⁻¹ applied to E's row); G_t = Ê Êᵀ.
        for k in 0..mt {
            for j in 0..p {
                self.work_p[j] = self.e[k + mt * j];
            }
            if let Some((r, ri)) = &self.weight {
                linalg::solve_lower(r, ri, p, &mut self.work_p);
            }
            for j in 0..p {
                self.e_hat[k + mt * j] = self.work_p[j];
            }
        }
        self.gram_t.iter_mut().for_each(|g| *g = 0.0);
        for col in self.e_hat.chunks_exact(mt.max(1)).take(p) {
            for (i, &x) in col.iter().enumerate() {
                linalg::axpy(x, col, &mut self.gram_t[mt * i..mt * (i + 1)]);
            }
        }
        if mt > 0 {
            self.solver_t.factor(&self.gram_t, 0.0, tol);
            self.task_rank = self.solver_t.rank;
        } else {
            self.task_rank = 0;
        }

        // The W-minimum torque W⁻¹Eᵀ G_t⁺ r, then τ = τ₀ + W⁻¹Eᵀ G_t⁺ (r − E τ₀).
        self.work_mt.copy_from_slice(&self.r);
        self.weighted_min_norm(Target::Particular);
        match secondary {
            Secondary::Torque(t0) => {
                tau.copy_from_slice(t0);
                for k in 0..mt {
                    self.work_mt[k] =
                        self.r[k] - (0..p).map(|j| self.e[k + mt * j] * tau[j]).sum::<f64>();
                }
                self.weighted_min_norm(Target::Work);
                for j in 0..p {
                    tau[j] += self.work_p[j];
                }
            }
            Secondary::Acceleration(w) => {
                tau.copy_from_slice(&self.tau_particular);
                self.motion_of(tau);
                self.closest_acceleration(w, tau);
            }
            Secondary::None => tau.copy_from_slice(&self.tau_particular),
        }

        // λ = λ₀ − G_c⁺ YᵀZ τ; q̈ = U⁻ᵀ(Zτ − u + Yλ).
        self.motion_of(tau);
        self.report(a_c, b_c, a_t, b_t, tau);
        gendyn_core::constraint::check_result("tau", tau)?;
        gendyn_core::constraint::check_result("lambda", &self.lambda)
    }

    /// From `τ`, `λ`, `q̈`, `E` and `r` of this run: the consistency `‖E τ − r‖` (the
    /// determined form, which forms no `E`, has set it already) and the residuals
    /// `A_c q̈ − b_c`, `A_t q̈ − b_t`.
    #[inline(always)]
    fn report(&mut self, a_c: &[f64], b_c: &[f64], a_t: &[f64], b_t: &[f64], tau: &[f64]) {
        let (mc, mt) = (self.mc, self.mt);
        if self.ran_generated != Some(LawForm::Determined) {
            for (d, r) in self.work_mt.iter_mut().zip(&self.r) {
                *d = -r;
            }
            for (j, &t) in tau.iter().enumerate() {
                linalg::axpy(t, &self.e[mt * j..mt * (j + 1)], &mut self.work_mt);
            }
            self.consistency = self.work_mt.iter().map(|d| d * d).sum::<f64>().sqrt();
        }
        for (residual, a, b, m) in [
            (&mut self.contact_residual, a_c, b_c, mc),
            (&mut self.task_residual, a_t, b_t, mt),
        ] {
            for (r, b) in residual.iter_mut().zip(b) {
                *r = -b;
            }
            for (j, &qdd) in self.qdd.iter().enumerate() {
                linalg::axpy(qdd, &a[m * j..m * (j + 1)], residual);
            }
        }
    }

    /// `λ(τ)` into `lambda` and `q̈(τ)` into `qdd` (after the factorisations of `run`).
    #[inline(always)]
    fn motion_of(&mut self, tau: &[f64]) {
        let (n, mc, tol) = (self.n, self.mc, self.tolerance);
        let c = mc + self.mt + 1;
        self.actuate(tau);
        self.contact_columns_transpose_times();
        if mc > 0 {
            self.solver_c.solve(&mut self.work_mc, tol);
        }
        for i in 0..mc {
            self.lambda[i] = self.lambda0[i] - self.work_mc[i];
        }
        for k in 0..n {
            let row = &self.x[c * k..c * (k + 1)];
            self.work_n[k] += linalg::dot(&row[..mc], &self.lambda) - row[c - 1];
        }
        self.factor.solve_upper_transpose(&mut self.work_n, 1);
        self.qdd.copy_from_slice(&self.work_n);
    }

    /// `work_mc := Yᵀ work_n`.
    #[inline(always)]
    fn contact_columns_transpose_times(&mut self) {
        let (mc, c) = (self.mc, self.mc + self.mt + 1);
        self.work_mc.iter_mut().for_each(|v| *v = 0.0);
        for (k, &s) in self.work_n.iter().enumerate() {
            if s != 0.0 {
                linalg::axpy(s, &self.x[c * k..c * k + mc], &mut self.work_mc);
            }
        }
    }

    /// From `tau = τ_p` (with `qdd = q̈(τ_p)`): `τ = τ_p + N z` with `z` minimising
    /// `‖q̈(τ) − w‖_M`, i.e. `‖P Z N z − Lᵀ(w − q̈(τ_p))‖` (`N = I − W⁻¹EᵀG_t⁺E`, `P Z` the
    /// torque's effect off the contacts).
    #[inline(always)]
    fn closest_acceleration(&mut self, w: &[f64], tau: &mut [f64]) {
        let (n, p, mt, tol) = (self.n, self.p, self.mt, self.tolerance);
        // N = I − Aᵀ C, a rank-m_t update of I: Aᵀ = R⁻ᵀÊᵀ (column k: R⁻ᵀ applied to Ê's
        // row k), C = G_t⁺ E (column j: G_t⁺ applied to E's column j).
        for k in 0..mt {
            let col = &mut self.rank_left[p * k..p * (k + 1)];
            for j in 0..p {
                col[j] = self.e_hat[k + mt * j];
            }
            if let Some((r, ri)) = &self.weight {
                linalg::solve_lower_transpose(r, ri, p, col);
            }
        }
        self.rank_right.copy_from_slice(&self.e);
        if mt > 0 {
            for cj in self.rank_right.chunks_exact_mut(mt) {
                self.solver_t.solve(cj, tol);
            }
        }
        // P Z, column by column: s = U⁻¹B e_j, then s − Y G_c⁺ Yᵀ s.
        for j in 0..p {
            self.work_p.iter_mut().for_each(|x| *x = 0.0);
            self.work_p[j] = 1.0;
            let unit = std::mem::take(&mut self.work_p);
            self.actuate(&unit);
            self.work_p = unit;
            self.project_off_contacts();
            self.pz[n * j..n * (j + 1)].copy_from_slice(&self.work_n);
        }
        // F = (P Z) N = P Z − (P Z Aᵀ) C: n·p·m_t operations twice, not n·p².
        self.pz_left.iter_mut().for_each(|x| *x = 0.0);
        for k in 0..mt {
            let left = &mut self.pz_left[n * k..n * (k + 1)];
            for j in 0..p {
                linalg::axpy(
                    self.rank_left[j + p * k],
                    &self.pz[n * j..n * (j + 1)],
                    left,
                );
            }
        }
        self.f_mat.copy_from_slice(&self.pz);
        for j in 0..p {
            let col = &mut self.f_mat[n * j..n * (j + 1)];
            for k in 0..mt {
                linalg::axpy(
                    -self.rank_right[k + mt * j],
                    &self.pz_left[n * k..n * (k + 1)],
                    col,
                );
            }
        }
        // When the rows fix the motion (the torques that keep the task move nothing off the
        // contacts: Solo's 12 contact + 6 base rows), F is rounding noise, and the Gram
        // solve's rank cut, relative to F's own scale, would keep and amplify it (‖Eτ − r‖
        // of 17 seen). Measure F against P Z's scale instead; below the rank tolerance τ_p is
        // the answer.
        let pz_size: f64 = self.pz.iter().map(|x| x * x).sum();
        let f_size: f64 = self.f_mat.iter().map(|x| x * x).sum();
        if f_size <= tol * pz_size {
            return;
        }
        for i in 0..n {
            self.work_n[i] = w[i] - self.qdd[i];
        }
        self.factor
            .upper_transpose_times(&self.work_n, &mut self.d_vec);
        // z = (FᵀF)⁺ Fᵀ d; τ += N z.
        for i in 0..p {
            for k in 0..=i {
                let g = linalg::dot(
                    &self.f_mat[n * i..n * (i + 1)],
                    &self.f_mat[n * k..n * (k + 1)],
                );
                self.gram_p[i + p * k] = g;
                self.gram_p[k + p * i] = g;
            }
            self.z_vec[i] = linalg::dot(&self.f_mat[n * i..n * (i + 1)], &self.d_vec);
        }
        // FᵀF is singular by construction (F = P Z N, N of rank p − rank E): a damping of
        // √(tol · mean pivot) makes it a Cholesky solve instead of an eigendecomposition (on
        // Talos' 44 actuators the Jacobi sweeps were three quarters of a control step). Any
        // z keeps the task and the contacts exact (τ moves by N z); the damping only moves
        // the secondary objective's optimum, by a relative tol in the gradient.
        let mean_pivot = (0..p).map(|i| self.gram_p[i + p * i]).sum::<f64>() / p as f64;
        self.solver_p
            .factor(&self.gram_p, (tol * mean_pivot).sqrt(), tol);
        self.solver_p.solve(&mut self.z_vec, tol);
        // τ += N z = z − Aᵀ (C z).
        for k in 0..mt {
            self.work_mt[k] = 0.0;
        }
        for (j, &z) in self.z_vec.iter().enumerate() {
            linalg::axpy(z, &self.rank_right[mt * j..mt * (j + 1)], &mut self.work_mt);
            tau[j] += z;
        }
        for k in 0..mt {
            linalg::axpy(-self.work_mt[k], &self.rank_left[p * k..p * (k + 1)], tau);
        }
    }

    /// `work_n := P work_n = work_n − Y G_c⁺ Yᵀ work_n`.
    #[inline(always)]
    fn project_off_contacts(&mut self) {
        let (n, mc, tol) = (self.n, self.mc, self.tolerance);
        let c = mc + self.mt + 1;
        if mc == 0 {
            return;
        }
        self.contact_columns_transpose_times();
        self.solver_c.solve(&mut self.work_mc, tol);
        for k in 0..n {
            self.work_n[k] -= linalg::dot(&self.x[c * k..c * k + mc], &self.work_mc);
        }
    }

    /// `work_n := Z x = U⁻¹ (B x)`, skipping `B`'s zeros.
    #[inline(always)]
    fn actuate(&mut self, x: &[f64]) {
        let n = self.n;
        self.work_n.iter_mut().for_each(|v| *v = 0.0);
        for (j, xj) in x.iter().enumerate() {
            for (w, b) in self
                .work_n
                .iter_mut()
                .zip(&self.actuation[n * j..n * (j + 1)])
            {
                if *b != 0.0 {
                    *w += b * xj;
                }
            }
        }
        self.factor.solve_upper(&mut self.work_n, 1);
    }

    /// `W⁻¹Eᵀ G_t⁺ y = R⁻ᵀ Êᵀ G_t⁺ y` for `y` in `work_mt` (overwritten), into `target`.
    #[inline(always)]
    fn weighted_min_norm(&mut self, target: Target) {
        let (p, mt) = (self.p, self.mt);
        if mt > 0 {
            self.solver_t.solve(&mut self.work_mt, self.tolerance);
        }
        let out = match target {
            Target::Particular => &mut self.tau_particular,
            Target::Work => &mut self.work_p,
        };
        for j in 0..p {
            out[j] = (0..mt)
                .map(|k| self.e_hat[k + mt * j] * self.work_mt[k])
                .sum();
        }
        if let Some((r, ri)) = &self.weight {
            linalg::solve_lower_transpose(r, ri, p, out);
        }
    }

    /// Velocities, actuators, contact rows, task rows.
    pub fn sizes(&self) -> (usize, usize, usize, usize) {
        (self.n, self.p, self.mc, self.mt)
    }
    /// The contact forces `λ(τ)` of the last call (m_c).
    pub fn contact_force(&self) -> &[f64] {
        &self.lambda
    }
    /// `q̈(τ)` of the last call (n).
    pub fn acceleration(&self) -> &[f64] {
        &self.qdd
    }
    /// `A_c q̈ − b_c` of the last call.
    pub fn contact_residual(&self) -> &[f64] {
        &self.contact_residual
    }
    /// `A_t q̈ − b_t` of the last call.
    pub fn task_residual(&self) -> &[f64] {
        &self.task_residual
    }
    /// `‖E τ − r‖` of the last call: 0 (to rounding) when the task is realisable with these
    /// contacts and actuators, the least-squares misfit otherwise. After a run of the
    /// generated determined form (which forms no `E`; it runs only on realisable tasks):
    /// the misfit of the unactuated rows of the dynamics, `‖(A_cᵀλ − M q̈ − h)_u‖`, 0 to
    /// rounding.
    pub fn consistency(&self) -> f64 {
        self.consistency
    }
    /// The rank of `E W⁻¹ Eᵀ` of the last call (task rows the actuators can move).
    pub fn task_rank(&self) -> usize {
        self.task_rank
    }
    /// The `W`-minimum torque of the last call (the law with `τ₀ = 0`).
    pub fn particular(&self) -> &[f64] {
        &self.tau_particular
    }
    /// `E` (m_t×p column-major) of the last call: `A_t q̈ = b_t ⇔ E τ = r`. `None` when
    /// that call took the generated determined form, which does not form it.
    pub fn task_matrix(&self) -> Option<&[f64]> {
        self.formed_e_r().then_some(&self.e[..])
    }
    /// `r` of the last call (`None` as for [`Self::task_matrix`]).
    pub fn task_rhs(&self) -> Option<&[f64]> {
        self.formed_e_r().then_some(&self.r[..])
    }
    /// `λ₀ = λ(0)` of the last call (m_c; `None` as for [`Self::task_matrix`]).
    pub fn contact_force_at_zero_torque(&self) -> Option<&[f64]> {
        self.formed_e_r().then_some(&self.lambda0[..])
    }
    /// Whether the last call formed `E`, `r` and `λ₀`.
    fn formed_e_r(&self) -> bool {
        self.ran_generated != Some(LawForm::Determined)
    }
    /// `∂λ/∂τ = −G_c⁺ YᵀZ`, column `j` written to `out` (m_c), from the last call. Errs
    /// when that call took the generated law (it leaves no factorisation behind).
    pub fn contact_force_column(&mut self, j: usize, out: &mut [f64]) -> Result<(), DynamicsError> {
        if self.ran_generated.is_some() {
            return Err(DynamicsError::InvalidArgument {
                name: "contact_force_column",
                reason: "the last run took the generated law; ∂λ/∂τ needs the numeric \
                         factorisations (a law without with_kernel)"
                    .into(),
            });
        }
        let mc = self.mc;
        self.work_p.iter_mut().for_each(|x| *x = 0.0);
        self.work_p[j] = 1.0;
        let unit = std::mem::take(&mut self.work_p);
        self.actuate(&unit);
        self.work_p = unit;
        self.contact_columns_transpose_times();
        for i in 0..mc {
            out[i] = -self.work_mc[i];
        }
        if mc > 0 {
            self.solver_c.solve(&mut out[..mc], self.tolerance);
        }
        Ok(())
    }
}
