//! TOPP for general systems: the LP over `(τ, λ, s̈, ṡ²)` reproduces
//! the fully actuated closed form, and the saturation count of McCarthy & Bobrow's Theorem 4
//! (`L = p + m + 1 − n` actuators or internal forces at a bound on the bang-bang arcs) holds
//! on a free 6-DoF arm (L = 1), an over-actuated Panda (L = 2) and a robot whose coupled
//! joints exchange an internal force (L = 2); replayed, the torques and forces respect their
//! bounds and balance the dynamics.

#![allow(clippy::needless_range_loop)]

use gendyn_core::Dynamics;
use gendyn_planning::path::{CubicSpline, Path, SplineEnd, StraightPath};
use gendyn_planning::topp::{
    solve, solve_general, Actuation, Arc, Bounds, Discretisation, GeneralSystem, InternalForces,
    LimitsError, Method, ToppError, ToppLimits, ToppOptions, ToppSolution,
};
use gendyn_tests::TestRng;

fn spline(rng: &mut TestRng, robot: &dyn Dynamics) -> CubicSpline {
    let n = robot.nv();
    let way: Vec<Vec<f64>> = (0..5)
        .map(|_| {
            (0..n)
                .map(|j| {
                    let l = robot.joint_limits(j);
                    let (lo, hi) = if l.lower.is_finite() {
                        (l.lower, l.upper)
                    } else {
                        (-3.0, 3.0)
                    };
                    lo + (hi - lo) * rng.range(0.1, 0.9)
                })
                .collect()
        })
        .collect();
    CubicSpline::new(&[0.0, 0.25, 0.5, 0.75, 1.0], &way, SplineEnd::NotAKnot).unwrap()
}

fn options(method: Method, d: Discretisation, stages: usize) -> ToppOptions {
    ToppOptions {
        stages,
        method,
        discretisation: d,
        refinement: None,
        ..Default::default()
    }
}

/// Torque (and force) limits only, as Theorem 4 is stated: velocity bounds far away.
fn torque_only(robot: &dyn Dynamics) -> ToppLimits {
    let urdf = ToppLimits::from_robot(robot).unwrap();
    let far: Vec<f64> = urdf.velocity.upper.iter().map(|v| 1e3 * v).collect();
    ToppLimits::new(robot.nv(), urdf.torque, Bounds::symmetric(&far), None).unwrap()
}

/// Solve by the closed form and by the general LP (`B = I`, no forces); their durations
/// must agree to 1e-9.
fn closed_form_and_lp(
    robot: &mut dyn Dynamics,
    path: &CubicSpline,
    lim: &ToppLimits,
    o: &ToppOptions,
    what: &str,
) -> (ToppSolution, ToppSolution) {
    let closed = solve(robot, path, lim, o).unwrap();
    let lp = solve_general(robot, path, &mut GeneralSystem::fully_actuated(), lim, o).unwrap();
    let rel = (lp.duration - closed.duration).abs() / closed.duration;
    assert!(
        rel <= 1e-9,
        "{what}: LP {} vs closed form {} ({rel:e})",
        lp.duration,
        closed.duration
    );
    (closed, lp)
}

#[test]
fn the_general_lp_gives_the_closed_form_durations() {
    let mut rng = TestRng::new(808);
    let mut robot = gendyn_robots::Panda;
    let urdf = ToppLimits::from_robot(&robot).unwrap();
    let fast: Vec<f64> = urdf.velocity.upper.iter().map(|v| 5.0 * v).collect();
    let lim = ToppLimits::new(7, urdf.torque.clone(), Bounds::symmetric(&fast), None).unwrap();
    for (k, (method, d)) in [
        (Method::Reach, Discretisation::Interpolation),
        (Method::Reach, Discretisation::Collocation),
        (Method::Integrate, Discretisation::Interpolation),
    ]
    .into_iter()
    .enumerate()
    {
        let path = spline(&mut rng, &robot);
        let o = options(method, d, 300);
        let (closed, lp) = closed_form_and_lp(
            &mut robot,
            &path,
            &lim,
            &o,
            &format!("case {k} {method:?} {d:?}"),
        );
        let worst = lp
            .sd
            .iter()
            .zip(&closed.sd)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst <= 1e-8, "case {k}: ṡ differs by {worst:e}");
    }
    // Torque bounds only, no velocity bound at all (ṡ² starts at X_MAX in every stage):
    // the closed form keeps every digit (it once lost 1e-4 to cancellation here).
    let mut ur5 = gendyn_robots::Ur5;
    let lim = ToppLimits::from_robot(&ur5).unwrap().forces_only();
    for d in [Discretisation::Collocation, Discretisation::Interpolation] {
        let path = spline(&mut rng, &ur5);
        let o = options(Method::Reach, d, 300);
        closed_form_and_lp(&mut ur5, &path, &lim, &o, &format!("ur5 {d:?} torque only"));
    }
}

