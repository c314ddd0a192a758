//! TOPP for general systems (docs/theory.md §5, McCarthy & Bobrow's eqs. 7–11): `p` actuators through an
//! actuation matrix `B(q)`, `m` constraint rows with internal forces `λ` (the rows' `A(q)`
//! from the constraints machinery), so that along the path
//! `B̄ τ + Āᵀ λ = a s̈ + b ṡ² + c` with `τ⁻ ≤ τ ≤ τ⁺`, `λ⁻ ≤ λ ≤ λ⁺`. Each stage is then a real
//! LP over `(τ, λ, s̈, ṡ²)`, solved with [`crate::lp::LpSolver`] (vertex optima, which the
//! saturation count of Theorem 4 needs), behind the same [`Stages`] interface the closed form
//! serves — reachability and integration are not written twice.

use super::stages::Stages;
use super::{check_bounds, velocity_cap_sq, Discretisation, PathTable, ToppError, ToppLimits};
use crate::lp::{LpSolver, LpStatus};
use gendyn_core::constraint::{Constraint, ConstraintBuffers, ConstraintState};
use gendyn_core::dynamics::Dynamics;
use gendyn_core::error::DynamicsError;

/// How the actuators act on the coordinates: `Q = B(q) τ`.
pub enum Actuation<'a> {
    /// One actuator per coordinate (`B = I`).
    Identity,
    /// `matrix(q, b)` fills `B(q)`, `n × actuators`, column-major.
    Matrix {
        /// Number of actuators `p`.
        actuators: usize,
        /// `B(q)`.
        matrix: &'a dyn Fn(&[f64], &mut [f64]),
    },
    /// A constant `B`, `n × actuators`, column-major: a floating base's rows zero and one
    /// column per motor ([`gendyn_core::Model::actuation_matrix`]).
    Constant {
        /// Number of actuators `p`.
        actuators: usize,
        /// `B`.
        matrix: &'a [f64],
    },
}

/// Constraint rows whose forces `Aᵀ λ` act on the robot along the path (closed chains,
/// contacts): `A(q)` is taken from `constraint` at `q = γ(s)` (holonomic rows: `J = ∂Φ/∂q`).
/// Their bounds are [`ToppLimits::internal`].
pub struct InternalForces<'a> {
    /// The rows.
    pub constraint: &'a mut dyn Constraint,
    /// Its parameters.
    pub params: &'a [f64],
}

/// A general system: actuation and optional internal forces.
pub struct GeneralSystem<'a> {
    /// `B(q)`.
    pub actuation: Actuation<'a>,
    /// Constraint forces, if any.
    pub internal: Option<InternalForces<'a>>,
}

impl<'a> GeneralSystem<'a> {
    /// Every joint actuated (`B = I`), no internal forces: the fully actuated problem of
    /// [`solve`](super::solve), through the stage LP.
    pub fn fully_actuated() -> Self {
        GeneralSystem {
            actuation: Actuation::Identity,
            internal: None,
        }
    }

    /// Every joint actuated (`B = I`) and the forces of `constraint`'s rows acting.
    pub fn with_forces(constraint: &'a mut dyn Constraint, params: &'a [f64]) -> Self {
        GeneralSystem {
            actuation: Actuation::Identity,
            internal: Some(InternalForces { constraint, params }),
        }
    }

    /// Number of actuators for `n` coordinates.
    pub fn actuators(&self, n: usize) -> usize {
        match self.actuation {
            Actuation::Identity => n,
            Actuation::Matrix { actuators, .. } | Actuation::Constant { actuators, .. } => {
                actuators
            }
        }
    }

    /// Number of internal forces.
    pub fn forces(&self) -> usize {
        self.internal.as_ref().map_or(0, |f| f.constraint.rows())
    }

