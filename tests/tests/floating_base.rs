//! Floating-base and multi-coordinate joints against numeric Pinocchio
//! (`tests/reference/floating/*.json`, written by `tests/reference/floating.py`): Solo-12 and
//! Talos with a free-flyer root, and two random trees with inner floating and planar joints
//! (one with a free-flyer root and spherical joints). The generic path's M, h, g, RNEA,
//! ABA, Coriolis matrix, energies, link placements and Jacobians, centre of mass and its
//! Jacobian, centroidal momentum matrix and momentum, and the Lie-group
//! `integrate` and its Jacobians, to 1e-10 in the norm of docs/theory.md §1.

use gendyn_core::configuration;
use gendyn_core::{Dynamics, JacobianFrame, JointKind, ModelDynamics};
use gendyn_tests::{
    deviation, jacobian_to_ours, matrix_to_ours, rows_to_ours, to_ours, FloatingReference,
    Placement,
};
use std::f64::consts::PI;

const TOL: f64 = 1e-10;
const CASES: [&str; 4] = ["floating_tree_a", "floating_tree_b", "solo12", "talos"];

/// The file's `n × n` matrix (rows and columns velocity-indexed) in gendyn's order.
fn square(perm: &[usize], rows: &[Vec<f64>]) -> Vec<f64> {
    matrix_to_ours(perm, rows)
}

