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
//!
//! let urdf = r#"<robot name="pendulum">
//!   <link name="base"/>
//!   <joint name="hinge" type="revolute">
//!     <parent link="base"/><child link="bob"/><axis xyz="0 1 0"/>
//!     <limit lower="-3" upper="3" effort="10" velocity="5"/>
//!   </joint>
//!   <link name="bob">
//!     <inertial><origin xyz="0 0 -1"/><mass value="2"/>
//!       <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
//!   </link>
//! </robot>"#;
//! let mut robot = ModelDynamics::new(Model::from_urdf_str(urdf, "pendulum.urdf")?);
//! let (q, qd) = ([0.5], [0.0]);
//! let mut m = [0.0];
//! robot.mass_matrix(&q, &mut m)?;
//! assert!((m[0] - 2.0).abs() < 1e-12); // m l²
//! let mut g = [0.0];
//! robot.gravity_torque(&q, &mut g)?;
//! assert!((g[0] - 2.0 * 9.81 * 0.5f64.sin()).abs() < 1e-12); // m g l sin q
//! let mut c = [0.0];
//! robot.coriolis_matrix(&q, &qd, &mut c)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub use gendyn_runtime::*;
