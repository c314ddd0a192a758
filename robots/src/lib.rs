//! # gendyn-robots
//!
//! The robots shipped with gendyn: URDF data embedded in the crate (files under
//! `robots/urdf/`, sources and licences in `robots/urdf/README.md`) and, for each, a type
//! with its generated kernels (`build.rs` runs `gendyn-codegen`), e.g. [`Panda`]. The
//! generated types implement the same [`Dynamics`] trait as the generic model, so
//! controllers and TOPP accept either.

use gendyn_runtime::{Dynamics, Model, ModelError};

/// Generated kernels, one module per robot (`include!`d from `$OUT_DIR`).
#[allow(clippy::all, clippy::pedantic, unused, missing_docs)]
pub mod generated {
    /// Planar two-link arm.
    pub mod planar2 {
        include!(concat!(env!("OUT_DIR"), "/planar2.rs"));
    }
    /// Franka Emika Panda.
    pub mod panda {
        include!(concat!(env!("OUT_DIR"), "/panda.rs"));
    }
    /// Universal Robots UR5.
    pub mod ur5 {
        include!(concat!(env!("OUT_DIR"), "/ur5.rs"));
    }
    /// KUKA LBR iiwa 14.
    pub mod iiwa14 {
        include!(concat!(env!("OUT_DIR"), "/iiwa14.rs"));
    }
    /// The URDF edge-case test robot.
    pub mod testbot {
        include!(concat!(env!("OUT_DIR"), "/testbot.rs"));
    }
}

pub use generated::iiwa14::Iiwa14;
pub use generated::panda::Panda;
pub use generated::planar2::Planar2;
pub use generated::testbot::Testbot;
pub use generated::ur5::Ur5;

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
    /// The generated Rust source (what `build.rs` wrote), for reading and for tests.
    pub generated_source: &'static str,
    /// The generated kernels as a [`Dynamics`] implementation.
    pub generated: fn() -> Box<dyn Dynamics + Send>,
    /// Links with generated kinematics kernels.
    pub generated_links: &'static [&'static str],
    /// The generated placement + WORLD Jacobian kernel, by link name (slices: 12 values
    /// rotation row-major + translation, then the 6×nv column-major Jacobian).
    pub link_kinematics: fn(&str, &[f64], &mut [f64]) -> bool,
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
    generated_source: include_str!(concat!(env!("OUT_DIR"), "/planar2.rs")),
    generated: || Box::new(Planar2),
    generated_links: &Planar2::LINKS,
    link_kinematics: |link, q, out| {
        link_kinematics_slices::<{ Planar2::NV }>(link, q, out, Planar2::link_kinematics)
    },
};

/// Franka Emika Panda, 7-DoF arm with the fingers fixed.
pub const PANDA: ShippedRobot = ShippedRobot {
    name: "panda",
    file: "panda.urdf",
    urdf: include_str!("../urdf/panda.urdf"),
    about: "Franka Emika Panda, 7-DoF, fingers fixed (example-robot-data panda.urdf, Apache-2.0)",
    generated_source: include_str!(concat!(env!("OUT_DIR"), "/panda.rs")),
    generated: || Box::new(Panda),
    generated_links: &Panda::LINKS,
    link_kinematics: |link, q, out| {
        link_kinematics_slices::<{ Panda::NV }>(link, q, out, Panda::link_kinematics)
    },
};

/// Universal Robots UR5, 6-DoF.
pub const UR5: ShippedRobot = ShippedRobot {
    name: "ur5",
    file: "ur5.urdf",
    urdf: include_str!("../urdf/ur5.urdf"),
    about: "Universal Robots UR5, 6-DoF (example-robot-data ur5_robot.urdf, BSD-3-Clause)",
    generated_source: include_str!(concat!(env!("OUT_DIR"), "/ur5.rs")),
    generated: || Box::new(Ur5),
    generated_links: &Ur5::LINKS,
    link_kinematics: |link, q, out| {
        link_kinematics_slices::<{ Ur5::NV }>(link, q, out, Ur5::link_kinematics)
    },
};

/// KUKA LBR iiwa 14, 7-DoF.
pub const IIWA14: ShippedRobot = ShippedRobot {
    name: "iiwa14",
    file: "iiwa14.urdf",
    urdf: include_str!("../urdf/iiwa14.urdf"),
    about: "KUKA LBR iiwa 14, 7-DoF (Drake iiwa14_no_collision.urdf, BSD-3-Clause)",
    generated_source: include_str!(concat!(env!("OUT_DIR"), "/iiwa14.rs")),
    generated: || Box::new(Iiwa14),
    generated_links: &Iiwa14::LINKS,
    link_kinematics: |link, q, out| {
        link_kinematics_slices::<{ Iiwa14::NV }>(link, q, out, Iiwa14::link_kinematics)
    },
};

/// A small test robot exercising prismatic and continuous joints, fixed joints mid-chain,
/// a branch, rotated inertial frames, non-unit axes, a massless link and a mimic joint.
pub const TESTBOT: ShippedRobot = ShippedRobot {
    name: "testbot",
    file: "testbot.urdf",
    urdf: include_str!("../urdf/testbot.urdf"),
    about: "URDF edge cases: prismatic/continuous/mimic joints, fixed joints mid-chain, a branch, rotated inertials, non-unit axes (written for gendyn)",
    generated_source: include_str!(concat!(env!("OUT_DIR"), "/testbot.rs")),
    generated: || Box::new(Testbot),
    generated_links: &Testbot::LINKS,
    link_kinematics: |link, q, out| link_kinematics_slices::<{Testbot::NV}>(link, q, out, Testbot::link_kinematics),
};

/// Every shipped robot.
pub const ALL: &[ShippedRobot] = &[PLANAR2, PANDA, UR5, IIWA14, TESTBOT];

/// A shipped robot by its short name.
pub fn by_name(name: &str) -> Option<&'static ShippedRobot> {
    ALL.iter().find(|r| r.name == name)
}

/// The typed `link_kinematics` function every generated robot has.
type TypedLinkKinematics<const N: usize> = fn(
    &str,
    &gendyn_runtime::nalgebra::SVector<f64, N>,
) -> Option<(
    gendyn_runtime::spatial::Transform<f64>,
    gendyn_runtime::nalgebra::SMatrix<f64, 6, N>,
)>;

/// Adapter from a generated typed `link_kinematics` to slices.
fn link_kinematics_slices<const N: usize>(
    link: &str,
    q: &[f64],
    out: &mut [f64],
    f: TypedLinkKinematics<N>,
) -> bool {
    if q.len() != N || out.len() != 12 + 6 * N {
        return false;
    }
    let Some((p, j)) = f(
        link,
        &gendyn_runtime::nalgebra::SVector::from_column_slice(q),
    ) else {
        return false;
    };
    out[..12].copy_from_slice(&p.to_array());
    out[12..].copy_from_slice(j.as_slice());
    true
}
