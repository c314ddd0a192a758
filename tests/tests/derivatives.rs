//! Generated derivative kernels against Pinocchio's numeric derivatives (reference JSON,
//! 1e-9) and against central finite differences of the generic path.

use gendyn_core::nalgebra::{SMatrix, SVector};
use gendyn_core::{Dynamics, JacobianFrame, ModelDynamics};
use gendyn_tests::{
    deviation, joint_permutation, load_reference, matrix_to_ours, to_ours, TestRng,
};

const TOL: f64 = 1e-9;

fn assert_close(what: &str, ours: &[f64], theirs: &[f64], tol: f64) {
    let d = deviation(ours, theirs);
    assert!(
        d <= tol,
        "{what}: deviates by {d:.3e}\n ours {ours:?}\n ref  {theirs:?}"
    );
}

/// Central difference of a vector function along coordinate `k` of argument `arg`.
fn fd(
    f: &mut dyn FnMut(&[Vec<f64>]) -> Vec<f64>,
    args: &[Vec<f64>],
    arg: usize,
    k: usize,
    eps: f64,
) -> Vec<f64> {
    let (mut p, mut m) = (args.to_vec(), args.to_vec());
    p[arg][k] += eps;
    m[arg][k] -= eps;
    let (a, b) = (f(&p), f(&m));
    a.iter()
        .zip(&b)
        .map(|(x, y)| (x - y) / (2.0 * eps))
        .collect()
}

