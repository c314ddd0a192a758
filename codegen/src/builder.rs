//! The `build.rs` front end: [`Robot`] describes what to generate for one URDF and writes
//! the module.
//!
//! In `build.rs` (print the error and exit non-zero, so cargo shows it readably):
//!
//! ```no_run
//! let out = std::path::PathBuf::from(std::env::var("OUT_DIR").unwrap());
//! let generated = gendyn_codegen::Robot::from_urdf("urdf/panda.urdf")
//!     .and_then(|r| r.name("Panda").links(["panda_hand"]).write(out.join("panda.rs")));
//! if let Err(e) = generated {
//!     eprintln!("error: {e}");
//!     std::process::exit(1);
//! }
//! ```
//!
//! and in the crate: `mod panda { include!(concat!(env!("OUT_DIR"), "/panda.rs")); }` (put
//! lint allowances such as `#[allow(clippy::all)]` on that `mod`: an `include!`d file
//! cannot carry inner attributes).

use crate::constraint::ConstraintSet;
use crate::emit;
use crate::kernels::{self, Kernel};
use crate::suggest::suggestion;
use gendyn_core::underactuated::{self, LawForm, LawStructure};
use gendyn_core::{Model, ModelError, Root};
use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};
use std::path::{Path, PathBuf};

/// Why generation failed.
#[derive(Debug, thiserror::Error)]
pub enum CodegenError {
    /// The URDF was rejected.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A requested link does not exist.
    #[error("{file}: unknown link `{link}`{hint}")]
    UnknownLink {
        /// The URDF.
        file: String,
        /// The link asked for.
        link: String,
        /// "; did you mean …?" or the list of links.
        hint: String,
    },
    /// The model has something the generator does not handle.
    #[error("{file}: {reason}")]
    Unsupported {
        /// The URDF.
        file: String,
        /// What, and what to do instead.
        reason: String,
    },
    /// The robot type name is not a Rust identifier.
    #[error("`{0}` is not a valid Rust type name")]
    BadName(String),
    /// The output could not be written.
    #[error("{file}: cannot write: {source}")]
    Io {
        /// The output file.
        file: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A constraint expression was rejected (the message names the set, the line and
    /// column in its text, and the reason).
    #[error("{file}: {message}")]
    Constraint {
        /// The URDF.
        file: String,
        /// What is wrong, where.
        message: String,
    },
    /// A constraint given as tokens (the `robot!` macro) was rejected; the error keeps the
    /// span of the offending tokens.
    #[error("{file}: constraint `{name}`: {error}")]
    ConstraintSyntax {
        /// The URDF.
        file: String,
        /// The set.
        name: String,
        /// What is wrong, with its span.
        error: syn::Error,
    },
    /// Internal: the emitted code did not parse (a generator bug).
    #[error("{0}")]
    Emit(String),
}

/// Optional kernels (M, h, g and RNEA are always generated; forward dynamics is on by
/// default, [`Robot::without_kernel`] removes it).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum OptionalKernel {
    /// Forward dynamics (ABA).
    ForwardDynamics,
    /// The Christoffel-form Coriolis matrix.
    Coriolis,
    /// Path-dynamics coefficients for time-optimal path following.
    PathCoefficients,
    /// `∂τ/∂q`, `∂τ/∂q̇` (RNEA derivatives).
    InverseDynamicsDerivatives,
    /// `∂q̈/∂q`, `∂q̈/∂q̇`, `∂q̈/∂τ` (ABA derivatives).
    ForwardDynamicsDerivatives,
    /// The directional derivative `Σₖ ∂M/∂qₖ vₖ`.
    MassMatrixDerivative,
    /// `J̇ q̇` for every requested link.
    JacobianDerivatives,
    /// `M` and `h` in one pass (what a tracking controller needs every step).
    MassMatrixAndNonlinearEffects,
    /// `∂A/∂q`, `∂b/∂q`, `∂b/∂q̇` for every constraint set.
    ConstraintDerivatives,
    /// Every constraint set fused with the robot's `M` and `h` (one kernel per tracking
    /// step, shared kinematics).
    ConstraintWithDynamics,
    /// The centre of mass and its Jacobian.
    CenterOfMass,
    /// Placement, `LOCAL_WORLD_ALIGNED` Jacobian and `J̇ q̇` of every requested link in one
    /// pass (`link_motions`, and `LINK_MOTION` for the contact and task rows).
    LinkMotion,
}

impl OptionalKernel {
    /// Every optional kernel, in emission order.
    pub const ALL: [OptionalKernel; 12] = [
        OptionalKernel::ForwardDynamics,
        OptionalKernel::Coriolis,
        OptionalKernel::PathCoefficients,
        OptionalKernel::InverseDynamicsDerivatives,
        OptionalKernel::ForwardDynamicsDerivatives,
        OptionalKernel::MassMatrixDerivative,
        OptionalKernel::JacobianDerivatives,
        OptionalKernel::MassMatrixAndNonlinearEffects,
        OptionalKernel::ConstraintDerivatives,
        OptionalKernel::ConstraintWithDynamics,
        OptionalKernel::CenterOfMass,
        OptionalKernel::LinkMotion,
    ];
    /// The short name used by `gendyn generate --kernels`.
    pub fn short_name(self) -> &'static str {
        match self {
            OptionalKernel::ForwardDynamics => "aba",
            OptionalKernel::Coriolis => "coriolis",
            OptionalKernel::PathCoefficients => "path",
            OptionalKernel::InverseDynamicsDerivatives => "rnea-derivatives",
            OptionalKernel::ForwardDynamicsDerivatives => "aba-derivatives",
            OptionalKernel::MassMatrixDerivative => "mass-matrix-derivative",
            OptionalKernel::JacobianDerivatives => "jacobian-derivatives",
            OptionalKernel::MassMatrixAndNonlinearEffects => "mass-matrix-and-h",
            OptionalKernel::ConstraintDerivatives => "constraint-derivatives",
            OptionalKernel::ConstraintWithDynamics => "constraint-with-dynamics",
            OptionalKernel::CenterOfMass => "com",
            OptionalKernel::LinkMotion => "link-motion",
        }
    }
    /// By short name.
    pub fn from_short_name(name: &str) -> Option<OptionalKernel> {
        OptionalKernel::ALL
            .into_iter()
            .find(|k| k.short_name() == name)
    }
}

/// What to generate for one robot.
#[derive(Clone, Debug)]
pub struct Robot {
    model: Model,
    file: String,
    urdf_path: Option<PathBuf>,
    type_name: String,
    links: Vec<String>,
    motion_groups: Vec<Vec<String>>,
    laws: Vec<LawSpec>,
    optional: Vec<OptionalKernel>,
    batch: Vec<BatchKernel>,
    runtime_crate: String,
    constraints: Vec<(String, ConstraintSource)>,
}

/// One [`Robot::underactuated_law`]: the contact links and their rows, the task's links and
/// rows.
#[derive(Clone, Debug)]
struct LawSpec {
    contact_links: Vec<String>,
    rows_per_contact: usize,
    task_links: Vec<String>,
    task_rows: usize,
}

/// The generated name of the `k`-th underactuated law of `form`: `underactuated_law` /
/// `determined_law`, then with `_{k}`.
fn law_fn_name(k: usize, form: LawForm) -> String {
    let stem = match form {
        LawForm::Regular => "underactuated_law",
        LawForm::Determined => "determined_law",
    };
    suffixed(stem, k)
}

/// `stem` for the first law, `stem_k` for law `k`.
fn suffixed(stem: &str, k: usize) -> String {
    match k {
        0 => stem.into(),
        k => format!("{stem}_{k}"),
    }
}

/// The forms a law of `structure` is generated in, the fastest first: the determined form
/// when its rows fix the motion, and the regular form always.
fn law_forms(structure: &LawStructure) -> Vec<LawForm> {
    let determined = structure.determined_plan().map(|_| LawForm::Determined);
    determined.into_iter().chain([LawForm::Regular]).collect()
}

/// A kernel that can also be emitted in batch form (`{kernel}_batch`: many states per call,
/// several per pass over SIMD lanes; [`Robot::batch`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BatchKernel {
    /// `M(q)`.
    MassMatrix,
    /// `h(q, q̇)`.
    NonlinearEffects,
    /// `g(q)`.
    GravityTorque,
    /// RNEA.
    InverseDynamics,
    /// ABA (needs [`OptionalKernel::ForwardDynamics`]).
    ForwardDynamics,
    /// The path-dynamics coefficients (needs [`OptionalKernel::PathCoefficients`]).
    PathCoefficients,
}

impl BatchKernel {
    /// The generated kernel it batches.
    pub fn kernel_name(self) -> &'static str {
        match self {
            BatchKernel::MassMatrix => "mass_matrix",
            BatchKernel::NonlinearEffects => "nonlinear_effects",
            BatchKernel::GravityTorque => "gravity_torque",
            BatchKernel::InverseDynamics => "inverse_dynamics",
            BatchKernel::ForwardDynamics => "forward_dynamics_with_pivots",
            BatchKernel::PathCoefficients => "path_coefficients",
        }
    }
}

/// The companion types of each generated constraint type `T`: `TParams`, `TTerms`,
/// `TDerivatives`, `TTermsWithDynamics`.
pub const CONSTRAINT_TYPE_SUFFIXES: [&str; 4] =
    ["Params", "Terms", "Derivatives", "TermsWithDynamics"];

/// Where a constraint's expression comes from.
#[derive(Clone, Debug)]
enum ConstraintSource {
    /// Text (the Builder; errors report line and column).
    Text(String),
    /// Tokens (the macro; errors keep their spans).
    Tokens(TokenStream),
}

/// What [`Robot::generate`] produced.
#[derive(Clone, Debug)]
pub struct Generated {
    /// The formatted Rust source.
    pub source: String,
    /// Arithmetic operations per kernel, in emission order.
    pub operation_counts: Vec<(String, usize)>,
}

fn type_name_from(robot: &str) -> String {
    let mut s = String::new();
    let mut upper = true;
    for c in robot.chars() {
        if c.is_ascii_alphanumeric() {
            s.push(if upper { c.to_ascii_uppercase() } else { c });
            upper = false;
        } else {
            upper = true;
        }
    }
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert_str(0, "Robot");
    }
    s
}

/// The name of link-motion kernel `k`: `link_motions` over every link (`k = 0`), then
/// `link_motions_{k}` for the [`Robot::link_motion_group`]s.
fn link_motions_fn_name(k: usize) -> String {
    match k {
        0 => "link_motions".into(),
        k => format!("link_motions_{k}"),
    }
}

