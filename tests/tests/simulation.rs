//! Closed-loop runs of the tracking law (docs/theory.md §3) on the Panda hand circle:
//! continuous-time law exact to 1e-8 over 10 s; sampled at 1 kHz with Baumgarte terms to
//! 1e-4 m; an initial 1 cm error decays as the closed form of `Φ̈ + 2αΦ̇ + β²Φ = 0` says.

use gendyn_control::simulate::{simulate, ControlMode, Plant, SimOptions, Trajectory};
use gendyn_control::tracking::{consistent_state, Baumgarte, Posture, Tracker, TrackerOptions};
use gendyn_core::nalgebra::Const;
use gendyn_core::{Constraint, ConstraintBuffers, ConstraintState, Dynamics, ModelDynamics};

const Q0: [f64; 7] = gendyn_robots::PANDA_READY;
const RADIUS: f64 = 0.1;
const OMEGA: f64 = 2.0 * std::f64::consts::PI / 5.0;

/// Circle parameters through the hand's position at `Q0` (centre `radius` behind it in x),
/// lifted by `lift` in z.
fn circle_params(lift: f64) -> [f64; 5] {
    let mut generic = ModelDynamics::new(gendyn_robots::PANDA.model().unwrap());
    let p = generic
        .link_placement(&Q0, "panda_hand_tcp")
        .unwrap()
        .trans
        .0;
    [RADIUS, OMEGA, p[0] - RADIUS, p[1], p[2] + lift]
}

/// Coordinates and velocities on the circle `params` at t = 0, from `Q0` at rest
/// (minimum-norm projection).
fn start_on_circle(params: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let (mut q, mut qd) = (Q0.to_vec(), vec![0.0; 7]);
    consistent_state(
        &mut gendyn_robots::PandaCircle,
        &ConstraintState::new(&[], &[], 0.0, params),
        &mut q,
        &mut qd,
        1e-13,
        20,
    )
    .unwrap();
    (q, qd)
}

/// Φ of the circle `params` at every logged sample.
fn phi_along(tr: &Trajectory, params: &[f64]) -> Vec<Vec<f64>> {
    let mut con = gendyn_robots::PandaCircle;
    let mut out = ConstraintBuffers::new(&con);
    (0..tr.len())
        .map(|k| {
            con.evaluate(
                &ConstraintState::new(tr.motion.q(k), tr.motion.qd(k), tr.times()[k], params),
                &mut out.terms(),
            )
            .unwrap();
            out.phi.clone()
        })
        .collect()
}

/// max over the run of ‖Φ‖₂.
fn max_phi(tr: &Trajectory, params: &[f64]) -> f64 {
    phi_along(tr, params)
        .iter()
        .map(|p| p.iter().map(|x| x * x).sum::<f64>().sqrt())
        .fold(0.0f64, f64::max)
}

struct Run {
    trajectory: Trajectory,
    /// ‖Φ‖₂ per logged sample.
    phi: Vec<f64>,
    /// Φ_z per logged sample.
    phi_z: Vec<f64>,
    torque_ratio: f64,
}

fn run(mode: ControlMode, dt: f64, baumgarte: (f64, f64), start_lift: f64, duration: f64) -> Run {
    run_with(mode, dt, baumgarte, start_lift, duration, true)
}

