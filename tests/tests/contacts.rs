//! Contacts: the friction cones against their definitions (the rectangle's 16 faces against
//! the cone spanned by its corner pyramids, by LP), and the contact rows against the
//! kinematics they stand for (`A = ∂Φ/∂q` on the manifold, `b = −J̇q̇`), on Solo-12's point
//! feet and Talos' flat soles; bad contacts are errors naming the input.

#![allow(clippy::needless_range_loop)]

use gendyn_core::configuration;
use gendyn_core::nalgebra::{Matrix3, Rotation3, Vector3};
use gendyn_core::{
    Constraint, ConstraintBuffers, ConstraintState, Contact, ContactSet, FramePoseTask,
    FrictionCone, LinkMotionKernel,
};
use gendyn_tests::TestRng;
use microlp::{ComparisonOp, OptimizationDirection, Problem};

/// Whether `w` is a non-negative combination of `generators` (LP feasibility).
fn in_span(generators: &[[f64; 6]], w: &[f64; 6]) -> bool {
    let mut p = Problem::new(OptimizationDirection::Minimize);
    let vars: Vec<_> = generators
        .iter()
        .map(|_| p.add_var(1.0, (0.0, f64::INFINITY)))
        .collect();
    for r in 0..6 {
        let row: Vec<_> = vars
            .iter()
            .zip(generators)
            .map(|(v, g)| (*v, g[r]))
            .collect();
        p.add_constraint(&row[..], ComparisonOp::Eq, w[r]);
    }
    match p.solve() {
        Ok(microlp::SolveOutcome::Solution(_)) => true,
        Err(microlp::Error::Infeasible) => false,
        other => panic!("microlp: {other:?}"),
    }
}

/// The wrenches (root-frame axes, at the sole's centre) of the edges `(±μ/√2, ±μ/√2, 1)` of
/// the square pyramids inscribed in the cones at the rectangle's corners: the cone they span is the contact wrench cone.
fn corner_generators(rot: &Matrix3<f64>, x: f64, y: f64, mu: f64) -> Vec<[f64; 6]> {
    let m = mu / 2f64.sqrt();
    let mut out = Vec::new();
    for (px, py) in [(x, y), (x, -y), (-x, y), (-x, -y)] {
        for f in [[m, m, 1.0], [m, -m, 1.0], [-m, m, 1.0], [-m, -m, 1.0]] {
            let p = Vector3::new(px, py, 0.0);
            let f = Vector3::from(f);
            let (fw, tw) = (rot * f, rot * p.cross(&f));
            out.push([fw.x, fw.y, fw.z, tw.x, tw.y, tw.z]);
        }
    }
    out
}

fn faces(cone: &FrictionCone, w: &[f64]) -> Vec<f64> {
    cone.g
        .chunks(cone.dim)
        .map(|row| row.iter().zip(w).map(|(a, b)| a * b).sum())
        .collect()
}

#[test]
fn the_rectangle_cone_is_the_span_of_its_corner_pyramids() {
    let mut rng = TestRng::new(17);
    for case in 0..3 {
        let rot = if case == 0 {
            Matrix3::identity()
        } else {
            *Rotation3::from_scaled_axis(Vector3::from_vec(rng.vector(3, 1.0))).matrix()
        };
        let (x, y, mu) = (0.1 + 0.05 * case as f64, 0.05, 0.4 + 0.2 * case as f64);
        let cone = FrictionCone::rectangle(&rot, x, y, mu);
        assert_eq!((cone.dim, cone.rows()), (6, 16));
        let generators = corner_generators(&rot, x, y, mu);
        // Every generator satisfies every face (the span is inside), and every face is
        // tight at some generators (no face is slack).
        for face in 0..16 {
            let values: Vec<f64> = generators.iter().map(|g| faces(&cone, g)[face]).collect();
            assert!(
                values.iter().all(|v| *v <= 1e-12),
                "case {case} face {face}: {values:?}"
            );
            assert!(
                values.iter().any(|v| v.abs() < 1e-12),
                "case {case} face {face} is slack at every generator"
            );
        }
        // Wrenches inside the faces are in the span; just outside one face they are not.
        let m = mu / 2f64.sqrt();
        let (mut inside, mut outside) = (0, 0);
        for _ in 0..400 {
            let local = [
                rng.range(-m, m),
                rng.range(-m, m),
                1.0,
                rng.range(-y, y),
                rng.range(-x, x),
                rng.range(-m * (x + y), m * (x + y)),
            ];
            let f = rot * Vector3::new(local[0], local[1], local[2]);
            let t = rot * Vector3::new(local[3], local[4], local[5]);
            let w = [f.x, f.y, f.z, t.x, t.y, t.z];
            let worst = faces(&cone, &w)
                .into_iter()
                .fold(f64::NEG_INFINITY, f64::max);
            if worst <= -1e-9 {
                assert!(
                    in_span(&generators, &w),
                    "case {case}: {w:?} inside the faces"
                );
                inside += 1;
            } else if worst >= 1e-6 {
                assert!(
                    !in_span(&generators, &w),
                    "case {case}: {w:?} outside a face"
                );
                outside += 1;
            }
        }
        assert!(
            inside > 20 && outside > 20,
            "case {case}: {inside} inside, {outside} outside"
        );
        assert!(cone.margin(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]).abs() < 1e-15);
    }
}

