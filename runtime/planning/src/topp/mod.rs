//! Time-optimal motion along a path (docs/theory.md §5; McCarthy & Bobrow) for fully actuated robots
//! (`B` invertible, no internal forces): given a path `q = γ(s)`, `s ∈ [s₀, s₁]`, torque,
//! joint-velocity and optional joint-acceleration bounds, find the fastest `s(t)` from rest
//! to rest (or between given path speeds).
//!
//! Along the path `q̇ = γ′ ṡ`, `q̈ = γ″ ṡ² + γ′ s̈`, so the torques are
//! `τ = a(s) s̈ + b(s) ṡ² + c(s)` ([`PathDynamics`]) and every bound is linear in
//! `(u, x) = (s̈, ṡ²)`. [`solve`] tabulates `a, b, c` on a grid of `N` stages (`N + 1` points,
//! as toppra counts) and runs one of two algorithms that return the same [`ToppSolution`]:
//! - [`Method::Reach`] (default): reachability analysis as in TOPP-RA — backward controllable
//!   sets `K_i` (the `x` from which the end can still be reached), then a forward greedy pass
//!   taking the largest admissible `s̈` that stays in `K_{i+1}`. Each stage is a two-variable
//!   LP solved exactly in O(n) (module `stage`). [`Discretisation`] picks where the bounds
//!   are enforced: at the stage's start only (collocation, toppra's default) or at both ends
//!   (interpolation, the default here: the output then respects the bounds between grid
//!   points too, to second order in the grid step).
//! - [`Method::Integrate`]: the seed's bang-bang numerical integration: the maximum velocity
//!   curve, its switching points, maximum deceleration backward from each and from the end,
//!   maximum acceleration forward.
//!
//! Damping is left out of the path dynamics: a viscous term `D q̇ = D γ′ ṡ` is linear in
//! `ṡ`, which breaks the `(s̈, ṡ²)` structure the algorithms rely on (as in toppra and the
//! seed); leave torque margin for it, or compensate it at run time. Coulomb friction at
//! constant sign would fit `c`; it is left to the caller's torque margin likewise.

// Index loops over joints and grid points read as the formulas do.
#![allow(clippy::needless_range_loop)]

mod general;
mod integrate;
mod reach;
mod reference;
mod refine;
mod solution;
mod stage;
mod stages;
mod waypoints;

pub use general::{
    bound_violation, kutzbach_grubler, saturation_bound, Actuation, Arc, GeneralSystem,
    InternalForces, Saturation,
};
pub use reference::ToppReference;
pub use solution::{
    ActiveBound, GridReport, SaturationSummary, SwitchingKind, SwitchingPoint, TimedPath,
    ToppSolution,
};
pub use waypoints::{WaypointProblem, WaypointProblemError};

use crate::path::{Path, PathError};
use gendyn_core::dynamics::Dynamics;
use gendyn_core::error::DynamicsError;
use stage::StageStore;

/// The path-dynamics coefficients at one `s`: `τ = a s̈ + b ṡ² + c`, with the path's
/// `γ′`, `γ″` (for velocity and acceleration bounds).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PathDynamics {
    /// `a = M(γ) γ′`.
    pub a: Vec<f64>,
    /// `b = M(γ) γ″ + C(γ, γ′) γ′`.
    pub b: Vec<f64>,
    /// `c = g(γ)`.
    pub c: Vec<f64>,
    /// `γ′(s)`.
    pub dq: Vec<f64>,
    /// `γ″(s)`.
    pub ddq: Vec<f64>,
}

impl PathDynamics {
    /// Buffers for `n` coordinates.
    pub fn new(n: usize) -> Self {
        PathDynamics {
            a: vec![0.0; n],
            b: vec![0.0; n],
            c: vec![0.0; n],
            dq: vec![0.0; n],
            ddq: vec![0.0; n],
        }
    }

    /// Evaluate at `s` through any [`Dynamics`] ([`Dynamics::path_coefficients`]: the
    /// generated kernel where the robot has one); `q` receives `γ(s)`. Errs where the
    /// path has no value ([`ToppError::Path`]) or the dynamics reject it.
    pub fn evaluate(
        &mut self,
        robot: &mut dyn Dynamics,
        path: &dyn Path,
        s: f64,
        q: &mut [f64],
    ) -> Result<(), ToppError> {
        check_path(robot, path)?;
        path.eval(s, q, &mut self.dq, &mut self.ddq)?;
        Ok(robot.path_coefficients(
            q,
            &self.dq,
            &self.ddq,
            &mut self.a,
            &mut self.b,
            &mut self.c,
        )?)
    }
}

fn check_path(robot: &dyn Dynamics, path: &dyn Path) -> Result<(), DynamicsError> {
    if path.dof() != robot.nv() {
        return Err(DynamicsError::Dimension {
            name: "path coordinates",
            got: path.dof(),
            expected: robot.nv(),
        });
    }
    if path.nq() != robot.nq() {
        return Err(DynamicsError::InvalidArgument {
            name: "path",
            reason: format!(
                "gives configurations of {} entries, the robot has nq = {} (nv = {}): on free-flyer, spherical or planar joints a path must run on the configuration space (e.g. a FreeFlyerPath, or ConstrainedPath::on_model)",
                path.nq(),
                robot.nq(),
                robot.nv()
            ),
        });
    }
    Ok(())
}

/// Symmetric or asymmetric bounds per joint.
#[derive(Clone, Debug, PartialEq)]
pub struct Bounds {
    /// Lower bounds.
    pub lower: Vec<f64>,
    /// Upper bounds.
    pub upper: Vec<f64>,
}

impl Bounds {
    /// `−limit ≤ x ≤ limit`.
    pub fn symmetric(limit: &[f64]) -> Bounds {
        Bounds {
            lower: limit.iter().map(|l| -l).collect(),
            upper: limit.to_vec(),
        }
    }
}