    /// Check the system against the robot: `B`'s size, the constraint's coordinates.
    fn check(&self, robot: &dyn Dynamics) -> Result<(), DynamicsError> {
        let (n, nq) = (robot.nv(), robot.nq());
        if let Actuation::Constant { actuators, matrix } = self.actuation {
            if matrix.len() != n * actuators {
                return Err(DynamicsError::Dimension {
                    name: "actuation matrix B (n × p)",
                    got: matrix.len(),
                    expected: n * actuators,
                });
            }
        }
        if let Some(internal) = &self.internal {
            let c = &*internal.constraint;
            if c.nv() != n || c.nq() != nq {
                return Err(DynamicsError::Dimension {
                    name: "constraint coordinates (nv, then nq)",
                    got: if c.nv() != n { c.nv() } else { c.nq() },
                    expected: if c.nv() != n { n } else { nq },
                });
            }
        }
        Ok(())
    }

    /// `B(q)` into `act` (`n × p`, column-major; left alone for `B = I` when `act` is
    /// empty) and `Aᵀ(q)` into `forces` (`n × m`) at `(q, q̇)`.
    fn matrices_at(
        &mut self,
        q: &[f64],
        dq: &[f64],
        act: &mut [f64],
        forces: &mut [f64],
        buf: Option<&mut ConstraintBuffers>,
    ) -> Result<(), DynamicsError> {
        let n = dq.len();
        match &self.actuation {
            Actuation::Matrix { matrix, .. } => matrix(q, act),
            Actuation::Constant { matrix, .. } => act.copy_from_slice(matrix),
            Actuation::Identity => {
                for (k, v) in act.iter_mut().enumerate() {
                    *v = if k % (n + 1) == 0 { 1.0 } else { 0.0 };
                }
            }
        }
        if let Some(k) = act.iter().position(|v| !v.is_finite()) {
            return Err(DynamicsError::NonFiniteResult {
                name: "actuation matrix B(q)",
                index: k,
            });
        }
        if let (Some(internal), Some(buf)) = (&mut self.internal, buf) {
            let m = internal.constraint.rows();
            let state = ConstraintState::new(q, dq, 0.0, internal.params);
            internal.constraint.evaluate(&state, &mut buf.terms())?;
            // Aᵀ, n × m column-major: column k is row k of A (m × n column-major).
            for k in 0..m {
                for j in 0..n {
                    forces[j + n * k] = buf.a[k + m * j];
                }
            }
        }
        Ok(())
    }

    /// Tabulate `B̄` and `Āᵀ` at the table's points (into `table.actuation`, `table.forces`).
    pub(crate) fn tabulate(
        &mut self,
        robot: &dyn Dynamics,
        table: &mut PathTable,
    ) -> Result<(), DynamicsError> {
        self.check(robot)?;
        let (n, nq) = (robot.nv(), robot.nq());
        let points = table.s.len();
        let (p, m) = (self.actuators(n), self.forces());
        (table.p, table.m) = (p, m);
        // B = I stays implicit (an empty table), as for the closed form.
        let explicit = !matches!(self.actuation, Actuation::Identity);
        table.actuation = vec![0.0; if explicit { points * n * p } else { 0 }];
        table.forces = vec![0.0; points * n * m];
        let mut buf = self
            .internal
            .as_ref()
            .map(|f| ConstraintBuffers::new(&*f.constraint));
        for i in 0..points {
            let act = if explicit {
                &mut table.actuation[i * n * p..(i + 1) * n * p]
            } else {
                &mut []
            };
            self.matrices_at(
                &table.q[i * nq..(i + 1) * nq],
                &table.dq[i * n..(i + 1) * n],
                act,
                &mut table.forces[i * n * m..(i + 1) * n * m],
                buf.as_mut(),
            )?;
        }
        Ok(())
    }
}

/// `a` and `b` agree within `rel` of the larger (or of 1): the rule for "the profile takes
/// this extreme `s̈`" in the saturation reports.
pub(crate) fn near(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1.0)
}

/// `v` sits at its finite lower or upper bound within `rel` of the bound's size (or of 1):
/// the saturation reports' rule for an active bound.
pub(crate) fn at_bound(v: f64, lo: f64, hi: f64, rel: f64) -> bool {
    (lo.is_finite() && (v - lo).abs() <= rel * lo.abs().max(1.0))
        || (hi.is_finite() && (v - hi).abs() <= rel * hi.abs().max(1.0))
}