#[test]
fn the_pyramid_is_inscribed_in_the_friction_cone() {
    let mut rng = TestRng::new(3);
    for faces_count in [3, 4, 8] {
        let normal = [0.3, -0.2, 1.0];
        let n = Vector3::from(normal).normalize();
        let mu = 0.6;
        let cone = FrictionCone::pyramid(normal, mu, faces_count);
        assert_eq!(cone.rows(), faces_count);
        for _ in 0..200 {
            // A random tangent direction.
            let r = Vector3::from_vec(rng.vector(3, 1.0));
            let t = (r - n * n.dot(&r)).normalize();
            let scale = rng.range(0.1, 10.0);
            // Beyond the cone: outside the pyramid.
            let f = (n + t * (mu * 1.001)) * scale;
            assert!(cone.margin(f.as_slice()) < 0.0);
            // Inside the circle the pyramid's faces touch: inside the pyramid.
            let inner = mu * (std::f64::consts::PI / faces_count as f64).cos();
            let f = (n + t * (inner * 0.999)) * scale;
            assert!(cone.margin(f.as_slice()) > 0.0);
        }
        // Pulling on the ground is outside.
        assert!(cone.margin((-n).as_slice()) < 0.0);
    }
}

/// Central differences of Φ along `δ` on the manifold against `A δ`, and of `A q̇` along
/// `q̇` against `−b` (with `q̈ = 0`).
fn check_rows(set: &mut ContactSet, q: &[f64], qd: &[f64], tol: f64) {
    let (nq, n, m) = (set.nq(), set.nv(), set.rows());
    let model_space = set_space(set);
    let mut buffers = ConstraintBuffers::new(set);
    let mut eval = |set: &mut ContactSet, q: &[f64], qd: &[f64]| {
        set.evaluate(&ConstraintState::new(q, qd, 0.0, &[]), &mut buffers.terms())
            .unwrap();
        (
            buffers.a.clone(),
            buffers.b.clone(),
            buffers.phi.clone(),
            buffers.phi_dot.clone(),
        )
    };
    let (a, b, _, phi_dot) = eval(set, q, qd);
    let eps = 1e-6;
    let step = |sign: f64, v: &[f64]| {
        let dq: Vec<f64> = v.iter().map(|x| sign * eps * x).collect();
        let mut out = vec![0.0; nq];
        configuration::integrate(&model_space, q, &dq, &mut out).unwrap();
        out
    };
    let (plus, minus) = (
        eval(set, &step(1.0, qd), qd),
        eval(set, &step(-1.0, qd), qd),
    );
    for i in 0..m {
        let a_qd: f64 = (0..n).map(|j| a[i + m * j] * qd[j]).sum();
        assert!((phi_dot[i] - a_qd).abs() < 1e-12, "row {i}: Φ̇ ≠ A q̇");
        let dphi = (plus.2[i] - minus.2[i]) / (2.0 * eps);
        assert!(
            (dphi - a_qd).abs() < tol * (1.0 + a_qd.abs()),
            "row {i}: dΦ/dt {dphi} vs A q̇ {a_qd}"
        );
        let rate = |t: &(Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>)| {
            (0..n).map(|j| t.0[i + m * j] * qd[j]).sum::<f64>()
        };
        let d_aqd = (rate(&plus) - rate(&minus)) / (2.0 * eps);
        assert!(
            (d_aqd + b[i]).abs() < tol * (1.0 + b[i].abs()),
            "row {i}: d(A q̇)/dt {d_aqd} vs −b {}",
            -b[i]
        );
    }
}

