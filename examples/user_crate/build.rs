//! Generate the two-link arm's kernels into OUT_DIR.
use gendyn_codegen::{OptionalKernel, Robot};

fn main() {
    let out = std::path::PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    let generated = Robot::from_urdf("urdf/planar2.urdf").and_then(|robot| {
        robot
            .name("Arm")
            .links(["tip"])
            .kernel(OptionalKernel::ForwardDynamics)
            .runtime_crate("gendyn") // this crate depends on the facade only
            .write(out.join("arm.rs"))
    });
    if let Err(e) = generated {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