/// How far the motion `(q, q̇, q̈)` of `robot` is from what `system` can produce within
/// `limits`: the smallest `t ≥ 0` such that some actuator torques and internal forces with
/// `B τ + Aᵀ λ = M q̈ + h` (the robot's inverse dynamics) keep every torque, internal-force
/// and inequality bound widened by `t` (in the bounds' units: N·m, N). `0` means the motion
/// is realisable within the bounds — the check of a time-optimal motion between its grid
/// points (resampled at a rate). `+∞` when no torques and forces give the motion at all (a
/// force neither the actuators nor the constraint rows can exert). One small LP; velocity
/// and acceleration bounds are not part of it. Errs on sizes that do not match.
pub fn bound_violation(
    robot: &mut dyn Dynamics,
    system: &mut GeneralSystem<'_>,
    limits: &ToppLimits,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> Result<f64, ToppError> {
    system.check(robot)?;
    let n = robot.nv();
    let (p, m) = (system.actuators(n), system.forces());
    let mut act = vec![0.0; n * p];
    let mut forces = vec![0.0; n * m];
    let mut buf = system
        .internal
        .as_ref()
        .map(|f| ConstraintBuffers::new(&*f.constraint));
    system.matrices_at(q, qd, &mut act, &mut forces, buf.as_mut())?;
    let mut rhs = vec![0.0; n];
    robot.inverse_dynamics(q, qd, qdd, &mut rhs)?;
    // Widened bounds: one row per finite bound side, `y_l ∓ t ± σ = bound`, and per
    // inequality `G y − t + σ = g`.
    let mut sides: Vec<(usize, f64, f64)> = Vec::new(); // (variable, sign, bound)
    let mut push = |j: usize, lo: f64, hi: f64| {
        if hi.is_finite() {
            sides.push((j, 1.0, hi));
        }
        if lo.is_finite() {
            sides.push((j, -1.0, lo));
        }
    };
    check_bounds("actuator torque", &limits.torque, p, false)?;
    for l in 0..p {
        push(l, limits.torque.lower[l], limits.torque.upper[l]);
    }
    if let Some(b) = &limits.internal {
        check_bounds("internal-force", b, m, false)?;
        for l in 0..m {
            push(p + l, b.lower[l], b.upper[l]);
        }
    }
    let ineq = limits.inequalities.as_ref();
    if let Some(g) = ineq {
        g.check_for(p, m)?;
    }
    let r_ineq = ineq.map_or(0, |g| g.rows());
    let slacks = sides.len() + r_ineq;
    let t = p + m;
    let vars = p + m + 1 + slacks;
    let rows = n + slacks;
    let mut e = vec![0.0; rows * vars];
    let mut f = vec![0.0; rows];
    let (mut lo, hi) = (vec![f64::NEG_INFINITY; vars], vec![f64::INFINITY; vars]);
    lo[t] = 0.0;
    for j in 0..n {
        let r = &mut e[j * vars..(j + 1) * vars];
        for l in 0..p {
            r[l] = act[j + n * l];
        }
        for l in 0..m {
            r[p + l] = forces[j + n * l];
        }
        f[j] = rhs[j];
    }
    for (k, &(var, sign, bound)) in sides.iter().enumerate() {
        // sign = +1: y ≤ hi + t ⇔ y − t + σ = hi; sign = −1: y ≥ lo − t ⇔ −y − t + σ = −lo.
        let row = n + k;
        let r = &mut e[row * vars..(row + 1) * vars];
        r[var] = sign;
        r[t] = -1.0;
        r[t + 1 + k] = 1.0;
        lo[t + 1 + k] = 0.0;
        f[row] = sign * bound;
    }
    if let Some(g) = ineq {
        for k in 0..r_ineq {
            let row = n + sides.len() + k;
            let r = &mut e[row * vars..(row + 1) * vars];
            r[..p + m].copy_from_slice(&g.matrix[k * (p + m)..(k + 1) * (p + m)]);
            r[t] = -1.0;
            r[t + 1 + sides.len() + k] = 1.0;
            lo[t + 1 + sides.len() + k] = 0.0;
            f[row] = g.bound[k];
        }
    }
    let mut c = vec![0.0; vars];
    c[t] = -1.0;
    let mut lp = LpSolver::new();
    match lp.maximize(&e, &f, &lo, &hi, &c) {
        LpStatus::Optimal => Ok(lp.solution()[t]),
        // No torques and forces at all give this motion (it needs a force neither the
        // actuators nor the constraint rows can exert): infinitely far from admissible.
        LpStatus::Infeasible => Ok(f64::INFINITY),
        status => Err(ToppError::Options {
            name: "bound_violation",
            reason: format!("the LP ended with {status:?}"),
        }),
    }
}

/// The internal forces in the coordinates of their inequalities' slacks, for the stage LP
/// when every row of `G [τ; λ] ≤ g` is on `λ` alone, `G_λ` (r × m) has full column rank and
/// `λ` has no other bound (a contact set's friction cones): `σ = g − G_λ λ ≥ 0` determines
/// `λ = λ₀ − G_λ⁺ σ` (`λ₀ = G_λ⁺ g`), subject to the `r − m` rows `Nᵀ σ = Nᵀ g` that keep
/// `g − σ` in the range of `G_λ` (`N` spans the null space of `G_λᵀ`). The stage LP then has
/// `σ` as variables with plain bounds `σ ≥ 0` — `r` variables and `r − m` rows in place of
/// `m + r` variables and `r` rows — and an active cone face is still a variable at a bound.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct FaceCoordinates {
    /// Number of inequalities `r`.
    pub rows: usize,
    /// `G_λ⁺`, row-major `m × r`.
    pinv: Vec<f64>,
    /// `λ₀ = G_λ⁺ g`.
    lambda0: Vec<f64>,
    /// `Nᵀ`, row-major `(r − m) × r`, and `Nᵀ g`.
    null: Vec<f64>,
    null_rhs: Vec<f64>,
    /// Per point: `−Āᵀ G_λ⁺` (`n × r`, column-major) and `Āᵀ λ₀` (`n`).
    forces: Vec<f64>,
    shift: Vec<f64>,
}

