//! The `robot!` macro: a robot with constraints compiles, forward dynamics comes by default,
//! a typed call of a kernel that was not generated does not compile; each kind of bad input is a
//! `compile_error!` at the offending span with the expected message (`tests/ui/*.stderr`,
//! written by `TRYBUILD=overwrite` and reviewed).
//!
//! The cases name the URDF relative to trybuild's project directory
//! (`<target>/tests/trybuild/gendyn-macros/`), so they need the default target directory.

#[test]
fn robot_macro_errors_point_at_the_offending_tokens() {
    if std::env::var_os("CARGO_TARGET_DIR").is_some() {
        eprintln!("skipped: the ui cases assume the default target directory");
        return;
    }
    let t = trybuild::TestCases::new();
    t.pass("tests/ui/pass_*.rs");
    t.compile_fail("tests/ui/constraint_*.rs");
    t.compile_fail("tests/ui/unknown_*.rs");
    t.compile_fail("tests/ui/missing_urdf.rs");
    t.compile_fail("tests/ui/kernel_not_generated.rs");
}
