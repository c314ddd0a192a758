//! Geometric paths `γ(s)` in joint space with `γ′(s)`, `γ″(s)` (docs/theory.md §5): C² cubic
//! splines through waypoints (end conditions not-a-knot — scipy's `CubicSpline` default and
//! so toppra's `SplineInterpolator` — natural, or clamped), straight segments, and the
//! [`Path`] trait for users' own paths.

// Index loops over waypoints and coordinates read as the formulas do.
#![allow(clippy::needless_range_loop)]

/// Why a path could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PathError {
    /// Knots must be finite and strictly increasing, one per waypoint.
    #[error("path knots: {0}")]
    Knots(String),
    /// Waypoints must all have the same, non-zero length and be finite.
    #[error("path waypoints: {0}")]
    Waypoints(String),
    /// The path has no value at `s` (a [`ConstrainedPath`] whose projection onto the
    /// constraints fails there).
    #[error("path at s = {s:.6}: {reason}")]
    Evaluation {
        /// The parameter.
        s: f64,
        /// Why.
        reason: String,
    },
}

/// A path in joint space, parameterised by `s` on [`Path::domain`].
pub trait Path {
    /// Number of coordinates.
    fn dof(&self) -> usize;
    /// The parameter interval `[s₀, s₁]`.
    fn domain(&self) -> (f64, f64);
    /// `γ(s)`, `γ′(s)`, `γ″(s)` (each of length [`Path::dof`]). Outside the domain the end
    /// pieces are extended. Errs ([`PathError::Evaluation`]) where the path has no value;
    /// the outputs are then unspecified.
    fn eval(&self, s: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64])
        -> Result<(), PathError>;
}

/// A boxed path is a path (so examples can hand out `Box<dyn Path>`).
impl<P: Path + ?Sized> Path for Box<P> {
    fn dof(&self) -> usize {
        (**self).dof()
    }
    fn domain(&self) -> (f64, f64) {
        (**self).domain()
    }
    fn eval(
        &self,
        s: f64,
        q: &mut [f64],
        dq: &mut [f64],
        ddq: &mut [f64],
    ) -> Result<(), PathError> {
        (**self).eval(s, q, dq, ddq)
    }
}

/// End conditions of a [`CubicSpline`].
#[derive(Clone, Debug, PartialEq)]
pub enum SplineEnd {
    /// Third derivative continuous at the second and the second-to-last knot (scipy's
    /// default). Three waypoints give one parabola, two a straight line, as in scipy.
    NotAKnot,
    /// Zero second derivative at both ends.
    Natural,
    /// Given first derivatives at the start and the end.
    Clamped {
        /// `γ′(s₀)`.
        start: Vec<f64>,
        /// `γ′(s₁)`.
        end: Vec<f64>,
    },
}

/// A C² cubic spline through waypoints, per coordinate, in the second-derivative ("moment")
/// form: on `[sᵢ, sᵢ₊₁]`, `γ = Mᵢ (sᵢ₊₁ − s)³/6h + Mᵢ₊₁ (s − sᵢ)³/6h + (yᵢ/h − Mᵢ h/6)(sᵢ₊₁ − s)
/// + (yᵢ₊₁/h − Mᵢ₊₁ h/6)(s − sᵢ)`.
#[derive(Clone, Debug, PartialEq)]
pub struct CubicSpline {
    knots: Vec<f64>,
    /// Waypoints, `values[i][j]` = coordinate `j` at knot `i`.
    values: Vec<Vec<f64>>,
    /// Second derivatives at the knots, same layout.
    moments: Vec<Vec<f64>>,
}

