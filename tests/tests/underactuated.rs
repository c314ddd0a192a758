//! The underactuated exact-tracking law against independent dense evaluations: the KKT
//! system of "minimum `τᵀWτ` subject to the dynamics, the contacts and the task" solved
//! whole, and each part (`E`, `r`, the particular and null-space torques) from SVD
//! pseudo-inverses; the rows it must satisfy; and, with every joint actuated and no
//! contacts, the fully actuated law.

#![allow(clippy::needless_range_loop)]

use gendyn_control::tracking::{
    Secondary, TrackingLaw, TrackingOptions, UnderactuatedLaw, UnderactuatedOptions,
};
use gendyn_core::configuration;
use gendyn_core::{ContactSet, Dynamics, LawForm, ModelDynamics};
use gendyn_tests::{SoloStance, TestRng};
use nalgebra::{DMatrix, DVector};

/// Solo-12 at a random state, standing on its four point feet, with a 6-row base task.
struct Case {
    n: usize,
    p: usize,
    m: DMatrix<f64>,
    h: DVector<f64>,
    b: DMatrix<f64>,
    a_c: DMatrix<f64>,
    b_c: DVector<f64>,
    a_t: DMatrix<f64>,
    b_t: DVector<f64>,
}

fn case_of(s: SoloStance, b_t: Vec<f64>) -> Case {
    let n = s.n;
    Case {
        n,
        p: s.p,
        m: DMatrix::from_column_slice(n, n, &s.m),
        h: DVector::from_vec(s.h),
        b: DMatrix::from_column_slice(n, s.p, &s.b),
        a_c: DMatrix::from_column_slice(12, n, &s.a_c),
        b_c: DVector::from_vec(s.b_c),
        a_t: DMatrix::from_column_slice(6, n, &s.a_t),
        b_t: DVector::from_vec(b_t),
    }
}

fn solo_case(seed: u64) -> Case {
    let model = gendyn_robots::by_name("solo12").unwrap().model().unwrap();
    let mut rng = TestRng::new(seed);
    let q = configuration::random_configuration(&model, &mut rng);
    let v = rng.vector(model.nv(), 1.0);
    let b_t = rng.vector(6, 2.0);
    case_of(SoloStance::new(&q, &v, 0.6), b_t)
}

/// Solo-12's velocity tree.
fn solo_parents() -> Vec<Option<usize>> {
    gendyn_robots::by_name("solo12")
        .unwrap()
        .model()
        .unwrap()
        .velocity_parents()
}

/// The law on `c`, factoring `M` along Solo-12's velocity tree when `c` is Solo-sized, and
/// also dense: the two factorisations give the same law (to rounding), and the tree's
/// result is what the callers check against their references.
fn run(
    c: &Case,
    w: Option<&DMatrix<f64>>,
    secondary: Secondary<'_>,
) -> (UnderactuatedLaw, Vec<f64>) {
    let solve = |parents| run_law(c, w, secondary, parents, None);
    let (dense, dense_tau) = solve(None);
    if c.n != 18 {
        return (dense, dense_tau);
    }
    let (tree, tree_tau) = solve(Some(solo_parents()));
    close("tree τ", &tree_tau, &dense_tau, 1e-9);
    close("tree q̈", tree.acceleration(), dense.acceleration(), 1e-9);
    close("tree λ", tree.contact_force(), dense.contact_force(), 1e-9);
    (tree, tree_tau)
}

/// The law on `c`, `M` factored along `parents` (or dense), with `kernel` attached.
fn run_law(
    c: &Case,
    w: Option<&DMatrix<f64>>,
    secondary: Secondary<'_>,
    parents: Option<Vec<Option<usize>>>,
    kernel: Option<gendyn_core::UnderactuatedLawKernel>,
) -> (UnderactuatedLaw, Vec<f64>) {
    let options = UnderactuatedOptions {
        torque_weight: w.map(|w| w.as_slice().to_vec()),
        velocity_parents: parents,
        ..UnderactuatedOptions::default()
    };
    let mut law = UnderactuatedLaw::new(c.n, c.p, c.a_c.nrows(), c.a_t.nrows(), options).unwrap();
    if let Some(kernel) = kernel {
        law = law.with_kernel(kernel).unwrap();
    }
    let mut tau = vec![0.0; c.p];
    law.run(
        c.m.as_slice(),
        c.h.as_slice(),
        c.b.as_slice(),
        c.a_c.as_slice(),
        c.b_c.as_slice(),
        c.a_t.as_slice(),
        c.b_t.as_slice(),
        secondary,
        &mut tau,
    )
    .unwrap();
    (law, tau)
}

fn pinv(a: &DMatrix<f64>) -> DMatrix<f64> {
    a.clone().svd(true, true).pseudo_inverse(1e-10).unwrap()
}

fn close(what: &str, ours: &[f64], theirs: &[f64], tol: f64) {
    let scale = 1.0 + theirs.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    for (i, (a, b)) in ours.iter().zip(theirs).enumerate() {
        assert!((a - b).abs() <= tol * scale, "{what}[{i}]: {a} vs {b}");
    }
}

