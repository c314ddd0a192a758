//! # gendyn-control
//!
//! Controllers and their simulation over any [`gendyn_core::Dynamics`] (generic model or
//! generated robot): the set of all exact tracking controllers ([`tracking`], the
//! Moore–Penrose law of Udwadia & Kalaba), the DCAL-like robust law with its analysis
//! ([`dcal`]), the PD and computed-torque baselines they are compared with ([`baseline`]),
//! the plant and integrators ([`simulate`]), joint references for them to follow
//! ([`reference`](mod@reference)), and the small dense linear algebra their real-time steps run on
//! ([`linalg`]).

pub mod baseline;
pub mod dcal;
pub mod linalg;
pub mod reference;
pub mod simulate;
pub mod tracking;
