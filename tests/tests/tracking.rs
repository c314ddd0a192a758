//! The tracking law of docs/theory.md §3 against independent facts: `A q̈ = b` to rounding for
//! any SPD weighting and any `z`; `z = 0` is the minimiser of `Q_cᵀ P⁻¹ Q_c` (a KKT system
//! solved by nalgebra's LU); `m = n` rows `q − r(t)` reduce to computed torque (RNEA); the
//! null-space and projected parts do not accelerate the rows; redundant rows are fine and
//! inconsistent ones give the least-squares control, never NaN.

use gendyn_control::tracking::{Tracker, TrackerOptions, TrackingLaw, TrackingOptions, Weighting};
use gendyn_core::constraint::ConstraintState;
use gendyn_core::nalgebra::{DMatrix, DVector};
use gendyn_core::{Constraint, ConstraintBuffers, Dynamics};
use gendyn_tests::TestRng;

/// M, h, A, b of the Panda circle at a random state.
struct Problem {
    n: usize,
    m: usize,
    mass: Vec<f64>,
    h: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
}

fn panda_circle(rng: &mut TestRng) -> Problem {
    let mut robot = gendyn_robots::Panda;
    let mut c = gendyn_robots::PandaCircle;
    let n = 7;
    let (q, qd) = (rng.vector(n, 2.0), rng.vector(n, 1.0));
    let params = [0.1, 1.5, 0.4, 0.0, 0.5];
    let state = ConstraintState::new(&q, &qd, rng.range(0.0, 5.0), &params);
    let mut out = ConstraintBuffers::new(&c);
    c.evaluate(&state, &mut out.terms()).unwrap();
    let (mut mass, mut h) = (vec![0.0; n * n], vec![0.0; n]);
    robot.mass_matrix(&q, &mut mass).unwrap();
    robot.nonlinear_effects(&q, &qd, &mut h).unwrap();
    Problem {
        n,
        m: 3,
        mass,
        h,
        a: out.a,
        b: out.b,
    }
}

fn random_spd(n: usize, rng: &mut TestRng) -> Vec<f64> {
    let x = DMatrix::from_fn(n, n, |_, _| rng.range(-1.0, 1.0));
    let p = &x * x.transpose() + DMatrix::identity(n, n) * 0.2;
    p.as_slice().to_vec()
}

fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

#[test]
fn constraint_holds_for_any_weighting_and_null_space_vector() {
    let mut rng = TestRng::new(1);
    for k in 0..40 {
        let p = panda_circle(&mut rng);
        let weighting = if k % 2 == 0 {
            Weighting::Mass
        } else {
            Weighting::Matrix(random_spd(p.n, &mut rng))
        };
        let options = TrackingOptions {
            weighting,
            ..Default::default()
        };
        let mut law = TrackingLaw::new(p.n, p.m, options).unwrap();
        let z = rng.vector(p.n, 50.0);
        let tau0 = rng.vector(p.n, 50.0);
        let mut tau = vec![0.0; p.n];
        law.control(
            &p.mass,
            &p.h,
            None,
            &p.a,
            &p.b,
            Some(&z),
            Some(&tau0),
            &mut tau,
        )
        .unwrap();
        let scale = max_abs(&p.b).max(1.0);
        assert!(
            max_abs(law.residual()) < 1e-12 * scale * 100.0,
            "residual {:e}",
            max_abs(law.residual())
        );
        assert_eq!(law.rank(), 3);
        // The null-space and projected parts alone do not accelerate the rows.
        let mass = DMatrix::from_column_slice(p.n, p.n, &p.mass);
        let a = DMatrix::from_column_slice(p.m, p.n, &p.a);
        let minv = mass.clone().try_inverse().unwrap();
        for part in [law.null_space_part(), law.secondary_part()] {
            let acc = &a * &minv * DVector::from_column_slice(part);
            assert!(acc.amax() < 1e-9 * max_abs(part).max(1.0), "{}", acc.amax());
        }
    }
}

