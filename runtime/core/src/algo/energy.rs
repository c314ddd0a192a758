//! Kinetic and potential energy.

use super::{
    check_len, check_work, joint_motion, update_local_placements, update_placements, Work,
};
use crate::error::DynamicsError;
use crate::model::Model;
use crate::scalar::Scalar;
use crate::spatial::{Inertia, Vec3};

/// Kinetic energy `½ q̇ᵀ M(q) q̇`, as `Σ ½ vᵢ · (Iᵢ vᵢ)` over bodies.
pub fn kinetic_energy<S: Scalar>(
    model: &Model,
    work: &mut Work<S>,
    q: &[S],
    qd: &[S],
) -> Result<S, DynamicsError> {
    check_work(model, work)?;
    check_len("q", q, model.nq())?;
    check_len("qd", qd, model.nv())?;
    update_local_placements(model, work, q);
    let mut e = S::zero();
    for (i, joint) in model.joints().iter().enumerate() {
        let b = i + 1;
        let vj = joint_motion(joint, &work.subspace, qd);
        let v = if joint.parent == 0 {
            vj
        } else {
            work.parent_m_body[b].inv_act_motion(&work.vel[joint.parent]) + vj
        };
        work.vel[b] = v;
        e += v.dot(&Inertia::from_f64(&model.bodies()[b].inertia).mul_motion(&v));
    }
    Ok(e * S::from_f64(0.5))
}

/// Potential energy `−Σ mᵢ gᵀ cᵢ` in the gravity field of the model (zero at the root
/// origin).
pub fn potential_energy<S: Scalar>(
    model: &Model,
    work: &mut Work<S>,
    q: &[S],
) -> Result<S, DynamicsError> {
    check_work(model, work)?;
    check_len("q", q, model.nq())?;
    update_placements(model, work, q);
    let g = Vec3::<S>::from_f64(model.gravity());
    let mut e = S::zero();
    for b in 1..=model.njoints() {
        let i = work.root_m_body[b].act_inertia(&Inertia::from_f64(&model.bodies()[b].inertia));
        e -= g.dot(i.first_moment);
    }
    Ok(e)
}
