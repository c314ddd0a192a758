//! # gendyn-fuzz
//!
//! A seeded, structured mutation driver over the library's input entry points, so that every
//! class of bad input found once stays a clear error. Each input `i` of a run with seed `s`
//! is generated from its own sequence (`SplitMix64` seeded by `s` and `i`), so a finding is
//! reproduced by its seed and index alone (`gendyn-fuzz --seed s --only i`).
//!
//! Targets ([`Target`]):
//! - `urdf`: shipped URDFs mutated as text (numbers swapped for garbage or extremes,
//!   elements deleted, duplicated or nested, attributes dropped, bytes flipped, text cut) and
//!   loaded; an accepted model is evaluated (M, h, RNEA, ABA) at a random state;
//! - `constraint`: random expressions of the constraint language (and mutations of them)
//!   derived on a planar arm, then evaluated at a random state;
//! - `topp`: random paths, limits and options solved on a planar arm.
//!
//! Every input ends in one [`Class`]: accepted, rejected with an error, a panic, a result
//! that is not finite, or a *silent acceptance* — the generator made the input invalid on
//! purpose (a NaN mass, an unknown link, a negative limit, …) and it was accepted anyway.
//! Only the first two are right. Stack overflows and allocation failures abort the process;
//! the driver reports the index it was at (see `main.rs`).

pub mod constraint;
pub mod mutate;
pub mod topp;
pub mod urdf;

use gendyn_core::random::SplitMix64;
use std::collections::BTreeMap;
use std::panic::{self, AssertUnwindSafe};

/// An entry point the driver feeds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Target {
    /// The URDF loader and the generic dynamics of what it accepts.
    Urdf,
    /// The constraint language: derivation and interpreted evaluation.
    Constraint,
    /// Time-optimal path parameterisation: paths, limits, options and the solve.
    Topp,
}

impl Target {
    /// Every target.
    pub const ALL: [Target; 3] = [Target::Urdf, Target::Constraint, Target::Topp];

    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Target::Urdf => "urdf",
            Target::Constraint => "constraint",
            Target::Topp => "topp",
        }
    }

    /// The target of a command-line name.
    pub fn from_name(name: &str) -> Option<Target> {
        Target::ALL.into_iter().find(|t| t.name() == name)
    }

    /// Generate input `index`'s text and check it, catching a panic of the check.
    fn generate_and_check(self, rng: &mut SplitMix64) -> Case {
        fn caught<I>(
            input: I,
            text: String,
            rng: &mut SplitMix64,
            check: fn(&I, &mut SplitMix64) -> (Class, String),
        ) -> Case {
            let outcome = panic::catch_unwind(AssertUnwindSafe(|| check(&input, rng)))
                .unwrap_or_else(|payload| {
                    let message = payload
                        .downcast_ref::<&str>()
                        .map(|s| s.to_string())
                        .or_else(|| payload.downcast_ref::<String>().cloned())
                        .unwrap_or_else(|| "a panic without a message".into());
                    (Class::Panic, message)
                });
            Case {
                input: text,
                outcome,
            }
        }
        match self {
            Target::Urdf => {
                let input = urdf::generate(rng);
                let text = input.text.clone();
                caught(input, text, rng, urdf::check)
            }
            Target::Constraint => {
                let input = constraint::generate(rng);
                let text = input.text.clone();
                caught(input, text, rng, constraint::check)
            }
            Target::Topp => {
                let input = topp::generate(rng);
                let text = input.describe();
                caught(input, text, rng, topp::check)
            }
        }
    }
}

/// How one input ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Class {
    /// Accepted, and every result finite.
    Accepted,
    /// Refused with an error.
    Rejected,
    /// A panic (caught).
    Panic,
    /// Accepted with a result that is NaN or infinite.
    NonFinite,
    /// Accepted although the generator made it invalid on purpose.
    SilentAcceptance,
    /// The process died on it (stack overflow, allocation failure): seen by the
    /// supervising binary, which runs the inputs in a worker process.
    Abort,
}

impl Class {
    /// Every class, in report order.
    pub const ALL: [Class; 6] = [
        Class::Accepted,
        Class::Rejected,
        Class::Panic,
        Class::NonFinite,
        Class::SilentAcceptance,
        Class::Abort,
    ];

    /// Its name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Class::Accepted => "accepted",
            Class::Rejected => "rejected",
            Class::Panic => "panic",
            Class::NonFinite => "non-finite",
            Class::SilentAcceptance => "silent-acceptance",
            Class::Abort => "abort",
        }
    }

    /// The class of a report name.
    pub fn from_name(name: &str) -> Option<Class> {
        Class::ALL.into_iter().find(|c| c.name() == name)
    }
}

impl Class {
    /// Whether this class is a bug.
    pub fn is_bug(self) -> bool {
        !matches!(self, Class::Accepted | Class::Rejected)
    }
}

