//! Generates kernels (M, h, g, RNEA, ABA) for every `*.urdf` under `$GENDYN_EXTRA_URDFS`
//! (searched recursively) and a registry of them. Without the variable, the registry is
//! empty. A file the model rejects is listed with its reason instead of failing the build.
//! With `GENDYN_EXTRA_ROOT=free-flyer` every file gets a free-flyer root (a legged robot, a
//! humanoid); `fixed` (the default) welds the root link to the world.

use gendyn_codegen::{OptionalKernel, Robot, Root};
use std::fmt::Write;
use std::path::{Path, PathBuf};

fn urdfs(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            urdfs(&p, out);
        } else if p.extension().is_some_and(|e| e == "urdf") {
            out.push(p);
        }
    }
}

fn main() {
    println!("cargo:rerun-if-env-changed=GENDYN_EXTRA_URDFS");
    println!("cargo:rerun-if-env-changed=GENDYN_EXTRA_ROOT");
    let (root, root_name) = match std::env::var("GENDYN_EXTRA_ROOT").as_deref() {
        Ok("free-flyer") => (Root::FreeFlyer, "FreeFlyer"),
        Ok("fixed") | Err(_) => (Root::Fixed, "Fixed"),
        Ok(other) => {
            eprintln!("error: GENDYN_EXTRA_ROOT must be `fixed` or `free-flyer`, got `{other}`");
            std::process::exit(1);
        }
    };
    println!("cargo:rerun-if-changed=build.rs");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR"));
    let mut files = Vec::new();
    if let Some(dir) = std::env::var_os("GENDYN_EXTRA_URDFS") {
        let dir = PathBuf::from(dir);
        println!("cargo:rerun-if-changed={}", dir.display());
        urdfs(&dir, &mut files);
    }
    let mut registry = format!(
        "/// How the files' root links are attached (`GENDYN_EXTRA_ROOT`).\npub const ROOT: gendyn_core::Root = gendyn_core::Root::{root_name};\n/// Every URDF found, in path order.\npub const EXTRA: &[ExtraUrdf] = &[\n"
    );
    let mut modules = String::new();
    for (k, path) in files.iter().enumerate() {
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        let shown = path.display().to_string();
        let robot = Robot::from_urdf_with_root(path, root).map(|r| {
            r.name(&format!("Extra{k}"))
                .kernel(OptionalKernel::ForwardDynamics)
        });
        let entry = match robot {
            Ok(r) if r.model().nv() == 0 => Err("no moving joints".to_string()),
            Ok(r) => match r.write(out.join(format!("extra{k}.rs"))) {
                Ok(_) => {
                    let _ = writeln!(modules, "#[allow(clippy::all, unused)] pub mod extra{k} {{ include!(concat!(env!(\"OUT_DIR\"), \"/extra{k}.rs\")); }}");
                    Ok(format!("|| Box::new(extra{k}::Extra{k})"))
                }
                Err(e) => Err(e.to_string()),
            },
            Err(e) => Err(e.to_string()),
        };
        let _ = match entry {
            Ok(ctor) => writeln!(
                registry,
                "    ExtraUrdf {{ stem: {stem:?}, path: {shown:?}, generated: Ok({ctor}) }},"
            ),
            Err(why) => writeln!(
                registry,
                "    ExtraUrdf {{ stem: {stem:?}, path: {shown:?}, generated: Err({why:?}) }},"
            ),
        };
    }
    registry.push_str("];\n");
    std::fs::write(out.join("registry.rs"), modules + &registry).expect("write registry");
}