fn random_spd(rng: &mut TestRng, p: usize) -> DMatrix<f64> {
    let x = DMatrix::from_fn(p, p, |_, _| rng.range(-1.0, 1.0));
    &x * x.transpose() + DMatrix::identity(p, p) * 0.5
}

#[test]
fn the_law_is_the_solution_of_the_whole_kkt_system() {
    let mut rng = TestRng::new(1);
    for seed in 0..4 {
        let c = solo_case(seed);
        let (n, p, mc, mt) = (c.n, c.p, 12, 6);
        let w = if seed % 2 == 0 {
            DMatrix::identity(p, p)
        } else {
            random_spd(&mut rng, p)
        };
        let (law, tau) = run(&c, Some(&w), Secondary::None);
        // Unknowns x = (q̈, λ, τ); minimise ½ τᵀWτ subject to
        // M q̈ − A_cᵀλ − Bτ = −h, A_c q̈ = b_c, A_t q̈ = b_t.
        let nx = n + mc + p;
        let rows = n + mc + mt;
        let mut cm = DMatrix::zeros(rows, nx);
        cm.view_mut((0, 0), (n, n)).copy_from(&c.m);
        cm.view_mut((0, n), (n, mc))
            .copy_from(&(-c.a_c.transpose()));
        cm.view_mut((0, n + mc), (n, p)).copy_from(&(-&c.b));
        cm.view_mut((n, 0), (mc, n)).copy_from(&c.a_c);
        cm.view_mut((n + mc, 0), (mt, n)).copy_from(&c.a_t);
        let mut d = DVector::zeros(rows);
        d.rows_mut(0, n).copy_from(&(-&c.h));
        d.rows_mut(n, mc).copy_from(&c.b_c);
        d.rows_mut(n + mc, mt).copy_from(&c.b_t);
        let mut kkt = DMatrix::zeros(nx + rows, nx + rows);
        kkt.view_mut((n + mc, n + mc), (p, p)).copy_from(&w);
        kkt.view_mut((0, nx), (nx, rows)).copy_from(&cm.transpose());
        kkt.view_mut((nx, 0), (rows, nx)).copy_from(&cm);
        let mut rhs = DVector::zeros(nx + rows);
        rhs.rows_mut(nx, rows).copy_from(&d);
        let x = pinv(&kkt) * rhs;
        close("q̈", law.acceleration(), x.rows(0, n).as_slice(), 1e-8);
        close("λ", law.contact_force(), x.rows(n, mc).as_slice(), 1e-8);
        close("τ", &tau, x.rows(n + mc, p).as_slice(), 1e-8);
        assert!(law.consistency() < 1e-9, "{}", law.consistency());
        assert!(law.contact_residual().iter().all(|r| r.abs() < 1e-9));
        assert!(law.task_residual().iter().all(|r| r.abs() < 1e-9));
        assert_eq!(law.task_rank(), 6);
        // And the dynamics hold with the reported forces: M q̈ + h = Bτ + A_cᵀλ.
        let qdd = DVector::from_column_slice(law.acceleration());
        let lambda = DVector::from_column_slice(law.contact_force());
        let balance = &c.m * qdd + &c.h
            - &c.b * DVector::from_column_slice(&tau)
            - c.a_c.transpose() * lambda;
        assert!(balance.amax() < 1e-9, "{}", balance.amax());
    }
}

#[test]
fn each_part_is_its_dense_pseudo_inverse_evaluation() {
    let mut rng = TestRng::new(2);
    let c = solo_case(7);
    let p = c.p;
    let w = random_spd(&mut rng, p);
    let tau0 = rng.vector(p, 5.0);
    let (law, tau) = run(&c, Some(&w), Secondary::Torque(&tau0));
    // q̈ = q̈₀ + K τ from the explicit equation with the contacts as constraints.
    let m_inv = c.m.clone().try_inverse().unwrap();
    let g_c = &c.a_c * &m_inv * c.a_c.transpose();
    let proj = DMatrix::identity(c.n, c.n) - &m_inv * c.a_c.transpose() * pinv(&g_c) * &c.a_c;
    let k = &proj * &m_inv * &c.b;
    let qdd0 = -(&m_inv * &c.h)
        + &m_inv * c.a_c.transpose() * pinv(&g_c) * (&c.b_c + &c.a_c * &m_inv * &c.h);
    let e = &c.a_t * &k;
    let r = &c.b_t - &c.a_t * &qdd0;
    close("E", law.task_matrix().unwrap(), e.as_slice(), 1e-10);
    close("r", law.task_rhs().unwrap(), r.as_slice(), 1e-10);
    // τ = W^{-1/2} (E W^{-1/2})⁺ r + W^{-1/2} (I − (E W^{-1/2})⁺ (E W^{-1/2})) W^{1/2} τ₀.
    let eig = w.clone().symmetric_eigen();
    let sqrt = &eig.eigenvectors
        * DMatrix::from_diagonal(&eig.eigenvalues.map(f64::sqrt))
        * eig.eigenvectors.transpose();
    let isqrt = sqrt.clone().try_inverse().unwrap();
    let ew = &e * &isqrt;
    let ew_pinv = pinv(&ew);
    let particular = &isqrt * &ew_pinv * &r;
    let null = &isqrt
        * (DMatrix::identity(p, p) - &ew_pinv * &ew)
        * &sqrt
        * DVector::from_column_slice(&tau0);
    close("particular", law.particular(), particular.as_slice(), 1e-9);
    close("τ", &tau, (&particular + &null).as_slice(), 1e-9);
    // λ(τ) from the explicit equation.
    let a_free = &m_inv * (&c.b * DVector::from_column_slice(&tau) - &c.h);
    let lambda = pinv(&g_c) * (&c.b_c - &c.a_c * a_free);
    close("λ", law.contact_force(), lambda.as_slice(), 1e-9);
    // The columns of ∂λ/∂τ.
    let mut law = law;
    let dlambda = -pinv(&g_c) * &c.a_c * &m_inv * &c.b;
    let mut col = vec![0.0; 12];
    for j in 0..p {
        law.contact_force_column(j, &mut col).unwrap();
        close("∂λ/∂τ", &col, dlambda.column(j).as_slice(), 1e-9);
    }
}

