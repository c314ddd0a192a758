//! `gendyn generate`: write exactly what the `build.rs` Builder writes.

use gendyn_codegen::{OptionalKernel, Robot};
use std::path::PathBuf;

/// Arguments of `gendyn generate`.
#[derive(clap::Args)]
pub struct GenerateArgs {
    /// A URDF file, or the name of a shipped robot.
    urdf: String,
    /// Attach the root link by a free-flyer joint `root_joint` (a legged robot, a humanoid).
    #[arg(long)]
    floating_base: bool,
    /// Links to generate placement and Jacobian kernels for, comma-separated.
    #[arg(long, value_delimiter = ',')]
    links: Vec<String>,
    /// Optional kernels: aba, coriolis, path, rnea-derivatives, aba-derivatives,
    /// mass-matrix-derivative, jacobian-derivatives, mass-matrix-and-h,
    /// constraint-derivatives, or all.
    #[arg(long, value_delimiter = ',')]
    kernels: Vec<String>,
    /// A constraint set `NAME=EXPRESSION` (repeatable); a type per set is generated.
    #[arg(long = "constraint", allow_hyphen_values = true)]
    constraints: Vec<String>,
    /// Add the URDF's `<mimic>` relations as the constraint set `mimic`.
    #[arg(long)]
    mimic: bool,
    /// Name of the generated type (default: the URDF robot name in CamelCase).
    #[arg(long)]
    name: Option<String>,
    /// Path of the runtime crate in the generated code (`gendyn_core` or `gendyn`).
    #[arg(long, default_value = "gendyn_core")]
    runtime_crate: String,
    /// Output file.
    #[arg(short, long)]
    output: PathBuf,
}

pub fn run(args: &GenerateArgs) -> Result<(), String> {
    let model = crate::load_model(&args.urdf, args.floating_base)?;
    let file = std::path::Path::new(&args.urdf)
        .file_name()
        .map_or_else(|| args.urdf.clone(), |f| f.to_string_lossy().into_owned());
    let file = if file.ends_with(".urdf") {
        file
    } else {
        format!("{file}.urdf")
    };
    let mut robot = Robot::from_model(model, &file)
        .links(args.links.iter().cloned())
        .runtime_crate(&args.runtime_crate);
    if let Some(name) = &args.name {
        robot = robot.name(name);
    }
    for k in &args.kernels {
        robot = match (k.as_str(), OptionalKernel::from_short_name(k)) {
            ("all", _) => robot.all_kernels(),
            (_, Some(kernel)) => robot.kernel(kernel),
            (other, None) => {
                let names: Vec<&str> = OptionalKernel::ALL.iter().map(|k| k.short_name()).collect();
                return Err(format!(
                    "--kernels: unknown kernel `{other}` ({}, all)",
                    names.join(", ")
                ));
            }
        };
    }
    for c in &args.constraints {
        let (name, expr) = c
            .split_once('=')
            .ok_or_else(|| format!("--constraint: `{c}` is not `NAME=EXPRESSION`"))?;
        robot = robot.constraint(name.trim(), expr);
    }
    if args.mimic {
        robot = robot.mimic_constraints();
    }
    let generated = robot.write(&args.output).map_err(|e| e.to_string())?;
    println!("wrote {}", args.output.display());
    for (name, ops) in &generated.operation_counts {
        println!("  {name:<32} {ops:>7} ops");
    }
    Ok(())
}
