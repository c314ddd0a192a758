//! # gendyn
//!
//! Compile a robot: from a URDF (and, in later releases, constraint expressions) gendyn
//! produces the rigid-body dynamics of that robot and a runtime that uses them for exact
//! tracking control, time-optimal motion along a path and robust control.
//!
//! This facade re-exports [`gendyn_runtime`]; depend on `gendyn` alone.
//!
//! ```
//! use gendyn::{Dynamics, Model, ModelDynamics};
//! let model = Model::from_urdf_str(gendyn::doc_example_urdf(), "two-link.urdf").unwrap();
//! let mut robot = ModelDynamics::new(model);
//! let q = [0.3, -0.2];
//! let mut m = [0.0; 4];
//! robot.mass_matrix(&q, &mut m).unwrap();
//! assert!(m[0] > 0.0 && (m[1] - m[2]).abs() < 1e-12);
//! ```

pub use gendyn_runtime::*;