fn run_with(
    mode: ControlMode,
    dt: f64,
    baumgarte: (f64, f64),
    start_lift: f64,
    duration: f64,
    compensate: bool,
) -> Run {
    let params = circle_params(0.0);
    // Start on the circle lifted by `start_lift` (so Φ_z(0) = start_lift, Φ̇(0) = 0).
    let (q, qd) = start_on_circle(&circle_params(start_lift));
    let mut circle = gendyn_robots::PandaCircle;
    let mut model = gendyn_robots::Panda;
    let mut tracker = Tracker::<Const<7>, Const<3>>::fixed(
        &model,
        &circle,
        TrackerOptions {
            baumgarte: Baumgarte {
                alpha: baumgarte.0,
                beta: baumgarte.1,
                gamma: 0.0,
            },
            posture: Some(Posture::pd(q.clone())),
            compensate_null_space: compensate,
            fused_kernels: true, // M, h from PandaCircle's fused kernel (same robot)
            ..TrackerOptions::default()
        },
    )
    .unwrap();
    let mut controller = |t: f64, q: &[f64], qd: &[f64], tau: &mut [f64]| {
        let s = ConstraintState::new(q, qd, t, &params);
        tau.copy_from_slice(tracker.control(&mut model, &mut circle, &s)?);
        Ok(())
    };
    let mut robot = gendyn_robots::Panda;
    let mut plant = Plant::new(&mut robot);
    let options = SimOptions {
        dt,
        duration,
        mode,
        log_every: (1e-2 / dt).round() as usize,
    };
    let trajectory = simulate(&mut plant, &mut controller, &q, &qd, &options).unwrap();
    let along = phi_along(&trajectory, &params);
    let phi = along
        .iter()
        .map(|p| p.iter().map(|x| x * x).sum::<f64>().sqrt())
        .collect();
    let phi_z = along.iter().map(|p| p[2]).collect();
    let limits: Vec<f64> = (0..7).map(robot_effort).collect();
    let torque_ratio = trajectory
        .torques()
        .chunks(7)
        .flat_map(|tau| tau.iter().zip(&limits).map(|(t, l)| t.abs() / l))
        .fold(0.0f64, f64::max);
    Run {
        trajectory,
        phi,
        phi_z,
        torque_ratio,
    }
}

fn robot_effort(i: usize) -> f64 {
    gendyn_robots::Panda.joint_limits(i).effort
}

#[test]
fn continuous_law_holds_the_circle_to_1e_8_for_10_s() {
    let r = run(ControlMode::Continuous, 1e-3, (0.0, 0.0), 0.0, 10.0);
    let worst = r.phi.iter().fold(0.0f64, |a, b| a.max(*b));
    println!(
        "continuous, exact model, no stabilisation, posture PD with null-space compensation: max ‖Φ‖ = {worst:.2e} m, torque/effort ≤ {:.3}, {} controller calls",
        r.torque_ratio, r.trajectory.control_calls
    );
    assert!(worst <= 1e-8, "max ‖Φ‖ = {worst:e}");
    assert!(r.torque_ratio <= 1.0, "torque ratio {}", r.torque_ratio);
    // The hand went round: two revolutions in 10 s.
    assert_eq!(r.trajectory.len(), 1001);
}

#[test]
fn sampled_law_with_baumgarte_holds_the_circle_to_1e_4() {
    let r = run(
        ControlMode::Sampled { period: 1e-3 },
        1e-4,
        (20.0, 20.0),
        0.0,
        10.0,
    );
    let worst = r.phi.iter().fold(0.0f64, |a, b| a.max(*b));
    println!("sampled 1 kHz, Baumgarte α = β = 20: max ‖Φ‖ = {worst:.2e} m");
    assert!(worst <= 1e-4, "max ‖Φ‖ = {worst:e}");
    assert!(r.torque_ratio <= 1.0);
}

#[test]
fn an_initial_error_decays_as_the_gains_predict() {
    // α = β: Φ̈ + 2βΦ̇ + β²Φ = 0, Φ(0) = 0.01, Φ̇(0) = 0  ⇒  Φ(t) = 0.01 (1 + βt) e^{−βt}.
    let beta = 10.0;
    let closed = |t: f64| 0.01 * (1.0 + beta * t) * (-beta * t).exp();
    for (mode, dt, tolerance) in [
        (ControlMode::Continuous, 1e-3, 1e-6),
        (ControlMode::Sampled { period: 1e-3 }, 1e-4, 2e-4),
    ] {
        let r = run(mode, dt, (beta, beta), 0.01, 1.0);
        let worst = r
            .trajectory
            .times()
            .iter()
            .zip(&r.phi_z)
            .fold(0.0f64, |w, (t, p)| w.max((p - closed(*t)).abs()));
        println!("{mode:?}: |Φ_z − closed form| ≤ {worst:.2e} (initial error 1e-2)");
        assert!(worst <= tolerance, "{mode:?}: {worst:e}");
    }
}

