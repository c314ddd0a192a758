//! The tracking law on `M`, `h`, `A`, `b` (module docs of [`super`]).

// Index loops over small matrices read as the formulas do.
#![allow(clippy::needless_range_loop)]

use super::gram::GramSolver;
use crate::linalg;
use gendyn_core::dynamics::check_input;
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
    /// (`τ₀ = M w`, as [`Posture`](super::Posture) produces; one solve fewer) and, with `check_values`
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
        self.check_run_inputs(
            mass_matrix,
            h,
            tau_known,
            a,
            b,
            z,
            secondary,
            tau,
            check_values,
        )?;
        self.factor_mass(mass_matrix, h, tau_known)?;
        // y = b − A a.
        let (n, m) = (self.n.value(), self.m.value());
        self.y.copy_from_slice(b);
        for k in 0..n {
            linalg::axpy(-self.unconstrained[k], &a[m * k..m * (k + 1)], &mut self.y);
        }
        if matches!(self.options.weighting, Weighting::Mass) {
            self.mass_weighted_parts(a, z);
        } else {
            self.general_weighted_parts(a, z);
        }
        self.apply_secondary(mass_matrix, a, secondary);
        self.finish(tau_known, a, b, tau)
    }

    /// Lengths always; values too when `check_values` (inputs from elsewhere than checked
    /// `Dynamics` and `Constraint` evaluations).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn check_run_inputs(
        &self,
        mass_matrix: &[f64],
        h: &[f64],
        tau_known: Option<&[f64]>,
        a: &[f64],
        b: &[f64],
        z: Option<&[f64]>,
        secondary: Secondary<'_>,
        tau: &[f64],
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
        Ok(())
    }

    /// `Q = τ_known − h`, the factor `M = U D Uᵀ` and the unconstrained `a = M⁻¹ Q`.
    #[inline(always)]
    fn factor_mass(
        &mut self,
        mass_matrix: &[f64],
        h: &[f64],
        tau_known: Option<&[f64]>,
    ) -> Result<(), DynamicsError> {
        let n = self.n.value();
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
        Ok(())
    }

    /// `P = M`: the particular part `Aᵀ G⁻¹ (b − A a)` (`y` holds `b − A a`) and the
    /// null-space part `N (L z)`, with `G = A M⁻¹ Aᵀ` from the factor of `M` alone.
    #[inline(always)]
    fn mass_weighted_parts(&mut self, a: &[f64], z: Option<&[f64]>) {
        let (n, m) = (self.n.value(), self.m.value());
        let (damping, tol) = (self.options.damping, self.options.rank_tolerance);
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
    }

    /// General `P = L Lᵀ`: the particular part `L Bᵀ G⁺ (b − A a)` and the null-space part
    /// `L (z − Bᵀ G⁺ B z)`, `B = A M⁻¹ L`, `G = B Bᵀ`.
    #[inline(always)]
    fn general_weighted_parts(&mut self, a: &[f64], z: Option<&[f64]>) {
        let (n, m) = (self.n.value(), self.m.value());
        let (damping, tol) = (self.options.damping, self.options.rank_tolerance);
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

    /// The torque-space secondary part `N τ₀` (`τ₀ = M w` for an acceleration, no solve).
    #[inline(always)]
    fn apply_secondary(&mut self, mass_matrix: &[f64], a: &[f64], secondary: Secondary<'_>) {
        let n = self.n.value();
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
    }

    /// `τ = τ_known + Q_c`, `q̈ = a + M⁻¹ Q_c` and the residual `A q̈ − b`; errs if `τ` is not
    /// finite.
    #[inline(always)]
    fn finish(
        &mut self,
        tau_known: Option<&[f64]>,
        a: &[f64],
        b: &[f64],
        tau: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let (n, m) = (self.n.value(), self.m.value());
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
