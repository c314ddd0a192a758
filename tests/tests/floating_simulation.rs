//! Simulation on the configuration manifold (RK4 on the tangent coordinates, `q` stepped by
//! `integrate`): a free-floating Talos in zero gravity conserves its linear and angular
//! momentum under random joint torques (no external force acts) and its energy under zero
//! torque; a tumbling free body keeps its quaternion unit and conserves energy and angular
//! momentum. All are independent of any stored reference: physics says what must hold.

use gendyn_control::simulate::{
    simulate, simulate_adaptive, AdaptiveOptions, ControlMode, Plant, SimOptions, Trajectory,
};
use gendyn_core::configuration::random_configuration;
use gendyn_core::{Model, ModelDynamics, Root};
use gendyn_tests::TestRng;

fn zero_gravity(mut model: Model) -> ModelDynamics {
    model.set_gravity([0.0; 3]).unwrap();
    ModelDynamics::new(model)
}

fn talos() -> ModelDynamics {
    zero_gravity(gendyn_robots::TALOS.model().unwrap())
}

/// A continuous-time RK4 run of `robot` (damping and friction off) from `(q0, qd0)` under
/// the constant torque `torque`, logged every `log_every` steps.
fn run(
    robot: &mut ModelDynamics,
    q0: &[f64],
    qd0: &[f64],
    torque: &[f64],
    (dt, duration, log_every): (f64, f64, usize),
) -> Trajectory {
    let mut plant = Plant::from_model(robot);
    plant.clamp_torque = false;
    plant.damping.iter_mut().for_each(|d| *d = 0.0);
    plant.friction.iter_mut().for_each(|f| *f = 0.0);
    let options = SimOptions {
        dt,
        duration,
        mode: ControlMode::Continuous,
        log_every,
    };
    simulate(
        &mut plant,
        &mut |_, _, _, tau: &mut [f64]| {
            tau.copy_from_slice(torque);
            Ok(())
        },
        q0,
        qd0,
        &options,
    )
    .unwrap()
}

fn relative_drift(x: &[f64], x0: &[f64]) -> f64 {
    let scale = x0.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    x.iter()
        .zip(x0)
        .fold(0.0f64, |a, (p, q)| a.max((p - q).abs()))
        / scale
}

#[test]
fn free_floating_talos_conserves_momentum_under_joint_torques() {
    let mut robot = talos();
    let model = robot.model().clone();
    let n = model.nv();
    let mut rng = TestRng::new(21);
    let q0 = random_configuration(&model, &mut rng);
    let qd0 = rng.vector(n, 0.5);
    // Random joint torques, none on the base (the free-flyer has no actuator), each scaled
    // by the joint's own inertia M_ii(q0) so that every joint accelerates by about 2 rad/s²
    // (Talos' fingertips weigh grams: a uniform torque would make the run stiff).
    let m0 = robot.mass_matrix_owned(&q0).unwrap();
    let torque: Vec<f64> = (0..n)
        .map(|i| {
            if i < 6 {
                0.0
            } else {
                rng.range(-2.0, 2.0) * m0[(i, i)]
            }
        })
        .collect();
    let h0 = robot.centroidal_momentum(&q0, &qd0).unwrap();
    let log = run(&mut robot, &q0, &qd0, &torque, (1e-3, 1.0, 50));
    let mut worst = 0.0f64;
    for k in 0..log.len() {
        let (q, qd, _) = log.motion.state(k);
        let h = robot.centroidal_momentum(q, qd).unwrap();
        worst = worst.max(relative_drift(&h, &h0));
    }
    // The joints moved: this is not a trivially still robot.
    let last = log.len() - 1;
    let moved = log.motion.q(last)[7..]
        .iter()
        .zip(&q0[7..])
        .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
    assert!(moved > 0.05, "joints moved by {moved}");
    println!("Talos, 1 s under random joint torques: momentum drift {worst:.1e} (relative)");
    assert!(worst < 1e-9, "momentum drift {worst:e}");
}