/// The interval of `s̈` allowed at `(s, ṡ)` by torque bounds (and optional joint
/// acceleration bounds): `lower ≤ aᵢ s̈ + bᵢ ṡ² + cᵢ ≤ upper` per joint, intersected in
/// closed form (O(n)). A joint with `aᵢ = 0` (zero inertia along the path, |aᵢ| ≤ 1e-12 of
/// the largest) bounds only `ṡ`; if it is violated, or the interval is empty, `None`.
pub fn acceleration_interval(
    pd: &PathDynamics,
    sd: f64,
    torque: &Bounds,
    acceleration: Option<&Bounds>,
) -> Option<(f64, f64)> {
    let sd2 = sd * sd;
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    let mut narrow = |coef: f64, offset: f64, lower: f64, upper: f64, scale: f64| -> bool {
        // lower ≤ coef·s̈ + offset ≤ upper
        if coef.abs() <= 1e-12 * scale {
            return lower <= offset && offset <= upper;
        }
        let (a, b) = ((lower - offset) / coef, (upper - offset) / coef);
        let (l, h) = if coef > 0.0 { (a, b) } else { (b, a) };
        lo = lo.max(l);
        hi = hi.min(h);
        true
    };
    let scale = pd.a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for i in 0..pd.a.len() {
        if !narrow(
            pd.a[i],
            pd.b[i] * sd2 + pd.c[i],
            torque.lower[i],
            torque.upper[i],
            scale,
        ) {
            return None;
        }
    }
    if let Some(acc) = acceleration {
        let scale = pd.dq.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for i in 0..pd.dq.len() {
            if !narrow(pd.dq[i], pd.ddq[i] * sd2, acc.lower[i], acc.upper[i], scale) {
                return None;
            }
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// The largest `ṡ` the joint velocity bounds allow at a point: `min vᵢ / |γ′ᵢ|` over the
/// joints that move along the path, `vᵢ` the upper bound where `γ′ᵢ > 0` and minus the lower
/// one where `γ′ᵢ < 0` (∞ if no joint moves).
pub fn velocity_limit(pd: &PathDynamics, velocity: &Bounds) -> f64 {
    velocity_cap_sq(&pd.dq, velocity).sqrt()
}

/// `ṡ²` at most [`X_MAX`] on a path over a unit domain: the speed used where nothing limits
/// `ṡ` (a point where the path stands still). On a domain of length `L` the cap is
/// `X_MAX · max(1, L²)`, so rescaling `s` (knots × 1e9) rescales `ṡ` with it instead of
/// hitting the cap.
pub const X_MAX: f64 = 1e12;

/// `(velocity_limit)²`, without the cap (four joints at a time under AVX2, with the same
/// answer).
#[inline(always)]
pub(crate) fn velocity_cap_sq(dq: &[f64], velocity: &Bounds) -> f64 {
    let n = dq.len();
    let (lower, upper) = (&velocity.lower[..n], &velocity.upper[..n]);
    #[cfg(target_arch = "x86_64")]
    if is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2 (checked); the three slices are `n` long.
        return unsafe { velocity_cap_sq_avx2(dq, lower, upper) };
    }
    velocity_cap_sq_portable(dq, lower, upper)
}

/// [`velocity_cap_sq`] one joint at a time: `min vᵢ² / γ′ᵢ²` over the joints with `γ′ᵢ ≠ 0`.
#[inline(always)]
pub(crate) fn velocity_cap_sq_portable(dq: &[f64], lower: &[f64], upper: &[f64]) -> f64 {
    let n = dq.len();
    let (lower, upper) = (&lower[..n], &upper[..n]);
    let mut cap = f64::INFINITY;
    for j in 0..n {
        let d = dq[j];
        let v = if d > 0.0 { upper[j] } else { lower[j] } / d;
        // A joint that does not move does not bound ṡ.
        let v2 = if d != 0.0 { v * v } else { f64::INFINITY };
        cap = if v2 < cap { v2 } else { cap };
    }
    cap
}

/// [`velocity_cap_sq_portable`] four joints at a time (the last block masked); the minimum
/// is exact in any order, so the answer is the same.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(crate) unsafe fn velocity_cap_sq_avx2(dq: &[f64], lower: &[f64], upper: &[f64]) -> f64 {
    use std::arch::x86_64::*;
    let n = dq.len();
    assert!(lower.len() == n && upper.len() == n);
    let lane = _mm256_setr_epi64x(0, 1, 2, 3);
    let inf = _mm256_set1_pd(f64::INFINITY);
    let mut cap = inf;
    for j in (0..n).step_by(4) {
        let m = _mm256_cmpgt_epi64(_mm256_set1_epi64x((n - j) as i64), lane);
        // SAFETY: lanes at or past `n` are masked off.
        let load = |v: &[f64]| _mm256_maskload_pd(v.as_ptr().add(j), m);
        let d = load(dq);
        let zero = _mm256_setzero_pd();
        let v = _mm256_div_pd(
            _mm256_blendv_pd(
                load(lower),
                load(upper),
                _mm256_cmp_pd::<_CMP_GT_OQ>(d, zero),
            ),
            d,
        );
        let moving = _mm256_and_pd(
            _mm256_cmp_pd::<_CMP_NEQ_UQ>(d, zero),
            _mm256_castsi256_pd(m),
        );
        let v2 = _mm256_blendv_pd(inf, _mm256_mul_pd(v, v), moving);
        cap = _mm256_min_pd(v2, cap);
    }
    let mut lanes = [0.0; 4];
    _mm256_storeu_pd(lanes.as_mut_ptr(), cap);
    lanes
        .iter()
        .fold(f64::INFINITY, |c, &v| if v < c { v } else { c })
}

/// The maximum velocity curve at one point: the largest `ṡ` for which an admissible `s̈`
/// exists under the torque (and acceleration) bounds and the velocity bounds allow, found
/// exactly (the line-envelope solve of the stage problem, no bisection). `None` when even
/// `ṡ = 0` is infeasible (the torques cannot hold the robot on the path, e.g. gravity beyond
/// the bounds). Where nothing limits `ṡ` it returns `√X_MAX` = 1e6.
pub fn maximum_velocity(pd: &PathDynamics, limits: &ToppLimits) -> Option<f64> {
    StageStore::point(&pd.point(), limits)
        .view(0)
        .max_x(None)
        .map(f64::sqrt)
}

/// The coefficients at one grid point, borrowed.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Point<'a> {
    pub a: &'a [f64],
    pub b: &'a [f64],
    pub c: &'a [f64],
    pub dq: &'a [f64],
    pub ddq: &'a [f64],
    /// The cap on `ṡ²` where nothing else limits it ([`X_MAX`] scaled to the domain).
    pub x_max: f64,
}

