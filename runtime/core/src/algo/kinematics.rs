//! Forward kinematics, frame placements and frame Jacobians.

use super::{check_len, check_work, update_placements, Work};
use crate::error::DynamicsError;
use crate::model::Model;
use crate::scalar::Scalar;
use crate::spatial::{Motion, Transform, Vec3};

/// The frame a Jacobian is expressed in (Pinocchio's `ReferenceFrame`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum JacobianFrame {
    /// The link frame (at the point, with the link's orientation).
    Local,
    /// The root frame: the body's spatial velocity taken at the root origin.
    World,
    /// Linear velocity of the point and angular velocity, both in root-frame axes.
    LocalWorldAligned,
}

impl JacobianFrame {
    /// Pinocchio's name (`LOCAL`, `WORLD`, `LOCAL_WORLD_ALIGNED`).
    pub fn name(self) -> &'static str {
        match self {
            JacobianFrame::Local => "LOCAL",
            JacobianFrame::World => "WORLD",
            JacobianFrame::LocalWorldAligned => "LOCAL_WORLD_ALIGNED",
        }
    }
}

/// Compute every body placement for coordinates `q` (stored in `work`). Required before
/// [`frame_placement`] and [`frame_jacobian`].
pub fn forward_kinematics<S: Scalar>(
    model: &Model,
    work: &mut Work<S>,
    q: &[S],
) -> Result<(), DynamicsError> {
    check_work(model, work)?;
    check_len("q", q, model.nq())?;
    update_placements(model, work, q);
    Ok(())
}

/// Placement of link frame `frame` (an index into [`Model::frames`]) in the root frame,
/// from the last [`forward_kinematics`].
pub fn frame_placement<S: Scalar>(
    model: &Model,
    work: &Work<S>,
    frame: usize,
) -> Result<Transform<S>, DynamicsError> {
    let f = model
        .frames()
        .get(frame)
        .ok_or_else(|| DynamicsError::UnknownLink(format!("#{frame}")))?;
    Ok(work.root_m_body[f.body].compose(&Transform::from_f64(&f.placement)))
}

/// The 6×nv Jacobian (column-major, rows `[v; ω]`) of the point `offset` (in link
/// coordinates) of link frame `frame`, expressed in `reference`, from the last
/// [`forward_kinematics`]. Columns of joints that do not move the link are zero.
pub fn frame_jacobian<S: Scalar>(
    model: &Model,
    work: &Work<S>,
    frame: usize,
    offset: [f64; 3],
    reference: JacobianFrame,
    jac: &mut [S],
) -> Result<(), DynamicsError> {
    check_work(model, work)?;
    let n = model.nv();
    check_len("jacobian", jac, 6 * n)?;
    let placement = frame_placement(model, work, frame)?
        .compose(&Transform::from_translation(Vec3::from_f64(offset)));
    let body = model.frames()[frame].body;
    for x in jac.iter_mut() {
        *x = S::zero();
    }
    let mut b = body;
    while b != 0 {
        for j in model.joints()[b - 1].v_range() {
            let col = world_to_frame(
                &work.root_m_body[b].act_motion(&work.subspace[j]),
                &placement,
                reference,
            );
            jac[6 * j..6 * j + 6].copy_from_slice(&col.to_array());
        }
        b = model.parent_body(b);
    }
    Ok(())
}

/// Re-express a `WORLD` Jacobian column (a spatial motion at the root origin) for the point
/// with root-frame placement `point` (link orientation, origin at the point), in `reference`.
#[inline]
pub fn world_to_frame<S: Scalar>(
    col: &Motion<S>,
    point: &Transform<S>,
    reference: JacobianFrame,
) -> Motion<S> {
    match reference {
        JacobianFrame::World => *col,
        JacobianFrame::LocalWorldAligned => Motion {
            lin: col.lin + col.ang.cross(point.trans),
            ang: col.ang,
        },
        JacobianFrame::Local => point.inv_act_motion(col),
    }
}

/// Convert a 6×nv `WORLD` Jacobian of a link (column-major, as generated kernels return
/// it) into the Jacobian of the point `offset` (link coordinates) in `reference`, given the
/// link's placement.
pub fn jacobian_from_world(
    placement: &Transform<f64>,
    offset: [f64; 3],
    reference: JacobianFrame,
    world: &[f64],
    jac: &mut [f64],
) -> Result<(), DynamicsError> {
    if !world.len().is_multiple_of(6) {
        // 6 rows per column: report the next whole number of columns.
        let expected = 6 * (world.len() / 6 + 1);
        return Err(DynamicsError::Dimension {
            name: "world jacobian",
            got: world.len(),
            expected,
        });
    }
    check_len("jacobian", jac, world.len())?;
    let point = placement.compose(&Transform::from_translation(Vec3(offset)));
    for (c, out) in world.chunks_exact(6).zip(jac.chunks_exact_mut(6)) {
        let m = Motion {
            lin: Vec3([c[0], c[1], c[2]]),
            ang: Vec3([c[3], c[4], c[5]]),
        };
        out.copy_from_slice(&world_to_frame(&m, &point, reference).to_array());
    }
    Ok(())
}

/// Body placements, velocities and their accelerations at `q̈ = 0` without gravity, in
/// `work` (body frames): the motion terms [`frame_classical_acceleration`] reads. The same
/// forward sweep as RNEA's.
pub fn motion_kinematics<S: Scalar>(
    model: &Model,
    work: &mut Work<S>,
    q: &[S],
    qd: &[S],
) -> Result<(), DynamicsError> {
    check_work(model, work)?;
    check_len("q", q, model.nq())?;
    check_len("qd", qd, model.nv())?;
    update_placements(model, work, q);
    work.vel[0] = Motion::zero();
    work.acc[0] = Motion::zero();
    for (i, joint) in model.joints().iter().enumerate() {
        let (b, p) = (i + 1, joint.parent);
        let (v, a) = super::rnea::propagate_motion(
            joint,
            &work.parent_m_body[b],
            &work.subspace,
            &work.vel[p],
            &work.acc[p],
            Some(qd),
            None,
        );
        work.vel[b] = v;
        work.acc[b] = a;
    }
    Ok(())
}

/// `J̇ q̇` of the point `offset` (link coordinates) of link frame `frame`, in
/// `LOCAL_WORLD_ALIGNED` (rows `[a; α]`): the point's classical acceleration and the link's
/// angular acceleration when `q̈ = 0`, so that `ẍ = J q̈ + J̇ q̇`. From the last
/// [`motion_kinematics`]: with the body's velocity `(v, ω)` and acceleration `(a, α)` at its
/// origin and the point at `r` (body frame), `ẍ = R (a + α × r + ω × (v + ω × r))`.
pub fn frame_classical_acceleration<S: Scalar>(
    model: &Model,
    work: &Work<S>,
    frame: usize,
    offset: [f64; 3],
) -> Result<Motion<S>, DynamicsError> {
    check_work(model, work)?;
    let f = model
        .frames()
        .get(frame)
        .ok_or_else(|| DynamicsError::UnknownLink(format!("#{frame}")))?;
    let point = Transform::from_f64(&f.placement)
        .compose(&Transform::from_translation(Vec3::from_f64(offset)));
    let r = point.trans;
    let (v, a) = (work.vel[f.body], work.acc[f.body]);
    let v_point = v.lin + v.ang.cross(r);
    let classical = a.lin + a.ang.cross(r) + v.ang.cross(v_point);
    let rot = &work.root_m_body[f.body].rot;
    Ok(Motion {
        lin: rot.mul_vec(classical),
        ang: rot.mul_vec(a.ang),
    })
}