impl FaceCoordinates {
    /// The face coordinates of `table`'s internal forces under `limits`, when they apply.
    pub fn new(table: &PathTable, limits: &ToppLimits) -> Option<Self> {
        let (n, p, m) = (table.n, table.p, table.m);
        let g = limits.inequalities.as_ref()?;
        let r = g.rows();
        if m == 0 || r < m || g.columns != p + m {
            return None;
        }
        let free = limits.internal.as_ref().is_none_or(|b| {
            b.lower.iter().all(|v| *v == f64::NEG_INFINITY)
                && b.upper.iter().all(|v| *v == f64::INFINITY)
        });
        let on_forces_only = (0..r).all(|k| {
            g.matrix[k * (p + m)..k * (p + m) + p]
                .iter()
                .all(|v| *v == 0.0)
        });
        if !free || !on_forces_only {
            return None;
        }
        let gl = nalgebra::DMatrix::from_fn(r, m, |k, l| g.matrix[k * (p + m) + p + l]);
        let gram = gl.transpose() * &gl;
        let eig = gram.clone().symmetric_eigen();
        let (lo, hi) = eig
            .eigenvalues
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(*v), b.max(*v)));
        if lo.is_nan() || lo <= 1e-10 * hi {
            return None;
        }
        let pinv = gram.cholesky()?.solve(&gl.transpose()); // m × r
        let projector = nalgebra::DMatrix::identity(r, r) - &gl * &pinv;
        let peig = projector.symmetric_eigen();
        let keep: Vec<usize> = (0..r).filter(|&k| peig.eigenvalues[k] > 0.5).collect();
        if keep.len() != r - m {
            return None;
        }
        let gv = nalgebra::DVector::from_column_slice(&g.bound);
        let lambda0 = &pinv * &gv;
        let mut null = Vec::with_capacity((r - m) * r);
        let mut null_rhs = Vec::with_capacity(r - m);
        for &k in &keep {
            let v = peig.eigenvectors.column(k);
            null.extend(v.iter());
            null_rhs.push(v.dot(&gv));
        }
        let points = table.s.len();
        let mut forces = vec![0.0; points * n * r];
        let mut shift = vec![0.0; points * n];
        for i in 0..points {
            let at = &table.forces[i * n * m..(i + 1) * n * m];
            for j in 0..n {
                for k in 0..r {
                    forces[i * n * r + j + n * k] =
                        -(0..m).map(|l| at[j + n * l] * pinv[(l, k)]).sum::<f64>();
                }
                shift[i * n + j] = (0..m).map(|l| at[j + n * l] * lambda0[l]).sum();
            }
        }
        Some(FaceCoordinates {
            rows: r,
            pinv: (0..m * r).map(|e| pinv[(e / r, e % r)]).collect(),
            lambda0: lambda0.iter().copied().collect(),
            null,
            null_rhs,
            forces,
            shift,
        })
    }

    /// `λ = λ₀ − G_λ⁺ σ`.
    fn lambda(&self, sigma: &[f64]) -> Vec<f64> {
        let r = self.rows;
        self.lambda0
            .iter()
            .enumerate()
            .map(|(l, l0)| l0 - (0..r).map(|k| self.pinv[l * r + k] * sigma[k]).sum::<f64>())
            .collect()
    }
}

