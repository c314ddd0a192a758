//! Time-optimal motion in contact (docs/theory.md §5, "In contact"): Solo-12 moving its base
//! over four fixed feet (`gendyn topp --robot solo12-base`). The path keeps the feet put
//! and has exact derivatives; Theorem 4 (`L = p + m + 1 − n = 7`, active cone faces counted)
//! holds at every grid point on the bang-bang arcs; replayed through the generic model's
//! inverse dynamics, `M q̈ + h = B τ + A_cᵀ λ` with `τ` within its limits and `λ` inside the
//! friction pyramids at every grid point (1e-6), and resampled at 10 kHz the motion stays
//! realisable within 1e-3; the LP in face coordinates answers as the plain one.

#![allow(clippy::needless_range_loop)]

use gendyn_core::nalgebra::{Matrix3, UnitQuaternion, Vector3};
use gendyn_core::{Constraint, ConstraintBuffers, ConstraintState, Dynamics, ModelDynamics};
use gendyn_planning::path::{CubicSpline, FreeFlyerPath, Path, SplineEnd, StraightPath};
use gendyn_planning::topp::{
    bound_violation, solve, solve_general, Actuation, Arc, Bounds, ForceInequalities,
    GeneralSystem, InternalForces, ToppError, ToppLimits, ToppOptions, ToppSolution,
};
use gendyn_robots::topp_examples::{topp_example, ToppExample};

fn example() -> ToppExample {
    topp_example("solo12-base").unwrap().unwrap()
}

fn solo_model() -> gendyn_core::Model {
    gendyn_robots::by_name("solo12").unwrap().model().unwrap()
}

fn standing() -> Vec<f64> {
    gendyn_robots::by_name("solo12")
        .unwrap()
        .named_configuration("standing")
        .unwrap()
}

fn rotation(q: &[f64]) -> Matrix3<f64> {
    let quat = UnitQuaternion::from_quaternion(gendyn_core::nalgebra::Quaternion::new(
        q[6], q[3], q[4], q[5],
    ));
    *quat.to_rotation_matrix().matrix()
}

