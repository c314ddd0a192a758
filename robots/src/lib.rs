//! # gendyn-robots
//!
//! The robots shipped with gendyn, as URDF data embedded in the crate (files under
//! `robots/urdf/`, sources and licences in `robots/urdf/README.md`). Generated kernels for
//! each will be added here by the code-generation issue.

use gendyn_runtime::{Model, ModelError};

/// A shipped robot description.
#[derive(Clone, Copy, Debug)]
pub struct ShippedRobot {
    /// Short name used by the CLI (`--robot NAME`).
    pub name: &'static str,
    /// File name under `robots/urdf/`.
    pub file: &'static str,
    /// The URDF text.
    pub urdf: &'static str,
    /// One line on what it is and where the numbers come from.
    pub about: &'static str,
}

impl ShippedRobot {
    /// Load the model.
    pub fn model(&self) -> Result<Model, ModelError> {
        Model::from_urdf_str(self.urdf, self.file)
    }
}

/// Planar two-link arm (closed forms are known: used by tests and docs).
pub const PLANAR2: ShippedRobot = ShippedRobot {
    name: "planar2",
    file: "planar2.urdf",
    urdf: include_str!("../urdf/planar2.urdf"),
    about: "planar 2-link arm, uniform rods 1 m / 1 kg and 0.8 m / 0.5 kg (written for gendyn)",
};

/// Franka Emika Panda, 7-DoF arm with the fingers fixed.
pub const PANDA: ShippedRobot = ShippedRobot {
    name: "panda",
    file: "panda.urdf",
    urdf: include_str!("../urdf/panda.urdf"),
    about: "Franka Emika Panda, 7-DoF, fingers fixed (example-robot-data panda.urdf, Apache-2.0)",
};

/// Universal Robots UR5, 6-DoF.
pub const UR5: ShippedRobot = ShippedRobot {
    name: "ur5",
    file: "ur5.urdf",
    urdf: include_str!("../urdf/ur5.urdf"),
    about: "Universal Robots UR5, 6-DoF (example-robot-data ur5_robot.urdf, BSD-3-Clause)",
};

/// KUKA LBR iiwa 14, 7-DoF.
pub const IIWA14: ShippedRobot = ShippedRobot {
    name: "iiwa14",
    file: "iiwa14.urdf",
    urdf: include_str!("../urdf/iiwa14.urdf"),
    about: "KUKA LBR iiwa 14, 7-DoF (Drake iiwa14_no_collision.urdf, BSD-3-Clause)",
};

/// A small test robot exercising prismatic and continuous joints, fixed joints mid-chain,
/// a branch, rotated inertial frames, non-unit axes, a massless link and a mimic joint.
pub const TESTBOT: ShippedRobot = ShippedRobot {
    name: "testbot",
    file: "testbot.urdf",
    urdf: include_str!("../urdf/testbot.urdf"),
    about: "URDF edge cases: prismatic/continuous/mimic joints, fixed joints mid-chain, a branch, rotated inertials, non-unit axes (written for gendyn)",
};

/// Every shipped robot.
pub const ALL: &[ShippedRobot] = &[PLANAR2, PANDA, UR5, IIWA14, TESTBOT];

/// A shipped robot by its short name.
pub fn by_name(name: &str) -> Option<&'static ShippedRobot> {
    ALL.iter().find(|r| r.name == name)
}