#[test]
fn fully_actuated_without_contacts_it_is_the_tracking_law() {
    let panda = gendyn_robots::by_name("panda").unwrap();
    let model = panda.model().unwrap();
    let n = model.nv();
    let mut rng = TestRng::new(5);
    let q = rng.vector(n, 1.5);
    let v = rng.vector(n, 1.0);
    let mut dynamics = ModelDynamics::new(model);
    let (mut m, mut h) = (vec![0.0; n * n], vec![0.0; n]);
    dynamics.mass_matrix(&q, &mut m).unwrap();
    dynamics.nonlinear_effects(&q, &v, &mut h).unwrap();
    let a = rng.vector(3 * n, 1.0);
    let b = rng.vector(3, 1.0);
    let mut reference = TrackingLaw::new(n, 3, TrackingOptions::default()).unwrap();
    let mut expected = vec![0.0; n];
    reference
        .control(&m, &h, None, &a, &b, None, None, &mut expected)
        .unwrap();
    // P = M in the tracking law is W = M⁻¹ here.
    let w = DMatrix::from_column_slice(n, n, &m).try_inverse().unwrap();
    let w = (&w + w.transpose()) * 0.5;
    let options = UnderactuatedOptions {
        torque_weight: Some(w.as_slice().to_vec()),
        ..UnderactuatedOptions::default()
    };
    let mut law = UnderactuatedLaw::new(n, n, 0, 3, options).unwrap();
    let identity = DMatrix::<f64>::identity(n, n);
    let mut tau = vec![0.0; n];
    law.run(
        &m,
        &h,
        identity.as_slice(),
        &[],
        &[],
        &a,
        &b,
        Secondary::None,
        &mut tau,
    )
    .unwrap();
    close("τ", &tau, &expected, 1e-9);
}

#[test]
fn an_unrealisable_task_is_reported_not_hidden() {
    // Ask a foot to accelerate while the contacts hold it: E τ = r has no solution.
    let mut c = solo_case(3);
    let mut a_t = DMatrix::zeros(7, c.n);
    a_t.view_mut((0, 0), (6, c.n)).copy_from(&c.a_t);
    a_t.row_mut(6).copy_from(&c.a_c.row(0));
    let mut b_t = DVector::zeros(7);
    b_t.rows_mut(0, 6).copy_from(&c.b_t);
    b_t[6] = c.b_c[0] + 1.0;
    c.a_t = a_t;
    c.b_t = b_t;
    let (law, tau) = run(&c, None, Secondary::None);
    assert!(tau.iter().all(|x| x.is_finite()));
    assert!(law.consistency() > 0.1, "{}", law.consistency());
    // The contacts still hold; the task misses by the reported amount at least on the row.
    assert!(law.contact_residual().iter().all(|r| r.abs() < 1e-9));
    assert!(law.task_residual()[6].abs() > 0.5);
    assert_eq!(law.task_rank(), 6);
}

#[test]
fn redundant_contact_rows_are_normal_input() {
    // Two contacts on the same foot: G_c is singular; the law goes through the eigen path.
    let mut c = solo_case(4);
    let mut a_c = DMatrix::zeros(15, c.n);
    a_c.view_mut((0, 0), (12, c.n)).copy_from(&c.a_c);
    a_c.view_mut((12, 0), (3, c.n)).copy_from(&c.a_c.rows(0, 3));
    let mut b_c = DVector::zeros(15);
    b_c.rows_mut(0, 12).copy_from(&c.b_c);
    b_c.rows_mut(12, 3).copy_from(&c.b_c.rows(0, 3));
    let single = run(&c, None, Secondary::None).1;
    c.a_c = a_c;
    c.b_c = b_c;
    let (law, tau) = run(&c, None, Secondary::None);
    close("τ", &tau, &single, 1e-8);
    assert!(law.contact_residual().iter().all(|r| r.abs() < 1e-8));
    assert!(law.task_residual().iter().all(|r| r.abs() < 1e-8));
}