fn skew(w: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

/// Central differences of a path at `s` against its `γ′`, `γ″`: the joint entries
/// directly, the free-flyer's (entries 0..7 of `q`, 0..6 of `v`) through the world-frame
/// kinematics `p′ = R v_b`, `R′ = R [ω_b]×`. Returns the largest error.
fn derivative_error(path: &dyn Path, s: f64, h: f64) -> f64 {
    let (nq, nv) = (path.nq(), path.dof());
    let eval = |s: f64| {
        let (mut q, mut dq, mut ddq) = (vec![0.0; nq], vec![0.0; nv], vec![0.0; nv]);
        path.eval(s, &mut q, &mut dq, &mut ddq).unwrap();
        (q, dq, ddq)
    };
    let (q, dq, ddq) = eval(s);
    let (qp, dqp, _) = eval(s + h);
    let (qm, dqm, _) = eval(s - h);
    let mut err = 0.0f64;
    let r = rotation(&q);
    let p_rate =
        (Vector3::from_column_slice(&qp[..3]) - Vector3::from_column_slice(&qm[..3])) / (2.0 * h);
    err = err.max((p_rate - r * Vector3::from_column_slice(&dq[..3])).amax());
    let r_rate = (rotation(&qp) - rotation(&qm)) / (2.0 * h);
    err = err.max((r_rate - r * skew(&Vector3::from_column_slice(&dq[3..6]))).amax());
    for j in 0..nv {
        err = err.max(((dqp[j] - dqm[j]) / (2.0 * h) - ddq[j]).abs());
    }
    for j in 6..nv {
        err = err.max(((qp[j + 1] - qm[j + 1]) / (2.0 * h) - dq[j]).abs());
    }
    err
}

#[test]
fn a_free_flyer_path_has_the_body_velocity_and_its_derivative() {
    // A pose path that turns about all three axes while it moves.
    let pose = CubicSpline::new(
        &[0.0, 0.5, 1.0],
        &[
            vec![0.0, 0.0, 0.3, 0.0, 0.0, 0.0],
            vec![0.1, -0.05, 0.25, 0.2, -0.3, 0.5],
            vec![0.3, 0.1, 0.2, -0.1, 0.4, 1.2],
        ],
        SplineEnd::NotAKnot,
    )
    .unwrap();
    let path = FreeFlyerPath::new(pose).unwrap();
    assert_eq!((path.nq(), path.dof()), (7, 6));
    for s in [0.1, 0.37, 0.5, 0.81] {
        let e = derivative_error(&path, s, 1e-5);
        assert!(e < 1e-7, "s = {s}: derivative error {e}");
    }
    // Not a 6-coordinate pose path: an error naming the coordinates.
    let short = StraightPath::new(&[0.0; 3], &[1.0; 3]).unwrap();
    let e = FreeFlyerPath::new(short).err().unwrap().to_string();
    assert!(e.contains("x, y, z, roll, pitch, yaw"), "{e}");
}

#[test]
fn the_base_path_keeps_the_feet_put_with_exact_derivatives() {
    let ex = example();
    let model = solo_model();
    let mut generic = ModelDynamics::new(model.clone());
    let q0 = standing();
    let feet = gendyn_robots::contact_examples::SOLO12_FEET;
    let anchors: Vec<Vector3<f64>> = feet
        .iter()
        .map(|f| generic.link_placement(&q0, f).unwrap().translation())
        .collect();
    let (mut q, mut dq, mut ddq) = (vec![0.0; 19], vec![0.0; 18], vec![0.0; 18]);
    for k in 0..=10 {
        let s = k as f64 / 10.0;
        ex.path.eval(s, &mut q, &mut dq, &mut ddq).unwrap();
        // The base on the straight segment, level.
        let forward = gendyn_robots::topp_examples::SOLO12_BASE_FORWARD;
        let down = gendyn_robots::topp_examples::SOLO12_BASE_DOWN;
        assert!((q[0] - (q0[0] + s * forward)).abs() < 1e-12);
        assert!((q[2] - (q0[2] - s * down)).abs() < 1e-12);
        assert!((rotation(&q) - Matrix3::identity()).amax() < 1e-12);
        // Every foot where it started.
        for (f, a) in feet.iter().zip(&anchors) {
            let p = generic.link_placement(&q, f).unwrap().translation();
            assert!(
                (p - a).amax() < 1e-10,
                "s = {s}: {f} moved {}",
                (p - a).amax()
            );
        }
        if (1..10).contains(&k) {
            let e = derivative_error(ex.path.as_ref(), s, 1e-5);
            assert!(e < 1e-6, "s = {s}: derivative error {e}");
        }
    }
}

/// Solo's twelve motors (`B`, the base rows zero) and its feet's forces.
fn motors_and_feet<'a>(b: &'a [f64], feet: &'a mut dyn Constraint) -> GeneralSystem<'a> {
    GeneralSystem {
        actuation: Actuation::Constant {
            actuators: 12,
            matrix: b,
        },
        internal: Some(InternalForces {
            constraint: feet,
            params: &[],
        }),
    }
}

fn solve_example(ex: &mut ToppExample, limits: &ToppLimits, stages: usize) -> ToppSolution {
    let b = ex.actuation.clone().unwrap();
    let mut system = motors_and_feet(&b, ex.constraint.as_mut());
    let options = ToppOptions {
        stages,
        ..Default::default()
    };
    solve_general(
        ex.robot.as_mut(),
        ex.path.as_ref(),
        &mut system,
        limits,
        &options,
    )
    .unwrap()
}

#[test]
fn theorem_4_and_the_replay_of_solo_moving_its_base_over_fixed_feet() {
    let mut ex = example();
    let limits = ex.limits.clone();
    let sol = solve_example(&mut ex, &limits, 400);
    // n = 18, p = 12 motors, m = 12 foot-force components: L = 7.
    assert_eq!(sol.theorem_bound(), 7);
    assert!(sol.duration > 0.1 && sol.duration < 1.0, "{}", sol.duration);
    let mut generic = ModelDynamics::new(solo_model());
    let mut feet = ex.constraint;
    let mut buf = ConstraintBuffers::new(feet.as_ref());
    let contacts = gendyn_core::ContactSet::new(
        "check",
        &solo_model(),
        gendyn_robots::contact_examples::SOLO12_FEET
            .iter()
            .map(|f| gendyn_core::Contact::point(f, [0.0; 3], 0.6))
            .collect(),
        &standing(),
    )
    .unwrap();
    let tau_limit = &limits.torque;
    let (mut q, mut dq, mut ddq, mut rnea) =
        (vec![0.0; 19], vec![0.0; 18], vec![0.0; 18], vec![0.0; 18]);
    let mut on_arcs = 0;
    for i in 0..=sol.stages() {
        let sat = sol.saturation(i, 1e-9).unwrap();
        if sat.arc != Arc::Interior {
            on_arcs += 1;
            assert!(
                sat.count() >= 7,
                "point {i} ({:?}): {} bounds active ({} faces) < L = 7",
                sat.arc,
                sat.count(),
                sat.faces.len()
            );
        }
        // Replay: M q̈ + h = B τ + A_cᵀ λ by the generic model's RNEA.
        ex.path.eval(sol.s[i], &mut q, &mut dq, &mut ddq).unwrap();
        let (sd, u) = (sol.sd[i], sol.sdd[i.min(sol.stages() - 1)]);
        let qd: Vec<f64> = dq.iter().map(|d| d * sd).collect();
        let qdd: Vec<f64> = (0..18).map(|j| ddq[j] * sd * sd + dq[j] * u).collect();
        generic.inverse_dynamics(&q, &qd, &qdd, &mut rnea).unwrap();
        let state = ConstraintState::new(&q, &qd, 0.0, &[]);
        feet.evaluate(&state, &mut buf.terms()).unwrap();
        let scale = 1.0 + rnea.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for j in 0..18 {
            let motor = if j >= 6 { sat.tau[j - 6] } else { 0.0 };
            let force = motor
                + (0..12)
                    .map(|r| buf.a[r + 12 * j] * sat.lambda[r])
                    .sum::<f64>();
            assert!(
                (force - rnea[j]).abs() <= 1e-6 * scale,
                "point {i} coordinate {j}: Bτ + Aᵀλ = {force}, RNEA {}",
                rnea[j]
            );
        }
        for (l, t) in sat.tau.iter().enumerate() {
            assert!(*t >= tau_limit.lower[l] - 1e-6 && *t <= tau_limit.upper[l] + 1e-6);
        }
        // Inside every pyramid (the cone code's own margin, not the LP's rows), pushing.
        let margin = contacts.friction_margin(&sat.lambda).unwrap();
        assert!(margin >= -1e-6, "point {i}: friction margin {margin}");
        for foot in 0..4 {
            assert!(
                sat.lambda[3 * foot + 2] >= -1e-6,
                "point {i}: foot {foot} pulls"
            );
        }
    }
    // (With the interpolation discretisation the profile's s̈ on a deceleration arc is set by
    // the stage's far end, so the points where it is the near point's extreme within 1e-9
    // are fewer than all.)
    assert!(on_arcs > 200, "{on_arcs} of 401 points on bang-bang arcs");
    // The cones bind: some face is active at most points.
    let summary = sol.saturation_summary(1e-9);
    assert!(summary.max_inequality_violation <= 1e-6);
    assert_eq!(summary.min_on_arcs.map(|c| c >= 7), Some(true));

    // Resampled at 10 kHz: some torques and forces realise the motion within the bounds,
    // to 1e-3, between the grid points too.
    let traj = sol.resample(ex.path.as_ref(), 10_000.0).unwrap();
    assert_eq!(traj.motion.nq(), 19);
    // A joint reference runs on a vector space: refused, pointing to resample.
    let e = gendyn_planning::topp::ToppReference::new(&sol, ex.path.as_ref())
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("resample"), "{e}");
    let b = ex.actuation.clone().unwrap();
    let mut system = motors_and_feet(&b, feet.as_mut());
    let mut worst = 0.0f64;
    for k in 0..traj.motion.len() {
        let (q, qd, qdd) = traj.motion.state(k);
        let v = bound_violation(&mut generic, &mut system, &limits, q, qd, qdd).unwrap();
        worst = worst.max(v);
    }
    eprintln!(
        "solo12-base: T = {:.4} s, {on_arcs} points on arcs, {} samples at 10 kHz, largest violation {worst:.2e}",
        sol.duration,
        traj.motion.len()
    );
    assert!(worst <= 1e-3, "largest violation at 10 kHz {worst}");
    // The check can fail: 30 % more acceleration than the profile's, at the start where
    // the feet's friction binds, is not realisable.
    let (q, qd, qdd) = traj.motion.state(10);
    let faster: Vec<f64> = qdd.iter().map(|a| 1.3 * a).collect();
    let v = bound_violation(&mut generic, &mut system, &limits, q, qd, &faster).unwrap();
    assert!(v > 1e-2, "a faster motion should violate the cones: {v}");
}

