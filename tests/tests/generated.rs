//! Generated kernels (robots/build.rs → gendyn-codegen) against the Pinocchio reference
//! JSON and against the generic path, for every shipped robot; operation counts against
//! CasADi's; deterministic generation.

use gendyn_codegen::{BatchKernel, Robot};
use gendyn_core::algo::{jacobian_from_world, JacobianFrame};
use gendyn_core::{Dynamics, ModelDynamics};
use gendyn_tests::{
    deviation, jacobian_to_ours, joint_permutation, load_reference, matrix_to_ours, to_ours,
    TestRng,
};

const TOL: f64 = 1e-10;

fn assert_close(what: &str, ours: &[f64], theirs: &[f64]) {
    let d = deviation(ours, theirs);
    assert!(
        d <= TOL,
        "{what}: deviates by {d:.3e}\n ours {ours:?}\n ref  {theirs:?}"
    );
}

#[test]
fn generated_kernels_match_the_reference_json() {
    // Floating-base robots: tests/tests/floating_base.rs.
    for robot in gendyn_robots::ALL.iter().filter(|r| r.is_fixed_base()) {
        let model = robot.model().unwrap();
        let reference = load_reference(robot.name);
        let perm = joint_permutation(&model, &reference);
        let n = model.nv();
        let mut gen = (robot.generated)();
        let (mut m, mut v, mut kin) = (vec![0.0; n * n], vec![0.0; n], vec![0.0; 12 + 6 * n]);
        let mut jac = vec![0.0; 6 * n];
        for (k, s) in reference.states.iter().enumerate() {
            let at = |what: &str| format!("{} state {k}: generated {what}", robot.name);
            let (q, qd, qdd, tau_in) = (
                to_ours(&perm, &s.q),
                to_ours(&perm, &s.qd),
                to_ours(&perm, &s.qdd),
                to_ours(&perm, &s.tau_in),
            );
            gen.mass_matrix(&q, &mut m).unwrap();
            let m_ref = matrix_to_ours(&perm, &s.m);
            assert_close(&at("M"), &m, &m_ref);
            gen.nonlinear_effects(&q, &qd, &mut v).unwrap();
            assert_close(&at("h"), &v, &to_ours(&perm, &s.h));
            gen.gravity_torque(&q, &mut v).unwrap();
            assert_close(&at("g"), &v, &to_ours(&perm, &s.g));
            gen.inverse_dynamics(&q, &qd, &qdd, &mut v).unwrap();
            assert_close(&at("rnea"), &v, &to_ours(&perm, &s.tau));
            gen.forward_dynamics(&q, &qd, &tau_in, &mut v).unwrap();
            assert_close(&at("aba"), &v, &to_ours(&perm, &s.aba));
            for link in robot.generated_links {
                assert!((robot.link_kinematics)(link, &q, &mut kin));
                let r = &s.placements[*link];
                let theirs = r.to_array();
                assert_close(&at(&format!("placement of {link}")), &kin[..12], &theirs);
                let placement =
                    gendyn_core::spatial::Transform::from_array(kin[..12].try_into().unwrap());
                for frame in [
                    JacobianFrame::Local,
                    JacobianFrame::World,
                    JacobianFrame::LocalWorldAligned,
                ] {
                    jacobian_from_world(&placement, [0.0; 3], frame, &kin[12..], &mut jac).unwrap();
                    let j_ref = jacobian_to_ours(&perm, &s.jacobians[*link][frame.name()]);
                    assert_close(
                        &at(&format!("{} Jacobian of {link}", frame.name())),
                        &jac,
                        &j_ref,
                    );
                }
            }
        }
    }
}

