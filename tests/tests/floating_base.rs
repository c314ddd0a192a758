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
