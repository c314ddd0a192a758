//! Composite-rigid-body algorithm: the joint-space inertia matrix `M(q)`.

use super::{check_len, check_work, update_local_placements, Work};
use crate::error::DynamicsError;
use crate::model::Model;
use crate::scalar::Scalar;
use crate::spatial::Inertia;

/// `M(q)`, nv×nv column-major. Each distinct entry is computed once and written to both
/// triangles, so symbolically the matrix is symmetric by construction.
pub fn crba<S: Scalar>(
    model: &Model,
    work: &mut Work<S>,
    q: &[S],
    m: &mut [S],
) -> Result<(), DynamicsError> {
    let n = model.nv();
    check_work(model, work)?;
    check_len("q", q, n)?;
    check_len("M", m, n * n)?;
    update_local_placements(model, work, q);
    for x in m.iter_mut() {
        *x = S::zero();
    }
    for b in 1..=n {
        work.composite[b] = Inertia::from_f64(&model.bodies()[b].inertia);
    }
    // Backward pass: children have larger indices, so each composite is complete when used.
    for i in (0..n).rev() {
        let b = i + 1;
        let mut f = work.composite[b].mul_motion(&work.subspace[i]);
        let mii = work.subspace[i].dot(&f);
        m[i + n * i] = mii;
        let mut k = b;
        while model.parent_body(k) != 0 {
            f = work.parent_m_body[k].act_force(&f);
            k = model.parent_body(k);
            let j = k - 1;
            let mij = work.subspace[j].dot(&f);
            m[i + n * j] = mij;
            m[j + n * i] = mij;
        }
        let p = model.parent_body(b);
        if p != 0 {
            let moved = work.parent_m_body[b].act_inertia(&work.composite[b]);
            work.composite[p] = work.composite[p].add(&moved);
        }
    }
    Ok(())
}