#[test]
fn the_lp_in_face_coordinates_answers_as_the_plain_one() {
    // Finite (never active) bounds on λ switch the face coordinates off: the stage LP then
    // carries λ and one slack row per cone face. Both must give the same motion.
    let mut ex = example();
    let faces = ex.limits.clone();
    let mut plain = ex.limits.clone();
    plain.internal = Some(Bounds::symmetric(&[1e6; 12]));
    let a = solve_example(&mut ex, &faces, 200);
    let b = solve_example(&mut ex, &plain, 200);
    assert!(
        (a.duration - b.duration).abs() <= 1e-9 * a.duration,
        "{} vs {}",
        a.duration,
        b.duration
    );
    for i in 0..a.sd.len() {
        assert!((a.sd[i] - b.sd[i]).abs() <= 1e-7 * (1.0 + a.sd[i]));
    }
    // Without the cones nothing but 1000 N·m motors limits the base: far faster.
    let mut free = ex.limits.clone();
    free.inequalities = None;
    let c = solve_example(&mut ex, &free, 200);
    assert!(
        c.duration < 0.5 * a.duration,
        "{} vs {}",
        c.duration,
        a.duration
    );
}

#[test]
fn floating_base_paths_and_inequalities_are_checked() {
    let mut ex = example();
    // A joint-space path on a free-flyer robot: an error naming the configuration size.
    let flat = StraightPath::new(&[0.0; 18], &[0.1; 18]).unwrap();
    let limits = ToppLimits::general(
        18,
        Bounds::symmetric(&[1.0; 18]),
        None,
        Bounds::symmetric(&[f64::INFINITY; 18]),
        None,
    )
    .unwrap();
    let e = solve(ex.robot.as_mut(), &flat, &limits, &ToppOptions::default())
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("nq = 19") && e.contains("FreeFlyerPath"), "{e}");
    // Inequalities in the closed form: refused, pointing to solve_general.
    let cone = ForceInequalities::on_forces(18, 1, &[1.0], &[0.0]).unwrap();
    let with = limits.clone().with_inequalities(cone).unwrap();
    let e = solve(ex.robot.as_mut(), &flat, &with, &ToppOptions::default())
        .err()
        .unwrap();
    assert!(e.to_string().contains("solve_general"), "{e}");
    // Inequalities whose columns are not p + m.
    let wrong = ForceInequalities::on_forces(12, 3, &[1.0, 0.0, 0.0], &[0.0]).unwrap();
    let mut bad = ex.limits.clone();
    bad.inequalities = Some(wrong);
    let b = ex.actuation.clone().unwrap();
    let mut system = motors_and_feet(&b, ex.constraint.as_mut());
    let e = solve_general(
        ex.robot.as_mut(),
        ex.path.as_ref(),
        &mut system,
        &bad,
        &ToppOptions::default(),
    )
    .err()
    .unwrap();
    assert!(
        matches!(e, ToppError::Limits(_)) && e.to_string().contains("15 columns"),
        "{e}"
    );
    // Non-finite inequality data and mismatched sizes.
    assert!(ForceInequalities::on_forces(0, 2, &[1.0, f64::NAN], &[0.0]).is_err());
    assert!(ForceInequalities::on_forces(0, 2, &[1.0], &[0.0]).is_err());
    // A constant B of the wrong size.
    let short = vec![0.0; 10];
    system.actuation = Actuation::Constant {
        actuators: 12,
        matrix: &short,
    };
    let e = solve_general(
        ex.robot.as_mut(),
        ex.path.as_ref(),
        &mut system,
        &ex.limits,
        &ToppOptions::default(),
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("actuation matrix"), "{e}");
}