/// Solve a general system by reachability on a collocation grid of `stages` stages.
fn solve_reach(
    robot: &mut dyn Dynamics,
    path: &dyn Path,
    system: &mut GeneralSystem<'_>,
    lim: &ToppLimits,
    stages: usize,
) -> ToppSolution {
    let o = options(Method::Reach, Discretisation::Collocation, stages);
    solve_general(robot, path, system, lim, &o).unwrap()
}

/// Check Theorem 4 at every grid point of a torque-limited solution: on the bang-bang arcs
/// (the profile's s̈ at the LP's max or min) at least L bounds are saturated. Returns the
/// minimum count there and how many points were on such arcs (and print them).
fn check_theorem(sol: &ToppSolution, what: &str) -> (usize, usize) {
    let l = sol.theorem_bound();
    let (mut min_count, mut on_arcs) = (usize::MAX, 0);
    for i in 0..sol.s.len() {
        let sat = sol
            .saturation(i, 1e-9)
            .unwrap_or_else(|| panic!("{what}: no LP solution at {i}"));
        // The vertex respects the bounds.
        let lim = sol.limits();
        for (j, t) in sat.tau.iter().enumerate() {
            assert!(
                *t >= lim.torque.lower[j] * (1.0 + 1e-6) - 1e-9
                    && *t <= lim.torque.upper[j] * (1.0 + 1e-6) + 1e-9
            );
        }
        if sat.arc != Arc::Interior {
            on_arcs += 1;
            min_count = min_count.min(sat.count());
            assert!(
                sat.count() as i64 >= l,
                "{what}: point {i} ({:?}): {} saturated < L = {l}",
                sat.arc,
                sat.count()
            );
        }
    }
    eprintln!(
        "{what}: L = {l}, min saturated on arcs {min_count}, {on_arcs} points on arcs, T = {}",
        sol.duration
    );
    (min_count, on_arcs)
}

#[test]
fn theorem_4_on_a_free_six_dof_arm() {
    let mut rng = TestRng::new(809);
    let mut robot = gendyn_robots::Ur5;
    let lim = torque_only(&robot);
    let path = spline(&mut rng, &robot);
    let mut system = GeneralSystem::fully_actuated();
    let sol = solve_reach(&mut robot, &path, &mut system, &lim, 300);
    assert_eq!(sol.theorem_bound(), 1);
    let (_, on_arcs) = check_theorem(&sol, "ur5");
    assert!(on_arcs > 250, "{on_arcs} of 301 points on bang-bang arcs");
}

