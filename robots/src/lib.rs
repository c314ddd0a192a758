//! # gendyn-robots
//!
//! The robots shipped with gendyn and what is built on them: the URDFs, generated types and
//! constraint sets of `gendyn-robot-kernels` (re-exported here: [`Panda`], [`PandaCircle`],
//! [`ALL`], [`by_name`], …), the TOPP examples with their default paths
//! ([`topp_examples`]) and the robust-tracking comparison's setup ([`robust_example`]).

pub use gendyn_robot_kernels::*;

pub mod robust_example;
pub mod topp_examples;

/// The Panda's "ready" pose (rad), the start of the demo, `gendyn track` and the
/// comparison's reference.
pub const PANDA_READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
