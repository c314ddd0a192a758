//! Analytical derivatives of inverse dynamics, `∂τ/∂q` and `∂τ/∂q̇` (Carpentier & Mansard,
//! "Analytical Derivatives of Rigid Body Dynamics Algorithms", RSS 2018; Pinocchio's
//! `computeRNEADerivatives`), derivatives in `q` taken in the tangent space (`q ⊕ δ`).
//!
//! Everything is expressed in one frame `o` that no joint moves: the root frame, or — when
//! the tree hangs from a single free-flyer root joint — that joint's body frame, with
//! gravity rotated into it. (`τ` is invariant under moving the whole robot, so it depends
//! on the free-flyer's configuration only through gravity; in the base frame its six
//! subspace columns are unit vectors and the base rows and columns come almost for free.)
//!
//! With `S` a subspace column of joint `j` in `o`, `λ` its parent body and `v`, `a` the
//! twists and accelerations of the bodies in `o` (the base acceleration is `−g`):
//!
//! - Perturbing `q_j` along `S` turns every body of the subtree of `j` about `S`; a quantity
//!   that turned rigidly with it would change by `S×` (motions) or `S×*` (forces). What
//!   does not turn — the parent's motion and gravity — enters through
//!   `∂v/∂q = S × v + v_λ × S` and `∂a/∂q = S × a + a_λ × S + v_λ × (v_λ × S) − v × (v_λ × S)`
//!   for every body of the subtree.
//! - Each body's force `f = I a + v ×* (I v)` varies with its twist through
//!   `B = İ + (· ×* h)`, `İ = v×* I − I v×` the inertia's rate and `h = I v` (`B` is the
//!   symmetric `İ` plus a skew part). Summing over subtrees gives `I^C`, `B^C`, `F`.
//!
//! so that, for rows `r` of joint `k` and columns `c` of joint `j`,
//!
//! - `k` strictly below `j`: `∂τ_r/∂q_c = (I^C_k S_r)·(∂a/∂q)_c + (B^C_kᵀ S_r)·(v_λ × S_c)`,
//!   `∂τ_r/∂q̇_c = (I^C_k S_r)·(v × S_c + v_λ × S_c) + (B^C_kᵀ S_r)·S_c` (the rigid turning
//!   of `S_r` and `F_k` cancels in `S_rᵀ F_k`);
//! - `k = j` or `k` above `j`: `∂τ_r/∂q_c = S_r·∂F_j/∂q_c`, `∂τ_r/∂q̇_c = S_r·∂F_j/∂q̇_c`
//!   with `∂F_j/∂q_c = I^C_j (∂a/∂q)_c + B^C_j (v_λ × S_c) + [S_c ×* F_j]`, the bracket only
//!   for `k ≠ j`, and `∂F_j/∂q̇_c = I^C_j (v × S_c + v_λ × S_c) + B^C_j S_c`;
//! - otherwise 0.
//!
//! One forward pass for the twists and the column vectors, one backward pass for the subtree
//! sums and the entries: O(nv · depth) vector operations, and each entry is a dot product.

use super::{check_len, check_work, update_local_placements, DerivativeWork, Work};
use crate::error::DynamicsError;
use crate::model::{JointKind, Model};
use crate::scalar::Scalar;
use crate::spatial::{Inertia, Motion, Transform, Vec3};

