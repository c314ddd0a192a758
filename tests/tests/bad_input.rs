//! Bad input gets a clear error naming the file, the element and the reason; no panic.

use gendyn_core::{Dynamics, DynamicsError, JointKind, Model, ModelDynamics, ModelError, Root};

/// A valid two-joint chain with hooks to break it: `{base_inertial}`, `{j1}`, `{j2_type}`,
/// `{axis2}`, `{l2_inertial}`, `{extra}`.
fn urdf(patch: &[(&str, &str)]) -> String {
    let mut s = r#"<?xml version="1.0"?>
<robot name="bad">
  <link name="base">{base_inertial}</link>
  <joint name="j1" type="revolute">
    <parent link="{j1_parent}"/><child link="l1"/>
    <origin xyz="{j1_xyz}" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
  <link name="l1">
    <inertial><origin xyz="0 0 0.1"/><mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="j2" type="{j2_type}">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.2"/>
    <axis xyz="{axis2}"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
  <link name="l2">{l2_inertial}</link>
  {extra}
</robot>"#
        .to_string();
    let defaults = [
        ("{base_inertial}", ""),
        ("{j1_parent}", "base"),
        ("{j1_xyz}", "0 0 0.1"),
        ("{j2_type}", "revolute"),
        ("{axis2}", "0 1 0"),
        (
            "{l2_inertial}",
            r#"<inertial><origin xyz="0 0 0.1" rpy="0.1 0.2 0.3"/><mass value="0.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#,
        ),
        ("{extra}", ""),
    ];
    for (k, v) in patch {
        s = s.replace(k, v);
    }
    for (k, v) in defaults {
        s = s.replace(k, v);
    }
    s
}

fn load(patch: &[(&str, &str)]) -> Result<Model, ModelError> {
    Model::from_urdf_str(&urdf(patch), "bad.urdf")
}

fn err(patch: &[(&str, &str)]) -> String {
    let e = load(patch).expect_err("must be rejected").to_string();
    assert!(e.starts_with("bad.urdf: "), "error must name the file: {e}");
    e
}

fn inertial(mass: &str, tensor: &str) -> String {
    format!(r#"<inertial><mass value="{mass}"/><inertia {tensor}/></inertial>"#)
}

const DIAG: &str = r#"ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01""#;
const INDEFINITE: &str = r#"ixx="0.01" ixy="0.05" ixz="0" iyy="0.01" iyz="0" izz="0.01""#;

#[test]
fn the_template_is_valid() {
    let m = load(&[]).unwrap();
    assert_eq!(m.joint_names(), ["j1", "j2"]);
}

#[test]
fn missing_file() {
    let e = Model::from_urdf_file("/nonexistent/robot.urdf")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("/nonexistent/robot.urdf") && e.contains("cannot read"),
        "{e}"
    );
}

#[test]
fn xml_error() {
    let e = Model::from_urdf_str("<robot name='x'><link name='a'></robot>", "broken.urdf")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("broken.urdf: not a valid URDF"), "{e}");
}

