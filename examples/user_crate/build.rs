//! Generate the two-link arm's kernels and one constraint set into OUT_DIR.
use gendyn_codegen::Robot;

fn main() {
    let out = std::path::PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    let generated = Robot::from_urdf("urdf/planar2.urdf").and_then(|robot| {
        robot
            .name("Arm")
            .links(["tip"])
            // The tip on the circle of radius `r` about (cx, cz), angle following a reference:
            // two holonomic rows, parameters and reference signal are call arguments.
            .constraint(
                "circle",
                r#"let p = position("tip");
                   let th = reference("angle", 0);
                   [p.x - (param("cx") + param("r") * cos(th)),
                    p.z - (param("cz") + param("r") * sin(th))]"#,
            )
            .runtime_crate("gendyn") // this crate depends on the facade only
            .write(out.join("arm.rs"))
    });
    if let Err(e) = generated {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
