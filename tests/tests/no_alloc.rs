//! The generic path allocates nothing per call once its `Work` exists. A counting global
//! allocator in this test binary counts allocations made by the current thread only (the
//! harness runs tests on parallel threads).

use gendyn_core::allocation_count::{allocations_on_this_thread, CountingAllocator};
use gendyn_core::{Dynamics, JacobianFrame, ModelDynamics};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn generic_dynamics_calls_do_not_allocate() {
    for robot in gendyn_robots::ALL {
        let model = robot.model().unwrap();
        let n = model.nv();
        let q: Vec<f64> = if model.is_one_coordinate_per_joint() {
            (0..n).map(|i| 0.3 * i as f64 - 0.5).collect()
        } else {
            gendyn_core::configuration::random_configuration(
                &model,
                &mut gendyn_core::random::SplitMix64::new(3),
            )
        };
        let mut d = ModelDynamics::new(model);
        let qd: Vec<f64> = (0..n).map(|i| 0.2 - 0.1 * i as f64).collect();
        let (mut m, mut c) = (vec![0.0; n * n], vec![0.0; n * n]);
        let (mut v, mut w) = (vec![0.0; n], vec![0.0; n]);
        let mut jac = vec![0.0; 6 * n];
        let link = d.model().frames().last().unwrap().name.clone();
        // The forward-dynamics derivatives size their scratch on their first call.
        let mut minv = vec![0.0; n * n];
        d.forward_dynamics_derivatives(&q, &qd, &qd, &mut m, &mut c, &mut minv)
            .unwrap();
        let before = allocations_on_this_thread();
        for _ in 0..100 {
            d.mass_matrix(&q, &mut m).unwrap();
            d.nonlinear_effects(&q, &qd, &mut v).unwrap();
            d.gravity_torque(&q, &mut v).unwrap();
            d.inverse_dynamics(&q, &qd, &qd, &mut v).unwrap();
            d.forward_dynamics(&q, &qd, &v, &mut w).unwrap();
            d.coriolis_matrix(&q, &qd, &mut c).unwrap();
            d.inverse_dynamics_derivatives(&q, &qd, &qd, &mut m, &mut c)
                .unwrap();
            d.forward_dynamics_derivatives(&q, &qd, &qd, &mut m, &mut c, &mut minv)
                .unwrap();
            d.mass_matrix_derivative(&q, &qd, &mut m).unwrap();
            d.link_placement(&q, &link).unwrap();
            d.link_jacobian(&q, &link, [0.1, 0.0, 0.0], JacobianFrame::Local, &mut jac)
                .unwrap();
            d.kinetic_energy(&q, &qd).unwrap();
            d.potential_energy(&q).unwrap();
        }
        let during = allocations_on_this_thread() - before;
        assert_eq!(
            during, 0,
            "{}: {during} allocations in 100 rounds of calls",
            robot.name
        );
        // The counter works: an allocation is seen.
        let before = allocations_on_this_thread();
        std::hint::black_box(vec![0u8; 16]);
        assert_eq!(allocations_on_this_thread() - before, 1);
    }
}

