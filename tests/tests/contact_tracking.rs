//! Solo-12 standing on its four feet, its base following a 6-DoF sway (height and roll,
//! pitch, yaw; `gendyn_robots::contact_examples`), simulated with the feet held by the
//! plant's ideal contacts and the generated kernels in the controller: the task and contact
//! residuals, the friction margins and the torques over 10 s, continuous and sampled at
//! 1 kHz — the bounds `gendyn track --robot solo12 --constraint stand_sway` reports.

use gendyn_control::tracking::Baumgarte;
use gendyn_robots::contact_examples::{contact_scenario, run_contact_tracking, ContactRunOptions};

fn run(sampled: bool) -> gendyn_robots::contact_examples::ContactRun {
    let scenario = contact_scenario("solo12", "stand_sway").unwrap();
    let options = ContactRunOptions {
        duration: 10.0,
        rate: 1000.0,
        sampled,
        baumgarte: if sampled {
            Baumgarte::for_sample_rate(1000.0)
        } else {
            Baumgarte::OFF
        },
    };
    let run = run_contact_tracking(&scenario, &options).unwrap();
    eprintln!(
        "sampled {sampled}: task {:.2e} contact {:.2e} margin {:.3} N, |τ|/limit {:.2e}, step {:.0} ns",
        run.max_task_residual(),
        run.max_contact_residual(),
        run.min_friction_margin(),
        run.torque_limit_ratio,
        run.control_step_ns_median
    );
    assert_eq!(run.actuators.len(), 12);
    assert_eq!(run.task_residual.len(), run.trajectory.len());
    run
}

#[test]
fn solo12_sways_its_base_on_four_feet_exactly() {
    let run = run(false);
    assert!(
        run.max_task_residual() <= 1e-8,
        "task {:e}",
        run.max_task_residual()
    );
    assert!(
        run.max_contact_residual() <= 1e-8,
        "feet {:e}",
        run.max_contact_residual()
    );
    assert!(
        run.min_friction_margin() > 0.0,
        "margin {}",
        run.min_friction_margin()
    );
    assert!(run.torque_limit_ratio < 1.0);
    // The base really moves: 2 cm of height at t = 0.5 s (a quarter period).
    let k = run
        .trajectory
        .times()
        .iter()
        .position(|t| (t - 0.5).abs() < 1e-9)
        .unwrap();
    let z0 = run.trajectory.motion.q(0)[2];
    assert!((run.trajectory.motion.q(k)[2] - z0 - 0.02).abs() < 1e-8);
}

#[test]
fn solo12_sways_its_base_sampled_at_1khz() {
    let run = run(true);
    assert!(
        run.max_task_residual() <= 1e-4,
        "task {:e}",
        run.max_task_residual()
    );
    assert!(
        run.max_contact_residual() <= 1e-4,
        "feet {:e}",
        run.max_contact_residual()
    );
    assert!(
        run.min_friction_margin() > 0.0,
        "margin {}",
        run.min_friction_margin()
    );
}

#[test]
fn unknown_scenarios_name_the_shipped_ones() {
    let e = contact_scenario("solo12", "moonwalk").unwrap_err();
    assert!(
        e.contains("moonwalk") && e.contains("solo12 stand_sway"),
        "{e}"
    );
}

#[test]
fn talos_moves_its_centre_of_mass_in_double_support() {
    // Two flat soles (16-face wrench cones), the centre of mass on its circle, the torso
    // upright, a posture for the 32 other degrees of freedom; 1 s of the 5 s turn.
    let scenario = contact_scenario("talos", "double_support_com").unwrap();
    let options = ContactRunOptions {
        duration: 1.0,
        rate: 1000.0,
        sampled: false,
        baumgarte: Baumgarte::OFF,
    };
    let run = run_contact_tracking(&scenario, &options).unwrap();
    eprintln!(
        "talos: task {:.2e} contact {:.2e} margin {:.3} N, |τ|/limit {:.3}",
        run.max_task_residual(),
        run.max_contact_residual(),
        run.min_friction_margin(),
        run.torque_limit_ratio
    );
    assert!(
        run.max_task_residual() <= 1e-8,
        "task {:e}",
        run.max_task_residual()
    );
    assert!(
        run.max_contact_residual() <= 1e-8,
        "soles {:e}",
        run.max_contact_residual()
    );
    assert!(
        run.min_friction_margin() > 0.0,
        "margin {}",
        run.min_friction_margin()
    );
    assert!(run.torque_limit_ratio < 1.0, "{}", run.torque_limit_ratio);
    // The posture holds the arms: the left shoulder stays within 0.05 rad of half-sitting.
    let model = &scenario.model;
    let joint = model
        .joints()
        .iter()
        .find(|j| j.name == "arm_left_2_joint")
        .unwrap();
    let k = run.trajectory.len() - 1;
    let moved = (run.trajectory.motion.q(k)[joint.idx_q] - scenario.q0[joint.idx_q]).abs();
    assert!(moved < 0.05, "arm_left_2_joint moved {moved} rad");
}