#[test]
fn bad_input_is_an_error() {
    assert!(UnderactuatedLaw::new(18, 0, 12, 6, UnderactuatedOptions::default()).is_err());
    let not_spd = UnderactuatedOptions {
        torque_weight: Some(vec![1.0, 2.0, 2.0, 1.0]),
        ..UnderactuatedOptions::default()
    };
    let e = UnderactuatedLaw::new(4, 2, 0, 1, not_spd)
        .unwrap_err()
        .to_string();
    assert!(e.contains("torque_weight"), "{e}");
    let c = solo_case(0);
    let mut law = UnderactuatedLaw::new(c.n, c.p, 12, 6, UnderactuatedOptions::default()).unwrap();
    let mut h = c.h.clone();
    h[3] = f64::NAN;
    let mut tau = vec![0.0; c.p];
    let e = law
        .run(
            c.m.as_slice(),
            h.as_slice(),
            c.b.as_slice(),
            c.a_c.as_slice(),
            c.b_c.as_slice(),
            c.a_t.as_slice(),
            c.b_t.as_slice(),
            Secondary::None,
            &mut tau,
        )
        .unwrap_err()
        .to_string();
    assert!(e.contains('h'), "{e}");
    // The velocity tree: of the wrong length, numbered child first, and an M that is not
    // zero outside it.
    let tree = |parents: Vec<Option<usize>>| {
        UnderactuatedLaw::new(
            c.n,
            c.p,
            12,
            6,
            UnderactuatedOptions {
                velocity_parents: Some(parents),
                ..UnderactuatedOptions::default()
            },
        )
    };
    let e = tree(vec![None; 17]).unwrap_err().to_string();
    assert!(e.contains("velocity_parents"), "{e}");
    let mut backwards = solo_parents();
    backwards[7] = Some(9);
    let e = tree(backwards).unwrap_err().to_string();
    assert!(
        e.contains("velocity_parents") && e.contains("coordinate 7"),
        "{e}"
    );
    let mut law = tree(solo_parents()).unwrap();
    let mut m = c.m.clone();
    // Velocities 6 and 9 are the first joints of two legs: M couples them only through
    // the base, never directly.
    assert_eq!(m[(9, 6)], 0.0);
    m[(9, 6)] = 0.1;
    m[(6, 9)] = 0.1;
    let e = law
        .run(
            m.as_slice(),
            c.h.as_slice(),
            c.b.as_slice(),
            c.a_c.as_slice(),
            c.b_c.as_slice(),
            c.a_t.as_slice(),
            c.b_t.as_slice(),
            Secondary::None,
            &mut tau,
        )
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("(9, 6)") && e.contains("velocity_parents"),
        "{e}"
    );
}

/// Solo-12 standing on flat ground (the SRDF pose), the base commanded to accelerate by
/// `base_acc` (its six velocity coordinates), and the cones of its point feet.
fn standing_case(base_acc: [f64; 6], friction: f64) -> (Case, ContactSet) {
    let q = gendyn_robots::by_name("solo12")
        .unwrap()
        .named_configuration("standing")
        .unwrap();
    let s = SoloStance::new(&q, &[0.0; 18], friction);
    let stance = s.stance.clone();
    (case_of(s, base_acc.to_vec()), stance)
}

/// The same program solved by microlp, its maps built densely from the case: the largest
/// margin over torques giving the same motion as `tau`.
fn oracle_margin(c: &Case, cone: &[f64], faces: usize, tau: &[f64]) -> f64 {
    use microlp::{ComparisonOp, OptimizationDirection, Problem};
    let (n, p, mc) = (c.n, c.p, c.a_c.nrows());
    let m_inv = c.m.clone().try_inverse().unwrap();
    let g_pinv = pinv(&(&c.a_c * &m_inv * c.a_c.transpose()));
    let lambda_map = -(&g_pinv * &c.a_c * &m_inv * &c.b);
    let lambda0 = &g_pinv * (&c.b_c + &c.a_c * &m_inv * &c.h);
    let k = &m_inv * (&c.b + c.a_c.transpose() * &lambda_map);
    let motion = &k * DVector::from_column_slice(tau);
    let mut lp = Problem::new(OptimizationDirection::Maximize);
    let t: Vec<_> = (0..p).map(|_| lp.add_var(0.0, (-1e4, 1e4))).collect();
    let s = lp.add_var(1.0, (-1e4, 1e4));
    for r in 0..n {
        let row: Vec<_> = (0..p).map(|j| (t[j], k[(r, j)])).collect();
        lp.add_constraint(&row[..], ComparisonOp::Eq, motion[r]);
    }
    for i in 0..faces {
        let g = DVector::from_column_slice(&cone[i * mc..(i + 1) * mc]);
        let gl = g.transpose() * &lambda_map;
        let mut row: Vec<_> = (0..p).map(|j| (t[j], gl[j])).collect();
        row.push((s, g.norm()));
        lp.add_constraint(&row[..], ComparisonOp::Le, -g.dot(&lambda0));
    }
    match lp.solve() {
        Ok(microlp::SolveOutcome::Solution(solution)) => solution.objective(),
        other => panic!("microlp: {other:?}"),
    }
}