fn check_case(name: &str) {
    let reference = FloatingReference::load(name);
    let model = reference.model();
    assert_eq!(
        (model.nq(), model.nv()),
        (reference.nq, reference.nv),
        "{name}: nq, nv"
    );
    assert_eq!(model.gravity(), reference.gravity);
    let (pq, pv) = reference.permutations(&model);
    let (nq, n) = (model.nq(), model.nv());
    let mut dynamics = ModelDynamics::new(model.clone());
    let mut worst: Vec<(&str, f64)> = Vec::new();
    let mut m = vec![0.0; n * n];
    let mut v = vec![0.0; n];
    let mut jac = vec![0.0; 6 * n];
    let mut q_next = vec![0.0; nq];
    let (mut jq, mut jv) = (vec![0.0; n * n], vec![0.0; n * n]);
    for (k, s) in reference.states.iter().enumerate() {
        let q = to_ours(&pq, &s.q);
        let qd = to_ours(&pv, &s.qd);
        let qdd = to_ours(&pv, &s.qdd);
        let tau_in = to_ours(&pv, &s.tau_in);
        let mut check = |what: &'static str, detail: &str, ours: &[f64], theirs: &[f64]| {
            let d = deviation(ours, theirs);
            match worst.iter_mut().find(|(w, _)| *w == what) {
                Some((_, x)) => *x = x.max(d),
                None => worst.push((what, d)),
            }
            assert!(
                d <= TOL,
                "{name} state {k}: {what}{detail} deviates by {d:.3e}\n ours {ours:?}\n ref  {theirs:?}"
            );
        };
        dynamics.mass_matrix(&q, &mut m).unwrap();
        check("M", "", &m, &square(&pv, &s.m));
        dynamics.nonlinear_effects(&q, &qd, &mut v).unwrap();
        check("h", "", &v, &to_ours(&pv, &s.h));
        dynamics.gravity_torque(&q, &mut v).unwrap();
        check("g", "", &v, &to_ours(&pv, &s.g));
        dynamics.inverse_dynamics(&q, &qd, &qdd, &mut v).unwrap();
        check("rnea", "", &v, &to_ours(&pv, &s.tau));
        dynamics.forward_dynamics(&q, &qd, &tau_in, &mut v).unwrap();
        check("aba", "", &v, &to_ours(&pv, &s.aba));
        dynamics.coriolis_matrix(&q, &qd, &mut m).unwrap();
        check("C", "", &m, &square(&pv, &s.c));
        // The analytical RNEA derivatives (held to 1e-9, derivatives' norm).
        let (mut dq, mut dv) = (vec![0.0; n * n], vec![0.0; n * n]);
        dynamics
            .inverse_dynamics_derivatives(&q, &qd, &qdd, &mut dq, &mut dv)
            .unwrap();
        for (what, ours, theirs) in [("dtau/dq", &dq, &s.dtau_dq), ("dtau/dv", &dv, &s.dtau_dqd)] {
            let d = deviation(ours, &square(&pv, theirs));
            assert!(d <= 1e-9, "{name} state {k}: {what} deviates by {d:.3e}");
        }
        let ke = dynamics.kinetic_energy(&q, &qd).unwrap();
        check("kinetic energy", "", &[ke], &[s.kinetic]);
        let pe = dynamics.potential_energy(&q).unwrap();
        check("potential energy", "", &[pe], &[s.potential]);
        for link in &reference.links {
            let p = dynamics.link_placement(&q, link).unwrap();
            let r: &Placement = &s.placements[link];
            check(
                "placement",
                &format!(" of {link}"),
                &p.to_array(),
                &r.to_array(),
            );
            for frame in [
                JacobianFrame::Local,
                JacobianFrame::World,
                JacobianFrame::LocalWorldAligned,
            ] {
                dynamics
                    .link_jacobian(&q, link, [0.0; 3], frame, &mut jac)
                    .unwrap();
                let j_ref = jacobian_to_ours(&pv, &s.jacobians[link][frame.name()]);
                check(
                    "jacobian",
                    &format!(" {} of {link}", frame.name()),
                    &jac,
                    &j_ref,
                );
            }
        }
        let mut jc = vec![0.0; 3 * n];
        let com = dynamics.center_of_mass(&q, Some(&mut jc)).unwrap();
        check("com", "", &com, &s.com);
        check("com jacobian", "", &jc, &rows_to_ours(&pv, &s.com_jacobian));
        dynamics.centroidal_momentum_matrix(&q, &mut jac).unwrap();
        check("A_G", "", &jac, &rows_to_ours(&pv, &s.centroidal_matrix));
        let hg = dynamics.centroidal_momentum(&q, &qd).unwrap();
        check("h_G", "", &hg, &s.centroidal_momentum);
        // The Lie group.
        let step = to_ours(&pv, &s.step);
        configuration::integrate(&model, &q, &step, &mut q_next).unwrap();
        configuration::difference(&model, &q, &q_next, &mut v).unwrap();
        check("difference(q, integrate(q, v))", "", &v, &step);
        let integrated = to_ours(&pq, &s.integrated);
        // The file's angles come back from (cos, sin) in (−π, π]; ours are not wrapped.
        for j in model.joints() {
            let angle = match j.kind {
                JointKind::Continuous => Some(j.idx_q),
                JointKind::Planar => Some(j.idx_q + 2),
                _ => None,
            };
            if let Some(i) = angle {
                let d = q_next[i] - integrated[i];
                q_next[i] = integrated[i] + (d + PI).rem_euclid(2.0 * PI) - PI;
            }
        }
        check("integrate", "", &q_next, &integrated);
        configuration::integrate_jacobians(&model, &q, &step, &mut jq, &mut jv).unwrap();
        check("d integrate / dq", "", &jq, &square(&pv, &s.integrate_dq));
        check("d integrate / dv", "", &jv, &square(&pv, &s.integrate_dv));
    }
    let summary: Vec<String> = worst.iter().map(|(w, d)| format!("{w} {d:.1e}")).collect();
    println!(
        "{name}: nq {nq} nv {n}, {} states, worst: {}",
        reference.states.len(),
        summary.join(", ")
    );
}

#[test]
fn random_tree_with_inner_floating_and_planar_joints_matches_pinocchio() {
    check_case(CASES[0]);
}

#[test]
fn random_tree_with_free_flyer_root_and_spherical_joints_matches_pinocchio() {
    check_case(CASES[1]);
}