/// The LP-backed stages.
pub(crate) struct LpStages<'a> {
    table: &'a PathTable,
    limits: &'a ToppLimits,
    discretisation: Discretisation,
    /// One solver per goal, each warm-started from its own last basis (consecutive stages
    /// are close, so few pivots remain).
    lp: [LpSolver; 5],
    /// The solver of the last solve.
    last: usize,
    e: Vec<f64>,
    f: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    c: Vec<f64>,
    /// Index of `u`, `x` among the variables of the last LP built.
    u: usize,
    x: usize,
    /// LPs solved (for the speed report).
    pub solves: usize,
}

/// What to optimise.
#[derive(Clone, Copy)]
enum Goal {
    MaxX,
    MinX,
    MaxU,
    MinU,
    /// `s̈` fixed too: any vertex of what remains.
    Vertex(f64),
}

impl<'a> LpStages<'a> {
    pub fn new(table: &'a PathTable, limits: &'a ToppLimits, d: Discretisation) -> Self {
        LpStages {
            table,
            limits,
            discretisation: d,
            lp: std::array::from_fn(|_| {
                let mut s = LpSolver::new();
                s.set_warm_start(true);
                s
            }),
            last: 0,
            e: Vec::new(),
            f: Vec::new(),
            lo: Vec::new(),
            hi: Vec::new(),
            c: Vec::new(),
            u: 0,
            x: 0,
            solves: 0,
        }
    }

    /// The points whose bounds stage `i` enforces, with their shift `h` (`p = a + h b`).
    fn copies(&self, i: usize) -> ([(usize, f64); 2], usize) {
        let last = self.table.stages();
        if i < last && self.discretisation == Discretisation::Interpolation {
            let two_delta = 2.0 * (self.table.s[i + 1] - self.table.s[i]);
            ([(i, 0.0), (i + 1, two_delta)], 2)
        } else {
            ([(i, 0.0), (i, 0.0)], 1)
        }
    }