#[test]
fn generated_kernel_calls_do_not_allocate() {
    use gendyn_core::nalgebra::SVector;
    use gendyn_robots::Panda;
    let mut robot = Panda;
    let q = SVector::<f64, 7>::from_column_slice(&[0.1, -0.4, 0.2, -1.9, 0.3, 1.4, 0.6]);
    let qd = SVector::<f64, 7>::from_element(0.3);
    let (mut m, mut c) = ([0.0; 49], [0.0; 49]);
    let (mut v, mut w) = ([0.0; 7], [0.0; 7]);
    let before = allocations_on_this_thread();
    let mut acc = 0.0;
    for _ in 0..1000 {
        acc += Panda::mass_matrix(&q)[(0, 0)];
        acc += Panda::nonlinear_effects(&q, &qd)[0];
        acc += Panda::gravity_torque(&q)[1];
        acc += Panda::inverse_dynamics(&q, &qd, &qd)[2];
        acc += Panda::forward_dynamics(&q, &qd, &qd)[3];
        acc += Panda::coriolis_matrix(&q, &qd)[(1, 2)];
        acc += Panda::path_coefficients(&q, &qd, &qd).1[4];
        acc += Panda::link_panda_hand(&q).0.trans.0[2];
        robot.mass_matrix(q.as_slice(), &mut m).unwrap();
        robot
            .inverse_dynamics(q.as_slice(), qd.as_slice(), qd.as_slice(), &mut v)
            .unwrap();
        robot
            .forward_dynamics(q.as_slice(), qd.as_slice(), &v, &mut w)
            .unwrap();
        robot
            .coriolis_matrix(q.as_slice(), qd.as_slice(), &mut c)
            .unwrap();
        let (mut d1, mut d2) = ([0.0; 49], [0.0; 49]);
        robot
            .inverse_dynamics_derivatives(
                q.as_slice(),
                qd.as_slice(),
                qd.as_slice(),
                &mut d1,
                &mut d2,
            )
            .unwrap();
        robot
            .forward_dynamics_derivatives(q.as_slice(), qd.as_slice(), &v, &mut d1, &mut d2, &mut m)
            .unwrap();
        robot
            .mass_matrix_derivative(q.as_slice(), qd.as_slice(), &mut c)
            .unwrap();
    }
    let during = allocations_on_this_thread() - before;
    std::hint::black_box(acc);
    assert_eq!(
        during, 0,
        "{during} allocations in 1000 rounds of generated kernel calls"
    );
}

#[test]
fn constraint_evaluation_does_not_allocate() {
    use gendyn_core::constraint::DerivativeBuffers;
    use gendyn_core::{Constraint, ConstraintBuffers, ConstraintState};
    for c in &gendyn_robots::ALL_CONSTRAINTS {
        let (_, set) = gendyn_tests::shipped_constraint_set(c);
        let interpreted: Box<dyn Constraint> = Box::new(gendyn_codegen::Interpreted::new(&set));
        let generated = gendyn_robots::generated_constraint(c.robot, c.name).unwrap();
        for mut con in [interpreted, generated] {
            let n = con.nv();
            let q: Vec<f64> = (0..n).map(|i| 0.3 * i as f64 - 0.5).collect();
            let p = vec![0.4; con.parameter_count()];
            let r = vec![0.1; con.reference_count()];
            let state = ConstraintState::new(&q, &q, 0.2, &p).with_reference(&r, &r, &r);
            let mut out = ConstraintBuffers::new(con.as_ref());
            let mut d = DerivativeBuffers::new(con.as_ref());
            let before = allocations_on_this_thread();
            for _ in 0..100 {
                con.evaluate(&state, &mut out.terms()).unwrap();
                con.derivatives(&state, &mut d.terms()).unwrap();
            }
            let during = allocations_on_this_thread() - before;
            assert_eq!(during, 0, "{}: {during} allocations", c.name);
        }
    }
}

#[test]
fn tracking_control_step_does_not_allocate() {
    use gendyn_control::tracking::{Baumgarte, Tracker, TrackerOptions};
    use gendyn_core::nalgebra::Const;
    use gendyn_core::ConstraintState;
    let (mut robot, mut circle) = (gendyn_robots::Panda, gendyn_robots::PandaCircle);
    let mut tracker = Tracker::<Const<7>, Const<3>>::fixed(
        &robot,
        &circle,
        TrackerOptions {
            baumgarte: Baumgarte {
                alpha: 10.0,
                beta: 10.0,
                gamma: 0.0,
            },
            fused_kernels: true,
            ..TrackerOptions::default()
        },
    )
    .unwrap();
    let q = [0.1, -0.4, 0.2, -1.9, 0.3, 1.4, 0.6];
    let qd = [0.3; 7];
    let params = [0.1, 1.5, 0.4, 0.0, 0.5];
    let before = allocations_on_this_thread();
    let mut acc = 0.0;
    for k in 0..1000 {
        let state = ConstraintState::new(&q, &qd, 1e-3 * k as f64, &params);
        acc += tracker.control(&mut robot, &mut circle, &state).unwrap()[0];
    }
    let during = allocations_on_this_thread() - before;
    std::hint::black_box(acc);
    assert_eq!(during, 0, "{during} allocations in 1000 control steps");
}

