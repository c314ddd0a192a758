//! Composite-rigid-body algorithm: the joint-space inertia matrix `M(q)`.

use super::{check_len, check_work, update_local_placements, Work};
use crate::error::DynamicsError;
use crate::model::Model;
use crate::scalar::Scalar;
use crate::spatial::Inertia;

/// `M(q)`, nv×nv column-major. Each distinct entry is computed once and written to both
/// triangles, so symbolically the matrix is symmetric by construction.
#[inline(always)]
pub fn crba<S: Scalar>(
    model: &Model,
    work: &mut Work<S>,
    q: &[S],
    m: &mut [S],
) -> Result<(), DynamicsError> {
    let n = model.nv();
    check_work(model, work)?;
    check_len("q", q, model.nq())?;
    check_len("M", m, n * n)?;
    update_local_placements(model, work, q);
    for x in m.iter_mut() {
        *x = S::zero();
    }
    for b in 1..=model.njoints() {
        work.composite[b] = Inertia::from_f64(&model.bodies()[b].inertia);
    }
    // Backward pass: children have larger indices, so each composite is complete when used.
    // Column c of joint i's block: F = I^C_i S_c, carried up the ancestors.
    for (i, joint) in model.joints().iter().enumerate().rev() {
        let b = i + 1;
        for c in joint.v_range() {
            let mut f = work.composite[b].mul_motion(&work.subspace[c]);
            for r in joint.idx_v..=c {
                let mrc = work.subspace[r].dot(&f);
                m[r + n * c] = mrc;
                m[c + n * r] = mrc;
            }
            let mut k = b;
            while model.parent_body(k) != 0 {
                f = work.parent_m_body[k].act_force(&f);
                k = model.parent_body(k);
                for r in model.joints()[k - 1].v_range() {
                    let mrc = work.subspace[r].dot(&f);
                    m[r + n * c] = mrc;
                    m[c + n * r] = mrc;
                }
            }
        }
        let p = joint.parent;
        if p != 0 {
            let moved = work.parent_m_body[b].act_inertia(&work.composite[b]);
            work.composite[p] = work.composite[p].add(&moved);
        }
    }
    Ok(())
}

/// Check a [`crba`] result for non-finite entries by reading only the ones the tree can make
/// non-zero — column `c`'s rows in its own joint and its ancestors', each non-zero pair once
/// (the other triangle holds the same value) — O(nv·depth) reads instead of nv²: the rest
/// are the zeros `crba` wrote, and on a large tree a full scan of the matrix costs more than
/// the algorithm. `Err` names `name` and the first bad entry found.
pub fn check_mass_matrix(
    model: &Model,
    name: &'static str,
    m: &[f64],
) -> Result<(), DynamicsError> {
    let n = model.nv();
    check_len(name, m, n * n)?;
    let bad = |r: usize, c: usize| {
        (!m[r + n * c].is_finite()).then_some(DynamicsError::NonFiniteResult {
            name,
            index: r + n * c,
        })
    };
    for c in 0..n {
        let joint = model.velocity_joint(c);
        for r in model.joints()[joint].idx_v..=c {
            if let Some(e) = bad(r, c) {
                return Err(e);
            }
        }
        let mut body = joint + 1;
        while model.parent_body(body) != 0 {
            body = model.parent_body(body);
            for r in model.joints()[body - 1].v_range() {
                if let Some(e) = bad(r, c) {
                    return Err(e);
                }
            }
        }
    }
    Ok(())
}
