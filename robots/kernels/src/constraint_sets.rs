// The shipped constraint sets, as text in the constraint language. This file is both a
// module of the crate (`constraint_sets`) and `include!`d by `build.rs`, so the text that
// is generated is the text that is documented: one definition.

/// A shipped constraint set: which robot, its name, and its rows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShippedConstraint {
    /// Shipped robot (`ShippedRobot::name`).
    pub robot: &'static str,
    /// Set name; the generated type is the robot's type + the CamelCase name.
    pub name: &'static str,
    /// The expression (empty for the mimic set, which is derived from the URDF).
    pub expression: &'static str,
    /// What it models.
    pub about: &'static str,
}

/// Panda hand centre point tracking a horizontal circle: 3 holonomic rows; `radius`,
/// angular rate `omega` and centre `cx, cy, cz` are parameters.
pub const PANDA_CIRCLE: ShippedConstraint = ShippedConstraint {
    robot: "panda",
    name: "circle",
    expression: r#"
        let p = position("panda_hand_tcp");
        let r = param("radius");
        let w = param("omega");
        [
            p.x - (param("cx") + r * cos(w * t)),
            p.y - (param("cy") + r * sin(w * t)),
            p.z - param("cz"),
        ]"#,
    about: "hand TCP on a horizontal circle (centre cx, cy, cz; radius; rate omega)",
};

/// Panda hand pointing straight down (its z axis along −z of the base, its x axis in the
/// base x–z plane) while its position follows a reference signal: 6 holonomic rows.
pub const PANDA_ORIENTATION_HOLD: ShippedConstraint = ShippedConstraint {
    robot: "panda",
    name: "orientation_hold",
    expression: r#"
        let z = axis("panda_hand_tcp", 2);
        let x = axis("panda_hand_tcp", 0);
        let p = position("panda_hand_tcp");
        [
            z.x,
            z.y,
            x.y,
            p.x - reference("position", 0),
            p.y - reference("position", 1),
            p.z - reference("position", 2),
        ]"#,
    about: "hand TCP pointing down, position following reference `position[0..3]`",
};

/// Planar 3-link arm with a knife-edge (a blade or wheel) at its tip: the tip velocity
/// normal to the last link vanishes, `−sin(θ₁+θ₂+θ₃)·ẋ + cos(θ₁+θ₂+θ₃)·ẏ = 0`. One
/// genuinely non-integrable (nonholonomic) row.
pub const PLANAR3_KNIFE_EDGE: ShippedConstraint = ShippedConstraint {
    robot: "planar3",
    name: "knife_edge",
    expression: r#"
        let heading = q("joint1") + q("joint2") + q("joint3");
        let v = velocity("tip");
        -sin(heading) * v.x + cos(heading) * v.y"#,
    about: "knife-edge at the tip: no tip velocity normal to link 3 (nonholonomic)",
};

/// Planar 3-link arm with its tip pinned to the ground at `(ground_x, ground_y)`: a
/// four-bar linkage (the ground is the fourth bar) modelled as a tree plus 2 loop-closure
/// rows; one degree of freedom remains.
pub const PLANAR3_FOUR_BAR: ShippedConstraint = ShippedConstraint {
    robot: "planar3",
    name: "four_bar",
    expression: r#"
        let tip = position("tip");
        [tip.x - param("ground_x"), tip.y - param("ground_y")]"#,
    about: "four-bar linkage: tip pinned at (ground_x, ground_y)",
};

/// UR5 tool flat on a table at height `height`: the tool origin on the plane and the tool
/// z axis normal to it (two tilts) — 3 holonomic rows, so the closed chain keeps d = 3
/// degrees of freedom (McCarthy & Bobrow, example 2).
pub const UR5_PLANAR_CONTACT: ShippedConstraint = ShippedConstraint {
    robot: "ur5",
    name: "planar_contact",
    expression: r#"
        let n = axis("tool0", 2);
        [position("tool0").z - param("height"), n.x, n.y]"#,
    about: "tool0 in planar contact with a table at z = height (normal distance, two tilts)",
};

/// Testbot's `<mimic>` relations (`q_finger − (0.01·q_zeta_aux + 0.02) = 0`), derived from
/// the URDF by the Builder's `mimic_constraints()`.
pub const TESTBOT_MIMIC: ShippedConstraint = ShippedConstraint {
    robot: "testbot",
    name: "mimic",
    expression: "",
    about: "the URDF's <mimic> relations as holonomic rows",
};

/// Every shipped constraint set.
pub const ALL_CONSTRAINTS: [ShippedConstraint; 6] = [
    PANDA_CIRCLE,
    PANDA_ORIENTATION_HOLD,
    PLANAR3_KNIFE_EDGE,
    PLANAR3_FOUR_BAR,
    UR5_PLANAR_CONTACT,
    TESTBOT_MIMIC,
];

/// Two Pandas holding one rigid workpiece (`dual_panda.urdf`): the right hand's position and
/// two axes' directions in the left hand's frame stay fixed (`d0…d2`, `c0…c2`, set from the
/// start pose). Used by the `dual-arm` TOPP example; not in [`ALL_CONSTRAINTS`] (the
/// 14-coordinate robot has only its core and path kernels generated).
pub const DUAL_PANDA_GRASP: ShippedConstraint = ShippedConstraint {
    robot: "dual_panda",
    name: "grasp",
    expression: r#"
        let d = position("right_panda_hand_tcp") - position("left_panda_hand_tcp");
        let lx = axis("left_panda_hand_tcp", 0);
        let ly = axis("left_panda_hand_tcp", 1);
        let lz = axis("left_panda_hand_tcp", 2);
        let rx = axis("right_panda_hand_tcp", 0);
        let ry = axis("right_panda_hand_tcp", 1);
        [
            dot(lx, d) - param("d0"),
            dot(ly, d) - param("d1"),
            dot(lz, d) - param("d2"),
            dot(rx, ly) - param("c0"),
            dot(rx, lz) - param("c1"),
            dot(ry, lz) - param("c2"),
        ]"#,
    about: "two Panda hands rigidly holding one workpiece (6 grasp rows)",
};
