//! # gendyn-planning
//!
//! Time-optimal motion along a path (McCarthy & Bobrow's formulation, with reachability
//! analysis and bang-bang integration): paths ([`path`]: splines, straight lines, paths on
//! a constraint manifold), the small linear programs of general systems ([`lp`]), and the
//! solvers ([`topp`]), over any [`gendyn_core::Dynamics`].

/// The small dense LP solver (it lives in `gendyn-core`, shared with the contact-force
/// objective of the underactuated tracking law).
pub use gendyn_core::lp;
pub mod path;
pub mod topp;