#[test]
fn theorem_4_on_an_over_actuated_arm() {
    // Panda with an eighth actuator driving joints 2 and 4 together (a tendon): p = 8, L = 2.
    let mut rng = TestRng::new(810);
    let mut robot = gendyn_robots::Panda;
    let urdf = ToppLimits::from_robot(&robot).unwrap();
    let mut torque = urdf.torque.clone();
    torque.lower.push(-20.0);
    torque.upper.push(20.0);
    let far: Vec<f64> = urdf.velocity.upper.iter().map(|v| 1e3 * v).collect();
    let lim = ToppLimits::general(7, torque, None, Bounds::symmetric(&far), None).unwrap();
    let matrix = |_q: &[f64], b: &mut [f64]| {
        b.fill(0.0);
        for j in 0..7 {
            b[j + 7 * j] = 1.0;
        }
        b[1 + 7 * 7] = 1.0;
        b[3 + 7 * 7] = 0.5;
    };
    let mut system = GeneralSystem {
        actuation: Actuation::Matrix {
            actuators: 8,
            matrix: &matrix,
        },
        internal: None,
    };
    let path = spline(&mut rng, &robot);
    let o = options(Method::Reach, Discretisation::Collocation, 300);
    let sol = solve_general(&mut robot, &path, &mut system, &lim, &o).unwrap();
    assert_eq!(sol.theorem_bound(), 2);
    check_theorem(&sol, "panda + tendon");
    // The extra actuator makes the robot faster than the Panda alone.
    let alone = solve(
        &mut robot,
        &path,
        &ToppLimits::new(7, urdf.torque, Bounds::symmetric(&far), None).unwrap(),
        &o,
    )
    .unwrap();
    assert!(
        sol.duration < alone.duration,
        "{} vs {}",
        sol.duration,
        alone.duration
    );
    // Replay: B τ = M q̈ + h at the grid points, τ within bounds.
    let mut tau_j = vec![0.0; 7];
    let (mut q, mut dq, mut ddq) = (vec![0.0; 7], vec![0.0; 7], vec![0.0; 7]);
    for i in (0..sol.s.len()).step_by(7) {
        let sat = sol.saturation(i, 1e-9).unwrap();
        path.eval(sol.s[i], &mut q, &mut dq, &mut ddq).unwrap();
        let (sd, u) = (sol.sd[i], sol.sdd[i.min(sol.stages() - 1)]);
        let qd: Vec<f64> = dq.iter().map(|d| d * sd).collect();
        let qdd: Vec<f64> = (0..7).map(|j| ddq[j] * sd * sd + dq[j] * u).collect();
        robot.inverse_dynamics(&q, &qd, &qdd, &mut tau_j).unwrap();
        let mut b = vec![0.0; 56];
        matrix(&q, &mut b);
        for j in 0..7 {
            let bt: f64 = (0..8).map(|l| b[j + 7 * l] * sat.tau[l]).sum();
            assert!(
                (bt - tau_j[j]).abs() <= 1e-7 * (1.0 + tau_j[j].abs()),
                "point {i} joint {j}: Bτ {bt} vs RNEA {}",
                tau_j[j]
            );
        }
    }
}

#[test]
fn theorem_4_with_an_internal_force() {
    // Testbot's mimic row couples finger to zeta_aux (finger = 0.01 zeta + 0.02); its force λ
    // is bounded. A straight path in joint space that satisfies the row stays on it.
    let mut robot = gendyn_robots::Testbot;
    let mut con = gendyn_robots::generated_constraint("testbot", "mimic").unwrap();
    let q0 = vec![-0.2, -0.5, -1.0, 0.0, 0.0];
    let q1 = vec![0.3, 1.0, 1.2, 2.0, 0.0];
    let (mut a, mut b) = (q0.clone(), q1.clone());
    a[4] = 0.01 * a[1] + 0.02;
    b[4] = 0.01 * b[1] + 0.02;
    let path = StraightPath::new(&a, &b).unwrap();
    let urdf = ToppLimits::from_robot(&robot).unwrap();
    let far: Vec<f64> = urdf.velocity.upper.iter().map(|v| 1e3 * v).collect();
    let lim = ToppLimits::general(
        5,
        urdf.torque,
        Some(Bounds::symmetric(&[5.0])),
        Bounds::symmetric(&far),
        None,
    )
    .unwrap();
    let mut system = GeneralSystem::with_forces(con.as_mut(), &[]);
    let sol = solve_reach(&mut robot, &path, &mut system, &lim, 300);
    assert_eq!(
        (sol.actuators(), sol.internal_forces(), sol.theorem_bound()),
        (5, 1, 2)
    );
    let (_, on_arcs) = check_theorem(&sol, "testbot mimic");
    assert!(on_arcs > 200, "{on_arcs}");
    // Integration and reachability agree on the general system too.
    let mut system = GeneralSystem::with_forces(con.as_mut(), &[]);
    let integ = solve_general(
        &mut robot,
        &path,
        &mut system,
        &lim,
        &options(Method::Integrate, Discretisation::Collocation, 300),
    )
    .unwrap();
    assert!(
        (integ.duration - sol.duration).abs() < 5e-3 * sol.duration,
        "{} vs {}",
        integ.duration,
        sol.duration
    );
}