#[test]
fn without_a_secondary_objective_the_null_space_runs_away() {
    // z = 0, τ₀ = 0, τ_known = 0 (the minimal control): the constraint still holds, but the
    // redundant joints are free, sag under gravity and spin up.
    let params = circle_params(0.0);
    let (q, qd) = start_on_circle(&params);
    let mut circle = gendyn_robots::PandaCircle;
    let mut model = gendyn_robots::Panda;
    let mut tracker = Tracker::<Const<7>, Const<3>>::fixed(
        &model,
        &circle,
        TrackerOptions {
            posture: None,
            ..TrackerOptions::default()
        },
    )
    .unwrap();
    let mut controller = |t: f64, q: &[f64], qd: &[f64], tau: &mut [f64]| {
        tau.copy_from_slice(tracker.control(
            &mut model,
            &mut circle,
            &ConstraintState::new(q, qd, t, &params),
        )?);
        Ok(())
    };
    let mut robot = gendyn_robots::Panda;
    let mut plant = Plant::new(&mut robot);
    plant.clamp_torque = false;
    let options = SimOptions {
        dt: 1e-3,
        duration: 10.0,
        mode: ControlMode::Continuous,
        log_every: 10,
    };
    let tr = simulate(&mut plant, &mut controller, &q, &qd, &options).unwrap();
    let qd_max = tr
        .motion
        .velocities()
        .iter()
        .fold(0.0f64, |a, b| a.max(b.abs()));
    let travel = tr
        .motion
        .positions()
        .chunks(7)
        .flat_map(|x| x.iter().zip(&q).map(|(a, b)| (a - b).abs()))
        .fold(0.0f64, f64::max);
    let ratio = tr
        .torques()
        .chunks(7)
        .flat_map(|t| t.iter().enumerate().map(|(i, x)| x.abs() / robot_effort(i)))
        .fold(0.0f64, f64::max);
    println!("no secondary objective: max |q̇| {qd_max:.1} rad/s, max joint travel {travel:.1} rad, torque/effort {ratio:.2}");
    assert!(
        qd_max > 2.6,
        "the null space should run away (max |q̇| {qd_max})"
    );
}

#[test]
fn a_secondary_objective_changes_the_joints_not_the_tracked_rows() {
    // Two posture targets: the joint motions differ by a visible amount while both runs hold
    // the circle to the same level.
    let runs: Vec<(Vec<f64>, f64)> = [Q0.to_vec(), vec![0.6, -0.5, -0.5, -2.0, 0.4, 1.9, 0.2]]
        .into_iter()
        .map(|rest| {
            let params = circle_params(0.0);
            let (q, qd) = start_on_circle(&params);
            let mut circle = gendyn_robots::PandaCircle;
            let mut model = gendyn_robots::Panda;
            let mut tracker = Tracker::<Const<7>, Const<3>>::fixed(
                &model,
                &circle,
                TrackerOptions {
                    posture: Some(Posture::pd(rest)),
                    compensate_null_space: true,
                    ..TrackerOptions::default()
                },
            )
            .unwrap();
            let mut controller = |t: f64, q: &[f64], qd: &[f64], tau: &mut [f64]| {
                tau.copy_from_slice(tracker.control(
                    &mut model,
                    &mut circle,
                    &ConstraintState::new(q, qd, t, &params),
                )?);
                Ok(())
            };
            let mut robot = gendyn_robots::Panda;
            let mut plant = Plant::new(&mut robot);
            let options = SimOptions {
                dt: 1e-3,
                duration: 5.0,
                mode: ControlMode::Continuous,
                log_every: 10,
            };
            let tr = simulate(&mut plant, &mut controller, &q, &qd, &options).unwrap();
            let worst = max_phi(&tr, &params);
            (tr.motion.positions().to_vec(), worst)
        })
        .collect();
    let apart = runs[0]
        .0
        .iter()
        .zip(&runs[1].0)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0f64, f64::max);
    println!(
        "posture targets: joints differ by up to {apart:.2} rad; max ‖Φ‖ {:.1e} and {:.1e} m",
        runs[0].1, runs[1].1
    );
    assert!(
        apart > 0.3,
        "the secondary objective should move the joints ({apart})"
    );
    assert!(runs[0].1 < 1e-9 && runs[1].1 < 1e-9);
}

