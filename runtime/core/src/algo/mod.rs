//! The rigid-body algorithms, each written once over a [`Scalar`].
//!
//! Every algorithm has the shape `algorithm(&Model, &mut Work<S>, inputs…, outputs…)`:
//! the model is read-only, all scratch lives in a [`Work`] sized once for the model, and
//! nothing allocates per call. The same functions run on `f64` (the generic numeric path,
//! wrapped with input checks by [`crate::ModelDynamics`]) and on the symbolic scalar of
//! `gendyn-codegen` (which turns them into straight-line Rust).
//!
//! Slice layouts: joint vectors have length `nv`, in coordinate order; matrices are
//! column-major (`m[i + nv·j]` is row `i`, column `j`); a 6×nv Jacobian is column-major
//! with rows `[v; ω]` (`jac[r + 6·j]`).
//!
//! Each function checks slice lengths and returns [`DynamicsError::Dimension`] on a
//! mismatch; it performs no other validation (the numeric wrapper checks finiteness and
//! singularity).

mod aba;
mod coriolis;
mod crba;
mod energy;
mod kinematics;
mod rnea;

pub use aba::aba;
pub use coriolis::coriolis_matrix;
pub use crba::crba;
pub use energy::{kinetic_energy, potential_energy};
pub use kinematics::{
    forward_kinematics, frame_jacobian, frame_placement, jacobian_from_world, world_to_frame,
    JacobianFrame,
};
pub use rnea::{gravity_torque, nonlinear_effects, rnea, rnea_with_gravity};

use crate::error::DynamicsError;
use crate::model::Model;
use crate::scalar::Scalar;
use crate::spatial::{Force, Inertia, Mat6, Motion, Transform, Vec3};

/// Per-call scratch for the algorithms, sized once for a model (Pinocchio's `Data`).
/// Index `b` is body `b` (0 = root); joint `i` moves body `i + 1`.
#[derive(Clone, Debug)]
pub struct Work<S> {
    /// Placement of each body in its parent body (`li_m_i`), from the last kinematics pass.
    pub(crate) parent_m_body: Vec<Transform<S>>,
    /// Placement of each body in the root frame (`o_m_i`), from the last kinematics pass.
    pub(crate) root_m_body: Vec<Transform<S>>,
    pub(crate) vel: Vec<Motion<S>>,
    pub(crate) acc: Vec<Motion<S>>,
    pub(crate) force: Vec<Force<S>>,
    pub(crate) composite: Vec<Inertia<S>>,
    pub(crate) art_inertia: Vec<Mat6<S>>,
    pub(crate) art_bias: Vec<Force<S>>,
    pub(crate) coriolis_factor: Vec<Mat6<S>>,
    pub(crate) u_col: Vec<Force<S>>,
    pub(crate) d_inv: Vec<S>,
    pub(crate) pivot: Vec<S>,
    pub(crate) u_scalar: Vec<S>,
    pub(crate) motion_tmp: Vec<Motion<S>>,
    /// Motion subspace of each joint in its body frame (constant), index = joint.
    pub(crate) subspace: Vec<Motion<S>>,
}

impl<S: Scalar> Work<S> {
    /// Allocate scratch for `model`. (For the symbolic scalar, create it inside the graph's
    /// scope.)
    pub fn new(model: &Model) -> Self {
        let nb = model.nv() + 1;
        let subspace = model
            .joints()
            .iter()
            .map(|j| {
                let a = Vec3::<S>::from_f64(j.axis);
                if j.is_rotational() {
                    Motion {
                        lin: Vec3::zero(),
                        ang: a,
                    }
                } else {
                    Motion {
                        lin: a,
                        ang: Vec3::zero(),
                    }
                }
            })
            .collect();
        Work {
            parent_m_body: vec![Transform::identity(); nb],
            root_m_body: vec![Transform::identity(); nb],
            vel: vec![Motion::zero(); nb],
            acc: vec![Motion::zero(); nb],
            force: vec![Force::zero(); nb],
            composite: vec![Inertia::zero(); nb],
            art_inertia: vec![Mat6::zero(); nb],
            art_bias: vec![Force::zero(); nb],
            coriolis_factor: vec![Mat6::zero(); nb],
            u_col: vec![Force::zero(); nb],
            d_inv: vec![S::zero(); nb],
            pivot: vec![S::zero(); nb],
            u_scalar: vec![S::zero(); nb],
            motion_tmp: vec![Motion::zero(); nb],
            subspace,
        }
    }

    /// Number of coordinates this scratch was sized for.
    pub fn nv(&self) -> usize {
        self.subspace.len()
    }

    /// The articulated inertias `D_i = Sᵢᵀ I^A_i Sᵢ` from the last [`aba`] call, per joint.
    pub fn aba_pivots(&self) -> &[S] {
        &self.pivot[1..]
    }
}

/// Check that a slice has the expected length.
#[inline]
pub fn check_len<T>(name: &'static str, s: &[T], expected: usize) -> Result<(), DynamicsError> {
    if s.len() == expected {
        Ok(())
    } else {
        Err(DynamicsError::Dimension {
            name,
            got: s.len(),
            expected,
        })
    }
}

/// Check the work was sized for this model.
#[inline]
pub(crate) fn check_work<S>(model: &Model, work: &Work<S>) -> Result<(), DynamicsError> {
    check_len("work", &work.subspace, model.nv())
}

/// Joint placements for coordinates `q`: fills `work.parent_m_body` (what the dynamics
/// recursions need).
#[inline]
pub(crate) fn update_local_placements<S: Scalar>(model: &Model, work: &mut Work<S>, q: &[S]) {
    for (i, joint) in model.joints().iter().enumerate() {
        work.parent_m_body[i + 1] = crate::model::joint_placement(joint, q[i]);
    }
}

/// Joint placements and root-frame placements: fills `work.parent_m_body` and
/// `work.root_m_body` (kinematics, energies, the Coriolis matrix).
#[inline]
pub(crate) fn update_placements<S: Scalar>(model: &Model, work: &mut Work<S>, q: &[S]) {
    update_local_placements(model, work, q);
    for (i, joint) in model.joints().iter().enumerate() {
        let x = work.parent_m_body[i + 1];
        work.root_m_body[i + 1] = if joint.parent == 0 {
            x
        } else {
            work.root_m_body[joint.parent].compose(&x)
        };
    }
}
