//! Exact trajectory tracking: the set of all controls that make `A q̈ = b` hold
//! (docs/theory.md §3: the exact-tracking paper's eq. 21, as corrected there).
//!
//! With `M q̈ = Q + Q_c`, `Q = τ_known − h`, `a = M⁻¹ Q` and a weighting `P` (symmetric
//! positive definite, default `P = M`: Gauss's principle) with Cholesky factor
//! `L Lᵀ = P`:
//!
//! ```text
//! B   = A M⁻¹ L
//! Q_c = L B⁺ (b − A a) + L (I − B⁺ B) z + N τ₀,     N = I − Aᵀ (A M⁻¹ Aᵀ)⁺ A M⁻¹
//! ```
//!
//! `z` (any n-vector) and `τ₀` (a torque-space secondary torque, e.g. [`Posture`]) cannot
//! disturb the tracked rows. The applied torque is `τ = τ_known + Q_c` (with `τ_known = 0`
//! it already compensates gravity and Coriolis). Every joint is actuated: the law has no
//! notion of passive joints.
//!
//! Numerics (real-time path, no allocation after construction): Cholesky of `M` (and of
//! `P`); `B⁺ = Bᵀ (B Bᵀ)⁺` through the m×m Gram matrix, factored by Cholesky when it is
//! well conditioned and by a symmetric eigendecomposition (Jacobi) otherwise, with a
//! relative rank tolerance on its eigenvalues — redundant rows are normal input;
//! inconsistent rows give the least-squares control and a non-zero [`TrackingLaw::residual`].
//! Optional damped least squares (`(B Bᵀ + λ² I)⁻¹`) near singular configurations. Inputs
//! are checked for NaN before any factorisation, and no output is NaN.

// Index loops over small matrices read as the formulas do.
#![allow(clippy::needless_range_loop)]

use crate::linalg;
use gendyn_core::constraint::{Constraint, ConstraintBuffers, ConstraintState};
use gendyn_core::dynamics::{check_input, Dynamics};
use gendyn_core::error::DynamicsError;
use nalgebra::{Const, Dim, Dyn};

/// The weighting `P` of the control cost `Q_cᵀ P⁻¹ Q_c`.
#[derive(Clone, Debug, PartialEq)]
pub enum Weighting {
    /// `P = M` (Gauss's principle, the Udwadia–Kalaba control).
    Mass,
    /// A constant symmetric positive-definite n×n matrix, column-major.
    Matrix(Vec<f64>),
}

/// Options of the tracking law.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackingOptions {
    /// The weighting `P` (default [`Weighting::Mass`]).
    pub weighting: Weighting,
    /// Damped-least-squares factor `λ` (0: exact pseudo-inverse, the default). With `λ > 0`
    /// the constraint is met only approximately, but the torque stays bounded through
    /// singular configurations.
    pub damping: f64,
    /// Relative rank tolerance on the eigenvalues of `B Bᵀ` (default 1e-12: singular values
    /// of `B` below 1e-6 of the largest are dropped).
    pub rank_tolerance: f64,
}

impl Default for TrackingOptions {
    fn default() -> Self {
        TrackingOptions {
            weighting: Weighting::Mass,
            damping: 0.0,
            rank_tolerance: 1e-12,
        }
    }
}

/// Solves with the pseudo-inverse of a symmetric positive semi-definite m×m matrix:
/// Cholesky when its pivots are well above the rank tolerance, else a Jacobi
/// eigendecomposition with a relative rank cut.
#[derive(Clone, Debug)]
struct GramSolver<M: Dim> {
    m: M,
    factor: Vec<f64>,
    inv_diag: Vec<f64>,
    vectors: Vec<f64>,
    tmp: Vec<f64>,
    /// The factor is a Cholesky factor (full rank, well conditioned).
    cholesky: bool,
    rank: usize,
}

