//! Forward kinematics, frame placements and frame Jacobians.

use super::{check_len, check_work, update_placements, Work};
use crate::error::DynamicsError;
use crate::model::Model;
use crate::scalar::Scalar;
use crate::spatial::{Transform, Vec3};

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
    check_len("q", q, model.nv())?;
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
        .compose(&Transform::translation(Vec3::from_f64(offset)));
    let body = model.frames()[frame].body;
    for x in jac.iter_mut() {
        *x = S::zero();
    }
    let mut b = body;
    while b != 0 {
        let j = b - 1;
        let col = work.root_m_body[b].act_motion(&work.subspace[j]);
        let col = match reference {
            JacobianFrame::World => col,
            JacobianFrame::LocalWorldAligned => {
                let mut c = col;
                c.lin = col.lin + col.ang.cross(placement.trans);
                c
            }
            JacobianFrame::Local => placement.inv_act_motion(&col),
        };
        jac[6 * j..6 * j + 6].copy_from_slice(&col.to_array());
        b = model.parent_body(b);
    }
    Ok(())
}