#[test]
fn adaptive_integrator_conserves_energy_and_holds_the_circle() {
    use gendyn_control::simulate::{simulate_adaptive, AdaptiveOptions};
    // Free motion under gravity compensation (τ = g): kinetic energy is conserved.
    let mut model = gendyn_robots::Panda;
    let mut gravity =
        |_t: f64, q: &[f64], _qd: &[f64], tau: &mut [f64]| model.gravity_torque(q, tau);
    let mut robot = gendyn_robots::Panda;
    let mut plant = Plant::new(&mut robot);
    plant.clamp_torque = false;
    let qd0 = [0.8, -0.5, 0.6, 0.4, -0.9, 0.7, 1.0];
    let options = AdaptiveOptions {
        duration: 2.0,
        rtol: 1e-10,
        atol: 1e-12,
        max_step: 0.05,
        mode: ControlMode::Continuous,
        velocity_limit: None,
    };
    let tr = simulate_adaptive(&mut plant, &mut gravity, &Q0, &qd0, &options).unwrap();
    let mut generic = ModelDynamics::new(gendyn_robots::PANDA.model().unwrap());
    let e0 = generic
        .kinetic_energy(tr.motion.q(0), tr.motion.qd(0))
        .unwrap();
    let drift = (0..tr.len())
        .map(|k| {
            let (q, qd) = (tr.motion.q(k), tr.motion.qd(k));
            (generic.kinetic_energy(q, qd).unwrap() - e0).abs() / e0
        })
        .fold(0.0f64, f64::max);
    println!(
        "adaptive DP45, free motion 2 s: {} steps, relative energy drift {drift:.1e}",
        tr.len() - 1
    );
    assert!(drift < 1e-8, "{drift:e}");
    assert!((tr.times().last().unwrap() - 2.0).abs() < 1e-12);
    // The tracking law under the adaptive integrator.
    let params = circle_params(0.0);
    let (q, qd) = start_on_circle(&params);
    let mut circle = gendyn_robots::PandaCircle;
    let mut model = gendyn_robots::Panda;
    let mut tracker = Tracker::<Const<7>, Const<3>>::fixed(
        &model,
        &circle,
        TrackerOptions {
            posture: Some(Posture::pd(q.clone())),
            compensate_null_space: true,
            ..TrackerOptions::default()
        },
    )
    .unwrap();
    let mut controller = |t: f64, q: &[f64], qd: &[f64], tau: &mut [f64]| {
        tau.copy_from_slice(tracker.control(
            &mut model,
            &mut circle,
            &ConstraintState::new(q, qd, t, &params),
        )?);
        Ok(())
    };
    let mut robot = gendyn_robots::Panda;
    let mut plant = Plant::new(&mut robot);
    let options = AdaptiveOptions {
        duration: 10.0,
        rtol: 1e-10,
        atol: 1e-12,
        max_step: 0.01,
        mode: ControlMode::Continuous,
        velocity_limit: None,
    };
    let tr = simulate_adaptive(&mut plant, &mut controller, &q, &qd, &options).unwrap();
    let worst = max_phi(&tr, &params);
    println!(
        "adaptive DP45, circle 10 s: {} steps, max ‖Φ‖ {worst:.1e} m",
        tr.len() - 1
    );
    assert!(worst < 1e-8, "{worst:e}");
    // Sampled at 1 kHz: steps end on the sample times, the controller runs once per sample.
    sampled_adaptive_run();
}