impl<M: Dim> GramSolver<M> {
    fn new(size: M) -> Self {
        let m = size.value();
        GramSolver {
            m: size,
            factor: vec![0.0; m * m],
            inv_diag: vec![0.0; m],
            vectors: vec![0.0; m * m],
            tmp: vec![0.0; m],
            cholesky: false,
            rank: 0,
        }
    }

    #[inline(always)]
    fn load(&mut self, g: &[f64], damping: f64) {
        let m = self.m.value();
        self.factor.copy_from_slice(&g[..m * m]);
        for i in 0..m {
            self.factor[i + m * i] += damping * damping;
        }
    }

    /// Factor `g + damping²·I` (finite: the law checks its inputs).
    #[inline(always)]
    fn factor(&mut self, g: &[f64], damping: f64, tolerance: f64) {
        let m = self.m.value();
        self.load(g, damping);
        let trace: f64 = (0..m).map(|i| self.factor[i + m * i]).sum();
        if linalg::cholesky(&mut self.factor, m, &mut self.inv_diag).is_ok() {
            // A (near-)dependent row shows as a small pivot: λ_min ≤ min pivot, and for the
            // few rows of a constraint set a pivot far above the rank tolerance means the
            // matrix is well conditioned. Otherwise: the eigendecomposition decides the rank.
            let min_pivot = (0..m).fold(f64::INFINITY, |s, i| s.min(self.factor[i + m * i]));
            if damping > 0.0 || min_pivot * min_pivot > 1e4 * tolerance * trace {
                self.cholesky = true;
                self.rank = m;
                return;
            }
        }
        self.load(g, damping);
        linalg::symmetric_eigen(&mut self.factor, m, &mut self.vectors, 50);
        let lmax = (0..m).fold(0.0f64, |s, i| s.max(self.factor[i + m * i]));
        self.rank = (0..m)
            .filter(|&i| lmax > 0.0 && self.factor[i + m * i] > tolerance * lmax)
            .count();
        self.cholesky = false;
    }

    /// `y := G⁺ y`.
    #[inline(always)]
    fn solve(&mut self, y: &mut [f64], tolerance: f64) {
        let m = self.m.value();
        if self.cholesky {
            linalg::cholesky_solve(&self.factor, &self.inv_diag, m, y);
            return;
        }
        let lmax = (0..m).fold(0.0f64, |s, i| s.max(self.factor[i + m * i]));
        for k in 0..m {
            let lam = self.factor[k + m * k];
            let c: f64 = (0..m).map(|i| self.vectors[i + m * k] * y[i]).sum();
            self.tmp[k] = if lmax > 0.0 && lam > tolerance * lmax {
                c / lam
            } else {
                0.0
            };
        }
        for (i, yi) in y.iter_mut().enumerate().take(m) {
            *yi = (0..m).map(|k| self.vectors[i + m * k] * self.tmp[k]).sum();
        }
    }
}

