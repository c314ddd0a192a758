//! The user-side check of generated code on your own URDFs.
//!
//! ```text
//! GENDYN_EXTRA_URDFS=/path/to/urdfs cargo test --release -p gendyn-extra-urdfs -- --nocapture
//! ```
//!
//! compiles the emitted kernels of every `*.urdf` under that folder and compares each
//! robot's M, h, g, RNEA and ABA with the generic path at random states, printing one line
//! per file: `<file stem>: worst error …` (or why it was skipped). With
//! `GENDYN_EXTRA_ROOT=free-flyer` each file gets a free-flyer root first (legged robots,
//! humanoids: `q` then starts with the base position and quaternion).

/// Makes the generated robot of one URDF.
pub type Constructor = fn() -> Box<dyn gendyn_core::Dynamics>;

/// One URDF found under `$GENDYN_EXTRA_URDFS`.
pub struct ExtraUrdf {
    /// File stem (printed first on the report line).
    pub stem: &'static str,
    /// Path as found.
    pub path: &'static str,
    /// The generated robot, or why the file was skipped.
    pub generated: Result<Constructor, &'static str>,
}

include!(concat!(env!("OUT_DIR"), "/registry.rs"));
