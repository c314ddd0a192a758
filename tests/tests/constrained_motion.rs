//! Explicit constrained motion with non-ideal forces (docs/theory.md §4): the stacked form of
//! seed eq. 29 and the closed form (the tracking law with `P = M`, `τ₀ = F_ni`) agree; a
//! four-bar linkage (planar3 + loop closure) simulated with joint friction as the
//! non-ideal force loses exactly the energy that friction dissipates.

use gendyn_control::simulate::{simulate, ControlMode, Plant, SimOptions};
use gendyn_control::tracking::{
    consistent_state, constrained_acceleration_stacked, TrackingLaw, TrackingOptions,
};
use gendyn_core::{Constraint, ConstraintBuffers, ConstraintState, Dynamics, ModelDynamics};
use gendyn_tests::TestRng;

#[test]
fn stacked_and_closed_forms_agree() {
    let mut rng = TestRng::new(21);
    let cases: [(&str, Box<dyn Constraint>, usize); 3] = [
        ("four_bar", Box::new(gendyn_robots::Planar3FourBar), 2),
        ("knife_edge", Box::new(gendyn_robots::Planar3KnifeEdge), 0),
        ("circle", Box::new(gendyn_robots::PandaCircle), 5),
    ];
    for (name, mut con, p) in cases {
        let n = con.nv();
        let mut robot: Box<dyn Dynamics> = if n == 3 {
            Box::new(gendyn_robots::Planar3)
        } else {
            Box::new(gendyn_robots::Panda)
        };
        let m = con.rows();
        let mut law = TrackingLaw::new(n, m, TrackingOptions::default()).unwrap();
        for _ in 0..10 {
            let (q, qd) = (rng.vector(n, 1.5), rng.vector(n, 1.0));
            let (tau, f) = (rng.vector(n, 5.0), rng.vector(n, 2.0));
            let params: Vec<f64> = (0..p).map(|_| rng.range(0.2, 0.8)).collect();
            let mut out = ConstraintBuffers::new(con.as_ref());
            con.evaluate(
                &ConstraintState::new(&q, &qd, 0.5, &params),
                &mut out.terms(),
            )
            .unwrap();
            let (mut mm, mut h) = (vec![0.0; n * n], vec![0.0; n]);
            robot.mass_matrix(&q, &mut mm).unwrap();
            robot.nonlinear_effects(&q, &qd, &mut h).unwrap();
            let mut stacked = vec![0.0; n];
            constrained_acceleration_stacked(n, m, &mm, &h, &tau, &out.a, &out.b, &f, &mut stacked)
                .unwrap();
            let mut applied = vec![0.0; n];
            law.control(
                &mm,
                &h,
                Some(&tau),
                &out.a,
                &out.b,
                None,
                Some(&f),
                &mut applied,
            )
            .unwrap();
            let closed = law.acceleration();
            let scale = stacked.iter().fold(1.0f64, |s, x| s.max(x.abs()));
            let d = stacked
                .iter()
                .zip(closed)
                .fold(0.0f64, |w, (x, y)| w.max((x - y).abs()));
            assert!(d < 1e-9 * scale, "{name}: stacked vs closed form {d:e}");
            // Both satisfy A q̈ = b.
            let res = (0..m)
                .map(|i| (0..n).map(|k| out.a[i + m * k] * stacked[k]).sum::<f64>() - out.b[i])
                .fold(0.0f64, |w, x| w.max(x.abs()));
            assert!(res < 1e-9 * scale, "{name}: residual {res:e}");
        }
    }
}

#[test]
fn four_bar_with_joint_friction_loses_the_work_of_friction() {
    // planar3 pinned at its tip: a four-bar. Horizontal plane, so gravity does no work; the
    // only non-ideal force is joint friction F_ni = −c q̇ (ideal constraint forces do no work
    // on a scleronomic closed chain).
    let q0 = [0.9, -1.4, -1.1];
    let mut generic = ModelDynamics::new(gendyn_robots::PLANAR3.model().unwrap());
    let tip = generic.link_placement(&q0, "tip").unwrap().trans.0;
    let params = [tip[0], tip[1]];
    let mut con = gendyn_robots::Planar3FourBar;
    let (mut q, mut qd) = (q0.to_vec(), vec![2.0, 0.0, 0.0]);
    consistent_state(
        &mut con,
        &ConstraintState::new(&[], &[], 0.0, &params),
        &mut q,
        &mut qd,
        1e-13,
        20,
    )
    .unwrap();
    let c = 0.05;
    let mut model = gendyn_robots::Planar3;
    let mut law = TrackingLaw::new(3, 2, TrackingOptions::default()).unwrap();
    let mut out = ConstraintBuffers::new(&con);
    let (mut mm, mut h, mut f) = (vec![0.0; 9], vec![0.0; 3], vec![0.0; 3]);
    // The "controller" is the constraint: it returns the constraint torque Q_c (= Aᵀλ +
    // N F_ni) and the plant, unconstrained, integrates M q̈ = Q_c − h.
    let mut constraint_force = |t: f64, q: &[f64], qd: &[f64], tau: &mut [f64]| {
        con.evaluate(&ConstraintState::new(q, qd, t, &params), &mut out.terms())?;
        model.mass_matrix_and_nonlinear_effects(q, qd, &mut mm, &mut h)?;
        for i in 0..3 {
            f[i] = -c * qd[i];
        }
        law.control(&mm, &h, None, &out.a, &out.b, None, Some(&f), tau)
    };
    let mut robot = gendyn_robots::Planar3;
    let mut plant = Plant::new(&mut robot);
    plant.clamp_torque = false;
    let options = SimOptions {
        dt: 1e-3,
        duration: 3.0,
        mode: ControlMode::Continuous,
        log_every: 1,
    };
    let tr = simulate(&mut plant, &mut constraint_force, &q, &qd, &options).unwrap();
    let mut energy = |k: usize| {
        generic
            .kinetic_energy(tr.motion.q(k), tr.motion.qd(k))
            .unwrap()
    };
    // Work of friction, ∫ q̇ᵀ F_ni dt = −c ∫ |q̇|² dt, by Simpson's rule on the 1 ms log.
    let power: Vec<f64> = (0..tr.len())
        .map(|k| -c * tr.motion.qd(k).iter().map(|x| x * x).sum::<f64>())
        .collect();
    let steps = power.len() - 1;
    assert_eq!(steps % 2, 0);
    let work: f64 = (0..steps / 2)
        .map(|i| options.dt / 3.0 * (power[2 * i] + 4.0 * power[2 * i + 1] + power[2 * i + 2]))
        .sum();
    let (e0, e1) = (energy(0), energy(steps));
    println!(
        "four-bar: E(0) = {e0:.6} J, E(3 s) = {e1:.6} J, ΔE = {:.6e} J, friction work = {work:.6e} J, mismatch {:.1e} J",
        e1 - e0,
        (e1 - e0) - work
    );
    assert!(work < -1e-3, "friction must dissipate");
    assert!(
        ((e1 - e0) - work).abs() < 1e-6 * e0.max(1.0),
        "ΔE {} vs work {work}",
        e1 - e0
    );
    // And the loop stayed closed.
    let mut out = ConstraintBuffers::new(&con);
    con.evaluate(
        &ConstraintState::new(tr.motion.q(steps), tr.motion.qd(steps), 3.0, &params),
        &mut out.terms(),
    )
    .unwrap();
    assert!(out.phi.iter().all(|x| x.abs() < 1e-9), "{:?}", out.phi);
}