#[test]
fn solo12_with_free_flyer_root_matches_pinocchio() {
    check_case(CASES[2]);
}

#[test]
fn talos_with_free_flyer_root_matches_pinocchio() {
    check_case(CASES[3]);
}

/// The generated Solo-12 (every kernel that applies) and Talos (core, ABA, centre of mass)
/// against the same references, through the `Dynamics` trait and the typed derivative and
/// link kernels; derivatives (tangent space) to 1e-9.
fn check_generated(name: &str) {
    use gendyn_core::nalgebra::{DVector, SVector};
    let reference = FloatingReference::load(name);
    let shipped = gendyn_robots::by_name(name).expect("shipped");
    let model = shipped.model().unwrap();
    let (pq, pv) = reference.permutations(&model);
    let n = model.nv();
    let mut robot = (shipped.generated)();
    assert_eq!((robot.nq(), robot.nv()), (model.nq(), n));
    let (mut m, mut v, mut jc) = (vec![0.0; n * n], vec![0.0; n], vec![0.0; 3 * n]);
    let mut kin = vec![0.0; 12 + 6 * n];
    let mut worst: Vec<(&str, f64)> = Vec::new();
    for (k, s) in reference.states.iter().enumerate() {
        let q = to_ours(&pq, &s.q);
        let qd = to_ours(&pv, &s.qd);
        let qdd = to_ours(&pv, &s.qdd);
        let tau_in = to_ours(&pv, &s.tau_in);
        let mut check = |what: &'static str, tol: f64, ours: &[f64], theirs: &[f64]| {
            let d = deviation(ours, theirs);
            match worst.iter_mut().find(|(w, _)| *w == what) {
                Some((_, x)) => *x = x.max(d),
                None => worst.push((what, d)),
            }
            assert!(
                d <= tol,
                "generated {name} state {k}: {what} deviates by {d:.3e}"
            );
        };
        robot.mass_matrix(&q, &mut m).unwrap();
        check("M", TOL, &m, &square(&pv, &s.m));
        robot.nonlinear_effects(&q, &qd, &mut v).unwrap();
        check("h", TOL, &v, &to_ours(&pv, &s.h));
        robot.gravity_torque(&q, &mut v).unwrap();
        check("g", TOL, &v, &to_ours(&pv, &s.g));
        robot.inverse_dynamics(&q, &qd, &qdd, &mut v).unwrap();
        check("rnea", TOL, &v, &to_ours(&pv, &s.tau));
        robot.forward_dynamics(&q, &qd, &tau_in, &mut v).unwrap();
        check("aba", TOL, &v, &to_ours(&pv, &s.aba));
        let com = robot.center_of_mass(&q, Some(&mut jc)).unwrap();
        check("com", TOL, &com, &s.com);
        check(
            "com jacobian",
            TOL,
            &jc,
            &rows_to_ours(&pv, &s.com_jacobian),
        );
        for link in shipped.generated_links {
            assert!((shipped.link_kinematics)(link, &q, &mut kin), "{link}");
            check(
                "placement",
                TOL,
                &kin[..12],
                &s.placements[*link].to_array(),
            );
            let j_ref = jacobian_to_ours(&pv, &s.jacobians[*link]["WORLD"]);
            check("WORLD jacobian", TOL, &kin[12..], &j_ref);
        }
        if name == "solo12" {
            use gendyn_robots::Solo12;
            robot.coriolis_matrix(&q, &qd, &mut m).unwrap();
            check("C", TOL, &m, &square(&pv, &s.c));
            let qs = SVector::<f64, 19>::from_column_slice(&q);
            let (qds, qdds, taus) = (
                SVector::<f64, 18>::from_column_slice(&qd),
                SVector::<f64, 18>::from_column_slice(&qdd),
                SVector::<f64, 18>::from_column_slice(&tau_in),
            );
            let (dq, dv) = Solo12::inverse_dynamics_derivatives(&qs, &qds, &qdds);
            check("dtau/dq", 1e-9, dq.as_slice(), &square(&pv, &s.dtau_dq));
            check("dtau/dv", 1e-9, dv.as_slice(), &square(&pv, &s.dtau_dqd));
            let (aq, av, _) = Solo12::forward_dynamics_derivatives(&qs, &qds, &taus);
            check("daba/dq", 1e-9, aq.as_slice(), &square(&pv, &s.daba_dq));
            check("daba/dv", 1e-9, av.as_slice(), &square(&pv, &s.daba_dqd));
            // Ṁ along v: the directional derivative in the tangent space equals C + Cᵀ.
            let dm = Solo12::mass_matrix_derivative(&qs, &qds);
            let c = DVector::from_column_slice(&square(&pv, &s.c));
            let c = gendyn_core::nalgebra::DMatrix::from_column_slice(n, n, c.as_slice());
            let expect = &c + c.transpose();
            check("dM/dq · v", 1e-9, dm.as_slice(), expect.as_slice());
            // Through the Dynamics trait: the generated kernels and the generic model's.
            let (dtau_dq, dtau_dv) = (square(&pv, &s.dtau_dq), square(&pv, &s.dtau_dqd));
            let (daba_dq, daba_dv) = (square(&pv, &s.daba_dq), square(&pv, &s.daba_dqd));
            let minv_ref =
                gendyn_core::nalgebra::DMatrix::from_column_slice(n, n, &square(&pv, &s.m))
                    .try_inverse()
                    .unwrap();
            let minv_ref = minv_ref.as_slice();
            let through_trait = gendyn_tests::TraitDerivatives {
                state: [&q, &qd, &qdd, &tau_in],
                expect: [
                    &dtau_dq,
                    &dtau_dv,
                    &daba_dq,
                    &daba_dv,
                    minv_ref,
                    expect.as_slice(),
                ],
            };
            let mut generic = gendyn_core::ModelDynamics::new(model.clone());
            for (which, d) in [
                ("generated", through_trait.deviations(robot.as_mut())),
                ("generic", through_trait.deviations(&mut generic)),
            ] {
                assert!(
                    d.iter().all(|&x| x <= 1e-9),
                    "state {k}: {which} through the trait deviates {d:?}"
                );
            }
        }
    }
    let summary: Vec<String> = worst.iter().map(|(w, d)| format!("{w} {d:.1e}")).collect();
    println!("generated {name}: worst: {}", summary.join(", "));
}

