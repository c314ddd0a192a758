//! The rigid-body algorithms, each written once over a [`Scalar`].
//!
//! Every algorithm has the shape `algorithm(&Model, &mut Work<S>, inputs…, outputs…)`:
//! the model is read-only, all scratch lives in a [`Work`] sized once for the model, and
//! nothing allocates per call. The same functions run on `f64` (the generic numeric path,
//! wrapped with input checks by [`crate::ModelDynamics`]) and on the symbolic scalar of
//! `gendyn-codegen` (which turns them into straight-line Rust).
//!
//! Slice layouts: configurations `q` have length `nq`, velocity-sized vectors (`q̇`, `q̈`,
//! `τ`) length `nv`, each joint's entries at its `idx_q` / `idx_v` ([`crate::model`]);
//! matrices are column-major (`m[i + nv·j]` is row `i`, column `j`); a 6×nv Jacobian is
//! column-major with rows `[v; ω]` (`jac[r + 6·j]`). Algorithms take a quaternion as given
//! (the rotation formula assumes it unit); the checked entry points normalise.
//!
//! Each function checks slice lengths and returns [`DynamicsError::Dimension`] on a
//! mismatch; it performs no other validation (the numeric wrapper checks finiteness and
//! singularity).

mod aba;
mod centroidal;
mod coriolis;
mod crba;
mod energy;
mod kinematics;
pub(crate) mod lanes;
mod rnea;
mod rnea_derivatives;

pub use aba::aba;
pub use centroidal::{
    center_of_mass, center_of_mass_classical_acceleration, center_of_mass_jacobian,
    centroidal_momentum, centroidal_momentum_matrix,
};
pub use coriolis::coriolis_matrix;
pub use crba::{check_mass_matrix, crba};
pub use energy::{kinetic_energy, potential_energy};
pub use kinematics::{
    forward_kinematics, frame_classical_acceleration, frame_jacobian, frame_placement,
    jacobian_from_world, motion_kinematics, world_to_frame, JacobianFrame,
};
pub use rnea::{gravity_torque, nonlinear_effects, path_coefficients, rnea, rnea_with_gravity};
pub use rnea_derivatives::{nonlinear_effects_in_fixed_frame, rnea_derivatives};

use crate::error::DynamicsError;
use crate::model::{Joint, JointKind, Model};
use crate::scalar::Scalar;
use crate::spatial::{Force, Inertia, Mat6, Motion, Transform, Vec3};

/// Per-call scratch for the algorithms, sized once for a model (Pinocchio's `Data`).
/// Index `b` is body `b` (0 = root); joint `i` moves body `i + 1`. Fields marked "per
/// velocity" are indexed like `q̇`.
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
    pub(crate) motion_tmp: Vec<Motion<S>>,
    /// ABA's `U = I^A S` columns, per velocity.
    pub(crate) u_col: Vec<Force<S>>,
    /// ABA's `u = τ − Sᵀ p^A`, per velocity.
    pub(crate) u_scalar: Vec<S>,
    /// ABA's pivots: `D = Sᵀ U` for one-coordinate joints, the `LDLᵀ` diagonal of `D` for
    /// the others; per velocity.
    pub(crate) pivot: Vec<S>,
    /// `1/D` of one-coordinate joints, per velocity.
    pub(crate) d_inv: Vec<S>,
    /// `D⁻¹` (top-left `nv × nv` block) of joints with several coordinates, per body.
    pub(crate) d_inv_block: Vec<Mat6<S>>,
    /// Motion-subspace columns in the root frame, per velocity (Coriolis, centroidal).
    pub(crate) world_subspace: Vec<Motion<S>>,
    /// Motion subspace of each joint in its body frame (constant), per velocity.
    pub(crate) subspace: Vec<Motion<S>>,
    /// Scratch of [`rnea_derivatives`].
    pub(crate) derivatives: DerivativeWork<S>,
    /// [`path_coefficients`]' accelerations and forces of `a` and `c`, per body.
    pub(crate) motion_pair: Vec<[Motion<S>; 2]>,
    pub(crate) force_pair: Vec<[Force<S>; 2]>,
}