impl CubicSpline {
    /// Interpolate `waypoints[i]` at `knots[i]` (at least two, strictly increasing).
    pub fn new(knots: &[f64], waypoints: &[Vec<f64>], end: SplineEnd) -> Result<Self, PathError> {
        let k = knots.len();
        if k < 2 {
            return Err(PathError::Knots(format!("need at least 2, got {k}")));
        }
        if k != waypoints.len() {
            return Err(PathError::Knots(format!(
                "{k} knots for {} waypoints",
                waypoints.len()
            )));
        }
        if let Some(i) = knots.iter().position(|x| !x.is_finite()) {
            return Err(PathError::Knots(format!("knot {i} is not finite")));
        }
        if let Some(i) = knots.windows(2).position(|w| w[1] <= w[0]) {
            return Err(PathError::Knots(format!(
                "knots {i} and {} are not strictly increasing ({} ≥ {})",
                i + 1,
                knots[i],
                knots[i + 1]
            )));
        }
        let n = waypoints[0].len();
        if n == 0 {
            return Err(PathError::Waypoints("waypoints have no coordinates".into()));
        }
        for (i, w) in waypoints.iter().enumerate() {
            if w.len() != n {
                return Err(PathError::Waypoints(format!(
                    "waypoint {i} has {} coordinates, waypoint 0 has {n}",
                    w.len()
                )));
            }
            if let Some(j) = w.iter().position(|x| !x.is_finite()) {
                return Err(PathError::Waypoints(format!(
                    "waypoint {i} coordinate {j} is not finite"
                )));
            }
        }
        if let SplineEnd::Clamped { start, end } = &end {
            if start.len() != n || end.len() != n || start.iter().chain(end).any(|x| !x.is_finite())
            {
                return Err(PathError::Waypoints(format!(
                    "clamped end slopes need {n} finite values each"
                )));
            }
        }
        let h: Vec<f64> = knots.windows(2).map(|w| w[1] - w[0]).collect();
        let mut moments = vec![vec![0.0; n]; k];
        for j in 0..n {
            let y: Vec<f64> = waypoints.iter().map(|w| w[j]).collect();
            let m = match &end {
                SplineEnd::NotAKnot if k == 2 => vec![0.0; 2],
                SplineEnd::NotAKnot if k == 3 => {
                    // The parabola through three points: constant second derivative.
                    let d0 = (y[1] - y[0]) / h[0];
                    let d1 = (y[2] - y[1]) / h[1];
                    vec![2.0 * (d1 - d0) / (h[0] + h[1]); 3]
                }
                _ => solve_moments(&h, &y, &end, j),
            };
            for i in 0..k {
                moments[i][j] = m[i];
            }
        }
        Ok(CubicSpline {
            knots: knots.to_vec(),
            values: waypoints.to_vec(),
            moments,
        })
    }

    /// The knots.
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }
}

/// The k×k linear system for the moments of one coordinate (dense, with partial pivoting:
/// not-a-knot rows break the tridiagonal pattern; k is the number of waypoints, small).
fn solve_moments(h: &[f64], y: &[f64], end: &SplineEnd, j: usize) -> Vec<f64> {
    let k = y.len();
    let mut a = vec![vec![0.0; k + 1]; k];
    for i in 1..k - 1 {
        a[i][i - 1] = h[i - 1];
        a[i][i] = 2.0 * (h[i - 1] + h[i]);
        a[i][i + 1] = h[i];
        a[i][k] = 6.0 * ((y[i + 1] - y[i]) / h[i] - (y[i] - y[i - 1]) / h[i - 1]);
    }
    let last = k - 1;
    match end {
        SplineEnd::Natural => {
            a[0][0] = 1.0;
            a[last][last] = 1.0;
        }
        SplineEnd::Clamped { start, end } => {
            a[0][0] = 2.0 * h[0];
            a[0][1] = h[0];
            a[0][k] = 6.0 * ((y[1] - y[0]) / h[0] - start[j]);
            a[last][last - 1] = h[last - 1];
            a[last][last] = 2.0 * h[last - 1];
            a[last][k] = 6.0 * (end[j] - (y[last] - y[last - 1]) / h[last - 1]);
        }
        SplineEnd::NotAKnot => {
            // (M₁ − M₀)/h₀ = (M₂ − M₁)/h₁, and the same at the other end.
            a[0][0] = h[1];
            a[0][1] = -(h[0] + h[1]);
            a[0][2] = h[0];
            let (p, q) = (h[last - 2], h[last - 1]);
            a[last][last - 2] = q;
            a[last][last - 1] = -(p + q);
            a[last][last] = p;
        }
    }
    // Gaussian elimination with partial pivoting.
    for c in 0..k {
        let p = (c..k)
            .max_by(|&x, &z| a[x][c].abs().total_cmp(&a[z][c].abs()))
            .unwrap_or(c);
        a.swap(c, p);
        for r in c + 1..k {
            let f = a[r][c] / a[c][c];
            if f != 0.0 {
                for col in c..=k {
                    a[r][col] -= f * a[c][col];
                }
            }
        }
    }
    let mut m = vec![0.0; k];
    for r in (0..k).rev() {
        let s: f64 = (r + 1..k).map(|c| a[r][c] * m[c]).sum();
        m[r] = (a[r][k] - s) / a[r][r];
    }
    m
}