/// What a target did with one input: the input's text (for the report) and the outcome.
pub struct Case {
    /// The input, as text (a URDF, a constraint, a problem's description).
    pub input: String,
    /// The class, with a detail for bugs (the panic message, the non-finite result, the
    /// invalidity that was accepted).
    pub outcome: (Class, String),
}

/// One bug found: where, and how to reproduce it.
#[derive(Clone, Debug)]
pub struct Finding {
    /// The target.
    pub target: Target,
    /// The class (a bug class).
    pub class: Class,
    /// The input's index in the run (with the run's seed, it reproduces the input).
    pub index: u64,
    /// The input (cut to 2000 characters).
    pub input: String,
    /// What happened.
    pub detail: String,
}

impl Finding {
    /// What happened, with the command that reproduces it from the run's `seed`, then the
    /// input.
    pub fn describe(&self, seed: u64) -> String {
        format!(
            "{} {} at index {} (gendyn-fuzz --target {} --seed {seed} --only {}): {}\ninput:\n{}",
            self.target.name(),
            self.class.name(),
            self.index,
            self.target.name(),
            self.index,
            self.detail,
            self.input
        )
    }
}

/// Counts per target and class, and the first findings of each bug class.
#[derive(Clone, Debug, Default)]
pub struct Report {
    /// Inputs per (target, class).
    pub counts: BTreeMap<(Target, Class), u64>,
    /// The first few bugs of each (target, class).
    pub findings: Vec<Finding>,
}

impl Report {
    /// Number of inputs that ended in a bug class.
    pub fn bugs(&self) -> u64 {
        self.counts
            .iter()
            .filter(|((_, c), _)| c.is_bug())
            .map(|(_, n)| n)
            .sum()
    }

    /// Number of inputs run.
    pub fn total(&self) -> u64 {
        self.counts.values().sum()
    }
}

/// The sequence of input `index` of a run with `seed`.
pub fn input_rng(seed: u64, index: u64) -> SplitMix64 {
    let mut mix = SplitMix64::new(seed ^ index.wrapping_mul(0xD1B5_4A32_D192_ED03));
    // Decorrelate neighbouring indices.
    let start = (mix.uniform() * (1u64 << 53) as f64) as u64;
    SplitMix64::new(start ^ index)
}

/// Run input `index` of `target` for `seed`, catching panics.
pub fn run_one(target: Target, seed: u64, index: u64) -> Case {
    target.generate_and_check(&mut input_rng(seed, index))
}

/// The target of input `index` when the inputs are spread over `targets` in turn.
pub fn target_of(targets: &[Target], index: u64) -> Target {
    targets[(index % targets.len() as u64) as usize]
}

/// Run inputs `range` of `targets` (spread over them in turn, [`target_of`]), keeping up to
/// `keep` findings per (target, class). `progress` is called with each index before it runs
/// (the binary's worker reports it, so that an abort names its input).
pub fn run(
    targets: &[Target],
    seed: u64,
    range: std::ops::Range<u64>,
    keep: usize,
    mut progress: impl FnMut(Target, u64),
) -> Report {
    let mut report = Report::default();
    if targets.is_empty() {
        return report;
    }
    let previous = panic::take_hook();
    // Panics are caught and reported; their default message would flood the output.
    panic::set_hook(Box::new(|_| {}));
    for index in range {
        let target = target_of(targets, index);
        progress(target, index);
        let case = run_one(target, seed, index);
        let (class, detail) = case.outcome;
        *report.counts.entry((target, class)).or_default() += 1;
        if class.is_bug()
            && report
                .findings
                .iter()
                .filter(|f| f.target == target && f.class == class)
                .count()
                < keep
        {
            report.findings.push(Finding {
                target,
                class,
                index,
                input: case.input.chars().take(2000).collect(),
                detail,
            });
        }
    }
    panic::set_hook(previous);
    report
}

/// Classify a result that must be finite: `Accepted`, or `NonFinite` naming it.
pub(crate) fn finite_or_bug(what: &str, values: &[f64]) -> Result<(), (Class, String)> {
    match values.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err((
            Class::NonFinite,
            format!("{what}[{i}] = {} returned without an error", values[i]),
        )),
    }
}

/// The outcome of an input that the generator made invalid (`invalid = Some(why)`) or not:
/// `error` is the library's message when it refused the input (kept as the detail).
pub(crate) fn judged(error: Option<String>, invalid: Option<&str>) -> (Class, String) {
    match (error, invalid) {
        (None, Some(why)) => (Class::SilentAcceptance, format!("accepted although {why}")),
        (None, None) => (Class::Accepted, String::new()),
        (Some(e), _) if e.trim().is_empty() => (Class::Panic, "an error without a message".into()),
        (Some(e), _) => (Class::Rejected, e),
    }
}
