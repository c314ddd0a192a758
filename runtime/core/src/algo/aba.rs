//! Articulated-body algorithm: forward dynamics `q̈ = M(q)⁻¹ (τ − h(q, q̇))` in O(n).

use super::{check_len, check_work, update_local_placements, Work};
use crate::error::DynamicsError;
use crate::model::Model;
use crate::scalar::Scalar;
use crate::spatial::{Inertia, Motion, Vec3};

/// `q̈ = ABA(q, q̇, τ)` with the model's gravity and no damping.
///
/// The articulated pivots `Dᵢ` are left in `work` ([`Work::aba_pivots`]): a zero pivot
/// means `M` is singular (a joint that drives only massless bodies) and the result is
/// not finite; [`crate::ModelDynamics`] checks this and returns an error instead.
pub fn aba<S: Scalar>(
    model: &Model,
    work: &mut Work<S>,
    q: &[S],
    qd: &[S],
    tau: &[S],
    qdd: &mut [S],
) -> Result<(), DynamicsError> {
    let n = model.nv();
    check_work(model, work)?;
    check_len("q", q, n)?;
    check_len("qd", qd, n)?;
    check_len("tau", tau, n)?;
    check_len("qdd", qdd, n)?;
    update_local_placements(model, work, q);
    // Pass 1: velocities, velocity-product accelerations, bias forces.
    for (i, joint) in model.joints().iter().enumerate() {
        let b = i + 1;
        let p = joint.parent;
        let vj = work.subspace[i].scale(qd[i]);
        let inertia = Inertia::from_f64(&model.bodies()[b].inertia);
        let v = if p == 0 {
            work.motion_tmp[b] = Motion::zero();
            vj
        } else {
            let v = work.parent_m_body[b].inv_act_motion(&work.vel[p]) + vj;
            work.motion_tmp[b] = v.cross_motion(&vj);
            v
        };
        work.vel[b] = v;
        work.art_inertia[b] = inertia.to_mat6();
        work.art_bias[b] = v.cross_force(&inertia.mul_motion(&v));
    }
    // Pass 2: articulated inertias and bias forces, leaves to root.
    for i in (0..n).rev() {
        let b = i + 1;
        let s = work.subspace[i];
        let ia = work.art_inertia[b];
        let u = ia.mul_motion(&s);
        let d = s.dot(&u);
        let d_inv = S::one() / d;
        let ui = tau[i] - s.dot(&work.art_bias[b]);
        work.u_col[b] = u;
        work.pivot[b] = d;
        work.d_inv[b] = d_inv;
        work.u_scalar[b] = ui;
        let p = model.joints()[i].parent;
        if p != 0 {
            let ia_a = ia.sub_outer(&u, d_inv);
            let pa = work.art_bias[b] + ia_a.mul_motion(&work.motion_tmp[b]) + u.scale(d_inv * ui);
            let x = work.parent_m_body[b];
            work.art_inertia[p] = work.art_inertia[p].add(&x.act_mat6(&ia_a));
            let fp = x.act_force(&pa);
            work.art_bias[p] += fp;
        }
    }
    // Pass 3: accelerations, root to leaves.
    let g = Vec3::<S>::from_f64(model.gravity());
    work.acc[0] = Motion {
        lin: -g,
        ang: Vec3::zero(),
    };
    for (i, joint) in model.joints().iter().enumerate() {
        let b = i + 1;
        let a = work.parent_m_body[b].inv_act_motion(&work.acc[joint.parent]) + work.motion_tmp[b];
        let u = work.u_col[b];
        let qddi = (work.u_scalar[b] - a.dot(&u)) * work.d_inv[b];
        qdd[i] = qddi;
        work.acc[b] = a + work.subspace[i].scale(qddi);
    }
    Ok(())
}
