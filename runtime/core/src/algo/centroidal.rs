//! Centre of mass, its Jacobian, and the centroidal momentum (Orin, Goswami & Lee,
//! "Centroidal dynamics of a humanoid robot", 2013; Pinocchio's `ccrba`).
//!
//! With root-frame subtree sums — mass `m_b`, first moment `m_b c_b` and spatial inertia
//! `I^C_b` of body `b` and its descendants — column `k` of each quantity comes from the
//! root-frame motion-subspace column `S_k` of the joint that owns velocity `k`, moving
//! body `b`:
//!
//! * CoM Jacobian: `(m_b S_k.lin + S_k.ang × (m_b c_b)) / m`,
//! * centroidal momentum matrix `A_G`: the momentum `I^C_b S_k` (a force at the root
//!   origin) moved to the centre of mass `c`: linear part as is, angular part
//!   `n − c × f`. Rows `[linear; angular]`, root-frame axes, as Pinocchio's `data.Ag`.
//!
//! Body 0 (fixed to the world) is left out, as in Pinocchio. `h_G = A_G v` is also
//! computed directly from the body velocities
//! ([`centroidal_momentum`]), so the two can check each other.

use super::{check_len, check_work, joint_motion, update_placements, Work};
use crate::error::DynamicsError;
use crate::model::Model;
use crate::scalar::Scalar;
use crate::spatial::{Force, Inertia, Motion, Vec3};

/// The mass of the moving bodies (body 0, fixed to the world, is left out, as in Pinocchio:
/// for a free-flyer model it is the massless universe).
fn total_mass(model: &Model) -> Result<f64, DynamicsError> {
    let m: f64 = model.bodies()[1..].iter().map(|b| b.inertia.mass).sum();
    if m > 0.0 {
        Ok(m)
    } else {
        Err(DynamicsError::InvalidArgument {
            name: "model",
            reason: "has no moving mass, so no centre of mass".into(),
        })
    }
}

/// Root-frame inertias of every moving subtree (in `work.composite`); returns the sum over
/// the moving bodies. Requires `update_placements`.
fn subtree_inertias<S: Scalar>(model: &Model, work: &mut Work<S>) -> Inertia<S> {
    let nb = model.njoints();
    work.composite[0] = Inertia::zero();
    for b in 1..=nb {
        work.composite[b] =
            work.root_m_body[b].act_inertia(&Inertia::from_f64(&model.bodies()[b].inertia));
    }
    for b in (1..=nb).rev() {
        let p = model.parent_body(b);
        work.composite[p] = work.composite[p].add(&work.composite[b]);
    }
    work.composite[0]
}

/// The centre of mass in the root frame at `q`.
pub fn center_of_mass<S: Scalar>(
    model: &Model,
    work: &mut Work<S>,
    q: &[S],
) -> Result<Vec3<S>, DynamicsError> {
    let m = total_mass(model)?;
    check_work(model, work)?;
    check_len("q", q, model.nq())?;
    update_placements(model, work, q);
    let all = subtree_inertias(model, work);
    Ok(all.first_moment.scale(S::from_f64(1.0 / m)))
}

/// The 3×nv Jacobian of the centre of mass (column-major; root-frame axes) at `q`; returns
/// the centre of mass.
pub fn center_of_mass_jacobian<S: Scalar>(
    model: &Model,
    work: &mut Work<S>,
    q: &[S],
    jac: &mut [S],
) -> Result<Vec3<S>, DynamicsError> {
    let m = total_mass(model)?;
    check_work(model, work)?;
    check_len("q", q, model.nq())?;
    check_len("com jacobian", jac, 3 * model.nv())?;
    update_placements(model, work, q);
    let all = subtree_inertias(model, work);
    let inv_m = S::from_f64(1.0 / m);
    for (i, joint) in model.joints().iter().enumerate() {
        let b = i + 1;
        let sub = work.composite[b];
        for k in joint.v_range() {
            let s = work.root_m_body[b].act_motion(&work.subspace[k]);
            let col = (s.lin.scale(sub.mass) + s.ang.cross(sub.first_moment)).scale(inv_m);
            jac[3 * k..3 * k + 3].copy_from_slice(&col.0);
        }
    }
    Ok(all.first_moment.scale(inv_m))
}

