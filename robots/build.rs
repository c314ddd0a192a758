//! Generates the kernels of every shipped robot into `$OUT_DIR` (see `src/lib.rs`).

use gendyn_codegen::{OptionalKernel, Robot};
use std::path::PathBuf;

const ALL: &[OptionalKernel] = &OptionalKernel::ALL;
/// (URDF file, type name, links with kinematics kernels, optional kernels)
const ROBOTS: &[(&str, &str, &[&str], &[OptionalKernel])] = &[
    ("planar2.urdf", "Planar2", &["tip"], ALL),
    ("panda.urdf", "Panda", &["panda_hand", "panda_link8"], ALL),
    (
        "ur5.urdf",
        "Ur5",
        &["tool0"],
        &[
            OptionalKernel::ForwardDynamics,
            OptionalKernel::PathCoefficients,
        ],
    ),
    (
        "iiwa14.urdf",
        "Iiwa14",
        &["iiwa_link_ee"],
        &[
            OptionalKernel::ForwardDynamics,
            OptionalKernel::PathCoefficients,
        ],
    ),
    ("testbot.urdf", "Testbot", &["tool", "aux_link"], ALL),
];

fn main() {
    let manifest =
        PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    println!("cargo:rerun-if-changed=build.rs");
    for (file, name, links, kernels) in ROBOTS {
        let path = manifest.join("urdf").join(file);
        let result = Robot::from_urdf(&path).and_then(|r| {
            let r = kernels
                .iter()
                .fold(r.name(name).links(links.iter().copied()), |r, k| {
                    r.kernel(*k)
                });
            r.write(out.join(format!("{}.rs", name.to_lowercase())))
        });
        if let Err(e) = result {
            eprintln!("error: generating {file}: {e}");
            std::process::exit(1);
        }
    }
}
