//! The configuration space as a Lie group (`gendyn_core::configuration`): round trips,
//! the Jacobians of `integrate` against central finite differences on the group, the
//! small-angle forms against the closed forms where they meet, and near zero rotation.
//! The model has every joint kind: a free-flyer root, inner floating and planar joints,
//! spherical joints, revolute, continuous and prismatic ones (the random tree of
//! `tests/reference/floating/floating_tree_b.urdf`).

use gendyn_core::configuration::{
    difference, integrate, integrate_jacobians, neutral, normalize, random_configuration,
};
use gendyn_core::{JointKind, Model};
use gendyn_tests::{FloatingReference, TestRng};

fn model() -> Model {
    FloatingReference::load("floating_tree_b").model()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

/// Central differences on the group of `∂ integrate(q, v) / ∂q` and `/ ∂v`, column-major.
fn finite_difference_jacobians(
    model: &Model,
    q: &[f64],
    v: &[f64],
    h: f64,
) -> (Vec<f64>, Vec<f64>) {
    let (nq, n) = (model.nq(), model.nv());
    let mut x0 = vec![0.0; nq];
    integrate(model, q, v, &mut x0).unwrap();
    let (mut jq, mut jv) = (vec![0.0; n * n], vec![0.0; n * n]);
    let (mut qa, mut xa, mut d_plus, mut d_minus) =
        (vec![0.0; nq], vec![0.0; nq], vec![0.0; n], vec![0.0; n]);
    for k in 0..n {
        for (sign, out) in [(1.0, &mut d_plus), (-1.0, &mut d_minus)] {
            let mut e = vec![0.0; n];
            e[k] = sign * h;
            // ∂/∂q: move q along e first.
            integrate(model, q, &e, &mut qa).unwrap();
            integrate(model, &qa, v, &mut xa).unwrap();
            difference(model, &x0, &xa, out).unwrap();
        }
        for r in 0..n {
            jq[r + n * k] = (d_plus[r] - d_minus[r]) / (2.0 * h);
        }
        for (sign, out) in [(1.0, &mut d_plus), (-1.0, &mut d_minus)] {
            let mut w = v.to_vec();
            w[k] += sign * h;
            integrate(model, q, &w, &mut xa).unwrap();
            difference(model, &x0, &xa, out).unwrap();
        }
        for r in 0..n {
            jv[r + n * k] = (d_plus[r] - d_minus[r]) / (2.0 * h);
        }
    }
    (jq, jv)
}

#[test]
fn every_joint_kind_is_present() {
    let m = model();
    for kind in [
        JointKind::FreeFlyer,
        JointKind::Spherical,
        JointKind::Planar,
        JointKind::Revolute,
        JointKind::Continuous,
        JointKind::Prismatic,
    ] {
        assert!(
            m.joints().iter().any(|j| j.kind == kind),
            "{kind:?} missing"
        );
    }
}

#[test]
fn difference_inverts_integrate_at_every_scale() {
    let m = model();
    let mut rng = TestRng::new(7);
    let (mut x, mut v_back) = (vec![0.0; m.nq()], vec![0.0; m.nv()]);
    // Up to 1.5 per entry: rotations stay below π (beyond, `difference` takes the shorter one).
    for scale in [0.0, 1e-12, 1e-8, 1e-4, 0.05, 0.0999, 0.1001, 0.5, 1.0, 1.5] {
        for _ in 0..20 {
            let q = random_configuration(&m, &mut rng);
            let v = rng.vector(m.nv(), scale);
            integrate(&m, &q, &v, &mut x).unwrap();
            difference(&m, &q, &x, &mut v_back).unwrap();
            let d = max_abs_diff(&v_back, &v);
            assert!(d <= 1e-12 * scale.max(1e-3), "scale {scale}: {d:e}");
            // Quaternions stay unit.
            for j in m.joints() {
                if let Some(o) = j.kind.quaternion_offset() {
                    let qn: f64 = x[j.idx_q + o..j.idx_q + o + 4].iter().map(|a| a * a).sum();
                    assert!((qn.sqrt() - 1.0).abs() < 1e-15, "{}: {qn}", j.name);
                }
            }
        }
    }
    // The neutral configuration is the identity: difference(neutral, neutral) = 0.
    let q0 = neutral(&m);
    difference(&m, &q0, &q0, &mut v_back).unwrap();
    assert!(v_back.iter().all(|&x| x == 0.0));
}

#[test]
fn integrate_jacobians_match_finite_differences_on_the_group() {
    let m = model();
    let n = m.nv();
    let mut rng = TestRng::new(11);
    let (mut jq, mut jv) = (vec![0.0; n * n], vec![0.0; n * n]);
    // Rotations from zero through the series switch (0.1 rad) to large.
    for scale in [0.0, 1e-7, 1e-3, 0.06, 0.3, 1.5] {
        for _ in 0..5 {
            let q = random_configuration(&m, &mut rng);
            let v = rng.vector(n, scale);
            integrate_jacobians(&m, &q, &v, &mut jq, &mut jv).unwrap();
            let (fq, fv) = finite_difference_jacobians(&m, &q, &v, 1e-5);
            let (dq, dv) = (max_abs_diff(&jq, &fq), max_abs_diff(&jv, &fv));
            assert!(
                dq < 1e-8 && dv < 1e-8,
                "scale {scale}: d/dq {dq:e}, d/dv {dv:e}"
            );
        }
    }
    // At v = 0 both are the identity, exactly.
    let q = random_configuration(&m, &mut rng);
    integrate_jacobians(&m, &q, &vec![0.0; n], &mut jq, &mut jv).unwrap();
    for r in 0..n {
        for c in 0..n {
            let e = if r == c { 1.0 } else { 0.0 };
            assert_eq!((jq[r + n * c], jv[r + n * c]), (e, e), "({r}, {c})");
        }
    }
}

#[test]
fn small_angle_forms_meet_the_closed_forms_at_the_switch() {
    // Just below and just above 0.1 rad (where the series hand over to the closed forms)
    // the Jacobians and the integrated configuration agree to rounding: a jump there would
    // show as a difference far above the 2e-15 the step itself explains.
    let m = model();
    let n = m.nv();
    let mut rng = TestRng::new(3);
    let q = random_configuration(&m, &mut rng);
    let dir: Vec<f64> = {
        let d = rng.vector(n, 1.0);
        let norm = d.iter().map(|x| x * x).sum::<f64>().sqrt();
        d.iter().map(|x| x / norm).collect()
    };
    let mut out = Vec::new();
    for theta in [0.1 * (1.0 - 1e-14), 0.1 * (1.0 + 1e-14)] {
        // Scale each joint's angular part to norm θ.
        let mut v = dir.clone();
        for j in m.joints() {
            let ang = match j.kind {
                JointKind::FreeFlyer => Some(j.idx_v + 3..j.idx_v + 6),
                JointKind::Spherical => Some(j.idx_v..j.idx_v + 3),
                JointKind::Planar => Some(j.idx_v + 2..j.idx_v + 3),
                _ => None,
            };
            if let Some(r) = ang {
                let norm = v[r.clone()].iter().map(|x| x * x).sum::<f64>().sqrt();
                v[r].iter_mut().for_each(|x| *x *= theta / norm);
            }
        }
        let (mut jq, mut jv, mut x) = (vec![0.0; n * n], vec![0.0; n * n], vec![0.0; m.nq()]);
        integrate_jacobians(&m, &q, &v, &mut jq, &mut jv).unwrap();
        integrate(&m, &q, &v, &mut x).unwrap();
        out.push((jq, jv, x));
    }
    let (a, b) = (&out[0], &out[1]);
    assert!(
        max_abs_diff(&a.0, &b.0) < 1e-13,
        "{:e}",
        max_abs_diff(&a.0, &b.0)
    );
    assert!(
        max_abs_diff(&a.1, &b.1) < 1e-13,
        "{:e}",
        max_abs_diff(&a.1, &b.1)
    );
    assert!(
        max_abs_diff(&a.2, &b.2) < 1e-13,
        "{:e}",
        max_abs_diff(&a.2, &b.2)
    );
}

#[test]
fn tiny_rotations_are_exact_to_rounding() {
    // For |ω| = 1e-9 the exponential is first order to rounding: integrating a pure
    // rotation of a spherical joint from the identity gives [ω/2, 1] to 1e-18.
    let m = model();
    let j = m
        .joints()
        .iter()
        .find(|j| j.kind == JointKind::Spherical)
        .unwrap();
    let q = neutral(&m);
    let mut v = vec![0.0; m.nv()];
    v[j.idx_v..j.idx_v + 3].copy_from_slice(&[1e-9, -2e-9, 0.5e-9]);
    let mut x = vec![0.0; m.nq()];
    integrate(&m, &q, &v, &mut x).unwrap();
    let quat = &x[j.idx_q..j.idx_q + 4];
    let expect = [0.5e-9, -1e-9, 0.25e-9, 1.0];
    assert!(max_abs_diff(quat, &expect) < 1e-18, "{quat:?}");
    let mut back = vec![0.0; m.nv()];
    difference(&m, &q, &x, &mut back).unwrap();
    assert!(
        max_abs_diff(&back, &v) < 1e-24,
        "{:e}",
        max_abs_diff(&back, &v)
    );
}

#[test]
fn normalize_and_random_configurations() {
    let m = model();
    let mut rng = TestRng::new(5);
    let mut q = random_configuration(&m, &mut rng);
    for j in m.joints() {
        if let Some(o) = j.kind.quaternion_offset() {
            q[j.idx_q + o..j.idx_q + o + 4]
                .iter_mut()
                .for_each(|x| *x *= 3.0);
        }
    }
    normalize(&m, &mut q).unwrap();
    for j in m.joints() {
        if let Some(o) = j.kind.quaternion_offset() {
            let n: f64 = q[j.idx_q + o..j.idx_q + o + 4].iter().map(|a| a * a).sum();
            assert!((n - 1.0).abs() < 1e-15);
        }
        if matches!(j.kind, JointKind::Revolute | JointKind::Prismatic) {
            assert!(q[j.idx_q] >= j.limits.lower && q[j.idx_q] <= j.limits.upper);
        }
    }
    assert!(normalize(&m, &mut q[1..]).is_err());
}