fn sampled_adaptive_run() {
    use gendyn_control::simulate::{simulate_adaptive, AdaptiveOptions};
    let params = circle_params(0.0);
    let (q, qd) = start_on_circle(&params);
    let mut circle = gendyn_robots::PandaCircle;
    let mut model = gendyn_robots::Panda;
    let mut tracker = Tracker::<Const<7>, Const<3>>::fixed(
        &model,
        &circle,
        TrackerOptions {
            posture: Some(Posture::pd(q.clone())),
            compensate_null_space: true,
            baumgarte: Baumgarte {
                alpha: 20.0,
                beta: 20.0,
                gamma: 0.0,
            },
            ..TrackerOptions::default()
        },
    )
    .unwrap();
    let mut controller = |t: f64, q: &[f64], qd: &[f64], tau: &mut [f64]| {
        tau.copy_from_slice(tracker.control(
            &mut model,
            &mut circle,
            &ConstraintState::new(q, qd, t, &params),
        )?);
        Ok(())
    };
    let mut robot = gendyn_robots::Panda;
    let mut plant = Plant::new(&mut robot);
    let options = AdaptiveOptions {
        duration: 1.0,
        rtol: 1e-9,
        atol: 1e-12,
        max_step: 0.01,
        mode: ControlMode::Sampled { period: 1e-3 },
        velocity_limit: None,
    };
    let tr = simulate_adaptive(&mut plant, &mut controller, &q, &qd, &options).unwrap();
    assert_eq!(tr.control_calls, 1001);
    let worst = max_phi(&tr, &params);
    println!("adaptive DP45, sampled 1 kHz, 1 s: max ‖Φ‖ {worst:.1e} m");
    assert!(worst < 1e-4, "{worst:e}");
}

#[test]
fn weighted_projection_keeps_heavy_joints_still() {
    use gendyn_control::tracking::consistent_state_weighted;
    // Start 2 cm off the circle; a large weight on joint 1 keeps it (almost) where it was.
    let params = circle_params(0.02);
    let mut circle = gendyn_robots::PandaCircle;
    let s = ConstraintState::new(&[], &[], 0.0, &params);
    let mut moved = Vec::new();
    for w in [None, Some(vec![1e4, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0])] {
        let (mut q, mut qd) = (Q0.to_vec(), vec![0.0; 7]);
        consistent_state_weighted(&mut circle, &s, &mut q, &mut qd, w.as_deref(), 1e-13, 30)
            .unwrap();
        let mut out = ConstraintBuffers::new(&circle);
        circle
            .evaluate(
                &ConstraintState::new(&q, &qd, 0.0, &params),
                &mut out.terms(),
            )
            .unwrap();
        assert!(out.phi.iter().all(|x| x.abs() < 1e-12));
        assert!(out.phi_dot.iter().all(|x| x.abs() < 1e-12));
        moved.push((q[0] - Q0[0]).abs());
    }
    assert!(moved[1] < 1e-2 * moved[0].max(1e-9), "{moved:?}");
}

#[test]
fn the_plant_applies_damping_and_coulomb_friction_ideal_or_regularised() {
    let mut robot = gendyn_robots::Planar2;
    let mut plant = gendyn_control::simulate::Plant::new(&mut robot);
    plant.clamp_torque = false;
    plant.damping = vec![0.5, 0.0];
    plant.friction = vec![0.3, 0.2];
    let mut out = [0.0; 2];
    plant.applied_torque(&[2.0, -1e-6], &[1.0, 1.0], &mut out);
    assert_eq!(out, [1.0 - 1.0 - 0.3, 1.0 + 0.2]);
    plant.applied_torque(&[0.0, 0.0], &[1.0, 1.0], &mut out);
    assert_eq!(out, [1.0, 1.0], "no friction at rest (sign 0)");
    plant.coulomb_velocity = 0.01;
    plant.applied_torque(&[2.0, -0.005], &[1.0, 1.0], &mut out);
    let expect = [1.0 - 1.0 - 0.3 * 200f64.tanh(), 1.0 + 0.2 * 0.5f64.tanh()];
    assert!((out[0] - expect[0]).abs() < 1e-15 && (out[1] - expect[1]).abs() < 1e-15);
}

/// A moving reference for the baseline laws on the two-link arm: `q_d,i = 0.3 sin((1 + i) t)`.
fn planar2_reference(t: f64) -> ([f64; 2], [f64; 2], [f64; 2]) {
    let w = [1.0, 2.0];
    (
        [0.3 * (w[0] * t).sin(), 0.3 * (w[1] * t).sin()],
        [0.3 * w[0] * (w[0] * t).cos(), 0.3 * w[1] * (w[1] * t).cos()],
        [
            -0.3 * w[0] * w[0] * (w[0] * t).sin(),
            -0.3 * w[1] * w[1] * (w[1] * t).sin(),
        ],
    )
}

