//! The generic path against the Pinocchio/CasADi reference JSON: M, h, g, RNEA, ABA, link
//! placements and Jacobians (LOCAL, WORLD, LOCAL_WORLD_ALIGNED) of every link, for every
//! shipped robot at every stored state, to 1e-10 in the norm of docs/theory.md §1.

use gendyn_core::{Dynamics, JacobianFrame, ModelDynamics};
use gendyn_tests::{
    deviation, jacobian_to_ours, joint_permutation, load_reference, matrix_to_ours, to_ours,
};

const TOL: f64 = 1e-10;

fn check_robot(name: &str) {
    let robot = gendyn_robots::by_name(name).unwrap();
    let model = robot.model().unwrap();
    let reference = load_reference(name);
    assert_eq!(model.gravity(), reference.gravity);
    let perm = joint_permutation(&model, &reference);
    let n = model.nv();
    let mut dynamics = ModelDynamics::new(model);
    let mut worst = [0.0f64; 8];
    let mut m = vec![0.0; n * n];
    let mut v = vec![0.0; n];
    let mut jac = vec![0.0; 6 * n];
    for (k, s) in reference.states.iter().enumerate() {
        let q = to_ours(&perm, &s.q);
        let qd = to_ours(&perm, &s.qd);
        let qdd = to_ours(&perm, &s.qdd);
        let tau_in = to_ours(&perm, &s.tau_in);
        let mut check = |slot: usize, what: &str, ours: &[f64], theirs: &[f64]| {
            let d = deviation(ours, theirs);
            worst[slot] = worst[slot].max(d);
            assert!(
                d <= TOL,
                "{name} state {k}: {what} deviates by {d:.3e}\n ours {ours:?}\n ref  {theirs:?}"
            );
        };

        dynamics.mass_matrix(&q, &mut m).unwrap();
        // Reference M row-major in Pinocchio order -> column-major in ours.
        let m_ref = matrix_to_ours(&perm, &s.m);
        check(0, "M", &m, &m_ref);
        dynamics.nonlinear_effects(&q, &qd, &mut v).unwrap();
        check(1, "h", &v, &to_ours(&perm, &s.h));
        dynamics.gravity_torque(&q, &mut v).unwrap();
        check(2, "g", &v, &to_ours(&perm, &s.g));
        dynamics.inverse_dynamics(&q, &qd, &qdd, &mut v).unwrap();
        check(3, "rnea", &v, &to_ours(&perm, &s.tau));
        dynamics.forward_dynamics(&q, &qd, &tau_in, &mut v).unwrap();
        check(4, "aba", &v, &to_ours(&perm, &s.aba));

        for link in &reference.links {
            let p = dynamics.link_placement(&q, link).unwrap();
            let r = &s.placements[link];
            let ours = p.to_array();
            let theirs = r.to_array();
            check(5, &format!("placement of {link}"), &ours, &theirs);
            for (slot, frame) in [
                (6, JacobianFrame::Local),
                (7, JacobianFrame::World),
                (7, JacobianFrame::LocalWorldAligned),
            ] {
                dynamics
                    .link_jacobian(&q, link, [0.0; 3], frame, &mut jac)
                    .unwrap();
                let rows = &s.jacobians[link][frame.name()];
                let j_ref = jacobian_to_ours(&perm, rows);
                check(
                    slot,
                    &format!("{} Jacobian of {link}", frame.name()),
                    &jac,
                    &j_ref,
                );
            }
        }
    }
    println!(
        "{name}: {} states, worst deviation M {:.1e} h {:.1e} g {:.1e} rnea {:.1e} aba {:.1e} placement {:.1e} J {:.1e}/{:.1e}",
        reference.states.len(),
        worst[0],
        worst[1],
        worst[2],
        worst[3],
        worst[4],
        worst[5],
        worst[6],
        worst[7]
    );
}

#[test]
fn planar2_matches_reference() {
    check_robot("planar2");
}

#[test]
fn panda_matches_reference() {
    check_robot("panda");
}

#[test]
fn ur5_matches_reference() {
    check_robot("ur5");
}

#[test]
fn iiwa14_matches_reference() {
    check_robot("iiwa14");
}

#[test]
fn testbot_matches_reference() {
    check_robot("testbot");
}

#[test]
fn every_shipped_robot_has_reference_data() {
    // Floating-base robots have theirs in tests/reference/floating/ (tests/tests/floating_base.rs).
    for robot in gendyn_robots::ALL.iter().filter(|r| r.is_fixed_base()) {
        let reference = load_reference(robot.name);
        assert!(
            reference.states.len() >= 50,
            "{}: {} states",
            robot.name,
            reference.states.len()
        );
    }
}