impl Path for CubicSpline {
    fn dof(&self) -> usize {
        self.values[0].len()
    }
    fn domain(&self) -> (f64, f64) {
        (
            self.knots[0],
            *self.knots.last().expect("at least two knots"),
        )
    }
    fn eval(
        &self,
        s: f64,
        q: &mut [f64],
        dq: &mut [f64],
        ddq: &mut [f64],
    ) -> Result<(), PathError> {
        let k = self.knots.len();
        // The segment containing s (end segments extended outside the domain).
        let i = match self.knots.partition_point(|x| *x <= s) {
            0 => 0,
            p => (p - 1).min(k - 2),
        };
        let (s0, s1) = (self.knots[i], self.knots[i + 1]);
        let h = s1 - s0;
        let (a, b) = (s1 - s, s - s0);
        // One division per call: TOPP evaluates the path at every grid point.
        let inv_h = 1.0 / h;
        let (h6, a_h, b_h) = (h / 6.0, a * inv_h, b * inv_h);
        let (m0s, m1s, v0, v1) = (
            &self.moments[i],
            &self.moments[i + 1],
            &self.values[i],
            &self.values[i + 1],
        );
        for j in 0..self.dof() {
            let (m0, m1) = (m0s[j], m1s[j]);
            let c0 = v0[j] * inv_h - m0 * h6;
            let c1 = v1[j] * inv_h - m1 * h6;
            q[j] = (m0 * a * a * a_h + m1 * b * b * b_h) * (1.0 / 6.0) + c0 * a + c1 * b;
            dq[j] = 0.5 * (m1 * b * b_h - m0 * a * a_h) - c0 + c1;
            ddq[j] = m0 * a_h + m1 * b_h;
        }
        Ok(())
    }
}

/// The straight segment `γ(s) = from + s (to − from)`, `s ∈ [0, 1]`.
#[derive(Clone, Debug, PartialEq)]
pub struct StraightPath {
    from: Vec<f64>,
    to: Vec<f64>,
}

impl StraightPath {
    /// From `from` to `to` (same length, finite).
    pub fn new(from: &[f64], to: &[f64]) -> Result<Self, PathError> {
        if from.len() != to.len() || from.is_empty() {
            return Err(PathError::Waypoints(format!(
                "straight path: ends have {} and {} coordinates",
                from.len(),
                to.len()
            )));
        }
        if from.iter().chain(to).any(|x| !x.is_finite()) {
            return Err(PathError::Waypoints(
                "straight path: an end is not finite".into(),
            ));
        }
        Ok(StraightPath {
            from: from.to_vec(),
            to: to.to_vec(),
        })
    }
}

impl Path for StraightPath {
    fn dof(&self) -> usize {
        self.from.len()
    }
    fn domain(&self) -> (f64, f64) {
        (0.0, 1.0)
    }
    fn eval(
        &self,
        s: f64,
        q: &mut [f64],
        dq: &mut [f64],
        ddq: &mut [f64],
    ) -> Result<(), PathError> {
        for j in 0..self.dof() {
            dq[j] = self.to[j] - self.from[j];
            q[j] = self.from[j] + s * dq[j];
            ddq[j] = 0.0;
        }
        Ok(())
    }
}

/// A path on the manifold of holonomic constraints `Φ(q) = 0` by coordinate partitioning
/// (docs/theory.md §5): a base path prescribes `d` independent coordinates, the other
/// `h = n − d` solve the square system `Φ = 0` by Newton, and their derivatives are the
/// implicit function's: `J_dep γ′_dep = −J_ind γ′_ind`, `J_dep γ″_dep = b(γ, γ′) − J_ind γ″_ind`
/// (`b = −J̇ γ′` is the constraint's acceleration-level right-hand side at `q̇ = γ′`). So `γ′`,
/// `γ″` are the exact derivatives of `γ` (a pseudo-inverse resolution would not give that).
///
/// The constraint must be holonomic and time-invariant, without reference signals. At
/// construction the dependent coordinates are followed along the path from `guess` (one
/// Newton solve per sample, warm-started), and every evaluation starts Newton from the
/// nearest sample, so the branch is the one continued from the guess. If Newton fails at an
/// evaluated `s` (cannot happen at the samples), [`Path::eval`] errs
/// ([`PathError::Evaluation`] naming `s` and why), and TOPP reports it.
pub struct ConstrainedPath<P: Path> {
    base: P,
    n: usize,
    independent: Vec<usize>,
    dependent: Vec<usize>,
    samples: Vec<f64>,
    seeds: Vec<Vec<f64>>,
    inner: std::cell::RefCell<ConstrainedInner>,
}

