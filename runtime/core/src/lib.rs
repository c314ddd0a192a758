//! # gendyn-core
//!
//! The core of gendyn: the robot [`Model`] loaded from URDF, the rigid-body algorithms
//! ([`algo`]) written once over a [`Scalar`] so that the code generator can run them
//! symbolically, the numeric [`Dynamics`] interface that the generic model
//! ([`ModelDynamics`]) and generated robots both implement, the [`Constraint`] interface of
//! constraint sets, joint-space references ([`trajectory`]) and the errors.
//!
//! The code generator and every generated robot depend on this crate only; the control
//! laws (`gendyn-control`) and the planners (`gendyn-planning`) build on it. No `syn`, no
//! `quote`: parsing and code generation live in `gendyn-codegen`.

pub mod algo;
pub mod allocation_count;
pub mod configuration;
pub mod constraint;
pub mod contact;
pub mod dynamics;
pub mod error;
pub mod kernel;
pub mod lanes;
pub mod lp;
pub mod model;
pub mod parallel;
pub mod random;
pub mod scalar;
pub mod spatial;
pub mod task;
pub mod text_file;
pub mod trajectory;
pub mod tree_factor;
pub mod underactuated;

pub use algo::JacobianFrame;
pub use constraint::{
    Constraint, ConstraintBuffers, ConstraintState, ConstraintTerms, ReferenceSignals,
};
pub use contact::{Contact, ContactKind, ContactSet, FrictionCone, LinkMotionKernel};
pub use dynamics::{Dynamics, ModelDynamics};
pub use error::{DynamicsError, ModelError};
pub use model::urdf::UrdfOptions;
pub use model::{Joint, JointKind, JointLimits, Model, Root};
pub use nalgebra;
pub use scalar::Scalar;
pub use task::{CenterOfMassTask, ConstraintStack, FramePoseTask};
pub use trajectory::{JointReference, JointTrajectory};
pub use underactuated::{LawForm, UnderactuatedLawKernel};