#[test]
fn free_floating_talos_conserves_energy_without_torque() {
    let mut robot = talos();
    let model = robot.model().clone();
    let n = model.nv();
    let mut rng = TestRng::new(22);
    let q0 = random_configuration(&model, &mut rng);
    let qd0 = rng.vector(n, 0.5);
    let e0 = robot.kinetic_energy(&q0, &qd0).unwrap();
    let log = run(&mut robot, &q0, &qd0, &vec![0.0; n], (1e-3, 1.0, 50));
    let mut worst = 0.0f64;
    for k in 0..log.len() {
        let (q, qd, _) = log.motion.state(k);
        let e = robot.kinetic_energy(q, qd).unwrap();
        worst = worst.max(((e - e0) / e0).abs());
    }
    println!("Talos, 1 s without torque: energy drift {worst:.1e} (relative)");
    assert!(worst < 1e-8, "energy drift {worst:e}");
}

/// One free body with distinct principal moments, tumbling about an axis near the unstable
/// intermediate one.
fn tumbling_body() -> ModelDynamics {
    let urdf = r#"<robot name="brick">
      <link name="brick">
        <inertial><origin xyz="0.1 -0.05 0.02" rpy="0.3 -0.2 0.5"/><mass value="2"/>
          <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.08"/></inertial>
      </link>
    </robot>"#;
    zero_gravity(Model::from_urdf_str_with_root(urdf, "brick.urdf", Root::FreeFlyer).unwrap())
}

#[test]
fn a_tumbling_free_body_keeps_its_quaternion_unit_and_its_invariants() {
    let mut body = tumbling_body();
    let q0 = [0.0, 0.0, 0.0, 0.1, -0.2, 0.3, (1.0f64 - 0.14).sqrt()];
    let qd0 = [0.1, 0.0, -0.2, 0.05, 4.0, 0.1];
    let e0 = body.kinetic_energy(&q0, &qd0).unwrap();
    let h0 = body.centroidal_momentum(&q0, &qd0).unwrap();
    let log = run(&mut body, &q0, &qd0, &[0.0; 6], (1e-3, 5.0, 10));
    let (mut norm_err, mut e_err, mut h_err) = (0.0f64, 0.0f64, 0.0f64);
    let mut flipped = false;
    for k in 0..log.len() {
        let (q, qd, _) = log.motion.state(k);
        let n: f64 = q[3..7].iter().map(|x| x * x).sum::<f64>().sqrt();
        norm_err = norm_err.max((n - 1.0).abs());
        e_err = e_err.max(((body.kinetic_energy(q, qd).unwrap() - e0) / e0).abs());
        h_err = h_err.max(relative_drift(
            &body.centroidal_momentum(q, qd).unwrap(),
            &h0,
        ));
        flipped |= qd[4] < 0.0; // the intermediate-axis spin reverses (the tumble)
    }
    println!(
        "tumbling body, 5 s: |q| − 1 ≤ {norm_err:.1e}, energy {e_err:.1e}, momentum {h_err:.1e}"
    );
    assert!(
        flipped,
        "the body should tumble (intermediate-axis instability)"
    );
    assert!(norm_err < 1e-12, "quaternion norm drift {norm_err:e}");
    assert!(
        e_err < 1e-8 && h_err < 1e-8,
        "energy {e_err:e}, momentum {h_err:e}"
    );
}

#[test]
fn the_adaptive_integrator_refuses_a_floating_base_and_lengths_are_nq_and_nv() {
    let mut body = tumbling_body();
    let mut plant = Plant::from_model(&mut body);
    assert_eq!((plant.nq(), plant.nv()), (7, 6));
    let q0 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
    let e = simulate_adaptive(
        &mut plant,
        &mut |_, _, _, tau: &mut [f64]| {
            tau.fill(0.0);
            Ok(())
        },
        &q0,
        &[0.0; 6],
        &AdaptiveOptions {
            duration: 0.1,
            rtol: 1e-8,
            atol: 1e-10,
            max_step: 0.01,
            mode: ControlMode::Continuous,
            velocity_limit: None,
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("RK4 on the configuration manifold"), "{e}");
    let options = SimOptions {
        dt: 1e-3,
        duration: 0.01,
        mode: ControlMode::Continuous,
        log_every: 1,
    };
    let e = simulate(
        &mut plant,
        &mut |_, _, _, tau: &mut [f64]| {
            tau.fill(0.0);
            Ok(())
        },
        &q0[..6],
        &[0.0; 6],
        &options,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("q0") && e.contains('7'), "{e}");
}