#[test]
fn general_limits_are_checked() {
    let mut robot = gendyn_robots::Panda;
    let path = StraightPath::new(&[0.0; 7], &[0.5; 7]).unwrap();
    let lim = ToppLimits::from_robot(&robot).unwrap();
    let matrix = |_q: &[f64], b: &mut [f64]| b.fill(0.0);
    let mut system = GeneralSystem {
        actuation: Actuation::Matrix {
            actuators: 8,
            matrix: &matrix,
        },
        internal: None,
    };
    let err = solve_general(
        &mut robot,
        &path,
        &mut system,
        &lim,
        &ToppOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(
            &err,
            ToppError::Limits(LimitsError::Count {
                quantity: "actuator torque",
                lower: 7,
                upper: 7,
                expected: 8
            })
        ),
        "{err}"
    );
    assert!(
        err.to_string()
            .contains("actuator torque bounds: 7 lower and 7 upper values for 8"),
        "{err}"
    );
    // No actuation at all: infeasible, with where.
    let mut torque = lim.torque.clone();
    torque.lower.push(-1.0);
    torque.upper.push(1.0);
    let lim8 = ToppLimits::general(7, torque, None, lim.velocity.clone(), None).unwrap();
    let err = solve_general(
        &mut robot,
        &path,
        &mut system,
        &lim8,
        &options(Method::Reach, Discretisation::Collocation, 50),
    )
    .unwrap_err();
    assert!(err.to_string().starts_with("infeasible at s = "), "{err}");
}

/// The shipped `ur5-plane` example: the UR5 keeping planar contact with a table (three
/// rows: tool height, two tilts), its path given by pan, elbow and wrist 3 (coordinate
/// partitioning).
fn ur5_plane() -> gendyn_robots::topp_examples::ToppExample {
    gendyn_robots::topp_examples::topp_example("ur5-plane")
        .unwrap()
        .unwrap()
}

#[test]
fn a_path_on_the_constraint_manifold_has_exact_derivatives() {
    let ex = ur5_plane();
    let (path, height) = (ex.path, ex.params[0]);
    let mut con = gendyn_robots::generated_constraint("ur5", "planar_contact").unwrap();
    let mut buf = gendyn_core::ConstraintBuffers::new(con.as_ref());
    let (mut q, mut dq, mut ddq) = (vec![0.0; 6], vec![0.0; 6], vec![0.0; 6]);
    let (mut qp, mut dqp, mut ddqp) = (vec![0.0; 6], vec![0.0; 6], vec![0.0; 6]);
    let (mut qm, mut dqm, mut ddqm) = (vec![0.0; 6], vec![0.0; 6], vec![0.0; 6]);
    let e = 1e-5;
    for k in 1..20 {
        let s = k as f64 / 20.0;
        path.eval(s, &mut q, &mut dq, &mut ddq).unwrap();
        let params = [height];
        let state = gendyn_core::ConstraintState::new(&q, &dq, 0.0, &params);
        con.evaluate(&state, &mut buf.terms()).unwrap();
        assert!(buf.phi.iter().all(|p| p.abs() < 1e-12), "Φ = {:?}", buf.phi);
        // A γ′ = 0: the path's velocity is tangent to the manifold.
        for r in 0..3 {
            let v: f64 = (0..6).map(|j| buf.a[r + 3 * j] * dq[j]).sum();
            assert!(v.abs() < 1e-10, "row {r}: A γ′ = {v}");
        }
        // γ′ and γ″ against central differences of γ and γ′ (independent of the formulas).
        path.eval(s + e, &mut qp, &mut dqp, &mut ddqp).unwrap();
        path.eval(s - e, &mut qm, &mut dqm, &mut ddqm).unwrap();
        for j in 0..6 {
            let fd1 = (qp[j] - qm[j]) / (2.0 * e);
            let fd2 = (dqp[j] - dqm[j]) / (2.0 * e);
            assert!(
                (fd1 - dq[j]).abs() < 1e-7 * (1.0 + dq[j].abs()),
                "γ′[{j}] {} vs {fd1}",
                dq[j]
            );
            assert!(
                (fd2 - ddq[j]).abs() < 1e-5 * (1.0 + ddq[j].abs()),
                "γ″[{j}] {} vs {fd2}",
                ddq[j]
            );
        }
    }
}

