//! TOPP's first pieces (docs/theory.md §5): path dynamics against RNEA along the path (an
//! identity, independent of how a, b, c are formed) and the generated kernel; the s̈
//! interval puts a joint exactly on its bound at each end and nothing beyond.

#![allow(clippy::needless_range_loop)]

use gendyn_core::Dynamics;
use gendyn_planning::path::{CubicSpline, SplineEnd};
use gendyn_planning::topp::{
    acceleration_interval, velocity_limit, Bounds, PathDynamics, ToppLimits,
};
use gendyn_tests::{deviation, TestRng};

fn panda_path(rng: &mut TestRng) -> CubicSpline {
    let ss = [0.0, 0.25, 0.5, 0.75, 1.0];
    let way: Vec<Vec<f64>> = (0..5).map(|_| rng.vector(7, 1.5)).collect();
    CubicSpline::new(&ss, &way, SplineEnd::NotAKnot).unwrap()
}

#[test]
fn path_dynamics_reproduce_rnea_along_the_path() {
    let mut rng = TestRng::new(41);
    let mut robot = gendyn_robots::Panda;
    let mut pd = PathDynamics::new(7);
    let mut q = vec![0.0; 7];
    for _ in 0..10 {
        let path = panda_path(&mut rng);
        let s = rng.range(0.0, 1.0);
        pd.evaluate(&mut robot, &path, s, &mut q).unwrap();
        let (sd, sdd) = (rng.range(0.0, 2.0), rng.range(-3.0, 3.0));
        // q̇ = γ′ ṡ, q̈ = γ′ s̈ + γ″ ṡ²  ⇒  τ = a s̈ + b ṡ² + c.
        let qd: Vec<f64> = pd.dq.iter().map(|d| d * sd).collect();
        let qdd: Vec<f64> = (0..7)
            .map(|i| pd.dq[i] * sdd + pd.ddq[i] * sd * sd)
            .collect();
        let mut tau = vec![0.0; 7];
        robot.inverse_dynamics(&q, &qd, &qdd, &mut tau).unwrap();
        let ours: Vec<f64> = (0..7)
            .map(|i| pd.a[i] * sdd + pd.b[i] * sd * sd + pd.c[i])
            .collect();
        assert!(deviation(&ours, &tau) < 1e-10, "{}", deviation(&ours, &tau));
        // The generated path-coefficient kernel gives the same a, b, c.
        use gendyn_core::nalgebra::SVector;
        let v = |x: &[f64]| SVector::<f64, 7>::from_column_slice(x);
        let (a, b, c) = gendyn_robots::Panda::path_coefficients(&v(&q), &v(&pd.dq), &v(&pd.ddq));
        assert!(deviation(&pd.a, a.as_slice()) < 1e-10);
        assert!(deviation(&pd.b, b.as_slice()) < 1e-10);
        assert!(deviation(&pd.c, c.as_slice()) < 1e-10);
        // And so does the generic model's default (three inverse-dynamics calls).
        let mut generic = gendyn_core::ModelDynamics::new(gendyn_robots::PANDA.model().unwrap());
        let mut pg = PathDynamics::new(7);
        pg.evaluate(&mut generic, &path, s, &mut q).unwrap();
        assert!(deviation(&pg.a, &pd.a) < 1e-10 && deviation(&pg.b, &pd.b) < 1e-10);
        assert!(deviation(&pg.c, &pd.c) < 1e-10);
    }
}