impl PathDynamics {
    fn point(&self) -> Point<'_> {
        Point {
            a: &self.a,
            b: &self.b,
            c: &self.c,
            dq: &self.dq,
            ddq: &self.ddq,
            x_max: X_MAX,
        }
    }
}

/// Row indices in a stage: torques at the stage's point, accelerations there, torques at
/// the next point, accelerations there (interpolation); see [`ActiveBound`].
pub(crate) fn row_kind(row: u32, n: usize) -> (usize, usize) {
    let row = row as usize;
    (row / n, row % n)
}

/// The bounds of a TOPP problem, in the robot's coordinate order.
#[derive(Clone, Debug, PartialEq)]
pub struct ToppLimits {
    /// Joint torque (force) bounds.
    pub torque: Bounds,
    /// Joint velocity bounds (`lower ≤ 0 ≤ upper`).
    pub velocity: Bounds,
    /// Optional joint acceleration bounds.
    pub acceleration: Option<Bounds>,
    /// Bounds of the internal forces `λ` of a [`GeneralSystem`] (unilateral contact:
    /// `λ_n ≥ 0`); `None` leaves them free.
    pub internal: Option<Bounds>,
    /// Linear inequalities on the actuator torques and internal forces together (friction
    /// cones of contacts); set with [`ToppLimits::with_inequalities`].
    pub inequalities: Option<ForceInequalities>,
}

/// Linear inequalities `G [τ; λ] ≤ g` on a general system's actuator torques and internal
/// forces, the same all along the path: the linearised friction cones of contacts that
/// stay put ([`gendyn_core::ContactSet::cone_matrix`], which are in root-frame axes), or any
/// coupling bound. Each becomes a row of the stage LP with a slack `σ ≥ 0`; a row holding
/// with equality (`σ = 0`) is an active bound in Theorem 4's count (an active cone face).
#[derive(Clone, Debug, PartialEq)]
pub struct ForceInequalities {
    /// Columns: `p` actuators then `m` internal forces.
    pub columns: usize,
    /// `G`, row-major `rows × columns`.
    pub matrix: Vec<f64>,
    /// `g` (`rows`).
    pub bound: Vec<f64>,
}

impl ForceInequalities {
    /// `G_λ λ ≤ g` on the `m` internal forces alone (`g_lambda` row-major `rows × m`) of a
    /// system with `p` actuators: the torque columns are zero. Errs on sizes that do not
    /// match or entries that are not finite.
    pub fn on_forces(
        actuators: usize,
        forces: usize,
        g_lambda: &[f64],
        bound: &[f64],
    ) -> Result<Self, ToppError> {
        let rows = bound.len();
        if g_lambda.len() != rows * forces {
            return Err(LimitsError::Count {
                quantity: "inequality",
                lower: g_lambda.len(),
                upper: bound.len(),
                expected: rows * forces,
            }
            .into());
        }
        let columns = actuators + forces;
        let mut matrix = vec![0.0; rows * columns];
        for r in 0..rows {
            matrix[r * columns + actuators..(r + 1) * columns]
                .copy_from_slice(&g_lambda[r * forces..(r + 1) * forces]);
        }
        let out = ForceInequalities {
            columns,
            matrix,
            bound: bound.to_vec(),
        };
        out.check()?;
        Ok(out)
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.bound.len()
    }

    /// The largest `(G [τ; λ] − g)ᵢ` over the rows, clipped at 0 (0: every row holds).
    pub fn violation(&self, tau: &[f64], lambda: &[f64]) -> f64 {
        self.matrix
            .chunks(self.columns.max(1))
            .zip(&self.bound)
            .map(|(row, g)| {
                let dot: f64 = row
                    .iter()
                    .zip(tau.iter().chain(lambda))
                    .map(|(a, b)| a * b)
                    .sum();
                dot - g
            })
            .fold(0.0, f64::max)
    }

    /// [`ForceInequalities::check`] and a column per actuator (`p`) and internal force (`m`).
    pub(crate) fn check_for(&self, p: usize, m: usize) -> Result<(), ToppError> {
        self.check()?;
        if self.columns != p + m {
            return Err(LimitsError::InequalityColumns {
                columns: self.columns,
                actuators: p,
                forces: m,
            }
            .into());
        }
        Ok(())
    }

    /// Sizes agree and every entry is finite.
    fn check(&self) -> Result<(), ToppError> {
        if self.matrix.len() != self.rows() * self.columns {
            return Err(LimitsError::Count {
                quantity: "inequality",
                lower: self.matrix.len(),
                upper: self.rows(),
                expected: self.rows() * self.columns,
            }
            .into());
        }
        if let Some(k) = self
            .matrix
            .iter()
            .chain(&self.bound)
            .position(|v| !v.is_finite())
        {
            return Err(LimitsError::NotFinite {
                quantity: "inequality",
                index: k,
            }
            .into());
        }
        Ok(())
    }
}

impl ToppLimits {
    /// The URDF's effort and velocity limits, symmetric. A joint whose file gives none (0)
    /// is an error naming it: pass limits with [`ToppLimits::new`] instead.
    pub fn from_robot(robot: &dyn Dynamics) -> Result<Self, ToppError> {
        let all: Vec<usize> = (0..robot.nv()).collect();
        let l = Self::from_actuated(robot, &all)?;
        Self::new(robot.nv(), l.torque, l.velocity, None)
    }

