//! Joint-space references: quintic segments against their knot conditions, finite
//! differences and the minimum-jerk closed form; a TOPP solution's motion against the
//! closed-form bang-bang motion of a pushed mass.

use gendyn_control::reference::{reference_bounds, JointReference, QuinticSegments};
use gendyn_core::{Model, ModelDynamics};
use gendyn_planning::path::StraightPath;
use gendyn_planning::topp::ToppReference;
use gendyn_planning::topp::{solve, Discretisation, Method, ToppLimits, ToppOptions};
use gendyn_tests::TestRng;

fn at(r: &dyn JointReference, t: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = r.nv();
    let (mut q, mut v, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    r.sample(t, &mut q, &mut v, &mut a).unwrap();
    (q, v, a)
}

#[test]
fn quintic_segments_meet_their_knots_and_are_smooth() {
    let mut rng = TestRng::new(950);
    let n = 3;
    let mut times = vec![0.0];
    for _ in 0..5 {
        times.push(times.last().unwrap() + rng.range(0.3, 2.0));
    }
    let rows = |rng: &mut TestRng, a: f64| (0..6).map(|_| rng.vector(n, a)).collect::<Vec<_>>();
    let (q, qd, qdd) = (
        rows(&mut rng, 1.0),
        rows(&mut rng, 2.0),
        rows(&mut rng, 5.0),
    );
    let r = QuinticSegments::new(&times, &q, &qd, &qdd).unwrap();
    assert_eq!(r.duration(), times[5]);
    for k in 0..6 {
        // From both sides of each knot.
        for t in [times[k] - 1e-12, times[k] + 1e-12] {
            let (a, b, c) = at(&r, t);
            for i in 0..n {
                assert!((a[i] - q[k][i]).abs() < 1e-9, "q at knot {k}");
                assert!((b[i] - qd[k][i]).abs() < 1e-9, "q̇ at knot {k}");
                assert!((c[i] - qdd[k][i]).abs() < 1e-7, "q̈ at knot {k}");
            }
        }
    }
    let h = 1e-5;
    for _ in 0..50 {
        let t = rng.range(0.0, times[5] - 2.0 * h) + h;
        let (p, v, a) = (at(&r, t + h), at(&r, t), at(&r, t - h));
        for i in 0..n {
            let fd_v = (p.0[i] - a.0[i]) / (2.0 * h);
            let fd_a = (p.1[i] - a.1[i]) / (2.0 * h);
            assert!((fd_v - v.1[i]).abs() < 1e-6 * (1.0 + v.1[i].abs()), "q̇");
            assert!((fd_a - v.2[i]).abs() < 1e-5 * (1.0 + v.2[i].abs()), "q̈");
        }
    }
    // Outside the interval: the end values.
    assert_eq!(at(&r, -1.0).0, at(&r, 0.0).0);
    assert_eq!(at(&r, 1e3).0, at(&r, times[5]).0);
}

#[test]
fn rest_to_rest_is_the_minimum_jerk_quintic() {
    // One segment over T from 0 to d: peak speed 15d/(8T), peak acceleration 10d/(√3 T²).
    let (d, t) = (0.8, 2.0);
    let r = QuinticSegments::through(&[0.0, t], &[vec![0.0], vec![d]]).unwrap();
    let (v, a) = reference_bounds(&r, 1e-4).unwrap();
    assert!((v - 15.0 * d / (8.0 * t)).abs() < 1e-9, "{v}");
    assert!((a - 10.0 * d / (3f64.sqrt() * t * t)).abs() < 1e-6, "{a}");
    // Through waypoints: interior velocities are central differences, the ends at rest.
    let w = vec![vec![0.0], vec![1.0], vec![3.0], vec![2.0]];
    let r = QuinticSegments::through(&[0.0, 1.0, 2.0, 4.0], &w).unwrap();
    assert!(at(&r, 0.0).1[0].abs() < 1e-12);
    assert!(at(&r, 4.0).1[0].abs() < 1e-12);
    assert!((at(&r, 1.0).1[0] - 1.5).abs() < 1e-12);
    assert!((at(&r, 2.0).1[0] - 1.0 / 3.0).abs() < 1e-12);
}

#[test]
fn bad_knots_are_errors() {
    let q = vec![vec![0.0, 1.0], vec![1.0, 2.0]];
    assert!(
        QuinticSegments::through(&[0.0, 0.0], &q).is_err(),
        "not increasing"
    );
    assert!(
        QuinticSegments::through(&[0.5, 1.0], &q).is_err(),
        "must start at 0"
    );
    assert!(
        QuinticSegments::through(&[0.0], &q[..1]).is_err(),
        "one knot"
    );
    assert!(QuinticSegments::through(&[0.0, 1.0], &[vec![0.0, 1.0], vec![1.0]]).is_err());
    assert!(QuinticSegments::through(&[0.0, 1.0], &[vec![0.0, f64::NAN], vec![1.0, 2.0]]).is_err());
    assert!(QuinticSegments::through(&[0.0, f64::INFINITY], &q).is_err());
}

#[test]
fn a_topp_solution_is_the_bang_bang_motion() {
    // A mass m pushed with |F| ≤ F over L from rest to rest: x = F t²/(2m) up to T/2.
    let (m, f, len) = (2.0, 5.0, 3.0);
    let urdf = format!(
        r#"<robot name="slider"><link name="base"/>
        <link name="cart"><inertial><mass value="{m}"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
        <joint name="x" type="prismatic"><parent link="base"/><child link="cart"/><axis xyz="1 0 0"/>
        <limit lower="-10" upper="10" effort="{f}" velocity="100"/></joint></robot>"#
    );
    let mut robot = ModelDynamics::new(Model::from_urdf_str(&urdf, "slider.urdf").unwrap());
    let path = StraightPath::new(&[0.0], &[len]).unwrap();
    let limits = ToppLimits::from_robot(&robot).unwrap();
    let options = ToppOptions {
        stages: 2000,
        method: Method::Reach,
        discretisation: Discretisation::Interpolation,
        ..Default::default()
    };
    let sol = solve(&mut robot, &path, &limits, &options).unwrap();
    let r = ToppReference::new(&sol, &path).unwrap();
    let acc = f / m;
    let half = (len / acc).sqrt();
    for k in 1..20 {
        let t = half * k as f64 / 20.0;
        let (q, v, a) = at(&r, t);
        assert!(
            (q[0] - 0.5 * acc * t * t).abs() < 5e-3 * len,
            "x({t}) = {}",
            q[0]
        );
        assert!(
            (v[0] - acc * t).abs() < 1e-2 * acc * half,
            "v({t}) = {}",
            v[0]
        );
        assert!((a[0] - acc).abs() < 1e-2 * acc, "a({t}) = {}", a[0]);
    }
    assert!((at(&r, r.duration()).0[0] - len).abs() < 1e-9);
    assert!(
        ToppReference::new(&sol, &StraightPath::new(&[0.0, 0.0], &[1.0, 1.0]).unwrap()).is_err()
    );
}

#[test]
fn a_reference_sampled_at_a_rate_is_its_values_at_the_sample_times() {
    let times = [0.0, 0.7, 1.55];
    let waypoints = vec![vec![0.0, 1.0], vec![0.5, -0.2], vec![1.0, 0.3]];
    let r = QuinticSegments::through(&times, &waypoints).unwrap();
    let samples = gendyn_core::JointTrajectory::from_reference(&r, 10.0).unwrap();
    // 0, 0.1, …, 1.5 and the end 1.55.
    assert_eq!(samples.len(), 17);
    assert_eq!(samples.nv(), 2);
    assert_eq!(*samples.times().last().unwrap(), 1.55);
    for k in 0..samples.len() {
        let (q, v, a) = at(&r, samples.times()[k]);
        assert_eq!(samples.state(k), (&q[..], &v[..], &a[..]));
    }
    assert_eq!(samples.positions().len(), 34);
    assert!(gendyn_core::JointTrajectory::from_reference(&r, 0.0).is_err());
    assert!(gendyn_core::JointTrajectory::from_reference(&r, f64::NAN).is_err());
    let mut t = gendyn_core::JointTrajectory::new(2);
    assert!(t.push(0.0, &[1.0], &[0.0, 0.0], &[0.0, 0.0]).is_err());
}
