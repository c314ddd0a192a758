//! Solo-12 standing on its four feet, its base following a 6-DoF sway (height and roll,
//! pitch, yaw), simulated with the feet held by the plant's ideal contacts: the task and
//! contact residuals, the friction margins and the torques over 10 s, continuous and
//! sampled at 1 kHz.

use gendyn_control::simulate::{simulate, ControlMode, Plant, SimOptions};
use gendyn_control::tracking::{Baumgarte, ContactTracker, ContactTrackerOptions};
use gendyn_core::{
    Constraint, ConstraintBuffers, ConstraintState, Contact, ContactSet, FramePoseTask,
    ModelDynamics,
};
use gendyn_tests::SOLO12_FEET;
use nalgebra::{DMatrix, DVector};

/// The base reference at `t`: value, rate and acceleration of `x, y, z, roll, pitch, yaw`
/// around the standing pose `base` (position; attitude level).
fn sway(t: f64, base: [f64; 3]) -> ([f64; 6], [f64; 6], [f64; 6]) {
    use std::f64::consts::TAU;
    // (amplitude, frequency in Hz) per component; x, y still.
    let waves = [
        (0.0, 0.0),
        (0.0, 0.0),
        (0.02, 0.5),
        (0.08, 0.3),
        (0.06, 0.4),
        (0.1, 0.25),
    ];
    let (mut r, mut rd, mut rdd) = ([0.0; 6], [0.0; 6], [0.0; 6]);
    for (k, (a, f)) in waves.iter().enumerate() {
        let w = TAU * f;
        r[k] = a * (w * t).sin();
        rd[k] = a * w * (w * t).cos();
        rdd[k] = -a * w * w * (w * t).sin();
    }
    for k in 0..3 {
        r[k] += base[k];
    }
    (r, rd, rdd)
}

struct Run {
    task: f64,
    contact: f64,
    margin: f64,
    torque: f64,
}