    /// For a general system whose actuator `k` drives coordinate `actuated[k]` (a floating
    /// base or passive joints left out, [`gendyn_core::Model::actuated_velocities`]): the
    /// URDF's effort limits of those coordinates as the `p` torque bounds, and the velocity
    /// limits of every coordinate — unbounded for an unactuated coordinate whose file gives
    /// none (a free-flyer's). An actuated joint without a positive finite effort or velocity
    /// limit is an error naming it.
    pub fn from_actuated(robot: &dyn Dynamics, actuated: &[usize]) -> Result<Self, ToppError> {
        let n = robot.nv();
        let missing = |i: usize, quantity: &'static str, value: f64| -> ToppError {
            LimitsError::NotInRobotDescription {
                joint: robot.joint_name(i).to_string(),
                quantity,
                value,
            }
            .into()
        };
        let valid = |v: f64| v > 0.0 && v.is_finite();
        let mut effort = Vec::with_capacity(actuated.len());
        for &i in actuated {
            if i >= n {
                return Err(ToppError::Options {
                    name: "actuated coordinates",
                    reason: format!("index {i} is not below nv = {n}"),
                });
            }
            let l = robot.joint_limits(i);
            if !valid(l.effort) {
                return Err(missing(i, "effort", l.effort));
            }
            effort.push(l.effort);
        }
        let mut velocity = Vec::with_capacity(n);
        for i in 0..n {
            let l = robot.joint_limits(i).velocity;
            velocity.push(match (valid(l), actuated.contains(&i)) {
                (true, _) => l,
                (false, true) => return Err(missing(i, "velocity", l)),
                (false, false) => f64::INFINITY,
            });
        }
        Self::general(
            n,
            Bounds::symmetric(&effort),
            None,
            Bounds::symmetric(&velocity),
            None,
        )
    }

    /// Check and bundle bounds for `n` joints: lengths `n`, `lower ≤ upper`, no NaN,
    /// velocity bounds around 0 (the path starts and ends at rest).
    pub fn new(
        n: usize,
        torque: Bounds,
        velocity: Bounds,
        acceleration: Option<Bounds>,
    ) -> Result<Self, ToppError> {
        check_bounds("torque", &torque, n, false)?;
        Self::general(n, torque, None, velocity, acceleration)
    }

    /// The same torque and internal-force bounds with no velocity or acceleration bound
    /// (the setting of McCarthy & Bobrow's Theorem 4).
    pub fn forces_only(mut self) -> Self {
        let n = self.velocity.lower.len();
        self.velocity = Bounds::symmetric(&vec![f64::INFINITY; n]);
        self.acceleration = None;
        self
    }

    /// Bounds for a general system: `torque` per actuator (`p` of them), `internal` per
    /// internal force (`m`), velocity and acceleration per coordinate (`n`).
    pub fn general(
        n: usize,
        torque: Bounds,
        internal: Option<Bounds>,
        velocity: Bounds,
        acceleration: Option<Bounds>,
    ) -> Result<Self, ToppError> {
        check_bounds("torque", &torque, torque.lower.len(), false)?;
        if let Some(f) = &internal {
            check_bounds("internal-force", f, f.lower.len(), false)?;
        }
        check_bounds("velocity", &velocity, n, true)?;
        if let Some(acc) = &acceleration {
            check_bounds("acceleration", acc, n, true)?;
        }
        Ok(ToppLimits {
            torque,
            velocity,
            acceleration,
            internal,
            inequalities: None,
        })
    }

    /// These bounds and the inequalities `G [τ; λ] ≤ g` (for [`solve_general`], which
    /// checks that `G` has a column per actuator and internal force). Errs on sizes that do
    /// not match or entries that are not finite.
    pub fn with_inequalities(mut self, inequalities: ForceInequalities) -> Result<Self, ToppError> {
        inequalities.check()?;
        self.inequalities = Some(inequalities);
        Ok(self)
    }
}

/// `n` lower and `n` upper values, `lower ≤ upper`, no NaN; around 0 if asked (velocities and
/// accelerations: the path starts and ends at rest).
fn check_bounds(
    quantity: &'static str,
    b: &Bounds,
    n: usize,
    around_zero: bool,
) -> Result<(), ToppError> {
    if b.lower.len() != n || b.upper.len() != n {
        return Err(LimitsError::Count {
            quantity,
            lower: b.lower.len(),
            upper: b.upper.len(),
            expected: n,
        }
        .into());
    }
    for j in 0..n {
        let (lower, upper) = (b.lower[j], b.upper[j]);
        if lower.is_nan()
            || upper.is_nan()
            || lower > upper
            || (around_zero && (lower > 0.0 || upper < 0.0))
        {
            return Err(LimitsError::NotAnInterval {
                quantity,
                index: j,
                lower,
                upper,
                around_zero,
            }
            .into());
        }
    }
    Ok(())
}

/// Where the bounds are enforced on each stage `[sᵢ, sᵢ₊₁]` (constant `s̈ = uᵢ`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Discretisation {
    /// At `sᵢ` only (toppra's default): exact at the grid points, unchecked between.
    Collocation,
    /// At `sᵢ` with `(uᵢ, xᵢ)` and at `sᵢ₊₁` with `(uᵢ, xᵢ + 2Δ uᵢ)`: both ends of every
    /// stage, so the torque jump at a switch is inside the bounds on both sides.
    #[default]
    Interpolation,
}

impl Discretisation {
    /// The name the CLI and the Python package use (`interpolation`, `collocation`).
    pub fn name(self) -> &'static str {
        match self {
            Discretisation::Collocation => "collocation",
            Discretisation::Interpolation => "interpolation",
        }
    }
    /// The discretisation called `name` ([`Discretisation::name`]); `Err` says what the
    /// names are.
    pub fn from_name(name: &str) -> Result<Self, String> {
        match name {
            "interpolation" => Ok(Discretisation::Interpolation),
            "collocation" => Ok(Discretisation::Collocation),
            other => Err(format!("`{other}` is not interpolation or collocation")),
        }
    }
}

/// The algorithm of [`solve`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Method {
    /// Reachability analysis (TOPP-RA): backward controllable sets, forward greedy pass.
    #[default]
    Reach,
    /// Bang-bang numerical integration with the maximum velocity curve and its switching
    /// points (McCarthy & Bobrow).
    Integrate,
}

impl Method {
    /// The name the CLI and the Python package use (`reach`, `integrate`).
    pub fn name(self) -> &'static str {
        match self {
            Method::Reach => "reach",
            Method::Integrate => "integrate",
        }
    }
    /// The method called `name` ([`Method::name`]); `Err` says what the names are.
    pub fn from_name(name: &str) -> Result<Self, String> {
        match name {
            "reach" => Ok(Method::Reach),
            "integrate" => Ok(Method::Integrate),
            other => Err(format!("`{other}` is not reach or integrate")),
        }
    }
}

