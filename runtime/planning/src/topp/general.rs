//! TOPP for general systems (docs/theory.md §5, McCarthy & Bobrow's eqs. 7–11): `p` actuators through an
//! actuation matrix `B(q)`, `m` constraint rows with internal forces `λ` (the rows' `A(q)`
//! from the constraints machinery), so that along the path
//! `B̄ τ + Āᵀ λ = a s̈ + b ṡ² + c` with `τ⁻ ≤ τ ≤ τ⁺`, `λ⁻ ≤ λ ≤ λ⁺`. Each stage is then a real
//! LP over `(τ, λ, s̈, ṡ²)`, solved with [`crate::lp::LpSolver`] (vertex optima, which the
//! saturation count of Theorem 4 needs), behind the same [`Stages`] interface the closed form
//! serves — reachability and integration are not written twice.

use super::stages::Stages;
use super::{velocity_cap_sq, Discretisation, PathTable, ToppLimits, X_MAX};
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
            Actuation::Matrix { actuators, .. } => actuators,
        }
    }

    /// Number of internal forces.
    pub fn forces(&self) -> usize {
        self.internal.as_ref().map_or(0, |f| f.constraint.rows())
    }

    /// Tabulate `B̄` and `Āᵀ` at the table's points (into `table.actuation`, `table.forces`).
    pub(crate) fn tabulate(
        &mut self,
        robot: &dyn Dynamics,
        table: &mut PathTable,
    ) -> Result<(), DynamicsError> {
        let n = robot.nv();
        let points = table.s.len();
        let p = self.actuators(n);
        table.p = p;
        // B = I stays implicit (an empty table), as for the closed form.
        table.actuation = match self.actuation {
            Actuation::Identity => Vec::new(),
            Actuation::Matrix { .. } => vec![0.0; points * n * p],
        };
        let explicit = !table.actuation.is_empty();
        for i in (0..points).filter(|_| explicit) {
            let q = &table.q[i * n..(i + 1) * n];
            let out = &mut table.actuation[i * n * p..(i + 1) * n * p];
            if let Actuation::Matrix { matrix, .. } = &self.actuation {
                matrix(q, out);
            }
            if let Some(k) = out.iter().position(|v| !v.is_finite()) {
                return Err(DynamicsError::NonFiniteResult {
                    name: "actuation matrix B(q)",
                    index: k,
                });
            }
        }
        let Some(internal) = &mut self.internal else {
            table.m = 0;
            table.forces.clear();
            return Ok(());
        };
        let c = &mut *internal.constraint;
        if c.nv() != n {
            return Err(DynamicsError::Dimension {
                name: "constraint coordinates",
                got: c.nv(),
                expected: n,
            });
        }
        let m = c.rows();
        table.m = m;
        table.forces = vec![0.0; points * n * m];
        let mut buf = ConstraintBuffers::new(c);
        for i in 0..points {
            let r = i * n..(i + 1) * n;
            let state =
                ConstraintState::new(&table.q[r.clone()], &table.dq[r], 0.0, internal.params);
            c.evaluate(&state, &mut buf.terms())?;
            // Āᵀ, n × m column-major: column k is row k of A (m × n column-major).
            let out = &mut table.forces[i * n * m..(i + 1) * n * m];
            for k in 0..m {
                for j in 0..n {
                    out[j + n * k] = buf.a[k + m * j];
                }
            }
        }
        Ok(())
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
        let (copies, count) = self.copies(i);
        let per_copy = p + m + if acc.is_some() { n } else { 0 };
        let vars = count * per_copy + 2 + usize::from(next.is_some());
        let rows = count * n * if acc.is_some() { 2 } else { 1 } + usize::from(next.is_some());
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
                for l in 0..m {
                    r[base + p + l] = frc[j + n * l];
                }
                r[u] = -(pt.a[j] + h * pt.b[j]);
                r[x] = -pt.b[j];
                self.f[row] = pt.c[j];
                row += 1;
            }
            for l in 0..p {
                self.lo[base + l] = self.limits.torque.lower[l];
                self.hi[base + l] = self.limits.torque.upper[l];
            }
            if let Some(b) = internal {
                for l in 0..m {
                    self.lo[base + p + l] = b.lower[l];
                    self.hi[base + p + l] = b.upper[l];
                }
            }
            if let Some(acc) = acc {
                for j in 0..n {
                    let z = base + p + m + j;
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
        let cap = velocity_cap_sq(pt.dq, &self.limits.velocity).min(X_MAX);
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
        let near = |a: f64, b: Option<f64>| {
            b.is_none_or(|b| (a - b).abs() <= rel * a.abs().max(b.abs()).max(1.0))
        };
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
        let y = self.lp[self.last].solution();
        let at = |j: usize| {
            let (v, lo, hi) = (y[j], self.lo[j], self.hi[j]);
            (lo.is_finite() && (v - lo).abs() <= rel * lo.abs().max(1.0))
                || (hi.is_finite() && (v - hi).abs() <= rel * hi.abs().max(1.0))
        };
        Some(Saturation {
            tau: y[..p].to_vec(),
            lambda: y[p..p + m].to_vec(),
            actuators: (0..p).filter(|&l| at(l)).collect(),
            forces: (0..m).filter(|&l| at(p + l)).collect(),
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
    /// Which `s̈` extreme the profile takes there.
    pub arc: Arc,
}

impl Saturation {
    /// Number of actuator and internal-force bounds active (Theorem 4 counts these).
    pub fn count(&self) -> usize {
        self.actuators.len() + self.forces.len()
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
        "no actuator torques and internal forces within their bounds hold the robot on the \
         path there, even at rest"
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