#[test]
fn theorem_4_on_the_ur5_in_planar_contact() {
    // n = 6, p = 6, m = 3 (normal force λ_n ≥ 0 and two contact moments): d = 3, L = 4.
    let ex = ur5_plane();
    let (path, height) = (ex.path, ex.params[0]);
    let mut robot = gendyn_robots::Ur5;
    let mut con = ex.constraint;
    // Torque and force bounds only (Theorem 4's setting).
    let lim = ex.limits.forces_only();
    let params = [height];
    let mut system = GeneralSystem::with_forces(con.as_mut(), &params);
    let sol = solve_reach(&mut robot, &path, &mut system, &lim, 300);
    assert_eq!(sol.theorem_bound(), 4);
    let (_, on_arcs) = check_theorem(&sol, "ur5 plane");
    assert!(on_arcs > 200, "{on_arcs}");
    // Replay through the constrained inverse dynamics: M q̈ + h = τ + Aᵀ λ, bounds held.
    let mut con = gendyn_robots::generated_constraint("ur5", "planar_contact").unwrap();
    replay_constrained(&sol, &mut robot, &path, con.as_mut(), &params);
}

/// Replay a solution with internal forces at its grid points: `M q̈ + h = B τ + Aᵀ λ`
/// (`B = I`) by RNEA and the constraint's `A` at the replayed state, and `τ`, `λ` within
/// their bounds to 1e-6 relative.
fn replay_constrained(
    sol: &ToppSolution,
    robot: &mut dyn Dynamics,
    path: &dyn Path,
    con: &mut dyn gendyn_core::Constraint,
    params: &[f64],
) {
    let (n, m) = (sol.nv(), sol.internal_forces());
    let lim = sol.limits();
    let forces = lim.internal.as_ref().expect("internal-force bounds");
    let mut buf = gendyn_core::ConstraintBuffers::new(con);
    let (mut q, mut dq, mut ddq, mut rnea) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let within = |v: f64, lo: f64, hi: f64| {
        v >= lo - 1e-6 * lo.abs().max(1.0) && v <= hi + 1e-6 * hi.abs().max(1.0)
    };
    for i in 0..sol.stages() {
        let sat = sol.saturation(i, 1e-9).unwrap();
        for k in 0..m {
            assert!(
                within(sat.lambda[k], forces.lower[k], forces.upper[k]),
                "point {i}: λ[{k}] = {}",
                sat.lambda[k]
            );
        }
        path.eval(sol.s[i], &mut q, &mut dq, &mut ddq).unwrap();
        let (sd, u) = (sol.sd[i], sol.sdd[i]);
        let qd: Vec<f64> = dq.iter().map(|d| d * sd).collect();
        let qdd: Vec<f64> = (0..n).map(|j| ddq[j] * sd * sd + dq[j] * u).collect();
        robot.inverse_dynamics(&q, &qd, &qdd, &mut rnea).unwrap();
        let state = gendyn_core::ConstraintState::new(&q, &qd, 0.0, params);
        con.evaluate(&state, &mut buf.terms()).unwrap();
        for j in 0..n {
            let force = sat.tau[j]
                + (0..m)
                    .map(|r| buf.a[r + m * j] * sat.lambda[r])
                    .sum::<f64>();
            assert!(
                (force - rnea[j]).abs() <= 1e-6 * (1.0 + rnea[j].abs()),
                "point {i} joint {j}: τ + Aᵀλ = {force}, RNEA {}",
                rnea[j]
            );
            assert!(
                within(sat.tau[j], lim.torque.lower[j], lim.torque.upper[j]),
                "point {i}: τ[{j}] = {}",
                sat.tau[j]
            );
        }
    }
}

