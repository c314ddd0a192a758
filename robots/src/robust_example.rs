//! The setup of the controller comparison (`gendyn compare`, the DCAL tests): the
//! Panda following a quintic reference through waypoints around its ready pose, a plant
//! with an unknown payload at the flange, heavier links and joint friction, and the
//! uncertainty box the DCAL-like controller's bounds are computed for.

use crate::PANDA_READY;
use gendyn_control::dcal::{PayloadBox, Uncertainty};
use gendyn_control::reference::QuinticSegments;
use gendyn_core::{Model, ModelError};

/// The link the payload hangs on.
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

/// Offsets from the ready pose (rad) the reference cycles through.
const OFFSETS: [[f64; 7]; 4] = [
    [0.4, 0.3, -0.4, 0.3, 0.5, -0.3, 0.6],
    [0.0, 0.5, 0.3, 0.5, -0.4, 0.3, -0.6],
    [-0.4, 0.2, 0.4, -0.2, 0.4, 0.4, 0.3],
    [0.2, -0.2, -0.3, 0.4, -0.5, -0.2, -0.4],
];

/// The reference's knots: from the ready pose through waypoints `ready + offset` (cycling
/// through four offsets, one every [`SEGMENT_TIME`]) back to the ready pose, for `duration`
/// rounded up to whole segments (at least two). Returns `(times, waypoints)`.
pub fn panda_waypoints(duration: f64) -> (Vec<f64>, Vec<Vec<f64>>) {
    let segments = ((duration.max(0.0) / SEGMENT_TIME).ceil() as usize).clamp(2, 100_000);
    let mut waypoints = vec![PANDA_READY.to_vec()];
    for k in 1..segments {
        let d = &OFFSETS[(k - 1) % OFFSETS.len()];
        waypoints.push((0..7).map(|i| PANDA_READY[i] + d[i]).collect());
    }
    waypoints.push(PANDA_READY.to_vec());
    let times = (0..=segments).map(|k| k as f64 * SEGMENT_TIME).collect();
    (times, waypoints)
}

/// The reference: C² quintic segments through [`panda_waypoints`], from rest to rest,
/// velocities at interior waypoints by central differences.
pub fn panda_reference(duration: f64) -> QuinticSegments {
    let (times, waypoints) = panda_waypoints(duration);
    QuinticSegments::through(&times, &waypoints).expect("valid by construction")
}

/// The plant: the nominal Panda with a point-mass `payload` (kg) at [`PAYLOAD_COM`] on the
/// flange, links [`PLANT_LINK_SCALE`] heavier, and [`PLANT_VISCOUS`], [`PLANT_COULOMB`]
/// friction on every joint (used by `Plant::from_model`).
pub fn panda_plant(nominal: &Model, payload: f64) -> Result<Model, ModelError> {
    let mut m = nominal.clone();
    for link in nominal.frame_names() {
        m.scale_link_mass(link, PLANT_LINK_SCALE)?;
    }
    if payload > 0.0 {
        m.add_payload(PANDA_FLANGE, payload, PAYLOAD_COM, [[0.0; 3]; 3])?;
    }
    for j in nominal.joint_names() {
        m.set_joint_friction(j, PLANT_VISCOUS, PLANT_COULOMB)?;
    }
    Ok(m)
}

/// What the DCAL-like controller is told about the plant: a payload of up to `payload` kg
/// with its centre of mass in a 10 cm box below the flange (`x, y ∈ ±5 cm`, `z ∈ [0, 10] cm`),
/// link masses within ±5 %, viscous friction up to 0.2 N·m·s/rad and Coulomb friction up to
/// 0.5 N·m per joint, no disturbance. The plant of [`panda_plant`] lies inside it.
pub fn panda_uncertainty(payload: f64) -> Uncertainty {
    Uncertainty {
        payload: (payload > 0.0).then(|| PayloadBox {
            link: PANDA_FLANGE.into(),
            mass: [0.0, payload],
            com_min: [-0.05, -0.05, 0.0],
            com_max: [0.05, 0.05, 0.1],
        }),
        link_mass_scale: 0.05,
        viscous: vec![0.2; 7],
        coulomb: vec![0.5; 7],
        disturbance: 0.0,
    }
}
