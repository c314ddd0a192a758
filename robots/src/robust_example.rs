//! The setup of the controller comparison (`gendyn compare`, the DCAL tests) for any
//! shipped robot: a quintic reference through waypoints around the robot's start pose, a
//! plant with an unknown payload at the flange, heavier links and joint friction, and the
//! uncertainty box the DCAL-like controller's bounds are computed for. On the Panda this
//! is the comparison of the README.

use crate::defaults::{flange, start_pose};
use crate::ShippedRobot;
use gendyn_control::dcal::{PayloadBox, Uncertainty};
use gendyn_control::reference::QuinticSegments;
use gendyn_core::{Model, ModelError};

/// The Panda's flange, the link its payload hangs on.
pub const PANDA_FLANGE: &str = "panda_link8";

/// Where the plant's payload sits (centre of mass in the flange frame, m).
pub const PAYLOAD_COM: [f64; 3] = [0.0, 0.0, 0.05];

/// The plant's link masses relative to the nominal model.
pub const PLANT_LINK_SCALE: f64 = 1.03;

/// The plant's viscous friction on every joint (N·m·s/rad).
pub const PLANT_VISCOUS: f64 = 0.1;

/// The plant's Coulomb friction on every joint (N·m).
pub const PLANT_COULOMB: f64 = 0.3;

/// Time per reference segment (s).
pub const SEGMENT_TIME: f64 = 1.25;

/// Offsets from the start pose (rad, or m on a prismatic joint) the reference cycles
/// through; joint `i` takes column `i mod 7`.
const OFFSETS: [[f64; 7]; 4] = [
    [0.4, 0.3, -0.4, 0.3, 0.5, -0.3, 0.6],
    [0.0, 0.5, 0.3, 0.5, -0.4, 0.3, -0.6],
    [-0.4, 0.2, 0.4, -0.2, 0.4, 0.4, 0.3],
    [0.2, -0.2, -0.3, 0.4, -0.5, -0.2, -0.4],
];

/// Share of a joint's range kept clear at either end by the waypoints.
const LIMIT_MARGIN: f64 = 0.1;

/// The comparison's setup on one robot.
#[derive(Clone, Debug)]
pub struct RobustExample {
    /// The robot's name.
    pub robot: &'static str,
    /// Its nominal model (what the controllers know).
    pub nominal: Model,
    /// The reference's first and last pose ([`crate::defaults::start_pose`]).
    pub start: Vec<f64>,
    /// The link the payload hangs on ([`crate::defaults::flange`]).
    pub flange: String,
}

impl RobustExample {
    /// The setup on a shipped fixed-base robot. Errs if its URDF does not load, or if the
    /// robot has a floating base (the comparison tracks joint references of an arm).
    pub fn new(robot: &'static ShippedRobot) -> Result<Self, ModelError> {
        if !robot.is_fixed_base() {
            return Err(ModelError::Edit {
                element: format!("robot \"{}\"", robot.name),
                reason:
                    "has a floating base; the robust-tracking comparison needs a fixed-base arm"
                        .into(),
            });
        }
        let nominal = robot.model()?;
        Ok(RobustExample {
            robot: robot.name,
            start: start_pose(Some(robot.name), &nominal),
            flange: flange(Some(robot.name), &nominal),
            nominal,
        })
    }

    /// The Panda's setup.
    pub fn panda() -> Self {
        RobustExample::new(&crate::PANDA).expect("the shipped Panda loads")
    }

    /// The number of coordinates.
    pub fn nv(&self) -> usize {
        self.start.len()
    }

    /// The reference's knots: from the start pose through waypoints `start + offset`
    /// (cycling through four offsets, one every [`SEGMENT_TIME`], kept inside the joint
    /// limits with a margin of a tenth of the range) back to the start pose, for
    /// `duration` rounded up to whole segments (at least two). Returns `(times, waypoints)`.
    pub fn waypoints(&self, duration: f64) -> (Vec<f64>, Vec<Vec<f64>>) {
        let segments = ((duration.max(0.0) / SEGMENT_TIME).ceil() as usize).clamp(2, 100_000);
        let joints = self.nominal.joints();
        let mut waypoints = vec![self.start.clone()];
        for k in 1..segments {
            let d = &OFFSETS[(k - 1) % OFFSETS.len()];
            waypoints.push(
                (0..self.nv())
                    .map(|i| {
                        let x = self.start[i] + d[i % d.len()];
                        let l = &joints[i].limits;
                        if l.lower.is_finite() && l.upper.is_finite() {
                            let margin = LIMIT_MARGIN * (l.upper - l.lower);
                            x.clamp(l.lower + margin, l.upper - margin)
                        } else {
                            x
                        }
                    })
                    .collect(),
            );
        }
        waypoints.push(self.start.clone());
        let times = (0..=segments).map(|k| k as f64 * SEGMENT_TIME).collect();
        (times, waypoints)
    }

    /// The reference: C² quintic segments through [`RobustExample::waypoints`], from rest to
    /// rest, velocities at interior waypoints by central differences.
    pub fn reference(&self, duration: f64) -> QuinticSegments {
        let (times, waypoints) = self.waypoints(duration);
        QuinticSegments::through(&times, &waypoints).expect("valid by construction")
    }

    /// The plant: the nominal model with a point-mass `payload` (kg) at [`PAYLOAD_COM`] on
    /// the flange, links [`PLANT_LINK_SCALE`] heavier, and [`PLANT_VISCOUS`],
    /// [`PLANT_COULOMB`] friction on every joint (used by `Plant::from_model`).
    pub fn plant(&self, payload: f64) -> Result<Model, ModelError> {
        let mut m = self.nominal.clone();
        for link in self.nominal.frame_names() {
            m.scale_link_mass(link, PLANT_LINK_SCALE)?;
        }
        if payload > 0.0 {
            m.add_payload(&self.flange, payload, PAYLOAD_COM, [[0.0; 3]; 3])?;
        }
        for j in self.nominal.joint_names() {
            m.set_joint_friction(j, PLANT_VISCOUS, PLANT_COULOMB)?;
        }
        Ok(m)
    }

    /// What the DCAL-like controller is told about the plant: a payload of up to `payload`
    /// kg with its centre of mass in a 10 cm box below the flange (`x, y ∈ ±5 cm`,
    /// `z ∈ [0, 10] cm`), link masses within ±5 %, viscous friction up to 0.2 N·m·s/rad and
    /// Coulomb friction up to 0.5 N·m per joint, no disturbance. The plant of
    /// [`RobustExample::plant`] lies inside it.
    pub fn uncertainty(&self, payload: f64) -> Uncertainty {
        Uncertainty {
            payload: (payload > 0.0).then(|| PayloadBox {
                link: self.flange.clone(),
                mass: [0.0, payload],
                com_min: [-0.05, -0.05, 0.0],
                com_max: [0.05, 0.05, 0.1],
            }),
            link_mass_scale: 0.05,
            viscous: vec![0.2; self.nv()],
            coulomb: vec![0.5; self.nv()],
            disturbance: 0.0,
        }
    }
}
