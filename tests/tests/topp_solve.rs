//! Time-optimal path parameterisation against independent references: toppra's
//! durations on the same problems (tests/reference/topp.json, written by topp.py), the
//! closed-form bang-bang time of a pushed mass, replay through inverse dynamics (every bound
//! at the grid points and on the 10 kHz output), the two algorithms against each other, and
//! bad problems that must fail with where and why.

#![allow(clippy::needless_range_loop)]

use gendyn_core::{Dynamics, Model, ModelDynamics};
use gendyn_planning::path::{CubicSpline, SplineEnd, StraightPath};
use gendyn_planning::topp::{
    solve, Bounds, Discretisation, Method, SwitchingKind, ToppError, ToppLimits, ToppOptions,
    ToppSolution,
};
use gendyn_tests::ToppProblem;
use serde::Deserialize;

#[derive(Deserialize)]
struct Refinement {
    stages: usize,
    duration_collocation: f64,
}

#[derive(Deserialize)]
struct Entry {
    index: usize,
    variant: String,
    problem: ToppProblem,
    stages: usize,
    duration_collocation: f64,
    duration_interpolation: f64,
    #[serde(default)]
    refinement: Vec<Refinement>,
    #[serde(default)]
    sd_collocation: Vec<f64>,
}

#[derive(Deserialize)]
struct Reference {
    joint_names: Vec<String>,
    problems: Vec<Entry>,
}

fn reference() -> Reference {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/reference/topp.json"))
        .expect("tests/reference/topp.json");
    serde_json::from_str(&text).unwrap()
}

