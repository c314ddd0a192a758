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
