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
    // Huge entries are normalised without overflow (their squares are infinite), so the
    // joint keeps its axis and the link its inertia in M; tiny ones are still the zero vector.
    let m = load(&[("{axis2}", "0 1e300 1e300")]).unwrap();
    let h = std::f64::consts::FRAC_1_SQRT_2;
    assert!(
        (m.joints()[1].axis[1] - h).abs() < 1e-15 && (m.joints()[1].axis[2] - h).abs() < 1e-15,
        "{:?}",
        m.joints()[1].axis
    );
    let mut d = ModelDynamics::new(m);
    let mut mass = [0.0; 4];
    d.mass_matrix(&[0.1, 0.2], &mut mass).unwrap();
    assert!(
        mass[3] > 1e-3,
        "the second joint moves its link: M = {mass:?}"
    );
    let e = err(&[("{axis2}", "0 1e-300 0")]);
    assert!(e.contains("zero vector"), "{e}");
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
    // Named by joint and type (the URDF parser said only "unknown variant `screw`").
    assert!(
        e.contains(r#"joint "j2": type "screw" is not one of revolute"#),
        "{e}"
    );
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

#[test]
fn deep_nesting_and_content_after_the_root_are_refused_naming_the_line() {
    // 30 000 nested unknown elements inside <robot>: refused by the linear scan (the XML
    // parsers would recurse once per level), on the 2 MiB stack of a test thread.
    let deep = urdf(&[(
        "{extra}",
        &format!("{}{}", "<x>".repeat(30_000), "</x>".repeat(30_000)),
    )]);
    let e = Model::from_urdf_str(&deep, "bad.urdf")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("line 22: elements nested more than 64 deep"),
        "{e}"
    );
    // 63 levels inside <robot>, with comments, CDATA and quoted `>` and `/`, still load.
    let inner = "<x a=\"1>2\" b='/'><!-- <y> --><![CDATA[<y>]]>";
    let fine = urdf(&[(
        "{extra}",
        &format!("{}{}", inner.repeat(63), "</x>".repeat(63)),
    )]);
    assert_eq!(Model::from_urdf_str(&fine, "ok.urdf").unwrap().nv(), 2);
    for (extra_after_root, expect) in [
        (
            "<robot name=\"second\"/>",
            "line 24: an element after the root element's end",
        ),
        (
            "trailing text",
            "line 24: text after the root element's end",
        ),
    ] {
        let text = format!("{}\n{extra_after_root}", urdf(&[]));
        let e = Model::from_urdf_str(&text, "bad.urdf")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("bad.urdf: ") && e.contains(expect), "{e}");
    }
    let with_nul = urdf(&[("{extra}", "\0")]);
    let e = Model::from_urdf_str(&with_nul, "bad.urdf")
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 22: NUL character"), "{e}");
    // Comments and white space after the root are fine.
    let text = format!("{}\n<!-- end -->\n\n", urdf(&[]));
    assert!(Model::from_urdf_str(&text, "ok.urdf").is_ok());
}

/// Three revolute joints in a chain; `mimics[k]` is the `<mimic>` element of joint `k + 1`.
fn mimic_chain(mimics: [&str; 3]) -> String {
    let mut s = String::from("<robot name=\"m\"><link name=\"l0\"/>");
    for k in 1..=3 {
        s += &format!(
            r#"<joint name="j{k}" type="revolute"><parent link="l{p}"/><child link="l{k}"/>
  <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>{m}</joint>
<link name="l{k}"><inertial><origin xyz="0.1 0 0"/><mass value="1"/>
  <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>"#,
            p = k - 1,
            m = mimics[k - 1]
        );
    }
    s + "</robot>"
}