#[test]
fn generated_kernels_match_the_generic_path() {
    let mut rng = TestRng::new(11);
    for robot in gendyn_robots::ALL {
        let model = robot.model().unwrap();
        let n = model.nv();
        let mut gen = (robot.generated)();
        let mut generic = ModelDynamics::new(model.clone());
        let mut worst = 0.0f64;
        for _ in 0..50 {
            let q = if model.is_one_coordinate_per_joint() {
                rng.vector(n, 3.0)
            } else {
                gendyn_core::configuration::random_configuration(&model, &mut rng)
            };
            let (qd, qdd) = (rng.vector(n, 2.0), rng.vector(n, 4.0));
            let (mut a, mut b) = (vec![0.0; n * n], vec![0.0; n * n]);
            let mut check = |what: &str, x: &[f64], y: &[f64]| {
                worst = worst.max(deviation(x, y));
                assert_close(&format!("{}: {what}", robot.name), x, y);
            };
            gen.mass_matrix(&q, &mut a).unwrap();
            generic.mass_matrix(&q, &mut b).unwrap();
            check("M", &a, &b);
            let (mut x, mut y) = (vec![0.0; n], vec![0.0; n]);
            gen.nonlinear_effects(&q, &qd, &mut x).unwrap();
            generic.nonlinear_effects(&q, &qd, &mut y).unwrap();
            check("h", &x, &y);
            gen.gravity_torque(&q, &mut x).unwrap();
            generic.gravity_torque(&q, &mut y).unwrap();
            check("g", &x, &y);
            gen.inverse_dynamics(&q, &qd, &qdd, &mut x).unwrap();
            generic.inverse_dynamics(&q, &qd, &qdd, &mut y).unwrap();
            check("rnea", &x, &y);
            gen.forward_dynamics(&q, &qd, &qdd, &mut x).unwrap();
            generic.forward_dynamics(&q, &qd, &qdd, &mut y).unwrap();
            check("aba", &x, &y);
            if gen.coriolis_matrix(&q, &qd, &mut a).is_ok() {
                generic.coriolis_matrix(&q, &qd, &mut b).unwrap();
                check("C", &a, &b);
            }
            // The link kernels against the generic kinematics.
            let mut kin = vec![0.0; 12 + 6 * n];
            for link in robot.generated_links {
                assert!((robot.link_kinematics)(link, &q, &mut kin));
                let p = generic.link_placement(&q, link).unwrap();
                let ours = p.to_array();
                check("placement", &kin[..12], &ours);
                let mut j = vec![0.0; 6 * n];
                generic
                    .link_jacobian(&q, link, [0.0; 3], JacobianFrame::World, &mut j)
                    .unwrap();
                check("world jacobian", &kin[12..], &j);
            }
        }
        // Typically 0: the generated code performs the generic path's floating-point
        // operations in the same order, minus the ones folded away (x·0, x·1, x + 0).
        println!(
            "{}: generated vs generic, worst deviation {worst:.1e}",
            robot.name
        );
    }
}

#[test]
fn path_coefficients_are_m_gamma_prime_and_friends() {
    use gendyn_core::nalgebra::{SMatrix, SVector};
    use gendyn_robots::Panda;
    let model = gendyn_robots::PANDA.model().unwrap();
    let mut generic = ModelDynamics::new(model);
    let mut rng = TestRng::new(12);
    for _ in 0..20 {
        let g0 = SVector::<f64, 7>::from_column_slice(&rng.vector(7, 2.0));
        let g1 = SVector::<f64, 7>::from_column_slice(&rng.vector(7, 1.0));
        let g2 = SVector::<f64, 7>::from_column_slice(&rng.vector(7, 1.0));
        let (a, b, c) = Panda::path_coefficients(&g0, &g1, &g2);
        let m = SMatrix::<f64, 7, 7>::from_column_slice(
            generic.mass_matrix_owned(g0.as_slice()).unwrap().as_slice(),
        );
        let mut cm = [0.0; 49];
        generic
            .coriolis_matrix(g0.as_slice(), g1.as_slice(), &mut cm)
            .unwrap();
        let cm = SMatrix::<f64, 7, 7>::from_column_slice(&cm);
        let mut g = [0.0; 7];
        generic.gravity_torque(g0.as_slice(), &mut g).unwrap();
        assert_close("a = M γ′", a.as_slice(), (m * g1).as_slice());
        assert_close(
            "b = M γ″ + C(γ, γ′) γ′",
            b.as_slice(),
            (m * g2 + cm * g1).as_slice(),
        );
        assert_close("c = g(γ)", c.as_slice(), &g);
        // The generic model's one-pass algorithm, against the same independent terms.
        let (mut ga, mut gb, mut gc) = ([0.0; 7], [0.0; 7], [0.0; 7]);
        generic
            .path_coefficients(
                g0.as_slice(),
                g1.as_slice(),
                g2.as_slice(),
                &mut ga,
                &mut gb,
                &mut gc,
            )
            .unwrap();
        assert_close("generic a = M γ′", &ga, (m * g1).as_slice());
        assert_close("generic b", &gb, (m * g2 + cm * g1).as_slice());
        assert_close("generic c = g(γ)", &gc, &g);
    }
}

