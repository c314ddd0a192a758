//! The configuration space as a Lie group (docs/theory.md §1): each joint's configuration
//! lives on its own group — `ℝ` for one-coordinate joints, `SE(2)` for planar joints,
//! `SO(3)` for spherical joints, `SE(3)` for free-flyers — and velocities in its tangent
//! space, expressed in the child frame (Pinocchio's conventions).
//!
//! `integrate(q, v) = q ⊕ v` is the right-trivialised exponential map (`M·exp(v)` per
//! joint), `difference(q0, q1) = q1 ⊖ q0` its inverse (`log(M0⁻¹ M1)`), so
//! `difference(q, integrate(q, v)) = v` for rotations below π. The Jacobians of `integrate`
//! map tangent vectors at `q` (resp. `v`) to tangent vectors at the result, as Pinocchio's
//! `dIntegrate`. Every formula with a `1/θ` has its Taylor form below a small angle, so the
//! results are exact to rounding near zero rotation.
//!
//! Slices: `q` is `nq` long, `v` and the `nv × nv` Jacobians (column-major, block
//! diagonal) are `nv` long; lengths are checked.

use crate::algo::check_len;
use crate::error::DynamicsError;
use crate::model::{JointKind, Model};
use crate::random::SplitMix64;
use crate::scalar::Scalar;
use crate::spatial::{Mat3, Vec3};

/// Below this angle (rad) expressions that are only `0/0` at zero (`sin θ/θ`, `(1 − cos θ)/θ`
/// written as `2 sin²(θ/2)/θ`, `θ cot θ`) use their Taylor form; the first dropped term is
/// below `θ⁴/120 ≈ 1e-18`.
const TINY_ANGLE: f64 = 1e-4;

/// Below this angle (rad) expressions whose closed form cancels (`(θ − sin θ)/θ³` and the
/// SE(3) coefficients) use their Taylor form, kept to the `θ⁸` term (truncation below
/// `1e-19` at the switch, where the closed forms have lost at most `1e-10` relative
/// accuracy on terms of order `θ⁴`, i.e. rounding).
const SERIES_ANGLE: f64 = 0.1;

/// Where a joint's entries are: all the Lie-group operations need of a joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct JointSpan {
    /// Its kind.
    pub kind: JointKind,
    /// Its first configuration entry.
    pub idx_q: usize,
    /// Its first velocity entry.
    pub idx_v: usize,
}

/// A configuration space: the joints' spans and the totals. [`Model`] is one; so is the
/// [`Layout`] a generated robot carries as a constant.
pub trait ConfigurationSpace {
    /// Every joint's span, in joint order.
    fn joint_spans(&self) -> &[JointSpan];
    /// Number of configuration entries.
    fn nq(&self) -> usize;
    /// Number of velocity entries.
    fn nv(&self) -> usize;
}

/// A configuration space by its spans (what generated robots and
/// [`Dynamics::configuration_space`](crate::Dynamics::configuration_space) hand out).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout<'a> {
    /// Every joint's span.
    pub spans: &'a [JointSpan],
    /// Number of configuration entries.
    pub nq: usize,
    /// Number of velocity entries.
    pub nv: usize,
}

impl ConfigurationSpace for Layout<'_> {
    fn joint_spans(&self) -> &[JointSpan] {
        self.spans
    }
    fn nq(&self) -> usize {
        self.nq
    }
    fn nv(&self) -> usize {
        self.nv
    }
}

impl ConfigurationSpace for Model {
    fn joint_spans(&self) -> &[JointSpan] {
        &self.spans
    }
    fn nq(&self) -> usize {
        Model::nq(self)
    }
    fn nv(&self) -> usize {
        Model::nv(self)
    }
}

/// How far a quaternion's norm may be from 1 before a checked entry point rejects it.
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-6;

/// The neutral configuration: zero for one-coordinate and planar joints, the identity
/// quaternion `[0, 0, 0, 1]` (and zero position) for spherical joints and free-flyers.
pub fn neutral(space: &impl ConfigurationSpace) -> Vec<f64> {
    let mut q = vec![0.0; space.nq()];
    for j in space.joint_spans() {
        if let Some(o) = j.kind.quaternion_offset() {
            q[j.idx_q + o + 3] = 1.0;
        }
    }
    q
}