#[test]
fn zero_null_space_term_is_the_kkt_minimiser() {
    let mut rng = TestRng::new(2);
    for k in 0..20 {
        let p = panda_circle(&mut rng);
        let pw = if k % 2 == 0 {
            p.mass.clone()
        } else {
            random_spd(p.n, &mut rng)
        };
        let options = TrackingOptions {
            weighting: if k % 2 == 0 {
                Weighting::Mass
            } else {
                Weighting::Matrix(pw.clone())
            },
            ..Default::default()
        };
        let mut law = TrackingLaw::new(p.n, p.m, options).unwrap();
        let mut tau = vec![0.0; p.n];
        law.control(&p.mass, &p.h, None, &p.a, &p.b, None, None, &mut tau)
            .unwrap();
        // min Q_cᵀ P⁻¹ Q_c  s.t.  A M⁻¹ Q_c = b − A M⁻¹ Q, Q = −h:
        // [2 P⁻¹  (A M⁻¹)ᵀ] [Q_c]   [0        ]
        // [A M⁻¹  0       ] [λ  ] = [b − A a  ]
        let (n, m) = (p.n, p.m);
        let mass = DMatrix::from_column_slice(n, n, &p.mass);
        let minv = mass.try_inverse().unwrap();
        let pinv = DMatrix::from_column_slice(n, n, &pw).try_inverse().unwrap();
        let a = DMatrix::from_column_slice(m, n, &p.a);
        let am = &a * &minv;
        let acc = &minv * -DVector::from_column_slice(&p.h);
        let rhs_c = DVector::from_column_slice(&p.b) - &a * acc;
        let mut kkt = DMatrix::zeros(n + m, n + m);
        kkt.view_mut((0, 0), (n, n)).copy_from(&(pinv * 2.0));
        kkt.view_mut((0, n), (n, m)).copy_from(&am.transpose());
        kkt.view_mut((n, 0), (m, n)).copy_from(&am);
        let mut rhs = DVector::zeros(n + m);
        rhs.rows_mut(n, m).copy_from(&rhs_c);
        let sol = kkt.lu().solve(&rhs).unwrap();
        let qc = sol.rows(0, n);
        let ours = DVector::from_column_slice(law.constraint_force());
        let d = (&ours - qc).amax() / qc.amax().max(1.0);
        assert!(d < 1e-9, "law vs KKT: {d:e}");
    }
}

#[test]
fn full_rank_rows_reduce_to_computed_torque() {
    // Φ = q − r(t) for every joint: A = I, b = r̈, so τ = M r̈ + h = RNEA(q, q̇, r̈).
    let model = gendyn_robots::PANDA.model().unwrap();
    let rows: Vec<String> = (0..7)
        .map(|i| format!("q({i}) - reference(\"q\", {i})"))
        .collect();
    let set = gendyn_codegen::ConstraintSet::from_text(
        &model,
        "joints",
        &format!("[{}]", rows.join(", ")),
    )
    .unwrap();
    let mut con = gendyn_codegen::Interpreted::new(&set);
    let mut robot = gendyn_robots::Panda;
    let mut rng = TestRng::new(3);
    let mut tracker = Tracker::new(
        &robot,
        &con,
        TrackerOptions {
            posture: None,
            ..TrackerOptions::default()
        },
    )
    .unwrap();
    for _ in 0..10 {
        let (q, qd) = (rng.vector(7, 2.0), rng.vector(7, 1.0));
        let (r, rd, rdd) = (rng.vector(7, 1.0), rng.vector(7, 1.0), rng.vector(7, 3.0));
        let state = ConstraintState::new(&q, &qd, 0.0, &[]).with_reference(&r, &rd, &rdd);
        let tau = tracker
            .control(&mut robot, &mut con, &state)
            .unwrap()
            .to_vec();
        let mut ct = vec![0.0; 7];
        robot.inverse_dynamics(&q, &qd, &rdd, &mut ct).unwrap();
        let d = tau
            .iter()
            .zip(&ct)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(d < 1e-9 * max_abs(&ct).max(1.0), "computed torque: {d:e}");
    }
}

#[test]
fn redundant_and_inconsistent_rows_never_give_nan() {
    let mut rng = TestRng::new(4);
    let p = panda_circle(&mut rng);
    let (n, m) = (p.n, p.m + 1);
    // Row 3 repeats row 0: redundant when b agrees, inconsistent when it does not.
    let mut a = vec![0.0; m * n];
    for k in 0..n {
        for i in 0..p.m {
            a[i + m * k] = p.a[i + p.m * k];
        }
        a[3 + m * k] = p.a[p.m * k];
    }
    for (shift, consistent) in [(0.0, true), (1.0, false)] {
        let mut b = p.b.clone();
        b.push(p.b[0] + shift);
        let mut law = TrackingLaw::new(n, m, TrackingOptions::default()).unwrap();
        let mut tau = vec![0.0; n];
        law.control(&p.mass, &p.h, None, &a, &b, None, None, &mut tau)
            .unwrap();
        assert!(tau.iter().all(|x| x.is_finite()));
        assert_eq!(law.rank(), 3);
        let r = max_abs(law.residual());
        if consistent {
            assert!(r < 1e-9, "redundant rows: residual {r:e}");
        } else {
            // Least squares: the duplicated pair splits the difference.
            assert!((r - 0.5).abs() < 1e-6, "inconsistent rows: residual {r:e}");
        }
    }
}