#[test]
fn the_friction_margin_objective_keeps_the_task_and_maximises_the_margin() {
    use gendyn_control::tracking::FrictionMargin;
    for (base_acc, inside) in [
        ([0.0; 6], true),
        ([0.5, -0.3, 1.0, 0.8, -0.5, 0.3], true),
        // 9 m/s² sideways on μ = 0.6 ground: no torque keeps the feet from slipping.
        ([0.0, 9.0, 0.0, 0.0, 0.0, 0.0], false),
    ] {
        let (c, stance) = standing_case(base_acc, 0.6);
        let (law, mut tau) = run(&c, None, Secondary::None);
        let mut cone = vec![0.0; stance.cone_rows() * 12];
        stance.cone_matrix(&mut cone).unwrap();
        let mut objective = FrictionMargin::new(c.n, c.p, 12, &cone, 1e4).unwrap();
        let exact = tau.clone();
        let outcome = objective
            .solve(&law, c.b.as_slice(), c.a_c.as_slice(), None, &mut tau)
            .unwrap();
        eprintln!("base acceleration {base_acc:?}: {outcome:?}");
        assert!(
            outcome.margin >= outcome.margin_before - 1e-9,
            "{outcome:?}"
        );
        assert_eq!(outcome.margin >= 0.0, inside, "{base_acc:?}: {outcome:?}");
        // The optimum of the same program by another solver.
        let best = oracle_margin(&c, &cone, stance.cone_rows(), &exact);
        assert!(
            (outcome.margin - best).abs() < 1e-6 * (1.0 + best.abs()),
            "{} vs {best}",
            outcome.margin
        );
        // The new torque is still exact: the law keeps it when asked for the exact torque
        // nearest to it, and its forces have the margin reported.
        let (again, kept) = run(&c, None, Secondary::Torque(&tau));
        close("τ kept", &kept, &tau, 1e-7);
        assert!(again.task_residual().iter().all(|r| r.abs() < 1e-7));
        assert!(again.contact_residual().iter().all(|r| r.abs() < 1e-7));
        close("λ", objective.contact_force(), again.contact_force(), 1e-7);
        let margin = stance.friction_margin(again.contact_force()).unwrap();
        assert!(
            (margin - outcome.margin).abs() < 1e-6,
            "{margin} vs {}",
            outcome.margin
        );
    }
}

#[test]
fn torque_limits_that_cannot_realise_the_task_are_an_error() {
    use gendyn_control::tracking::FrictionMargin;
    let (c, stance) = standing_case([0.0; 6], 0.6);
    let (law, mut tau) = run(&c, None, Secondary::None);
    let mut cone = vec![0.0; stance.cone_rows() * 12];
    stance.cone_matrix(&mut cone).unwrap();
    let mut objective = FrictionMargin::new(c.n, c.p, 12, &cone, 1e4).unwrap();
    // Standing needs a few N·m at the knees; 0.01 N·m cannot hold the robot up.
    let (lo, hi) = (vec![-0.01; c.p], vec![0.01; c.p]);
    let before = tau.clone();
    let e = objective
        .solve(
            &law,
            c.b.as_slice(),
            c.a_c.as_slice(),
            Some((&lo, &hi)),
            &mut tau,
        )
        .unwrap_err()
        .to_string();
    assert!(e.contains("torque limits"), "{e}");
    assert_eq!(tau, before);
    // Within the URDF's limits it stands, with margin.
    let limits: Vec<f64> = gendyn_robots::by_name("solo12")
        .unwrap()
        .model()
        .unwrap()
        .joints()[1..]
        .iter()
        .map(|j| j.limits.effort)
        .collect();
    let neg: Vec<f64> = limits.iter().map(|x| -x).collect();
    let outcome = objective
        .solve(
            &law,
            c.b.as_slice(),
            c.a_c.as_slice(),
            Some((&neg, &limits)),
            &mut tau,
        )
        .unwrap();
    assert!(outcome.margin > 0.0 && tau.iter().zip(&limits).all(|(t, l)| t.abs() <= l + 1e-9));
}

