//! Paths for time-optimal motion (docs/theory.md §5): cubic splines against scipy's
//! `CubicSpline` (`tests/reference/paths.json`, 45 cases, three end conditions, 2–7
//! waypoints, including extrapolation), derivatives against finite differences, the
//! straight segment against its closed form, and bad input.

use gendyn_planning::path::{CubicSpline, Path, PathError, SplineEnd, StraightPath};
use gendyn_tests::deviation;
use serde::Deserialize;

#[derive(Deserialize)]
struct File {
    cases: Vec<Case>,
}

#[derive(Deserialize)]
struct Ends {
    start: Vec<f64>,
    end: Vec<f64>,
}

#[derive(Deserialize)]
struct Case {
    bc: String,
    ss: Vec<f64>,
    waypoints: Vec<Vec<f64>>,
    ends: Option<Ends>,
    s: Vec<f64>,
    q: Vec<Vec<f64>>,
    dq: Vec<Vec<f64>>,
    ddq: Vec<Vec<f64>>,
}

fn eval(p: &dyn Path, s: f64) -> [Vec<f64>; 3] {
    let n = p.dof();
    let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    p.eval(s, &mut q, &mut dq, &mut ddq).unwrap();
    [q, dq, ddq]
}

#[test]
fn cubic_splines_match_scipy() {
    let path = format!("{}/reference/paths.json", env!("CARGO_MANIFEST_DIR"));
    let file: File = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert!(file.cases.len() >= 40);
    let mut worst = 0.0f64;
    for c in &file.cases {
        let end = match c.bc.as_str() {
            "not-a-knot" => SplineEnd::NotAKnot,
            "natural" => SplineEnd::Natural,
            _ => {
                let e = c.ends.as_ref().unwrap();
                SplineEnd::Clamped {
                    start: e.start.clone(),
                    end: e.end.clone(),
                }
            }
        };
        let spline = CubicSpline::new(&c.ss, &c.waypoints, end).unwrap();
        for (i, s) in c.s.iter().enumerate() {
            let [q, dq, ddq] = eval(&spline, *s);
            for (ours, theirs, what) in [
                (&q, &c.q[i], "q"),
                (&dq, &c.dq[i], "dq"),
                (&ddq, &c.ddq[i], "ddq"),
            ] {
                let d = deviation(ours, theirs);
                worst = worst.max(d);
                assert!(
                    d < 1e-10,
                    "{} with {} knots, {what} at s = {s}: {d:e}",
                    c.bc,
                    c.ss.len()
                );
            }
        }
    }
    println!("cubic splines vs scipy: worst deviation {worst:.1e}");
}

#[test]
fn spline_derivatives_match_finite_differences() {
    let ss = [0.0, 0.2, 0.45, 0.7, 1.0];
    let way: Vec<Vec<f64>> = (0..5)
        .map(|i| {
            vec![
                (i as f64).sin(),
                0.3 * i as f64 - 0.5,
                (1.7 * i as f64).cos(),
            ]
        })
        .collect();
    for end in [SplineEnd::NotAKnot, SplineEnd::Natural] {
        let sp = CubicSpline::new(&ss, &way, end).unwrap();
        let h = 1e-6;
        for s in [0.05, 0.3, 0.5, 0.69, 0.95] {
            let [_, dq, ddq] = eval(&sp, s);
            let [qp, dqp, _] = eval(&sp, s + h);
            let [qm, dqm, _] = eval(&sp, s - h);
            for j in 0..3 {
                assert!(((qp[j] - qm[j]) / (2.0 * h) - dq[j]).abs() < 1e-7);
                assert!(((dqp[j] - dqm[j]) / (2.0 * h) - ddq[j]).abs() < 1e-6);
            }
        }
        // Interpolation and C² at the knots.
        for (i, s) in ss.iter().enumerate() {
            let [q, _, _] = eval(&sp, *s);
            assert!(deviation(&q, &way[i]) < 1e-14);
        }
        for s in &ss[1..4] {
            let [_, d1, dd1] = eval(&sp, s - 1e-12);
            let [_, d2, dd2] = eval(&sp, s + 1e-12);
            assert!(deviation(&d1, &d2) < 1e-9 && deviation(&dd1, &dd2) < 1e-9);
        }
    }
}

