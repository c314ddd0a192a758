//! Time-optimal motion along a path (DESIGN.md §5.4, seed 002), first pieces: the path
//! dynamics `τ = a(s) s̈ + b(s) ṡ² + c(s)` and the interval of admissible `s̈` at `(s, ṡ)`
//! for a fully actuated robot (seed eqs. 6–11 with `B` invertible and no internal forces).
//!
//! Damping is left out of the path dynamics: a viscous term `D q̇ = D γ′ ṡ` is linear in
//! `ṡ`, which breaks the `(s̈, ṡ²)` structure the algorithms rely on (as in toppra and the
//! seed); leave torque margin for it, or compensate it at run time.

// Index loops over joints read as the formulas do.
#![allow(clippy::needless_range_loop)]

use crate::dynamics::Dynamics;
use crate::error::DynamicsError;
use crate::path::Path;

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

    /// Evaluate at `s` through any [`Dynamics`]: `a = M γ′`, `c = g(γ)`,
    /// `b = RNEA(γ, γ′, γ″) − g(γ)` (RNEA with `q̇ = γ′`, `q̈ = γ″` is `M γ″ + C γ′ + g`).
    /// `work` holds `n² + n` scratch values.
    pub fn evaluate(
        &mut self,
        robot: &mut dyn Dynamics,
        path: &dyn Path,
        s: f64,
        q: &mut [f64],
        work: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let n = robot.nv();
        if path.dof() != n {
            return Err(DynamicsError::Dimension {
                name: "path coordinates",
                got: path.dof(),
                expected: n,
            });
        }
        crate::algo::check_len("path dynamics work", work, n * n + n)?;
        path.eval(s, q, &mut self.dq, &mut self.ddq);
        let (m, rest) = work.split_at_mut(n * n);
        robot.mass_matrix(q, m)?;
        robot.gravity_torque(q, &mut self.c)?;
        robot.inverse_dynamics(q, &self.dq, &self.ddq, &mut rest[..n])?;
        for i in 0..n {
            self.a[i] = (0..n).map(|k| m[i + n * k] * self.dq[k]).sum();
            self.b[i] = rest[i] - self.c[i];
        }
        Ok(())
    }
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

/// The largest `ṡ` the joint velocity bounds allow at a point: `min |vᵢ| / |γ′ᵢ|` over the
/// joints that move along the path (∞ if none does).
pub fn velocity_limit(pd: &PathDynamics, velocity: &[f64]) -> f64 {
    pd.dq
        .iter()
        .zip(velocity)
        .filter(|(d, _)| d.abs() > 0.0)
        .map(|(d, v)| v.abs() / d.abs())
        .fold(f64::INFINITY, f64::min)
}

/// The maximum velocity curve at one point: the largest `ṡ` for which an admissible `s̈`
/// exists under the torque (and acceleration) bounds, and the velocity bounds allow
/// (`velocity_limit`). With `ṡ = 0` infeasible (the robot cannot even hold still on the
/// path, e.g. gravity beyond the torque bounds) `None`. Feasibility in `ṡ²` is an interval
/// `[0, ṡ²_max]` when every `aᵢ ≠ 0` (the bounds are affine in `(s̈, ṡ²)`, so the feasible set
/// is convex); found by bracketing and bisection on `ṡ²` to `rel_tol`. Where nothing limits
/// `ṡ` (no joint moves along the path and the torques allow any speed) it returns 1e6.
pub fn maximum_velocity(
    pd: &PathDynamics,
    torque: &Bounds,
    acceleration: Option<&Bounds>,
    velocity: &[f64],
    rel_tol: f64,
) -> Option<f64> {
    let feasible = |sd2: f64| acceleration_interval(pd, sd2.sqrt(), torque, acceleration).is_some();
    if !feasible(0.0) {
        return None;
    }
    let cap = velocity_limit(pd, velocity);
    let cap2 = cap * cap;
    // Bracket: double until infeasible (or past the velocity cap).
    let mut hi = 1.0f64;
    while feasible(hi) && hi < cap2 {
        hi *= 4.0;
        if hi > 1e12 {
            return Some(cap.min(1e6));
        }
    }
    if hi >= cap2 && feasible(cap2) {
        return Some(cap);
    }
    let mut lo = 0.0f64;
    while hi - lo > rel_tol * hi {
        let mid = 0.5 * (lo + hi);
        if feasible(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(lo.sqrt().min(cap))
}