#[test]
fn mimic_cycles_and_self_mimic_are_refused_naming_the_joint() {
    let e = Model::from_urdf_str(&mimic_chain(["<mimic joint=\"j1\"/>", "", ""]), "m.urdf")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("joint \"j1\" <mimic>") && e.contains("mimic itself"),
        "{e}"
    );
    let cycle = [
        "<mimic joint=\"j3\"/>",
        "<mimic joint=\"j1\"/>",
        "<mimic joint=\"j2\"/>",
    ];
    let e = Model::from_urdf_str(&mimic_chain(cycle), "m.urdf")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("<mimic> relations form a cycle") && e.contains("joint \"j1\""),
        "{e}"
    );
    // A chain that ends at a free joint is fine.
    let chain = ["", "<mimic joint=\"j1\"/>", "<mimic joint=\"j2\"/>"];
    assert_eq!(
        Model::from_urdf_str(&mimic_chain(chain), "m.urdf")
            .unwrap()
            .mimics()
            .len(),
        2
    );
}

#[test]
fn results_that_overflow_are_errors_naming_the_result() {
    let mut d = ModelDynamics::new(load(&[]).unwrap());
    let mut h = [0.0; 2];
    let e = d
        .nonlinear_effects(&[0.1, 0.2], &[1e308, 1e308], &mut h)
        .unwrap_err();
    assert!(
        matches!(e, DynamicsError::NonFiniteResult { name: "h", .. }),
        "{e:?}"
    );
    let mut tau = [0.0; 2];
    let e = d
        .inverse_dynamics(&[0.1, 0.2], &[1e308, 0.0], &[0.0; 2], &mut tau)
        .unwrap_err();
    assert!(
        matches!(e, DynamicsError::NonFiniteResult { name: "tau", .. }),
        "{e:?}"
    );
}

/// The generic mass matrix is checked through its tree pattern (only the entries the tree
/// can make non-zero are read): on a branched tree (Solo-12), a non-finite value at any
/// non-zero entry of `M` (in both triangles, as an overflow writes it) is still an error
/// naming `M`, and every entry outside the pattern is the zero the algorithm wrote.
#[test]
fn the_mass_matrix_check_reads_every_entry_the_tree_can_make_non_zero() {
    let model = gendyn_robots::SOLO12.model().unwrap();
    let n = model.nv();
    let mut d = ModelDynamics::new(model.clone());
    let mut rng = gendyn_core::random::SplitMix64::new(5);
    let q = gendyn_core::configuration::random_configuration(&model, &mut rng);
    let mut m = vec![0.0; n * n];
    d.mass_matrix(&q, &mut m).unwrap();
    let nonzero = (0..n * n).filter(|&k| m[k] != 0.0).count();
    assert!(
        nonzero > n && nonzero < n * n,
        "a branched pattern: {nonzero}"
    );
    for k in (0..n * n).filter(|&k| m[k] != 0.0) {
        let (r, c) = (k % n, k / n);
        let mut bad = m.clone();
        bad[r + n * c] = f64::INFINITY;
        bad[c + n * r] = f64::INFINITY;
        let e = gendyn_core::algo::check_mass_matrix(&model, "M", &bad).unwrap_err();
        assert!(
            matches!(e, DynamicsError::NonFiniteResult { name: "M", .. }),
            "{e:?}"
        );
    }
    gendyn_core::algo::check_mass_matrix(&model, "M", &m).unwrap();
}

/// The generated robots check their results too: finite inputs whose products overflow are
/// errors naming the result, through every `Dynamics` method.
#[test]
fn generated_results_that_overflow_are_errors_naming_the_result() {
    let mut panda = gendyn_robots::Panda;
    let q = [0.1; 7];
    let fast = [1e200; 7];
    let named = |r: Result<(), DynamicsError>, want: &str| match r {
        Err(DynamicsError::NonFiniteResult { name, .. }) => assert_eq!(name, want),
        other => panic!("{want}: {other:?}"),
    };
    let (mut h, mut tau, mut qdd) = ([0.0; 7], [0.0; 7], [0.0; 7]);
    let mut m = [0.0; 49];
    named(panda.nonlinear_effects(&q, &fast, &mut h), "h");
    named(
        panda.inverse_dynamics(&q, &fast, &[0.0; 7], &mut tau),
        "tau",
    );
    named(
        panda.mass_matrix_and_nonlinear_effects(&q, &fast, &mut m, &mut h),
        "h",
    );
    let r = panda.forward_dynamics(&q, &fast, &[0.0; 7], &mut qdd);
    assert!(
        matches!(r, Err(DynamicsError::NonFiniteResult { name: "qdd", .. })),
        "{r:?}"
    );
    let (mut a, mut b, mut cc) = ([0.0; 7], [0.0; 7], [0.0; 7]);
    // a = M γ′ stays finite at γ′ = 1e200; b = M γ″ + C(γ, γ′) γ′ overflows.
    named(
        panda.path_coefficients(&q, &fast, &fast, &mut a, &mut b, &mut cc),
        "b",
    );
    // Ordinary states stay Ok.
    assert!(panda
        .inverse_dynamics(&q, &[1.0; 7], &[1.0; 7], &mut tau)
        .is_ok());
}