#[test]
fn bad_inputs_are_errors() {
    let mut rng = TestRng::new(5);
    let p = panda_circle(&mut rng);
    let mut law = TrackingLaw::new(p.n, p.m, TrackingOptions::default()).unwrap();
    let mut tau = vec![0.0; p.n];
    let mut bad = p.b.clone();
    bad[1] = f64::NAN;
    assert!(law
        .control(&p.mass, &p.h, None, &p.a, &bad, None, None, &mut tau)
        .is_err());
    let mut indefinite = p.mass.clone();
    indefinite[0] = -1.0;
    let e = law
        .control(&indefinite, &p.h, None, &p.a, &p.b, None, None, &mut tau)
        .unwrap_err();
    assert!(e.to_string().contains("not positive definite"), "{e}");
    let e = TrackingLaw::new(
        2,
        1,
        TrackingOptions {
            weighting: Weighting::Matrix(vec![1.0, 0.0, 0.0, -1.0]),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("`P`"), "{e}");
}

#[test]
fn damped_least_squares_is_close_and_finite() {
    // With damping the Gram matrix is regularised: finite torque, small residual.
    let mut rng = TestRng::new(6);
    let p = panda_circle(&mut rng);
    let options = TrackingOptions {
        damping: 1e-2,
        ..Default::default()
    };
    let mut law = TrackingLaw::new(p.n, p.m, options).unwrap();
    let mut tau = vec![0.0; p.n];
    law.control(&p.mass, &p.h, None, &p.a, &p.b, None, None, &mut tau)
        .unwrap();
    assert!(tau.iter().all(|x| x.is_finite()));
    assert!(max_abs(law.residual()) < 1e-2 * max_abs(&p.b).max(1.0));
}

#[test]
fn every_part_matches_an_independent_nalgebra_evaluation() {
    // Q_c = L B⁺ (b − A a) + L (I − B⁺B) z + N τ₀ with L = chol(P), B = A M⁻¹ L, B⁺ by SVD.
    let mut rng = TestRng::new(7);
    for k in 0..10 {
        let p = panda_circle(&mut rng);
        let (n, m) = (p.n, p.m);
        let pw = if k % 2 == 0 {
            p.mass.clone()
        } else {
            random_spd(n, &mut rng)
        };
        let weighting = if k % 2 == 0 {
            Weighting::Mass
        } else {
            Weighting::Matrix(pw.clone())
        };
        let mut law = TrackingLaw::new(
            n,
            m,
            TrackingOptions {
                weighting,
                ..Default::default()
            },
        )
        .unwrap();
        let (z, tau0) = (rng.vector(n, 5.0), rng.vector(n, 5.0));
        let mut tau = vec![0.0; n];
        law.control(
            &p.mass,
            &p.h,
            None,
            &p.a,
            &p.b,
            Some(&z),
            Some(&tau0),
            &mut tau,
        )
        .unwrap();
        let mass = DMatrix::from_column_slice(n, n, &p.mass);
        let minv = mass.clone().try_inverse().unwrap();
        let l = DMatrix::from_column_slice(n, n, &pw)
            .cholesky()
            .unwrap()
            .l();
        let a = DMatrix::from_column_slice(m, n, &p.a);
        let bm = &a * &minv * &l;
        let bp = bm.clone().pseudo_inverse(1e-12).unwrap();
        let acc = &minv * -DVector::from_column_slice(&p.h);
        let y = DVector::from_column_slice(&p.b) - &a * acc;
        let particular = &l * &bp * y;
        let null = &l * (DMatrix::identity(n, n) - &bp * &bm) * DVector::from_column_slice(&z);
        let gm = &a * &minv * a.transpose();
        let proj = DMatrix::identity(n, n) - a.transpose() * gm.try_inverse().unwrap() * &a * &minv;
        let secondary = proj * DVector::from_column_slice(&tau0);
        for (ours, theirs, what) in [
            (law.particular(), particular, "particular"),
            (law.null_space_part(), null, "null space"),
            (law.secondary_part(), secondary, "secondary"),
        ] {
            let d = (DVector::from_column_slice(ours) - &theirs).amax() / theirs.amax().max(1.0);
            assert!(
                d < 1e-9,
                "{what} (P {}): {d:e}",
                if k % 2 == 0 { "= M" } else { "SPD" }
            );
        }
    }
}

#[test]
fn acceleration_secondary_equals_its_torque() {
    // Secondary::Acceleration(w) is τ₀ = M w without the solve; also through a fixed-size law.
    use gendyn_control::tracking::Secondary;
    use gendyn_core::nalgebra::Const;
    let mut rng = TestRng::new(8);
    let p = panda_circle(&mut rng);
    let w = rng.vector(p.n, 3.0);
    let mw: Vec<f64> = (0..p.n)
        .map(|i| (0..p.n).map(|k| p.mass[i + p.n * k] * w[k]).sum())
        .collect();
    let mut law = TrackingLaw::new(p.n, p.m, TrackingOptions::default()).unwrap();
    let mut fixed = TrackingLaw::<Const<7>, Const<3>>::fixed(TrackingOptions::default()).unwrap();
    let (mut t1, mut t2) = (vec![0.0; p.n], vec![0.0; p.n]);
    law.control(&p.mass, &p.h, None, &p.a, &p.b, None, Some(&mw), &mut t1)
        .unwrap();
    fixed
        .run(
            &p.mass,
            &p.h,
            None,
            &p.a,
            &p.b,
            None,
            Secondary::Acceleration(&w),
            &mut t2,
            true,
        )
        .unwrap();
    let d = t1
        .iter()
        .zip(&t2)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(d < 1e-10 * max_abs(&t1).max(1.0), "{d:e}");
}

#[test]
fn fused_kernels_refuse_a_robot_that_is_not_the_constraints_model() {
    use gendyn_core::{DynamicsError, ModelDynamics};
    let (q, qd) = ([0.1, -0.7, 0.2, -2.2, 0.1, 1.6, 0.7], [0.1; 7]);
    let params = [0.1, 1.0, 0.4, 0.0, 0.5];
    let state = ConstraintState::new(&q, &qd, 0.3, &params);
    let mut circle = gendyn_robots::PandaCircle;
    let nominal = gendyn_robots::PANDA.model().unwrap();
    let mut heavier = nominal.clone();
    heavier
        .add_payload("panda_link8", 2.0, [0.0, 0.0, 0.05], [[0.0; 3]; 3])
        .unwrap();
    // The fingerprint is a function of what M and h depend on: equal for the same URDF
    // loaded twice and for the generated type, different after a payload.
    assert_eq!(
        nominal.dynamics_fingerprint(),
        gendyn_robots::PANDA.model().unwrap().dynamics_fingerprint()
    );
    assert_eq!(
        nominal.dynamics_fingerprint(),
        gendyn_robots::Panda::MODEL_FINGERPRINT
    );
    assert_ne!(
        nominal.dynamics_fingerprint(),
        heavier.dynamics_fingerprint()
    );
    assert_eq!(
        circle.dynamics_fingerprint(),
        Some(gendyn_robots::Panda::MODEL_FINGERPRINT)
    );

    let mut generated = gendyn_robots::Panda;
    let mut same = ModelDynamics::new(nominal);
    let mut plant = ModelDynamics::new(heavier);
    let mut tracker = Tracker::new(
        &generated,
        &circle,
        TrackerOptions {
            fused_kernels: true,
            ..TrackerOptions::default()
        },
    )
    .unwrap();
    let with_generated = tracker
        .control(&mut generated, &mut circle, &state)
        .unwrap()
        .to_vec();
    let with_same_model = tracker
        .control(&mut same, &mut circle, &state)
        .unwrap()
        .to_vec();
    assert_eq!(with_generated, with_same_model);
    // The heavier plant's M, h are not the fused kernel's: refused, not silently wrong.
    let e = tracker
        .control(&mut plant, &mut circle, &state)
        .unwrap_err();
    assert!(matches!(e, DynamicsError::FusedModelMismatch { .. }), "{e}");
    assert!(e.to_string().contains("fused M, h"), "{e}");
    // Without fused kernels the same robot is fine, and the torque differs (2 kg more).
    let mut tracker = Tracker::new(&generated, &circle, TrackerOptions::default()).unwrap();
    let with_plant = tracker.control(&mut plant, &mut circle, &state).unwrap();
    assert!(with_plant
        .iter()
        .zip(&with_generated)
        .any(|(a, b)| (a - b).abs() > 1e-3));
}