/// The generic one-pass path coefficients on a floating base (Solo-12, unit quaternion):
/// `a = M γ′`, `b = RNEA(γ, γ′, γ″) − g`, `c = g` from CRBA and RNEA calls.
#[test]
fn generic_path_coefficients_hold_on_a_floating_base() {
    let model = gendyn_robots::by_name("solo12").unwrap().model().unwrap();
    let (nq, n) = (model.nq(), model.nv());
    let mut rng = gendyn_core::random::SplitMix64::new(5);
    let mut d = ModelDynamics::new(model);
    for _ in 0..10 {
        let q = gendyn_core::configuration::random_configuration(d.model(), &mut rng);
        assert_eq!(q.len(), nq);
        let (g1, g2) = (rng.vector(n, 1.0), rng.vector(n, 1.0));
        let (mut a, mut b, mut c) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        d.path_coefficients(&q, &g1, &g2, &mut a, &mut b, &mut c)
            .unwrap();
        let mut m = vec![0.0; n * n];
        d.mass_matrix(&q, &mut m).unwrap();
        let m_g1: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|k| m[i + k * n] * g1[k]).sum())
            .collect();
        let (mut g, mut tau) = (vec![0.0; n], vec![0.0; n]);
        d.gravity_torque(&q, &mut g).unwrap();
        d.inverse_dynamics(&q, &g1, &g2, &mut tau).unwrap();
        let tau_minus_g: Vec<f64> = tau.iter().zip(&g).map(|(t, g)| t - g).collect();
        assert_close("a = M γ′", &a, &m_g1);
        assert_close("b = RNEA − g", &b, &tau_minus_g);
        assert_close("c = g", &c, &g);
    }
}

#[test]
fn fused_mass_matrix_and_h_equal_the_separate_kernels_and_share_work() {
    use gendyn_core::nalgebra::SVector;
    use gendyn_robots::Panda;
    let mut rng = TestRng::new(14);
    for _ in 0..20 {
        let q = SVector::<f64, 7>::from_column_slice(&rng.vector(7, 2.0));
        let qd = SVector::<f64, 7>::from_column_slice(&rng.vector(7, 1.0));
        let (m, h) = Panda::mass_matrix_and_nonlinear_effects(&q, &qd);
        assert_close("fused M", m.as_slice(), Panda::mass_matrix(&q).as_slice());
        assert_close(
            "fused h",
            h.as_slice(),
            Panda::nonlinear_effects(&q, &qd).as_slice(),
        );
    }
    let count = |k: &str| {
        Panda::OPERATION_COUNTS
            .iter()
            .find(|(n, _)| *n == k)
            .unwrap()
            .1
    };
    let (fused, m, h) = (
        count("mass_matrix_and_nonlinear_effects"),
        count("mass_matrix"),
        count("nonlinear_effects"),
    );
    println!("Panda fused M + h: {fused} ops (separately {m} + {h})");
    assert!(
        fused < m + h,
        "the fused kernel shares nothing: {fused} >= {m} + {h}"
    );
}

#[test]
fn panda_operation_counts_beat_casadi() {
    // CasADi SX of Pinocchio's algorithms on the same Panda structure (measured with the peer benchmarks, outside this repository):
    // M 1085, h 1195 arithmetic operations.
    let count = |k: &str| {
        gendyn_robots::Panda::OPERATION_COUNTS
            .iter()
            .find(|(n, _)| *n == k)
            .unwrap()
            .1
    };
    let (m, h) = (count("mass_matrix"), count("nonlinear_effects"));
    println!("Panda generated: M {m} ops (CasADi 1085), h {h} ops (CasADi 1195)");
    for (k, c) in gendyn_robots::Panda::OPERATION_COUNTS {
        println!("  {k:<32} {c:>6}");
    }
    assert!(m <= 1085, "M takes {m} ops");
    assert!(h <= 1195, "h takes {h} ops");
}