    /// Build the LP of stage `i` (with `x` fixed if given, the move if given) and solve it.
    fn solve(
        &mut self,
        i: usize,
        x_fixed: Option<f64>,
        next: Option<(f64, f64)>,
        goal: Goal,
    ) -> Option<f64> {
        let t = self.table;
        let (n, p, m) = (t.n, t.p, t.m);
        let acc = self.limits.acceleration.as_ref();
        let ineq = self.limits.inequalities.as_ref();
        let r_ineq = ineq.map_or(0, |g| g.rows());
        let faces = t.faces.as_ref();
        let (copies, count) = self.copies(i);
        // Per copy: τ, then λ and the inequalities' slacks σ ≥ 0 (or σ alone in face
        // coordinates), then the accelerations.
        let force_vars = faces.map_or(m + r_ineq, |fc| fc.rows);
        let force_rows = faces.map_or(r_ineq, |fc| fc.rows - m);
        let per_copy = p + force_vars + if acc.is_some() { n } else { 0 };
        let vars = count * per_copy + 2 + usize::from(next.is_some());
        let rows = count * (n * if acc.is_some() { 2 } else { 1 } + force_rows)
            + usize::from(next.is_some());
        let (u, x) = (count * per_copy, count * per_copy + 1);
        self.u = u;
        self.x = x;
        self.e.clear();
        self.e.resize(rows * vars, 0.0);
        self.f.clear();
        self.f.resize(rows, 0.0);
        self.lo.clear();
        self.lo.resize(vars, f64::NEG_INFINITY);
        self.hi.clear();
        self.hi.resize(vars, f64::INFINITY);
        self.c.clear();
        self.c.resize(vars, 0.0);
        let internal = self.limits.internal.as_ref();
        let mut row = 0;
        for (c, &(k, h)) in copies.iter().take(count).enumerate() {
            let base = c * per_copy;
            let pt = t.point(k);
            // An empty actuation table is B = I (the closed-form table).
            let act = t.actuation.get(k * n * p..(k + 1) * n * p).unwrap_or(&[]);
            let frc = &t.forces[k * n * m..(k + 1) * n * m];
            for j in 0..n {
                let r = &mut self.e[row * vars..(row + 1) * vars];
                if act.is_empty() {
                    r[base + j] = 1.0;
                } else {
                    for l in 0..p {
                        r[base + l] = act[j + n * l];
                    }
                }
                self.f[row] = pt.c[j];
                match faces {
                    Some(fc) => {
                        let fr = &fc.forces[k * n * fc.rows..(k + 1) * n * fc.rows];
                        for l in 0..fc.rows {
                            r[base + p + l] = fr[j + n * l];
                        }
                        self.f[row] -= fc.shift[k * n + j];
                    }
                    None => {
                        for l in 0..m {
                            r[base + p + l] = frc[j + n * l];
                        }
                    }
                }
                r[u] = -(pt.a[j] + h * pt.b[j]);
                r[x] = -pt.b[j];
                row += 1;
            }
            for l in 0..p {
                self.lo[base + l] = self.limits.torque.lower[l];
                self.hi[base + l] = self.limits.torque.upper[l];
            }
            match (faces, ineq) {
                (Some(fc), _) => {
                    // Nᵀ σ = Nᵀ g, σ ≥ 0.
                    let r_f = fc.rows;
                    for q in 0..r_f - m {
                        let r = &mut self.e[row * vars..(row + 1) * vars];
                        r[base + p..base + p + r_f]
                            .copy_from_slice(&fc.null[q * r_f..(q + 1) * r_f]);
                        self.f[row] = fc.null_rhs[q];
                        row += 1;
                    }
                    for l in 0..r_f {
                        self.lo[base + p + l] = 0.0;
                    }
                }
                (None, g) => {
                    if let Some(b) = internal {
                        for l in 0..m {
                            self.lo[base + p + l] = b.lower[l];
                            self.hi[base + p + l] = b.upper[l];
                        }
                    }
                    if let Some(g) = g {
                        // G [τ; λ] + σ = g, σ ≥ 0.
                        for k in 0..r_ineq {
                            let r = &mut self.e[row * vars..(row + 1) * vars];
                            r[base..base + p + m]
                                .copy_from_slice(&g.matrix[k * (p + m)..(k + 1) * (p + m)]);
                            r[base + p + m + k] = 1.0;
                            self.lo[base + p + m + k] = 0.0;
                            self.f[row] = g.bound[k];
                            row += 1;
                        }
                    }
                }
            }
            if let Some(acc) = acc {
                for j in 0..n {
                    let z = base + p + force_vars + j;
                    let r = &mut self.e[row * vars..(row + 1) * vars];
                    r[z] = 1.0;
                    r[u] = -(pt.dq[j] + h * pt.ddq[j]);
                    r[x] = -pt.ddq[j];
                    self.lo[z] = acc.lower[j];
                    self.hi[z] = acc.upper[j];
                    row += 1;
                }
            }
        }
        let pt = t.point(i);
        let cap = velocity_cap_sq(pt.dq, &self.limits.velocity).min(pt.x_max);
        (self.lo[x], self.hi[x]) = match x_fixed {
            Some(v) => (v, v),
            None => (0.0, cap),
        };
        if let Some((klo, khi)) = next {
            let w = x + 1;
            let two_delta = 2.0 * (t.s[i + 1] - t.s[i]);
            let r = &mut self.e[row * vars..(row + 1) * vars];
            r[w] = 1.0;
            r[x] = -1.0;
            r[u] = -two_delta;
            (self.lo[w], self.hi[w]) = (klo, khi);
        }
        let (target, sign) = match goal {
            Goal::MaxX => (x, 1.0),
            Goal::MinX => (x, -1.0),
            Goal::MaxU => (u, 1.0),
            Goal::MinU => (u, -1.0),
            Goal::Vertex(v) => {
                (self.lo[u], self.hi[u]) = (v, v);
                (u, 0.0)
            }
        };
        self.c[target] = sign;
        self.solves += 1;
        let k = match goal {
            Goal::MaxX => 0,
            Goal::MinX => 1,
            Goal::MaxU => 2,
            Goal::MinU => 3,
            Goal::Vertex(_) => 4,
        };
        self.last = k;
        let lp = &mut self.lp[k];
        match lp.maximize(&self.e, &self.f, &self.lo, &self.hi, &self.c) {
            LpStatus::Optimal => Some(lp.solution()[target]),
            // An unbounded s̈ (no inertia along the path and no bound on it) is clipped by
            // the caller's next set; report it as a large value.
            LpStatus::Unbounded => Some(sign * f64::INFINITY),
            LpStatus::Infeasible | LpStatus::IterationLimit => None,
        }
    }