fn set_space(set: &ContactSet) -> gendyn_core::Model {
    // The set keeps its own copy of the model; the tests use the shipped one.
    let name = if set.nv() == 18 { "solo12" } else { "talos" };
    gendyn_robots::by_name(name).unwrap().model().unwrap()
}

#[test]
fn point_feet_rows_are_the_feet_kinematics_on_solo12() {
    let solo = gendyn_robots::by_name("solo12").unwrap();
    let model = solo.model().unwrap();
    let q0 = solo.named_configuration("standing").unwrap();
    let feet = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"];
    let contacts = feet
        .iter()
        .map(|f| Contact::point(f, [0.0; 3], 0.6))
        .collect();
    let mut set = ContactSet::new("stance", &model, contacts, &q0).unwrap();
    assert_eq!(
        (set.rows(), set.holonomic_rows(), set.nq(), set.nv()),
        (12, 12, 19, 18)
    );
    let mut buffers = ConstraintBuffers::new(&set);
    let v0 = vec![0.0; 18];
    set.evaluate(
        &ConstraintState::new(&q0, &v0, 0.0, &[]),
        &mut buffers.terms(),
    )
    .unwrap();
    assert!(
        buffers.phi.iter().all(|x| x.abs() < 1e-15),
        "anchored where the feet are"
    );
    // Standing: the feet are on the ground plane below the base.
    for i in 0..4 {
        let (p, _) = set.anchor(i);
        assert!(p.z < q0[2] - 0.1, "{} at {p:?}", feet[i]);
    }
    let mut rng = TestRng::new(8);
    for _ in 0..3 {
        let q = configuration::random_configuration(&model, &mut rng);
        let qd = rng.vector(18, 1.0);
        check_rows(&mut set, &q, &qd, 1e-6);
    }
}

#[test]
fn flat_sole_rows_are_the_sole_kinematics_on_talos() {
    let talos = gendyn_robots::by_name("talos").unwrap();
    let model = talos.model().unwrap();
    let q0 = talos.named_configuration("half_sitting").unwrap();
    let soles = ["left_sole_link", "right_sole_link"];
    let contacts = soles
        .iter()
        .map(|s| Contact::flat(s, [0.0; 3], 0.1, 0.065, 0.5))
        .collect();
    let mut set = ContactSet::new("double_support", &model, contacts, &q0).unwrap();
    assert_eq!((set.rows(), set.cone_rows()), (12, 32));
    // At the anchor the rotation rows are exact derivatives (e = 0 there).
    let mut rng = TestRng::new(4);
    let qd = rng.vector(model.nv(), 1.0);
    check_rows(&mut set, &q0, &qd, 1e-6);
    // Away from it Φ̇ = ω is the first-order rate of e: the position rows stay exact.
    let q = configuration::random_configuration(&model, &mut rng);
    let mut buffers = ConstraintBuffers::new(&set);
    set.evaluate(
        &ConstraintState::new(&q, &qd, 0.0, &[]),
        &mut buffers.terms(),
    )
    .unwrap();
    assert!(buffers.phi.iter().all(|x| x.is_finite()));
    // A vertical push on both soles is inside both cones; a pull is not.
    let mut lambda = vec![0.0; 12];
    for i in 0..2 {
        let r = set.row_range(i);
        let (_, rot) = set.anchor(i);
        let up = rot.column(2);
        lambda[r.start..r.start + 3].copy_from_slice(&[300.0 * up.x, 300.0 * up.y, 300.0 * up.z]);
    }
    let margin = set.friction_margin(&lambda).unwrap();
    assert!(margin > 0.0, "{margin}");
    let pull: Vec<f64> = lambda.iter().map(|x| -x).collect();
    assert!(set.friction_margin(&pull).unwrap() < 0.0);
    // The stacked cone matrix is the per-contact cones.
    let mut g = vec![0.0; set.cone_rows() * 12];
    set.cone_matrix(&mut g).unwrap();
    let worst = g
        .chunks(12)
        .map(|row| {
            let dot: f64 = row.iter().zip(&lambda).map(|(a, b)| a * b).sum();
            -dot / row.iter().map(|a| a * a).sum::<f64>().sqrt()
        })
        .fold(f64::INFINITY, f64::min);
    assert!((worst - margin).abs() < 1e-9);
}

