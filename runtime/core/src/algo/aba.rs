//! Articulated-body algorithm: forward dynamics `q̈ = M(q)⁻¹ (τ − h(q, q̇))` in O(n).

use super::{check_len, check_work, joint_motion, update_local_placements, Work};
use crate::error::DynamicsError;
use crate::model::Model;
use crate::scalar::Scalar;
use crate::spatial::{Force, Inertia, Mat6, Motion, Vec3};

/// `q̈ = ABA(q, q̇, τ)` with the model's gravity and no damping.
///
/// The articulated pivots are left in `work` ([`Work::aba_pivots`]): a zero pivot means
/// `M` is singular (a joint that drives only massless bodies) and the result is not
/// finite; [`crate::ModelDynamics`] checks this and returns an error instead. Joints with
/// several coordinates use the block form (`D = Sᵀ I^A S` inverted by `LDLᵀ`).
#[allow(clippy::needless_range_loop)] // index loops over the joint's small D block read best
pub fn aba<S: Scalar>(
    model: &Model,
    work: &mut Work<S>,
    q: &[S],
    qd: &[S],
    tau: &[S],
    qdd: &mut [S],
) -> Result<(), DynamicsError> {
    let n = model.nv();
    check_work(model, work)?;
    check_len("q", q, model.nq())?;
    check_len("qd", qd, n)?;
    check_len("tau", tau, n)?;
    check_len("qdd", qdd, n)?;
    update_local_placements(model, work, q);
    // Pass 1: velocities, velocity-product accelerations, bias forces.
    for (i, joint) in model.joints().iter().enumerate() {
        let b = i + 1;
        let p = joint.parent;
        let vj = joint_motion(joint, &work.subspace, qd);
        let inertia = Inertia::from_f64(&model.bodies()[b].inertia);
        let v = if p == 0 {
            work.motion_tmp[b] = Motion::zero();
            vj
        } else {
            let v = work.parent_m_body[b].inv_act_motion(&work.vel[p]) + vj;
            work.motion_tmp[b] = v.cross_motion(&vj);
            v
        };
        work.vel[b] = v;
        work.art_inertia[b] = inertia.to_mat6();
        work.art_bias[b] = v.cross_force(&inertia.mul_motion(&v));
    }
    // Pass 2: articulated inertias and bias forces, leaves to root.
    for (i, joint) in model.joints().iter().enumerate().rev() {
        let b = i + 1;
        let ia = work.art_inertia[b];
        let p = joint.parent;
        let (ia_a, pa) = if joint.nv() == 1 {
            let k = joint.idx_v;
            let s = work.subspace[k];
            let u = ia.mul_motion(&s);
            let d = s.dot(&u);
            let d_inv = S::one() / d;
            let ui = tau[k] - s.dot(&work.art_bias[b]);
            work.u_col[k] = u;
            work.pivot[k] = d;
            work.d_inv[k] = d_inv;
            work.u_scalar[k] = ui;
            if p == 0 {
                continue;
            }
            let ia_a = ia.sub_outer(&u, d_inv);
            (
                ia_a,
                work.art_bias[b] + ia_a.mul_motion(&work.motion_tmp[b]) + u.scale(d_inv * ui),
            )
        } else {
            // Block form: U = I^A S, D = Sᵀ U (inverted by LDLᵀ), u = τ − Sᵀ p^A.
            let (k, nj) = (joint.idx_v, joint.nv());
            let mut d = [[S::zero(); 6]; 6];
            for c in 0..nj {
                work.u_col[k + c] = ia.mul_motion(&work.subspace[k + c]);
                work.u_scalar[k + c] = tau[k + c] - work.subspace[k + c].dot(&work.art_bias[b]);
            }
            for c in 0..nj {
                for r in c..nj {
                    d[r][c] = work.subspace[k + r].dot(&work.u_col[k + c]);
                }
            }
            let d_inv = ldl_inverse(&d, nj, &mut work.pivot[k..k + nj]);
            work.d_inv_block[b] = d_inv;
            if p == 0 {
                continue;
            }
            // I^A − U D⁻¹ Uᵀ and p^A + I^a c + U D⁻¹ u, with W = U D⁻¹.
            let mut ia_a = ia;
            let mut pa = work.art_bias[b];
            for c in 0..nj {
                let mut w = Force::zero();
                for r in 0..nj {
                    w += work.u_col[k + r].scale(d_inv.0[r][c]);
                }
                let (w, u) = (w.to_array(), work.u_col[k + c].to_array());
                for (row, wr) in ia_a.0.iter_mut().zip(w) {
                    for (x, uc) in row.iter_mut().zip(u) {
                        *x -= wr * uc;
                    }
                }
                pa += Force::from_array(w).scale(work.u_scalar[k + c]);
            }
            (ia_a, pa + ia_a.mul_motion(&work.motion_tmp[b]))
        };
        let x = work.parent_m_body[b];
        work.art_inertia[p] = work.art_inertia[p].add(&x.act_mat6(&ia_a));
        let fp = x.act_force(&pa);
        work.art_bias[p] += fp;
    }
    // Pass 3: accelerations, root to leaves.
    let g = Vec3::<S>::from_f64(model.gravity());
    work.acc[0] = Motion {
        lin: -g,
        ang: Vec3::zero(),
    };
    for (i, joint) in model.joints().iter().enumerate() {
        let b = i + 1;
        let a = work.parent_m_body[b].inv_act_motion(&work.acc[joint.parent]) + work.motion_tmp[b];
        let k = joint.idx_v;
        if joint.nv() == 1 {
            let qddi = (work.u_scalar[k] - a.dot(&work.u_col[k])) * work.d_inv[k];
            qdd[k] = qddi;
        } else {
            let nj = joint.nv();
            let mut rhs = [S::zero(); 6];
            for (r, x) in rhs.iter_mut().enumerate().take(nj) {
                *x = work.u_scalar[k + r] - a.dot(&work.u_col[k + r]);
            }
            let d_inv = &work.d_inv_block[b];
            for r in 0..nj {
                let mut x = d_inv.0[r][0] * rhs[0];
                for (c, y) in rhs.iter().enumerate().take(nj).skip(1) {
                    x += d_inv.0[r][c] * *y;
                }
                qdd[k + r] = x;
            }
        }
        work.acc[b] = a + joint_motion(joint, &work.subspace, qdd);
    }
    Ok(())
}