fn stand_sway(mode: ControlMode, baumgarte: Baumgarte) -> Run {
    let solo = gendyn_robots::by_name("solo12").unwrap();
    let model = solo.model().unwrap();
    let q0 = solo.named_configuration("standing").unwrap();
    let base = [q0[0], q0[1], q0[2]];
    let contacts: Vec<Contact> = SOLO12_FEET
        .iter()
        .map(|f| Contact::point(f, [0.0; 3], 0.6))
        .collect();
    let mut stance = ContactSet::new("stance", &model, contacts, &q0).unwrap();
    let mut ground = stance.clone();
    let mut task = FramePoseTask::new("base", &model, "base_link", [0.0; 3]).unwrap();
    let n = model.nv();
    // Start on the task and the contacts: v0 from [A_c; A_t] v = [0; ṙ(0)].
    let (r0, rd0, rdd0) = sway(0.0, base);
    let zero = vec![0.0; n];
    let mut tc = ConstraintBuffers::new(&stance);
    let mut tt = ConstraintBuffers::new(&task);
    stance
        .evaluate(&ConstraintState::new(&q0, &zero, 0.0, &[]), &mut tc.terms())
        .unwrap();
    task.evaluate(
        &ConstraintState::new(&q0, &zero, 0.0, &[]).with_reference(&r0, &rd0, &rdd0),
        &mut tt.terms(),
    )
    .unwrap();
    let mut a = DMatrix::zeros(18, n);
    a.view_mut((0, 0), (12, n))
        .copy_from(&DMatrix::from_column_slice(12, n, &tc.a));
    a.view_mut((12, 0), (6, n))
        .copy_from(&DMatrix::from_column_slice(6, n, &tt.a));
    let mut rhs = DVector::zeros(18);
    for k in 0..6 {
        rhs[12 + k] = -tt.phi_dot[k]; // Φ̇ = A v − ṙ at v = 0
    }
    let v0 = a.lu().solve(&rhs).unwrap();

    let mut controller_robot = ModelDynamics::new(model.clone());
    let options = ContactTrackerOptions {
        task_baumgarte: baumgarte,
        contact_baumgarte: baumgarte,
        ..ContactTrackerOptions::default()
    };
    let actuation = model.actuation_matrix(&[]).unwrap();
    let mut tracker = ContactTracker::new(
        &controller_robot,
        actuation.clone(),
        &stance,
        &task,
        options,
    )
    .unwrap();
    let p = actuation.len() / n;
    let mut margin = f64::INFINITY;
    let mut peak = 0.0f64;
    let mut controller = |t: f64, q: &[f64], v: &[f64], force: &mut [f64]| {
        let (r, rd, rdd) = sway(t, base);
        let state = ConstraintState::new(q, v, t, &[]).with_reference(&r, &rd, &rdd);
        let tau = tracker.control(&mut controller_robot, &mut stance, &mut task, &state)?;
        force.iter_mut().for_each(|x| *x = 0.0);
        for j in 0..p {
            for i in 0..n {
                force[i] += actuation[i + n * j] * tau[j];
            }
            peak = peak.max(tau[j].abs());
        }
        margin = margin.min(tracker.margin().unwrap().margin);
        Ok(())
    };
    let mut plant_robot = ModelDynamics::new(model.clone());
    let mut plant = Plant::new(&mut plant_robot)
        .with_constraint(&mut ground, 0.0)
        .unwrap();
    let options = SimOptions {
        dt: 1e-3,
        duration: 10.0,
        mode,
        log_every: 10,
    };
    let log = simulate(&mut plant, &mut controller, &q0, v0.as_slice(), &options).unwrap();
    // Residuals along the logged motion, evaluated afresh.
    let mut check_task = FramePoseTask::new("base", &model, "base_link", [0.0; 3]).unwrap();
    let mut check_feet = ContactSet::new(
        "feet",
        &model,
        SOLO12_FEET
            .iter()
            .map(|f| Contact::point(f, [0.0; 3], 0.6))
            .collect(),
        &q0,
    )
    .unwrap();
    let (mut task_worst, mut contact_worst) = (0.0f64, 0.0f64);
    let traj = &log.motion;
    for k in 0..traj.len() {
        let t = traj.times()[k];
        let (r, rd, rdd) = sway(t, base);
        let (q, v) = (traj.q(k), traj.qd(k));
        check_task
            .evaluate(
                &ConstraintState::new(q, v, t, &[]).with_reference(&r, &rd, &rdd),
                &mut tt.terms(),
            )
            .unwrap();
        check_feet
            .evaluate(&ConstraintState::new(q, v, t, &[]), &mut tc.terms())
            .unwrap();
        task_worst = task_worst.max(tt.phi.iter().fold(0.0f64, |a, b| a.max(b.abs())));
        contact_worst = contact_worst.max(tc.phi.iter().fold(0.0f64, |a, b| a.max(b.abs())));
    }
    Run {
        task: task_worst,
        contact: contact_worst,
        margin,
        torque: peak,
    }
}

#[test]
fn solo12_sways_its_base_on_four_feet_exactly() {
    let run = stand_sway(ControlMode::Continuous, Baumgarte::OFF);
    eprintln!(
        "continuous: task {:.2e} contact {:.2e} margin {:.3} N peak torque {:.3} N·m",
        run.task, run.contact, run.margin, run.torque
    );
    assert!(run.task <= 1e-8, "task residual {:e}", run.task);
    assert!(run.contact <= 1e-8, "contact residual {:e}", run.contact);
    assert!(run.margin > 0.0, "friction margin {}", run.margin);
    assert!(run.torque < 1000.0);
}

#[test]
fn solo12_sways_its_base_sampled_at_1khz() {
    let run = stand_sway(
        ControlMode::Sampled { period: 1e-3 },
        Baumgarte::for_sample_rate(1000.0),
    );
    eprintln!(
        "sampled: task {:.2e} contact {:.2e} margin {:.3} N peak torque {:.3} N·m",
        run.task, run.contact, run.margin, run.torque
    );
    assert!(run.task <= 1e-4, "task residual {:e}", run.task);
    assert!(run.contact <= 1e-4, "contact residual {:e}", run.contact);
    assert!(run.margin > 0.0, "friction margin {}", run.margin);
}