#[test]
fn bad_contacts_are_errors_naming_the_input() {
    let solo = gendyn_robots::by_name("solo12").unwrap();
    let model = solo.model().unwrap();
    let q0 = solo.named_configuration("standing").unwrap();
    let err = |c: Contact| {
        ContactSet::new("bad", &model, vec![c], &q0)
            .unwrap_err()
            .to_string()
    };
    let e = err(Contact::point("FL_FOOTT", [0.0; 3], 0.6));
    assert!(e.contains("FL_FOOTT") && e.contains("FL_FOOT"), "{e}");
    let e = err(Contact::point("FL_FOOT", [0.0; 3], 0.0));
    assert!(e.contains("FL_FOOT") && e.contains("μ"), "{e}");
    let e = err(Contact::point("FL_FOOT", [0.0; 3], f64::NAN));
    assert!(e.contains("μ"), "{e}");
    let e = err(Contact::flat("FL_FOOT", [0.0; 3], 0.0, 0.1, 0.6));
    assert!(e.contains("half_length"), "{e}");
    let mut c = Contact::point("FL_FOOT", [0.0; 3], 0.6);
    c.kind = gendyn_core::ContactKind::Point {
        normal: [0.0; 3],
        faces: 4,
    };
    assert!(err(c).contains("normal"));
    let e = ContactSet::new("none", &model, vec![], &q0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("at least one"), "{e}");
    // A configuration of the wrong length or with NaN is an error, not NaN rows.
    let mut set = ContactSet::new(
        "ok",
        &model,
        vec![Contact::point("FL_FOOT", [0.0; 3], 0.6)],
        &q0,
    )
    .unwrap();
    let mut buffers = ConstraintBuffers::new(&set);
    let v = vec![0.0; 18];
    let mut q = q0.clone();
    q[7] = f64::NAN;
    assert!(set
        .evaluate(
            &ConstraintState::new(&q, &v, 0.0, &[]),
            &mut buffers.terms()
        )
        .is_err());
    assert!(set
        .evaluate(
            &ConstraintState::new(&q0[..18], &v, 0.0, &[]),
            &mut buffers.terms()
        )
        .is_err());
}