#[test]
fn number_errors_name_the_element_and_attribute() {
    let cases = [
        (
            vec![("{l2_inertial}", inertial("abc", DIAG))],
            r#"link "l2" <inertial> <mass value="abc">: `abc` is not a number"#,
        ),
        (
            vec![("{j1_xyz}", "0 0".to_string())],
            r#"joint "j1" <origin xyz="0 0">: expected 3 numbers, got 2"#,
        ),
        (
            // The URDF parser read this as three numbers, dropping the word.
            vec![("{axis2}", "0 abc 1 0".to_string())],
            r#"joint "j2" <axis xyz="0 abc 1 0">: `abc` is not a number"#,
        ),
        (
            vec![(
                "{l2_inertial}",
                r#"<inertial><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>"#
                    .to_string(),
            )],
            r#"link "l2" <inertial>: missing <mass>"#,
        ),
        (
            vec![(
                "{l2_inertial}",
                r#"<inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0"/></inertial>"#
                    .to_string(),
            )],
            r#"link "l2" <inertial> <inertia>: missing `izz`"#,
        ),
    ];
    for (patch, expect) in cases {
        let patch: Vec<(&str, &str)> = patch.iter().map(|(k, v)| (*k, v.as_str())).collect();
        let e = err(&patch);
        assert!(e.contains(expect), "got `{e}`, expected `{expect}`");
    }
}

#[test]
fn slightly_indefinite_inertia_is_used_with_a_warning_and_repair_is_opt_in() {
    use gendyn_core::model::urdf::INERTIA_TOLERANCE;
    // Tiago's antenna links: an eigenvalue of −3.5e-8 kg·m², within the tolerance.
    let small = r#"ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="-3.5e-8""#;
    let m = load(&[("{l2_inertial}", &inertial("0.01", small))]).unwrap();
    let w = m.warnings().join("\n");
    assert!(
        w.contains("link \"l2\": inertia tensor is indefinite within the tolerance"),
        "{w}"
    );
    let l2 = m.frames().iter().find(|f| f.name == "l2").unwrap();
    assert_eq!(l2.inertia.rot_inertia.0[2][2], -3.5e-8, "used as given");
    // Beyond the tolerance: rejected, naming the option that repairs it.
    let e = err(&[("{l2_inertial}", &inertial("0.5", INDEFINITE))]);
    assert!(
        e.contains("repair_inertia") && e.contains("--repair-inertia"),
        "{e}"
    );
    const { assert!(0.04 > INERTIA_TOLERANCE) };
    // Repaired on request: the nearest PSD tensor (eigenvalues of [[.01, .05], [.05, .01]]
    // are .06 and −.04 along (1, ±1)/√2; the negative one is set to 0).
    let options = gendyn_core::UrdfOptions {
        repair_inertia: true,
    };
    let text = urdf(&[("{l2_inertial}", &inertial("0.5", INDEFINITE))]);
    let m = Model::from_urdf_str_with_options(&text, "bad.urdf", Root::Fixed, options).unwrap();
    assert!(m
        .warnings()
        .join("\n")
        .contains("link \"l2\": inertia tensor is not positive semi-definite"));
    let l2 = m.frames().iter().find(|f| f.name == "l2").unwrap();
    let expect = [[0.03, 0.03, 0.0], [0.03, 0.03, 0.0], [0.0, 0.0, 0.01]];
    for (got, expect) in l2
        .inertia
        .rot_inertia
        .0
        .iter()
        .flatten()
        .zip(expect.iter().flatten())
    {
        assert!((got - expect).abs() < 1e-12, "{:?}", l2.inertia.rot_inertia);
    }
}