#[test]
fn generation_is_deterministic() {
    // The build script's output (another process) and two runs here are byte-identical.
    let path = format!("{}/../robots/urdf/panda.urdf", env!("CARGO_MANIFEST_DIR"));
    let gen = || {
        gendyn_robots::ALL_CONSTRAINTS
            .iter()
            .filter(|c| c.robot == "panda")
            .fold(
                [
                    BatchKernel::MassMatrix,
                    BatchKernel::InverseDynamics,
                    BatchKernel::ForwardDynamics,
                    BatchKernel::PathCoefficients,
                ]
                .into_iter()
                .fold(
                    Robot::from_urdf(&path)
                        .unwrap()
                        .name("Panda")
                        .links(["panda_hand", "panda_link8"])
                        .all_kernels(),
                    Robot::batch,
                ),
                |r, c| r.constraint(c.name, c.expression),
            )
            .generate()
            .unwrap()
            .source
    };
    let (a, b) = (gen(), gen());
    assert_eq!(a, b);
    let written = std::path::Path::new(gendyn_robots::GENERATED_DIR).join("panda.rs");
    assert_eq!(a, std::fs::read_to_string(written).unwrap());
}

#[test]
fn interpreter_evaluates_the_same_graphs() {
    let model = gendyn_robots::UR5.model().unwrap();
    let n = model.nv();
    let k = gendyn_codegen::kernels::inverse_dynamics(&model);
    let mut generic = ModelDynamics::new(model);
    let mut rng = TestRng::new(13);
    for _ in 0..10 {
        let x = rng.vector(3 * n, 2.0);
        let ours = k.evaluate(&x);
        let t = generic
            .inverse_dynamics_owned(&x[..n], &x[n..2 * n], &x[2 * n..])
            .unwrap();
        assert_close("interpreted RNEA", &ours, t.as_slice());
    }
}

#[test]
fn unknown_link_suggests_the_closest() {
    let path = format!("{}/../robots/urdf/panda.urdf", env!("CARGO_MANIFEST_DIR"));
    let e = Robot::from_urdf(&path)
        .unwrap()
        .links(["pand_hand"])
        .generate()
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "panda.urdf: unknown link `pand_hand`; did you mean `panda_hand`?"
    );
    let e = Robot::from_urdf(&path)
        .unwrap()
        .name("not a type")
        .generate()
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a valid Rust type name"), "{e}");
    // `reach_terms` would be the type `PandaReachTerms`, which the set `reach` already
    // brings (its terms struct).
    let rows = r#"position("panda_hand").x - 0.5"#;
    let e = Robot::from_urdf(&path)
        .unwrap()
        .constraint("reach", rows)
        .constraint("reach_terms", rows)
        .generate()
        .unwrap_err()
        .to_string();
    assert!(e.contains("colliding types `PandaReachTerms`"), "{e}");
}

#[test]
fn kernels_not_generated_are_errors_not_panics() {
    let mut ur5 = gendyn_robots::Ur5;
    let mut c = [0.0; 36];
    let e = ur5
        .coriolis_matrix(&[0.0; 6], &[0.0; 6], &mut c)
        .unwrap_err();
    assert!(
        e.to_string()
            .contains("without the `coriolis_matrix` kernel"),
        "{e}"
    );
    let e = ur5.mass_matrix(&[0.0; 5], &mut c).unwrap_err();
    assert!(e.to_string().contains("length 5, expected 6"), "{e}");
}

#[test]
fn links_that_would_share_a_kernel_name_are_refused_and_repeats_are_one_kernel() {
    let urdf = r#"<robot name="names">
  <link name="base"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a-b"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <link name="a-b"><inertial><mass value="1"/>
    <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <joint name="j2" type="fixed"><parent link="a-b"/><child link="a_b"/></joint>
  <link name="a_b"/>
  <joint name="j3" type="fixed"><parent link="a-b"/><child link="A_B"/></joint>
  <link name="A_B"/>
</robot>"#;
    let model = gendyn_core::Model::from_urdf_str(urdf, "names.urdf").unwrap();
    let e = Robot::from_model(model.clone(), "names.urdf")
        .links(["a-b", "a_b", "A_B"])
        .generate()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("links `a-b` and `a_b` would both be generated as `link_a_b`"),
        "{e}"
    );
    let source = Robot::from_model(model, "names.urdf")
        .links(["a-b", "a-b"])
        .generate()
        .unwrap()
        .source;
    assert_eq!(source.matches("pub fn link_a_b(").count(), 1);
}