    /// At grid point `i` with `(s̈, ṡ²) = (u, x)`: the actuator torques and internal forces
    /// at a vertex of the point's LP — that of max `s̈` (or min) when `u` is that extreme
    /// within `rel`, else (`s̈` strictly inside: a velocity- or reachability-limited arc) a
    /// vertex with `s̈` fixed, which is the rule for choosing among non-unique `(τ, λ)` — and
    /// which of them are at a bound within `rel` of its size.
    /// `u = None` (the last grid point, where no stage starts) takes the minimum `s̈`.
    pub fn saturation(&mut self, i: usize, u: Option<f64>, x: f64, rel: f64) -> Option<Saturation> {
        let d = self.discretisation;
        self.discretisation = Discretisation::Collocation;
        let near = |a: f64, b: Option<f64>| b.is_none_or(|b| near(a, b, rel));
        let mut arc = Arc::Interior;
        let mut found = false;
        let goals = [
            (Goal::MaxU, Arc::Accelerating),
            (Goal::MinU, Arc::Decelerating),
        ];
        for (goal, kind) in goals.into_iter().skip(usize::from(u.is_none())) {
            if self
                .solve(i, Some(x), None, goal)
                .is_some_and(|v| near(v, u))
            {
                arc = kind;
                found = true;
                break;
            }
        }
        if !found
            && self
                .solve(i, Some(x), None, Goal::Vertex(u.unwrap_or(0.0)))
                .is_none()
        {
            self.discretisation = d;
            return None;
        }
        self.discretisation = d;
        let (p, m) = (self.table.p, self.table.m);
        let r_ineq = self.limits.inequalities.as_ref().map_or(0, |g| g.rows());
        let y = self.lp[self.last].solution();
        let at = |j: usize| at_bound(y[j], self.lo[j], self.hi[j], rel);
        if let Some(fc) = &self.table.faces {
            return Some(Saturation {
                tau: y[..p].to_vec(),
                lambda: fc.lambda(&y[p..p + fc.rows]),
                actuators: (0..p).filter(|&l| at(l)).collect(),
                forces: Vec::new(),
                faces: (0..fc.rows).filter(|&k| at(p + k)).collect(),
                arc,
            });
        }
        Some(Saturation {
            tau: y[..p].to_vec(),
            lambda: y[p..p + m].to_vec(),
            actuators: (0..p).filter(|&l| at(l)).collect(),
            forces: (0..m).filter(|&l| at(p + l)).collect(),
            faces: (0..r_ineq).filter(|&k| at(p + m + k)).collect(),
            arc,
        })
    }
}

