//! Geometric paths `γ(s)` in joint space with `γ′(s)`, `γ″(s)` (docs/theory.md §5): C² cubic
//! splines through waypoints (end conditions not-a-knot — scipy's `CubicSpline` default and
//! so toppra's `SplineInterpolator` — natural, or clamped), straight segments, paths on a
//! constraint manifold ([`ConstrainedPath`], also with a floating base), a free-flyer's pose
//! ([`FreeFlyerPath`]), and the [`Path`] trait for users' own paths.
//!
//! On a robot whose configuration is not a vector space (a free-flyer: `nq = nv + 1`), `γ(s)`
//! is a configuration (`nq` entries, unit quaternion) and `γ′`, `γ″` are tangent vectors
//! (`nv` entries, the model's velocity convention: the free-flyer's in its own frame), so
//! that along the path `q̇ = γ′ ṡ`, `q̈ = γ″ ṡ² + γ′ s̈` as for joint-space paths.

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
    /// Number of coordinates (velocity entries: the length of `γ′`, `γ″`).
    fn dof(&self) -> usize;
    /// Number of configuration entries (the length of `γ`): [`Path::dof`] for a path in a
    /// vector space, more on a free-flyer's (its quaternion).
    fn nq(&self) -> usize {
        self.dof()
    }
    /// The parameter interval `[s₀, s₁]`.
    fn domain(&self) -> (f64, f64);
    /// `γ(s)` ([`Path::nq`] entries), `γ′(s)`, `γ″(s)` ([`Path::dof`] each). Outside the
    /// domain the end pieces are extended. Errs ([`PathError::Evaluation`]) where the path
    /// has no value; the outputs are then unspecified.
    fn eval(&self, s: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64])
        -> Result<(), PathError>;
}

