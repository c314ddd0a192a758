//! The Christoffel-form Coriolis matrix `C(q, q̇)`, with `C q̇ = h − g` and `Ṁ − 2C`
//! skew-symmetric.
//!
//! Spatial form (Echeandia & Wensing, "Numerical methods to compute the Coriolis matrix
//! and Christoffel symbols for rigid-body systems", 2021): with body Jacobians `Jᵢ` in the
//! root frame,
//!
//! `C = Σᵢ Jᵢᵀ (Iᵢ J̇ᵢ + Bᵢ(vᵢ) Jᵢ)`,   `B(v) = ½ (v×* I − I v× + (I v)×̄*)`,
//!
//! where `(f ×̄*) u = u ×* f`. This choice of `B` makes `C` the Christoffel one,
//! `C_ij = Σₖ Γ_ijk q̇ₖ` with `Γ_ijk = ½(∂M_ij/∂qₖ + ∂M_ik/∂q_j − ∂M_jk/∂qᵢ)` (the tests
//! check it against finite differences of `M`). Column `j` of `J̇ᵢ` is `v_j × S_j` for
//! every descendant `i` of joint `j`, so with subtree sums `I^C`, `B^C`:
//! `C_kj = S_kᵀ (I^C_a (v_j × S_j) + B^C_a S_j)` where `a` is the deeper of bodies `j`, `k`
//! when one is an ancestor of the other, and 0 otherwise. O(n²) given the sums.

use super::{check_len, check_work, update_placements, Work};
use crate::error::DynamicsError;
use crate::model::Model;
use crate::scalar::Scalar;
use crate::spatial::{Inertia, Mat6, Motion};

/// `C(q, q̇)`, nv×nv column-major, Christoffel form.
pub fn coriolis_matrix<S: Scalar>(
    model: &Model,
    work: &mut Work<S>,
    q: &[S],
    qd: &[S],
    c: &mut [S],
) -> Result<(), DynamicsError> {
    let n = model.nv();
    let nb = model.njoints();
    check_work(model, work)?;
    check_len("q", q, model.nq())?;
    check_len("qd", qd, n)?;
    check_len("C", c, n * n)?;
    update_placements(model, work, q);
    let half = S::from_f64(0.5);
    // Root-frame velocities, joint axes, inertias and Coriolis factors.
    for (i, joint) in model.joints().iter().enumerate() {
        let b = i + 1;
        let x = work.root_m_body[b];
        let mut v = if joint.parent == 0 {
            Motion::zero()
        } else {
            work.vel[joint.parent]
        };
        for k in joint.v_range() {
            let s_w = x.act_motion(&work.subspace[k]);
            v = v + s_w.scale(qd[k]);
            work.world_subspace[k] = s_w;
        }
        work.vel[b] = v;
        let inertia = x
            .act_inertia(&Inertia::from_f64(&model.bodies()[b].inertia))
            .to_mat6();
        let iv = inertia.mul_motion(&v);
        let factor = Mat6::force_cross(&v)
            .mul_mat(&inertia)
            .sub(&inertia.mul_mat(&Mat6::motion_cross(&v)))
            .add(&Mat6::force_cross_bar(&iv))
            .scale(half);
        work.art_inertia[b] = inertia;
        work.coriolis_factor[b] = factor;
    }
    // Subtree sums, leaves to root.
    for b in (2..=nb).rev() {
        let p = model.parent_body(b);
        if p != 0 {
            work.art_inertia[p] = work.art_inertia[p].add(&work.art_inertia[b]);
            work.coriolis_factor[p] = work.coriolis_factor[p].add(&work.coriolis_factor[b]);
        }
    }
    for x in c.iter_mut() {
        *x = S::zero();
    }
    for j in 0..n {
        let bj = model.velocity_joint(j) + 1;
        let s_j = work.world_subspace[j];
        let w_j = work.vel[bj].cross_motion(&s_j);
        // Rows k on the path to the root (k's body an ancestor of j's, or the same): use
        // bj's sums.
        let f = work.art_inertia[bj].mul_motion(&w_j) + work.coriolis_factor[bj].mul_motion(&s_j);
        let mut bk = bj;
        while bk != 0 {
            for k in model.joints()[bk - 1].v_range() {
                c[k + n * j] = work.world_subspace[k].dot(&f);
            }
            bk = model.parent_body(bk);
        }
        // Rows k strictly below j: use bk's sums.
        for bk in bj + 1..=nb {
            if model.is_in_subtree(bk, bj) {
                let f = work.art_inertia[bk].mul_motion(&w_j)
                    + work.coriolis_factor[bk].mul_motion(&s_j);
                for k in model.joints()[bk - 1].v_range() {
                    c[k + n * j] = work.world_subspace[k].dot(&f);
                }
            }
        }
    }
    Ok(())
}