/// A Rust identifier for a link's kernel: `link_<name>` with non-identifier characters `_`.
pub fn link_fn_name(link: &str) -> String {
    let body: String = link
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    format!("link_{body}")
}

impl Robot {
    /// Load a URDF. The file name (not the path) appears in the generated header, so output
    /// does not depend on where the tree is checked out.
    pub fn from_urdf(path: impl AsRef<Path>) -> Result<Robot, CodegenError> {
        Robot::from_urdf_with_root(path, Root::Fixed)
    }

    /// Load a URDF with its root link attached as `root` says (e.g. [`Root::FreeFlyer`] for
    /// a legged robot or a humanoid).
    pub fn from_urdf_with_root(path: impl AsRef<Path>, root: Root) -> Result<Robot, CodegenError> {
        let path = path.as_ref();
        let model = Model::from_urdf_file_with_root(path, root)?;
        let file = path.file_name().map_or_else(
            || path.display().to_string(),
            |f| f.to_string_lossy().into_owned(),
        );
        let mut r = Robot::from_model(model, &file);
        r.urdf_path = Some(path.to_path_buf());
        Ok(r)
    }

    /// From an already loaded model; `file` names the source in the header.
    pub fn from_model(model: Model, file: &str) -> Robot {
        let type_name = type_name_from(&model.name);
        Robot {
            model,
            file: file.to_string(),
            urdf_path: None,
            type_name,
            links: Vec::new(),
            motion_groups: Vec::new(),
            laws: Vec::new(),
            // Every simulation needs forward dynamics: on unless removed.
            optional: vec![OptionalKernel::ForwardDynamics],
            batch: Vec::new(),
            runtime_crate: "gendyn_core".into(),
            constraints: Vec::new(),
        }
    }

    /// The generated type's name (default: the URDF robot name in CamelCase).
    pub fn name(mut self, type_name: &str) -> Self {
        self.type_name = type_name.to_string();
        self
    }