#[test]
fn computed_torque_on_the_exact_model_decays_as_the_critically_damped_closed_form() {
    use gendyn_control::baseline::ComputedTorqueLaw;
    use gendyn_core::nalgebra::SVector;
    type V2 = SVector<f64, 2>;
    let omega = 5.0;
    let mut nominal = gendyn_robots::Planar2;
    let law = ComputedTorqueLaw::<2>::new(&nominal, omega).unwrap();
    let mut plant_robot = gendyn_robots::Planar2;
    let mut plant = Plant::new(&mut plant_robot);
    plant.clamp_torque = false;
    let mut control = |t: f64, q: &[f64], qd: &[f64], tau: &mut [f64]| {
        let (a, b, c) = planar2_reference(t);
        let out = law.control(
            &mut nominal,
            &V2::from_column_slice(q),
            &V2::from_column_slice(qd),
            &V2::from(a),
            &V2::from(b),
            &V2::from(c),
        )?;
        tau.copy_from_slice(out.as_slice());
        Ok(())
    };
    // e(0) = (0.1, −0.05), ė(0) = q̇_d(0) − 0 = (0.3, 0.6): e(t) = (e₀ + (ė₀ + ω e₀) t) e^{−ωt}.
    let e0 = [0.1, -0.05];
    let (_, qd_d0, _) = planar2_reference(0.0);
    let options = SimOptions {
        dt: 1e-3,
        duration: 2.0,
        mode: ControlMode::Continuous,
        log_every: 100,
    };
    let run = simulate(
        &mut plant,
        &mut control,
        &[-e0[0], -e0[1]],
        &[0.0; 2],
        &options,
    )
    .unwrap();
    for k in 0..run.len() {
        let t = run.times()[k];
        let (q_d, _, _) = planar2_reference(t);
        for i in 0..2 {
            let expected = (e0[i] + (qd_d0[i] + omega * e0[i]) * t) * (-omega * t).exp();
            let e = q_d[i] - run.motion.q(k)[i];
            assert!(
                (e - expected).abs() < 1e-8,
                "t = {t}, joint {i}: {e} vs {expected}"
            );
            // The logged q̈ is the plant's: q̈_d − ë with ë = (ω²(e₀ + ct) − 2ωc) e^{−ωt}.
            let c = qd_d0[i] + omega * e0[i];
            let e_dd = (omega * omega * (e0[i] + c * t) - 2.0 * omega * c) * (-omega * t).exp();
            let (_, _, qdd_d) = planar2_reference(t);
            let qdd = run.motion.qdd(k)[i];
            assert!((qdd - (qdd_d[i] - e_dd)).abs() < 1e-6, "t = {t}: q̈ {qdd}");
        }
    }
    assert!(ComputedTorqueLaw::<2>::new(&nominal, -1.0).is_err());
    assert!(ComputedTorqueLaw::<7>::new(&nominal, 1.0).is_err());
}