/// Which extreme of `s̈` the profile takes at a grid point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Arc {
    /// Maximum `s̈` (an acceleration arc of the bang-bang control).
    Accelerating,
    /// Minimum `s̈` (a deceleration arc).
    Decelerating,
    /// Neither (velocity-limited, or limited by the next controllable set).
    Interior,
}

/// The actuator torques and internal forces at a grid point and the bounds they are at.
#[derive(Clone, Debug, PartialEq)]
pub struct Saturation {
    /// Actuator torques `τ` (p).
    pub tau: Vec<f64>,
    /// Internal forces `λ` (m).
    pub lambda: Vec<f64>,
    /// Actuators at a bound.
    pub actuators: Vec<usize>,
    /// Internal forces at a bound.
    pub forces: Vec<usize>,
    /// Rows of [`super::ToppLimits::inequalities`] holding with equality (active cone
    /// faces).
    pub faces: Vec<usize>,
    /// Which `s̈` extreme the profile takes there.
    pub arc: Arc,
}

impl Saturation {
    /// Number of actuator, internal-force and inequality bounds active (Theorem 4 counts
    /// these: each is a variable of the stage LP at a bound, an inequality's slack at 0).
    pub fn count(&self) -> usize {
        self.actuators.len() + self.forces.len() + self.faces.len()
    }
}

impl Stages for LpStages<'_> {
    fn max_x(&mut self, i: usize, next: Option<(f64, f64)>) -> Option<f64> {
        self.solve(i, None, next, Goal::MaxX)
    }
    fn min_x(&mut self, i: usize, next: Option<(f64, f64)>) -> Option<f64> {
        self.solve(i, None, next, Goal::MinX)
    }
    fn u_interval(&mut self, i: usize, x: f64, next: Option<(f64, f64)>) -> (f64, f64) {
        match (
            self.solve(i, Some(x), next, Goal::MinU),
            self.solve(i, Some(x), next, Goal::MaxU),
        ) {
            (Some(lo), Some(hi)) => (lo, hi),
            _ => (f64::INFINITY, f64::NEG_INFINITY),
        }
    }
    fn u_max(&mut self, i: usize, x: f64, next: Option<(f64, f64)>) -> Option<f64> {
        self.solve(i, Some(x), next, Goal::MaxU)
    }
    fn why_infeasible(&mut self, _i: usize) -> String {
        "no actuator torques and internal forces within their bounds (and inequalities) hold \
         the robot on the path there, even at rest"
            .into()
    }
    fn binding(&mut self, _i: usize, _x: f64, _next: Option<(f64, f64)>) -> String {
        "the stage LP has no solution at the speed reached".into()
    }
}

/// Kutzbach–Grübler mobility of a mechanism with `bodies` bodies (ground included) and
/// joints of `freedoms[k]` degrees of freedom each: `d = 6 (N − 1 − M) + Σ fᵢ` in space,
/// `3 (N − 1 − M) + Σ fᵢ` in the plane.
pub fn kutzbach_grubler(bodies: usize, freedoms: &[usize], planar: bool) -> i64 {
    let per_body = if planar { 3 } else { 6 };
    per_body * (bodies as i64 - 1 - freedoms.len() as i64) + freedoms.iter().sum::<usize>() as i64
}

/// Theorem 4's corollary: at least `L = p + k + 1 − d` actuators or internal forces are at a
/// bound, with `k` nonholonomic constraints and mobility `d` ([`kutzbach_grubler`]).
pub fn saturation_bound(actuators: usize, nonholonomic: usize, mobility: i64) -> i64 {
    actuators as i64 + nonholonomic as i64 + 1 - mobility
}