    /// Links to generate placement + Jacobian kernels for (a link listed twice gets one
    /// kernel).
    pub fn links<I, S>(mut self, links: I) -> Self
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        for link in links {
            let link = link.into();
            if !self.links.contains(&link) {
                self.links.push(link);
            }
        }
        self
    }

    /// A set of the [`Robot::links`] whose motions one consumer evaluates together (a
    /// contact set's feet, a pose task's link). With [`OptionalKernel::LinkMotion`] it gets
    /// its own kernel `link_motions_{k}` (`k` = 1, 2, … in call order) beside `link_motions`
    /// over every link, and an entry of `LINK_MOTIONS`: evaluating it costs only its links'
    /// branches of the tree.
    pub fn link_motion_group<I, S>(mut self, links: I) -> Self
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        let mut group: Vec<String> = Vec::new();
        for link in links {
            let link = link.into();
            if !group.contains(&link) {
                group.push(link);
            }
        }
        self.motion_groups.push(group);
        self
    }

    /// Generate the underactuated tracking law (the `I`-weighted minimum torque, regular
    /// case: `gendyn_core::underactuated`) for `rows_per_contact` contact rows on each of
    /// `contact_links` (3: point feet, 6: flat feet) and `task_rows` task rows on
    /// `task_links` (empty: a task on every coordinate, such as the centre of mass), the
    /// actuation being every joint but a floating base. It is emitted as
    /// `underactuated_law_{k}` and listed in `UNDERACTUATED_LAWS`; a control step on that
    /// structure runs it instead of the numeric factorisations. When the rows fix the
    /// motion (as many rows as velocities: four point feet and a base pose on a
    /// quadruped), the law's determined form (`gendyn_core::underactuated::determined_law`,
    /// less than half the operations) is emitted too — its two stages as
    /// `determined_motion_{k}` and `determined_forces_{k}` — and listed before the regular
    /// form.
    pub fn underactuated_law<I, S, J, T>(
        mut self,
        contact_links: I,
        rows_per_contact: usize,
        task_links: J,
        task_rows: usize,
    ) -> Self
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
        J: IntoIterator<Item = T>,
        T: Into<String>,
    {
        self.laws.push(LawSpec {
            contact_links: contact_links.into_iter().map(Into::into).collect(),
            rows_per_contact,
            task_links: task_links.into_iter().map(Into::into).collect(),
            task_rows,
        });
        self
    }

    /// The structure of each [`Robot::underactuated_law`]. Errs on an unknown link, no
    /// contact or task rows, or a link listed twice among the contacts.
    fn law_structures(&self) -> Result<Vec<LawStructure>, CodegenError> {
        let m = &self.model;
        let frame = |link: &String| {
            m.frame_index(link)
                .ok_or_else(|| CodegenError::UnknownLink {
                    file: self.file.clone(),
                    link: link.clone(),
                    hint: suggestion(link, m.frames().iter().map(|f| f.name.as_str())),
                })
        };
        let mut out = Vec::new();
        for (k, spec) in self.laws.iter().enumerate() {
            let bad = |reason: String| CodegenError::Unsupported {
                file: self.file.clone(),
                reason: format!("underactuated law {}: {reason}", k + 1),
            };
            if spec.contact_links.is_empty() || spec.rows_per_contact == 0 || spec.task_rows == 0 {
                return Err(bad(format!(
                    "needs contact links with rows and task rows, got {} links × {} rows and {} task rows",
                    spec.contact_links.len(),
                    spec.rows_per_contact,
                    spec.task_rows
                )));
            }
            if let Some((i, link)) = spec
                .contact_links
                .iter()
                .enumerate()
                .find(|(i, l)| spec.contact_links[..*i].contains(l))
            {
                return Err(bad(format!(
                    "contact link `{link}` is listed twice (entry {})",
                    i + 1
                )));
            }
            let contacts = spec
                .contact_links
                .iter()
                .map(frame)
                .collect::<Result<Vec<_>, _>>()?;
            let tasks = spec
                .task_links
                .iter()
                .map(frame)
                .collect::<Result<Vec<_>, _>>()?;
            let actuation = m.actuation_matrix(&[]).map_err(|e| bad(e.to_string()))?;
            let task_frames = (!tasks.is_empty()).then_some(&tasks[..]);
            out.push(
                LawStructure::for_frames(
                    m,
                    actuation,
                    &contacts,
                    spec.rows_per_contact,
                    task_frames,
                    spec.task_rows,
                )
                .map_err(|e| bad(e.to_string()))?,
            );
        }
        Ok(out)
    }

    /// Enable an optional kernel.
    pub fn kernel(mut self, k: OptionalKernel) -> Self {
        if !self.optional.contains(&k) {
            self.optional.push(k);
        }
        self
    }

    /// Leave out an optional kernel (e.g. the default forward dynamics, for a robot that is
    /// only ever controlled, never simulated).
    pub fn without_kernel(mut self, k: OptionalKernel) -> Self {
        self.optional.retain(|&x| x != k);
        self
    }

    /// Also emit a kernel in batch form, `{kernel}_batch` (e.g. `mass_matrix_batch(q: &[[f64;
    /// nq]], out: &mut [[f64; nv²]])`): the kernel at many states per call, written a second
    /// time over SIMD lanes (8 states per pass with AVX-512, 4 with AVX2 + FMA, chosen at
    /// run time), each result bit-identical to the scalar kernel's. Doubles that kernel's
    /// compile time; the `Dynamics` batch methods use it.
    pub fn batch(mut self, k: BatchKernel) -> Self {
        if !self.batch.contains(&k) {
            self.batch.push(k);
        }
        self
    }

    /// Enable every optional kernel.
    pub fn all_kernels(self) -> Self {
        let multi = !self.model.is_one_coordinate_per_joint();
        OptionalKernel::ALL
            .into_iter()
            .filter(|&k| !(multi && k == OptionalKernel::PathCoefficients))
            .fold(self, Robot::kernel)
    }

    /// Add a constraint set: `name` (snake_case; the generated type is the robot's type name
    /// followed by it in CamelCase, e.g. `PandaCircle`) and its expression text in the
    /// constraint language (`gendyn_codegen::constraint::language`).
    pub fn constraint(mut self, name: &str, expression: &str) -> Self {
        self.constraints.push((
            name.to_string(),
            ConstraintSource::Text(expression.to_string()),
        ));
        self
    }

    /// Add a constraint set given as tokens (what the `robot!` macro passes): errors keep
    /// the tokens' spans ([`CodegenError::ConstraintSyntax`]).
    pub fn constraint_tokens(mut self, name: &str, expression: TokenStream) -> Self {
        self.constraints
            .push((name.to_string(), ConstraintSource::Tokens(expression)));
        self
    }

    /// Add the robot's `<mimic>` relations as the holonomic constraint set `mimic`
    /// (`q_follower − (multiplier·q_leader + offset) = 0` per mimic joint). Errs at
    /// generation if the URDF has no mimic joints.
    pub fn mimic_constraints(mut self) -> Self {
        let text = crate::constraint::mimic_constraint_text(&self.model).unwrap_or_default();
        self.constraints
            .push(("mimic".into(), ConstraintSource::Text(text)));
        self
    }

    /// Path of the runtime crate in the generated code (default `gendyn_core`; use
    /// `gendyn` when the user crate depends on the facade only).
    pub fn runtime_crate(mut self, path: &str) -> Self {
        self.runtime_crate = path.to_string();
        self
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Derive every constraint set.
    pub fn constraint_sets(&self) -> Result<Vec<ConstraintSet>, CodegenError> {
        let fail = |message: String| CodegenError::Constraint {
            file: self.file.clone(),
            message,
        };
        let mut sets = Vec::new();
        for (name, source) in &self.constraints {
            if name == "mimic" && matches!(source, ConstraintSource::Text(t) if t.is_empty()) {
                return Err(fail(
                    "`mimic_constraints()`: the robot has no `<mimic>` joints".into(),
                ));
            }
            if syn::parse_str::<syn::Ident>(name).is_err() || name.starts_with('_') {
                return Err(fail(format!(
                    "constraint name `{name}` must be a snake_case Rust identifier"
                )));
            }
            if sets.iter().any(|s: &ConstraintSet| s.name == *name) {
                return Err(fail(format!("constraint `{name}` is defined twice")));
            }
            // Each set's type comes with `…Params`, `…Terms`, `…Derivatives` and
            // `…TermsWithDynamics`: a set named like one of those of another set would
            // collide with it.
            for other in &sets {
                for suffix in CONSTRAINT_TYPE_SUFFIXES {
                    for (a, b) in [
                        (name.as_str(), other.name.as_str()),
                        (other.name.as_str(), name.as_str()),
                    ] {
                        if self.constraint_type_name(a)
                            == format!("{}{suffix}", self.constraint_type_name(b))
                        {
                            return Err(fail(format!(
                                "constraint names `{a}` and `{b}` give colliding types `{}` (rename one)",
                                self.constraint_type_name(a)
                            )));
                        }
                    }
                }
            }
            sets.push(match source {
                ConstraintSource::Text(text) => {
                    ConstraintSet::from_text(&self.model, name, text).map_err(fail)?
                }
                ConstraintSource::Tokens(tokens) => {
                    ConstraintSet::new(&self.model, name, tokens.clone()).map_err(|error| {
                        CodegenError::ConstraintSyntax {
                            file: self.file.clone(),
                            name: name.clone(),
                            error,
                        }
                    })?
                }
            });
        }
        Ok(sets)
    }

    /// The generated type name of a constraint set: robot type + CamelCase set name (with
    /// its companion types: that name + each of [`CONSTRAINT_TYPE_SUFFIXES`]).
    pub fn constraint_type_name(&self, set: &str) -> String {
        format!("{}{}", self.type_name, type_name_from(set))
    }

    /// The link sets of the link-motion kernels: every link, then each group. Errs on an
    /// empty group or a group link that is not among the links.
    fn link_motion_sets(&self) -> Result<Vec<&[String]>, CodegenError> {
        let mut sets = vec![&self.links[..]];
        for (k, group) in self.motion_groups.iter().enumerate() {
            let bad = |reason: String| CodegenError::Unsupported {
                file: self.file.clone(),
                reason: format!("link motion group {}: {reason}", k + 1),
            };
            if group.is_empty() {
                return Err(bad("has no links".into()));
            }
            if let Some(link) = group.iter().find(|l| !self.links.contains(l)) {
                return Err(bad(format!(
                    "`{link}` is not among the robot's links ({}); add it with `links`",
                    self.links.join(", ")
                )));
            }
            sets.push(group);
        }
        Ok(sets)
    }

    /// Build every requested kernel (symbolic runs of the generic algorithms).
    pub fn kernels(&self) -> Result<Vec<Kernel>, CodegenError> {
        let m = &self.model;
        let mut ks = vec![
            kernels::mass_matrix(m),
            kernels::nonlinear_effects(m),
            kernels::gravity_torque(m),
            kernels::inverse_dynamics(m),
        ];
        for k in OptionalKernel::ALL {
            if !self.optional.contains(&k) {
                continue;
            }
            match k {
                OptionalKernel::ForwardDynamics => ks.push(kernels::forward_dynamics(m)),
                OptionalKernel::Coriolis => ks.push(kernels::coriolis_matrix(m)),
                OptionalKernel::PathCoefficients => ks.push(kernels::path_coefficients(m)),
                OptionalKernel::InverseDynamicsDerivatives => {
                    ks.push(kernels::inverse_dynamics_derivatives(m))
                }
                OptionalKernel::ForwardDynamicsDerivatives => {
                    ks.push(kernels::forward_dynamics_derivatives(m))
                }
                OptionalKernel::MassMatrixDerivative => ks.push(kernels::mass_matrix_derivative(m)),
                OptionalKernel::JacobianDerivatives => {} // per link, below
                OptionalKernel::ConstraintDerivatives | OptionalKernel::ConstraintWithDynamics => {} // per constraint set
                OptionalKernel::MassMatrixAndNonlinearEffects => {
                    ks.push(kernels::mass_matrix_and_nonlinear_effects(m))
                }
                OptionalKernel::CenterOfMass => ks.push(kernels::center_of_mass(m)),
                OptionalKernel::LinkMotion => {} // over the links, below
            }
        }
        let mut link_fns: Vec<(String, &str)> = Vec::new();
        for link in &self.links {
            let name = link_fn_name(link);
            if let Some((_, other)) = link_fns.iter().find(|(f, _)| *f == name) {
                return Err(CodegenError::Unsupported {
                    file: self.file.clone(),
                    reason: format!(
                        "links `{other}` and `{link}` would both be generated as `{name}` (names differing only in case or in non-alphanumeric characters); list one of them"
                    ),
                });
            }
            link_fns.push((name, link));
            let Some(f) = m.frame_index(link) else {
                return Err(CodegenError::UnknownLink {
                    file: self.file.clone(),
                    link: link.clone(),
                    hint: suggestion(link, m.frames().iter().map(|f| f.name.as_str())),
                });
            };
            ks.push(kernels::link_kinematics(m, f, &link_fn_name(link)));
            if self.optional.contains(&OptionalKernel::JacobianDerivatives) {
                ks.push(kernels::link_jacobian_dot_times_qd(
                    m,
                    f,
                    &format!("{}_jdot_qd", link_fn_name(link)),
                ));
            }
        }
        if self.optional.contains(&OptionalKernel::LinkMotion) && !self.links.is_empty() {
            for (k, group) in self.link_motion_sets()?.into_iter().enumerate() {
                let frames: Vec<usize> = group.iter().filter_map(|l| m.frame_index(l)).collect();
                ks.push(kernels::link_motions(m, &frames, &link_motions_fn_name(k)));
            }
        }
        for (k, (structure, spec)) in self.law_structures()?.iter().zip(&self.laws).enumerate() {
            let task = match spec.task_links.is_empty() {
                true => "every coordinate".to_string(),
                false => spec.task_links.join(", "),
            };
            let about = format!(
                "{} rows on each of {}; {} task rows on {task}",
                spec.rows_per_contact,
                spec.contact_links.join(", "),
                spec.task_rows
            );
            if let Some(plan) = structure.determined_plan() {
                ks.push(kernels::determined_motion(
                    structure,
                    &suffixed("determined_motion", k),
                    &about,
                ));
                ks.push(kernels::determined_forces(
                    structure,
                    &plan,
                    &suffixed("determined_forces", k),
                    &about,
                ));
            }
            ks.push(kernels::underactuated_law(
                structure,
                &law_fn_name(k, LawForm::Regular),
                &about,
            ));
        }
        Ok(ks)
    }

    /// The generated module as tokens (what [`Robot::generate`] formats and the `robot!`
    /// macro expands to), with the operation count of every kernel.
    pub fn tokens(&self) -> Result<(TokenStream, Vec<(String, usize)>), CodegenError> {
        if syn::parse_str::<syn::Ident>(&self.type_name).is_err() {
            return Err(CodegenError::BadName(self.type_name.clone()));
        }
        let rt: TokenStream = self
            .runtime_crate
            .parse()
            .map_err(|_| CodegenError::BadName(self.runtime_crate.clone()))?;
        let rt = quote!(::#rt);
        if !self.model.is_one_coordinate_per_joint() {
            let unsupported = if !self.constraints.is_empty() {
                Some("constraint sets are")
            } else if self.optional.contains(&OptionalKernel::PathCoefficients) {
                Some("the path kernel (a path runs in a vector space of coordinates) is")
            } else {
                None
            };
            if let Some(what) = unsupported {
                let multi: Vec<String> = self
                    .model
                    .joints()
                    .iter()
                    .filter(|j| j.nv() > 1)
                    .map(|j| format!("{} ({})", j.name, j.kind.urdf_name()))
                    .collect();
                return Err(CodegenError::Unsupported {
                    file: self.file.clone(),
                    reason: format!(
                        "{what} not generated yet for robots with multi-coordinate joints: {}",
                        multi.join(", ")
                    ),
                });
            }
        }
        let kernels = self.kernels()?;
        for b in &self.batch {
            if !kernels.iter().any(|k| k.name == b.kernel_name()) {
                return Err(CodegenError::Unsupported {
                    file: self.file.clone(),
                    reason: format!(
                        "the batch form of `{}` needs that kernel: enable it first ({b:?})",
                        b.kernel_name()
                    ),
                });
            }
        }
        let sets = self.constraint_sets()?;
        let mut tokens = module_tokens(self, &kernels, &rt);
        for set in &sets {
            tokens.extend(constraint_tokens(self, set, &rt));
        }
        let mut operation_counts: Vec<(String, usize)> = kernels
            .iter()
            .map(|k| (k.name.clone(), k.operation_count()))
            .collect();
        for set in &sets {
            let ty = self.constraint_type_name(&set.name);
            operation_counts.push((format!("{ty}::terms"), set.terms.operation_count()));
            if self
                .optional
                .contains(&OptionalKernel::ConstraintDerivatives)
            {
                operation_counts.push((
                    format!("{ty}::derivatives"),
                    set.derivatives.operation_count(),
                ));
            }
        }
        Ok((tokens, operation_counts))
    }

    /// Generate the module source.
    pub fn generate(&self) -> Result<Generated, CodegenError> {
        let (tokens, operation_counts) = self.tokens()?;
        let header = format!(
            "@generated by gendyn-codegen {} from {}. Do not edit: regenerate.\nRobot `{}` → type `{}`, {}.",
            env!("CARGO_PKG_VERSION"),
            self.file,
            self.model.name,
            self.type_name,
            coordinate_summary(&self.model)
        );
        let source = emit::format_file(&header, tokens).map_err(CodegenError::Emit)?;
        Ok(Generated {
            source,
            operation_counts,
        })
    }

    /// Generate and write to `path` (only if the content changed, so cargo does not rebuild
    /// needlessly). In a build script, also prints `cargo:rerun-if-changed` for the URDF.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<Generated, CodegenError> {
        let path = path.as_ref();
        let generated = self.generate()?;
        // Compare sizes first: an existing output of another size (or a device) is not read.
        let same_size = std::fs::metadata(path)
            .is_ok_and(|m| m.is_file() && m.len() == generated.source.len() as u64);
        let unchanged =
            same_size && std::fs::read(path).is_ok_and(|old| old == generated.source.as_bytes());
        if !unchanged {
            std::fs::write(path, &generated.source).map_err(|source| CodegenError::Io {
                file: path.to_path_buf(),
                source,
            })?;
        }
        if let (Some(urdf), true) = (&self.urdf_path, std::env::var_os("OUT_DIR").is_some()) {
            println!("cargo:rerun-if-changed={}", urdf.display());
        }
        Ok(generated)
    }
}