#[test]
fn straight_path_is_the_segment() {
    let p = StraightPath::new(&[0.0, 1.0], &[2.0, -1.0]).unwrap();
    assert_eq!(p.domain(), (0.0, 1.0));
    let [q, dq, ddq] = eval(&p, 0.25);
    assert_eq!(q, vec![0.5, 0.5]);
    assert_eq!(dq, vec![2.0, -2.0]);
    assert_eq!(ddq, vec![0.0, 0.0]);
}

#[test]
fn bad_paths_are_errors_naming_the_reason() {
    let w = vec![vec![0.0], vec![1.0], vec![0.5]];
    let e = |r: Result<CubicSpline, PathError>| r.unwrap_err().to_string();
    assert!(
        e(CubicSpline::new(&[0.0, 0.5, 0.5], &w, SplineEnd::NotAKnot))
            .contains("strictly increasing")
    );
    assert!(e(CubicSpline::new(&[0.0, 1.0], &w, SplineEnd::NotAKnot))
        .contains("2 knots for 3 waypoints"));
    assert!(e(CubicSpline::new(&[0.0], &w[..1], SplineEnd::Natural)).contains("at least 2"));
    let bad = vec![vec![0.0], vec![f64::NAN]];
    assert!(e(CubicSpline::new(&[0.0, 1.0], &bad, SplineEnd::Natural)).contains("not finite"));
    let ragged = vec![vec![0.0, 1.0], vec![1.0]];
    assert!(
        e(CubicSpline::new(&[0.0, 1.0], &ragged, SplineEnd::Natural)).contains("waypoint 1 has 1")
    );
    let clamped = SplineEnd::Clamped {
        start: vec![0.0, 0.0],
        end: vec![0.0],
    };
    assert!(e(CubicSpline::new(&[0.0, 1.0], &w[..2], clamped)).contains("clamped"));
    assert!(StraightPath::new(&[0.0], &[1.0, 2.0]).is_err());
}

#[test]
fn a_constrained_path_without_a_solution_between_samples_is_an_error_naming_s() {
    // Planar 3-link arm (links 1.0, 0.8, 0.6 m) with its tip pinned at (1.9, 0), the first
    // joint driven once around. At q₁ = 0 the loop closes (elbow 0.9 m from the pivot); at
    // q₁ = π the elbow is 2.9 m away, beyond the 1.4 m the last two links reach. Sampled
    // only at the ends, construction succeeds; evaluation in between must fail, not give
    // NaN, and TOPP must say where.
    use gendyn_planning::path::ConstrainedPath;
    use gendyn_planning::topp::{solve, ToppError, ToppLimits, ToppOptions};
    let base = StraightPath::new(&[0.0], &[2.0 * std::f64::consts::PI]).unwrap();
    let path = ConstrainedPath::new(
        base,
        Box::new(gendyn_robots::Planar3FourBar),
        vec![1.9, 0.0],
        &[0],
        &[0.0, 0.8, -1.8],
        2,
    )
    .unwrap();
    let (mut q, mut dq, mut ddq) = (vec![0.0; 3], vec![0.0; 3], vec![0.0; 3]);
    path.eval(0.0, &mut q, &mut dq, &mut ddq).unwrap();
    assert!(q.iter().chain(&dq).chain(&ddq).all(|x| x.is_finite()));
    let err = path.eval(0.5, &mut q, &mut dq, &mut ddq).unwrap_err();
    assert!(
        matches!(err, PathError::Evaluation { s, .. } if s == 0.5),
        "{err}"
    );
    assert!(err.to_string().contains("s = 0.500000"), "{err}");
    let mut robot = gendyn_robots::Planar3;
    let limits = ToppLimits::from_robot(&robot).unwrap();
    let err = solve(&mut robot, &path, &limits, &ToppOptions::default()).unwrap_err();
    assert!(
        matches!(&err, ToppError::Path(PathError::Evaluation { s, .. }) if *s > 0.0 && *s < 1.0),
        "{err}"
    );
}