/// Grid refinement of [`solve`] (docs/theory.md §5, "Grid refinement"): the duration on a
/// grid differs from the continuous problem's by a discretisation error that is small on
/// most of a path and large near its singular points (a binding joint whose inertia along
/// the path vanishes, a switch between velocity- and torque-limited arcs), where a coarse
/// stage forces `ṡ` down. The solve compares the starting grid with its every-other-point
/// subgrid, estimates each stage's share of the error from their stage times, bisects the
/// stages that carry most of it, and repeats until the estimate is within `tolerance` of
/// the duration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Refinement {
    /// Relative tolerance on the estimated discretisation error of the duration (default
    /// 0.005: 0.5 %).
    pub tolerance: f64,
    /// The refined grid stops growing at this many stages (default 200 000); the solution
    /// then says it did not converge.
    pub max_stages: usize,
}

impl Default for Refinement {
    fn default() -> Self {
        Refinement {
            tolerance: 0.005,
            max_stages: 200_000,
        }
    }
}

/// Options of [`solve`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ToppOptions {
    /// Number of stages `N` (`N + 1` grid points, uniform in `s`): the starting grid when
    /// refining, the grid otherwise.
    pub stages: usize,
    /// Refine the grid until the duration converges (the default), or `None`: solve on the
    /// uniform grid of `stages` alone, as toppra does (like-with-like comparisons).
    pub refinement: Option<Refinement>,
    /// The algorithm.
    pub method: Method,
    /// Where bounds are enforced.
    pub discretisation: Discretisation,
    /// `ṡ` at the start (≥ 0).
    pub sd_start: f64,
    /// `ṡ` at the end (≥ 0).
    pub sd_end: f64,
}

impl Default for ToppOptions {
    fn default() -> Self {
        ToppOptions {
            stages: 1000,
            refinement: Some(Refinement::default()),
            method: Method::Reach,
            discretisation: Discretisation::Interpolation,
            sd_start: 0.0,
            sd_end: 0.0,
        }
    }
}

/// Why [`solve`] failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ToppError {
    /// The dynamics rejected an input (wrong length, NaN on the path).
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    /// The path has no value at some `s` (a constrained path whose projection fails).
    #[error(transparent)]
    Path(#[from] PathError),
    /// Bad limits.
    #[error("limits: {0}")]
    Limits(#[from] LimitsError),
    /// An option (or the path's domain) out of range.
    #[error("options: {name}: {reason}")]
    Options {
        /// `stages`, `sd_start`, `sd_end` or `path domain`.
        name: &'static str,
        /// What it must be, and what it was.
        reason: String,
    },
    /// No motion along the path satisfies the bounds; `s` is where it fails.
    #[error("infeasible at s = {s:.6}: {reason}")]
    Infeasible {
        /// The path parameter where the problem first fails.
        s: f64,
        /// Why, naming the joint and bound where known.
        reason: String,
    },
}

/// What is wrong with a set of [`ToppLimits`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LimitsError {
    /// [`ToppLimits::from_robot`]: a joint whose robot description gives no positive finite
    /// limit.
    #[error("joint \"{joint}\" has no {quantity} limit in the robot description ({value}); give one explicitly")]
    NotInRobotDescription {
        /// The joint.
        joint: String,
        /// `effort` or `velocity`.
        quantity: &'static str,
        /// The value found.
        value: f64,
    },
    /// Not one lower and one upper value per joint, actuator or constraint row.
    #[error("{quantity} bounds: {lower} lower and {upper} upper values for {expected}")]
    Count {
        /// `torque`, `internal-force`, `velocity` or `acceleration`.
        quantity: &'static str,
        /// Lower values given.
        lower: usize,
        /// Upper values given.
        upper: usize,
        /// Values needed.
        expected: usize,
    },
    /// An entry that is not an interval: NaN, `lower > upper`, or (velocities,
    /// accelerations: the path starts and ends at rest) not containing 0.
    #[error("{quantity} bounds of joint {index}: [{lower}, {upper}] is not {}", if *around_zero { "an interval around 0" } else { "an interval" })]
    NotAnInterval {
        /// `torque`, `internal-force`, `velocity` or `acceleration`.
        quantity: &'static str,
        /// The joint, actuator or constraint row.
        index: usize,
        /// Its lower bound.
        lower: f64,
        /// Its upper bound.
        upper: f64,
        /// Whether the interval must contain 0.
        around_zero: bool,
    },
    /// A value that is not finite.
    #[error("{quantity} entry {index} is not finite")]
    NotFinite {
        /// `inequality`.
        quantity: &'static str,
        /// The entry.
        index: usize,
    },
    /// Inequalities whose columns are not the system's actuators and internal forces.
    #[error("inequalities have {columns} columns for {actuators} actuators and {forces} internal forces")]
    InequalityColumns {
        /// Columns of `G`.
        columns: usize,
        /// Actuators `p`.
        actuators: usize,
        /// Internal forces `m`.
        forces: usize,
    },
    /// Inequalities for [`solve`], whose closed form has no stage LP.
    #[error("inequalities on torques and forces need the stage LP: use solve_general")]
    InequalitiesWithoutSystem,
    /// Internal-force bounds for [`solve`], which has no constraint forces.
    #[error("internal-force bounds need a system with constraint forces: use solve_general")]
    InternalForcesWithoutSystem,
}

/// The path dynamics tabulated on the grid: point `i` at `s[i]`, joint `j` at `[i·n + j]`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct PathTable {
    pub n: usize,
    /// Configuration entries per point (`n` on a vector space).
    pub nq: usize,
    /// Actuators and internal forces (general systems; `p = n`, `m = 0` otherwise).
    pub p: usize,
    pub m: usize,
    /// `B̄` per point (`n × p` column-major), empty for `B = I`; `Āᵀ` per point (`n × m`).
    pub actuation: Vec<f64>,
    pub forces: Vec<f64>,
    /// The internal forces in face coordinates, when the stage LP uses them.
    pub faces: Option<general::FaceCoordinates>,
    pub names: Vec<String>,
    pub s: Vec<f64>,
    pub q: Vec<f64>,
    pub dq: Vec<f64>,
    pub ddq: Vec<f64>,
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    pub c: Vec<f64>,
    /// The cap on `ṡ²`: [`X_MAX`] · max(1, L²) for a domain of length `L`.
    pub x_max: f64,
    /// What the solution should say about its path (position limits left).
    pub warnings: Vec<String>,
}