/// `∂τ/∂q` and `∂τ/∂q̇` of `τ = RNEA(q, q̇, q̈)` (model gravity), each nv×nv column-major;
/// `∂τ/∂q` in the tangent space. (`∂τ/∂q̈ = M`.)
pub fn rnea_derivatives<S: Scalar>(
    model: &Model,
    work: &mut Work<S>,
    q: &[S],
    qd: &[S],
    qdd: &[S],
    dtau_dq: &mut [S],
    dtau_dqd: &mut [S],
) -> Result<(), DynamicsError> {
    let n = model.nv();
    check_work(model, work)?;
    check_len("q", q, model.nq())?;
    check_len("qd", qd, n)?;
    check_len("qdd", qdd, n)?;
    check_len("dtau_dq", dtau_dq, n * n)?;
    check_len("dtau_dqd", dtau_dqd, n * n)?;
    update_local_placements(model, work, q);
    forward_in_fixed_frame(model, work, qd, Some(qdd));
    dtau_dq.iter_mut().for_each(|x| *x = S::zero());
    dtau_dqd.iter_mut().for_each(|x| *x = S::zero());
    // Backward: subtree sums, and every entry that pairs this joint with itself or an
    // ancestor — written here, where this joint's column vectors are made, so that they are
    // not kept for the ancestors' turns (generated code keeps fewer values alive).
    for (i, joint) in model.joints().iter().enumerate().rev() {
        let b = i + 1;
        let own = joint.v_range();
        let (ic, f) = (work.composite[b], work.force[b]);
        let d = &mut work.derivatives;
        let (rate, h) = (d.inertia_rate[b], d.momentum[b]);
        for c in own.clone() {
            let s = work.world_subspace[c];
            let rs = rate.mul_motion(&s);
            let sh = s.cross_force(&h);
            d.inertia_s[c] = ic.mul_motion(&s);
            d.bias_t_s[c] = rs - sh;
            d.df_dv[c] = rs + sh + ic.mul_motion(&d.da_dv[c]);
            let dv = d.dv_dq[c];
            d.df_dq[c] = rate.mul_motion(&dv) + dv.cross_force(&h) + ic.mul_motion(&d.da_dq[c]);
        }
        // Rows and columns of this joint (k = j).
        subtree_force_entries(
            &work.world_subspace,
            d,
            own.clone(),
            own.clone(),
            dtau_dq,
            dtau_dqd,
        );
        for c in own.clone() {
            d.df_dq[c] += work.world_subspace[c].cross_force(&f);
        }
        // This joint's rows against an ancestor's columns (k below j), and the ancestor's
        // rows against this joint's columns (k above j).
        let mut a = joint.parent;
        while a != 0 {
            let ancestor = &model.joints()[a - 1];
            for c in ancestor.v_range() {
                let s = work.world_subspace[c];
                for r in own.clone() {
                    let (is, bs) = (&d.inertia_s[r], &d.bias_t_s[r]);
                    dtau_dq[r + n * c] = d.da_dq[c].dot(is) + d.dv_dq[c].dot(bs);
                    dtau_dqd[r + n * c] = d.da_dv[c].dot(is) + s.dot(bs);
                }
            }
            let rows = ancestor.v_range();
            subtree_force_entries(
                &work.world_subspace,
                d,
                rows,
                own.clone(),
                dtau_dq,
                dtau_dqd,
            );
            a = ancestor.parent;
        }
        let p = joint.parent;
        if p != 0 {
            work.composite[p] = work.composite[p].add(&ic);
            d.inertia_rate[p] = d.inertia_rate[p].add(&rate);
            d.momentum[p] += h;
            work.force[p] += f;
        }
    }
    Ok(())
}

/// The entries of rows `rows` (this joint's or an ancestor's) and columns `cols` (this
/// joint's) that are projections of the subtree force's derivatives: `S_r · ∂F/∂q_c` and
/// `S_r · ∂F/∂q̇_c` (`n` × `n` column-major).
#[inline(always)]
fn subtree_force_entries<S: Scalar>(
    subspace: &[Motion<S>],
    d: &DerivativeWork<S>,
    rows: core::ops::Range<usize>,
    cols: core::ops::Range<usize>,
    dtau_dq: &mut [S],
    dtau_dqd: &mut [S],
) {
    let n = subspace.len();
    for r in rows {
        let s = subspace[r];
        for c in cols.clone() {
            dtau_dq[r + n * c] = s.dot(&d.df_dq[c]);
            dtau_dqd[r + n * c] = s.dot(&d.df_dv[c]);
        }
    }
}