#[test]
fn the_pose_task_rows_are_the_frame_kinematics_minus_the_reference() {
    use gendyn_core::task::{rpy_angular_motion, rpy_rotation};
    // ω and ω̇ of an RPY motion against central differences of R(t).
    let rpy = |t: f64| [0.3 * t.sin(), 0.2 + 0.5 * t, -0.4 * (2.0 * t).cos()];
    let rate = |t: f64| [0.3 * t.cos(), 0.5, 0.8 * (2.0 * t).sin()];
    let acc = |t: f64| [-0.3 * t.sin(), 0.0, 1.6 * (2.0 * t).cos()];
    let (t, eps) = (0.7, 1e-5);
    let r = |t: f64| {
        let a = rpy(t);
        rpy_rotation(a[0], a[1], a[2])
    };
    let (w, wd) = rpy_angular_motion(rpy(t), rate(t), acc(t));
    let skew = (r(t + eps) - r(t - eps)) / (2.0 * eps) * r(t).transpose();
    let fd = Vector3::new(skew[(2, 1)], skew[(0, 2)], skew[(1, 0)]);
    assert!((w - fd).norm() < 1e-8, "{w:?} vs {fd:?}");
    let w_at = |t: f64| rpy_angular_motion(rpy(t), rate(t), acc(t)).0;
    let fd = (w_at(t + eps) - w_at(t - eps)) / (2.0 * eps);
    assert!((wd - fd).norm() < 1e-7, "{wd:?} vs {fd:?}");

    // On Solo-12's base: Φ̇ = A q̇ − [ṗ_d; ω_d], dΦ/dt = Φ̇ at Φ = 0, d(A q̇)/dt = −b + [p̈_d; ω̇_d].
    let solo = gendyn_robots::by_name("solo12").unwrap();
    let model = solo.model().unwrap();
    let mut rng = TestRng::new(12);
    let q = configuration::random_configuration(&model, &mut rng);
    let qd = rng.vector(18, 1.0);
    let mut task = FramePoseTask::new("base", &model, "base_link", [0.01, 0.02, -0.03]).unwrap();
    let mut buffers = ConstraintBuffers::new(&task);
    // The reference: where the point is at q, moving at rate (ṗ_d, ω_d) = (0.1, −0.2, 0.3, …).
    let zero = vec![0.0; 18];
    task.evaluate(
        &ConstraintState::new(&q, &zero, 0.0, &[]).with_reference(&[0.0; 6], &[0.0; 6], &[0.0; 6]),
        &mut buffers.terms(),
    )
    .unwrap();
    let position = [buffers.phi[0], buffers.phi[1], buffers.phi[2]];
    // The attitude as roll–pitch–yaw: R = R_d exp(e) with R_d = I here, so solve by nalgebra.
    let e = Vector3::new(buffers.phi[3], buffers.phi[4], buffers.phi[5]);
    let (roll, pitch, yaw) = Rotation3::from_scaled_axis(e).euler_angles();
    let value = [position[0], position[1], position[2], roll, pitch, yaw];
    let value_d = [0.1, -0.2, 0.3, 0.2, -0.1, 0.4];
    let value_dd = [0.5, 0.0, -0.3, 0.1, 0.2, -0.2];
    let at = |task: &mut FramePoseTask, buffers: &mut ConstraintBuffers, q: &[f64], s: f64| {
        let r: Vec<f64> = (0..6).map(|k| value[k] + s * value_d[k]).collect();
        task.evaluate(
            &ConstraintState::new(q, &qd, s, &[]).with_reference(&r, &value_d, &value_dd),
            &mut buffers.terms(),
        )
        .unwrap();
        (
            buffers.phi.clone(),
            buffers.phi_dot.clone(),
            buffers.a.clone(),
            buffers.b.clone(),
        )
    };
    let (phi, phi_dot, a, _) = at(&mut task, &mut buffers, &q, 0.0);
    assert!(phi.iter().all(|x| x.abs() < 1e-12), "{phi:?}");
    let (w_d, _) = rpy_angular_motion(
        [value[3], value[4], value[5]],
        [value_d[3], value_d[4], value_d[5]],
        [0.0; 3],
    );
    let target = [value_d[0], value_d[1], value_d[2], w_d.x, w_d.y, w_d.z];
    for k in 0..6 {
        let aq: f64 = (0..18).map(|j| a[k + 6 * j] * qd[j]).sum();
        assert!(
            (phi_dot[k] - (aq - target[k])).abs() < 1e-12,
            "row {k}: Φ̇ = A q̇ − target"
        );
    }
    // Along q(s) = q ⊕ s q̇ with the reference moving at rate value_d (its angles linearly;
    // the reference's ω_d is the RPY rate map), Φ(s) changes at Φ̇ to first order.
    let eps = 1e-6;
    let step = |sign: f64| {
        let dq: Vec<f64> = qd.iter().map(|x| sign * eps * x).collect();
        let mut out = vec![0.0; 19];
        configuration::integrate(&model, &q, &dq, &mut out).unwrap();
        out
    };
    let plus = at(&mut task, &mut buffers, &step(1.0), eps).0;
    let minus = at(&mut task, &mut buffers, &step(-1.0), -eps).0;
    for k in 0..6 {
        let fd = (plus[k] - minus[k]) / (2.0 * eps);
        assert!(
            (fd - phi_dot[k]).abs() < 1e-6 * (1.0 + fd.abs()),
            "row {k}: dΦ/dt {fd} vs Φ̇ {}",
            phi_dot[k]
        );
    }
    // Unknown link, bad rows.
    let e = FramePoseTask::new("x", &model, "base_lnk", [0.0; 3])
        .unwrap_err()
        .to_string();
    assert!(e.contains("base_lnk") && e.contains("base_link"), "{e}");
    assert!(FramePoseTask::new("x", &model, "base_link", [0.0; 3])
        .unwrap()
        .select_rows(&[2, 1])
        .is_err());
    let sub = FramePoseTask::new("x", &model, "base_link", [0.0; 3])
        .unwrap()
        .select_rows(&[2, 3, 4])
        .unwrap();
    assert_eq!(Constraint::rows(&sub), 3);
}

