//! Generates the kernels of every shipped robot into `$OUT_DIR` (see `src/lib.rs`).

use gendyn_codegen::{BatchKernel, OptionalKernel, Robot, Root};
use std::path::PathBuf;

/// The shipped constraint sets (the same file is the crate's `constraint_sets` module).
#[allow(dead_code)]
mod constraint_sets {
    include!("src/constraint_sets.rs");
}
use constraint_sets::ALL_CONSTRAINTS;

const ALL: &[OptionalKernel] = &OptionalKernel::ALL;
/// The kernels the Panda also has in batch form (SIMD lanes): what TOPP's grid table and
/// the batch APIs evaluate at many states.
const PANDA_BATCH: [BatchKernel; 4] = [
    BatchKernel::MassMatrix,
    BatchKernel::InverseDynamics,
    BatchKernel::ForwardDynamics,
    BatchKernel::PathCoefficients,
];
/// (URDF file, type name, links with kinematics kernels, optional kernels)
const ROBOTS: &[(&str, &str, &[&str], &[OptionalKernel])] = &[
    ("planar2.urdf", "Planar2", &["tip"], ALL),
    ("planar3.urdf", "Planar3", &["tip"], ALL),
    ("panda.urdf", "Panda", &["panda_hand", "panda_link8"], ALL),
    (
        "ur5.urdf",
        "Ur5",
        &["tool0"],
        &[
            OptionalKernel::ForwardDynamics,
            OptionalKernel::PathCoefficients,
            OptionalKernel::ConstraintDerivatives,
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
    // The URDFs are shared with `gendyn-robots` (one copy, beside both crates).
    let urdf_dir = manifest.join("..").join("urdf");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=../urdf");
    println!("cargo:rerun-if-changed=src/constraint_sets.rs");
    for (file, name, links, kernels) in ROBOTS {
        let path = urdf_dir.join(file);
        let result = Robot::from_urdf(&path).and_then(|r| {
            let r = kernels
                .iter()
                .fold(r.name(name).links(links.iter().copied()), |r, k| {
                    r.kernel(*k)
                });
            let r = if *name == "Panda" {
                PANDA_BATCH.into_iter().fold(r, Robot::batch)
            } else {
                r
            };
            let robot = file.trim_end_matches(".urdf");
            let r = ALL_CONSTRAINTS
                .iter()
                .filter(|c| c.robot == robot)
                .fold(r, |r, c| {
                    if c.expression.is_empty() {
                        r.mimic_constraints()
                    } else {
                        r.constraint(c.name, c.expression)
                    }
                });
            r.write(out.join(format!("{}.rs", name.to_lowercase())))
        });
        if let Err(e) = result {
            eprintln!("error: generating {file}: {e}");
            std::process::exit(1);
        }
    }
    // The two-arm TOPP example: core kernels, path coefficients and its grasp rows only.
    let grasp = &constraint_sets::DUAL_PANDA_GRASP;
    let result = Robot::from_urdf(urdf_dir.join("dual_panda.urdf")).and_then(|r| {
        r.name("DualPanda")
            .kernel(OptionalKernel::PathCoefficients)
            .constraint(grasp.name, grasp.expression)
            .write(out.join("dual_panda.rs"))
    });
    if let Err(e) = result {
        eprintln!("error: generating dual_panda.urdf: {e}");
        std::process::exit(1);
    }
    // Floating-base robots: Solo-12 with every kernel that applies (no path kernel: a path
    // runs in a vector space); Talos (50 DoF) with the core kernels, ABA, the centre of
    // mass and the motion of its soles and torso (its contact scenario's rows), to keep
    // its build time in check.
    for (file, name, links, groups, kernels, laws) in FLOATING {
        let result =
            Robot::from_urdf_with_root(urdf_dir.join(file), Root::FreeFlyer).and_then(|r| {
                let r = r.name(name).links(links.iter().copied());
                let r = groups
                    .iter()
                    .fold(r, |r, g| r.link_motion_group(g.iter().copied()));
                let r = if kernels.is_empty() {
                    r.all_kernels()
                } else {
                    kernels.iter().fold(r, |r, k| r.kernel(*k))
                };
                let r = laws.iter().fold(r, |r, (contacts, rows, task, task_rows)| {
                    r.underactuated_law(
                        contacts.iter().copied(),
                        *rows,
                        task.iter().copied(),
                        *task_rows,
                    )
                });
                r.write(out.join(format!("{}.rs", name.to_lowercase())))
            });
        if let Err(e) = result {
            eprintln!("error: generating {file}: {e}");
            std::process::exit(1);
        }
    }
}

/// (URDF file, type name, links, groups of links whose motions are evaluated together —
/// its contact scenario's feet, and its task's link —, optional kernels; empty = all that
/// apply, underactuated laws) of the floating-base robots, generated with a free-flyer root.
type Floating = (
    &'static str,
    &'static str,
    &'static [&'static str],
    &'static [&'static [&'static str]],
    &'static [OptionalKernel],
    &'static [Law],
);

/// An underactuated law: (contact links, rows per contact, task links, task rows).
type Law = (
    &'static [&'static str],
    usize,
    &'static [&'static str],
    usize,
);
const FLOATING: &[Floating] = &[
    (
        "solo12.urdf",
        "Solo12",
        &["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT", "base_link"],
        &[
            &["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"],
            &["base_link"],
        ],
        &[],
        // The `stand_sway` scenario: four point feet, the base pose.
        &[(
            &["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"],
            3,
            &["base_link"],
            6,
        )],
    ),
    (
        "talos.urdf",
        "Talos",
        &["left_sole_link", "right_sole_link", "torso_2_link"],
        &[&["left_sole_link", "right_sole_link"], &["torso_2_link"]],
        &[
            OptionalKernel::ForwardDynamics,
            OptionalKernel::CenterOfMass,
            OptionalKernel::LinkMotion,
        ],
        &[],
    ),
];
