//! # gendyn-macros
//!
//! The `robot!` procedural macro (issue "Constraint expressions … the `robot!` procedural
//! macro"): the same generated code as the `build.rs` Builder, inline, with errors as
//! `compile_error!` at the offending span. Not built yet; the crate exists so the workspace
//! has its final shape.