#[test]
fn pd_with_gravity_compensation_holds_a_pose_and_rejects_bad_gains() {
    use gendyn_control::baseline::PdGravityLaw;
    use gendyn_core::nalgebra::{SMatrix, SVector};
    type V2 = SVector<f64, 2>;
    let mut nominal = gendyn_robots::Planar2;
    let law = PdGravityLaw::<2>::diagonal(&nominal, 50.0, 10.0).unwrap();
    // On the target at rest the torque is the gravity torque, RNEA(q, 0, 0) of the model.
    let q = V2::new(0.4, -0.7);
    let tau = law
        .control(&mut nominal, &q, &V2::zeros(), &q, &V2::zeros())
        .unwrap();
    let mut generic = ModelDynamics::new(gendyn_robots::PLANAR2.model().unwrap());
    let mut g = [0.0; 2];
    generic
        .inverse_dynamics(q.as_slice(), &[0.0; 2], &[0.0; 2], &mut g)
        .unwrap();
    assert!((tau[0] - g[0]).abs() < 1e-12 && (tau[1] - g[1]).abs() < 1e-12);
    // Off the target it adds K_p e + K_v ė.
    let tau = law
        .control(
            &mut nominal,
            &q,
            &V2::new(0.1, 0.0),
            &(q + V2::new(0.0, 0.02)),
            &V2::zeros(),
        )
        .unwrap();
    assert!((tau[0] - (g[0] - 1.0)).abs() < 1e-12 && (tau[1] - (g[1] + 1.0)).abs() < 1e-12);
    // From an offset at rest the exact plant settles on the target.
    let mut plant_robot = gendyn_robots::Planar2;
    let mut plant = Plant::new(&mut plant_robot);
    plant.clamp_torque = false;
    let mut control = |_t: f64, x: &[f64], xd: &[f64], out: &mut [f64]| {
        let tau = law.control(
            &mut nominal,
            &V2::from_column_slice(x),
            &V2::from_column_slice(xd),
            &q,
            &V2::zeros(),
        )?;
        out.copy_from_slice(tau.as_slice());
        Ok(())
    };
    let options = SimOptions {
        dt: 1e-3,
        duration: 20.0,
        mode: ControlMode::Continuous,
        log_every: 1000,
    };
    let run = simulate(&mut plant, &mut control, &[0.0, 0.0], &[0.0; 2], &options).unwrap();
    let last = run.motion.q(run.len() - 1);
    assert!(
        (last[0] - q[0]).abs() < 1e-6 && (last[1] - q[1]).abs() < 1e-6,
        "{last:?}"
    );
    // Gains that are not symmetric positive semi-definite, or leave a joint free, are refused.
    let skew = SMatrix::<f64, 2, 2>::new(1.0, 2.0, 0.0, 1.0);
    let err = PdGravityLaw::<2>::new(&nominal, skew, SMatrix::identity()).unwrap_err();
    assert!(err.to_string().contains("K_p"), "{err}");
    assert!(PdGravityLaw::<2>::diagonal(&nominal, -1.0, 1.0).is_err());
    assert!(PdGravityLaw::<2>::diagonal(&nominal, 0.0, 0.0).is_err());
}

#[test]
fn an_adaptive_run_past_its_velocity_limit_stops_and_says_when() {
    // Positive velocity feedback τ = 50 q̇ on the Panda from a small push: the speed grows
    // without bound; with a 10 rad/s limit the run ends at the first step beyond it (no
    // error, the last logged speed is past the limit, the one before is not), and a limit
    // that is not finite and > 0 is refused.
    use gendyn_control::simulate::{simulate_adaptive, AdaptiveOptions};
    let mut robot = gendyn_robots::Panda;
    let mut plant = Plant::new(&mut robot);
    plant.clamp_torque = false;
    let mut controller = |_t: f64, _q: &[f64], qd: &[f64], tau: &mut [f64]| {
        tau.iter_mut().zip(qd).for_each(|(t, v)| *t = 50.0 * v);
        Ok(())
    };
    let q0 = gendyn_robots::PANDA_READY;
    let qd0 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1];
    let options = AdaptiveOptions {
        duration: 10.0,
        rtol: 1e-8,
        atol: 1e-10,
        max_step: 1e-3,
        mode: ControlMode::Continuous,
        velocity_limit: Some(10.0),
    };
    let run = simulate_adaptive(&mut plant, &mut controller, &q0, &qd0, &options).unwrap();
    let stopped = run.stopped_at.expect("stopped");
    let last = run.len() - 1;
    assert_eq!(run.times()[last], stopped);
    assert!(stopped < 10.0, "{stopped}");
    let fastest = |k: usize| run.motion.qd(k).iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(fastest(last) > 10.0 && fastest(last - 1) <= 10.0);
    for bad in [0.0, -1.0, f64::NAN] {
        let options = AdaptiveOptions {
            velocity_limit: Some(bad),
            ..options
        };
        assert!(simulate_adaptive(&mut plant, &mut controller, &q0, &qd0, &options).is_err());
    }
}
