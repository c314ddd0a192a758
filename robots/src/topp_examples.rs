//! McCarthy & Bobrow's time-optimal-motion examples that need more than a robot, each with
//! its default path:
//! - `ur5-plane`: the UR5 keeping planar contact with a table (the shipped `planar_contact`
//!   rows as internal forces: the normal force `λ_n ≥ 0` and two contact moments), so
//!   `n = 6`, `p = 6`, `m = 3`, `d = 3` and Theorem 4's `L = 4`;
//! - `dual-arm`: two Pandas holding one rigid workpiece (`robots/urdf/dual_panda.urdf`, six
//!   grasp rows: the right hand's pose fixed in the left hand's frame), `n = p = 14`,
//!   `m = 6`, `d = 8`, `L = 7`. `DualPanda` has its core and path kernels generated, and
//!   the grasp rows (`constraint_sets::DUAL_PANDA_GRASP`) as `DualPandaGrasp`;
//! - `solo12-base`: Solo-12 standing on its four point feet (the SRDF `standing` pose), the
//!   base moving [`SOLO12_BASE_FORWARD`] forward and [`SOLO12_BASE_DOWN`] down, level, while
//!   the feet stay put: the legs solved on the contact rows along the way
//!   ([`ConstrainedPath::on_model`] over a [`FreeFlyerPath`]). Twelve motors (`B` with the
//!   base rows zero), the twelve foot-force components as internal forces, free, and the
//!   feet's 4-face friction pyramids (`μ` = [`SOLO12_FRICTION`]) as inequalities on them:
//!   `n = 18`, `p = 12`, `m = 12`, Theorem 4's `L = 7`, active cone faces counted. Solo's
//!   URDF gives 1000 N·m and 1000 rad/s per joint (placeholders), so friction and the
//!   unilateral contacts are what bind.

use gendyn_core::{Constraint, ContactSet, Dynamics, JointKind, ModelDynamics};
use gendyn_planning::path::{
    ConstrainedPath, CubicSpline, FreeFlyerPath, Path, SplineEnd, StraightPath,
};
use gendyn_planning::topp::{Bounds, ForceInequalities, ToppLimits};

/// A built example: robot, path on its constraint manifold, the constraint rows whose forces
/// act, their parameters, and the bounds (URDF torques and velocities, force bounds).
pub struct ToppExample {
    /// Generated dynamics of the robot.
    pub robot: Box<dyn Dynamics + Send>,
    /// The default path.
    pub path: Box<dyn Path>,
    /// The rows carrying internal forces.
    pub constraint: Box<dyn Constraint + Send>,
    /// Their parameters.
    pub params: Vec<f64>,
    /// Torque, internal-force and velocity bounds (and inequalities on the forces).
    pub limits: ToppLimits,
    /// `B` (`n × p`, column-major) when not every coordinate has a motor; `None` is `B = I`.
    pub actuation: Option<Vec<f64>>,
    /// A name per internal force (constraint row), for plots and reports.
    pub force_names: Vec<String>,
    /// One line on what it is.
    pub about: &'static str,
}

/// The examples' names.
pub const TOPP_EXAMPLES: &[&str] = &["ur5-plane", "dual-arm", "solo12-base"];

/// How far `solo12-base` moves the base forward (m).
pub const SOLO12_BASE_FORWARD: f64 = 0.15;

/// How far `solo12-base` lowers the base (m).
pub const SOLO12_BASE_DOWN: f64 = 0.05;

/// Friction coefficient of `solo12-base`'s feet.
pub const SOLO12_FRICTION: f64 = 0.6;

/// The two-Panda URDF.
pub const DUAL_PANDA_URDF: &str = include_str!("../urdf/dual_panda.urdf");

/// Internal-force bounds of `dual-arm` (N on the position rows, N·m on the orientation rows).
pub const DUAL_ARM_FORCE: f64 = 100.0;

/// Contact-moment bound of `ur5-plane` (N·m): the tool's footprint on the table.
pub const UR5_PLANE_MOMENT: f64 = 30.0;

/// Build an example by name (`None` if there is no such example).
pub fn topp_example(name: &str) -> Option<Result<ToppExample, String>> {
    match name {
        "ur5-plane" => Some(ur5_plane()),
        "dual-arm" => Some(dual_arm()),
        "solo12-base" => Some(solo12_base()),
        _ => None,
    }
}

/// The UR5 start pose with the tool pointing down.
pub fn ur5_tool_down() -> Vec<f64> {
    let h = std::f64::consts::FRAC_PI_2;
    vec![0.0, -h, h, -h, -h, 0.0]
}