macro_rules! derivative_checks {
    ($test:ident, $ty:ty, $robot:expr, $n:literal, $links:expr) => {
        #[test]
        fn $test() {
            type V = SVector<f64, $n>;
            let robot = $robot;
            let model = robot.model().unwrap();
            let reference = load_reference(robot.name);
            let perm = joint_permutation(&model, &reference);
            let v = |x: &[f64]| V::from_column_slice(x);
            let mut analytical = ModelDynamics::new(model.clone());
            let (mut gq, mut gv) = (vec![0.0; $n * $n], vec![0.0; $n * $n]);
            for (k, s) in reference.states.iter().enumerate() {
                let (q, qd, qdd, tau) = (
                    to_ours(&perm, &s.q),
                    to_ours(&perm, &s.qd),
                    to_ours(&perm, &s.qdd),
                    to_ours(&perm, &s.tau_in),
                );
                let at = |what: &str| format!("{} state {k}: {what}", robot.name);
                let (dq, dv) = <$ty>::inverse_dynamics_derivatives(&v(&q), &v(&qd), &v(&qdd));
                assert_close(
                    &at("dtau/dq"),
                    dq.as_slice(),
                    &matrix_to_ours(&perm, &s.dtau_dq),
                    TOL,
                );
                assert_close(
                    &at("dtau/dqd"),
                    dv.as_slice(),
                    &matrix_to_ours(&perm, &s.dtau_dqd),
                    TOL,
                );
                // The generic (numeric) analytical derivatives.
                analytical
                    .inverse_dynamics_derivatives(&q, &qd, &qdd, &mut gq, &mut gv)
                    .unwrap();
                assert_close(
                    &at("generic dtau/dq"),
                    &gq,
                    &matrix_to_ours(&perm, &s.dtau_dq),
                    TOL,
                );
                assert_close(
                    &at("generic dtau/dqd"),
                    &gv,
                    &matrix_to_ours(&perm, &s.dtau_dqd),
                    TOL,
                );
                let (aq, av, at_) = <$ty>::forward_dynamics_derivatives(&v(&q), &v(&qd), &v(&tau));
                assert_close(
                    &at("dqdd/dq"),
                    aq.as_slice(),
                    &matrix_to_ours(&perm, &s.daba_dq),
                    TOL,
                );
                assert_close(
                    &at("dqdd/dqd"),
                    av.as_slice(),
                    &matrix_to_ours(&perm, &s.daba_dqd),
                    TOL,
                );
                assert_close(
                    &at("dqdd/dtau"),
                    at_.as_slice(),
                    &matrix_to_ours(&perm, &s.daba_dtau),
                    TOL,
                );
                // The generic path's: −M⁻¹ ∂RNEA at q̈ = ABA, numerically.
                let [gq_aba, gv_aba, minv] = analytical
                    .forward_dynamics_derivatives_owned(&q, &qd, &tau)
                    .unwrap();
                for (what, ours, theirs) in [
                    ("generic dqdd/dq", &gq_aba, &s.daba_dq),
                    ("generic dqdd/dqd", &gv_aba, &s.daba_dqd),
                    ("generic dqdd/dtau", &minv, &s.daba_dtau),
                ] {
                    assert_close(
                        &at(what),
                        ours.as_slice(),
                        &matrix_to_ours(&perm, theirs),
                        TOL,
                    );
                }
                let dm = <$ty>::mass_matrix_derivative(&v(&q), &v(&qd));
                assert_close(
                    &at("dM/dq . qd"),
                    dm.as_slice(),
                    &matrix_to_ours(&perm, &s.dm_v),
                    TOL,
                );
                // The same through the Dynamics trait: the generated kernels and the generic
                // model's (its Ṁ as C + Cᵀ, its ABA derivatives by a Cholesky of M).
                let expect = [
                    &s.dtau_dq,
                    &s.dtau_dqd,
                    &s.daba_dq,
                    &s.daba_dqd,
                    &s.daba_dtau,
                    &s.dm_v,
                ]
                .map(|m| matrix_to_ours(&perm, m));
                let through_trait = gendyn_tests::TraitDerivatives {
                    state: [&q, &qd, &qdd, &tau],
                    expect: [0, 1, 2, 3, 4, 5].map(|i| expect[i].as_slice()),
                };
                for (which, d) in [
                    (
                        "generated",
                        through_trait.deviations((robot.generated)().as_mut()),
                    ),
                    ("generic", through_trait.deviations(&mut analytical)),
                ] {
                    assert!(
                        d.iter().all(|&x| x <= TOL),
                        "{}: {which} through the trait deviates {d:?}",
                        at("")
                    );
                }
                for link in $links {
                    let f = <$ty>::link_jdot_qd(link, &v(&q), &v(&qd)).unwrap();
                    assert_close(
                        &at(&format!("Jdot qd of {link}")),
                        f.as_slice(),
                        &s.jdot_qd[link],
                        TOL,
                    );
                    // The generic path's classical acceleration (its own recursion).
                    let g = analytical
                        .link_classical_acceleration(&q, &qd, link, [0.0; 3])
                        .unwrap();
                    assert_close(
                        &at(&format!("generic Jdot qd of {link}")),
                        &g,
                        &s.jdot_qd[link],
                        TOL,
                    );
                }
            }

            // Central finite differences of the generic path (accuracy ~1e-6 here).
            let mut generic = ModelDynamics::new(model);
            let mut rng = TestRng::new(21);
            for _ in 0..5 {
                let args = vec![
                    rng.vector($n, 2.0),
                    rng.vector($n, 1.0),
                    rng.vector($n, 2.0),
                ];
                let eps = 1e-6;
                let mut rnea = |a: &[Vec<f64>]| {
                    generic
                        .inverse_dynamics_owned(&a[0], &a[1], &a[2])
                        .unwrap()
                        .as_slice()
                        .to_vec()
                };
                let (dq, dv) =
                    <$ty>::inverse_dynamics_derivatives(&v(&args[0]), &v(&args[1]), &v(&args[2]));
                for j in 0..$n {
                    assert_close(
                        "dtau/dq vs fd",
                        dq.column(j).as_slice(),
                        &fd(&mut rnea, &args, 0, j, eps),
                        1e-6,
                    );
                    assert_close(
                        "dtau/dqd vs fd",
                        dv.column(j).as_slice(),
                        &fd(&mut rnea, &args, 1, j, eps),
                        1e-6,
                    );
                }
                let mut aba = |a: &[Vec<f64>]| {
                    let mut out = vec![0.0; $n];
                    generic
                        .forward_dynamics(&a[0], &a[1], &a[2], &mut out)
                        .unwrap();
                    out
                };
                let (aq, av, at_) =
                    <$ty>::forward_dynamics_derivatives(&v(&args[0]), &v(&args[1]), &v(&args[2]));
                for j in 0..$n {
                    assert_close(
                        "dqdd/dq vs fd",
                        aq.column(j).as_slice(),
                        &fd(&mut aba, &args, 0, j, eps),
                        1e-5,
                    );
                    assert_close(
                        "dqdd/dqd vs fd",
                        av.column(j).as_slice(),
                        &fd(&mut aba, &args, 1, j, eps),
                        1e-5,
                    );
                    assert_close(
                        "dqdd/dtau vs fd",
                        at_.column(j).as_slice(),
                        &fd(&mut aba, &args, 2, j, eps),
                        1e-5,
                    );
                }
                // M⁻¹ really inverts M.
                let m = SMatrix::<f64, $n, $n>::from_column_slice(
                    generic.mass_matrix_owned(&args[0]).unwrap().as_slice(),
                );
                assert_close(
                    "M * dqdd/dtau = I",
                    (m * at_).as_slice(),
                    SMatrix::<f64, $n, $n>::identity().as_slice(),
                    1e-9,
                );
                // dM along a direction = d/dt M(q + t v).
                let mut mm = |a: &[Vec<f64>]| {
                    let q: Vec<f64> = a[0]
                        .iter()
                        .zip(&a[1])
                        .map(|(q, v)| q + a[2][0] * v)
                        .collect();
                    generic.mass_matrix_owned(&q).unwrap().as_slice().to_vec()
                };
                let t_args = vec![args[0].clone(), args[1].clone(), vec![0.0]];
                let dm = <$ty>::mass_matrix_derivative(&v(&args[0]), &v(&args[1]));
                assert_close(
                    "dM vs fd",
                    dm.as_slice(),
                    &fd(&mut mm, &t_args, 2, 0, eps),
                    1e-6,
                );
                // Jdot qd = d/dt (J(q + t qd) qd).
                for link in $links {
                    let mut jq = |a: &[Vec<f64>]| {
                        let q: Vec<f64> = a[0]
                            .iter()
                            .zip(&a[1])
                            .map(|(q, v)| q + a[2][0] * v)
                            .collect();
                        let mut j = vec![0.0; 6 * $n];
                        generic
                            .link_jacobian(
                                &q,
                                link,
                                [0.0; 3],
                                JacobianFrame::LocalWorldAligned,
                                &mut j,
                            )
                            .unwrap();
                        (0..6)
                            .map(|r| (0..$n).map(|c| j[r + 6 * c] * a[1][c]).sum())
                            .collect()
                    };
                    let f = <$ty>::link_jdot_qd(link, &v(&args[0]), &v(&args[1])).unwrap();
                    assert_close(
                        "Jdot qd vs fd",
                        f.as_slice(),
                        &fd(&mut jq, &t_args, 2, 0, eps),
                        1e-6,
                    );
                }
            }
        }
    };
}

derivative_checks!(
    panda_derivatives,
    gendyn_robots::Panda,
    gendyn_robots::PANDA,
    7,
    ["panda_hand", "panda_link8"]
);
derivative_checks!(
    testbot_derivatives,
    gendyn_robots::Testbot,
    gendyn_robots::TESTBOT,
    5,
    ["tool", "aux_link"]
);
derivative_checks!(
    planar2_derivatives,
    gendyn_robots::Planar2,
    gendyn_robots::PLANAR2,
    2,
    ["tip"]
);