/// Scratch of [`rnea_derivatives`]: per body the subtree sums, per velocity the column
/// vectors of the recursion (named as in that module's documentation).
#[derive(Clone, Debug)]
pub(crate) struct DerivativeWork<S> {
    /// Each body's placement in the frame the derivatives are computed in (the root frame, or
    /// a free-flyer base's own frame), kept apart from `root_m_body`.
    pub(crate) placement: Vec<Transform<S>>,
    /// `İ`, the rate of each body's inertia, then its subtree sum; per body.
    pub(crate) inertia_rate: Vec<Inertia<S>>,
    /// `h = I v`, each body's momentum, then its subtree sum; per body.
    pub(crate) momentum: Vec<Force<S>>,
    /// `v_λ × S`, per velocity.
    pub(crate) dv_dq: Vec<Motion<S>>,
    /// `a_λ × S + v_λ × (v_λ × S)`, per velocity.
    pub(crate) da_dq: Vec<Motion<S>>,
    /// `v × S + v_λ × S`, per velocity.
    pub(crate) da_dv: Vec<Motion<S>>,
    /// `I^C S`, per velocity.
    pub(crate) inertia_s: Vec<Force<S>>,
    /// `B^Cᵀ S`, per velocity.
    pub(crate) bias_t_s: Vec<Force<S>>,
    /// `∂F/∂q` of the subtree force along each velocity's direction.
    pub(crate) df_dq: Vec<Force<S>>,
    /// `∂F/∂q̇` of the subtree force along each velocity's direction.
    pub(crate) df_dv: Vec<Force<S>>,
}

impl<S: Scalar> DerivativeWork<S> {
    fn new(model: &Model) -> Self {
        let (nb, nv) = (model.njoints() + 1, model.nv());
        DerivativeWork {
            placement: vec![Transform::identity(); nb],
            inertia_rate: vec![Inertia::zero(); nb],
            momentum: vec![Force::zero(); nb],
            dv_dq: vec![Motion::zero(); nv],
            da_dq: vec![Motion::zero(); nv],
            da_dv: vec![Motion::zero(); nv],
            inertia_s: vec![Force::zero(); nv],
            bias_t_s: vec![Force::zero(); nv],
            df_dq: vec![Force::zero(); nv],
            df_dv: vec![Force::zero(); nv],
        }
    }
}

impl<S: Scalar> Work<S> {
    /// Allocate scratch for `model`. (For the symbolic scalar, create it inside the graph's
    /// scope.)
    pub fn new(model: &Model) -> Self {
        let nb = model.njoints() + 1;
        let nv = model.nv();
        let subspace = model
            .joints()
            .iter()
            .flat_map(|j| subspace_columns(j).into_iter().take(j.nv()))
            .collect();
        let multi = model.joints().iter().any(|j| j.nv() > 1);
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
            motion_tmp: vec![Motion::zero(); nb],
            u_col: vec![Force::zero(); nv],
            u_scalar: vec![S::zero(); nv],
            pivot: vec![S::zero(); nv],
            d_inv: vec![S::zero(); nv],
            d_inv_block: vec![Mat6::zero(); if multi { nb } else { 0 }],
            world_subspace: vec![Motion::zero(); nv],
            subspace,
            derivatives: DerivativeWork::new(model),
            motion_pair: vec![[Motion::zero(); 2]; nb],
            force_pair: vec![[Force::zero(); 2]; nb],
        }
    }

    /// Number of velocities this scratch was sized for.
    pub fn nv(&self) -> usize {
        self.subspace.len()
    }

    /// The articulated-body pivots from the last [`aba`] call, per velocity: `Dᵢ = Sᵢᵀ I^A_i
    /// Sᵢ` for one-coordinate joints, the `LDLᵀ` diagonal of the joint's `D` for the others.
    /// A vanishing pivot means `M` is singular.
    pub fn aba_pivots(&self) -> &[S] {
        &self.pivot
    }
}

