//! Recursive Newton–Euler: inverse dynamics `τ = M(q) q̈ + C(q, q̇) q̇ + g(q)`, and its
//! special cases `h = C q̇ + g` and `g`. No damping or friction (docs/theory.md §1).

use super::{check_len, check_work, joint_motion, project_force, update_local_placements, Work};
use crate::error::DynamicsError;
use crate::model::{Joint, Model};
use crate::scalar::Scalar;
use crate::spatial::{Inertia, Motion, Transform, Vec3};

/// `τ = RNEA(q, q̇, q̈)` with the model's gravity.
#[inline(always)]
pub fn rnea<S: Scalar>(
    model: &Model,
    work: &mut Work<S>,
    q: &[S],
    qd: &[S],
    qdd: &[S],
    tau: &mut [S],
) -> Result<(), DynamicsError> {
    rnea_general(model, work, q, Some(qd), Some(qdd), model.gravity(), tau)
}

/// `τ = RNEA(q, q̇, q̈)` with an explicit gravity vector (e.g. `[0, 0, 0]` for the
/// velocity-product and inertial terms alone).
pub fn rnea_with_gravity<S: Scalar>(
    model: &Model,
    work: &mut Work<S>,
    q: &[S],
    qd: &[S],
    qdd: &[S],
    gravity: [f64; 3],
    tau: &mut [S],
) -> Result<(), DynamicsError> {
    rnea_general(model, work, q, Some(qd), Some(qdd), gravity, tau)
}

/// `h(q, q̇) = C(q, q̇) q̇ + g(q)` (RNEA with `q̈ = 0`).
#[inline(always)]
pub fn nonlinear_effects<S: Scalar>(
    model: &Model,
    work: &mut Work<S>,
    q: &[S],
    qd: &[S],
    h: &mut [S],
) -> Result<(), DynamicsError> {
    rnea_general(model, work, q, Some(qd), None, model.gravity(), h)
}

/// `g(q)`, the generalized gravity (RNEA with `q̇ = q̈ = 0`).
#[inline(always)]
pub fn gravity_torque<S: Scalar>(
    model: &Model,
    work: &mut Work<S>,
    q: &[S],
    g: &mut [S],
) -> Result<(), DynamicsError> {
    rnea_general(model, work, q, None, None, model.gravity(), g)
}

/// The path-dynamics coefficients of docs/theory.md §5 at `(γ, γ′, γ″)` in one pass:
/// `a = M γ′` (RNEA at `(γ, 0, γ′)` without gravity), `b = M γ″ + C(γ, γ′) γ′` (RNEA at
/// `(γ, γ′, γ″)` without gravity), `c = g(γ)`. The three RNEAs share the joint placements
/// and both sweeps (each carries three accelerations and three forces), so it costs about
/// half of three separate calls.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn path_coefficients<S: Scalar>(
    model: &Model,
    work: &mut Work<S>,
    q: &[S],
    dq: &[S],
    ddq: &[S],
    a: &mut [S],
    b: &mut [S],
    c: &mut [S],
) -> Result<(), DynamicsError> {
    let n = model.nv();
    check_work(model, work)?;
    check_len("path", q, model.nq())?;
    for (name, x) in [("path_d", dq), ("path_dd", ddq)] {
        check_len(name, x, n)?;
    }
    for (name, x) in [("a", &*a), ("b", &*b), ("c", &*c)] {
        check_len(name, x, n)?;
    }
    update_local_placements(model, work, q);
    let g = Vec3::<S>::from_f64(model.gravity());
    // Body 0: at rest; `c`'s base acceleration is −g (gravity as a fictitious upward
    // acceleration), `a`'s and `b`'s zero.
    work.vel[0] = Motion::zero();
    work.acc[0] = Motion::zero();
    work.motion_pair[0] = [
        Motion::zero(),
        Motion {
            lin: -g,
            ang: Vec3::zero(),
        },
    ];
    for (i, joint) in model.joints().iter().enumerate() {
        let body = i + 1;
        let p = joint.parent;
        let x = work.parent_m_body[body];
        let inertia = Inertia::from_f64(&model.bodies()[body].inertia);
        let (v, acc_b) = propagate_motion(
            joint,
            &x,
            &work.subspace,
            &work.vel[p],
            &work.acc[p],
            Some(dq),
            Some(ddq),
        );
        let [parent_a, parent_c] = work.motion_pair[p];
        let zero = Motion::zero();
        let (_, acc_a) =
            propagate_motion(joint, &x, &work.subspace, &zero, &parent_a, None, Some(dq));
        let (_, acc_c) = propagate_motion(joint, &x, &work.subspace, &zero, &parent_c, None, None);
        work.vel[body] = v;
        work.acc[body] = acc_b;
        work.motion_pair[body] = [acc_a, acc_c];
        work.force[body] = inertia.mul_motion(&acc_b) + v.cross_force(&inertia.mul_motion(&v));
        work.force_pair[body] = [inertia.mul_motion(&acc_a), inertia.mul_motion(&acc_c)];
    }
    for (i, joint) in model.joints().iter().enumerate().rev() {
        let body = i + 1;
        let (f_b, [f_a, f_c]) = (work.force[body], work.force_pair[body]);
        project_force(joint, &work.subspace, &f_a, a);
        project_force(joint, &work.subspace, &f_b, b);
        project_force(joint, &work.subspace, &f_c, c);
        let p = joint.parent;
        if p != 0 {
            let x = work.parent_m_body[body];
            work.force[p] += x.act_force(&f_b);
            let [fa, fc] = &mut work.force_pair[p];
            *fa += x.act_force(&f_a);
            *fc += x.act_force(&f_c);
        }
    }
    Ok(())
}