#[test]
fn an_acceleration_objective_gives_the_m_closest_exact_motion() {
    // Solo-12 with only the base height and attitude as the task (4 rows): the legs'
    // motion is partly free; with a secondary acceleration w the law's torque is exact and
    // its motion is stationary for ‖q̈ − w‖_M along every torque that keeps the task.
    let mut rng = TestRng::new(9);
    let mut c = solo_case(5);
    c.a_t = c.a_t.rows(2, 4).into_owned();
    c.b_t = c.b_t.rows(2, 4).into_owned();
    let w = rng.vector(c.n, 3.0);
    let (law, tau) = run(&c, None, Secondary::Acceleration(&w));
    assert!(law.task_residual().iter().all(|r| r.abs() < 1e-9));
    assert!(law.contact_residual().iter().all(|r| r.abs() < 1e-9));
    // Dense: K = ∂q̈/∂τ, E = A_t K; every δ ∈ ker E is a direction of exact torques.
    let m_inv = c.m.clone().try_inverse().unwrap();
    let g_pinv = pinv(&(&c.a_c * &m_inv * c.a_c.transpose()));
    let k = (DMatrix::identity(c.n, c.n) - &m_inv * c.a_c.transpose() * &g_pinv * &c.a_c)
        * &m_inv
        * &c.b;
    let e = &c.a_t * &k;
    let eig = (e.transpose() * &e).symmetric_eigen();
    let scale = eig.eigenvalues.amax();
    let qdd = DVector::from_column_slice(law.acceleration());
    let gradient = k.transpose() * &c.m * (&qdd - DVector::from_vec(w.clone()));
    let mut checked = 0;
    for (i, lambda) in eig.eigenvalues.iter().enumerate() {
        if *lambda > 1e-12 * scale {
            continue;
        }
        let g = gradient.dot(&eig.eigenvectors.column(i));
        assert!(
            g.abs() < 1e-8 * (1.0 + gradient.norm()),
            "null direction {i}: {g}"
        );
        checked += 1;
    }
    assert_eq!(checked, c.p - 4, "ker E has p − 4 dimensions");
    // And it is not the W-minimum torque: the objective moved the null-space part.
    let (_, plain) = run(&c, None, Secondary::None);
    assert!(tau.iter().zip(&plain).any(|(a, b)| (a - b).abs() > 1e-6));
}

#[test]
fn an_acceleration_objective_adds_nothing_when_the_rows_fix_the_motion() {
    // Four feet (12 rows) and the whole base pose (6 rows) fix all 18 accelerations: the
    // torques that keep the task move nothing off the contacts, so the objective's matrix
    // `P Z N` is rounding noise and the law must return the W-minimum torque's motion
    // (amplifying the noise broke the task by ‖Eτ − r‖ = 17 on such states).
    for seed in 0..20 {
        let mut rng = TestRng::new(100 + seed);
        let c = solo_case(seed);
        let w = rng.vector(c.n, 3.0);
        let (law, _) = run(&c, None, Secondary::Acceleration(&w));
        let scale = 1.0 + c.b_t.amax() + c.b_c.amax();
        assert!(
            law.consistency() < 1e-8 * scale,
            "seed {seed}: ‖Eτ − r‖ = {}",
            law.consistency()
        );
        assert!(
            law.task_residual().iter().all(|r| r.abs() < 1e-8 * scale),
            "seed {seed}"
        );
        assert!(
            law.contact_residual()
                .iter()
                .all(|r| r.abs() < 1e-8 * scale),
            "seed {seed}"
        );
        // The motion is the one the rows fix: the plain law's.
        let (plain, _) = run(&c, None, Secondary::None);
        close("q̈", law.acceleration(), plain.acceleration(), 1e-7);
    }
}

/// `law.run_rows_first` on `c`'s rows with `inverse_dynamics`; whether it ran.
fn run_rows_first(
    law: &mut UnderactuatedLaw,
    c: &Case,
    inverse_dynamics: impl FnMut(&[f64], &mut [f64]) -> Result<(), gendyn_core::DynamicsError>,
    tau: &mut [f64],
) -> Result<bool, gendyn_core::DynamicsError> {
    let rows = [&c.a_c, &c.a_t].map(|a| a.as_slice());
    let rhs = [&c.b_c, &c.b_t].map(|b| b.as_slice());
    law.run_rows_first(
        inverse_dynamics,
        c.b.as_slice(),
        rows[0],
        rhs[0],
        rows[1],
        rhs[1],
        tau,
    )
}

/// Solo-12's generated law of `form` (the `stand_sway` structure: four point feet, a base
/// task).
fn solo_kernel(form: LawForm) -> gendyn_core::UnderactuatedLawKernel {
    let kernel = |k: &&gendyn_core::UnderactuatedLawKernel| {
        k.form() == form
            && k.contact_links == gendyn_tests::SOLO12_FEET
            && k.task_links == ["base_link"]
    };
    *gendyn_robots::by_name("solo12")
        .unwrap()
        .underactuated_laws
        .iter()
        .find(kernel)
        .expect("Solo-12 ships its stand_sway law in both forms")
}

/// The law on `c` (Solo-12's tree) with the generated law of `form` attached.
fn run_generated(
    c: &Case,
    form: LawForm,
    secondary: Secondary<'_>,
) -> (UnderactuatedLaw, Vec<f64>) {
    run_law(
        c,
        None,
        secondary,
        Some(solo_parents()),
        Some(solo_kernel(form)),
    )
}