/// A boxed path is a path (so examples can hand out `Box<dyn Path>`).
impl<P: Path + ?Sized> Path for Box<P> {
    fn dof(&self) -> usize {
        (**self).dof()
    }
    fn nq(&self) -> usize {
        (**self).nq()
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
    /// Per segment `i`, what [`Path::eval`] needs and does not depend on `s`, flat for
    /// contiguous loops over the coordinates: `Mᵢ`, `Mᵢ₊₁`, `c₀ = yᵢ/h − Mᵢ h/6`,
    /// `c₁ = yᵢ₊₁/h − Mᵢ₊₁ h/6` (`n` entries each), then `1/h`.
    segments: Vec<f64>,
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
        let mut segments = Vec::with_capacity((k - 1) * (4 * n + 1));
        for i in 0..k - 1 {
            let h = knots[i + 1] - knots[i];
            let (inv_h, h6) = (1.0 / h, h / 6.0);
            let c = |y: &[f64], m: &[f64], j: usize| y[j] * inv_h - m[j] * h6;
            segments.extend_from_slice(&moments[i]);
            segments.extend_from_slice(&moments[i + 1]);
            segments.extend((0..n).map(|j| c(&waypoints[i], &moments[i], j)));
            segments.extend((0..n).map(|j| c(&waypoints[i + 1], &moments[i + 1], j)));
            segments.push(inv_h);
        }
        Ok(CubicSpline {
            knots: knots.to_vec(),
            values: waypoints.to_vec(),
            moments,
            segments,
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
        let (a, b) = (s1 - s, s - s0);
        let n = self.dof();
        let seg = &self.segments[i * (4 * n + 1)..(i + 1) * (4 * n + 1)];
        let (m0s, rest) = seg.split_at(n);
        let (m1s, rest) = rest.split_at(n);
        let (c0s, rest) = rest.split_at(n);
        let (c1s, rest) = rest.split_at(n);
        // 1/h and the c's once per segment (TOPP evaluates the path at every grid point).
        let inv_h = rest[0];
        let (a_h, b_h) = (a * inv_h, b * inv_h);
        let (q, dq, ddq) = (&mut q[..n], &mut dq[..n], &mut ddq[..n]);
        for j in 0..n {
            let (m0, m1, c0, c1) = (m0s[j], m1s[j], c0s[j], c1s[j]);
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
/// [`ConstrainedPath::new`] partitions a vector-space robot by coordinate indices;
/// [`ConstrainedPath::on_model`] by joints, so the independent part may be a free-flyer (a
/// legged robot's base pose along a [`FreeFlyerPath`], the legs solved so that the feet
/// stay put on their contacts); the dependent joints are then one-coordinate joints.
///
/// The constraint must be holonomic and time-invariant, without reference signals. At
/// construction the dependent coordinates are followed along the path from `guess` (one
/// Newton solve per sample, warm-started), and every evaluation starts Newton from the
/// nearest sample, so the branch is the one continued from the guess. If Newton fails at an
/// evaluated `s` (cannot happen at the samples), [`Path::eval`] errs
/// ([`PathError::Evaluation`] naming `s` and why), and TOPP reports it.
pub struct ConstrainedPath<P: Path> {
    base: P,
    nq: usize,
    nv: usize,
    partition: Partition,
    samples: Vec<f64>,
    seeds: Vec<Vec<f64>>,
    inner: std::cell::RefCell<ConstrainedInner>,
}

/// Which configuration and velocity entries the base path gives (in its order) and which
/// Newton solves for (one-coordinate entries: `q` index and `v` index each).
struct Partition {
    independent_q: Vec<usize>,
    independent_v: Vec<usize>,
    dependent_q: Vec<usize>,
    dependent_v: Vec<usize>,
}

struct ConstrainedInner {
    constraint: Box<dyn gendyn_core::constraint::Constraint>,
    params: Vec<f64>,
    buffers: gendyn_core::constraint::ConstraintBuffers,
}

fn constrained_error<T>(why: String) -> Result<T, PathError> {
    Err(PathError::Waypoints(format!("constrained path: {why}")))
}

impl<P: Path> ConstrainedPath<P> {
    /// Partition by `independent` (indices of the coordinates `base` gives, in its order);
    /// `guess` is a full `q` near the manifold at the start; `samples` (≥ 2) points follow
    /// the branch along the domain. For robots whose coordinates are a vector space
    /// (`nq = nv`); see [`ConstrainedPath::on_model`] for the others.
    pub fn new(
        base: P,
        constraint: Box<dyn gendyn_core::constraint::Constraint>,
        params: Vec<f64>,
        independent: &[usize],
        guess: &[f64],
        samples: usize,
    ) -> Result<Self, PathError> {
        let n = constraint.nv();
        if constraint.nq() != n {
            return constrained_error(format!(
                "the constraint's configuration has {} entries for {n} velocities: partition by joints (ConstrainedPath::on_model)",
                constraint.nq()
            ));
        }
        let h = constraint.rows();
        if independent.len() + h != n || base.dof() != independent.len() || base.nq() != base.dof()
        {
            return constrained_error(format!(
                "{} independent coordinates and {h} rows for {n} coordinates (the base path has {})",
                independent.len(),
                base.dof()
            ));
        }
        if independent.iter().any(|&j| j >= n)
            || (1..independent.len()).any(|k| independent[..k].contains(&independent[k]))
        {
            return constrained_error(format!(
                "independent coordinates {independent:?} are not distinct indices below {n}"
            ));
        }
        let dependent: Vec<usize> = (0..n).filter(|j| !independent.contains(j)).collect();
        let partition = Partition {
            independent_q: independent.to_vec(),
            independent_v: independent.to_vec(),
            dependent_q: dependent.clone(),
            dependent_v: dependent,
        };
        Self::build(base, constraint, params, partition, guess, samples)
    }

    /// Partition by joints of `model` (the constraint's robot): `base` gives the
    /// configuration and velocity entries of the joints named in `independent`, in that
    /// order (a free-flyer's along a [`FreeFlyerPath`]); every other moving joint must be a
    /// one-coordinate joint, and there must be as many of them as constraint rows. `guess`
    /// is a full configuration (`nq` entries) near the manifold at the start.
    pub fn on_model(
        base: P,
        constraint: Box<dyn gendyn_core::constraint::Constraint>,
        params: Vec<f64>,
        model: &gendyn_core::Model,
        independent: &[&str],
        guess: &[f64],
        samples: usize,
    ) -> Result<Self, PathError> {
        if (constraint.nq(), constraint.nv()) != (model.nq(), model.nv()) {
            return constrained_error(format!(
                "the constraint has nq = {}, nv = {}, the model nq = {}, nv = {}",
                constraint.nq(),
                constraint.nv(),
                model.nq(),
                model.nv()
            ));
        }
        let joints = model.joints();
        let mut partition = Partition {
            independent_q: Vec::new(),
            independent_v: Vec::new(),
            dependent_q: Vec::new(),
            dependent_v: Vec::new(),
        };
        for name in independent {
            let Some(j) = joints.iter().find(|j| j.name == *name) else {
                let names: Vec<&str> = joints.iter().map(|j| j.name.as_str()).collect();
                return constrained_error(format!(
                    "unknown joint `{name}` (joints: {})",
                    names.join(", ")
                ));
            };
            if partition.independent_q.contains(&j.idx_q) {
                return constrained_error(format!("joint `{name}` is named twice"));
            }
            partition.independent_q.extend(j.q_range());
            partition.independent_v.extend(j.v_range());
        }
        for j in joints
            .iter()
            .filter(|j| !independent.contains(&j.name.as_str()))
        {
            if j.nq() != 1 || j.nv() != 1 {
                return constrained_error(format!(
                    "joint `{}` ({}) is not a one-coordinate joint: name it independent",
                    j.name,
                    j.kind.urdf_name()
                ));
            }
            partition.dependent_q.push(j.idx_q);
            partition.dependent_v.push(j.idx_v);
        }
        if base.nq() != partition.independent_q.len() || base.dof() != partition.independent_v.len()
        {
            return constrained_error(format!(
                "the base path has nq = {}, dof = {}; the joints {independent:?} have nq = {}, nv = {}",
                base.nq(),
                base.dof(),
                partition.independent_q.len(),
                partition.independent_v.len()
            ));
        }
        if partition.dependent_v.len() != constraint.rows() {
            return constrained_error(format!(
                "{} rows for the {} coordinates of the other joints (the system must be square)",
                constraint.rows(),
                partition.dependent_v.len()
            ));
        }
        Self::build(base, constraint, params, partition, guess, samples)
    }

    fn build(
        base: P,
        constraint: Box<dyn gendyn_core::constraint::Constraint>,
        params: Vec<f64>,
        partition: Partition,
        guess: &[f64],
        samples: usize,
    ) -> Result<Self, PathError> {
        if constraint.holonomic_rows() != constraint.rows() {
            return constrained_error("every constraint row must be holonomic (Φ(q) = 0)".into());
        }
        if constraint.reference_count() > 0 {
            return constrained_error("the constraint uses reference signals".into());
        }
        if params.len() != constraint.parameter_count() {
            return constrained_error(format!(
                "{} parameters given, the constraint has {}",
                params.len(),
                constraint.parameter_count()
            ));
        }
        let (nq, nv) = (constraint.nq(), constraint.nv());
        if guess.len() != nq || guess.iter().any(|x| !x.is_finite()) {
            return constrained_error(format!("the guess must have {nq} finite values"));
        }
        let buffers = gendyn_core::constraint::ConstraintBuffers::new(constraint.as_ref());
        let mut path = ConstrainedPath {
            base,
            nq,
            nv,
            partition,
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
        let (mut qd, mut qdd) = (vec![0.0; nv], vec![0.0; nv]);
        for k in 0..count {
            let s = s0 + (s1 - s0) * k as f64 / (count - 1) as f64;
            if let Err(why) = path
                .set_independent(s, &mut q, &mut qd, &mut qdd)
                .and_then(|()| path.project(&mut q))
            {
                return constrained_error(format!("at s = {s:.6}: {why}"));
            }
            path.samples.push(s);
            path.seeds
                .push(path.partition.dependent_q.iter().map(|&j| q[j]).collect());
        }
        Ok(path)
    }

    /// The base path's entries at `s` into `q`, `dq`, `ddq` (the independent ones).
    fn set_independent(
        &self,
        s: f64,
        q: &mut [f64],
        dq: &mut [f64],
        ddq: &mut [f64],
    ) -> Result<(), String> {
        let part = &self.partition;
        let (dq_len, dv) = (part.independent_q.len(), part.independent_v.len());
        let (mut qi, mut dqi, mut ddqi) = (vec![0.0; dq_len], vec![0.0; dv], vec![0.0; dv]);
        self.base
            .eval(s, &mut qi, &mut dqi, &mut ddqi)
            .map_err(|e| e.to_string())?;
        for (k, &j) in part.independent_q.iter().enumerate() {
            q[j] = qi[k];
        }
        for (k, &j) in part.independent_v.iter().enumerate() {
            dq[j] = dqi[k];
            ddq[j] = ddqi[k];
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

    /// `J_dep` (h × h) from the last evaluation.
    fn dependent_jacobian(&self) -> nalgebra::DMatrix<f64> {
        let inner = self.inner.borrow();
        let dep = &self.partition.dependent_v;
        let h = dep.len();
        nalgebra::DMatrix::from_fn(h, h, |r, c| inner.buffers.a[r + h * dep[c]])
    }

    /// Newton on the dependent coordinates until `‖Φ‖∞ ≤ 1e-13`.
    fn project(&self, q: &mut [f64]) -> Result<(), String> {
        let zero = vec![0.0; self.nv];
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
            for (k, &j) in self.partition.dependent_q.iter().enumerate() {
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
        let part = &self.partition;
        let h = part.dependent_v.len();
        self.set_independent(s, q, dq, ddq)?;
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
        for (m, &j) in part.dependent_q.iter().enumerate() {
            q[j] = self.seeds[k][m];
        }
        self.project(q)?;
        let jd = self.dependent_jacobian().lu();
        let a = self.inner.borrow().buffers.a.clone();
        // J_ind v_ind for the independent velocity entries of `v`.
        let ind = |v: &[f64]| -> nalgebra::DVector<f64> {
            nalgebra::DVector::from_fn(h, |r, _| {
                part.independent_v
                    .iter()
                    .map(|&j| a[r + h * j] * v[j])
                    .sum::<f64>()
            })
        };
        let dd = jd
            .solve(&(-ind(dq)))
            .ok_or("the constraint Jacobian of the dependent coordinates is singular")?;
        for (m, &j) in part.dependent_v.iter().enumerate() {
            dq[j] = dd[m];
        }
        // b(γ, γ′) = −J̇ γ′: the acceleration-level right-hand side with q̇ = γ′.
        self.evaluate(q, dq)?;
        let b = nalgebra::DVector::from_column_slice(&self.inner.borrow().buffers.b);
        let ddd = jd
            .solve(&(b - ind(ddq)))
            .ok_or("the constraint Jacobian of the dependent coordinates is singular")?;
        for (m, &j) in part.dependent_v.iter().enumerate() {
            ddq[j] = ddd[m];
        }
        Ok(())
    }
}

impl<P: Path> Path for ConstrainedPath<P> {
    fn dof(&self) -> usize {
        self.nv
    }
    fn nq(&self) -> usize {
        self.nq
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

/// A free-flyer's pose along a path `π(s)` of its position and roll–pitch–yaw angles
/// (`[x, y, z, roll, pitch, yaw]`, `R = R_z(yaw) R_y(pitch) R_x(roll)`, 6 coordinates): `γ`
/// is the free-flyer's configuration `[x, y, z, qx, qy, qz, qw]` (7 entries), `γ′` its
/// velocity in its own frame, `[Rᵀ p′; Rᵀ ω]` (the model's convention), and `γ″` the
/// derivative of that, `[Rᵀ p″ − ω_b × Rᵀ p′; Rᵀ ω′]` (`ω`, `ω′` from the angles' rates,
/// [`gendyn_core::task::rpy_angular_motion`]; `ω_b = Rᵀ ω`). Stay away from pitch ±π/2,
/// where roll–pitch–yaw angles are singular.
pub struct FreeFlyerPath<P: Path> {
    pose: P,
}

impl<P: Path> FreeFlyerPath<P> {
    /// The pose path (6 coordinates).
    pub fn new(pose: P) -> Result<Self, PathError> {
        if pose.dof() != 6 || pose.nq() != 6 {
            return Err(PathError::Waypoints(format!(
                "free-flyer path: the pose path must have the 6 coordinates x, y, z, roll, pitch, yaw, it has {}",
                pose.dof()
            )));
        }
        Ok(FreeFlyerPath { pose })
    }
}

impl<P: Path> Path for FreeFlyerPath<P> {
    fn dof(&self) -> usize {
        6
    }
    fn nq(&self) -> usize {
        7
    }
    fn domain(&self) -> (f64, f64) {
        self.pose.domain()
    }
    fn eval(
        &self,
        s: f64,
        q: &mut [f64],
        dq: &mut [f64],
        ddq: &mut [f64],
    ) -> Result<(), PathError> {
        use nalgebra::{Rotation3, UnitQuaternion, Vector3};
        let (mut x, mut xd, mut xdd) = ([0.0; 6], [0.0; 6], [0.0; 6]);
        self.pose.eval(s, &mut x, &mut xd, &mut xdd)?;
        let rotation = Rotation3::from_euler_angles(x[3], x[4], x[5]);
        let (w, wd) = gendyn_core::task::rpy_angular_motion(
            [x[3], x[4], x[5]],
            [xd[3], xd[4], xd[5]],
            [xdd[3], xdd[4], xdd[5]],
        );
        let rt = rotation.inverse();
        let v = rt * Vector3::new(xd[0], xd[1], xd[2]);
        let w_body = rt * w;
        let vd = rt * Vector3::new(xdd[0], xdd[1], xdd[2]) - w_body.cross(&v);
        let wd_body = rt * wd;
        let quaternion = UnitQuaternion::from_rotation_matrix(&rotation);
        q[..3].copy_from_slice(&x[..3]);
        q[3..7].copy_from_slice(quaternion.coords.as_slice());
        dq[..3].copy_from_slice(v.as_slice());
        dq[3..].copy_from_slice(w_body.as_slice());
        ddq[..3].copy_from_slice(vd.as_slice());
        ddq[3..].copy_from_slice(wd_body.as_slice());
        if q.iter()
            .chain(dq.iter())
            .chain(ddq.iter())
            .any(|v| !v.is_finite())
        {
            return Err(PathError::Evaluation {
                s,
                reason: "the free-flyer's pose is not finite there".into(),
            });
        }
        Ok(())
    }
}
