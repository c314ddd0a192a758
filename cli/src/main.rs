//! `gendyn`: inspect a URDF, evaluate its dynamics, run the demo.

mod bench;
mod compare;
mod constraint;
mod contact;
mod demo;
mod eval;
mod generate;
mod inspect;
mod plot;
mod topp;
mod track;

use clap::{Parser, Subcommand};
use gendyn_core::{Model, Root, UrdfOptions};
use std::path::Path;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "gendyn",
    version,
    about = "Compile a robot: rigid-body dynamics from URDF, tracking control, time-optimal paths"
)]
struct Cli {
    /// Load URDF files whose inertia tensors are indefinite beyond the loader's tolerance,
    /// using the nearest positive semi-definite tensor (warned).
    #[arg(long, global = true)]
    repair_inertia: bool,
    #[command(subcommand)]
    command: Command,
}

/// `--repair-inertia`, set once in `main` before any command runs.
static REPAIR_INERTIA: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// The loader options the global flags ask for.
fn urdf_options() -> UrdfOptions {
    UrdfOptions {
        repair_inertia: REPAIR_INERTIA.load(std::sync::atomic::Ordering::Relaxed),
    }
}

#[derive(Subcommand)]
enum Command {
    /// Bodies, joints in coordinate order, masses, limits and warnings of a URDF.
    Inspect {
        /// A URDF file, or the name of a shipped robot (planar2, planar3, panda, ur5, iiwa14, testbot).
        urdf: String,
        /// Attach the root link to the world by a free-flyer joint `root_joint` (a legged
        /// robot, a humanoid) instead of welding it.
        #[arg(long)]
        floating_base: bool,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Evaluate M(q), h(q, q̇), g(q) and τ = RNEA(q, q̇, q̈).
    Eval(eval::EvalArgs),
    /// Derive a constraint set from text (or a shipped set) and evaluate A, b, Φ, Φ̇, Ψ.
    Constraint(constraint::ConstraintArgs),
    /// Simulate exact tracking of a constraint set (default: the Panda hand on the shipped
    /// circle) and report residuals, peak torques and the control-step cost.
    Track(track::TrackArgs),
    /// Time-optimal motion along a spline path under torque and velocity limits (TOPP):
    /// duration, solve time, phase-plane plot, resampled trajectory.
    Topp(topp::ToppArgs),
    /// Robust tracking under model error: PD, computed torque, the Moore–Penrose law and the
    /// DCAL-like controller on a Panda carrying a payload they do not know; RMS, max and
    /// ultimate error, peak torque, the DCAL's predicted bounds and their check.
    Compare(compare::CompareArgs),
    /// Median ns per call of every kernel, generated (shipped robots) and generic.
    Bench(bench::BenchArgs),
    /// Generate the kernels of a URDF to a Rust file (exactly what the build.rs Builder writes).
    Generate(generate::GenerateArgs),
    /// The main job on the built-in Panda: dynamics along a short motion, with a summary.
    Demo {
        /// Duration of the motion (s).
        #[arg(long, default_value_t = 2.0)]
        duration: f64,
    },
}

/// Load a URDF file, or a shipped robot by name when no such file exists; with a free-flyer
/// root when `floating_base`.
pub(crate) fn load_model(urdf: &str, floating_base: bool) -> Result<Model, String> {
    let root = if floating_base {
        Root::FreeFlyer
    } else {
        Root::Fixed
    };
    if !Path::new(urdf).exists() {
        if let Some(robot) = gendyn_robots::by_name(urdf) {
            // A shipped floating-base robot keeps its free-flyer root.
            let root = if floating_base { root } else { robot.root };
            return Model::from_urdf_str_with_root(robot.urdf, robot.file, root)
                .map_err(|e| e.to_string());
        }
    }
    load_urdf_file(Path::new(urdf), root)
}

/// Load a URDF file with the global loader options and print its warnings on stderr
/// (`warning: FILE: …`), so no command uses a model whose loader had something to say
/// without saying it.
fn load_urdf_file(path: &Path, root: Root) -> Result<Model, String> {
    let model = Model::from_urdf_file_with_options(path, root, urdf_options())
        .map_err(|e| e.to_string())?;
    for w in model.warnings() {
        eprintln!("warning: {}: {w}", path.display());
    }
    Ok(model)
}

/// `--robot NAME` (a shipped robot, default panda) or `--urdf FILE` (the generic model).
pub(crate) fn select_robot(
    robot: Option<&str>,
    urdf: Option<&Path>,
) -> Result<(Option<&'static gendyn_robots::ShippedRobot>, Model), String> {
    if let Some(path) = urdf {
        return Ok((None, load_urdf_file(path, Root::Fixed)?));
    }
    let name = robot.unwrap_or("panda");
    let shipped = gendyn_robots::by_name(name).ok_or_else(|| {
        let all: Vec<&str> = gendyn_robots::ALL.iter().map(|r| r.name).collect();
        format!(
            "--robot: no shipped robot `{name}` (there are: {})",
            all.join(", ")
        )
    })?;
    if !shipped.is_fixed_base() {
        let arms: Vec<&str> = gendyn_robots::ALL
            .iter()
            .filter(|r| r.is_fixed_base())
            .map(|r| r.name)
            .collect();
        return Err(format!(
            "--robot: `{name}` has a floating base; this command needs a fixed-base robot ({})",
            arms.join(", ")
        ));
    }
    Ok((Some(shipped), shipped.model().map_err(|e| e.to_string())?))
}

/// The generated kernels of a shipped robot, or the generic model.
pub(crate) fn robot_dynamics(
    shipped: Option<&gendyn_robots::ShippedRobot>,
    model: &Model,
) -> Box<dyn gendyn_core::Dynamics> {
    match shipped {
        Some(r) => (r.generated)(),
        None => Box::new(gendyn_core::ModelDynamics::new(model.clone())),
    }
}

/// Restore SIGPIPE's default action (Rust's runtime ignores it, so a write to a closed
/// pipe would panic in `println!`): `gendyn … | head` then ends quietly, as Unix tools do.
fn default_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called first in `main`, before any thread exists; `SIG_DFL` is a valid
    // disposition for SIGPIPE.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn main() -> ExitCode {
    default_sigpipe();
    let cli = Cli::parse();
    REPAIR_INERTIA.store(cli.repair_inertia, std::sync::atomic::Ordering::Relaxed);
    let result = match cli.command {
        Command::Inspect {
            urdf,
            floating_base,
            json,
        } => inspect::run(&urdf, floating_base, json),
        Command::Eval(args) => eval::run(&args),
        Command::Generate(args) => generate::run(&args),
        Command::Bench(args) => bench::run(&args),
        Command::Constraint(args) => constraint::run(&args),
        Command::Track(args) => track::run(&args),
        Command::Topp(args) => topp::run(&args),
        Command::Compare(args) => compare::run(&args),
        Command::Demo { duration } => demo::run(duration),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}
