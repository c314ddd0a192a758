//! # gendyn-codegen
//!
//! The code generator (issue "Code generation I"): a symbolic scalar implementing
//! [`gendyn_runtime::Scalar`], a hash-consed expression graph, differentiation, and
//! emission of straight-line Rust kernels, with a `Builder` for `build.rs`.
//!
//! Not built yet. The runtime's algorithms are already generic over the scalar so that
//! this crate can run them symbolically without a second implementation.

/// The runtime this generator instantiates symbolically.
pub use gendyn_runtime as runtime;