/// The inverse of the symmetric positive-definite `n × n` (`n ≤ 6`) matrix whose lower
/// triangle is `d` (rows ≥ columns), by `LDLᵀ` without pivoting (divisions only, so it runs
/// on the symbolic scalar); the diagonal of `D` goes to `pivots`.
#[allow(clippy::needless_range_loop)] // triangular index loops
fn ldl_inverse<S: Scalar>(d: &[[S; 6]; 6], n: usize, pivots: &mut [S]) -> Mat6<S> {
    let (zero, one) = (S::zero(), S::one());
    let mut l = [[zero; 6]; 6];
    let mut diag = [zero; 6];
    let mut diag_inv = [zero; 6];
    for j in 0..n {
        let mut djj = d[j][j];
        for k in 0..j {
            djj -= l[j][k] * l[j][k] * diag[k];
        }
        diag[j] = djj;
        diag_inv[j] = one / djj;
        pivots[j] = djj;
        for i in j + 1..n {
            let mut x = d[i][j];
            for k in 0..j {
                x -= l[i][k] * l[j][k] * diag[k];
            }
            l[i][j] = x * diag_inv[j];
        }
    }
    // L⁻¹ (unit lower triangular), then D⁻¹ = L⁻ᵀ diag⁻¹ L⁻¹.
    let mut li = [[zero; 6]; 6];
    for c in 0..n {
        li[c][c] = one;
        for i in c + 1..n {
            let mut x = zero;
            for k in c..i {
                x -= l[i][k] * li[k][c];
            }
            li[i][c] = x;
        }
    }
    let mut inv = Mat6::zero();
    for c in 0..n {
        for r in c..n {
            let mut x = li[r][r] * diag_inv[r] * li[r][c];
            for k in r + 1..n {
                x += li[k][r] * diag_inv[k] * li[k][c];
            }
            inv.0[r][c] = x;
            inv.0[c][r] = x;
        }
    }
    inv
}