#[test]
fn the_com_task_rows_are_the_centre_of_mass_kinematics_minus_the_reference() {
    use gendyn_core::{CenterOfMassTask, Dynamics, ModelDynamics};
    let talos = gendyn_robots::by_name("talos").unwrap();
    let model = talos.model().unwrap();
    let (nq, n) = (model.nq(), model.nv());
    let mut rng = TestRng::new(14);
    let q = talos.named_configuration("half_sitting").unwrap();
    let qd = rng.vector(n, 0.5);
    let mut dynamics = ModelDynamics::new(model.clone());
    let com = dynamics.center_of_mass(&q, None).unwrap();
    let mut task = CenterOfMassTask::new("com", &model).unwrap();
    let mut buffers = ConstraintBuffers::new(&task);
    let (rate, acc) = ([0.05, -0.02, 0.01], [0.3, 0.1, -0.2]);
    let mut at = |q: &[f64], s: f64| {
        let r: Vec<f64> = (0..3).map(|k| com[k] + s * rate[k]).collect();
        task.evaluate(
            &ConstraintState::new(q, &qd, s, &[]).with_reference(&r, &rate, &acc),
            &mut buffers.terms(),
        )
        .unwrap();
        (
            buffers.phi.clone(),
            buffers.phi_dot.clone(),
            buffers.a.clone(),
            buffers.b.clone(),
        )
    };
    let (phi, phi_dot, a, b) = at(&q, 0.0);
    assert!(phi.iter().all(|x| x.abs() < 1e-15));
    let bias = dynamics
        .center_of_mass_classical_acceleration(&q, &qd)
        .unwrap();
    for k in 0..3 {
        let aq: f64 = (0..n).map(|j| a[k + 3 * j] * qd[j]).sum();
        assert!((phi_dot[k] - (aq - rate[k])).abs() < 1e-12);
        assert!((b[k] - (acc[k] - bias[k])).abs() < 1e-12);
    }
    let eps = 1e-6;
    let step = |sign: f64| {
        let dq: Vec<f64> = qd.iter().map(|x| sign * eps * x).collect();
        let mut out = vec![0.0; nq];
        configuration::integrate(&model, &q, &dq, &mut out).unwrap();
        out
    };
    let (plus, minus) = (at(&step(1.0), eps).0, at(&step(-1.0), -eps).0);
    for k in 0..3 {
        let fd = (plus[k] - minus[k]) / (2.0 * eps);
        assert!(
            (fd - phi_dot[k]).abs() < 1e-7,
            "row {k}: {fd} vs {}",
            phi_dot[k]
        );
    }
    let horizontal = CenterOfMassTask::new("com", &model)
        .unwrap()
        .select_rows(&[0, 1])
        .unwrap();
    assert_eq!(Constraint::rows(&horizontal), 2);
    assert!(CenterOfMassTask::new("com", &model)
        .unwrap()
        .select_rows(&[3])
        .is_err());
}

#[test]
fn a_stack_is_its_members_rows_holonomic_first() {
    use gendyn_core::ConstraintStack;
    // planar3: knife edge (1 nonholonomic row) then four-bar (2 holonomic rows, 2 params):
    // stacked, the four-bar's rows come first, then the knife edge's; parameters in order.
    let member = |set: &str| gendyn_robots::generated_constraint("planar3", set).unwrap();
    let mut stack =
        ConstraintStack::new("both", vec![member("knife_edge"), member("four_bar")]).unwrap();
    assert_eq!(
        (
            stack.rows(),
            stack.holonomic_rows(),
            stack.parameter_count()
        ),
        (3, 2, 2)
    );
    assert_eq!(stack.parameter_name(0), "four_bar.ground_x");
    let mut rng = TestRng::new(2);
    let (q, qd) = (rng.vector(3, 1.0), rng.vector(3, 1.0));
    let params = [1.2, 0.3];
    let mut out = ConstraintBuffers::new(&stack);
    stack
        .evaluate(
            &ConstraintState::new(&q, &qd, 0.0, &params),
            &mut out.terms(),
        )
        .unwrap();
    let (mut knife, mut bar) = (member("knife_edge"), member("four_bar"));
    let mut k = ConstraintBuffers::new(knife.as_ref());
    let mut b = ConstraintBuffers::new(bar.as_ref());
    knife
        .evaluate(&ConstraintState::new(&q, &qd, 0.0, &[]), &mut k.terms())
        .unwrap();
    bar.evaluate(&ConstraintState::new(&q, &qd, 0.0, &params), &mut b.terms())
        .unwrap();
    for j in 0..3 {
        assert_eq!(out.a[3 * j], b.a[2 * j]);
        assert_eq!(out.a[1 + 3 * j], b.a[1 + 2 * j]);
        assert_eq!(out.a[2 + 3 * j], k.a[j]);
    }
    assert_eq!(out.b, [b.b[0], b.b[1], k.b[0]]);
    assert_eq!(out.phi, b.phi);
    assert_eq!(out.psi, k.psi);
    // Members of different robots are refused, naming them.
    let other = gendyn_robots::generated_constraint("panda", "circle").unwrap();
    let e = ConstraintStack::new("bad", vec![member("four_bar"), other])
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("circle") && e.contains("four_bar"), "{e}");
}