/// Normalise every quaternion of `q` in place (a zero quaternion becomes the identity).
pub fn normalize(space: &impl ConfigurationSpace, q: &mut [f64]) -> Result<(), DynamicsError> {
    check_len("q", q, space.nq())?;
    for j in space.joint_spans() {
        if let Some(o) = j.kind.quaternion_offset() {
            let x = &mut q[j.idx_q + o..j.idx_q + o + 4];
            let n = x.iter().map(|a| a * a).sum::<f64>().sqrt();
            if n > 0.0 {
                x.iter_mut().for_each(|a| *a /= n);
            } else {
                x.copy_from_slice(&[0.0, 0.0, 0.0, 1.0]);
            }
        }
    }
    Ok(())
}

/// Check a configuration for the numeric entry points: length `nq`, every entry finite, and
/// every quaternion unit to [`QUATERNION_NORM_TOLERANCE`] (the error names the joint).
/// Returns `q` itself when the model has no quaternion, else `q` copied into `unit` with its
/// quaternions normalised (`unit` must be `nq` long; nothing allocates).
pub fn checked_configuration<'a>(
    model: &Model,
    q: &'a [f64],
    unit: &'a mut [f64],
) -> Result<&'a [f64], DynamicsError> {
    crate::dynamics::check_input("q", q, model.nq())?;
    if model.is_one_coordinate_per_joint() {
        return Ok(q);
    }
    check_len("configuration buffer", unit, model.nq())?;
    unit.copy_from_slice(q);
    for j in model.joints() {
        if let Some(o) = j.kind.quaternion_offset() {
            let x = &mut unit[j.idx_q + o..j.idx_q + o + 4];
            let n = x.iter().map(|a| a * a).sum::<f64>().sqrt();
            if (n - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
                return Err(DynamicsError::NonUnitQuaternion {
                    joint: j.name.clone(),
                    norm: n,
                });
            }
            x.iter_mut().for_each(|a| *a /= n);
        }
    }
    Ok(unit)
}

