//! # gendyn-codegen
//!
//! The code generator: a symbolic scalar ([`Sym`]) implementing the core's
//! [`Scalar`](gendyn_core::Scalar), a hash-consed expression [`Graph`], kernels built by
//! running the core's generic algorithms on it ([`kernels`]), emission of straight-line
//! Rust ([`emit`]), constraint expressions and their derivation to `A q̈ = b`
//! ([`constraint`], with a run-time interpreter), and the [`Robot`] builder for `build.rs`.
//!
//! Emitted code depends only on `gendyn-core` (and nalgebra, which it re-exports); so does
//! this crate, never on the control or planning crates.
//! Generation is deterministic: the same URDF gives byte-identical files on every host.

pub mod builder;
pub mod constraint;
pub mod diff;
pub mod emit;
pub mod graph;
pub mod kernels;
pub mod suggest;

pub use builder::{BatchKernel, CodegenError, Generated, OptionalKernel, Robot};
pub use constraint::{ConstraintSet, Interpreted};
/// The core this generator instantiates symbolically.
pub use gendyn_core as core;
pub use gendyn_core::Root;
pub use graph::{Graph, Sym};