/// The centroidal momentum matrix `A_G` (6×nv column-major, rows `[linear; angular]` at the
/// centre of mass, root-frame axes) at `q`; returns the centre of mass.
pub fn centroidal_momentum_matrix<S: Scalar>(
    model: &Model,
    work: &mut Work<S>,
    q: &[S],
    ag: &mut [S],
) -> Result<Vec3<S>, DynamicsError> {
    let m = total_mass(model)?;
    check_work(model, work)?;
    check_len("q", q, model.nq())?;
    check_len("centroidal matrix", ag, 6 * model.nv())?;
    update_placements(model, work, q);
    let all = subtree_inertias(model, work);
    let com = all.first_moment.scale(S::from_f64(1.0 / m));
    for (i, joint) in model.joints().iter().enumerate() {
        let b = i + 1;
        for k in joint.v_range() {
            let s = work.root_m_body[b].act_motion(&work.subspace[k]);
            let f = at_point(&work.composite[b].mul_motion(&s), com);
            ag[6 * k..6 * k + 3].copy_from_slice(&f.lin.0);
            ag[6 * k + 3..6 * k + 6].copy_from_slice(&f.ang.0);
        }
    }
    Ok(com)
}

/// The centroidal momentum `h_G` (`[linear; angular]` at the centre of mass, root-frame
/// axes) at `(q, v)`, from the body velocities (`Σ Iᵢ vᵢ`, moved to the centre of mass);
/// returns it with the centre of mass.
pub fn centroidal_momentum<S: Scalar>(
    model: &Model,
    work: &mut Work<S>,
    q: &[S],
    v: &[S],
) -> Result<(Force<S>, Vec3<S>), DynamicsError> {
    let m = total_mass(model)?;
    check_work(model, work)?;
    check_len("q", q, model.nq())?;
    check_len("v", v, model.nv())?;
    update_placements(model, work, q);
    let mut momentum = Force::zero();
    let mut first_moment = Vec3::zero();
    for (i, joint) in model.joints().iter().enumerate() {
        let b = i + 1;
        let x = work.parent_m_body[b];
        let vj = joint_motion(joint, &work.subspace, v);
        let vb = if joint.parent == 0 {
            vj
        } else {
            x.inv_act_motion(&work.vel[joint.parent]) + vj
        };
        work.vel[b] = vb;
        let body = work.root_m_body[b].act_inertia(&Inertia::from_f64(&model.bodies()[b].inertia));
        let world: Motion<S> = work.root_m_body[b].act_motion(&vb);
        momentum += body.mul_motion(&world);
        first_moment += body.first_moment;
    }
    let com = first_moment.scale(S::from_f64(1.0 / m));
    Ok((at_point(&momentum, com), com))
}

/// A force given at the root origin, taken about the point `c` (same axes).
#[inline]
fn at_point<S: Scalar>(f: &Force<S>, c: Vec3<S>) -> Force<S> {
    Force {
        lin: f.lin,
        ang: f.ang - c.cross(f.lin),
    }
}

/// `J̇_c q̇`, the centre of mass's acceleration when `q̈ = 0` (root-frame axes), from the
/// last [`motion_kinematics`](super::motion_kinematics): per body with mass `m`, first moment
/// `h = m c`, velocity `(v, ω)` and acceleration `(a, α)` at its origin,
/// `m (a + ω × v) + α × h + ω × (ω × h)` rotated to the root frame, summed and divided by
/// the moving mass.
pub fn center_of_mass_classical_acceleration<S: Scalar>(
    model: &Model,
    work: &Work<S>,
) -> Result<Vec3<S>, DynamicsError> {
    let m = total_mass(model)?;
    check_work(model, work)?;
    let mut sum = Vec3::<S>::zero();
    for b in 1..model.bodies().len() {
        let inertia = &model.bodies()[b].inertia;
        let (mass, h) = (
            S::from_f64(inertia.mass),
            Vec3::<S>::from_f64(inertia.first_moment.0),
        );
        let (v, a) = (work.vel[b], work.acc[b]);
        let local =
            (a.lin + v.ang.cross(v.lin)).scale(mass) + a.ang.cross(h) + v.ang.cross(v.ang.cross(h));
        sum += work.root_m_body[b].rot.mul_vec(local);
    }
    Ok(sum.scale(S::from_f64(1.0 / m)))
}