#[test]
fn unknown_parent_link() {
    let e = err(&[("{j1_parent}", "bsae")]);
    assert!(
        e.contains(r#"joint "j1""#) && e.contains(r#"unknown parent link "bsae""#),
        "{e}"
    );
}

#[test]
fn cycle_and_two_roots() {
    // l2 -> base closes a loop: base gets a parent, no root remains.
    let cycle =
        r#"<joint name="back" type="fixed"><parent link="l2"/><child link="base"/></joint>"#;
    let e = err(&[("{extra}", cycle)]);
    assert!(e.contains("cycle"), "{e}");
    // A second tree.
    let e = err(&[("{extra}", r#"<link name="island"/>"#)]);
    assert!(
        e.contains("2 root links") && e.contains(r#""island""#),
        "{e}"
    );
    // A link with two parents.
    let two = r#"<joint name="again" type="fixed"><parent link="base"/><child link="l2"/></joint>"#;
    let e = err(&[("{extra}", two)]);
    assert!(
        e.contains(r#"joint "again""#) && e.contains("already the child"),
        "{e}"
    );
}

#[test]
fn zero_axis_on_moving_joints_only() {
    for ty in ["revolute", "prismatic", "continuous"] {
        let e = err(&[("{j2_type}", ty), ("{axis2}", "0 0 0")]);
        assert!(
            e.contains(r#"joint "j2""#) && e.contains("zero vector"),
            "{ty}: {e}"
        );
    }
    // A fixed joint's axis is ignored, as in the URDF spec.
    let m = load(&[("{j2_type}", "fixed"), ("{axis2}", "0 0 0")]).unwrap();
    assert_eq!(m.nv(), 1);
    // Non-unit axes are normalised.
    let m = load(&[("{axis2}", "0 3 4")]).unwrap();
    assert!(
        (m.joints()[1].axis[1] - 0.6).abs() < 1e-15 && (m.joints()[1].axis[2] - 0.8).abs() < 1e-15
    );
}

#[test]
fn negative_mass_anywhere_including_the_root() {
    let e = err(&[("{l2_inertial}", &inertial("-0.5", DIAG))]);
    assert!(
        e.contains(r#"link "l2""#) && e.contains("negative mass"),
        "{e}"
    );
    let e = err(&[("{base_inertial}", &inertial("-1", DIAG))]);
    assert!(
        e.contains(r#"link "base""#) && e.contains("negative mass"),
        "{e}"
    );
}

#[test]
fn indefinite_inertia_anywhere_including_the_root() {
    let e = err(&[("{l2_inertial}", &inertial("0.5", INDEFINITE))]);
    assert!(
        e.contains(r#"link "l2""#) && e.contains("not positive semi-definite"),
        "{e}"
    );
    let e = err(&[("{base_inertial}", &inertial("1", INDEFINITE))]);
    assert!(
        e.contains(r#"link "base""#) && e.contains("not positive semi-definite"),
        "{e}"
    );
    // Zero and semi-definite tensors are accepted (massless TCP links, point masses).
    load(&[(
        "{l2_inertial}",
        &inertial("0", r#"ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0""#),
    )])
    .unwrap();
    load(&[(
        "{l2_inertial}",
        &inertial(
            "1",
            r#"ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0""#,
        ),
    )])
    .unwrap();
}

#[test]
fn triangle_inequality_is_a_warning() {
    let m = load(&[(
        "{l2_inertial}",
        &inertial(
            "1",
            r#"ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.05""#,
        ),
    )])
    .unwrap();
    assert!(
        m.warnings()
            .iter()
            .any(|w| w.contains("l2") && w.contains("triangle")),
        "{:?}",
        m.warnings()
    );
}

#[test]
fn nan_in_origins_axes_and_inertials() {
    let e = err(&[("{j1_xyz}", "0 NaN 0.1")]);
    assert!(e.contains(r#"joint "j1""#) && e.contains("<origin>"), "{e}");
    let e = err(&[("{axis2}", "0 nan 1")]);
    assert!(e.contains(r#"joint "j2""#) && e.contains("<axis>"), "{e}");
    let e = err(&[("{l2_inertial}", &inertial("NaN", DIAG))]);
    assert!(e.contains(r#"link "l2""#) && e.contains("mass"), "{e}");
    let nan_origin = r#"<inertial><origin xyz="0 0 nan"/><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>"#;
    let e = err(&[("{base_inertial}", nan_origin)]);
    assert!(
        e.contains(r#"link "base""#) && e.contains("<origin>"),
        "{e}"
    );
    // A fixed joint's axis may be anything: it is ignored.
    load(&[("{j2_type}", "fixed"), ("{axis2}", "nan 0 0")]).unwrap();
}

#[test]
fn unknown_and_unsupported_joint_types() {
    let e = err(&[("{j2_type}", "screw")]);
    assert!(e.contains("not a valid URDF") && e.contains("screw"), "{e}");
    // Floating and planar joints load (nq, nv as Pinocchio's, planar θ as one angle).
    let m = load(&[("{j2_type}", "floating")]).unwrap();
    assert_eq!(
        (m.nq(), m.nv(), m.joints()[1].kind),
        (8, 7, JointKind::FreeFlyer)
    );
    let m = load(&[("{j2_type}", "planar"), ("{axis2}", "0 0 1")]).unwrap();
    assert_eq!(
        (m.nq(), m.nv(), m.joints()[1].kind),
        (4, 4, JointKind::Planar)
    );
    // A planar axis other than z would be misread (Pinocchio ignores it): rejected.
    let e = err(&[("{j2_type}", "planar"), ("{axis2}", "0 1 0")]);
    assert!(
        e.contains(r#"joint "j2""#) && e.contains("x–y plane") && e.contains("0 0 1"),
        "{e}"
    );
    // urdf-rs reads `spherical`, which the URDF specification lacks: rejected with the way out.
    let e = err(&[("{j2_type}", "spherical")]);
    assert!(
        e.contains(r#"joint "j2""#) && e.contains("Model::set_spherical"),
        "{e}"
    );
}

#[test]
fn free_flyer_root_and_ball_joints_by_api() {
    let m = Model::from_urdf_str_with_root(&urdf(&[]), "bad.urdf", Root::FreeFlyer).unwrap();
    assert_eq!((m.nq(), m.nv(), m.njoints()), (9, 8, 3));
    assert_eq!(m.joints()[0].name, "root_joint");
    assert_eq!((m.root(), m.root_link()), (Root::FreeFlyer, "base"));
    assert_eq!(m.joints()[1].idx_q, 7);
    assert_eq!(m.joints()[1].idx_v, 6);
    // A URDF joint already called root_joint would clash.
    let clash = urdf(&[]).replace(r#"name="j1""#, r#"name="root_joint""#);
    let e = Model::from_urdf_str_with_root(&clash, "bad.urdf", Root::FreeFlyer)
        .expect_err("name clash")
        .to_string();
    assert!(e.contains("root_joint") && e.contains("rename"), "{e}");
    // Ball joints: revolute or continuous only, named in the error otherwise.
    let mut m = load(&[]).unwrap();
    m.set_spherical("j2").unwrap();
    assert_eq!((m.nq(), m.nv()), (5, 4));
    assert_eq!(m.joints()[1].kind, JointKind::Spherical);
    let e = m.set_spherical("nope").unwrap_err().to_string();
    assert!(e.contains("nope") && e.contains("j1"), "{e}");
    let e = m.set_spherical("j2").unwrap_err().to_string();
    assert!(
        e.contains(r#"joint "j2""#) && e.contains("spherical"),
        "{e}"
    );
    let mut p = load(&[("{j2_type}", "prismatic")]).unwrap();
    let e = p.set_spherical("j2").unwrap_err().to_string();
    assert!(e.contains("prismatic"), "{e}");
}

#[test]
fn non_unit_quaternions_are_rejected_naming_the_joint_and_near_unit_ones_normalised() {
    let model = Model::from_urdf_str_with_root(&urdf(&[]), "bad.urdf", Root::FreeFlyer).unwrap();
    let mut d = ModelDynamics::new(model.clone());
    let mut q = gendyn_core::configuration::neutral(&model);
    q[7] = 0.3;
    let mut m = vec![0.0; 64];
    let mut m_ref = vec![0.0; 64];
    d.mass_matrix(&q, &mut m_ref).unwrap();
    q[6] = 1.1;
    match d.mass_matrix(&q, &mut m) {
        Err(DynamicsError::NonUnitQuaternion { joint, norm }) => {
            assert_eq!(joint, "root_joint");
            assert!((norm - 1.1).abs() < 1e-15);
        }
        other => panic!("expected NonUnitQuaternion, got {other:?}"),
    }
    // Within 1e-6 of unit: normalised, so the result is the unit quaternion's.
    q[6] = 1.0 + 5e-7;
    d.mass_matrix(&q, &mut m).unwrap();
    assert_eq!(m, m_ref);
    // Lengths are nq for q, nv for the rest.
    let e = d.mass_matrix(&q[..8], &mut m).unwrap_err().to_string();
    assert!(e.contains("`q`") && e.contains('9'), "{e}");
    let mut h = vec![0.0; 8];
    let e = d
        .nonlinear_effects(&q, &q[..9], &mut h)
        .unwrap_err()
        .to_string();
    assert!(e.contains("`qd`") && e.contains('8'), "{e}");
}

#[test]
fn dynamics_calls_reject_wrong_lengths_and_non_finite_input() {
    let mut d = ModelDynamics::new(load(&[]).unwrap());
    let mut out = [0.0; 2];
    assert_eq!(
        d.nonlinear_effects(&[0.0; 3], &[0.0; 2], &mut out),
        Err(DynamicsError::Dimension {
            name: "q",
            got: 3,
            expected: 2
        })
    );
    assert_eq!(
        d.inverse_dynamics(&[0.0; 2], &[0.0; 2], &[0.0, f64::NAN], &mut out),
        Err(DynamicsError::NonFinite {
            name: "qdd",
            index: 1
        })
    );
    let mut m = [0.0; 3];
    assert!(matches!(
        d.mass_matrix(&[0.0; 2], &mut m),
        Err(DynamicsError::Dimension { name: "M", .. })
    ));
    assert!(
        matches!(d.link_placement(&[0.0; 2], "l3"), Err(DynamicsError::UnknownLink(l)) if l == "l3")
    );
}

#[test]
fn singular_mass_matrix_is_an_error_where_it_is_inverted() {
    // j2 drives only a massless link: M is singular. Loading and M are fine, ABA errs.
    let massless = inertial("0", r#"ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0""#);
    let mut d = ModelDynamics::new(load(&[("{l2_inertial}", &massless)]).unwrap());
    let mut m = [0.0; 4];
    d.mass_matrix(&[0.1, 0.2], &mut m).unwrap();
    assert_eq!(m[3], 0.0);
    let mut qdd = [0.0; 2];
    let e = d
        .forward_dynamics(&[0.1, 0.2], &[0.0; 2], &[0.0; 2], &mut qdd)
        .unwrap_err();
    assert_eq!(e, DynamicsError::SingularInertia { joint: "j2".into() });
    assert!(qdd.iter().all(|x| x.is_finite()));
}

#[test]
fn out_of_range_arguments_name_the_argument_and_its_range() {
    use gendyn_control::reference::QuinticSegments;
    use gendyn_control::simulate::{simulate, ControlMode, Plant, SimOptions};
    use gendyn_control::tracking::{TrackingLaw, TrackingOptions};
    let invalid = |e: DynamicsError, name: &str, says: &str| match &e {
        DynamicsError::InvalidArgument { name: n, reason } => {
            assert_eq!(*n, name, "{e}");
            assert!(reason.contains(says), "{e}");
        }
        _ => panic!("expected InvalidArgument for `{name}`, got {e}"),
    };
    // A negative damping factor is out of range, not "non-finite".
    let e = TrackingLaw::new(
        2,
        1,
        TrackingOptions {
            damping: -0.1,
            ..Default::default()
        },
    )
    .unwrap_err();
    invalid(e, "damping", "≥ 0, got -0.1");
    // Knot times that go backwards.
    let knots = vec![vec![0.0]; 3];
    let e = QuinticSegments::new(&[0.0, 2.0, 1.0], &knots, &knots, &knots).unwrap_err();
    invalid(e, "times", "knot 2 is at 1");
    // A zero integrator step, and a control period that is not a whole number of steps.
    let mut robot = ModelDynamics::new(gendyn_robots::PLANAR2.model().unwrap());
    let mut plant = Plant::new(&mut robot);
    let mut hold = |_: f64, _: &[f64], _: &[f64], tau: &mut [f64]| {
        tau.fill(0.0);
        Ok(())
    };
    let options = |dt: f64, mode| SimOptions {
        dt,
        duration: 0.1,
        mode,
        log_every: 1,
    };
    let e = simulate(
        &mut plant,
        &mut hold,
        &[0.0; 2],
        &[0.0; 2],
        &options(0.0, ControlMode::Continuous),
    )
    .unwrap_err();
    invalid(e, "dt", "> 0, got 0");
    let sampled = ControlMode::Sampled { period: 1.5e-3 };
    let e = simulate(
        &mut plant,
        &mut hold,
        &[0.0; 2],
        &[0.0; 2],
        &options(1e-3, sampled),
    )
    .unwrap_err();
    invalid(e, "period", "whole number");
}

#[test]
fn generated_link_lookup_by_name_names_the_links_it_has() {
    use gendyn_core::nalgebra::SVector;
    use gendyn_robots::Planar2;
    let q = SVector::<f64, 2>::new(0.3, -0.2);
    let (p, _) = Planar2::link_kinematics("tip", &q).unwrap();
    assert_eq!(p.translation(), Planar2::link_tip(&q).0.translation());
    let e = Planar2::link_kinematics("elbow", &q).unwrap_err();
    assert!(
        matches!(&e, DynamicsError::LinkNotGenerated { link, kernel: "kinematics", .. } if link == "elbow"),
        "{e:?}"
    );
    let message = e.to_string();
    assert!(
        message.contains("`elbow`") && message.contains("`tip`"),
        "{message}"
    );
}