const FORMS: [LawForm; 2] = [LawForm::Determined, LawForm::Regular];

#[test]
fn the_generated_laws_are_the_numeric_law_where_they_apply() {
    use gendyn_core::underactuated::{determined_law, regular_law, LawStructure};
    let model = gendyn_robots::by_name("solo12").unwrap().model().unwrap();
    let feet: Vec<usize> = gendyn_tests::SOLO12_FEET
        .iter()
        .map(|f| model.frame_index(f).unwrap())
        .collect();
    let base = [model.frame_index("base_link").unwrap()];
    let structure = LawStructure::for_frames(
        &model,
        model.actuation_matrix(&[]).unwrap(),
        &feet,
        3,
        Some(&base),
        6,
    )
    .unwrap();
    // Four feet and the base pose: 18 rows fix Solo-12's 18 accelerations.
    let plan = structure
        .determined_plan()
        .expect("the rows fix the motion");
    assert_eq!(plan.actuated(), (6..18).collect::<Vec<_>>());
    // The shipped robot lists the faster determined form first.
    let shipped = gendyn_robots::by_name("solo12")
        .unwrap()
        .underactuated_law(&gendyn_tests::SOLO12_FEET, 3, &["base_link"], 6)
        .unwrap();
    assert_eq!(shipped.form(), LawForm::Determined);
    for seed in 0..8 {
        let c = solo_case(200 + seed);
        let (numeric, tau) = run(&c, None, Secondary::None);
        assert!(!numeric.ran_generated());
        for form in FORMS {
            let (generated, tau_generated) = run_generated(&c, form, Secondary::None);
            assert_eq!(generated.generated_form(), Some(form));
            close("τ", &tau_generated, &tau, 1e-9);
            for (what, ours, theirs) in [
                ("λ", generated.contact_force(), numeric.contact_force()),
                ("q̈", generated.acceleration(), numeric.acceleration()),
                ("particular", generated.particular(), numeric.particular()),
            ] {
                close(what, ours, theirs, 1e-9);
            }
            let formed = [
                ("E", generated.task_matrix(), numeric.task_matrix()),
                ("r", generated.task_rhs(), numeric.task_rhs()),
                (
                    "λ₀",
                    generated.contact_force_at_zero_torque(),
                    numeric.contact_force_at_zero_torque(),
                ),
            ];
            for (what, ours, theirs) in formed {
                match form {
                    LawForm::Regular => close(what, ours.unwrap(), theirs.unwrap(), 1e-9),
                    LawForm::Determined => {
                        assert!(ours.is_none(), "{what} after the determined form")
                    }
                }
            }
            assert_eq!(generated.task_rank(), 6);
            assert!(
                generated.consistency() < 1e-9,
                "{}",
                generated.consistency()
            );
            for r in generated
                .contact_residual()
                .iter()
                .chain(generated.task_residual())
            {
                assert!(r.abs() < 1e-8, "residual {r}");
            }
        }
        // The determined form with the rows first, f = M q̈ + h from the case's M and h
        // (a step's inverse dynamics): the same law, and M is never passed.
        let (mut rows_first, _) = run_generated(&c, LawForm::Determined, Secondary::None);
        let mut tau_rows_first = vec![0.0; c.p];
        let mut asked = 0;
        let inverse_dynamics = |qdd: &[f64], f: &mut [f64]| {
            asked += 1;
            let product = &c.m * DVector::from_column_slice(qdd) + &c.h;
            f.copy_from_slice(product.as_slice());
            Ok(())
        };
        let ran =
            run_rows_first(&mut rows_first, &c, inverse_dynamics, &mut tau_rows_first).unwrap();
        assert!(ran && asked == 1);
        assert_eq!(rows_first.generated_form(), Some(LawForm::Determined));
        close("rows-first τ", &tau_rows_first, &tau, 1e-9);
        close(
            "rows-first λ",
            rows_first.contact_force(),
            numeric.contact_force(),
            1e-9,
        );
        close(
            "rows-first q̈",
            rows_first.acceleration(),
            numeric.acceleration(),
            1e-9,
        );
        assert!(rows_first.consistency() < 1e-9);
        // The inverse dynamics' error is the step's error.
        let failing = |_: &[f64], _: &mut [f64]| {
            Err(gendyn_core::DynamicsError::InvalidArgument {
                name: "q",
                reason: "test".into(),
            })
        };
        let e = run_rows_first(&mut rows_first, &c, failing, &mut tau_rows_first).unwrap_err();
        assert!(e.to_string().contains("test"), "{e}");
        // The generic functions the generator runs, run numerically: the same law.
        let (m, h, a_c, b_c) = (
            c.m.as_slice(),
            c.h.as_slice(),
            c.a_c.as_slice(),
            c.b_c.as_slice(),
        );
        let (a_t, b_t) = (c.a_t.as_slice(), c.b_t.as_slice());
        let regular = regular_law::<f64>(&structure, m, h, a_c, b_c, a_t, b_t);
        close("regular τ", &regular.tau, &tau, 1e-9);
        close("regular λ", &regular.lambda, numeric.contact_force(), 1e-9);
        close("regular q̈", &regular.qdd, numeric.acceleration(), 1e-9);
        assert!(regular.contact_pivots.iter().all(|&d| d > 1e-6));
        let determined = determined_law::<f64>(&structure, &plan, m, h, a_c, b_c, a_t, b_t);
        close("determined τ", &determined.forces.tau, &tau, 1e-9);
        close(
            "determined λ",
            &determined.forces.lambda,
            numeric.contact_force(),
            1e-9,
        );
        close(
            "determined q̈",
            &determined.motion.qdd,
            numeric.acceleration(),
            1e-9,
        );
        let least = |d: &[f64]| d.iter().fold(f64::INFINITY, |a, &x| a.min(x));
        for (d, norm) in determined
            .motion
            .rows_pivots
            .iter()
            .zip(&determined.motion.rows_diagonal)
        {
            assert!(*d > 1e-6 * norm, "pivot {d}, column norm² {norm}");
        }
        assert!(least(&determined.forces.force_pivots) > 1e-6 * determined.forces.force_trace);
        assert!(least(&determined.forces.wrench_pivots) > 1e-6 * determined.forces.wrench_trace);
        assert!(determined
            .forces
            .unactuated_residual
            .iter()
            .all(|r| r.abs() < 1e-9));
    }
}