struct ConstrainedInner {
    constraint: Box<dyn gendyn_core::constraint::Constraint>,
    params: Vec<f64>,
    buffers: gendyn_core::constraint::ConstraintBuffers,
}

impl<P: Path> ConstrainedPath<P> {
    /// Partition by `independent` (indices of the coordinates `base` gives, in its order);
    /// `guess` is a full `q` near the manifold at the start; `samples` (≥ 2) points follow
    /// the branch along the domain.
    pub fn new(
        base: P,
        constraint: Box<dyn gendyn_core::constraint::Constraint>,
        params: Vec<f64>,
        independent: &[usize],
        guess: &[f64],
        samples: usize,
    ) -> Result<Self, PathError> {
        let n = constraint.nv();
        let h = constraint.rows();
        let bad = |why: String| Err(PathError::Waypoints(format!("constrained path: {why}")));
        if constraint.holonomic_rows() != h {
            return bad("every constraint row must be holonomic (Φ(q) = 0)".into());
        }
        if constraint.reference_count() > 0 {
            return bad("the constraint uses reference signals".into());
        }
        if params.len() != constraint.parameter_count() {
            return bad(format!(
                "{} parameters given, the constraint has {}",
                params.len(),
                constraint.parameter_count()
            ));
        }
        if independent.len() + h != n || base.dof() != independent.len() {
            return bad(format!(
                "{} independent coordinates and {h} rows for {n} coordinates (the base path has {})",
                independent.len(),
                base.dof()
            ));
        }
        if independent.iter().any(|&j| j >= n)
            || (1..independent.len()).any(|k| independent[..k].contains(&independent[k]))
        {
            return bad(format!(
                "independent coordinates {independent:?} are not distinct indices below {n}"
            ));
        }
        if guess.len() != n || guess.iter().any(|x| !x.is_finite()) {
            return bad(format!("the guess must have {n} finite values"));
        }
        let dependent: Vec<usize> = (0..n).filter(|j| !independent.contains(j)).collect();
        let buffers = gendyn_core::constraint::ConstraintBuffers::new(constraint.as_ref());
        let mut path = ConstrainedPath {
            base,
            n,
            independent: independent.to_vec(),
            dependent,
            samples: Vec::new(),
            seeds: Vec::new(),
            inner: std::cell::RefCell::new(ConstrainedInner {
                constraint,
                params,
                buffers,
            }),
        };
        let (s0, s1) = path.base.domain();
        let count = samples.max(2);
        let mut q = guess.to_vec();
        for k in 0..count {
            let s = s0 + (s1 - s0) * k as f64 / (count - 1) as f64;
            if let Err(why) = path
                .set_independent(s, &mut q)
                .and_then(|()| path.project(&mut q))
            {
                return bad(format!("at s = {s:.6}: {why}"));
            }
            path.samples.push(s);
            path.seeds
                .push(path.dependent.iter().map(|&j| q[j]).collect());
        }
        Ok(path)
    }

    fn set_independent(&self, s: f64, q: &mut [f64]) -> Result<(), String> {
        let d = self.independent.len();
        let (mut qi, mut dqi, mut ddqi) = (vec![0.0; d], vec![0.0; d], vec![0.0; d]);
        self.base
            .eval(s, &mut qi, &mut dqi, &mut ddqi)
            .map_err(|e| e.to_string())?;
        for (k, &j) in self.independent.iter().enumerate() {
            q[j] = qi[k];
        }
        Ok(())
    }

    /// Evaluate the rows at `(q, q̇)`: fills the inner buffers (`A`, `b`, `Φ`).
    fn evaluate(&self, q: &[f64], qd: &[f64]) -> Result<(), String> {
        let mut inner = self.inner.borrow_mut();
        let ConstrainedInner {
            constraint,
            params,
            buffers,
        } = &mut *inner;
        let state = gendyn_core::constraint::ConstraintState::new(q, qd, 0.0, params);
        constraint
            .evaluate(&state, &mut buffers.terms())
            .map_err(|e| e.to_string())
    }