/// A secondary objective, projected so it cannot disturb the tracked rows.
#[derive(Clone, Copy, Debug)]
pub enum Secondary<'a> {
    /// None.
    None,
    /// A torque `τ₀`.
    Torque(&'a [f64]),
    /// An acceleration `w`, i.e. the torque `τ₀ = M w` (one solve fewer).
    Acceleration(&'a [f64]),
}

/// Row `i` of the m×n column-major `a`, into `out` (length n).
#[inline(always)]
fn row_into(a: &[f64], m: usize, i: usize, out: &mut [f64]) {
    for (k, c) in out.iter_mut().enumerate() {
        *c = a[i + m * k];
    }
}

/// Which part a projection writes.
#[derive(Clone, Copy, Debug)]
enum ProjectInto {
    NullSpace,
    Secondary,
}

/// The tracking law with its buffers for one robot size `n` and row count `m`: sizes known
/// at run time (`TrackingLaw`, for any URDF) or at compile time
/// (`TrackingLaw<Const<7>, Const<3>>`, the same code with every loop bound a constant —
/// what a control loop on a generated robot uses).
#[derive(Clone, Debug)]
pub struct TrackingLaw<N: Dim = Dyn, M: Dim = Dyn> {
    n: N,
    m: M,
    options: TrackingOptions,
    weight_factor: Vec<f64>,
    mass_factor: Vec<f64>,
    mass_inv_diag: Vec<f64>,
    minv_at: Vec<f64>,
    bt: Vec<f64>,
    gram: Vec<f64>,
    gram_mass: Vec<f64>,
    solver: GramSolver<M>,
    solver_mass: GramSolver<M>,
    unconstrained: Vec<f64>,
    q: Vec<f64>,
    qc: Vec<f64>,
    particular: Vec<f64>,
    null_space: Vec<f64>,
    secondary: Vec<f64>,
    qdd: Vec<f64>,
    residual: Vec<f64>,
    y: Vec<f64>,
    u: Vec<f64>,
    v: Vec<f64>,
}

impl TrackingLaw {
    /// Buffers for `n` coordinates and `m` rows (sizes known at run time). Errs if a
    /// weighting matrix has the wrong size, is not finite, or is not positive definite.
    pub fn new(n: usize, m: usize, options: TrackingOptions) -> Result<Self, DynamicsError> {
        TrackingLaw::with_sizes(Dyn(n), Dyn(m), options)
    }
}

impl<const N: usize, const M: usize> TrackingLaw<Const<N>, Const<M>> {
    /// Buffers for `N` coordinates and `M` rows fixed at compile time.
    pub fn fixed(options: TrackingOptions) -> Result<Self, DynamicsError> {
        TrackingLaw::with_sizes(Const, Const, options)
    }
}

impl<N: Dim, M: Dim> TrackingLaw<N, M> {
    /// Buffers for the given sizes.
    pub fn with_sizes(
        size_n: N,
        size_m: M,
        options: TrackingOptions,
    ) -> Result<Self, DynamicsError> {
        let (n, m) = (size_n.value(), size_m.value());
        let mut weight_factor = vec![0.0; n * n];
        let mut weight_inv_diag = vec![0.0; n];
        if let Weighting::Matrix(p) = &options.weighting {
            check_input("P", p, n * n)?;
            weight_factor.copy_from_slice(p);
            linalg::cholesky(&mut weight_factor, n, &mut weight_inv_diag)
                .map_err(|column| DynamicsError::NotPositiveDefinite { name: "P", column })?;
        }
        if !(options.damping >= 0.0 && options.damping.is_finite()) {
            return Err(DynamicsError::InvalidArgument {
                name: "damping",
                reason: format!("must be finite and ≥ 0, got {}", options.damping),
            });
        }
        Ok(TrackingLaw {
            n: size_n,
            m: size_m,
            options,
            weight_factor,
            mass_factor: vec![0.0; n * n],
            mass_inv_diag: vec![0.0; n],
            minv_at: vec![0.0; n * m],
            bt: vec![0.0; n * m],
            gram: vec![0.0; m * m],
            gram_mass: vec![0.0; m * m],
            solver: GramSolver::new(size_m),
            solver_mass: GramSolver::new(size_m),
            unconstrained: vec![0.0; n],
            q: vec![0.0; n],
            qc: vec![0.0; n],
            particular: vec![0.0; n],
            null_space: vec![0.0; n],
            secondary: vec![0.0; n],
            qdd: vec![0.0; n],
            residual: vec![0.0; m],
            y: vec![0.0; m],
            u: vec![0.0; n],
            v: vec![0.0; n],
        })
    }

    /// The options.
    pub fn options(&self) -> &TrackingOptions {
        &self.options
    }

    /// Compute `Q_c` for `M` (n×n column-major), `h`, the known torque `τ_known` (`None`:
    /// 0), `A` (m×n column-major), `b`, and the optional null-space vector `z` and
    /// torque-space secondary torque `τ₀`. Writes the applied torque `τ = τ_known + Q_c`.
    ///
    /// `M` is factored `U D Uᵀ` (no square roots). For `P = M` the law needs no factor of
    /// `P`: `L B⁺ y = Aᵀ G⁻¹ y` with `G = A M⁻¹ Aᵀ`, and `L (I − B⁺B) z = N (L z)`.
    #[allow(clippy::too_many_arguments)]
    pub fn control(
        &mut self,
        mass_matrix: &[f64],
        h: &[f64],
        tau_known: Option<&[f64]>,
        a: &[f64],
        b: &[f64],
        z: Option<&[f64]>,
        tau0: Option<&[f64]>,
        tau: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let secondary = tau0.map_or(Secondary::None, Secondary::Torque);
        self.run(mass_matrix, h, tau_known, a, b, z, secondary, tau, true)
    }

    /// [`TrackingLaw::control`] with the secondary objective as an acceleration `w`
    /// (`τ₀ = M w`, as [`Posture`] produces; one solve fewer) and, with `check_values`
    /// false, without re-checking the finiteness of `M`, `h`, `A`, `b` (for callers that
    /// got them from checked kernels; lengths are always checked, and a non-finite torque
    /// is always an error).
    #[allow(clippy::too_many_arguments)]
    pub fn run(
        &mut self,
        mass_matrix: &[f64],
        h: &[f64],
        tau_known: Option<&[f64]>,
        a: &[f64],
        b: &[f64],
        z: Option<&[f64]>,
        secondary: Secondary<'_>,
        tau: &mut [f64],
        check_values: bool,
    ) -> Result<(), DynamicsError> {
        let (n, m) = (self.n.value(), self.m.value());
        if check_values {
            check_input("M", mass_matrix, n * n)?;
            check_input("h", h, n)?;
            check_input("A", a, m * n)?;
            check_input("b", b, m)?;
        } else {
            gendyn_core::algo::check_len("M", mass_matrix, n * n)?;
            gendyn_core::algo::check_len("h", h, n)?;
            gendyn_core::algo::check_len("A", a, m * n)?;
            gendyn_core::algo::check_len("b", b, m)?;
        }
        if let Some(t) = tau_known {
            check_input("tau_known", t, n)?;
        }
        if let Some(z) = z {
            check_input("z", z, n)?;
        }
        match secondary {
            Secondary::None => {}
            Secondary::Torque(t) => check_input("tau0", t, n)?,
            Secondary::Acceleration(w) => check_input("secondary acceleration", w, n)?,
        }
        gendyn_core::dynamics::check_output("tau", tau, n)?;
        // Q = τ_known − h, a = M⁻¹ Q.
        for i in 0..n {
            self.q[i] = tau_known.map_or(0.0, |t| t[i]) - h[i];
        }
        self.mass_factor.copy_from_slice(mass_matrix);
        linalg::ldlt(&mut self.mass_factor, n, &mut self.mass_inv_diag)
            .map_err(|column| DynamicsError::NotPositiveDefinite { name: "M", column })?;
        self.unconstrained.copy_from_slice(&self.q);
        linalg::ldlt_solve(
            &self.mass_factor,
            &self.mass_inv_diag,
            n,
            &mut self.unconstrained,
        );
        let (damping, tol) = (self.options.damping, self.options.rank_tolerance);
        let mass_weighting = matches!(self.options.weighting, Weighting::Mass);
        // y = b − A a.
        self.y.copy_from_slice(b);
        for k in 0..n {
            linalg::axpy(-self.unconstrained[k], &a[m * k..m * (k + 1)], &mut self.y);
        }
        if mass_weighting {
            // Y = U⁻¹ Aᵀ (in `minv_at`), G = Yᵀ D⁻¹ Y = A M⁻¹ Aᵀ.
            for i in 0..m {
                let col = &mut self.minv_at[n * i..n * (i + 1)];
                row_into(a, m, i, col);
                linalg::solve_unit_lower(&self.mass_factor, n, col);
            }
            for i in 0..m {
                for j in 0..=i {
                    let (ci, cj) = (
                        &self.minv_at[n * i..n * (i + 1)],
                        &self.minv_at[n * j..n * (j + 1)],
                    );
                    let g: f64 = ci
                        .iter()
                        .zip(cj)
                        .zip(&self.mass_inv_diag)
                        .map(|((x, y), r)| x * y * r)
                        .sum();
                    self.gram[i + m * j] = g;
                    self.gram[j + m * i] = g;
                }
            }
            self.solver.factor(&self.gram, damping, tol);
            if damping > 0.0 {
                self.solver_mass.factor(&self.gram, 0.0, tol);
            }
            // Particular: Aᵀ G⁻¹ (b − A a).
            self.solver.solve(&mut self.y, tol);
            for k in 0..n {
                self.particular[k] = linalg::dot(&a[m * k..m * (k + 1)], &self.y);
            }
            // Null-space part: N (L z), L = U D^{1/2}.
            match z {
                Some(z) => {
                    for k in 0..n {
                        self.v[k] = z[k] / self.mass_inv_diag[k].sqrt();
                    }
                    linalg::unit_lower_times(&self.mass_factor, n, &self.v, &mut self.u);
                    self.project(a, ProjectInto::NullSpace, false);
                }
                None => self.null_space.iter_mut().for_each(|x| *x = 0.0),
            }
        } else {
            // M⁻¹ Aᵀ (n×m), Bᵀ = Lᵀ M⁻¹ Aᵀ, G = B Bᵀ, and A M⁻¹ Aᵀ for the projector.
            for i in 0..m {
                let col = &mut self.minv_at[n * i..n * (i + 1)];
                row_into(a, m, i, col);
                linalg::ldlt_solve(&self.mass_factor, &self.mass_inv_diag, n, col);
                linalg::lower_transpose_times(
                    &self.weight_factor,
                    n,
                    &self.minv_at[n * i..n * (i + 1)],
                    &mut self.bt[n * i..n * (i + 1)],
                );
            }
            for i in 0..m {
                for j in 0..=i {
                    let g = linalg::dot(&self.bt[n * i..n * (i + 1)], &self.bt[n * j..n * (j + 1)]);
                    self.gram[i + m * j] = g;
                    self.gram[j + m * i] = g;
                    let gm: f64 = (0..n).map(|k| a[i + m * k] * self.minv_at[k + n * j]).sum();
                    self.gram_mass[i + m * j] = gm;
                    self.gram_mass[j + m * i] = gm;
                }
            }
            self.solver.factor(&self.gram, damping, tol);
            self.solver_mass.factor(&self.gram_mass, 0.0, tol);
            // Particular: L Bᵀ G⁺ (b − A a).
            self.solver.solve(&mut self.y, tol);
            self.bt_times_y();
            linalg::lower_times(&self.weight_factor, n, &self.u, &mut self.particular);
            // Null-space part: L (z − Bᵀ G⁺ B z).
            match z {
                Some(z) => {
                    for i in 0..m {
                        self.y[i] = linalg::dot(&self.bt[n * i..n * (i + 1)], z);
                    }
                    self.solver.solve(&mut self.y, tol);
                    self.bt_times_y();
                    for (u, zk) in self.u.iter_mut().zip(z) {
                        *u = zk - *u;
                    }
                    linalg::lower_times(&self.weight_factor, n, &self.u, &mut self.null_space);
                }
                None => self.null_space.iter_mut().for_each(|x| *x = 0.0),
            }
        }
        // Torque-space secondary: N τ₀.
        match secondary {
            Secondary::Torque(t0) => {
                self.u.copy_from_slice(t0);
                self.project(a, ProjectInto::Secondary, false);
            }
            Secondary::Acceleration(w) => {
                // τ₀ = M w and M⁻¹ τ₀ = w: no solve.
                self.v.copy_from_slice(w);
                self.u.iter_mut().for_each(|x| *x = 0.0);
                for k in 0..n {
                    linalg::axpy(w[k], &mass_matrix[n * k..n * (k + 1)], &mut self.u);
                }
                self.project(a, ProjectInto::Secondary, true);
            }
            Secondary::None => self.secondary.iter_mut().for_each(|x| *x = 0.0),
        }
        for k in 0..n {
            self.qc[k] = self.particular[k] + self.null_space[k] + self.secondary[k];
            tau[k] = tau_known.map_or(0.0, |t| t[k]) + self.qc[k];
        }
        // q̈ = a + M⁻¹ Q_c and the residual A q̈ − b.
        self.qdd.copy_from_slice(&self.qc);
        linalg::ldlt_solve(&self.mass_factor, &self.mass_inv_diag, n, &mut self.qdd);
        for (x, u) in self.qdd.iter_mut().zip(&self.unconstrained) {
            *x += u;
        }
        for (r, bi) in self.residual.iter_mut().zip(b) {
            *r = -bi;
        }
        for k in 0..n {
            linalg::axpy(self.qdd[k], &a[m * k..m * (k + 1)], &mut self.residual);
        }
        match tau.iter().position(|x| !x.is_finite()) {
            None => Ok(()),
            Some(index) => Err(DynamicsError::NonFiniteResult { name: "tau", index }),
        }
    }

    /// `N u = u − Aᵀ (A M⁻¹ Aᵀ)⁺ A M⁻¹ u` into the null-space or secondary part (`u` is
    /// consumed; `v` holds `M⁻¹ u` already when `have_minv_u`). Needs the factors of the
    /// current call.
    #[inline(always)]
    fn project(&mut self, a: &[f64], into: ProjectInto, have_minv_u: bool) {
        let (n, m) = (self.n.value(), self.m.value());
        let tol = self.options.rank_tolerance;
        if !have_minv_u {
            self.v.copy_from_slice(&self.u);
            linalg::ldlt_solve(&self.mass_factor, &self.mass_inv_diag, n, &mut self.v);
        }
        self.y.iter_mut().for_each(|x| *x = 0.0);
        for k in 0..n {
            linalg::axpy(self.v[k], &a[m * k..m * (k + 1)], &mut self.y);
        }
        let undamped =
            matches!(self.options.weighting, Weighting::Mass) && self.options.damping == 0.0;
        if undamped {
            self.solver.solve(&mut self.y, tol);
        } else {
            self.solver_mass.solve(&mut self.y, tol);
        }
        let out = match into {
            ProjectInto::NullSpace => &mut self.null_space,
            ProjectInto::Secondary => &mut self.secondary,
        };
        for k in 0..n {
            out[k] = self.u[k] - linalg::dot(&a[m * k..m * (k + 1)], &self.y);
        }
    }

    /// `u = Bᵀ y`.
    #[inline(always)]
    fn bt_times_y(&mut self) {
        let n = self.n.value();
        self.u.iter_mut().for_each(|x| *x = 0.0);
        for (i, yi) in self.y.iter().enumerate() {
            linalg::axpy(*yi, &self.bt[n * i..n * (i + 1)], &mut self.u);
        }
    }

    /// The last `Q_c`.
    pub fn constraint_force(&self) -> &[f64] {
        &self.qc
    }
    /// Its particular part `L B⁺ (b − A a)` (the minimiser of `Q_cᵀ P⁻¹ Q_c`).
    pub fn particular(&self) -> &[f64] {
        &self.particular
    }
    /// Its null-space part `L (I − B⁺B) z`.
    pub fn null_space_part(&self) -> &[f64] {
        &self.null_space
    }
    /// Its projected secondary torque `N τ₀`.
    pub fn secondary_part(&self) -> &[f64] {
        &self.secondary
    }
    /// The resulting acceleration `q̈ = M⁻¹ (Q + Q_c)`.
    pub fn acceleration(&self) -> &[f64] {
        &self.qdd
    }
    /// `A q̈ − b` (zero to rounding for consistent rows without damping).
    pub fn residual(&self) -> &[f64] {
        &self.residual
    }
    /// The numerical rank of `B` at the last call.
    pub fn rank(&self) -> usize {
        self.solver.rank
    }
}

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
/// form is the [`TrackingLaw`] with `P = M` and `τ₀ = F_ni` (its
/// [`acceleration`](TrackingLaw::acceleration) is `a + M^{-1/2} B⁺ (b − A a) +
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
