//! # gendyn
//!
//! Compile a robot: from a URDF and constraint expressions gendyn produces the rigid-body
//! dynamics of that robot and `A(q, q̇, t) q̈ = b`, and a runtime that uses them for exact
//! tracking control, time-optimal motion along a path and robust control.
//!
//! This facade re-exports [`gendyn_core`] (model, algorithms, `Dynamics`, `Constraint`) at
//! its root, the controllers as [`control`] and the planners as [`planning`]; depend on
//! `gendyn` alone.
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
//!
//! A floating-base robot: Solo-12 with a free-flyer root (`nq = 19`, `nv = 18`; the README's
//! example).
//!
//! ```
//! use gendyn::{configuration, Dynamics, Model, ModelDynamics, Root};
//!
//! let model = Model::from_urdf_file_with_root("robots/urdf/solo12.urdf", Root::FreeFlyer)?;
//! let (nq, nv) = (model.nq(), model.nv());
//! assert_eq!((nq, nv), (19, 18));
//! let mut q = configuration::neutral(&model); // base at the origin, identity quaternion
//! q[2] = 0.3; // base height
//! let mut solo = ModelDynamics::new(model);
//! let mut m = vec![0.0; nv * nv];
//! solo.mass_matrix(&q, &mut m)?; // 18×18, the base's 6×6 block first
//! assert!((m[0] - 2.5).abs() < 1e-4); // the robot's mass (2.5 kg) on the base's x row
//! let com = solo.center_of_mass(&q, None)?;
//! let mut a_g = vec![0.0; 6 * nv]; // centroidal momentum matrix (Pinocchio's ccrba)
//! solo.centroidal_momentum_matrix(&q, &mut a_g)?;
//! assert!((com[2] - (0.3 - 0.0345)).abs() < 1e-3);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub use gendyn_core::*;

/// Controllers and their simulation (`gendyn-control`).
pub use gendyn_control as control;
/// Paths and time-optimal motion along them (`gendyn-planning`).
pub use gendyn_planning as planning;

/// Generate a robot's dynamics and constraint sets at compile time (see
/// [`gendyn_macros::robot`]).
///
/// ```
/// gendyn::robot! {
///     name: Arm,
///     urdf: "robots/urdf/planar2.urdf",
///     links: ["tip"],
///     constraints: {
///         // The tip on the vertical line x = `x0`, its height following a reference.
///         reach = {
///             let p = position("tip");
///             [p.x - param("x0"), p.z - reference("height", 0)]
///         },
///     },
/// }
/// use gendyn::nalgebra::{SVector, Vector2};
/// let (q, qd) = (Vector2::new(0.3, 0.9), Vector2::new(0.5, -0.2));
/// let height = gendyn::ReferenceSignals {
///     value: SVector::<f64, 1>::new(0.4),
///     rate: SVector::<f64, 1>::new(0.1),
///     acceleration: SVector::<f64, 1>::zeros(),
/// };
/// let terms = ArmReach::terms(&q, &qd, 0.0, &ArmReachParams { x0: 1.2 }, &height);
/// let (a, phi) = (terms.a, terms.phi);
/// // A = ∂Φ/∂q: rows x and z of the tip's Jacobian (LOCAL_WORLD_ALIGNED).
/// let (p, world) = Arm::link_kinematics("tip", &q).unwrap();
/// let mut j = [0.0; 12];
/// let lwa = gendyn::JacobianFrame::LocalWorldAligned;
/// gendyn::algo::jacobian_from_world(&p, [0.0; 3], lwa, world.as_slice(), &mut j)?;
/// for k in 0..2 {
///     assert!((a[(0, k)] - j[6 * k]).abs() < 1e-12 && (a[(1, k)] - j[6 * k + 2]).abs() < 1e-12);
/// }
/// assert!((phi[0] - (p.translation().x - 1.2)).abs() < 1e-12);
/// assert_eq!(ArmReach::PARAMETERS, ["x0"]);
/// assert_eq!(ArmReach::REFERENCES, ["height[0]"]);
/// # Ok::<(), gendyn::DynamicsError>(())
/// ```
pub use gendyn_macros::robot;
