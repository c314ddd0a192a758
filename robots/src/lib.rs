//! # gendyn-robots
//!
//! The robots shipped with gendyn and what is built on them: the URDFs, generated types and
//! constraint sets of `gendyn-robot-kernels` (re-exported here: [`Panda`], [`PandaCircle`],
//! [`ALL`], [`by_name`], …), the TOPP examples with their default paths
//! ([`topp_examples`]), the robust-tracking comparison's setup ([`robust_example`]) and the
//! robots' start poses and constraint defaults ([`defaults`]).

pub use gendyn_robot_kernels::*;

pub mod contact_examples;
pub mod defaults;
pub mod robust_example;
pub mod topp_examples;

pub use defaults::PANDA_READY;