/// The uniform grid of `stages` alone: like with like against toppra.
fn options(method: Method, discretisation: Discretisation, stages: usize) -> ToppOptions {
    ToppOptions {
        stages,
        method,
        discretisation,
        refinement: None,
        ..Default::default()
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn reference_joint_order_is_ours() {
    let r = reference();
    let robot = gendyn_robots::Panda;
    for (j, name) in r.joint_names.iter().enumerate() {
        assert_eq!(robot.joint_name(j), name);
    }
}

#[test]
fn durations_agree_with_toppra_and_between_methods() {
    let r = reference();
    assert!(r.problems.len() >= 40);
    let mut robot = gendyn_robots::Panda;
    let (mut worst_toppra, mut worst_methods, mut like_with_like) = (0.0f64, 0.0f64, 0.0f64);
    for e in &r.problems {
        let (path, lim) = (e.problem.spline(), e.problem.limits());
        let solve_with = |robot: &mut gendyn_robots::Panda, m, d| {
            solve(robot, &path, &lim, &options(m, d, e.stages)).unwrap()
        };
        let col = solve_with(&mut robot, Method::Reach, Discretisation::Collocation);
        let interp = solve_with(&mut robot, Method::Reach, Discretisation::Interpolation);
        let integ = solve_with(&mut robot, Method::Integrate, Discretisation::Interpolation);
        let integ_col = solve_with(&mut robot, Method::Integrate, Discretisation::Collocation);
        let tag = format!("problem {} {}", e.index, e.variant);
        // The same discretisation as toppra's, both ways, much tighter than the 1 % asked.
        like_with_like = like_with_like
            .max(rel(col.duration, e.duration_collocation))
            .max(rel(interp.duration, e.duration_interpolation));
        // Like with like: collocation on the same grid as toppra.
        let d = rel(col.duration, e.duration_collocation);
        assert!(
            d < 1e-2,
            "{tag}: reach/collocation {} vs toppra {}",
            col.duration,
            e.duration_collocation
        );
        let d_interp = rel(interp.duration, e.duration_collocation);
        assert!(
            d_interp < 1e-2,
            "{tag}: reach/interpolation {} vs toppra {}",
            interp.duration,
            e.duration_collocation
        );
        worst_toppra = worst_toppra.max(d).max(d_interp);
        for (other, what) in [
            (&integ, "integrate/interpolation"),
            (&integ_col, "integrate/collocation"),
        ] {
            let reach = if other.discretisation() == Discretisation::Collocation {
                &col
            } else {
                &interp
            };
            let d = rel(other.duration, reach.duration);
            assert!(
                d < 5e-3,
                "{tag}: {what} {} vs reach {}",
                other.duration,
                reach.duration
            );
            worst_methods = worst_methods.max(d);
        }
    }
    eprintln!(
        "worst vs toppra collocation {worst_toppra:.2e}, like with like {like_with_like:.2e}, \
         integrate vs reach {worst_methods:.2e}"
    );
    assert!(like_with_like < 1e-4, "{like_with_like:e}");
}

#[test]
fn the_profile_follows_toppras_and_converges_with_the_grid() {
    let r = reference();
    let mut robot = gendyn_robots::Panda;
    for e in r.problems.iter().filter(|e| !e.refinement.is_empty()) {
        let (path, lim) = (e.problem.spline(), e.problem.limits());
        // ṡ(s) point by point against toppra's, same grid and discretisation.
        let col = solve(
            &mut robot,
            &path,
            &lim,
            &options(Method::Reach, Discretisation::Collocation, e.stages),
        )
        .unwrap();
        let peak = e.sd_collocation.iter().fold(0.0f64, |m, v| m.max(*v));
        let worst = col
            .sd
            .iter()
            .zip(&e.sd_collocation)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-3 * peak,
            "{}: ṡ differs from toppra's by {worst}",
            e.variant
        );
        // Like with like at every grid size, and our own convergence.
        let mut ours = Vec::new();
        for rf in &e.refinement {
            let opts = options(Method::Reach, Discretisation::Collocation, rf.stages);
            let d = solve(&mut robot, &path, &lim, &opts).unwrap().duration;
            assert!(
                rel(d, rf.duration_collocation) < 1e-2,
                "{} N={}: {d} vs {}",
                e.variant,
                rf.stages,
                rf.duration_collocation
            );
            let opts = options(Method::Reach, Discretisation::Interpolation, rf.stages);
            ours.push(solve(&mut robot, &path, &lim, &opts).unwrap().duration);
        }
        let last = *ours.last().unwrap();
        eprintln!("{}: interpolation durations {ours:?}", e.variant);
        // 1000 → 4000 stages moves the duration by < 0.2 %, as toppra's does.
        assert!(rel(ours[3], last) < 2e-3, "{}: {ours:?}", e.variant);
    }
}

/// Replay the solution through RNEA at the grid points (both stages meeting there, for
/// interpolation) and return the worst relative excess over the torque and velocity bounds.
fn grid_excess(
    robot: &mut dyn Dynamics,
    sol: &ToppSolution,
    path: &CubicSpline,
    lim: &ToppLimits,
    points: usize,
) -> f64 {
    let n = sol.nv();
    let (mut q, mut dq, mut ddq, mut tau) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut worst = f64::NEG_INFINITY;
    use gendyn_planning::path::Path;
    for i in 0..points {
        path.eval(sol.s[i], &mut q, &mut dq, &mut ddq).unwrap();
        let sd = sol.sd[i];
        let mut stages = vec![i.min(sol.stages() - 1)];
        if sol.discretisation() == Discretisation::Interpolation && i > 0 {
            stages.push(i - 1);
        }
        for st in stages {
            let u = sol.sdd[st];
            let qd: Vec<f64> = dq.iter().map(|d| d * sd).collect();
            let qdd: Vec<f64> = (0..n).map(|j| ddq[j] * sd * sd + dq[j] * u).collect();
            robot.inverse_dynamics(&q, &qd, &qdd, &mut tau).unwrap();
            for j in 0..n {
                worst = worst
                    .max(tau[j].abs() / lim.torque.upper[j] - 1.0)
                    .max(qd[j].abs() / lim.velocity.upper[j] - 1.0);
            }
        }
    }
    worst
}

#[test]
fn replayed_through_inverse_dynamics_the_bounds_hold() {
    let r = reference();
    let mut robot = gendyn_robots::Panda;
    let (mut worst_grid, mut worst_10k) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    for e in r.problems.iter().filter(|e| e.index < 5) {
        let (path, lim) = (e.problem.spline(), e.problem.limits());
        for m in [Method::Reach, Method::Integrate] {
            let sol = solve(
                &mut robot,
                &path,
                &lim,
                &options(m, Discretisation::Interpolation, e.stages),
            )
            .unwrap();
            let g = grid_excess(&mut robot, &sol, &path, &lim, sol.s.len());
            assert!(
                g <= 1e-6,
                "problem {} {} {m:?}: grid excess {g:e}",
                e.index,
                e.variant
            );
            worst_grid = worst_grid.max(g);
            // The 10 kHz output: the same path, s(t) quadratic per stage.
            let traj = sol.resample(&path, 1e4).unwrap();
            assert!((traj.motion.times().last().unwrap() - sol.duration).abs() < 1e-12);
            assert!((traj.s.last().unwrap() - 1.0).abs() < 1e-9, "ends at s = 1");
            let mut tau = vec![0.0; 7];
            for k in 0..traj.motion.len() {
                let (q, qd, qdd) = traj.motion.state(k);
                robot.inverse_dynamics(q, qd, qdd, &mut tau).unwrap();
                for j in 0..7 {
                    let x = (tau[j].abs() / lim.torque.upper[j] - 1.0)
                        .max(qd[j].abs() / lim.velocity.upper[j] - 1.0);
                    worst_10k = worst_10k.max(x);
                    assert!(
                        x <= 1e-3,
                        "problem {} {} {m:?}: t = {}: excess {x:e} at joint {j}",
                        e.index,
                        e.variant,
                        traj.motion.times()[k]
                    );
                }
            }
        }
        // Collocation is exact at the grid points where its stages start, as toppra's (the
        // last point is not bound with the last stage's s̈ there).
        let col = solve(
            &mut robot,
            &path,
            &lim,
            &options(Method::Reach, Discretisation::Collocation, e.stages),
        )
        .unwrap();
        let g = grid_excess(&mut robot, &col, &path, &lim, col.stages());
        assert!(
            g <= 1e-6,
            "problem {} {}: collocation grid excess {g:e}",
            e.index,
            e.variant
        );
    }
    eprintln!("worst excess: grid {worst_grid:e}, 10 kHz {worst_10k:e}");
}

#[test]
fn collocation_is_exact_at_its_own_grid_points() {
    let r = reference();
    let mut robot = gendyn_robots::Panda;
    let e = &r.problems[1];
    let (path, lim) = (e.problem.spline(), e.problem.limits());
    let sol = solve(
        &mut robot,
        &path,
        &lim,
        &options(Method::Reach, Discretisation::Collocation, 1000),
    )
    .unwrap();
    let tau = sol.torques();
    for i in 0..sol.stages() {
        for j in 0..7 {
            assert!(tau[i * 7 + j].abs() <= lim.torque.upper[j] * (1.0 + 1e-6));
        }
    }
    // On this torque-dominated problem some torque is at its bound at most grid points.
    let active = (0..sol.stages())
        .filter(|&i| {
            sol.active_bounds(i)
                .iter()
                .any(|b| matches!(b, gendyn_planning::topp::ActiveBound::Torque { .. }))
        })
        .count();
    assert!(active > 500, "torque active at {active} of 1000 points");
}

/// A 1-DoF prismatic slider along x (gravity along −z does not act on it): the pushed mass
/// of the textbook bang-bang problem.
fn slider(mass: f64, force: f64, velocity: f64) -> ModelDynamics {
    let urdf = format!(
        r#"<robot name="slider"><link name="base"/>
        <link name="cart"><inertial><mass value="{mass}"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
        <joint name="x" type="prismatic"><parent link="base"/><child link="cart"/><axis xyz="1 0 0"/>
        <limit lower="-10" upper="10" effort="{force}" velocity="{velocity}"/></joint></robot>"#
    );
    ModelDynamics::new(Model::from_urdf_str(&urdf, "slider.urdf").unwrap())
}

#[test]
fn a_pushed_mass_takes_the_closed_form_time() {
    // Rest to rest over L with |F| ≤ F_max: T = 2√(L m / F_max); with a speed cap v below
    // the peak speed √(L F/m): T = L/v + v m/F.
    let (m, f, len) = (2.0, 5.0, 3.0);
    let path = StraightPath::new(&[0.0], &[len]).unwrap();
    for (v, expect) in [
        (100.0, 2.0 * (len * m / f).sqrt()),
        (1.5, len / 1.5 + 1.5 * m / f),
    ] {
        let mut robot = slider(m, f, v);
        let lim = ToppLimits::from_robot(&robot).unwrap();
        for method in [Method::Reach, Method::Integrate] {
            for d in [Discretisation::Collocation, Discretisation::Interpolation] {
                let sol = solve(&mut robot, &path, &lim, &options(method, d, 2000)).unwrap();
                assert!(
                    rel(sol.duration, expect) < 2e-3,
                    "{method:?} {d:?} v={v}: {} vs {expect}",
                    sol.duration
                );
            }
        }
    }
}

#[test]
fn the_integration_uses_switching_points_on_torque_limited_problems() {
    let r = reference();
    let mut robot = gendyn_robots::Panda;
    let mut with_switches = 0;
    let mut kinds = std::collections::BTreeMap::new();
    for e in r.problems.iter().filter(|e| e.variant == "vel_x5") {
        let (path, lim) = (e.problem.spline(), e.problem.limits());
        let sol = solve(
            &mut robot,
            &path,
            &lim,
            &options(Method::Integrate, Discretisation::Interpolation, 1000),
        )
        .unwrap();
        let mvc = sol.maximum_velocity_curve();
        // Switching points lie on the stage's MVC, at or below the point's.
        for sw in &sol.switching {
            assert!(
                sw.sd <= mvc[sw.index] * (1.0 + 1e-9),
                "{sw:?} above {}",
                mvc[sw.index]
            );
            assert!((sol.s[sw.index] - sw.s).abs() < 1e-15);
        }
        // The profile never exceeds the MVC.
        for i in 0..sol.s.len() {
            assert!(sol.sd[i] <= mvc[i] * (1.0 + 1e-9) + 1e-12);
        }
        with_switches += usize::from(!sol.switching.is_empty());
        for sw in &sol.switching {
            *kinds.entry(format!("{:?}", sw.kind)).or_insert(0) += 1;
        }
    }
    eprintln!("switching points by kind: {kinds:?}");
    assert!(
        with_switches >= 5,
        "{with_switches} problems used switching points"
    );
}

#[test]
fn infeasible_problems_say_where_and_why() {
    let mut robot = gendyn_robots::Panda;
    let n = 7;
    let q0 = vec![0.0, 0.3, 0.0, -1.5, 0.0, 1.8, 0.7];
    let mut q1 = q0.clone();
    q1[1] = 0.9;
    let path = StraightPath::new(&q0, &q1).unwrap();
    // Torque bounds far below gravity: not even rest is possible.
    let weak = ToppLimits::new(
        n,
        Bounds::symmetric(&[0.1; 7]),
        Bounds::symmetric(&[2.0; 7]),
        None,
    )
    .unwrap();
    let err = solve(&mut robot, &path, &weak, &ToppOptions::default()).unwrap_err();
    match &err {
        ToppError::Infeasible { s, reason } => {
            assert!((0.0..=1.0).contains(s));
            assert!(
                reason.contains("torque bound of joint \"panda_joint"),
                "{reason}"
            );
        }
        e => panic!("{e}"),
    }
    assert!(err.to_string().starts_with("infeasible at s = "));
    // Too fast a start.
    let lim = ToppLimits::from_robot(&robot).unwrap();
    let opts = ToppOptions {
        sd_start: 50.0,
        ..Default::default()
    };
    for method in [Method::Reach, Method::Integrate] {
        let err = solve(&mut robot, &path, &lim, &ToppOptions { method, ..opts }).unwrap_err();
        assert!(err.to_string().contains("start speed"), "{err}");
    }
    // Bad options and limits.
    let bad = ToppOptions {
        stages: 0,
        ..Default::default()
    };
    assert!(matches!(
        solve(&mut robot, &path, &lim, &bad),
        Err(ToppError::Options { name: "stages", .. })
    ));
    let bad = ToppOptions {
        sd_end: f64::NAN,
        ..Default::default()
    };
    assert!(matches!(
        solve(&mut robot, &path, &lim, &bad),
        Err(ToppError::Options { name: "sd_end", .. })
    ));
    assert!(ToppLimits::new(
        n,
        Bounds::symmetric(&[1.0; 6]),
        Bounds::symmetric(&[1.0; 7]),
        None
    )
    .is_err());
    let mut lopsided = Bounds::symmetric(&[1.0; 7]);
    lopsided.lower[2] = 0.5;
    assert!(ToppLimits::new(n, Bounds::symmetric(&[1.0; 7]), lopsided, None).is_err());
    // A path whose dynamics overflow past s = ½ (γ′ ~ 1e200 there): the first grid point
    // where they do is named, whether the table is evaluated per point or in a batch.
    let bend = LineThenBend {
        q0: q0.clone(),
        d: vec![0.1; 7],
        e: vec![1e200; 7],
    };
    match solve(&mut robot, &bend, &lim, &ToppOptions::default()).unwrap_err() {
        ToppError::Infeasible { s, reason } => {
            assert!(s > 0.5 && s < 0.55, "s = {s}");
            assert!(reason.contains("not finite there"), "{reason}");
        }
        e => panic!("{e}"),
    }
    // A path for another robot.
    let short = StraightPath::new(&[0.0; 3], &[1.0; 3]).unwrap();
    assert!(matches!(
        solve(&mut robot, &short, &lim, &ToppOptions::default()),
        Err(ToppError::Dynamics(_))
    ));
}

#[test]
fn degenerate_paths_are_handled_not_nan() {
    let mut robot = gendyn_robots::Panda;
    let lim = ToppLimits::from_robot(&robot).unwrap();
    let q0 = vec![0.0, 0.3, 0.0, -1.5, 0.0, 1.8, 0.7];
    // A path that stands still has nothing to time: an error saying so (it used to report
    // the 1e-6 s that the ṡ cap gives).
    let still = StraightPath::new(&q0, &q0).unwrap();
    for method in [Method::Reach, Method::Integrate] {
        let e = solve(
            &mut robot,
            &still,
            &lim,
            &ToppOptions {
                method,
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(
            matches!(&e, ToppError::Options { name: "path", reason } if reason.contains("does not move")),
            "{e:?}"
        );
    }
    // γ′ = 0 at both ends (clamped spline with zero end slopes), and a waypoint repeated.
    let mut q1 = q0.clone();
    q1[0] = 1.0;
    q1[3] = -1.0;
    let zero = vec![0.0; 7];
    let path = CubicSpline::new(
        &[0.0, 0.4, 0.6, 1.0],
        &[q0.clone(), q1.clone(), q1.clone(), q0.clone()],
        SplineEnd::Clamped {
            start: zero.clone(),
            end: zero,
        },
    )
    .unwrap();
    for method in [Method::Reach, Method::Integrate] {
        let sol = solve(
            &mut robot,
            &path,
            &lim,
            &ToppOptions {
                method,
                ..Default::default()
            },
        )
        .unwrap();
        assert!(sol.duration.is_finite() && sol.duration > 0.1);
        assert!(sol
            .sd
            .iter()
            .chain(&sol.sdd)
            .chain(&sol.t)
            .all(|x| x.is_finite()));
        assert!(grid_excess(&mut robot, &sol, &path, &lim, sol.s.len()) <= 1e-6);
    }
}

/// A user's own path (the `Path` trait): a straight line up to `s = ½`, then bending,
/// `γ = q₀ + d s + e (s − ½)²` for `s ≥ ½` — C¹ with a jump in `γ″`, so the maximum velocity
/// curve drops there: a discontinuity switching point.
struct LineThenBend {
    q0: Vec<f64>,
    d: Vec<f64>,
    e: Vec<f64>,
}

impl gendyn_planning::path::Path for LineThenBend {
    fn dof(&self) -> usize {
        self.q0.len()
    }
    fn domain(&self) -> (f64, f64) {
        (0.0, 1.0)
    }
    fn eval(
        &self,
        s: f64,
        q: &mut [f64],
        dq: &mut [f64],
        ddq: &mut [f64],
    ) -> Result<(), gendyn_planning::path::PathError> {
        let r = (s - 0.5).max(0.0);
        let bend = if s >= 0.5 { 1.0 } else { 0.0 };
        for j in 0..self.q0.len() {
            q[j] = self.q0[j] + self.d[j] * s + self.e[j] * r * r;
            dq[j] = self.d[j] + 2.0 * self.e[j] * r;
            ddq[j] = 2.0 * self.e[j] * bend;
        }
        Ok(())
    }
}

#[test]
fn a_users_path_with_a_curvature_jump() {
    let mut robot = gendyn_robots::Panda;
    let urdf = ToppLimits::from_robot(&robot).unwrap();
    // Velocity limits out of the way: the torques shape the MVC.
    let fast: Vec<f64> = urdf.velocity.upper.iter().map(|v| 50.0 * v).collect();
    let lim = ToppLimits::new(7, urdf.torque, Bounds::symmetric(&fast), None).unwrap();
    let path = LineThenBend {
        q0: vec![0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.5],
        d: vec![0.6, 0.4, -0.5, 0.5, 0.6, -0.3, 0.5],
        e: vec![4.0, 3.0, -3.0, 3.0, 3.0, -2.0, 3.0],
    };
    let reach = solve(&mut robot, &path, &lim, &ToppOptions::default()).unwrap();
    let integ = solve(
        &mut robot,
        &path,
        &lim,
        &ToppOptions {
            method: Method::Integrate,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(
        rel(integ.duration, reach.duration) < 5e-3,
        "{} vs {}",
        integ.duration,
        reach.duration
    );
    // The MVC drops by 40 % across the jump, and the integration switches there.
    let mvc = reach.maximum_velocity_curve();
    assert!(mvc[501] < 0.6 * mvc[499], "{:?}", &mvc[498..503]);
    assert!(
        integ
            .switching
            .iter()
            .any(|p| p.kind == SwitchingKind::Discontinuity && (p.s - 0.5).abs() < 2e-3),
        "{:?}",
        integ.switching
    );
}

#[test]
fn rescaling_the_path_parameter_does_not_change_the_motion() {
    // The same waypoints over s ∈ [0, 1] and over s ∈ [0, 1e9]: the same motion in time (the
    // ṡ cap used to bind on the long domain: 1004 s instead of 2.75 s). And over [0, 1e-6].
    let mut robot = gendyn_robots::Panda;
    let lim = ToppLimits::from_robot(&robot).unwrap();
    let q0 = vec![0.0, 0.3, 0.0, -1.5, 0.0, 1.8, 0.7];
    let q1 = vec![1.0, -0.2, 0.5, -2.0, 0.3, 2.2, 0.1];
    let q2 = vec![-0.5, 0.4, -0.3, -1.2, -0.4, 1.5, 1.2];
    let waypoints = [q0, q1, q2];
    let duration = |scale: f64, robot: &mut gendyn_robots::Panda| {
        let knots: Vec<f64> = [0.0, 0.4, 1.0].iter().map(|s| s * scale).collect();
        let path = CubicSpline::new(&knots, &waypoints, SplineEnd::NotAKnot).unwrap();
        let sol = solve(robot, &path, &lim, &ToppOptions::default()).unwrap();
        assert!(sol.warnings.is_empty(), "{:?}", sol.warnings);
        sol.duration
    };
    let unit = duration(1.0, &mut robot);
    for scale in [1e9, 1e-6] {
        let d = duration(scale, &mut robot);
        assert!(
            (d - unit).abs() <= 1e-6 * unit,
            "knots × {scale}: {d} s vs {unit} s"
        );
    }
}

#[test]
fn a_path_beyond_the_position_limits_is_timed_with_a_warning_naming_the_joint() {
    let mut robot = gendyn_robots::Panda;
    let lim = ToppLimits::from_robot(&robot).unwrap();
    let q0 = vec![0.0, 0.3, 0.0, -1.5, 0.0, 1.8, 0.7];
    let mut q1 = q0.clone();
    q1[0] = 10.0;
    let path = StraightPath::new(&q0, &q1).unwrap();
    let sol = solve(&mut robot, &path, &lim, &ToppOptions::default()).unwrap();
    assert_eq!(sol.warnings.len(), 1, "{:?}", sol.warnings);
    let w = &sol.warnings[0];
    assert!(
        w.contains("joint `panda_joint1`'s position limits [-2.8973, 2.8973]")
            && w.contains(": 10 at s = 1.000000"),
        "{w}"
    );
}

#[test]
fn waypoint_problems_build_the_spline_and_limits_or_name_the_field() {
    use gendyn_planning::path::Path;
    use gendyn_planning::topp::WaypointProblem;
    let robot = gendyn_robots::PANDA.generated;
    let robot = robot();
    let entry = &reference().problems[0];
    let p = &entry.problem;
    let problem = WaypointProblem {
        waypoints: p.waypoints.clone(),
        ss_waypoints: Some(p.ss_waypoints.clone()),
        spline: None,
        velocity_limit: Some(p.velocity_limit.clone()),
        torque_limit: Some(p.torque_limit.clone()),
        acceleration_limit: None,
    };
    let (path, limits) = problem.build(robot.as_ref()).unwrap();
    assert_eq!(limits, p.limits());
    let expected = p.spline();
    let n = robot.nv();
    let (mut a, mut b) = (vec![0.0; 3 * n], vec![0.0; 3 * n]);
    for s in [0.0, 0.13, 0.5, 0.77, 1.0] {
        let (q, rest) = a.split_at_mut(n);
        let (dq, ddq) = rest.split_at_mut(n);
        path.eval(s, q, dq, ddq).unwrap();
        let (q, rest) = b.split_at_mut(n);
        let (dq, ddq) = rest.split_at_mut(n);
        expected.eval(s, q, dq, ddq).unwrap();
        assert_eq!(a, b);
    }
    // Default limits are the URDF's; default knots evenly spaced.
    let defaults = WaypointProblem {
        waypoints: p.waypoints.clone(),
        ..Default::default()
    };
    let (path, limits) = defaults.build(robot.as_ref()).unwrap();
    assert_eq!(limits, ToppLimits::from_robot(robot.as_ref()).unwrap());
    assert_eq!(path.knots(), &[0.0, 0.25, 0.5, 0.75, 1.0]);

    let fails = |edit: &dyn Fn(&mut WaypointProblem), field: &str, words: &str| {
        let mut bad = problem.clone();
        edit(&mut bad);
        let e = bad.build(robot.as_ref()).unwrap_err();
        assert_eq!(e.field, field, "{e}");
        assert!(e.to_string().contains(words), "{e}");
    };
    fails(
        &|b| b.waypoints.truncate(1),
        "waypoints",
        "need at least 2, got 1",
    );
    fails(
        &|b| b.waypoints[2].pop().map(|_| ()).unwrap(),
        "waypoints",
        "[2] has 6 values, the robot has 7 coordinates (panda_joint1",
    );
    fails(
        &|b| b.ss_waypoints = Some(vec![0.0, 1.0]),
        "ss_waypoints",
        "has 2 values for 5 waypoints",
    );
    fails(
        &|b| b.ss_waypoints = Some(vec![0.0, 0.5, 0.4, 0.8, 1.0]),
        "waypoints",
        "increasing",
    );
    fails(
        &|b| b.spline = Some("cubic".into()),
        "spline",
        "`cubic` is not one of not-a-knot",
    );
    fails(
        &|b| b.torque_limit = Some(vec![1.0; 3]),
        "torque_limit",
        "has 3 values for 7 joints",
    );
    fails(
        &|b| b.velocity_limit.as_mut().unwrap()[4] = f64::NAN,
        "velocity_limit",
        "[4] (panda_joint5) is NaN",
    );
    fails(
        &|b| b.acceleration_limit = Some(vec![-1.0; 7]),
        "acceleration_limit",
        "[0] (panda_joint1) is -1",
    );
    let floating = gendyn_robots::SOLO12.generated;
    let e = problem.build(floating().as_ref()).unwrap_err();
    assert!(e.to_string().contains("vector-space robot"), "{e}");
}

#[test]
fn a_path_that_starts_or_ends_where_gravity_beats_the_torques_names_the_joint() {
    use gendyn_planning::topp::WaypointProblem;
    let mut robot = (gendyn_robots::PANDA.generated)();
    let effort: Vec<f64> = (0..7).map(|j| robot.joint_limits(j).effort / 3.0).collect();
    // Held at rest, the shoulder needs 0.80× a third of its effort limit at the first
    // waypoint and 1.18× at the last.
    let mut waypoints = vec![
        vec![0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0],
        vec![0.5, -0.3, 0.2, -1.5, 0.1, 1.2, 0.3],
        vec![1.0, 0.2, -0.2, -2.0, 0.3, 1.8, -0.4],
    ];
    for (end, s) in [("ends", 1.0), ("starts", 0.0)] {
        let (path, limits) = WaypointProblem {
            waypoints: waypoints.clone(),
            torque_limit: Some(effort.clone()),
            ..Default::default()
        }
        .build(robot.as_ref())
        .unwrap();
        match solve(robot.as_mut(), &path, &limits, &ToppOptions::default()) {
            Err(ToppError::Infeasible { s: at, reason }) => {
                assert_eq!(at, s, "{reason}");
                assert!(
                    reason.starts_with(&format!(
                        "the path {end} at rest, but holding the robot at rest there needs"
                    )) && reason.contains("at joint \"panda_joint2\""),
                    "{reason}"
                );
            }
            other => panic!("{end}: expected infeasible, got {other:?}"),
        }
        waypoints.reverse();
    }
}