impl PathTable {
    /// The path dynamics at the points `grid` (increasing, over the path's domain). Points
    /// that `reuse` already holds (same `s`, bit for bit) are copied from it instead of
    /// evaluated: a refined grid costs only its new points. The general system's columns
    /// (`actuation`, `forces`) are left empty, for [`GeneralSystem::tabulate`].
    fn on_grid(
        robot: &mut dyn Dynamics,
        path: &dyn Path,
        grid: Vec<f64>,
        reuse: Option<&PathTable>,
    ) -> Result<Self, ToppError> {
        check_path(robot, path)?;
        let (n, nq) = (robot.nv(), robot.nq());
        let (s0, s1) = path.domain();
        let points = grid.len();
        let len = points * n;
        let mut t = PathTable {
            n,
            nq,
            p: n,
            m: 0,
            actuation: Vec::new(),
            forces: Vec::new(),
            faces: None,
            names: (0..n).map(|j| robot.joint_name(j).to_string()).collect(),
            s: grid,
            q: vec![0.0; points * nq],
            dq: vec![0.0; len],
            ddq: vec![0.0; len],
            a: vec![0.0; len],
            b: vec![0.0; len],
            c: vec![0.0; len],
            x_max: X_MAX * (s1 - s0).powi(2).max(1.0),
            warnings: Vec::new(),
        };
        let mut old = 0;
        // The points not in `reuse`: the path evaluated there now, the dynamics below in
        // one batch (several grid points per pass where the robot has the batch kernel).
        // Reused points come in runs (a refinement bisects a few stages), each copied whole.
        let mut fresh: Vec<usize> = Vec::with_capacity(points);
        let mut i = 0;
        while i < points {
            if let Some(from) = reuse {
                while old < from.s.len() && from.s[old] < t.s[i] {
                    old += 1;
                }
                let run = (0..(points - i).min(from.s.len() - old))
                    .take_while(|&k| from.s[old + k] == t.s[i + k])
                    .count();
                if run > 0 {
                    let (to, src) = (i..i + run, old..old + run);
                    t.q[to.start * nq..to.end * nq]
                        .copy_from_slice(&from.q[src.start * nq..src.end * nq]);
                    for (dst, from) in [
                        (&mut t.dq, &from.dq),
                        (&mut t.ddq, &from.ddq),
                        (&mut t.a, &from.a),
                        (&mut t.b, &from.b),
                        (&mut t.c, &from.c),
                    ] {
                        dst[to.start * n..to.end * n]
                            .copy_from_slice(&from[src.start * n..src.end * n]);
                    }
                    (i, old) = (i + run, old + run);
                    continue;
                }
            }
            let (r, rq) = (i * n..(i + 1) * n, i * nq..(i + 1) * nq);
            path.eval(t.s[i], &mut t.q[rq], &mut t.dq[r.clone()], &mut t.ddq[r])?;
            fresh.push(i);
            i += 1;
        }
        t.tabulate_coefficients(robot, &fresh)?;
        t.check_moves()?;
        t.warnings = t.position_limit_warnings(robot);
        Ok(t)
    }

    /// `a, b, c` at the grid points `fresh` (increasing) from their `q, γ′, γ″`: one
    /// [`Dynamics::path_coefficients_batch`] call, over the table's own rows when every
    /// point is fresh, else over the fresh points gathered. Where the batch errs on a
    /// non-finite path or result, the points are evaluated one by one to name the first
    /// failing `s`.
    fn tabulate_coefficients(
        &mut self,
        robot: &mut dyn Dynamics,
        fresh: &[usize],
    ) -> Result<(), ToppError> {
        let (n, nq) = (self.n, self.nq);
        let batch = if fresh.len() == self.s.len() {
            robot.path_coefficients_batch(
                &self.q,
                &self.dq,
                &self.ddq,
                &mut self.a,
                &mut self.b,
                &mut self.c,
            )
        } else {
            let gather = |v: &[f64], w: usize| -> Vec<f64> {
                fresh
                    .iter()
                    .flat_map(|&i| v[i * w..(i + 1) * w].iter().copied())
                    .collect()
            };
            let (q, dq, ddq) = (
                gather(&self.q, nq),
                gather(&self.dq, n),
                gather(&self.ddq, n),
            );
            let mut abc = [
                vec![0.0; fresh.len() * n],
                vec![0.0; fresh.len() * n],
                vec![0.0; fresh.len() * n],
            ];
            let [a, b, c] = &mut abc;
            let r = robot.path_coefficients_batch(&q, &dq, &ddq, a, b, c);
            if r.is_ok() {
                for (k, &i) in fresh.iter().enumerate() {
                    for (to, from) in [
                        (&mut self.a, &abc[0]),
                        (&mut self.b, &abc[1]),
                        (&mut self.c, &abc[2]),
                    ] {
                        to[i * n..(i + 1) * n].copy_from_slice(&from[k * n..(k + 1) * n]);
                    }
                }
            }
            r
        };
        match batch {
            Ok(()) => Ok(()),
            Err(e @ (DynamicsError::NonFinite { .. } | DynamicsError::NonFiniteResult { .. })) => {
                for &i in fresh {
                    let (r, rq) = (i * n..(i + 1) * n, i * nq..(i + 1) * nq);
                    robot
                        .path_coefficients(
                            &self.q[rq],
                            &self.dq[r.clone()],
                            &self.ddq[r.clone()],
                            &mut self.a[r.clone()],
                            &mut self.b[r.clone()],
                            &mut self.c[r],
                        )
                        .map_err(|e| match e {
                            DynamicsError::NonFinite { .. }
                            | DynamicsError::NonFiniteResult { .. } => ToppError::Infeasible {
                                s: self.s[i],
                                reason: format!("the path is not finite there ({e})"),
                            },
                            e => e.into(),
                        })?;
                }
                // (Not reached: each point finite alone, the batch is too.)
                Err(e.into())
            }
            Err(e) => Err(e.into()),
        }
    }