fn module_tokens(robot: &Robot, kernels: &[Kernel], rt: &TokenStream) -> TokenStream {
    let model = &robot.model;
    let n = emit::lit_usize(model.nv());
    let nq = emit::lit_usize(model.nq());
    let nj = emit::lit_usize(model.njoints());
    let velocity_joints: Vec<proc_macro2::Literal> = (0..model.nv())
        .map(|v| emit::lit_usize(model.velocity_joint(v)))
        .collect();
    let quaternions: Vec<TokenStream> = model
        .joints()
        .iter()
        .filter_map(|j| {
            j.kind.quaternion_offset().map(|o| {
                let (k, name) = (emit::lit_usize(j.idx_q + o), &j.name);
                quote!((#k, #name))
            })
        })
        .collect();
    let n_quaternions = emit::lit_usize(quaternions.len());
    let spans_const = (!model.is_one_coordinate_per_joint()).then(|| {
        let spans = model.joints().iter().map(|j| {
            let kind = format_ident!("{}", format!("{:?}", j.kind));
            let (iq, iv) = (emit::lit_usize(j.idx_q), emit::lit_usize(j.idx_v));
            quote!(#rt::configuration::JointSpan { kind: #rt::JointKind::#kind, idx_q: #iq, idx_v: #iv })
        });
        quote! {
            /// Each joint's kind and offsets: the configuration space `q` lives on
            /// (`configuration::integrate` steps on it).
            pub const JOINT_SPANS: [#rt::configuration::JointSpan; #nj] = [#(#spans),*];
        }
    });
    let quaternion_const = (!quaternions.is_empty()).then(|| {
        quote! {
            /// Where each unit quaternion starts in `q`, and its joint (the `Dynamics`
            /// implementation normalises them, rejecting norms off by more than 1e-6).
            pub const QUATERNIONS: [(usize, &'static str); #n_quaternions] = [#(#quaternions),*];
        }
    });
    let ty = format_ident!("{}", robot.type_name);
    let names: Vec<&str> = model.joint_names();
    let limits = joint_limit_tokens(model, rt);
    let doc_suffix = format!(
        "Generated for robot `{}` ({}):",
        model.name,
        coordinate_summary(model)
    );
    let fns = kernels.iter().map(|k| {
        let scalar = emit::kernel_fn(k, &doc_suffix, rt);
        let batched = robot
            .batch
            .iter()
            .any(|b| b.kernel_name() == k.name)
            .then(|| emit::kernel_batch_fn(k, rt).expect("the batch kernels take vectors"));
        quote!(#scalar #batched)
    });
    let counts = kernels.iter().map(|k| {
        let (name, c) = (&k.name, emit::lit_usize(k.operation_count()));
        quote!((#name, #c))
    });
    let n_kernels = emit::lit_usize(kernels.len());
    let fingerprint = proc_macro2::Literal::u64_unsuffixed(model.dynamics_fingerprint());
    let links: Vec<&String> = robot.links.iter().collect();
    let n_links = emit::lit_usize(links.len());
    let (forward, _) = forward_dynamics_tokens(robot, rt);
    let link_fns = link_lookup_tokens(robot, rt);
    let link_motion = kernels
        .iter()
        .any(|k| k.name == "link_motions")
        .then(|| link_motion_tokens(robot, rt));
    let laws = (!robot.laws.is_empty()).then(|| law_tokens(robot, rt));
    let dynamics = dynamics_impl_tokens(robot, rt);
    let doc = format!(
        " Generated dynamics of robot `{}` ({}: {}), from `{}`.\n\n \
         Associated functions take and return fixed-size nalgebra types; the \
         [`Dynamics`]({rt_s}::Dynamics) implementation takes slices (layout as in the runtime's `algo` module).",
        model.name,
        coordinate_summary(model),
        names.join(", "),
        robot.file,
        rt_s = robot.runtime_crate
    );
    quote! {
        #[doc = #doc]
        #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
        pub struct #ty;

        impl #ty {
            /// Number of velocity entries (degrees of freedom).
            pub const NV: usize = #n;
            /// Number of configuration entries (the length of `q`).
            pub const NQ: usize = #nq;
            /// Joint names, joint order.
            pub const JOINT_NAMES: [&'static str; #nj] = [#(#names),*];
            /// Joint limits, joint order.
            pub const JOINT_LIMITS: [#rt::JointLimits; #nj] = [#(#limits),*];
            /// The joint (index into `JOINT_NAMES`) owning each velocity entry.
            pub const VELOCITY_JOINTS: [usize; #n] = [#(#velocity_joints),*];
            #quaternion_const
            #spans_const
            /// Links with generated kinematics kernels.
            pub const LINKS: [&'static str; #n_links] = [#(#links),*];
            /// Arithmetic operations per generated kernel.
            pub const OPERATION_COUNTS: [(&'static str, usize); #n_kernels] = [#(#counts),*];
            /// `Model::dynamics_fingerprint` of the model this was generated from.
            pub const MODEL_FINGERPRINT: u64 = #fingerprint;

            #(#fns)*

            #forward

            #link_fns

            #link_motion

            #laws
        }

        #dynamics
    }
}

/// `LINK_MOTION` and `LINK_MOTIONS`: the link-motion kernels behind checked slices, as the
/// runtime's `contact::LinkMotionKernel` that contact sets and pose tasks evaluate their rows
/// from (the one over every link, then one per [`Robot::link_motion_group`]).
fn link_motion_tokens(robot: &Robot, rt: &TokenStream) -> TokenStream {
    let model = &robot.model;
    let n = emit::lit_usize(model.nv());
    let nq = emit::lit_usize(model.nq());
    let q_check = configuration_check(model, "q", rt);
    let sets = robot
        .link_motion_sets()
        .expect("checked when the kernels were built");
    let count = emit::lit_usize(sets.len());
    let (mut consts, mut checked) = (Vec::new(), Vec::new());
    for (k, links) in sets.iter().enumerate() {
        let kernel = link_motions_fn_name(k);
        let into = format_ident!("{kernel}_into");
        let checked_fn = format_ident!("{kernel}_checked");
        let len = emit::lit_usize(links.len() * gendyn_core::contact::link_motion_len(model.nv()));
        consts.push(quote! {
            #rt::contact::LinkMotionKernel {
                links: &[#(#links),*],
                nq: #nq,
                nv: #n,
                evaluate: Self::#checked_fn,
            }
        });
        checked.push(quote! {
            fn #checked_fn(q: &[f64], qd: &[f64], out: &mut [f64]) -> Result<(), #rt::DynamicsError> {
                #q_check
                let qd = #rt::dynamics::checked_vector::<#n>("qd", qd)?;
                let out = #rt::dynamics::checked_output::<#len>("link motions", out)?;
                Self::#into(q, qd, out);
                Ok(())
            }
        });
    }
    let all = &consts[0];
    quote! {
        /// The `link_motions` kernel (every link) with checked slices (`q`: length,
        /// finiteness, unit quaternions; `qd`; the output's length), for
        /// `ContactSet::with_link_motion` and `FramePoseTask::with_link_motion`.
        pub const LINK_MOTION: #rt::contact::LinkMotionKernel = #all;

        /// Every link-motion kernel: [`Self::LINK_MOTION`], then one per group of links
        /// evaluated together (its links' branches only).
        pub const LINK_MOTIONS: [#rt::contact::LinkMotionKernel; #count] = [#(#consts),*];

        #(#checked)*
    }
}

/// `UNDERACTUATED_LAWS`: each [`Robot::underactuated_law`] behind checked slices, as the
/// runtime's `underactuated::UnderactuatedLawKernel`.
fn law_tokens(robot: &Robot, rt: &TokenStream) -> TokenStream {
    let structures = robot
        .law_structures()
        .expect("checked when the kernels were built");
    let (mut consts, mut checked) = (Vec::new(), Vec::new());
    let bools = |b: &[bool]| quote!(&[#(#b),*]);
    let generated = structures
        .iter()
        .zip(&robot.laws)
        .enumerate()
        .flat_map(|(k, (s, spec))| law_forms(s).into_iter().map(move |form| (k, s, spec, form)));
    for (k, s, spec, form) in generated {
        let kernel = law_fn_name(k, form);
        let checked_fn = format_ident!("{kernel}_checked");
        let (n, p, mc, mt) = (s.n, s.p, s.mc, s.mt);
        let [ln, lp, lmc, lmt] = [n, p, mc, mt].map(emit::lit_usize);
        let [nn, cn, tn] = [n * n, mc * n, mt * n].map(emit::lit_usize);
        let (contacts, tasks) = (&spec.contact_links, &spec.task_links);
        let rows = emit::lit_usize(spec.rows_per_contact);
        let actuation = s
            .actuation
            .iter()
            .map(|&b| proc_macro2::Literal::f64_unsuffixed(b));
        let mass_const = format_ident!("{}_MASS_SUPPORT", kernel.to_uppercase());
        let (mass, contact, task) = (
            bools(&s.mass_support()),
            bools(&s.contact_support),
            bools(&s.task_support),
        );
        let rows_checks = quote! {
            let a_c = #rt::dynamics::checked_vector::<#cn>("A_c", a_c)?;
            let b_c = #rt::dynamics::checked_vector::<#lmc>("b_c", b_c)?;
            let a_t = #rt::dynamics::checked_vector::<#tn>("A_t", a_t)?;
            let b_t = #rt::dynamics::checked_vector::<#lmt>("b_t", b_t)?;
        };
        let (stages, body) = match form {
            LawForm::Regular => {
                let into = format_ident!("{kernel}_into");
                let len = emit::lit_usize(s.output_len());
                let body = quote! {
                    #rows_checks
                    let out = #rt::dynamics::checked_output::<#len>("underactuated law", out)?;
                    Self::#into(m, h, a_c, b_c, a_t, b_t, out);
                    Ok(())
                };
                (quote!(None), body)
            }
            LawForm::Determined => {
                let (motion, forces) = (
                    suffixed("determined_motion", k),
                    suffixed("determined_forces", k),
                );
                let [motion_into, forces_into] =
                    [&motion, &forces].map(|f| format_ident!("{f}_into"));
                let [motion_checked, forces_checked] =
                    [&motion, &forces].map(|f| format_ident!("{f}_checked"));
                let motion_len = underactuated::determined_motion_len(n);
                let forces_len = underactuated::determined_forces_len(n, p, mc);
                let [ml, fl, len] =
                    [motion_len, forces_len, motion_len + forces_len].map(emit::lit_usize);
                checked.push(quote! {
                    fn #motion_checked(
                        a_c: &[f64],
                        b_c: &[f64],
                        a_t: &[f64],
                        b_t: &[f64],
                        out: &mut [f64],
                    ) -> Result<(), #rt::DynamicsError> {
                        #rows_checks
                        let out = #rt::dynamics::checked_output::<#ml>("determined motion", out)?;
                        Self::#motion_into(a_c, b_c, a_t, b_t, out);
                        Ok(())
                    }
                    fn #forces_checked(f: &[f64], a_c: &[f64], out: &mut [f64]) -> Result<(), #rt::DynamicsError> {
                        let f = #rt::dynamics::checked_vector::<#ln>("f", f)?;
                        let a_c = #rt::dynamics::checked_vector::<#cn>("A_c", a_c)?;
                        let out = #rt::dynamics::checked_output::<#fl>("determined forces", out)?;
                        Self::#forces_into(f, a_c, out);
                        Ok(())
                    }
                });
                // The whole law from M and h: the stages, with f = M q̈ + h between them.
                let body = quote! {
                    let out = #rt::dynamics::checked_output::<#len>("underactuated law", out)?;
                    let (forces, motion) = out.split_at_mut(#fl);
                    Self::#motion_checked(a_c, b_c, a_t, b_t, motion)?;
                    let mut f = [0.0f64; #ln];
                    #rt::underactuated::tree_product(
                        Self::#mass_const, m.as_slice(), h.as_slice(), &motion[..#ln], &mut f,
                    );
                    Self::#forces_checked(&f, a_c, forces)
                };
                let stages = quote! {
                    Some(#rt::underactuated::DeterminedStages {
                        motion: Self::#motion_checked,
                        forces: Self::#forces_checked,
                    })
                };
                (stages, body)
            }
        };
        consts.push(quote! {
            #rt::underactuated::UnderactuatedLawKernel {
                contact_links: &[#(#contacts),*],
                rows_per_contact: #rows,
                task_links: &[#(#tasks),*],
                sizes: (#ln, #lp, #lmc, #lmt),
                actuation: &[#(#actuation),*],
                mass_support: Self::#mass_const,
                contact_support: #contact,
                task_support: #task,
                evaluate: Self::#checked_fn,
                stages: #stages,
            }
        });
        checked.push(quote! {
            const #mass_const: &'static [bool] = #mass;
            fn #checked_fn(
                m: &[f64],
                h: &[f64],
                a_c: &[f64],
                b_c: &[f64],
                a_t: &[f64],
                b_t: &[f64],
                out: &mut [f64],
            ) -> Result<(), #rt::DynamicsError> {
                let m = #rt::dynamics::checked_vector::<#nn>("M", m)?;
                let h = #rt::dynamics::checked_vector::<#ln>("h", h)?;
                #body
            }
        });
    }
    let count = emit::lit_usize(consts.len());
    quote! {
        /// The generated underactuated laws (for each contact and task structure the robot
        /// was generated with, its determined form when its rows fix the motion, then its
        /// regular form), behind checked slices, for
        /// `UnderactuatedLaw::with_kernel`.
        pub const UNDERACTUATED_LAWS: [#rt::underactuated::UnderactuatedLawKernel; #count] = [#(#consts),*];

        #(#checked)*
    }
}

/// The check of a configuration argument `q` named `name` in a generated `Dynamics` impl:
/// length and finiteness (`checked_vector`), plus unit quaternions normalised
/// (`checked_configuration_vector`, a copy) for robots with free-flyer or spherical joints.
fn configuration_check(model: &Model, name: &str, rt: &TokenStream) -> TokenStream {
    let nq = emit::lit_usize(model.nq());
    if has_quaternions(model) {
        quote!(let q = &#rt::configuration::checked_configuration_vector::<#nq>(q, &Self::QUATERNIONS)?;)
    } else {
        quote!(let q = #rt::dynamics::checked_vector::<#nq>(#name, q)?;)
    }
}

/// "7 coordinates", or "nq = 19, nv = 18" for robots with multi-coordinate joints.
fn coordinate_summary(model: &Model) -> String {
    if model.is_one_coordinate_per_joint() {
        format!("{} coordinates", model.nv())
    } else {
        format!("nq = {}, nv = {}", model.nq(), model.nv())
    }
}

fn has_quaternions(model: &Model) -> bool {
    model
        .joints()
        .iter()
        .any(|j| j.kind.quaternion_offset().is_some())
}

/// The `JointLimits` literals of every joint, coordinate order.
fn joint_limit_tokens(model: &Model, rt: &TokenStream) -> Vec<TokenStream> {
    let lim = |x: f64| -> TokenStream {
        if x == f64::INFINITY {
            quote!(f64::INFINITY)
        } else if x == f64::NEG_INFINITY {
            quote!(f64::NEG_INFINITY)
        } else {
            let l = proc_macro2::Literal::f64_suffixed(x.abs());
            if x < 0.0 {
                quote!(-#l)
            } else {
                quote!(#l)
            }
        }
    };
    model
        .joints()
        .iter()
        .map(|j| {
            let (lo, hi, v, e) = (
                lim(j.limits.lower),
                lim(j.limits.upper),
                lim(j.limits.velocity),
                lim(j.limits.effort),
            );
            quote!(#rt::JointLimits { lower: #lo, upper: #hi, velocity: #v, effort: #e })
        })
        .collect()
}

/// The typed `forward_dynamics` (when generated) and the body of the trait's
/// `forward_dynamics` (the kernel with the singular-pivot check, or `KernelNotGenerated`).
fn forward_dynamics_tokens(robot: &Robot, rt: &TokenStream) -> (TokenStream, TokenStream) {
    let n = emit::lit_usize(robot.model.nv());
    let nq = emit::lit_usize(robot.model.nq());
    let qcheck = configuration_check(&robot.model, "q", rt);
    let has = |k: OptionalKernel| robot.optional.contains(&k);
    let type_str = robot.type_name.clone();
    let forward = if has(OptionalKernel::ForwardDynamics) {
        quote! {
            /// Forward dynamics `q̈ = M(q)⁻¹ (τ − h(q, q̇))` (ABA). Not finite where `M` is
            /// singular; the [`Dynamics`](#rt::Dynamics) implementation checks that.
            #[must_use]
            pub fn forward_dynamics(
                q: &#rt::nalgebra::SVector<f64, #nq>,
                qd: &#rt::nalgebra::SVector<f64, #n>,
                tau: &#rt::nalgebra::SVector<f64, #n>,
            ) -> #rt::nalgebra::SVector<f64, #n> {
                let mut qdd = ::core::mem::MaybeUninit::<#rt::nalgebra::SVector<f64, #n>>::uninit();
                let mut pivots = ::core::mem::MaybeUninit::<#rt::nalgebra::SVector<f64, #n>>::uninit();
                Self::forward_dynamics_with_pivots_slots(
                    q,
                    qd,
                    tau,
                    #rt::kernel::matrix_slots(&mut qdd),
                    #rt::kernel::matrix_slots(&mut pivots),
                );
                // SAFETY: the kernel writes every slot.
                unsafe { qdd.assume_init() }
            }
        }
    } else {
        quote!()
    };
    let fd_impl = if has(OptionalKernel::ForwardDynamics) {
        quote! {
            #qcheck
            let qd = #rt::dynamics::checked_vector::<#n>("qd", qd)?;
            let tau = #rt::dynamics::checked_vector::<#n>("tau", tau)?;
            let qdd = #rt::dynamics::checked_output::<#n>("qdd", qdd)?;
            let mut pivots = [0.0f64; #n];
            Self::forward_dynamics_with_pivots_into(q, qd, tau, qdd, &mut pivots);
            if let Some(i) = #rt::dynamics::singular_pivot(&pivots) {
                qdd.fill(0.0);
                return Err(#rt::DynamicsError::SingularInertia { joint: Self::JOINT_NAMES[Self::VELOCITY_JOINTS[i]].to_string() });
            }
            #rt::constraint::check_result("qdd", &qdd[..])
        }
    } else {
        quote! {
            let _ = (q, qd, tau, qdd);
            Err(#rt::DynamicsError::KernelNotGenerated { robot: #type_str, kernel: "forward_dynamics" })
        }
    };
    (forward, fd_impl)
}

/// `link_kinematics` and `link_jdot_qd`: the generated link kernels by name.
fn link_lookup_tokens(robot: &Robot, rt: &TokenStream) -> TokenStream {
    let n = emit::lit_usize(robot.model.nv());
    let nq = emit::lit_usize(robot.model.nq());
    let has = |k: OptionalKernel| robot.optional.contains(&k);
    let links: Vec<&String> = robot.links.iter().collect();
    let jdot_links: Vec<&String> = if has(OptionalKernel::JacobianDerivatives) {
        links.clone()
    } else {
        Vec::new()
    };
    let jdot_arms = jdot_links.iter().map(|l| {
        let f = format_ident!("{}_jdot_qd", link_fn_name(l));
        quote!(#l => Ok(Self::#f(q, qd)),)
    });
    let link_arms = links.iter().map(|l| {
        let f = format_ident!("{}", link_fn_name(l));
        quote!(#l => Ok(Self::#f(q)),)
    });
    let listed = |ls: &[&String]| {
        if ls.is_empty() {
            "none".to_string()
        } else {
            ls.iter()
                .map(|l| format!("`{l}`"))
                .collect::<Vec<_>>()
                .join(", ")
        }
    };
    let kin_known = listed(&links);
    let jdot_known = listed(&jdot_links);
    quote! {
            /// Placement and `WORLD` Jacobian of a link with generated kinematics, by name
            /// (each also has its own method, `link_<name>`, checked at compile time).
            /// Convert with `algo::jacobian_from_world`.
            ///
            /// # Errors
            /// `DynamicsError::LinkNotGenerated` for a link without
            /// generated kinematics; it lists the ones that have them.
            pub fn link_kinematics(
                link: &str,
                q: &#rt::nalgebra::SVector<f64, #nq>,
            ) -> Result<(#rt::spatial::Transform<f64>, #rt::nalgebra::SMatrix<f64, 6, #n>), #rt::DynamicsError> {
                let _ = q;
                match link {
                    #(#link_arms)*
                    _ => Err(#rt::DynamicsError::LinkNotGenerated {
                        link: link.to_string(),
                        kernel: "kinematics",
                        available: #kin_known,
                    }),
                }
            }

            /// `J̇ q̇` (`LOCAL_WORLD_ALIGNED`, `q̈ = 0`) of a link with generated Jacobian
            /// derivatives, by name (each also has its own method, `link_<name>_jdot_qd`).
            ///
            /// # Errors
            /// `DynamicsError::LinkNotGenerated` for a link without them.
            pub fn link_jdot_qd(
                link: &str,
                q: &#rt::nalgebra::SVector<f64, #nq>,
                qd: &#rt::nalgebra::SVector<f64, #n>,
            ) -> Result<#rt::nalgebra::SVector<f64, 6>, #rt::DynamicsError> {
                let _ = (q, qd);
                match link {
                    #(#jdot_arms)*
                    _ => Err(#rt::DynamicsError::LinkNotGenerated {
                        link: link.to_string(),
                        kernel: "J̇q̇",
                        available: #jdot_known,
                    }),
                }
            }
    }
}

/// The slice-based `Dynamics` implementation over the `_into` kernels: inputs checked once,
/// outputs written in place and checked finite (finite inputs can overflow: `q̇ = 1e200`
/// gives `h = ∞`, an error naming the result, never `Ok` with a NaN); optional kernels that
/// were not generated answer `KernelNotGenerated`.
fn dynamics_impl_tokens(robot: &Robot, rt: &TokenStream) -> TokenStream {
    let model = &robot.model;
    let n = emit::lit_usize(model.nv());
    let nq = emit::lit_usize(model.nq());
    let qcheck = configuration_check(model, "q", rt);
    let nn = emit::lit_usize(model.nv() * model.nv());
    let ty = format_ident!("{}", robot.type_name);
    let has = |k: OptionalKernel| robot.optional.contains(&k);
    let type_str = robot.type_name.clone();
    let (_, fd_impl) = forward_dynamics_tokens(robot, rt);
    let c_impl = if has(OptionalKernel::Coriolis) {
        quote! {
            #qcheck
            let qd = #rt::dynamics::checked_vector::<#n>("qd", qd)?;
            let c = #rt::dynamics::checked_output::<#nn>("C", c)?;
            Self::coriolis_matrix_into(q, qd, c);
            #rt::constraint::check_result("C", &c[..])
        }
    } else {
        quote! {
            let _ = (q, qd, c);
            Err(#rt::DynamicsError::KernelNotGenerated { robot: #type_str, kernel: "coriolis_matrix" })
        }
    };
    let fused_impl = if has(OptionalKernel::MassMatrixAndNonlinearEffects) {
        quote! {
            fn mass_matrix_and_nonlinear_effects(&mut self, q: &[f64], qd: &[f64], m: &mut [f64], h: &mut [f64]) -> Result<(), #rt::DynamicsError> {
                #qcheck
                let qd = #rt::dynamics::checked_vector::<#n>("qd", qd)?;
                let m = #rt::dynamics::checked_output::<#nn>("M", m)?;
                let h = #rt::dynamics::checked_output::<#n>("h", h)?;
                Self::mass_matrix_and_nonlinear_effects_into(q, qd, m, h);
                #rt::constraint::check_result("M", &m[..])?;
                #rt::constraint::check_result("h", &h[..])
            }
        }
    } else {
        quote!()
    };
    let layout_impl = (!model.is_one_coordinate_per_joint()).then(|| {
        quote! {
            fn configuration_space(&self) -> Option<#rt::configuration::Layout<'_>> {
                Some(#rt::configuration::Layout { spans: &Self::JOINT_SPANS, nq: #nq, nv: #n })
            }
        }
    });
    let com_impl = if has(OptionalKernel::CenterOfMass) {
        quote! {
            #qcheck
            let (com, jac_com) = Self::center_of_mass(q);
            if let Some(jac) = jac {
                #rt::dynamics::checked_output::<{ 3 * #n }>("com jacobian", jac)?.copy_from_slice(jac_com.as_slice());
            }
            Ok([com[0], com[1], com[2]])
        }
    } else {
        quote! {
            let _ = (q, jac);
            Err(#rt::DynamicsError::KernelNotGenerated { robot: #type_str, kernel: "center_of_mass" })
        }
    };
    let path_impl = if has(OptionalKernel::PathCoefficients) {
        quote! {
            fn path_coefficients(&mut self, q: &[f64], dq: &[f64], ddq: &[f64], a: &mut [f64], b: &mut [f64], c: &mut [f64]) -> Result<(), #rt::DynamicsError> {
                let q = #rt::dynamics::checked_vector::<#n>("path", q)?;
                let dq = #rt::dynamics::checked_vector::<#n>("path_d", dq)?;
                let ddq = #rt::dynamics::checked_vector::<#n>("path_dd", ddq)?;
                let a = #rt::dynamics::checked_output::<#n>("a", a)?;
                let b = #rt::dynamics::checked_output::<#n>("b", b)?;
                let c = #rt::dynamics::checked_output::<#n>("c", c)?;
                Self::path_coefficients_into(q, dq, ddq, a, b, c);
                #rt::constraint::check_result("a", &a[..])?;
                #rt::constraint::check_result("b", &b[..])?;
                #rt::constraint::check_result("c", &c[..])
            }
        }
    } else {
        quote!()
    };
    let rnea_derivatives_impl = has(OptionalKernel::InverseDynamicsDerivatives).then(|| {
        quote! {
            fn inverse_dynamics_derivatives(&mut self, q: &[f64], qd: &[f64], qdd: &[f64], dtau_dq: &mut [f64], dtau_dqd: &mut [f64]) -> Result<(), #rt::DynamicsError> {
                #qcheck
                let qd = #rt::dynamics::checked_vector::<#n>("qd", qd)?;
                let qdd = #rt::dynamics::checked_vector::<#n>("qdd", qdd)?;
                let dtau_dq = #rt::dynamics::checked_output::<#nn>("dtau_dq", dtau_dq)?;
                let dtau_dqd = #rt::dynamics::checked_output::<#nn>("dtau_dqd", dtau_dqd)?;
                Self::inverse_dynamics_derivatives_into(q, qd, qdd, dtau_dq, dtau_dqd);
                #rt::constraint::check_result("dtau_dq", &dtau_dq[..])?;
                #rt::constraint::check_result("dtau_dqd", &dtau_dqd[..])
            }
        }
    });
    let aba_derivatives_impl = has(OptionalKernel::ForwardDynamicsDerivatives).then(|| {
        quote! {
            fn forward_dynamics_derivatives(&mut self, q: &[f64], qd: &[f64], tau: &[f64], dqdd_dq: &mut [f64], dqdd_dqd: &mut [f64], minv: &mut [f64]) -> Result<(), #rt::DynamicsError> {
                #qcheck
                let qd = #rt::dynamics::checked_vector::<#n>("qd", qd)?;
                let tau = #rt::dynamics::checked_vector::<#n>("tau", tau)?;
                let dqdd_dq = #rt::dynamics::checked_output::<#nn>("dqdd_dq", dqdd_dq)?;
                let dqdd_dqd = #rt::dynamics::checked_output::<#nn>("dqdd_dqd", dqdd_dqd)?;
                let minv = #rt::dynamics::checked_output::<#nn>("Minv", minv)?;
                Self::forward_dynamics_derivatives_into(q, qd, tau, dqdd_dq, dqdd_dqd, minv);
                #rt::constraint::check_result("dqdd_dq", &dqdd_dq[..])?;
                #rt::constraint::check_result("dqdd_dqd", &dqdd_dqd[..])?;
                #rt::constraint::check_result("Minv", &minv[..])
            }
        }
    });
    let mass_derivative_impl = has(OptionalKernel::MassMatrixDerivative).then(|| {
        quote! {
            fn mass_matrix_derivative(&mut self, q: &[f64], v: &[f64], dm: &mut [f64]) -> Result<(), #rt::DynamicsError> {
                #qcheck
                let v = #rt::dynamics::checked_vector::<#n>("v", v)?;
                let dm = #rt::dynamics::checked_output::<#nn>("dM", dm)?;
                Self::mass_matrix_derivative_into(q, v, dm);
                #rt::constraint::check_result("dM", &dm[..])
            }
        }
    });
    let batch_impls = batch_method_tokens(robot, rt);
    quote! {
        impl #rt::Dynamics for #ty {
            fn nv(&self) -> usize {
                #n
            }
            fn nq(&self) -> usize {
                #nq
            }
            fn joint_name(&self, i: usize) -> &str {
                Self::JOINT_NAMES[Self::VELOCITY_JOINTS[i]]
            }
            fn joint_limits(&self, i: usize) -> #rt::JointLimits {
                Self::JOINT_LIMITS[Self::VELOCITY_JOINTS[i]]
            }
            fn center_of_mass(&mut self, q: &[f64], jac: Option<&mut [f64]>) -> Result<[f64; 3], #rt::DynamicsError> {
                #com_impl
            }
            #layout_impl
            fn model_fingerprint(&self) -> Option<u64> {
                Some(Self::MODEL_FINGERPRINT)
            }
            fn mass_matrix(&mut self, q: &[f64], m: &mut [f64]) -> Result<(), #rt::DynamicsError> {
                #qcheck
                let m = #rt::dynamics::checked_output::<#nn>("M", m)?;
                Self::mass_matrix_into(q, m);
                #rt::constraint::check_result("M", &m[..])
            }
            fn nonlinear_effects(&mut self, q: &[f64], qd: &[f64], h: &mut [f64]) -> Result<(), #rt::DynamicsError> {
                #qcheck
                let qd = #rt::dynamics::checked_vector::<#n>("qd", qd)?;
                let h = #rt::dynamics::checked_output::<#n>("h", h)?;
                Self::nonlinear_effects_into(q, qd, h);
                #rt::constraint::check_result("h", &h[..])
            }
            fn gravity_torque(&mut self, q: &[f64], g: &mut [f64]) -> Result<(), #rt::DynamicsError> {
                #qcheck
                let g = #rt::dynamics::checked_output::<#n>("g", g)?;
                Self::gravity_torque_into(q, g);
                #rt::constraint::check_result("g", &g[..])
            }
            fn inverse_dynamics(&mut self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) -> Result<(), #rt::DynamicsError> {
                #qcheck
                let qd = #rt::dynamics::checked_vector::<#n>("qd", qd)?;
                let qdd = #rt::dynamics::checked_vector::<#n>("qdd", qdd)?;
                let tau = #rt::dynamics::checked_output::<#n>("tau", tau)?;
                Self::inverse_dynamics_into(q, qd, qdd, tau);
                #rt::constraint::check_result("tau", &tau[..])
            }
            fn forward_dynamics(&mut self, q: &[f64], qd: &[f64], tau: &[f64], qdd: &mut [f64]) -> Result<(), #rt::DynamicsError> {
                #fd_impl
            }
            fn coriolis_matrix(&mut self, q: &[f64], qd: &[f64], c: &mut [f64]) -> Result<(), #rt::DynamicsError> {
                #c_impl
            }
            #fused_impl
            #path_impl
            #rnea_derivatives_impl
            #aba_derivatives_impl
            #mass_derivative_impl
            #batch_impls
        }
    }
}

/// A slice of a `Dynamics` batch method: its name in errors, its parameter, its width.
type BatchSlice<'a> = (&'static str, &'static str, &'a Literal);

/// The `Dynamics` batch methods of the kernels the robot has in batch form: the flat
/// slices checked and viewed as arrays of states, the batch kernel, the results checked
/// (forward dynamics also for singular pivots, in blocks of states with stack scratch, so
/// nothing allocates). Robots with quaternion joints keep the defaults (per state), which
/// normalise each configuration first.
fn batch_method_tokens(robot: &Robot, rt: &TokenStream) -> TokenStream {
    if has_quaternions(&robot.model) {
        return quote!();
    }
    let (n, nq) = (robot.model.nv(), robot.model.nq());
    let (nl, nql, nnl) = (
        emit::lit_usize(n),
        emit::lit_usize(nq),
        emit::lit_usize(n * n),
    );
    let mut out = TokenStream::new();
    for b in &robot.batch {
        // The trait method, its inputs and its outputs.
        let (method, inputs, outputs): (&str, Vec<BatchSlice>, Vec<BatchSlice>) = match b {
            BatchKernel::MassMatrix => (
                "mass_matrix_batch",
                vec![("q", "q", &nql)],
                vec![("M", "m", &nnl)],
            ),
            BatchKernel::NonlinearEffects => (
                "nonlinear_effects_batch",
                vec![("q", "q", &nql), ("qd", "qd", &nl)],
                vec![("h", "h", &nl)],
            ),
            BatchKernel::GravityTorque => (
                "gravity_torque_batch",
                vec![("q", "q", &nql)],
                vec![("g", "g", &nl)],
            ),
            BatchKernel::InverseDynamics => (
                "inverse_dynamics_batch",
                vec![("q", "q", &nql), ("qd", "qd", &nl), ("qdd", "qdd", &nl)],
                vec![("tau", "tau", &nl)],
            ),
            BatchKernel::ForwardDynamics => (
                "forward_dynamics_batch",
                vec![("q", "q", &nql), ("qd", "qd", &nl), ("tau", "tau", &nl)],
                vec![("qdd", "qdd", &nl)],
            ),
            BatchKernel::PathCoefficients => (
                "path_coefficients_batch",
                vec![
                    ("path", "q", &nql),
                    ("path_d", "dq", &nl),
                    ("path_dd", "ddq", &nl),
                ],
                vec![("a", "a", &nl), ("b", "b", &nl), ("c", "c", &nl)],
            ),
        };
        let method = format_ident!("{method}");
        let kernel = format_ident!("{}_batch", b.kernel_name());
        let ident = |x: &str| format_ident!("{x}");
        let params = inputs
            .iter()
            .map(|(_, a, _)| {
                let a = ident(a);
                quote!(#a: &[f64])
            })
            .chain(outputs.iter().map(|(_, o, _)| {
                let o = ident(o);
                quote!(#o: &mut [f64])
            }));
        let (first_name, first, first_width) = (inputs[0].0, ident(inputs[0].1), inputs[0].2);
        let checks = inputs.iter().map(|(name, a, w)| {
            let a = ident(a);
            quote!(let #a = #rt::dynamics::checked_states::<#w>(#name, #a, count)?;)
        });
        let output_checks = outputs.iter().map(|(name, o, w)| {
            let o = ident(o);
            quote!(let #o = #rt::dynamics::checked_state_outputs::<#w>(#name, #o, count)?;)
        });
        let result_checks = outputs.iter().map(|(name, o, _)| {
            let o = ident(o);
            quote!(#rt::constraint::check_result(#name, #o.as_flattened())?;)
        });
        let args: Vec<proc_macro2::Ident> = inputs.iter().map(|(_, a, _)| ident(a)).collect();
        let outs: Vec<proc_macro2::Ident> = outputs.iter().map(|(_, o, _)| ident(o)).collect();
        let call = if *b == BatchKernel::ForwardDynamics {
            // Blocks of states, each with its pivots on the stack (at most 32 KiB of them,
            // 8 to 64 states).
            let block = emit::lit_usize((32768 / (8 * n.max(1))).clamp(8, 64));
            quote! {
                const BLOCK: usize = #block;
                let mut pivots = [[0.0f64; #nl]; BLOCK];
                for start in (0..count).step_by(BLOCK) {
                    let end = (start + BLOCK).min(count);
                    let pivots = &mut pivots[..end - start];
                    Self::#kernel(#(&#args[start..end],)* #(&mut #outs[start..end],)* pivots);
                    for (k, p) in pivots.iter().enumerate() {
                        if let Some(i) = #rt::dynamics::singular_pivot(p) {
                            #(#outs[start + k].fill(0.0);)*
                            return Err(#rt::DynamicsError::SingularInertia { joint: Self::JOINT_NAMES[Self::VELOCITY_JOINTS[i]].to_string() });
                        }
                    }
                }
            }
        } else {
            quote!(Self::#kernel(#(#args,)* #(#outs),*);)
        };
        out.extend(quote! {
            fn #method(&mut self, #(#params),*) -> Result<(), #rt::DynamicsError> {
                let count = #rt::dynamics::batch_count(#first_name, #first.len(), #first_width)?;
                #(#checks)*
                #(#output_checks)*
                #call
                #(#result_checks)*
                Ok(())
            }
        });
    }
    out
}

/// The named face of a generated constraint type: `{Ty}Params` (one field per parameter),
/// `{Ty}Terms` (`A, b, Φ, Φ̇, Ψ`), `{Ty}Derivatives`, `{Ty}TermsWithDynamics`, and the typed
/// `terms` / `derivatives` / `terms_with_dynamics` that take and return them (thin wrappers
/// of the positional kernels).
fn named_constraint_items(
    robot: &Robot,
    set: &ConstraintSet,
    rt: &TokenStream,
    with_derivatives: bool,
    with_dynamics: bool,
) -> TokenStream {
    let type_name = robot.constraint_type_name(&set.name);
    let ty = format_ident!("{type_name}");
    let params_ty = format_ident!("{type_name}Params");
    let terms_ty = format_ident!("{type_name}Terms");
    let (n, m, h) = (set.nv, set.rows(), set.holonomic);
    let lit = emit::lit_usize;
    let (nl, ml, hl, kl) = (lit(n), lit(m), lit(h), lit(m - h));
    let (pl, rl) = (lit(set.parameters.len()), lit(set.references.len()));
    let fields: Vec<proc_macro2::Ident> = set
        .parameters
        .iter()
        .map(|p| format_ident!("{p}"))
        .collect();
    let field_docs: Vec<String> = set
        .parameters
        .iter()
        .map(|p| format!(" `param(\"{p}\")`."))
        .collect();
    let indices: Vec<proc_macro2::Literal> = (0..fields.len()).map(lit).collect();
    let na = quote!(#rt::nalgebra);
    let params_doc = format!(" The parameters of [`{type_name}`], by name.");
    let to_vector_doc = format!(" The values in [`{type_name}::PARAMETERS`] order.");
    let from_vector_doc = format!(" From values in [`{type_name}::PARAMETERS`] order.");
    let terms_doc = format!(" The rows of [`{type_name}`] at one state: `A q̈ = b` ({m}×{n}), `Φ`, `Φ̇` ({h} holonomic rows), `Ψ` ({} nonholonomic).", m - h);
    let state_args = quote! {
        q: &#na::SVector<f64, #nl>,
        qd: &#na::SVector<f64, #nl>,
        t: f64,
        params: &#params_ty,
        reference: &#rt::ReferenceSignals<#rl>,
    };
    let call_args = quote!(
        q,
        qd,
        t,
        &params.to_vector(),
        &reference.value,
        &reference.rate,
        &reference.acceleration
    );
    let derivatives = with_derivatives
        .then(|| named_derivative_items(&type_name, m, n, rt, &state_args, &call_args));
    let fused =
        with_dynamics.then(|| named_fused_items(&type_name, n, rt, &state_args, &call_args));
    quote! {
        #[doc = #params_doc]
        #[allow(non_snake_case)]
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        pub struct #params_ty {
            #(#[doc = #field_docs] pub #fields: f64,)*
        }

        impl #params_ty {
            #[doc = #to_vector_doc]
            #[inline]
            pub fn to_vector(&self) -> #na::SVector<f64, #pl> {
                #na::SVector::<f64, #pl>::from([#(self.#fields),*])
            }
            #[doc = #from_vector_doc]
            #[inline]
            pub fn from_vector(v: &#na::SVector<f64, #pl>) -> Self {
                let _ = v;
                #params_ty { #(#fields: v[#indices]),* }
            }
        }

        #[doc = #terms_doc]
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct #terms_ty {
            /// `A` (rows × coordinates).
            pub a: #na::SMatrix<f64, #ml, #nl>,
            /// `b`.
            pub b: #na::SVector<f64, #ml>,
            /// `Φ`, the holonomic residuals.
            pub phi: #na::SVector<f64, #hl>,
            /// `Φ̇`.
            pub phi_dot: #na::SVector<f64, #hl>,
            /// `Ψ`, the nonholonomic residuals.
            pub psi: #na::SVector<f64, #kl>,
        }

        impl #ty {
            /// The rows at one state (the positional kernel is [`Self::terms_kernel`]).
            #[inline]
            #[must_use]
            pub fn terms(#state_args) -> #terms_ty {
                let (a, b, phi, phi_dot, psi) = Self::terms_kernel(#call_args);
                #terms_ty { a, b, phi, phi_dot, psi }
            }
        }

        #derivatives
        #fused
    }
}

/// `{Ty}Derivatives` and the typed `derivatives`.
fn named_derivative_items(
    type_name: &str,
    m: usize,
    n: usize,
    rt: &TokenStream,
    state_args: &TokenStream,
    call_args: &TokenStream,
) -> TokenStream {
    let ty = format_ident!("{type_name}");
    let derivatives_ty = format_ident!("{type_name}Derivatives");
    let lit = emit::lit_usize;
    let (nl, ml, mnl) = (lit(n), lit(m), lit(m * n));
    let na = quote!(#rt::nalgebra);
    let doc = format!(" `∂A/∂q` (({m}·{n})×{n}, column `k` = `∂A/∂qₖ` column-major), `∂b/∂q`, `∂b/∂q̇` of [`{type_name}`] at one state.");
    quote! {
        #[doc = #doc]
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct #derivatives_ty {
            /// `∂A/∂q`.
            pub da_dq: #na::SMatrix<f64, #mnl, #nl>,
            /// `∂b/∂q`.
            pub db_dq: #na::SMatrix<f64, #ml, #nl>,
            /// `∂b/∂q̇`.
            pub db_dqd: #na::SMatrix<f64, #ml, #nl>,
        }
        impl #ty {
            /// `∂A/∂q`, `∂b/∂q`, `∂b/∂q̇` at one state (the positional kernel is
            /// [`Self::derivatives_kernel`]).
            #[inline]
            #[must_use]
            pub fn derivatives(#state_args) -> #derivatives_ty {
                let (da_dq, db_dq, db_dqd) = Self::derivatives_kernel(#call_args);
                #derivatives_ty { da_dq, db_dq, db_dqd }
            }
        }
    }
}

/// `{Ty}TermsWithDynamics` and the typed `terms_with_dynamics`.
fn named_fused_items(
    type_name: &str,
    n: usize,
    rt: &TokenStream,
    state_args: &TokenStream,
    call_args: &TokenStream,
) -> TokenStream {
    let ty = format_ident!("{type_name}");
    let terms_ty = format_ident!("{type_name}Terms");
    let fused_ty = format_ident!("{type_name}TermsWithDynamics");
    let nl = emit::lit_usize(n);
    let na = quote!(#rt::nalgebra);
    let doc = format!(" [`{type_name}Terms`] with the robot's `M` and `h = C q̇ + g`, from one kernel sharing their kinematics.");
    quote! {
        #[doc = #doc]
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct #fused_ty {
            /// `M(q)`.
            pub mass_matrix: #na::SMatrix<f64, #nl, #nl>,
            /// `h(q, q̇) = C q̇ + g`.
            pub nonlinear_effects: #na::SVector<f64, #nl>,
            /// The rows.
            pub terms: #terms_ty,
        }
        impl #ty {
            /// The rows with `M` and `h` at one state (the positional kernel is
            /// [`Self::terms_with_dynamics_kernel`]).
            #[inline]
            #[must_use]
            pub fn terms_with_dynamics(#state_args) -> #fused_ty {
                let (mass_matrix, nonlinear_effects, a, b, phi, phi_dot, psi) =
                    Self::terms_with_dynamics_kernel(#call_args);
                #fused_ty { mass_matrix, nonlinear_effects, terms: #terms_ty { a, b, phi, phi_dot, psi } }
            }
        }
    }
}

/// The generated type of one constraint set: constants, the typed `terms` (and
/// `derivatives`) functions, and the runtime's `Constraint` implementation.
/// The doc comment of a generated constraint type: rows, parameters, references.
fn constraint_doc(robot: &Robot, set: &ConstraintSet) -> String {
    let robot_ty = &robot.type_name;
    let (name, m, h) = (&set.name, set.rows(), set.holonomic);
    let (params, refs) = (&set.parameters, &set.references);
    let mut rows_doc = String::new();
    for (i, row) in set.rows.iter().enumerate() {
        rows_doc.push_str(&format!(
            "\n {i}. {} `{}`",
            if row.holonomic {
                "holonomic"
            } else {
                "nonholonomic"
            },
            row.source
        ));
    }
    format!(
        " Constraint set `{name}` on [`{robot_ty}`]: {m} rows `A(q, q̇, t) q̈ = b`, {h} holonomic first.\n\n \
         Parameters: {}. Reference components: {}.\n\n Rows (in `A`'s order):\n{rows_doc}",
        if params.is_empty() { "none".to_string() } else { params.iter().map(|p| format!("`{p}`")).collect::<Vec<_>>().join(", ") },
        if refs.is_empty() { "none".to_string() } else { refs.iter().map(|p| format!("`{p}`")).collect::<Vec<_>>().join(", ") },
    )
}

/// The slice-based `Constraint` implementation of a generated type over its `_into`
/// kernels: the state checked once, outputs written in place and checked finite.
fn constraint_impl_tokens(
    robot: &Robot,
    set: &ConstraintSet,
    rt: &TokenStream,
    with_derivatives: bool,
    with_dynamics: bool,
) -> TokenStream {
    let ty = format_ident!("{}", robot.constraint_type_name(&set.name));
    let (n, m, h) = (set.nv, set.rows(), set.holonomic);
    let (p, r) = (set.parameters.len(), set.references.len());
    let name = &set.name;
    let lit = emit::lit_usize;
    let (nl, ml, hl, pl, rl) = (lit(n), lit(m), lit(h), lit(p), lit(r));
    // The state checked once (the checks and messages of `constraint::check_state`) and
    // viewed as the kernels' typed arguments, no copy.
    let checked_state = quote!(let v = #rt::constraint::checked_state_views::<#nl, #pl, #rl>(s)?;);
    let args = [
        quote!(v.q),
        quote!(v.qd),
        quote!(v.t),
        quote!(v.params),
        quote!(v.reference),
        quote!(v.reference_d),
        quote!(v.reference_dd),
    ];
    let (mnl, mhl) = (lit(m * n), lit(m - h));
    let (mn, mnn) = (lit(m * n), lit(m * n * n));
    let term_outputs = [
        quote!(#rt::dynamics::checked_output::<#mnl>("A", out.a)?),
        quote!(#rt::dynamics::checked_output::<#ml>("b", out.b)?),
        quote!(#rt::dynamics::checked_output::<#hl>("phi", out.phi)?),
        quote!(#rt::dynamics::checked_output::<#hl>("phi_dot", out.phi_dot)?),
        quote!(#rt::dynamics::checked_output::<#mhl>("psi", out.psi)?),
    ];
    let check_terms_results = quote! {
        for (name, x) in [("A", &*out.a), ("b", &*out.b), ("phi", &*out.phi), ("phi_dot", &*out.phi_dot), ("psi", &*out.psi)] {
            #rt::constraint::check_result(name, x)?;
        }
    };
    let derivatives_impl = if with_derivatives {
        quote! {
            #checked_state
            Self::derivatives_kernel_into(
                #(#args,)*
                #rt::dynamics::checked_output::<#mnn>("dA_dq", out.da_dq)?,
                #rt::dynamics::checked_output::<#mn>("db_dq", out.db_dq)?,
                #rt::dynamics::checked_output::<#mn>("db_dqd", out.db_dqd)?,
            );
            for (name, x) in [("dA_dq", &*out.da_dq), ("db_dq", &*out.db_dq), ("db_dqd", &*out.db_dqd)] { #rt::constraint::check_result(name, x)?; }
            Ok(())
        }
    } else {
        let ty_str = robot.constraint_type_name(&set.name);
        quote! {
            let _ = (s, out);
            Err(#rt::DynamicsError::KernelNotGenerated { robot: #ty_str, kernel: "constraint derivatives" })
        }
    };
    let fused_impl = if with_dynamics {
        let nn = lit(n * n);
        let fingerprint = proc_macro2::Literal::u64_unsuffixed(robot.model.dynamics_fingerprint());
        quote! {
            fn dynamics_fingerprint(&self) -> Option<u64> {
                Some(#fingerprint)
            }
            fn evaluate_with_dynamics(
                &mut self,
                s: &#rt::ConstraintState<'_>,
                out: &mut #rt::ConstraintTerms<'_>,
                m: &mut [f64],
                h: &mut [f64],
            ) -> Result<bool, #rt::DynamicsError> {
                #checked_state
                Self::terms_with_dynamics_kernel_into(
                    #(#args,)*
                    #rt::dynamics::checked_output::<#nn>("M", m)?,
                    #rt::dynamics::checked_output::<#nl>("h", h)?,
                    #(#term_outputs,)*
                );
                #check_terms_results
                Ok(true)
            }
        }
    } else {
        quote!()
    };
    quote! {
        impl #rt::Constraint for #ty {
            fn name(&self) -> &str {
                #name
            }
            fn nv(&self) -> usize {
                #nl
            }
            fn rows(&self) -> usize {
                #ml
            }
            fn holonomic_rows(&self) -> usize {
                #hl
            }
            fn parameter_count(&self) -> usize {
                #pl
            }
            fn parameter_name(&self, i: usize) -> &str {
                Self::PARAMETERS[i]
            }
            fn reference_count(&self) -> usize {
                #rl
            }
            fn reference_name(&self, i: usize) -> &str {
                Self::REFERENCES[i]
            }
            fn evaluate(
                &mut self,
                s: &#rt::ConstraintState<'_>,
                out: &mut #rt::ConstraintTerms<'_>,
            ) -> Result<(), #rt::DynamicsError> {
                #checked_state
                Self::terms_kernel_into(#(#args,)* #(#term_outputs,)*);
                #check_terms_results
                Ok(())
            }
            fn derivatives(
                &mut self,
                s: &#rt::ConstraintState<'_>,
                out: &mut #rt::constraint::ConstraintDerivatives<'_>,
            ) -> Result<(), #rt::DynamicsError> {
                #derivatives_impl
            }
            #fused_impl
        }
    }
}

fn constraint_tokens(robot: &Robot, set: &ConstraintSet, rt: &TokenStream) -> TokenStream {
    let ty = format_ident!("{}", robot.constraint_type_name(&set.name));
    let robot_ty = &robot.type_name;
    let (n, m, h) = (set.nv, set.rows(), set.holonomic);
    let (p, r) = (set.parameters.len(), set.references.len());
    let name = &set.name;
    let lit = emit::lit_usize;
    let (nl, ml, hl, pl, rl) = (lit(n), lit(m), lit(h), lit(p), lit(r));
    let params = &set.parameters;
    let refs = &set.references;
    let sources: Vec<&str> = set.rows.iter().map(|r| r.source.as_str()).collect();
    let with_derivatives = robot
        .optional
        .contains(&OptionalKernel::ConstraintDerivatives);
    let doc = constraint_doc(robot, set);
    let suffix = format!("Generated for `{robot_ty}` ({n} coordinates):");
    let terms = emit::kernel_fn(&set.terms, &suffix, rt);
    let derivatives = if with_derivatives {
        emit::kernel_fn(&set.derivatives, &suffix, rt)
    } else {
        quote!()
    };
    let with_dynamics = robot
        .optional
        .contains(&OptionalKernel::ConstraintWithDynamics);
    let fused_fn = if with_dynamics {
        emit::kernel_fn(&set.terms_with_dynamics, &suffix, rt)
    } else {
        quote!()
    };
    let constraint_impl = constraint_impl_tokens(robot, set, rt, with_derivatives, with_dynamics);
    let named = named_constraint_items(robot, set, rt, with_derivatives, with_dynamics);
    quote! {
        #[doc = #doc]
        #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
        pub struct #ty;

        #named

        impl #ty {
            /// Name of the set.
            pub const NAME: &'static str = #name;
            /// Coordinates of the robot.
            pub const NV: usize = #nl;
            /// Number of rows `m`.
            pub const ROWS: usize = #ml;
            /// Number of holonomic rows `h` (first in `A`).
            pub const HOLONOMIC_ROWS: usize = #hl;
            /// Parameter names, argument order.
            pub const PARAMETERS: [&'static str; #pl] = [#(#params),*];
            /// Reference-signal components, argument order.
            pub const REFERENCES: [&'static str; #rl] = [#(#refs),*];
            /// The expression of each row, in `A`'s order.
            pub const ROW_SOURCES: [&'static str; #ml] = [#(#sources),*];

            #terms
            #derivatives
            #fused_fn
        }

        #constraint_impl
    }
}