#[test]
fn theorem_4_on_two_arms_holding_one_workpiece() {
    // n = p = 14, m = 6 grasp rows, d = 8: L = 7.
    let ex = gendyn_robots::topp_examples::topp_example("dual-arm")
        .unwrap()
        .unwrap();
    let (mut robot, path, mut con) = (ex.robot, ex.path, ex.constraint);
    let lim = ex.limits.forces_only();
    let mut system = GeneralSystem::with_forces(con.as_mut(), &ex.params);
    let sol = solve_reach(robot.as_mut(), &path, &mut system, &lim, 200);
    assert_eq!(sol.theorem_bound(), 7);
    let (_, on_arcs) = check_theorem(&sol, "dual arm");
    let mut checker = gendyn_robots::DualPandaGrasp;
    replay_constrained(&sol, robot.as_mut(), &path, &mut checker, &ex.params);
    assert!(on_arcs > 150, "{on_arcs}");
}

#[test]
fn kutzbach_grubler_gives_the_seeds_counts() {
    use gendyn_planning::topp::{kutzbach_grubler, saturation_bound};
    // A 6-DoF arm: ground + 6 links, 6 revolute joints: d = 6, L = 6 + 0 + 1 − 6 = 1.
    let d = kutzbach_grubler(7, &[1; 6], false);
    assert_eq!((d, saturation_bound(6, 0, d)), (6, 1));
    // Keeping the end-effector on a plane: a planar joint (3 freedoms) closes the loop.
    let d = kutzbach_grubler(7, &[1, 1, 1, 1, 1, 1, 3], false);
    assert_eq!((d, saturation_bound(6, 0, d)), (3, 4));
    // …plus a nonholonomic (rolling without slip) row: one more.
    assert_eq!(saturation_bound(6, 1, d), 5);
    // Two 7-DoF arms rigidly holding one workpiece: ground + 14 links + workpiece, 14
    // revolute joints and two rigid grasps: d = 8, L = 7.
    let mut joints = vec![1; 14];
    joints.extend([0, 0]);
    let d = kutzbach_grubler(16, &joints, false);
    assert_eq!((d, saturation_bound(14, 0, d)), (8, 7));
    // Planar four-bar: 4 bodies, 4 revolute joints: d = 1.
    assert_eq!(kutzbach_grubler(4, &[1; 4], true), 1);
    // They agree with the solver's L = p + m + 1 − n on the shipped examples.
    for (name, l) in [("ur5-plane", 4), ("dual-arm", 7)] {
        let ex = gendyn_robots::topp_examples::topp_example(name)
            .unwrap()
            .unwrap();
        let (n, p, m) = (
            ex.robot.nv(),
            ex.limits.torque.lower.len(),
            ex.constraint.rows(),
        );
        assert_eq!(p as i64 + m as i64 + 1 - n as i64, l, "{name}");
    }
}

#[test]
fn the_generated_two_arm_robot_and_grasp_match_the_generic_path() {
    use gendyn_codegen::{ConstraintSet, Interpreted};
    use gendyn_core::Constraint;
    let model = gendyn_core::Model::from_urdf_str(
        gendyn_robots::topp_examples::DUAL_PANDA_URDF,
        "dual_panda.urdf",
    )
    .unwrap();
    let set = ConstraintSet::from_text(
        &model,
        "grasp",
        gendyn_robots::constraint_sets::DUAL_PANDA_GRASP.expression,
    )
    .unwrap();
    let (mut interpreted, mut generated) = (Interpreted::new(&set), gendyn_robots::DualPandaGrasp);
    let mut generic = gendyn_core::ModelDynamics::new(model);
    let mut robot = gendyn_robots::DualPanda;
    let mut rng = TestRng::new(811);
    let params = rng.vector(6, 0.5);
    let (mut bi, mut bg) = (
        gendyn_core::ConstraintBuffers::new(&interpreted),
        gendyn_core::ConstraintBuffers::new(&generated),
    );
    for _ in 0..10 {
        let (q, qd, qdd) = (
            rng.vector(14, 1.5),
            rng.vector(14, 1.0),
            rng.vector(14, 1.0),
        );
        let st = gendyn_core::ConstraintState::new(&q, &qd, 0.0, &params);
        interpreted.evaluate(&st, &mut bi.terms()).unwrap();
        generated.evaluate(&st, &mut bg.terms()).unwrap();
        assert!(
            gendyn_tests::deviation(&bg.a, &bi.a) < 1e-12
                && gendyn_tests::deviation(&bg.b, &bi.b) < 1e-12
        );
        assert!(gendyn_tests::deviation(&bg.phi, &bi.phi) < 1e-12);
        let (mut t1, mut t2) = (vec![0.0; 14], vec![0.0; 14]);
        robot.inverse_dynamics(&q, &qd, &qdd, &mut t1).unwrap();
        generic.inverse_dynamics(&q, &qd, &qdd, &mut t2).unwrap();
        assert!(gendyn_tests::deviation(&t1, &t2) < 1e-10);
    }
}