fn ur5_plane() -> Result<ToppExample, String> {
    let e = |e: &dyn std::fmt::Display| e.to_string();
    let q0 = ur5_tool_down();
    let model = crate::UR5.model().map_err(|x| e(&x))?;
    let mut generic = ModelDynamics::new(model);
    // The table at the tool's height in the start pose.
    let height = generic
        .link_placement(&q0, "tool0")
        .map_err(|x| e(&x))?
        .trans
        .0[2];
    let constraint =
        crate::generated_constraint("ur5", "planar_contact").ok_or("no planar_contact set")?;
    // Pan, elbow and wrist 3 prescribed (a sweep across the table while turning the tool);
    // shoulder lift and wrists 1, 2 keep the tool on the table and level.
    let base = CubicSpline::new(
        &[0.0, 0.5, 1.0],
        &[
            vec![0.0, q0[2], 0.0],
            vec![0.6, q0[2] + 0.3, 0.8],
            vec![1.2, q0[2] - 0.1, 1.5],
        ],
        SplineEnd::NotAKnot,
    )
    .map_err(|x| e(&x))?;
    let checker =
        crate::generated_constraint("ur5", "planar_contact").ok_or("no planar_contact set")?;
    let path = ConstrainedPath::new(base, checker, vec![height], &[0, 2, 5], &q0, 200)
        .map_err(|x| e(&x))?;
    let robot: Box<dyn Dynamics + Send> = Box::new(crate::Ur5);
    let urdf = ToppLimits::from_robot(robot.as_ref()).map_err(|x| e(&x))?;
    let forces = Bounds {
        lower: vec![0.0, -UR5_PLANE_MOMENT, -UR5_PLANE_MOMENT],
        upper: vec![f64::INFINITY, UR5_PLANE_MOMENT, UR5_PLANE_MOMENT],
    };
    let limits = ToppLimits::general(6, urdf.torque, Some(forces), urdf.velocity, None)
        .map_err(|x| e(&x))?;
    Ok(ToppExample {
        robot,
        path: Box::new(path),
        constraint,
        params: vec![height],
        limits,
        actuation: None,
        force_names: ["normal force", "contact moment x", "contact moment y"]
            .map(String::from)
            .to_vec(),
        about: "UR5 keeping its tool flat on a table (planar contact: λ_n ≥ 0, two moments \
                ±30 N·m); pan, elbow and wrist 3 prescribed, the rest on the manifold",
    })
}

/// The two arms' start: each turned 0.6 rad towards the other, elbows bent.
pub fn dual_arm_start() -> Vec<f64> {
    let arm = |pan: f64| [pan, 0.3, 0.0, -2.0, 0.0, 2.3, 0.785];
    arm(-0.6).iter().chain(arm(0.6).iter()).copied().collect()
}

fn dual_arm() -> Result<ToppExample, String> {
    let e = |e: &dyn std::fmt::Display| e.to_string();
    let model =
        gendyn_core::Model::from_urdf_str(DUAL_PANDA_URDF, "dual_panda.urdf").map_err(|x| e(&x))?;
    let q0 = dual_arm_start();
    // The grasp as it is at the start.
    let mut generic = ModelDynamics::new(model);
    let (l, r) = (
        generic
            .link_placement(&q0, "left_panda_hand_tcp")
            .map_err(|x| e(&x))?,
        generic
            .link_placement(&q0, "right_panda_hand_tcp")
            .map_err(|x| e(&x))?,
    );
    let (rl, rr) = (l.rotation(), r.rotation());
    let d = r.translation() - l.translation();
    let params = vec![
        rl.column(0).dot(&d),
        rl.column(1).dot(&d),
        rl.column(2).dot(&d),
        rr.column(0).dot(&rl.column(1)),
        rr.column(0).dot(&rl.column(2)),
        rr.column(1).dot(&rl.column(2)),
    ];
    // The left arm's seven joints and the right arm's first prescribed (d = 8); the right
    // arm's joints 2–7 hold the grasp.
    let mid: Vec<f64> = q0[..8]
        .iter()
        .zip([0.08, 0.05, 0.05, 0.08, 0.05, -0.05, 0.1, 0.05])
        .map(|(q, dq)| q + dq)
        .collect();
    let end: Vec<f64> = q0[..8]
        .iter()
        .zip([0.15, 0.08, 0.1, 0.12, 0.1, -0.08, 0.2, 0.1])
        .map(|(q, dq)| q + dq)
        .collect();
    let base = CubicSpline::new(
        &[0.0, 0.5, 1.0],
        &[q0[..8].to_vec(), mid, end],
        SplineEnd::NotAKnot,
    )
    .map_err(|x| e(&x))?;
    let independent: Vec<usize> = (0..8).collect();
    let path = ConstrainedPath::new(
        base,
        Box::new(crate::DualPandaGrasp),
        params.clone(),
        &independent,
        &q0,
        200,
    )
    .map_err(|x| e(&x))?;
    let robot: Box<dyn Dynamics + Send> = Box::new(crate::DualPanda);
    let urdf = ToppLimits::from_robot(robot.as_ref()).map_err(|x| e(&x))?;
    let limits = ToppLimits::general(
        14,
        urdf.torque,
        Some(Bounds::symmetric(&[DUAL_ARM_FORCE; 6])),
        urdf.velocity,
        None,
    )
    .map_err(|x| e(&x))?;
    Ok(ToppExample {
        robot,
        path: Box::new(path),
        constraint: Box::new(crate::DualPandaGrasp),
        params,
        limits,
        actuation: None,
        force_names: [
            "grasp x", "grasp y", "grasp z", "grasp rx", "grasp ry", "grasp rz",
        ]
        .map(String::from)
        .to_vec(),
        about: "two Pandas holding one rigid workpiece (six grasp rows, internal forces ±100); \
                the left arm and the right arm's first joint prescribed, the rest on the manifold",
    })
}

