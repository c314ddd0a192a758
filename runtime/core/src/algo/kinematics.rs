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
    if world.len() % 6 != 0 {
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