#[test]
fn a_path_partitioned_by_joints_names_what_is_wrong() {
    use gendyn_planning::path::ConstrainedPath;
    let model = solo_model();
    let q0 = standing();
    let feet = || {
        Box::new(
            gendyn_core::ContactSet::new(
                "feet",
                &model,
                gendyn_robots::contact_examples::SOLO12_FEET
                    .iter()
                    .map(|f| gendyn_core::Contact::point(f, [0.0; 3], 0.6))
                    .collect(),
                &q0,
            )
            .unwrap(),
        )
    };
    let pose = || {
        FreeFlyerPath::new(
            StraightPath::new(
                &[q0[0], q0[1], q0[2], 0.0, 0.0, 0.0],
                &[0.1, 0.0, 0.2, 0.0, 0.0, 0.0],
            )
            .unwrap(),
        )
        .unwrap()
    };
    let base = model.joints()[0].name.clone();
    type Pose = FreeFlyerPath<StraightPath>;
    let err = |r: Result<ConstrainedPath<Pose>, gendyn_planning::path::PathError>| {
        r.err().unwrap().to_string()
    };
    let e = err(ConstrainedPath::on_model(
        pose(),
        feet(),
        vec![],
        &model,
        &["nope"],
        &q0,
        10,
    ));
    assert!(e.contains("unknown joint `nope`"), "{e}");
    // The free-flyer left dependent: not a one-coordinate joint.
    let leg = model.joints()[1].name.clone();
    let e = err(ConstrainedPath::on_model(
        pose(),
        feet(),
        vec![],
        &model,
        &[leg.as_str()],
        &q0,
        10,
    ));
    assert!(e.contains(&base) && e.contains("one-coordinate"), "{e}");
    // A vector-space partition on a free-flyer constraint points to on_model.
    let e = err(ConstrainedPath::new(
        pose(),
        feet(),
        vec![],
        &[0, 1, 2, 3, 4, 5],
        &q0,
        10,
    ));
    assert!(e.contains("on_model"), "{e}");
    // A guess of the wrong length.
    let e = err(ConstrainedPath::on_model(
        pose(),
        feet(),
        vec![],
        &model,
        &[base.as_str()],
        &q0[..18],
        10,
    ));
    assert!(e.contains("19 finite values"), "{e}");
}