fn solo12_base() -> Result<ToppExample, String> {
    let e = |e: &dyn std::fmt::Display| e.to_string();
    let shipped = crate::by_name("solo12").ok_or("no solo12")?;
    let model = shipped.model().map_err(|x| e(&x))?;
    let q0 = shipped.named_configuration("standing").map_err(|x| e(&x))?;
    let feet = || {
        crate::contact_examples::SOLO12_FEET
            .iter()
            .map(|f| gendyn_core::Contact::point(f, [0.0; 3], SOLO12_FRICTION))
            .collect::<Vec<_>>()
    };
    let contacts = ContactSet::new("feet", &model, feet(), &q0).map_err(|x| e(&x))?;
    // The SRDF pose has the base level: the pose path is a straight segment in
    // [x, y, z, roll, pitch, yaw].
    let start = [q0[0], q0[1], q0[2], 0.0, 0.0, 0.0];
    let mut end = start;
    end[0] += SOLO12_BASE_FORWARD;
    end[2] -= SOLO12_BASE_DOWN;
    let pose = FreeFlyerPath::new(StraightPath::new(&start, &end).map_err(|x| e(&x))?)
        .map_err(|x| e(&x))?;
    let base = model
        .joints()
        .iter()
        .find(|j| j.kind == JointKind::FreeFlyer)
        .ok_or("solo12 has no free-flyer")?
        .name
        .clone();
    let path = ConstrainedPath::on_model(
        pose,
        Box::new(contacts.clone()),
        Vec::new(),
        &model,
        &[base.as_str()],
        &q0,
        200,
    )
    .map_err(|x| e(&x))?;
    let robot: Box<dyn Dynamics + Send> = Box::new(crate::Solo12);
    let actuated = model.actuated_velocities(&[]).map_err(|x| e(&x))?;
    let urdf = ToppLimits::from_actuated(robot.as_ref(), &actuated).map_err(|x| e(&x))?;
    let (p, m) = (actuated.len(), contacts.rows());
    let mut g = vec![0.0; contacts.cone_rows() * m];
    contacts.cone_matrix(&mut g).map_err(|x| e(&x))?;
    let cones = ForceInequalities::on_forces(p, m, &g, &vec![0.0; contacts.cone_rows()])
        .map_err(|x| e(&x))?;
    let limits = urdf.with_inequalities(cones).map_err(|x| e(&x))?;
    Ok(ToppExample {
        robot,
        path: Box::new(path),
        constraint: Box::new(contacts),
        params: Vec::new(),
        limits,
        actuation: Some(model.actuation_matrix(&[]).map_err(|x| e(&x))?),
        force_names: crate::contact_examples::SOLO12_FEET
            .iter()
            .flat_map(|f| ["x", "y", "z"].map(|a| format!("{f} {a}")))
            .collect(),
        about: "Solo-12 on its four feet, the base 15 cm forward and 5 cm down while the feet \
                stay (12 motors, 12 free foot-force components inside 4-face friction \
                pyramids, μ = 0.6)",
    })
}