    /// The table on every other grid point (and the last): the coarser grid the refinement
    /// compares with, without evaluating anything (a general system's face coordinates are
    /// made again for its points). `None` below two stages.
    fn every_other(&self, limits: &ToppLimits) -> Option<PathTable> {
        let last = self.stages();
        if last < 2 {
            return None;
        }
        let mut keep: Vec<usize> = (0..=last).step_by(2).collect();
        if last % 2 == 1 {
            keep.push(last);
        }
        let pick = |v: &[f64], width: usize| -> Vec<f64> {
            let mut out = Vec::with_capacity(keep.len() * width);
            for &i in &keep {
                out.extend_from_slice(&v[i * width..(i + 1) * width]);
            }
            out
        };
        let (n, nq) = (self.n, self.nq);
        let mut sub = PathTable {
            s: keep.iter().map(|&i| self.s[i]).collect(),
            q: pick(&self.q, nq),
            dq: pick(&self.dq, n),
            ddq: pick(&self.ddq, n),
            a: pick(&self.a, n),
            b: pick(&self.b, n),
            c: pick(&self.c, n),
            actuation: if self.actuation.is_empty() {
                Vec::new()
            } else {
                pick(&self.actuation, n * self.p)
            },
            forces: pick(&self.forces, n * self.m),
            faces: None,
            names: self.names.clone(),
            warnings: self.warnings.clone(),
            ..*self
        };
        if self.faces.is_some() {
            sub.faces = general::FaceCoordinates::new(&sub, limits);
        }
        Some(sub)
    }

    /// A path that does not move the robot (`γ′ = 0` at every grid point) has nothing to
    /// time: an error, not the duration of the `ṡ` cap.
    fn check_moves(&self) -> Result<(), ToppError> {
        if self.dq.iter().all(|&d| d == 0.0) {
            return Err(ToppError::Options {
                name: "path",
                reason: "it does not move the robot (γ′ = 0 at every grid point): there is nothing to time".into(),
            });
        }
        Ok(())
    }

    /// Where the path leaves the robot's joint position limits (one-coordinate joints of a
    /// vector-space robot; a joint without limits, or with reversed ones, is not checked):
    /// one warning per joint, at its worst grid point. Not an error: a spline through
    /// waypoints inside the limits can overshoot them slightly between the waypoints, and
    /// toppra, whose problems are compared like with like, does not check either.
    fn position_limit_warnings(&self, robot: &dyn Dynamics) -> Vec<String> {
        if self.nq != self.n {
            return Vec::new();
        }
        let mut warnings = Vec::new();
        for j in 0..self.n {
            let limits = robot.joint_limits(j);
            let (lo, hi) = (limits.lower, limits.upper);
            if lo.is_nan() || hi.is_nan() || lo > hi {
                continue;
            }
            let worst = (0..self.s.len())
                .map(|i| {
                    let q = self.q[i * self.nq + j];
                    ((lo - q).max(q - hi), i, q)
                })
                .fold((0.0, 0, 0.0), |w, c| if c.0 > w.0 { c } else { w });
            if worst.0 > 1e-9 * (1.0 + lo.abs().max(hi.abs()).min(1e300)) {
                warnings.push(format!(
                    "the path leaves joint `{}`'s position limits [{lo}, {hi}]: {} at s = {:.6} ({:.3e} beyond)",
                    self.names[j], worst.2, self.s[worst.1], worst.0
                ));
            }
        }
        warnings
    }

    /// Number of stages.
    pub fn stages(&self) -> usize {
        self.s.len() - 1
    }

    /// Point `i`.
    pub fn point(&self, i: usize) -> Point<'_> {
        let r = i * self.n..(i + 1) * self.n;
        Point {
            a: &self.a[r.clone()],
            b: &self.b[r.clone()],
            c: &self.c[r.clone()],
            dq: &self.dq[r.clone()],
            ddq: &self.ddq[r],
            x_max: self.x_max,
        }
    }
}

/// The fastest motion along `path` within `limits`, from `ṡ = sd_start` to `ṡ = sd_end`.
/// The full solve: the path dynamics on the grid (the robot's generated kernel if it has
/// one), then the chosen algorithm. Errors say where (`s`) and why.
pub fn solve(
    robot: &mut dyn Dynamics,
    path: &dyn Path,
    limits: &ToppLimits,
    options: &ToppOptions,
) -> Result<ToppSolution, ToppError> {
    let n = robot.nv();
    check_options(path, options)?;
    if limits.internal.is_some() {
        return Err(LimitsError::InternalForcesWithoutSystem.into());
    }
    if limits.inequalities.is_some() {
        return Err(LimitsError::InequalitiesWithoutSystem.into());
    }
    let limits = ToppLimits::new(
        n,
        limits.torque.clone(),
        limits.velocity.clone(),
        limits.acceleration.clone(),
    )?;
    // The stages' buffers: `last` holds the last solve's stages (a refinement round copies
    // those it kept), `next` is built. Both are reused by every round and kept for the
    // thread's next solve.
    let (mut next, mut last) = (StageStore::from_thread(), StageStore::from_thread());
    let solved = refine::solve_on_grids(
        uniform_grid(path, options.stages),
        &limits,
        options,
        &mut |grid, reuse| PathTable::on_grid(robot, path, grid, reuse),
        &mut |table, prior| {
            let mut stages = stages::LineStages::new(
                table,
                &limits,
                options.discretisation,
                std::mem::take(&mut next),
                prior.map(|p| (&last, &p.kept[..])),
            );
            let profile = match options.method {
                Method::Reach => reach::solve(table, &mut stages, options, prior),
                Method::Integrate => integrate::solve(table, &limits, &mut stages, options),
            };
            next = std::mem::replace(&mut last, stages.into_store());
            profile
        },
        &mut |table, i| {
            StageStore::point(&table.point(i), &limits)
                .view(0)
                .max_x(None)
                .is_some()
        },
    );
    next.keep_for_thread();
    last.keep_for_thread();
    let (table, profile, grid) = solved?;
    ToppSolution::new(table, limits, *options, profile, grid)
}

