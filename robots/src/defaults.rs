//! Where the shipped robots start and what their shipped constraint sets default to, so a
//! run of `gendyn track`, `gendyn compare` or the demo starts somewhere sensible and on its
//! constraints without the user choosing numbers.

use gendyn_core::{DynamicsError, Model, ModelDynamics};

/// The Panda's "ready" pose (rad), the start of the demo, `gendyn track` and the
/// comparison's reference.
pub const PANDA_READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

/// The UR5 with its tool pointing down (rad; its planar-contact set starts on the table).
pub const UR5_TOOL_DOWN: [f64; 6] = [
    0.0,
    -std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_2,
    -std::f64::consts::FRAC_PI_2,
    -std::f64::consts::FRAC_PI_2,
    0.0,
];

/// Radius of the Panda circle's default (m).
pub const PANDA_CIRCLE_RADIUS: f64 = 0.1;

/// Period of one revolution of the Panda circle's default (s).
pub const PANDA_CIRCLE_PERIOD: f64 = 5.0;

/// The start pose of `robot` (a shipped robot's name, or `None` for a user's URDF):
/// [`PANDA_READY`], [`UR5_TOOL_DOWN`], else the middle of each joint's limits (0 where a
/// joint has none). Its length is `model.nv()`.
pub fn start_pose(robot: Option<&str>, model: &Model) -> Vec<f64> {
    match robot {
        Some("panda") if model.nv() == PANDA_READY.len() => PANDA_READY.to_vec(),
        Some("ur5") if model.nv() == UR5_TOOL_DOWN.len() => UR5_TOOL_DOWN.to_vec(),
        _ => model
            .joints()
            .iter()
            .map(|j| {
                if j.limits.lower.is_finite() && j.limits.upper.is_finite() {
                    0.5 * (j.limits.lower + j.limits.upper)
                } else {
                    0.0
                }
            })
            .collect(),
    }
}

/// The link a payload hangs on for the robust-control comparison: the flange or tool
/// frame of a shipped robot, else the child link of the model's last joint.
pub fn flange(robot: Option<&str>, model: &Model) -> String {
    let named = match robot {
        Some("panda") => Some("panda_link8"),
        Some("ur5") => Some("tool0"),
        Some("iiwa14") => Some("iiwa_link_ee"),
        Some("planar2" | "planar3") => Some("tip"),
        Some("testbot") => Some("tool"),
        _ => None,
    };
    match named.filter(|l| model.frame_index(l).is_some()) {
        Some(link) => link.to_string(),
        None => model
            .joints()
            .last()
            .map_or_else(|| model.root_link().to_string(), |j| j.child_link.clone()),
    }
}

/// Default parameters of a shipped constraint set that put `q0` on its constraints: the
/// Panda circle (radius [`PANDA_CIRCLE_RADIUS`], one revolution in [`PANDA_CIRCLE_PERIOD`],
/// centred one radius behind the hand, so it starts at the hand), the four-bar (ground
/// pivot where the tip is), the UR5 table (at the tool's height). `None` for a set without
/// defaults. Errs when `q0` is not a configuration of `model`.
pub fn constraint_parameters(
    robot: &str,
    set: &str,
    q0: &[f64],
    model: &Model,
) -> Result<Option<Vec<f64>>, DynamicsError> {
    let mut generic = ModelDynamics::new(model.clone());
    let mut at = |link: &str| -> Result<[f64; 3], DynamicsError> {
        Ok(generic.link_placement(q0, link)?.trans.0)
    };
    Ok(match (robot, set) {
        ("panda", "circle") => {
            let (p, r) = (at("panda_hand_tcp")?, PANDA_CIRCLE_RADIUS);
            Some(vec![
                r,
                2.0 * std::f64::consts::PI / PANDA_CIRCLE_PERIOD,
                p[0] - r,
                p[1],
                p[2],
            ])
        }
        ("planar3", "four_bar") => {
            let p = at("tip")?;
            Some(vec![p[0], p[1]])
        }
        ("ur5", "planar_contact") => Some(vec![at("tool0")?[2]]),
        _ => None,
    })
}