/// Every row a contact set or a pose task writes, at `state`.
fn rows_of(c: &mut dyn Constraint, state: &ConstraintState<'_>) -> Vec<f64> {
    let mut b = ConstraintBuffers::new(c);
    c.evaluate(state, &mut b.terms()).unwrap();
    [b.a, b.b, b.phi, b.phi_dot].concat()
}

/// `ours` and `theirs` write the same rows at `state`, to 1e-12 of their largest entry.
fn assert_same_rows(
    ours: &mut dyn Constraint,
    theirs: &mut dyn Constraint,
    state: &ConstraintState<'_>,
) {
    let (ours, theirs) = (rows_of(ours, state), rows_of(theirs, state));
    let scale = theirs.iter().fold(1.0f64, |s, x| s.max(x.abs()));
    for (i, (a, b)) in ours.iter().zip(&theirs).enumerate() {
        assert!((a - b).abs() < 1e-12 * scale, "entry {i}: {a} vs {b}");
    }
}

#[test]
fn rows_from_the_generated_link_motion_are_the_generic_rows() {
    // Solo-12: four feet (at their origins and at an offset, as point and flat contacts)
    // and the base pose task (at the origin and at an offset) from every generated
    // link-motion kernel that has their links (`Solo12::LINK_MOTIONS`: every link, the feet,
    // the base), against the same rows from the generic kinematics, at random states.
    let solo = gendyn_robots::by_name("solo12").unwrap();
    let model = solo.model().unwrap();
    let feet = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"];
    let having = |robot: &gendyn_robots::ShippedRobot, links: &[&str]| -> Vec<LinkMotionKernel> {
        robot
            .link_motions
            .iter()
            .filter(|k| links.iter().all(|l| k.links.contains(l)))
            .copied()
            .collect()
    };
    let (feet_kernels, base_kernels) = (having(solo, &feet), having(solo, &["base_link"]));
    assert_eq!((feet_kernels.len(), base_kernels.len()), (2, 2));
    assert_eq!(solo.link_motion(&feet).unwrap().links, feet);
    assert_eq!(
        solo.link_motion(&["base_link"]).unwrap().links,
        ["base_link"]
    );
    let kernel = solo.link_motions[0];
    let q0 = solo.named_configuration("standing").unwrap();
    let mut rng = TestRng::new(31);
    for offset in [[0.0; 3], [0.01, -0.02, 0.015]] {
        let mut contacts: Vec<Contact> = feet
            .iter()
            .map(|f| Contact::point(f, offset, 0.6))
            .collect();
        contacts[2] = Contact::flat("HL_FOOT", offset, 0.02, 0.01, 0.6);
        let mut generic = ContactSet::new("stance", &model, contacts, &q0).unwrap();
        let mut generated: Vec<ContactSet> = feet_kernels
            .iter()
            .map(|k| generic.clone().with_link_motion(*k).unwrap())
            .collect();
        let mut task = FramePoseTask::new("base", &model, "base_link", offset).unwrap();
        let mut task_generated: Vec<FramePoseTask> = base_kernels
            .iter()
            .map(|k| task.clone().with_link_motion(*k).unwrap())
            .collect();
        for _ in 0..4 {
            let q = configuration::random_configuration(&model, &mut rng);
            let qd = rng.vector(18, 2.0);
            let (r, rd, rdd) = (rng.vector(6, 0.5), rng.vector(6, 0.5), rng.vector(6, 0.5));
            let state = ConstraintState::new(&q, &qd, 0.0, &[]);
            let tracked = state.with_reference(&r, &rd, &rdd);
            for g in &mut generated {
                assert_same_rows(g, &mut generic, &state);
            }
            for t in &mut task_generated {
                assert_same_rows(t, &mut task, &tracked);
            }
        }
    }
    // Talos: two flat soles and the torso's attitude, at random states, from the kernel
    // over every link and from the soles' and the torso's own.
    let talos = gendyn_robots::by_name("talos").unwrap();
    let talos_model = talos.model().unwrap();
    let sole_links = ["left_sole_link", "right_sole_link"];
    let (sole_kernels, torso_kernels) =
        (having(talos, &sole_links), having(talos, &["torso_2_link"]));
    assert_eq!((sole_kernels.len(), torso_kernels.len()), (2, 2));
    let q0_talos = talos.named_configuration("half_sitting").unwrap();
    let soles = sole_links
        .map(|l| Contact::flat(l, [0.0; 3], 0.1, 0.05, 0.6))
        .to_vec();
    let mut generic = ContactSet::new("soles", &talos_model, soles, &q0_talos).unwrap();
    let mut generated: Vec<ContactSet> = sole_kernels
        .iter()
        .map(|k| generic.clone().with_link_motion(*k).unwrap())
        .collect();
    let mut torso = FramePoseTask::new("torso", &talos_model, "torso_2_link", [0.0; 3])
        .unwrap()
        .select_rows(&[3, 4, 5])
        .unwrap();
    let mut torso_generated: Vec<FramePoseTask> = torso_kernels
        .iter()
        .map(|k| torso.clone().with_link_motion(*k).unwrap())
        .collect();
    for _ in 0..3 {
        let q = configuration::random_configuration(&talos_model, &mut rng);
        let qd = rng.vector(50, 1.0);
        let (r, rd, rdd) = (rng.vector(6, 0.5), rng.vector(6, 0.5), rng.vector(6, 0.5));
        let state = ConstraintState::new(&q, &qd, 0.0, &[]);
        for g in &mut generated {
            assert_same_rows(g, &mut generic, &state);
        }
        let tracked = state.with_reference(&r, &rd, &rdd);
        for t in &mut torso_generated {
            assert_same_rows(t, &mut torso, &tracked);
        }
    }
    // Refused: a link the kernel lacks, another robot's kernel, and a kernel generated
    // from a different model of the same size (a Planar2 with its tip 10 cm further out).
    let set = ContactSet::new(
        "knee",
        &model,
        vec![Contact::point("FL_LOWER_LEG", [0.0; 3], 0.6)],
        &q0,
    )
    .unwrap();
    let e = set.with_link_motion(kernel).unwrap_err().to_string();
    assert!(e.contains("FL_LOWER_LEG") && e.contains("FL_FOOT"), "{e}");
    let e = FramePoseTask::new("base", &model, "base_link", [0.0; 3])
        .unwrap()
        .with_link_motion(solo.link_motion(&feet).unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("base_link"), "{e}");
    let panda = gendyn_robots::by_name("panda").unwrap().link_motions[0];
    let task = FramePoseTask::new("base", &model, "base_link", [0.0; 3]).unwrap();
    let e = task.with_link_motion(panda).unwrap_err().to_string();
    assert!(e.contains("nq = 7") && e.contains("nq = 19"), "{e}");
    let planar = gendyn_robots::by_name("planar2").unwrap();
    let longer = planar
        .urdf
        .replacen("xyz=\"0.8 0 0\"", "xyz=\"0.9 0 0\"", 1);
    assert_ne!(longer, planar.urdf, "the edit applies");
    let other = gendyn_core::Model::from_urdf_str(&longer, "planar2_long.urdf").unwrap();
    let tip = FramePoseTask::new("tip", &other, "tip", [0.0; 3]).unwrap();
    let e = tip
        .with_link_motion(planar.link_motions[0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("differs") && e.contains("tip"), "{e}");
}