#[test]
fn acceleration_interval_is_tight() {
    let mut rng = TestRng::new(42);
    let mut robot = gendyn_robots::Panda;
    let effort: Vec<f64> = (0..7).map(|i| robot.joint_limits(i).effort).collect();
    let torque = Bounds::symmetric(&effort);
    let accel = Bounds::symmetric(&[15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0]);
    let mut pd = PathDynamics::new(7);
    let mut q = vec![0.0; 7];
    let mut checked = 0;
    for _ in 0..40 {
        let path = panda_path(&mut rng);
        pd.evaluate(&mut robot, &path, rng.range(0.0, 1.0), &mut q)
            .unwrap();
        let sd = rng.range(0.0, 1.0);
        for acc in [None, Some(&accel)] {
            let Some((lo, hi)) = acceleration_interval(&pd, sd, &torque, acc) else {
                continue;
            };
            checked += 1;
            let slack = |sdd: f64| -> f64 {
                // min over constraints of the distance to the bound (negative: violated).
                let mut m = f64::INFINITY;
                for i in 0..7 {
                    let t = pd.a[i] * sdd + pd.b[i] * sd * sd + pd.c[i];
                    m = m
                        .min((effort[i] - t) / effort[i])
                        .min((t + effort[i]) / effort[i]);
                    if let Some(b) = acc {
                        let x = pd.dq[i] * sdd + pd.ddq[i] * sd * sd;
                        m = m
                            .min((b.upper[i] - x) / b.upper[i])
                            .min((x - b.lower[i]) / b.upper[i]);
                    }
                }
                m
            };
            for end in [lo, hi] {
                assert!(
                    slack(end).abs() < 1e-9,
                    "a bound is active at the end ({})",
                    slack(end)
                );
            }
            let w = (hi - lo).max(1e-6);
            assert!(slack(lo - 1e-6 * w) < 0.0 && slack(hi + 1e-6 * w) < 0.0);
            assert!(slack(0.5 * (lo + hi)) >= 0.0);
        }
    }
    assert!(checked > 20);
    let v = velocity_limit(&pd, &Bounds::symmetric(&[2.0; 7]));
    assert!(pd.dq.iter().all(|d| (d * v).abs() <= 2.0 + 1e-12));
}

#[test]
fn zero_inertia_joints_and_empty_intervals() {
    // Joint 1 has no inertia along the path: it only bounds ṡ through b ṡ² + c.
    let pd = PathDynamics {
        a: vec![1.0, 0.0],
        b: vec![0.5, 2.0],
        c: vec![0.0, 1.0],
        dq: vec![1.0, 0.0],
        ddq: vec![0.0, 0.0],
    };
    let torque = Bounds::symmetric(&[10.0, 3.0]);
    // b ṡ² + c ≤ 3 ⇔ ṡ ≤ 1.
    assert!(acceleration_interval(&pd, 0.9, &torque, None).is_some());
    assert!(acceleration_interval(&pd, 1.1, &torque, None).is_none());
    let (lo, hi) = acceleration_interval(&pd, 0.0, &torque, None).unwrap();
    assert_eq!((lo, hi), (-10.0, 10.0));
    // Conflicting joints: a₀ s̈ ≥ 5 and a₁ s̈ ≤ −5 with a₀ = a₁ = 1: empty.
    let pd = PathDynamics {
        a: vec![1.0, 1.0],
        b: vec![0.0, 0.0],
        c: vec![-15.0, 15.0],
        dq: vec![1.0, 1.0],
        ddq: vec![0.0, 0.0],
    };
    assert!(acceleration_interval(&pd, 0.0, &torque, None).is_none());
}

#[test]
fn maximum_velocity_is_where_the_s_ddot_interval_closes() {
    use gendyn_planning::topp::maximum_velocity;
    let mut rng = TestRng::new(43);
    let mut robot = gendyn_robots::Panda;
    let effort: Vec<f64> = (0..7).map(|i| robot.joint_limits(i).effort).collect();
    // Velocity limits 100× the URDF's, so that torques limit ṡ at some points.
    let vel: Vec<f64> = (0..7)
        .map(|i| 100.0 * robot.joint_limits(i).velocity)
        .collect();
    let torque = Bounds::symmetric(&effort);
    let mut pd = PathDynamics::new(7);
    let mut q = vec![0.0; 7];
    let mut torque_limited = 0;
    for _ in 0..30 {
        let path = panda_path(&mut rng);
        pd.evaluate(&mut robot, &path, rng.range(0.0, 1.0), &mut q)
            .unwrap();
        let limits = ToppLimits::new(7, torque.clone(), Bounds::symmetric(&vel), None).unwrap();
        let Some(v) = maximum_velocity(&pd, &limits) else {
            continue;
        };
        let cap = velocity_limit(&pd, &limits.velocity);
        assert!(v <= cap * (1.0 + 1e-12));
        assert!(acceleration_interval(&pd, v * (1.0 - 1e-9), &torque, None).is_some());
        if v < cap * (1.0 - 1e-6) {
            // Torque-limited: just above, no s̈ is admissible; at it, the interval is a point.
            torque_limited += 1;
            assert!(acceleration_interval(&pd, v * (1.0 + 1e-6), &torque, None).is_none());
            let (lo, hi) = acceleration_interval(&pd, v * (1.0 - 1e-12), &torque, None).unwrap();
            assert!(
                hi - lo <= 1e-4 * lo.abs().max(hi.abs()).max(1.0),
                "{lo} {hi}"
            );
        }
    }
    assert!(torque_limited > 0, "some points should be torque-limited");
}