    /// `J_dep` (h × h) and `J_ind` columns from the last evaluation.
    fn dependent_jacobian(&self) -> nalgebra::DMatrix<f64> {
        let inner = self.inner.borrow();
        let h = self.dependent.len();
        nalgebra::DMatrix::from_fn(h, h, |r, c| inner.buffers.a[r + h * self.dependent[c]])
    }

    /// Newton on the dependent coordinates until `‖Φ‖∞ ≤ 1e-13`.
    fn project(&self, q: &mut [f64]) -> Result<(), String> {
        let zero = vec![0.0; self.n];
        for _ in 0..50 {
            self.evaluate(q, &zero)?;
            let phi = nalgebra::DVector::from_column_slice(&self.inner.borrow().buffers.phi);
            if phi.amax() <= 1e-13 {
                return Ok(());
            }
            let step = self
                .dependent_jacobian()
                .lu()
                .solve(&phi)
                .ok_or("the constraint Jacobian of the dependent coordinates is singular")?;
            for (k, &j) in self.dependent.iter().enumerate() {
                q[j] -= step[k];
            }
            if q.iter().any(|x| !x.is_finite()) {
                break;
            }
        }
        Err("Newton on Φ(q) = 0 did not converge (no solution near the branch)".into())
    }

    /// The full coordinates and derivatives at `s` ([`Path::eval`]), or why not.
    fn resolve(
        &self,
        s: f64,
        q: &mut [f64],
        dq: &mut [f64],
        ddq: &mut [f64],
    ) -> Result<(), String> {
        let (n, d) = (self.n, self.independent.len());
        let h = n - d;
        let (mut qi, mut dqi, mut ddqi) = (vec![0.0; d], vec![0.0; d], vec![0.0; d]);
        self.base
            .eval(s, &mut qi, &mut dqi, &mut ddqi)
            .map_err(|e| e.to_string())?;
        // Start from the nearest sample's dependent coordinates.
        let k = match self.samples.binary_search_by(|x| x.total_cmp(&s)) {
            Ok(k) => k,
            Err(0) => 0,
            Err(k) if k >= self.samples.len() => self.samples.len() - 1,
            Err(k) => {
                if s - self.samples[k - 1] < self.samples[k] - s {
                    k - 1
                } else {
                    k
                }
            }
        };
        for (m, &j) in self.dependent.iter().enumerate() {
            q[j] = self.seeds[k][m];
        }
        for (m, &j) in self.independent.iter().enumerate() {
            q[j] = qi[m];
            dq[j] = dqi[m];
            ddq[j] = ddqi[m];
        }
        self.project(q)?;
        let jd = self.dependent_jacobian().lu();
        let a = self.inner.borrow().buffers.a.clone();
        let ind = |v: &[f64]| -> nalgebra::DVector<f64> {
            nalgebra::DVector::from_fn(h, |r, _| {
                self.independent
                    .iter()
                    .enumerate()
                    .map(|(m, &j)| a[r + h * j] * v[m])
                    .sum::<f64>()
            })
        };
        let dd = jd
            .solve(&(-ind(&dqi)))
            .ok_or("the constraint Jacobian of the dependent coordinates is singular")?;
        for (m, &j) in self.dependent.iter().enumerate() {
            dq[j] = dd[m];
        }
        // b(γ, γ′) = −J̇ γ′: the acceleration-level right-hand side with q̇ = γ′.
        self.evaluate(q, dq)?;
        let b = nalgebra::DVector::from_column_slice(&self.inner.borrow().buffers.b);
        let ddd = jd
            .solve(&(b - ind(&ddqi)))
            .ok_or("the constraint Jacobian of the dependent coordinates is singular")?;
        for (m, &j) in self.dependent.iter().enumerate() {
            ddq[j] = ddd[m];
        }
        Ok(())
    }
}

impl<P: Path> Path for ConstrainedPath<P> {
    fn dof(&self) -> usize {
        self.n
    }
    fn domain(&self) -> (f64, f64) {
        self.base.domain()
    }
    fn eval(
        &self,
        s: f64,
        q: &mut [f64],
        dq: &mut [f64],
        ddq: &mut [f64],
    ) -> Result<(), PathError> {
        self.resolve(s, q, dq, ddq)
            .map_err(|reason| PathError::Evaluation { s, reason })
    }
}