/// One body's velocity and acceleration from its parent's (RNEA's forward sweep, in body
/// frames): `v = X v_λ + S q̇`, `a = X a_λ + v × S q̇ + S q̈` (`S` is constant in the joint's
/// body frame for every joint kind). `None` for `qd`/`qdd` means zero and skips its terms; a
/// child of the root body (at rest) skips the parent's velocity.
#[inline(always)]
pub(crate) fn propagate_motion<S: Scalar>(
    joint: &Joint,
    x: &Transform<S>,
    subspace: &[Motion<S>],
    parent_vel: &Motion<S>,
    parent_acc: &Motion<S>,
    qd: Option<&[S]>,
    qdd: Option<&[S]>,
) -> (Motion<S>, Motion<S>) {
    let mut a = x.inv_act_motion(parent_acc);
    let v = match qd {
        Some(qd) => {
            let vj = joint_motion(joint, subspace, qd);
            if joint.parent == 0 {
                vj
            } else {
                let v = x.inv_act_motion(parent_vel) + vj;
                a = a + v.cross_motion(&vj);
                v
            }
        }
        None => Motion::zero(),
    };
    if let Some(qdd) = qdd {
        a = a + joint_motion(joint, subspace, qdd);
    }
    (v, a)
}

/// The one RNEA: `None` for `qd`/`qdd` means zero (and skips its terms).
#[inline(always)]
fn rnea_general<S: Scalar>(
    model: &Model,
    work: &mut Work<S>,
    q: &[S],
    qd: Option<&[S]>,
    qdd: Option<&[S]>,
    gravity: [f64; 3],
    tau: &mut [S],
) -> Result<(), DynamicsError> {
    let n = model.nv();
    check_work(model, work)?;
    check_len("q", q, model.nq())?;
    if let Some(v) = qd {
        check_len("qd", v, n)?;
    }
    if let Some(a) = qdd {
        check_len("qdd", a, n)?;
    }
    check_len("tau", tau, n)?;
    update_local_placements(model, work, q);
    // Base acceleration −g: gravity enters as a fictitious upward acceleration.
    let g = Vec3::<S>::from_f64(gravity);
    work.vel[0] = Motion::zero();
    work.acc[0] = Motion {
        lin: -g,
        ang: Vec3::zero(),
    };
    for (i, joint) in model.joints().iter().enumerate() {
        let b = i + 1;
        let p = joint.parent;
        let x = work.parent_m_body[b];
        let (v, a) = propagate_motion(
            joint,
            &x,
            &work.subspace,
            &work.vel[p],
            &work.acc[p],
            qd,
            qdd,
        );
        let inertia = Inertia::from_f64(&model.bodies()[b].inertia);
        let f = if qd.is_some() {
            inertia.mul_motion(&a) + v.cross_force(&inertia.mul_motion(&v))
        } else {
            inertia.mul_motion(&a)
        };
        work.vel[b] = v;
        work.acc[b] = a;
        work.force[b] = f;
    }
    for (i, joint) in model.joints().iter().enumerate().rev() {
        let b = i + 1;
        let f = work.force[b];
        project_force(joint, &work.subspace, &f, tau);
        let p = joint.parent;
        if p != 0 {
            let fp = work.parent_m_body[b].act_force(&f);
            work.force[p] += fp;
        }
    }
    Ok(())
}
