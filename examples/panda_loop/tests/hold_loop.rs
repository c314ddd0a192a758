//! The loop does what it says, checked against what it did not compute itself: the generic
//! model's kinematics and dynamics, the constraint's closed form, and the sample-rate trend.

use gendyn::nalgebra::Vector3;
use gendyn::{Dynamics, DynamicsError, Model, ModelDynamics};
use gendyn_example_panda_loop::{run, HoldLoop, LoopSettings, Panda};

fn generic_panda() -> ModelDynamics {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/urdf/panda.urdf");
    ModelDynamics::new(Model::from_urdf_file(path).unwrap())
}

#[test]
fn the_generic_model_sees_the_hand_on_the_sine() {
    let settings = LoopSettings {
        duration: 2.0,
        ..LoopSettings::default()
    };
    let summary = run(&settings).unwrap();
    let p = &summary.params;
    // At t = 2 s (ω t = 4 rad) the hand is 7.6 cm below its start, x and y held.
    let expected = Vector3::new(p.x0, p.y0, p.z0 + 0.1 * 4.0f64.sin());
    // (The loop's clock sums 2000 periods: equal to rounding.)
    assert!((summary.target - expected).norm() < 1e-12);
    let mut generic = generic_panda();
    let hand = generic
        .link_placement(summary.q.as_slice(), "panda_hand")
        .unwrap()
        .translation();
    assert!(
        (hand - expected).norm() < 1e-5,
        "hand {hand:?}, expected {expected:?}"
    );
    assert!(
        (hand - summary.hand).norm() < 1e-12,
        "generated and generic kinematics"
    );
    assert!(summary.max_residual < 1e-5, "{}", summary.max_residual);
    assert!(
        summary.max_torque_ratio < 1.0,
        "{}",
        summary.max_torque_ratio
    );
}

#[test]
fn the_plant_moves_as_the_generic_forward_dynamics_says() {
    let mut control = HoldLoop::new(&LoopSettings::default()).unwrap();
    for _ in 0..300 {
        control.step().unwrap();
    }
    let (q, qd) = (control.q, control.qd);
    let tau = [3.0, -20.0, 1.0, 10.0, 0.5, 2.0, -0.3];
    let ours = Panda::forward_dynamics(&q, &qd, &tau.into());
    let mut generic = generic_panda();
    let mut qdd = [0.0; 7];
    generic
        .forward_dynamics(q.as_slice(), qd.as_slice(), &tau, &mut qdd)
        .unwrap();
    for i in 0..7 {
        assert!(
            (ours[i] - qdd[i]).abs() < 1e-9 * (1.0 + qdd[i].abs()),
            "{ours:?} vs {qdd:?}"
        );
    }
}

#[test]
fn a_faster_loop_tracks_tighter() {
    let residual = |rate_hz| {
        let settings = LoopSettings {
            rate_hz,
            duration: 1.0,
            ..LoopSettings::default()
        };
        run(&settings).unwrap().max_residual
    };
    let (slow, fast) = (residual(500.0), residual(2000.0));
    // Observed ≈ 50× tighter for 4× the rate (the hold's error and the Baumgarte gains both
    // scale with the period); at least the 16× of a second-order trend.
    eprintln!("500 Hz: {slow:e} m, 2 kHz: {fast:e} m");
    assert!(fast < slow / 16.0, "500 Hz: {slow:e} m, 2 kHz: {fast:e} m");
}

#[test]
fn bad_settings_name_the_setting() {
    let settings = LoopSettings {
        rate_hz: 0.0,
        ..LoopSettings::default()
    };
    match HoldLoop::new(&settings) {
        Err(DynamicsError::InvalidArgument { name, .. }) => assert_eq!(name, "rate_hz"),
        other => panic!("expected an error naming rate_hz, got {other:?}"),
    }
}