#[test]
fn generated_solo12_matches_pinocchio() {
    check_generated("solo12");
}

#[test]
fn generated_talos_matches_pinocchio() {
    check_generated("talos");
}

/// The shipped SRDF poses, read by gendyn, against the reference file's (read by the
/// generator from example-robot-data's own SRDF with Python).
#[test]
fn named_configurations_are_the_srdf_poses() {
    for (name, pose) in [("solo12", "standing"), ("talos", "half_sitting")] {
        let reference = FloatingReference::load(name);
        let shipped = gendyn_robots::by_name(name).unwrap();
        assert!(shipped.named_configurations().iter().any(|p| p == pose));
        let model = shipped.model().unwrap();
        let (pq, _) = reference.permutations(&model);
        let ours = shipped.named_configuration(pose).unwrap();
        let theirs = to_ours(&pq, &reference.poses[pose]);
        assert!(deviation(&ours, &theirs) < 1e-15, "{name} {pose}");
        let e = shipped
            .named_configuration("sitting")
            .unwrap_err()
            .to_string();
        assert!(e.contains("sitting") && e.contains(pose), "{e}");
    }
    // Errors name the state and the joint.
    let model = gendyn_robots::SOLO12.model().unwrap();
    let srdf = |body: &str| {
        format!(r#"<robot name="solo"><group_state name="p">{body}</group_state></robot>"#)
    };
    let e = model
        .srdf_configuration(&srdf(r#"<joint name="nope" value="1"/>"#), "x.srdf", "p")
        .unwrap_err()
        .to_string();
    assert!(e.contains("x.srdf") && e.contains(r#"joint "nope""#), "{e}");
    let e = model
        .srdf_configuration(
            &srdf(r#"<joint name="root_joint" value="0 0 0 0 0 0 2"/>"#),
            "x.srdf",
            "p",
        )
        .unwrap_err()
        .to_string();
    assert!(e.contains("root_joint") && e.contains("norm 2"), "{e}");
    let e = model
        .srdf_configuration(
            &srdf(r#"<joint name="FL_HAA" value="1 2"/>"#),
            "x.srdf",
            "p",
        )
        .unwrap_err()
        .to_string();
    assert!(e.contains("FL_HAA") && e.contains("2 values"), "{e}");
}

#[test]
fn derivatives_leave_the_root_frame_placements_of_kinematics_alone() {
    // rnea_derivatives works in the base frame of a free-flyer; a frame placement read after
    // forward_kinematics must still be in the root frame when the derivatives ran in between.
    use gendyn_core::algo::{self, Work};
    let model = gendyn_robots::SOLO12.model().unwrap();
    let q =
        configuration::random_configuration(&model, &mut gendyn_core::random::SplitMix64::new(5));
    let n = model.nv();
    let mut work = Work::new(&model);
    algo::forward_kinematics(&model, &mut work, &q).unwrap();
    let frame = model.frame_index("FL_FOOT").unwrap();
    let before = algo::frame_placement(&model, &work, frame).unwrap();
    let (mut dq, mut dv) = (vec![0.0; n * n], vec![0.0; n * n]);
    let v = vec![0.3; n];
    algo::rnea_derivatives(&model, &mut work, &q, &v, &v, &mut dq, &mut dv).unwrap();
    let after = algo::frame_placement(&model, &work, frame).unwrap();
    assert_eq!(before.to_array(), after.to_array());
}

#[test]
fn classical_acceleration_is_the_rate_of_the_point_velocity_on_free_flyers() {
    // J̇ q̇ of a point is d/dt (J(q) q̇) along q(t) = q ⊕ t q̇ with q̇ constant: central
    // differences on the manifold, for points off the link origins, on Solo-12 and a random
    // tree with a free-flyer root and spherical joints.
    for (model, links) in [
        (
            gendyn_robots::SOLO12.model().unwrap(),
            vec!["FL_FOOT", "HR_FOOT", "base_link"],
        ),
        (FloatingReference::load("floating_tree_b").model(), vec![]),
    ] {
        let links: Vec<String> = if links.is_empty() {
            model
                .frames()
                .iter()
                .skip(1)
                .map(|f| f.name.clone())
                .collect()
        } else {
            links.into_iter().map(String::from).collect()
        };
        let (nq, n) = (model.nq(), model.nv());
        let mut rng = gendyn_core::random::SplitMix64::new(9);
        let q = configuration::random_configuration(&model, &mut rng);
        let v: Vec<f64> = (0..n)
            .map(|i| 0.7 * ((i as f64) * 1.3).sin() - 0.2)
            .collect();
        let mut dynamics = ModelDynamics::new(model.clone());
        let offset = [0.03, -0.02, 0.05];
        let eps = 1e-6;
        for link in &links {
            let ours = dynamics
                .link_classical_acceleration(&q, &v, link, offset)
                .unwrap();
            let mut jv = |sign: f64| {
                let step: Vec<f64> = v.iter().map(|x| sign * eps * x).collect();
                let mut qs = vec![0.0; nq];
                configuration::integrate(&model, &q, &step, &mut qs).unwrap();
                let mut jac = vec![0.0; 6 * n];
                dynamics
                    .link_jacobian(
                        &qs,
                        link,
                        offset,
                        JacobianFrame::LocalWorldAligned,
                        &mut jac,
                    )
                    .unwrap();
                (0..6)
                    .map(|r| (0..n).map(|c| jac[r + 6 * c] * v[c]).sum::<f64>())
                    .collect::<Vec<f64>>()
            };
            let (plus, minus) = (jv(1.0), jv(-1.0));
            for r in 0..6 {
                let fd = (plus[r] - minus[r]) / (2.0 * eps);
                assert!(
                    (ours[r] - fd).abs() < 1e-6 * (1.0 + fd.abs()),
                    "{link} row {r}: {} vs finite differences {fd}",
                    ours[r]
                );
            }
        }
    }
}

#[test]
fn centre_of_mass_classical_acceleration_is_the_rate_of_its_velocity() {
    // J̇_c q̇ = d/dt (J_c(q) q̇) along q ⊕ t q̇, q̇ constant: manifold central differences on
    // Solo-12, Talos and the fixed-base Panda.
    for name in ["solo12", "talos", "panda"] {
        let model = gendyn_robots::by_name(name).unwrap().model().unwrap();
        let (nq, n) = (model.nq(), model.nv());
        let mut rng = gendyn_core::random::SplitMix64::new(31);
        let q = configuration::random_configuration(&model, &mut rng);
        let v: Vec<f64> = (0..n)
            .map(|i| 0.8 * ((i as f64) * 0.7).cos() - 0.1)
            .collect();
        let mut dynamics = ModelDynamics::new(model.clone());
        let ours = dynamics
            .center_of_mass_classical_acceleration(&q, &v)
            .unwrap();
        let eps = 1e-6;
        let mut rate = |sign: f64| {
            let step: Vec<f64> = v.iter().map(|x| sign * eps * x).collect();
            let mut qs = vec![0.0; nq];
            configuration::integrate(&model, &q, &step, &mut qs).unwrap();
            let mut jac = vec![0.0; 3 * n];
            dynamics.center_of_mass(&qs, Some(&mut jac)).unwrap();
            (0..3)
                .map(|r| (0..n).map(|c| jac[r + 3 * c] * v[c]).sum::<f64>())
                .collect::<Vec<f64>>()
        };
        let (plus, minus) = (rate(1.0), rate(-1.0));
        for r in 0..3 {
            let fd = (plus[r] - minus[r]) / (2.0 * eps);
            assert!(
                (ours[r] - fd).abs() < 1e-6 * (1.0 + fd.abs()),
                "{name} row {r}: {} vs finite differences {fd}",
                ours[r]
            );
        }
    }
}

#[test]
fn nonlinear_effects_in_the_derivative_frame_are_rnea() {
    // The forward-dynamics derivatives take h from the derivative recursion's fixed frame (a
    // free-flyer's base frame, else the root); it must be RNEA's h (computed in the bodies'
    // frames) on fixed arms, trees, spherical joints and free-flyers.
    use gendyn_core::algo::{self, Work};
    let mut models: Vec<_> = CASES
        .iter()
        .map(|c| FloatingReference::load(c).model())
        .collect();
    models.extend(
        [gendyn_robots::PANDA, gendyn_robots::TESTBOT]
            .iter()
            .map(|r| r.model().unwrap()),
    );
    for model in &models {
        let n = model.nv();
        let mut rng = gendyn_core::random::SplitMix64::new(11);
        for _ in 0..5 {
            let q = configuration::random_configuration(model, &mut rng);
            let qd = rng.vector(n, 1.0);
            let mut work = Work::new(model);
            let mut h = vec![f64::NAN; n];
            algo::nonlinear_effects_in_fixed_frame(model, &mut work, &q, &qd, &mut h).unwrap();
            let mut h_ref = vec![0.0; n];
            algo::nonlinear_effects(model, &mut work, &q, &qd, &mut h_ref).unwrap();
            let d = deviation(&h, &h_ref);
            assert!(d <= 1e-12, "nv = {n}: h differs from RNEA's by {d:e}");
        }
    }
}
