//! # gendyn-planning
//!
//! Time-optimal motion along a path (McCarthy & Bobrow's formulation, with reachability
//! analysis and bang-bang integration): paths ([`path`]: splines, straight lines, paths on
//! a constraint manifold), the small linear programs of general systems ([`lp`]), and the
//! solvers ([`topp`]), over any [`gendyn_core::Dynamics`].

pub mod lp;
pub mod path;
pub mod topp;
