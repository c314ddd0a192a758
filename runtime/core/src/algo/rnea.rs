//! Recursive Newton–Euler: inverse dynamics `τ = M(q) q̈ + C(q, q̇) q̇ + g(q)`, and its
//! special cases `h = C q̇ + g` and `g`. No damping or friction (docs/theory.md §1).

use super::{check_len, check_work, joint_motion, project_force, update_local_placements, Work};
use crate::error::DynamicsError;
use crate::model::Model;
use crate::scalar::Scalar;
use crate::spatial::{Inertia, Motion, Vec3};

/// `τ = RNEA(q, q̇, q̈)` with the model's gravity.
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
pub fn gravity_torque<S: Scalar>(
    model: &Model,
    work: &mut Work<S>,
    q: &[S],
    g: &mut [S],
) -> Result<(), DynamicsError> {
    rnea_general(model, work, q, None, None, model.gravity(), g)
}

/// The one RNEA: `None` for `qd`/`qdd` means zero (and skips its terms).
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
        let s = &work.subspace;
        let mut a = x.inv_act_motion(&work.acc[p]);
        let inertia = Inertia::from_f64(&model.bodies()[b].inertia);
        let f = if let Some(qd) = qd {
            let vj = joint_motion(joint, s, qd);
            let v = if p == 0 {
                vj
            } else {
                x.inv_act_motion(&work.vel[p]) + vj
            };
            if p != 0 {
                a = a + v.cross_motion(&vj);
            }
            if let Some(qdd) = qdd {
                a = a + joint_motion(joint, s, qdd);
            }
            work.vel[b] = v;
            inertia.mul_motion(&a) + v.cross_force(&inertia.mul_motion(&v))
        } else {
            if let Some(qdd) = qdd {
                a = a + joint_motion(joint, s, qdd);
            }
            inertia.mul_motion(&a)
        };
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