#[test]
fn dcal_control_step_does_not_allocate() {
    use gendyn_control::dcal::{DcalGains, DcalLaw};
    use gendyn_core::nalgebra::SVector;
    let mut robot = gendyn_robots::Panda;
    let law = DcalLaw::new(
        &robot,
        DcalGains::<7>::diagonal(100.0, 10.0, 5.0, 1.0, 5.0, 0.1),
    )
    .unwrap();
    let q = SVector::<f64, 7>::from([0.1, -0.4, 0.2, -1.9, 0.3, 1.4, 0.6]);
    let qd = SVector::<f64, 7>::repeat(0.3);
    let before = allocations_on_this_thread();
    let mut acc = 0.0;
    for k in 0..1000 {
        let q_des = q.add_scalar(1e-4 * k as f64);
        acc += law
            .control(&mut robot, &q, &qd, &q_des, &qd, &qd)
            .unwrap()
            .tau[0];
    }
    let during = allocations_on_this_thread() - before;
    std::hint::black_box(acc);
    assert_eq!(during, 0, "{during} allocations in 1000 DCAL steps");
}

#[test]
fn a_contact_control_step_does_not_allocate() {
    // Solo-12 on four point feet: contact rows (from the generated link motion), M and h,
    // the underactuated law (M factored along the velocity tree, or the generated law) and
    // (after its first solve sized the simplex) the friction-margin LP.
    for generated in [false, true] {
        contact_step_without_allocation(generated);
    }
}

fn contact_step_without_allocation(generated: bool) {
    use gendyn_control::tracking::{FrictionMargin, UnderactuatedLaw, UnderactuatedOptions};
    use gendyn_core::{Constraint, ConstraintBuffers, ConstraintState};
    let solo = gendyn_robots::by_name("solo12").unwrap();
    let q = solo.named_configuration("standing").unwrap();
    let fixture = gendyn_tests::SoloStance::new(&q, &[0.0; 18], 0.6);
    let (n, p, b, a_t) = (fixture.n, fixture.p, fixture.b, fixture.a_t);
    let mut stance = fixture
        .stance
        .with_link_motion(
            solo.link_motion(&["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"])
                .unwrap(),
        )
        .unwrap();
    let mut terms = ConstraintBuffers::new(&stance);
    let mut dynamics = ModelDynamics::new(solo.model().unwrap());
    let (mut m, mut h) = (vec![0.0; n * n], vec![0.0; n]);
    let b_t = [0.1, 0.0, -0.2, 0.0, 0.1, 0.0];
    let options = UnderactuatedOptions {
        velocity_parents: Some(solo.model().unwrap().velocity_parents()),
        ..UnderactuatedOptions::default()
    };
    let mut law = UnderactuatedLaw::new(n, p, 12, 6, options).unwrap();
    if generated {
        let kernel = solo
            .underactuated_law(&gendyn_tests::SOLO12_FEET, 3, &["base_link"], 6)
            .unwrap();
        law = law.with_kernel(kernel).unwrap();
    }
    let mut cone = vec![0.0; stance.cone_rows() * 12];
    stance.cone_matrix(&mut cone).unwrap();
    let mut margin = FrictionMargin::new(n, p, 12, &cone, 1e4).unwrap();
    let v = vec![0.05; n];
    let mut tau = vec![0.0; p];
    let mut step = |tau: &mut [f64]| {
        stance
            .evaluate(&ConstraintState::new(&q, &v, 0.0, &[]), &mut terms.terms())
            .unwrap();
        dynamics
            .mass_matrix_and_nonlinear_effects(&q, &v, &mut m, &mut h)
            .unwrap();
        law.run(
            &m,
            &h,
            &b,
            &terms.a,
            &terms.b,
            &a_t,
            &b_t,
            gendyn_control::tracking::Secondary::None,
            tau,
        )
        .unwrap();
        margin.solve(&law, &b, &terms.a, None, tau).unwrap();
    };
    step(&mut tau);
    let before = allocations_on_this_thread();
    for _ in 0..20 {
        step(&mut tau);
    }
    let during = allocations_on_this_thread() - before;
    assert_eq!(during, 0, "generated law: {generated}");
    assert_eq!(law.ran_generated(), generated);
}