/// The fixed-size form of [`checked_configuration`] for generated robots: length `NQ`,
/// finite, and each quaternion (`(start in q, joint name)` in `quaternions`) unit to
/// [`QUATERNION_NORM_TOLERANCE`]; returns the configuration with its quaternions
/// normalised, by value (no allocation).
#[inline]
pub fn checked_configuration_vector<const NQ: usize>(
    q: &[f64],
    quaternions: &[(usize, &'static str)],
) -> Result<nalgebra::SVector<f64, NQ>, DynamicsError> {
    let mut unit = *crate::dynamics::checked_vector::<NQ>("q", q)?;
    for &(k, joint) in quaternions {
        let n = (unit[k] * unit[k]
            + unit[k + 1] * unit[k + 1]
            + unit[k + 2] * unit[k + 2]
            + unit[k + 3] * unit[k + 3])
            .sqrt();
        if (n - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
            return Err(DynamicsError::NonUnitQuaternion {
                joint: joint.to_string(),
                norm: n,
            });
        }
        for a in 0..4 {
            unit[k + a] /= n;
        }
    }
    Ok(unit)
}

/// The tangent map at `q`: for each velocity entry `k`, the configuration entries `i` that
/// `q ⊕ δ` moves to first order with `δ = δₖ eₖ`, and `∂qᵢ/∂δₖ` at `δ = 0` (a unit
/// quaternion moves by `½ q ⊗ (eₖ, 0)`, a free-flyer's position by the rotation's column `k`,
/// a planar position by the rotated unit vector). So `∂f(q ⊕ δ)/∂δ = Σᵢ ∂f/∂qᵢ · ∂qᵢ/∂δ`:
/// how derivatives in the tangent space are taken from derivatives in `q` (the generator
/// seeds its forward sweeps with these). Generic over the scalar; one coordinate joints
/// give `[(idx_q, 1)]`. `q` must be `nq` long.
pub fn tangent_map<S: Scalar>(space: &impl ConfigurationSpace, q: &[S]) -> Vec<Vec<(usize, S)>> {
    let half = S::from_f64(0.5);
    let mut cols = Vec::with_capacity(space.nv());
    // ½ q ⊗ (e_k, 0) for the quaternion starting at o: rows (x, y, z, w).
    let quaternion_cols = |o: usize, cols: &mut Vec<Vec<(usize, S)>>| {
        let (x, y, z, w) = (
            q[o] * half,
            q[o + 1] * half,
            q[o + 2] * half,
            q[o + 3] * half,
        );
        cols.push(vec![(o, w), (o + 1, z), (o + 2, -y), (o + 3, -x)]);
        cols.push(vec![(o, -z), (o + 1, w), (o + 2, x), (o + 3, -y)]);
        cols.push(vec![(o, y), (o + 1, -x), (o + 2, w), (o + 3, -z)]);
    };
    for j in space.joint_spans() {
        let k = j.idx_q;
        match j.kind {
            JointKind::Revolute | JointKind::Continuous | JointKind::Prismatic => {
                cols.push(vec![(k, S::one())]);
            }
            JointKind::Planar => {
                let (s, c) = q[k + 2].sin_cos();
                cols.push(vec![(k, c), (k + 1, s)]);
                cols.push(vec![(k, -s), (k + 1, c)]);
                cols.push(vec![(k + 2, S::one())]);
            }
            JointKind::Spherical => quaternion_cols(k, &mut cols),
            JointKind::FreeFlyer => {
                let r = crate::model::quaternion_rotation([q[k + 3], q[k + 4], q[k + 5], q[k + 6]]);
                for c in 0..3 {
                    cols.push((0..3).map(|row| (k + row, r.0[row][c])).collect());
                }
                quaternion_cols(k + 3, &mut cols);
            }
        }
    }
    cols
}

/// A random configuration from `rng`: one-coordinate joints uniform within their limits
/// (an unbounded or empty range is `±π` rad or `±1` m), planar positions in `[−1, 1]²` and
/// angles in `[−π, π)`, free-flyer positions in `[−1, 1]³`, quaternions uniform on the
/// sphere (Shoemake).
pub fn random_configuration(model: &Model, rng: &mut SplitMix64) -> Vec<f64> {
    let mut q = neutral(model);
    let pi = std::f64::consts::PI;
    for j in model.joints() {
        let k = j.idx_q;
        match j.kind {
            JointKind::Revolute | JointKind::Continuous | JointKind::Prismatic => {
                let range = if j.is_rotational() { pi } else { 1.0 };
                let (lo, hi) = (j.limits.lower.max(-range), j.limits.upper.min(range));
                let (lo, hi) = if hi > lo { (lo, hi) } else { (-range, range) };
                q[k] = rng.range(lo, hi);
            }
            JointKind::Planar => {
                q[k] = rng.range(-1.0, 1.0);
                q[k + 1] = rng.range(-1.0, 1.0);
                q[k + 2] = rng.range(-pi, pi);
            }
            JointKind::Spherical => q[k..k + 4].copy_from_slice(&random_quaternion(rng)),
            JointKind::FreeFlyer => {
                for x in &mut q[k..k + 3] {
                    *x = rng.range(-1.0, 1.0);
                }
                q[k + 3..k + 7].copy_from_slice(&random_quaternion(rng));
            }
        }
    }
    q
}

/// `q ⊕ v`: each joint's configuration moved by its velocity entries for unit time
/// (`M·exp(v)`); quaternions are normalised after the step.
pub fn integrate(
    space: &impl ConfigurationSpace,
    q: &[f64],
    v: &[f64],
    out: &mut [f64],
) -> Result<(), DynamicsError> {
    check_len("q", q, space.nq())?;
    check_len("v", v, space.nv())?;
    check_len("out", out, space.nq())?;
    for j in space.joint_spans() {
        let (iq, iv) = (j.idx_q, j.idx_v);
        match j.kind {
            JointKind::Revolute | JointKind::Continuous | JointKind::Prismatic => {
                out[iq] = q[iq] + v[iv];
            }
            JointKind::Planar => {
                let (x, y, th) = (q[iq], q[iq + 1], q[iq + 2]);
                let w = v[iv + 2];
                let (vx, vy) = se2_v_times(w, v[iv], v[iv + 1]);
                let (s, c) = th.sin_cos();
                out[iq] = x + c * vx - s * vy;
                out[iq + 1] = y + s * vx + c * vy;
                out[iq + 2] = th + w;
            }
            JointKind::Spherical => {
                let quat = quat_at(q, iq);
                let w = Vec3([v[iv], v[iv + 1], v[iv + 2]]);
                out[iq..iq + 4].copy_from_slice(&unit(quat_mul(quat, quat_exp(w))));
            }
            JointKind::FreeFlyer => {
                let quat = quat_at(q, iq + 3);
                let lin = Vec3([v[iv], v[iv + 1], v[iv + 2]]);
                let w = Vec3([v[iv + 3], v[iv + 4], v[iv + 5]]);
                let r = crate::model::quaternion_rotation(quat);
                let dp = r.mul_vec(so3_left_jacobian(w).mul_vec(lin));
                for a in 0..3 {
                    out[iq + a] = q[iq + a] + dp.0[a];
                }
                out[iq + 3..iq + 7].copy_from_slice(&unit(quat_mul(quat, quat_exp(w))));
            }
        }
    }
    Ok(())
}

/// `q1 ⊖ q0`: the velocity that [`integrate`] takes from `q0` to `q1` in unit time
/// (`log(M0⁻¹ M1)`; the shorter rotation, angle in `[0, π]`; planar angles are not
/// wrapped, as one-coordinate angles are not).
pub fn difference(
    space: &impl ConfigurationSpace,
    q0: &[f64],
    q1: &[f64],
    v: &mut [f64],
) -> Result<(), DynamicsError> {
    check_len("q0", q0, space.nq())?;
    check_len("q1", q1, space.nq())?;
    check_len("v", v, space.nv())?;
    for j in space.joint_spans() {
        let (iq, iv) = (j.idx_q, j.idx_v);
        match j.kind {
            JointKind::Revolute | JointKind::Continuous | JointKind::Prismatic => {
                v[iv] = q1[iq] - q0[iq];
            }
            JointKind::Planar => {
                let w = q1[iq + 2] - q0[iq + 2];
                let (s, c) = q0[iq + 2].sin_cos();
                let (dx, dy) = (q1[iq] - q0[iq], q1[iq + 1] - q0[iq + 1]);
                // R0ᵀ (p1 − p0), then V(ω)⁻¹.
                let (lx, ly) = (c * dx + s * dy, -s * dx + c * dy);
                let (vx, vy) = se2_v_inverse_times(w, lx, ly);
                v[iv] = vx;
                v[iv + 1] = vy;
                v[iv + 2] = w;
            }
            JointKind::Spherical => {
                let w = quat_log(quat_mul(quat_conj(quat_at(q0, iq)), quat_at(q1, iq)));
                v[iv..iv + 3].copy_from_slice(&w.0);
            }
            JointKind::FreeFlyer => {
                let quat0 = quat_at(q0, iq + 3);
                let w = quat_log(quat_mul(quat_conj(quat0), quat_at(q1, iq + 3)));
                let r0 = crate::model::quaternion_rotation(quat0);
                let dp = Vec3([
                    q1[iq] - q0[iq],
                    q1[iq + 1] - q0[iq + 1],
                    q1[iq + 2] - q0[iq + 2],
                ]);
                let lin = so3_left_jacobian_inverse(w).mul_vec(r0.tr_mul_vec(dp));
                v[iv..iv + 3].copy_from_slice(&lin.0);
                v[iv + 3..iv + 6].copy_from_slice(&w.0);
            }
        }
    }
    Ok(())
}

/// The Jacobians of [`integrate`] at `(q, v)`: `d_dq` with respect to `q` (tangent at `q` →
/// tangent at `q ⊕ v`: `Ad(exp(v)⁻¹)` per joint) and `d_dv` with respect to `v` (the right
/// Jacobian of `exp`), each `nv × nv` column-major and block diagonal. They do not depend on
/// `q` (only its length is checked).
pub fn integrate_jacobians(
    space: &impl ConfigurationSpace,
    q: &[f64],
    v: &[f64],
    d_dq: &mut [f64],
    d_dv: &mut [f64],
) -> Result<(), DynamicsError> {
    let n = space.nv();
    check_len("q", q, space.nq())?;
    check_len("v", v, n)?;
    check_len("d_dq", d_dq, n * n)?;
    check_len("d_dv", d_dv, n * n)?;
    d_dq.fill(0.0);
    d_dv.fill(0.0);
    for j in space.joint_spans() {
        let k = j.idx_v;
        let put = |m: &mut [f64], r: usize, c: usize, x: f64| m[(k + r) + n * (k + c)] = x;
        match j.kind {
            JointKind::Revolute | JointKind::Continuous | JointKind::Prismatic => {
                put(d_dq, 0, 0, 1.0);
                put(d_dv, 0, 0, 1.0);
            }
            JointKind::Planar => {
                let (rx, ry, w) = (v[k], v[k + 1], v[k + 2]);
                let (s, c) = w.sin_cos();
                // exp(v) = (R(ω), p); Ad(exp(v)⁻¹) = [[Rᵀ, (−Rᵀp) rotated], [0, 1]].
                let (px, py) = se2_v_times(w, rx, ry);
                let (ix, iy) = (-(c * px + s * py), -(-s * px + c * py));
                let ad = [[c, s, iy], [-s, c, -ix], [0.0, 0.0, 1.0]];
                let (a, b) = (sinc(w), one_minus_cos_over(w));
                let (cc, dd) = (theta_minus_sin_over_sq(w), one_minus_cos_over_sq(w));
                let jr = [
                    [a, b, rx * cc - ry * dd],
                    [-b, a, rx * dd + ry * cc],
                    [0.0, 0.0, 1.0],
                ];
                for r in 0..3 {
                    for cidx in 0..3 {
                        put(d_dq, r, cidx, ad[r][cidx]);
                        put(d_dv, r, cidx, jr[r][cidx]);
                    }
                }
            }
            JointKind::Spherical => {
                let w = Vec3([v[k], v[k + 1], v[k + 2]]);
                let rt = crate::model::quaternion_rotation(quat_exp(w)).transpose();
                let jr = so3_left_jacobian(Vec3([-w.0[0], -w.0[1], -w.0[2]]));
                for r in 0..3 {
                    for c in 0..3 {
                        put(d_dq, r, c, rt.0[r][c]);
                        put(d_dv, r, c, jr.0[r][c]);
                    }
                }
            }
            JointKind::FreeFlyer => {
                let rho = Vec3([v[k], v[k + 1], v[k + 2]]);
                let w = Vec3([v[k + 3], v[k + 4], v[k + 5]]);
                // exp(v) = (R, p = J_l(ω) ρ); Ad((R, p)⁻¹) = [[Rᵀ, −Rᵀ[p]×], [0, Rᵀ]].
                let rt = crate::model::quaternion_rotation(quat_exp(w)).transpose();
                let p = so3_left_jacobian(w).mul_vec(rho);
                let top_right = rt.mul_mat(&Mat3::skew(p)).scale(-1.0);
                let minus_w = Vec3([-w.0[0], -w.0[1], -w.0[2]]);
                let minus_rho = Vec3([-rho.0[0], -rho.0[1], -rho.0[2]]);
                let jr = so3_left_jacobian(minus_w);
                let q_r = se3_q(minus_rho, minus_w);
                for r in 0..3 {
                    for c in 0..3 {
                        put(d_dq, r, c, rt.0[r][c]);
                        put(d_dq, r, c + 3, top_right.0[r][c]);
                        put(d_dq, r + 3, c + 3, rt.0[r][c]);
                        put(d_dv, r, c, jr.0[r][c]);
                        put(d_dv, r, c + 3, q_r.0[r][c]);
                        put(d_dv, r + 3, c + 3, jr.0[r][c]);
                    }
                }
            }
        }
    }
    Ok(())
}

// ---- SO(3), SE(2), SE(3) pieces ----------------------------------------------------------

fn quat_at(q: &[f64], k: usize) -> [f64; 4] {
    [q[k], q[k + 1], q[k + 2], q[k + 3]]
}

fn unit(x: [f64; 4]) -> [f64; 4] {
    let n = x.iter().map(|a| a * a).sum::<f64>().sqrt();
    x.map(|a| a / n)
}

/// Hamilton product of `[x, y, z, w]` quaternions.
fn quat_mul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    let [ax, ay, az, aw] = a;
    let [bx, by, bz, bw] = b;
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

fn quat_conj(a: [f64; 4]) -> [f64; 4] {
    [-a[0], -a[1], -a[2], a[3]]
}

/// The unit quaternion of the rotation vector `w`.
fn quat_exp(w: Vec3<f64>) -> [f64; 4] {
    let t2 = w.dot(w);
    let t = t2.sqrt();
    // sin(θ/2)/θ and cos(θ/2).
    let (k, c) = if t < TINY_ANGLE {
        (0.5 - t2 / 48.0, 1.0 - t2 / 8.0)
    } else {
        let (s, c) = (0.5 * t).sin_cos();
        (s / t, c)
    };
    [k * w.0[0], k * w.0[1], k * w.0[2], c]
}

/// The rotation vector (angle in `[0, π]`) of a unit quaternion.
fn quat_log(a: [f64; 4]) -> Vec3<f64> {
    let a = if a[3] < 0.0 { a.map(|x| -x) } else { a };
    let u = Vec3([a[0], a[1], a[2]]);
    let n = u.dot(u).sqrt();
    let w = a[3];
    // θ/sin(θ/2) with θ = 2 atan2(n, w): the series in r = n/w for small rotations.
    let k = if n < TINY_ANGLE * w {
        let r2 = (n / w) * (n / w);
        (2.0 / w) * (1.0 - r2 / 3.0)
    } else {
        2.0 * n.atan2(w) / n
    };
    u.scale(k)
}

/// A uniform random unit quaternion (Shoemake's method).
fn random_quaternion(rng: &mut SplitMix64) -> [f64; 4] {
    let (u1, u2, u3) = (rng.uniform(), rng.uniform(), rng.uniform());
    let tau = 2.0 * std::f64::consts::PI;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    let (s2, c2) = (tau * u2).sin_cos();
    let (s3, c3) = (tau * u3).sin_cos();
    [a * s2, a * c2, b * s3, b * c3]
}

/// `sin θ / θ`.
fn sinc(t: f64) -> f64 {
    if t.abs() < TINY_ANGLE {
        1.0 - t * t / 6.0
    } else {
        t.sin() / t
    }
}

/// `(1 − cos θ) / θ²`, as `2 sin²(θ/2)/θ²` (no cancellation).
fn one_minus_cos_over_sq(t: f64) -> f64 {
    if t.abs() < TINY_ANGLE {
        0.5 - t * t / 24.0
    } else {
        let s = (0.5 * t).sin();
        2.0 * s * s / (t * t)
    }
}

/// `(1 − cos θ) / θ`.
fn one_minus_cos_over(t: f64) -> f64 {
    t * one_minus_cos_over_sq(t)
}

/// `(θ − sin θ) / θ³`.
fn theta_minus_sin_over_cube(t: f64) -> f64 {
    let t2 = t * t;
    if t.abs() < SERIES_ANGLE {
        1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0 - t2 * t2 * t2 / 362_880.0
            + t2 * t2 * t2 * t2 / 39_916_800.0
    } else {
        (t - t.sin()) / (t2 * t)
    }
}

/// `(θ − sin θ) / θ²`.
fn theta_minus_sin_over_sq(t: f64) -> f64 {
    t * theta_minus_sin_over_cube(t)
}

/// `V(ω) (vx, vy)` of SE(2): `V = [[sin ω/ω, −(1 − cos ω)/ω], [(1 − cos ω)/ω, sin ω/ω]]`.
fn se2_v_times(w: f64, vx: f64, vy: f64) -> (f64, f64) {
    let (a, b) = (sinc(w), one_minus_cos_over(w));
    (a * vx - b * vy, b * vx + a * vy)
}

/// `V(ω)⁻¹ (x, y)` of SE(2): `(ω/2) [[cot(ω/2), 1], [−1, cot(ω/2)]]`.
fn se2_v_inverse_times(w: f64, x: f64, y: f64) -> (f64, f64) {
    let h = 0.5 * w;
    // (ω/2) cot(ω/2)
    let a = if h.abs() < TINY_ANGLE {
        1.0 - h * h / 3.0
    } else {
        h * h.cos() / h.sin()
    };
    (a * x + h * y, -h * x + a * y)
}

/// The left Jacobian of SO(3), `J_l(ω) = I + (1 − cos θ)/θ² [ω]× + (θ − sin θ)/θ³ [ω]×²`;
/// it is also `V(ω)` of SE(3), and `J_r(ω) = J_l(−ω)`.
fn so3_left_jacobian(w: Vec3<f64>) -> Mat3<f64> {
    let t2 = w.dot(w);
    let (a, b) = so3_coefficients(t2);
    let k = Mat3::skew(w);
    Mat3::identity()
        .add(&k.scale(a))
        .add(&k.mul_mat(&k).scale(b))
}

/// `J_l(ω)⁻¹ = I − ½ [ω]× + (1/θ²)(1 − θ sin θ / (2(1 − cos θ))) [ω]×²`.
fn so3_left_jacobian_inverse(w: Vec3<f64>) -> Mat3<f64> {
    // (1 − x cot x)/θ² with x = θ/2.
    let t2 = w.dot(w);
    let c = if t2 < SERIES_ANGLE * SERIES_ANGLE {
        1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30_240.0 + t2 * t2 * t2 / 1_209_600.0
    } else {
        let x = 0.5 * t2.sqrt();
        (1.0 - x * x.cos() / x.sin()) / t2
    };
    let k = Mat3::skew(w);
    Mat3::identity()
        .add(&k.scale(-0.5))
        .add(&k.mul_mat(&k).scale(c))
}

/// `((1 − cos θ)/θ², (θ − sin θ)/θ³)` from `θ²`.
fn so3_coefficients(t2: f64) -> (f64, f64) {
    let t = t2.sqrt();
    (one_minus_cos_over_sq(t), theta_minus_sin_over_cube(t))
}

/// The off-diagonal block `Q(ρ, φ)` of SE(3)'s left Jacobian `[[J_l(φ), Q], [0, J_l(φ)]]`
/// (Barfoot, "State Estimation for Robotics", eq. 7.86); the right Jacobian's block is
/// `Q(−ρ, −φ)`.
fn se3_q(rho: Vec3<f64>, phi: Vec3<f64>) -> Mat3<f64> {
    let t2 = phi.dot(phi);
    let t = t2.sqrt();
    let c1 = theta_minus_sin_over_cube(t);
    let (c2, c3) = if t < SERIES_ANGLE {
        let (t4, t6, t8) = (t2 * t2, t2 * t2 * t2, t2 * t2 * t2 * t2);
        (
            1.0 / 24.0 - t2 / 720.0 + t4 / 40_320.0 - t6 / 3_628_800.0 + t8 / 479_001_600.0,
            1.0 / 120.0 - t2 / 2520.0 + t4 / 120_960.0 - t6 / 9_979_200.0 + t8 / 1_245_404_160.0,
        )
    } else {
        let (s, c) = t.sin_cos();
        (
            (t2 + 2.0 * c - 2.0) / (2.0 * t2 * t2),
            (2.0 * t - 3.0 * s + t * c) / (2.0 * t2 * t2 * t),
        )
    };
    let p = Mat3::skew(phi);
    let r = Mat3::skew(rho);
    let pr = p.mul_mat(&r);
    let rp = r.mul_mat(&p);
    let prp = pr.mul_mat(&p);
    let ppr = p.mul_mat(&pr);
    let rpp = rp.mul_mat(&p);
    let prpp = prp.mul_mat(&p);
    let pprp = p.mul_mat(&prp);
    r.scale(0.5)
        .add(&pr.add(&rp).add(&prp).scale(c1))
        .add(&ppr.add(&rpp).sub(&prp.scale(3.0)).scale(c2))
        .add(&prpp.add(&pprp).scale(c3))
}