#[test]
fn the_numeric_law_runs_where_the_generated_one_does_not_apply() {
    for form in FORMS {
        // Foot 1's second row repeats its first: inside the kernel's structure, but G_c
        // (and S) is singular — the pivot test sends the run to the rank-revealing numeric
        // law.
        let mut c = solo_case(31);
        let row = c.a_c.row(0).clone_owned();
        c.a_c.set_row(1, &row);
        c.b_c[1] = c.b_c[0];
        let (numeric, tau) = run(&c, None, Secondary::None);
        let (law, tau_fallback) = run_generated(&c, form, Secondary::None);
        assert!(!law.ran_generated(), "{form:?}");
        close("redundant rows τ", &tau_fallback, &tau, 1e-12);
        close(
            "redundant rows λ",
            law.contact_force(),
            numeric.contact_force(),
            1e-12,
        );
        assert!(law.task_matrix().is_some());
        // Rows first: not run (the caller then runs the law from M and h), and no inverse
        // dynamics asked for — with the regular form, which has no stages, and here with
        // the determined form, whose S is singular.
        let mut law = law;
        let mut tau_rows_first = vec![0.0; c.p];
        let unasked =
            |_: &[f64], _: &mut [f64]| panic!("inverse dynamics on a q̈ the rows do not fix");
        let ran = run_rows_first(&mut law, &c, unasked, &mut tau_rows_first).unwrap();
        assert!(!ran && !law.ran_generated(), "{form:?}");
        // A task row on a leg coordinate: outside the kernel's structure.
        let mut c = solo_case(32);
        c.a_t[(2, 9)] = 0.3;
        let (_, tau) = run(&c, None, Secondary::None);
        let (mut law, tau_fallback) = run_generated(&c, form, Secondary::None);
        assert!(!law.ran_generated(), "{form:?}");
        close("outside the structure τ", &tau_fallback, &tau, 1e-12);
        // ∂λ/∂τ needs the numeric factorisations: there after a numeric run…
        let mut column = vec![0.0; 12];
        law.contact_force_column(0, &mut column).unwrap();
        // …not after a generated one, which says so.
        let c = solo_case(33);
        let (mut law, _) = run_generated(&c, form, Secondary::None);
        assert!(law.ran_generated());
        let e = law.contact_force_column(0, &mut column).unwrap_err();
        assert!(e.to_string().contains("generated law"), "{e}");
        // A secondary objective: the numeric law.
        let w = vec![0.1; c.n];
        let (numeric, tau) = run(&c, None, Secondary::Acceleration(&w));
        let (law, tau_secondary) = run_generated(&c, form, Secondary::Acceleration(&w));
        assert!(!law.ran_generated() && !numeric.ran_generated());
        close("secondary τ", &tau_secondary, &tau, 1e-12);
        // A kernel of other sizes, or with a torque weight: errors naming the reason.
        let e = UnderactuatedLaw::new(18, 12, 12, 5, UnderactuatedOptions::default())
            .unwrap()
            .with_kernel(solo_kernel(form))
            .unwrap_err();
        assert!(e.to_string().contains("generated for"), "{e}");
        let weighted = UnderactuatedOptions {
            torque_weight: Some(DMatrix::<f64>::identity(12, 12).as_slice().to_vec()),
            ..UnderactuatedOptions::default()
        };
        let e = UnderactuatedLaw::new(18, 12, 12, 6, weighted)
            .unwrap()
            .with_kernel(solo_kernel(form))
            .unwrap_err();
        assert!(e.to_string().contains("torque_weight"), "{e}");
    }
}
