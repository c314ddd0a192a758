//! Error types of the runtime.

use std::path::PathBuf;

/// Why a robot description was rejected. Every variant names the file and the element.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The XML is malformed or not a URDF.
    #[error("{file}: not a valid URDF: {reason}")]
    Parse {
        /// The file.
        file: PathBuf,
        /// The parser's message.
        reason: String,
    },
    /// The description is well-formed XML but not a model we accept.
    #[error("{file}: {element}: {reason}")]
    Invalid {
        /// The file.
        file: PathBuf,
        /// The offending element, e.g. `joint "elbow"` or `link "base"`.
        element: String,
        /// What is wrong with it.
        reason: String,
    },
    /// An edit through the API names something the model does not have, or is invalid.
    #[error("{element}: {reason}")]
    Edit {
        /// The element named, e.g. `link "tool"`.
        element: String,
        /// What is wrong.
        reason: String,
    },
}

/// Why a numeric dynamics call failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DynamicsError {
    /// A joint reference has no value at `t` (e.g. a time-optimal motion along a
    /// constrained path whose projection fails there).
    #[error("reference at t = {t:.6} s: {reason}")]
    Reference {
        /// The time.
        t: f64,
        /// Why.
        reason: String,
    },
    /// An argument has the wrong length.
    #[error("argument `{name}` has length {got}, expected {expected}")]
    Dimension {
        /// The argument.
        name: &'static str,
        /// Its length.
        got: usize,
        /// The expected length.
        expected: usize,
    },
    /// An input is NaN or infinite.
    #[error("argument `{name}` has a non-finite entry at index {index}")]
    NonFinite {
        /// The argument.
        name: &'static str,
        /// The first non-finite index.
        index: usize,
    },
    /// An argument is finite but out of its range (a negative gain, a zero step, times that
    /// do not increase).
    #[error("argument `{name}` {reason}")]
    InvalidArgument {
        /// The argument.
        name: &'static str,
        /// What it must be, and what it was.
        reason: String,
    },
    /// A result is NaN or infinite (e.g. a constraint expression took `sqrt` of a negative
    /// number at this state).
    #[error("result `{name}` is not finite at index {index}")]
    NonFiniteResult {
        /// The result.
        name: &'static str,
        /// The first non-finite index.
        index: usize,
    },
    /// A matrix that must be symmetric positive definite is not (e.g. the mass matrix given
    /// to the tracking law, or its weighting).
    #[error(
        "matrix `{name}` is not positive definite (pivot {column} of its Cholesky factorisation)"
    )]
    NotPositiveDefinite {
        /// The matrix.
        name: &'static str,
        /// The failing column.
        column: usize,
    },
    /// An iteration (e.g. projecting onto the constraints) did not reach its tolerance.
    #[error("{what} did not converge (residual {residual:e})")]
    NotConverged {
        /// What was iterated.
        what: &'static str,
        /// The residual reached.
        residual: f64,
    },
    /// The joint-space inertia is singular, e.g. a joint that moves only massless bodies.
    #[error(
        "the mass matrix is singular at joint `{joint}` (it drives no inertia about its axis)"
    )]
    SingularInertia {
        /// The joint whose articulated inertia vanished.
        joint: String,
    },
    /// A generated robot was built without this kernel (kernels beyond M, h, g and RNEA
    /// are opt-in per robot).
    #[error(
        "robot `{robot}` was generated without the `{kernel}` kernel; enable it in its Builder"
    )]
    KernelNotGenerated {
        /// The generated robot type.
        robot: &'static str,
        /// The kernel.
        kernel: &'static str,
    },
    /// A constraint set's fused `M`, `h` kernel was generated for another model than the
    /// robot it is used with (e.g. a plant with a payload, or another robot).
    #[error(
        "constraint set `{constraint}`: its fused M, h kernel was generated for another model than this robot's (fingerprints {constraint_model:#018x} and {robot_model}); evaluate M, h through the robot instead (fused kernels off)"
    )]
    FusedModelMismatch {
        /// The constraint set.
        constraint: String,
        /// The fingerprint of the model its fused kernel was generated from.
        constraint_model: u64,
        /// The robot's fingerprint, or `none` when it has none.
        robot_model: String,
    },
    /// A configuration's quaternion is not of unit norm (beyond
    /// [`crate::configuration::QUATERNION_NORM_TOLERANCE`]).
    #[error("the quaternion of joint `{joint}` has norm {norm}, not 1 (normalise the configuration, e.g. with gendyn_core::configuration::normalize)")]
    NonUnitQuaternion {
        /// The joint (free-flyer or spherical).
        joint: String,
        /// Its norm.
        norm: f64,
    },
    /// A named link or frame does not exist.
    #[error("unknown link `{0}`")]
    UnknownLink(String),
    /// A generated robot was asked by name for a link kernel it was not generated with.
    #[error("link `{link}` has no generated {kernel} (generated for: {available})")]
    LinkNotGenerated {
        /// The link asked for.
        link: String,
        /// The kernel family, e.g. `kinematics`.
        kernel: &'static str,
        /// The links that have it.
        available: &'static str,
    },
}