/// The fastest motion along `path` for a general system (McCarthy & Bobrow's eqs. 7–11): actuation
/// `B(q)` and internal forces `Āᵀ λ` from `system`, `limits.torque` per actuator,
/// `limits.internal` per force. Each stage is an LP (`crate::lp`); with `B = I` and no
/// internal forces it gives [`solve`]'s answer. The path must satisfy the constraint rows
/// (`A γ′ = 0`): it is not projected.
pub fn solve_general(
    robot: &mut dyn Dynamics,
    path: &dyn Path,
    system: &mut GeneralSystem<'_>,
    limits: &ToppLimits,
    options: &ToppOptions,
) -> Result<ToppSolution, ToppError> {
    let n = robot.nv();
    check_options(path, options)?;
    let (p, m) = (system.actuators(n), system.forces());
    check_bounds("actuator torque", &limits.torque, p, false)?;
    if let Some(b) = &limits.internal {
        check_bounds("internal-force", b, m, false)?;
    }
    if let Some(g) = &limits.inequalities {
        g.check_for(p, m)?;
    }
    let limits = ToppLimits {
        inequalities: limits.inequalities.clone(),
        ..ToppLimits::general(
            n,
            limits.torque.clone(),
            limits.internal.clone(),
            limits.velocity.clone(),
            limits.acceleration.clone(),
        )?
    };
    let mut lp_solves = 0;
    let (table, mut profile, grid) = refine::solve_on_grids(
        uniform_grid(path, options.stages),
        &limits,
        options,
        &mut |grid, reuse| {
            let mut table = PathTable::on_grid(robot, path, grid, reuse)?;
            system.tabulate(robot, &mut table)?;
            table.faces = general::FaceCoordinates::new(&table, &limits);
            Ok(table)
        },
        &mut |table, _| {
            // No answers carried over: the stage LPs warm-start from the last stage's
            // basis, so a stage's answer may differ in its last bits between grids.
            let mut stages = general::LpStages::new(table, &limits, options.discretisation);
            let profile = match options.method {
                Method::Reach => reach::solve(table, &mut stages, options, None),
                Method::Integrate => integrate::solve(table, &limits, &mut stages, options),
            };
            lp_solves += stages.solves;
            profile
        },
        &mut |table, i| {
            // Collocation's stage i is point i's own bounds.
            let mut stages = general::LpStages::new(table, &limits, Discretisation::Collocation);
            stages::Stages::max_x(&mut stages, i, None).is_some()
        },
    )?;
    profile.lp_solves = lp_solves;
    ToppSolution::new(table, limits, *options, profile, grid)
}

/// `stages + 1` evenly spaced points over the path's domain.
fn uniform_grid(path: &dyn Path, stages: usize) -> Vec<f64> {
    let (s0, s1) = path.domain();
    (0..=stages)
        .map(|i| s0 + (s1 - s0) * i as f64 / stages as f64)
        .collect()
}

/// Check the options and the path's domain.
fn check_options(path: &dyn Path, options: &ToppOptions) -> Result<(), ToppError> {
    if options.stages == 0 {
        return Err(ToppError::Options {
            name: "stages",
            reason: "must be at least 1, got 0".into(),
        });
    }
    if let Some(r) = &options.refinement {
        if !(r.tolerance > 0.0 && r.tolerance.is_finite()) {
            return Err(ToppError::Options {
                name: "refinement tolerance",
                reason: format!("must be finite and > 0, got {}", r.tolerance),
            });
        }
        if r.max_stages < options.stages {
            return Err(ToppError::Options {
                name: "refinement max_stages",
                reason: format!(
                    "must be at least the starting grid's {} stages, got {}",
                    options.stages, r.max_stages
                ),
            });
        }
    }
    for (what, v) in [("sd_start", options.sd_start), ("sd_end", options.sd_end)] {
        if !(v >= 0.0 && v.is_finite()) {
            return Err(ToppError::Options {
                name: what,
                reason: format!("must be finite and ≥ 0, got {v}"),
            });
        }
    }
    let (s0, s1) = path.domain();
    if !(s0.is_finite() && s1.is_finite() && s1 > s0) {
        return Err(ToppError::Options {
            name: "path domain",
            reason: format!("[{s0}, {s1}] is empty or not finite"),
        });
    }
    Ok(())
}

/// What an algorithm returns: `x = ṡ²` at the grid points, `u = s̈` per stage, the upper
/// envelope it respected (controllable sets, or the integrated backward profiles), and the
/// switching points it used.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Profile {
    pub x: Vec<f64>,
    pub u: Vec<f64>,
    pub envelope: Vec<(f64, f64)>,
    pub switching: Vec<SwitchingPoint>,
    pub lp_solves: usize,
}

/// The row index of the move to the next stage (`x + 2Δu ∈ K_{i+1}`).
pub(crate) const TRANSITION: u32 = u32::MAX;

/// Words for a stage row, for error messages.
pub(crate) fn describe_row(row: u32, n: usize, names: &dyn Fn(usize) -> String) -> String {
    if row == TRANSITION {
        return "reaching the next stage's controllable set".into();
    }
    let (group, j) = row_kind(row, n);
    let what = if group % 2 == 0 {
        "torque"
    } else {
        "acceleration"
    };
    let at = if group < 2 { "" } else { " at the stage's end" };
    format!("the {what} bound of joint {}{at}", names(j))
}

/// Why point `i` admits no motion at all: which bounds conflict at `ṡ = 0`.
pub(crate) fn diagnose_point(table: &PathTable, limits: &ToppLimits, i: usize) -> String {
    let n = table.n;
    let name = |j: usize| format!("\"{}\"", table.names[j]);
    let store = StageStore::point(&table.point(i), limits);
    let view = store.view(0);
    if let Some(row) = view.violated {
        return format!(
            "{} cannot hold the robot still on the path (the joint has no inertia along it there)",
            describe_row(row, n, &name)
        );
    }
    if view.x_lo > view.x_hi {
        return format!(
            "the bounds need ṡ² ≥ {:.6e} but the velocity bounds allow at most {:.6e}",
            view.x_lo, view.x_hi
        );
    }
    let (u_lo, u_hi) = view.u_interval(view.x_lo, None);
    match view.binding_rows(view.x_lo, None) {
        (Some(lo), Some(hi)) if u_lo > u_hi => format!(
            "even at the slowest ṡ, {} needs s̈ ≥ {u_lo:.9} but {} allows s̈ ≤ {u_hi:.9}, \
             {:.3e} less (gravity beyond the torque bounds?)",
            describe_row(lo, n, &name),
            describe_row(hi, n, &name),
            u_lo - u_hi
        ),
        // Not empty at this point alone, but too narrow to go on from it: say so rather than
        // print two bounds that look compatible.
        (Some(lo), Some(hi)) => format!(
            "even at the slowest ṡ, only s̈ in [{u_lo:.9}, {u_hi:.9}] (width {:.3e}) is left \
             between {} and {}, too narrow to move on from here (the bounds nearly conflict: \
             gravity at the torque bounds?)",
            u_hi - u_lo,
            describe_row(lo, n, &name),
            describe_row(hi, n, &name)
        ),
        _ => "the bounds admit no motion there".into(),
    }
}