#[test]
fn limits_that_are_probably_mistakes_are_warned() {
    let m = load(&[(
        r#"<limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
  <link name="l2">"#,
        r#"<limit effort="-10" velocity="1"/>
  </joint>
  <link name="l2">"#,
    )])
    .unwrap();
    let w = m.warnings().join("\n");
    assert!(
        w.contains("joint \"j2\": position limits [0, 0] (no <limit> in the file?)"),
        "{w}"
    );
    assert!(
        w.contains("joint \"j2\": negative velocity or effort limit"),
        "{w}"
    );
    assert!(!w.contains("joint \"j1\""), "{w}");
}

#[test]
fn what_dynamics_does_not_read_cannot_reject_a_model() {
    // Geometry, a joint's calibration and safety controller: malformed, but never used.
    let text = r#"<robot name="r"><link name="a"><visual><geometry><box size="a b"/></geometry></visual><collision><geometry><mesh/></geometry></collision></link><link name="b"/><joint name="j" type="revolute"><parent link="a"/><child link="b"/><calibration rising="x"/><safety_controller/><axis xyz="0 0 1"/><limit effort="1" velocity="1"/></joint><material name="m"><color rgba="1"/></material></robot>"#;
    let m = Model::from_urdf_str(text, "unread.urdf").unwrap();
    assert_eq!(m.nv(), 1);
}

#[test]
fn structure_errors_name_the_element() {
    let cases = [
        ("", "the file is empty"),
        (
            "<?xml version=\"1.0\"?><!-- nothing -->",
            "the file has no XML element",
        ),
        (
            r#"<robot name="r"><link name="a"/><joint name="j" type="revolute"><child link="a"/></joint></robot>"#,
            r#"joint "j": missing <parent>"#,
        ),
        (
            r#"<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="fixed"><parent/><child link="b"/></joint></robot>"#,
            r#"joint "j" <parent>: missing `link`"#,
        ),
        (
            r#"<robot name="r"><link name="a"><inertial><mass value="1"/><mass value="2"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link></robot>"#,
            r#"link "a" <inertial>: <mass> given more than once"#,
        ),
        (
            r#"<robot name="r"><link/></robot>"#,
            "<link> number 1: missing `name`",
        ),
        (
            r#"<robot name="r"><link name="a"/><link name="b"/><joint name="j"><parent link="a"/><child link="b"/></joint></robot>"#,
            r#"joint "j": missing `type`"#,
        ),
        (
            r#"<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="weird"><parent link="a"/><child link="b"/></joint></robot>"#,
            r#"joint "j": type "weird" is not one of revolute, continuous"#,
        ),
        (
            r#"<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><axis xyz="1 0 0"/><limit effort="1" velocity="1"/></joint></robot>"#,
            r#"joint "j": <axis> given more than once"#,
        ),
        (
            r#"<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis/><limit effort="1" velocity="1"/></joint></robot>"#,
            r#"joint "j" <axis>: missing `xyz`"#,
        ),
        (
            r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/><joint name="j" type="revolute"><parent link="a"/><child link="b"/><limit effort="1" velocity="1"/></joint><joint name="k" type="revolute"><parent link="b"/><child link="c"/><mimic multiplier="2"/><limit effort="1" velocity="1"/></joint></robot>"#,
            r#"joint "k" <mimic>: missing `joint`"#,
        ),
    ];
    for (text, expect) in cases {
        let e = Model::from_urdf_str(text, "bad.urdf")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("bad.urdf: ") && e.contains(expect),
            "`{text}`: got `{e}`, expected `{expect}`"
        );
    }
}