#[test]
fn an_under_actuated_joint_driven_through_its_constraint_force() {
    // Testbot's finger without a motor (p = 4 for n = 5): the mimic row's force moves it.
    // L = 4 + 1 + 1 − 5 = 1.
    let mut robot = gendyn_robots::Testbot;
    let mut con = gendyn_robots::generated_constraint("testbot", "mimic").unwrap();
    let (mut a, mut b) = (
        vec![-0.2, -0.5, -1.0, 0.0, 0.0],
        vec![0.3, 1.0, 1.2, 2.0, 0.0],
    );
    a[4] = 0.01 * a[1] + 0.02;
    b[4] = 0.01 * b[1] + 0.02;
    let path = StraightPath::new(&a, &b).unwrap();
    let urdf = ToppLimits::from_robot(&robot).unwrap();
    let torque = Bounds {
        lower: urdf.torque.lower[..4].to_vec(),
        upper: urdf.torque.upper[..4].to_vec(),
    };
    let lim = ToppLimits::general(
        5,
        torque,
        Some(Bounds::symmetric(&[5.0])),
        Bounds::symmetric(&[f64::INFINITY; 5]),
        None,
    )
    .unwrap();
    let matrix = |_q: &[f64], b: &mut [f64]| {
        b.fill(0.0);
        for j in 0..4 {
            b[j + 5 * j] = 1.0;
        }
    };
    let mut system = GeneralSystem {
        actuation: Actuation::Matrix {
            actuators: 4,
            matrix: &matrix,
        },
        internal: Some(InternalForces {
            constraint: con.as_mut(),
            params: &[],
        }),
    };
    let sol = solve_reach(&mut robot, &path, &mut system, &lim, 200);
    assert_eq!((sol.actuators(), sol.theorem_bound()), (4, 1));
    let (min_count, on_arcs) = check_theorem(&sol, "testbot, finger unactuated");
    assert!(on_arcs > 150 && min_count >= 1, "{on_arcs} {min_count}");
    // Replay: the finger's row balances with the constraint force alone (B has no column
    // for it), the others with τ + Aᵀλ.
    let (mut q, mut dq, mut ddq, mut rnea) =
        (vec![0.0; 5], vec![0.0; 5], vec![0.0; 5], vec![0.0; 5]);
    let mut buf = gendyn_core::ConstraintBuffers::new(con.as_ref());
    for i in (0..sol.stages()).step_by(7) {
        let sat = sol.saturation(i, 1e-9).unwrap();
        assert_eq!(sat.tau.len(), 4);
        path.eval(sol.s[i], &mut q, &mut dq, &mut ddq).unwrap();
        let (sd, u) = (sol.sd[i], sol.sdd[i]);
        let qd: Vec<f64> = dq.iter().map(|d| d * sd).collect();
        let qdd: Vec<f64> = (0..5).map(|j| ddq[j] * sd * sd + dq[j] * u).collect();
        robot.inverse_dynamics(&q, &qd, &qdd, &mut rnea).unwrap();
        let state = gendyn_core::ConstraintState::new(&q, &qd, 0.0, &[]);
        con.evaluate(&state, &mut buf.terms()).unwrap();
        for j in 0..5 {
            let force = sat.tau.get(j).copied().unwrap_or(0.0) + buf.a[j] * sat.lambda[0];
            assert!(
                (force - rnea[j]).abs() <= 1e-6 * (1.0 + rnea[j].abs()),
                "point {i} joint {j}: {force} vs {}",
                rnea[j]
            );
        }
    }
}