#[test]
fn link_motion_groups_get_their_own_kernels_and_bad_groups_are_refused() {
    // A group is a subset of the links with its own link-motion kernel (the output of
    // those links alone); a group naming a link the robot was not given, or no link, is an
    // error naming the group.
    let path = format!("{}/../robots/urdf/panda.urdf", env!("CARGO_MANIFEST_DIR"));
    let robot = || {
        Robot::from_urdf(&path)
            .unwrap()
            .links(["panda_hand", "panda_link4"])
            .kernel(gendyn_codegen::OptionalKernel::LinkMotion)
    };
    let source = robot()
        .link_motion_group(["panda_link4"])
        .generate()
        .unwrap()
        .source;
    assert!(source.contains("pub const LINK_MOTIONS"), "no LINK_MOTIONS");
    assert!(
        source.contains("fn link_motions_1_checked("),
        "no group kernel"
    );
    let len = 18 + 6 * 7;
    assert!(
        source.contains(&format!("checked_output::<{len}>")),
        "the group kernel writes one link's {len} values"
    );
    for (group, needle) in [
        (
            vec!["panda_link5"],
            "`panda_link5` is not among the robot's links",
        ),
        (vec![], "has no links"),
    ] {
        let e = robot()
            .link_motion_group(group)
            .generate()
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("link motion group 1") && e.contains(needle),
            "{e}"
        );
    }
}

#[test]
fn underactuated_laws_are_generated_for_their_structure_and_bad_ones_are_refused() {
    // A law per contact and task structure, listed in UNDERACTUATED_LAWS; the structure's
    // zeros drop out (a task on the first link reads one coordinate, fewer operations than
    // a task on every coordinate); unknown or repeated links and empty row sets are errors
    // naming the law.
    let path = format!("{}/../robots/urdf/panda.urdf", env!("CARGO_MANIFEST_DIR"));
    let robot = || Robot::from_urdf(&path).unwrap();
    let count = |task: &[&str]| {
        let generated = robot()
            .underactuated_law(["panda_hand"], 3, task.iter().copied(), 1)
            .generate()
            .unwrap();
        assert!(generated.source.contains("pub const UNDERACTUATED_LAWS"));
        assert!(generated.source.contains("fn underactuated_law_checked("));
        generated
            .operation_counts
            .iter()
            .find(|(name, _)| name == "underactuated_law")
            .unwrap()
            .1
    };
    let (first_link, everywhere) = (count(&["panda_link1"]), count(&[]));
    assert!(first_link < everywhere, "{first_link} vs {everywhere}");
    // Rows that fix the motion (Solo-12: four feet and the base pose, 18 rows) get the
    // determined form too, listed first and far cheaper; the Panda's 4 rows on 7
    // coordinates do not.
    let panda = robot()
        .underactuated_law(["panda_hand"], 3, ["panda_link1"], 1)
        .generate()
        .unwrap();
    assert!(!panda.source.contains("fn determined_"));
    let solo = format!("{}/../robots/urdf/solo12.urdf", env!("CARGO_MANIFEST_DIR"));
    let solo = Robot::from_urdf_with_root(&solo, gendyn_core::Root::FreeFlyer)
        .unwrap()
        .underactuated_law(gendyn_tests::SOLO12_FEET, 3, ["base_link"], 6)
        .generate()
        .unwrap();
    let ops = |name: &str| {
        solo.operation_counts
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("{name} generated"))
            .1
    };
    let determined = ops("determined_motion") + ops("determined_forces");
    let regular = ops("underactuated_law");
    assert!(2 * determined < regular, "{determined} vs {regular}");
    // The determined form (its stages attached) is listed before the regular form.
    let first = solo.source.find("stages: Some(").unwrap();
    assert!(first < solo.source.find("stages: None").unwrap());
    for (contacts, rows, task, needle) in [
        (vec!["panda_hnad"], 3, vec![], "panda_hand"),
        (vec!["panda_hand"], 3, vec!["panda_link9"], "panda_link9"),
        (vec!["panda_hand", "panda_hand"], 3, vec![], "listed twice"),
        (vec![], 3, vec![], "needs contact links"),
        (vec!["panda_hand"], 0, vec![], "needs contact links"),
    ] {
        let e = robot()
            .underactuated_law(contacts, rows, task, 1)
            .generate()
            .unwrap_err()
            .to_string();
        assert!(e.contains(needle), "{e}");
    }
}
