//! # gendyn-runtime
//!
//! The runtime half of gendyn: the robot [`Model`] loaded from URDF, the rigid-body
//! algorithms ([`algo`]) written once over a [`Scalar`] so that the code generator can run
//! them symbolically, and the numeric [`Dynamics`] interface that the generic model
//! ([`ModelDynamics`]) and generated robots both implement.
//!
//! No `syn`, no `quote`: parsing and code generation live in `gendyn-codegen`.

pub mod algo;
pub mod constraint;
pub mod dcal;
pub mod dynamics;
pub mod error;
pub mod linalg;
pub mod lp;
pub mod model;
pub mod path;
pub mod random;
pub mod reference;
pub mod scalar;
pub mod simulate;
pub mod spatial;
pub mod topp;
pub mod tracking;

pub use algo::JacobianFrame;
pub use constraint::{Constraint, ConstraintBuffers, ConstraintState, ConstraintTerms};
pub use dynamics::{Dynamics, ModelDynamics};
pub use error::{DynamicsError, ModelError};
pub use model::{Joint, JointKind, JointLimits, Model};
pub use nalgebra;
pub use scalar::Scalar;