/// A joint's motion-subspace columns in its body frame (the first `nv` are used): the axis
/// of a one-coordinate joint, the unit motions of its free directions otherwise.
fn subspace_columns<S: Scalar>(j: &Joint) -> [Motion<S>; 6] {
    let unit = |k: usize| {
        let mut x = [S::zero(); 6];
        x[k] = S::one();
        Motion {
            lin: Vec3([x[0], x[1], x[2]]),
            ang: Vec3([x[3], x[4], x[5]]),
        }
    };
    let a = Vec3::<S>::from_f64(j.axis);
    let axis = match j.kind {
        JointKind::Prismatic => Motion {
            lin: a,
            ang: Vec3::zero(),
        },
        _ => Motion {
            lin: Vec3::zero(),
            ang: a,
        },
    };
    match j.kind {
        JointKind::Revolute | JointKind::Continuous | JointKind::Prismatic => [axis; 6],
        JointKind::Planar => [unit(0), unit(1), unit(5), axis, axis, axis],
        JointKind::Spherical => [unit(3), unit(4), unit(5), axis, axis, axis],
        JointKind::FreeFlyer => [unit(0), unit(1), unit(2), unit(3), unit(4), unit(5)],
    }
}

/// The joint motion `S · x` of `joint` for a velocity-sized `x` (its entries at `idx_v`):
/// for the multi-coordinate kinds the entries are placed directly, with no products.
#[inline(always)]
pub(crate) fn joint_motion<S: Scalar>(joint: &Joint, subspace: &[Motion<S>], x: &[S]) -> Motion<S> {
    let k = joint.idx_v;
    let z = S::zero();
    match joint.kind {
        JointKind::Revolute | JointKind::Continuous | JointKind::Prismatic => {
            subspace[k].scale(x[k])
        }
        JointKind::Planar => Motion {
            lin: Vec3([x[k], x[k + 1], z]),
            ang: Vec3([z, z, x[k + 2]]),
        },
        JointKind::Spherical => Motion {
            lin: Vec3::zero(),
            ang: Vec3([x[k], x[k + 1], x[k + 2]]),
        },
        JointKind::FreeFlyer => Motion {
            lin: Vec3([x[k], x[k + 1], x[k + 2]]),
            ang: Vec3([x[k + 3], x[k + 4], x[k + 5]]),
        },
    }
}

/// `Sᵀ f` of `joint`, written to its entries of the velocity-sized `out`.
#[inline(always)]
pub(crate) fn project_force<S: Scalar>(
    joint: &Joint,
    subspace: &[Motion<S>],
    f: &Force<S>,
    out: &mut [S],
) {
    let k = joint.idx_v;
    match joint.kind {
        JointKind::Revolute | JointKind::Continuous | JointKind::Prismatic => {
            out[k] = subspace[k].dot(f);
        }
        JointKind::Planar => {
            out[k] = f.lin.0[0];
            out[k + 1] = f.lin.0[1];
            out[k + 2] = f.ang.0[2];
        }
        JointKind::Spherical => out[k..k + 3].copy_from_slice(&f.ang.0),
        JointKind::FreeFlyer => {
            out[k..k + 3].copy_from_slice(&f.lin.0);
            out[k + 3..k + 6].copy_from_slice(&f.ang.0);
        }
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
    check_len("work", &work.subspace, model.nv())?;
    check_len("work bodies", &work.vel, model.njoints() + 1)
}

/// Joint placements for coordinates `q`: fills `work.parent_m_body` (what the dynamics
/// recursions need).
#[inline(always)]
pub(crate) fn update_local_placements<S: Scalar>(model: &Model, work: &mut Work<S>, q: &[S]) {
    for (i, joint) in model.joints().iter().enumerate() {
        work.parent_m_body[i + 1] = crate::model::joint_placement(joint, &q[joint.q_range()]);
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