/// `h = RNEA(q, q̇, 0)` (model gravity) from the quantities of the recursion of
/// [`rnea_derivatives`] in its fixed frame `o`: `h_r = S_r · F` with `F` the subtree
/// forces at `q̈ = 0`. The same values as [`nonlinear_effects`](super::nonlinear_effects)
/// (which works in the bodies' own frames); this form is for the forward-dynamics
/// derivatives, whose `q̈ = M⁻¹(τ − h)` then shares the placements, subspace columns,
/// twists, inertias and momenta with the derivative recursion that follows at that `q̈`.
pub fn nonlinear_effects_in_fixed_frame<S: Scalar>(
    model: &Model,
    work: &mut Work<S>,
    q: &[S],
    qd: &[S],
    h: &mut [S],
) -> Result<(), DynamicsError> {
    check_work(model, work)?;
    check_len("q", q, model.nq())?;
    check_len("qd", qd, model.nv())?;
    check_len("h", h, model.nv())?;
    update_local_placements(model, work, q);
    forward_in_fixed_frame(model, work, qd, None);
    for (i, joint) in model.joints().iter().enumerate().rev() {
        let f = work.force[i + 1];
        for c in joint.v_range() {
            h[c] = work.world_subspace[c].dot(&f);
        }
        if joint.parent != 0 {
            work.force[joint.parent] += f;
        }
    }
    Ok(())
}

/// Whether the tree hangs from one free-flyer joint on the root body (then its body frame
/// is the frame the derivatives are computed in).
fn hangs_from_one_free_flyer(model: &Model) -> bool {
    let joints = model.joints();
    joints
        .first()
        .is_some_and(|j| j.kind == JointKind::FreeFlyer && j.parent == 0)
        && joints.iter().filter(|j| j.parent == 0).count() == 1
}

/// The forward pass of the recursion in the fixed frame `o` (see the module docs):
/// placements, subspace columns, twists, accelerations (at `q̈ = qdd`, or at `q̈ = 0` for
/// `None`), body inertias (also the start of the subtree sums), momenta and forces; with
/// `q̈` given also the inertia rates and the columns `∂a/∂q`, `∂a/∂q̇`. Reads the local
/// placements of `work`.
#[inline(always)]
fn forward_in_fixed_frame<S: Scalar>(
    model: &Model,
    work: &mut Work<S>,
    qd: &[S],
    qdd: Option<&[S]>,
) {
    let base_frame = hangs_from_one_free_flyer(model);
    let g = Vec3::<S>::from_f64(model.gravity());
    let g = if base_frame {
        work.parent_m_body[1].rot.tr_mul_vec(g)
    } else {
        g
    };
    let base_acc = Motion {
        lin: -g,
        ang: Vec3::zero(),
    };
    for (i, joint) in model.joints().iter().enumerate() {
        let b = i + 1;
        let p = joint.parent;
        let d = &mut work.derivatives;
        let x = if base_frame && i == 0 {
            Transform::identity()
        } else if p == 0 {
            work.parent_m_body[b]
        } else {
            d.placement[p].compose(&work.parent_m_body[b])
        };
        d.placement[b] = x;
        let (vp, ap) = if p == 0 {
            (Motion::zero(), base_acc)
        } else {
            (work.vel[p], work.acc[p])
        };
        // v = v_λ + v_J and a = a_λ + S q̈ + v × v_J, where v × v_J = v_λ × v_J = Σ q̇ (v_λ × S).
        let (mut vj, mut a) = (Motion::zero(), ap);
        for k in joint.v_range() {
            let s = x.act_motion(&work.subspace[k]);
            let dv = vp.cross_motion(&s);
            work.world_subspace[k] = s;
            d.dv_dq[k] = dv;
            vj = vj + s.scale(qd[k]);
            a = match qdd {
                Some(qdd) => a + s.scale(qdd[k]) + dv.scale(qd[k]),
                None => a + dv.scale(qd[k]),
            };
        }
        let v = vp + vj;
        let inertia = x.act_inertia(&Inertia::from_f64(&model.bodies()[b].inertia));
        let h = inertia.mul_motion(&v);
        work.force[b] = inertia.mul_motion(&a) + v.cross_force(&h);
        work.composite[b] = inertia;
        d.momentum[b] = h;
        work.vel[b] = v;
        work.acc[b] = a;
        if qdd.is_none() {
            continue;
        }
        d.inertia_rate[b] = inertia.rate(&v);
        for k in joint.v_range() {
            let (s, dv) = (work.world_subspace[k], d.dv_dq[k]);
            d.da_dq[k] = ap.cross_motion(&s) + vp.cross_motion(&dv);
            // v × S + v_λ × S = 2 v_λ × S + v_J × S, and v_J × S = 0 for one column.
            d.da_dv[k] = if joint.nv() == 1 {
                dv + dv
            } else {
                dv + dv + vj.cross_motion(&s)
            };
        }
    }
}
