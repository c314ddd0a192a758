//! The constraint target: random expressions of the constraint language (and mutations of
//! their text) derived on a planar arm, then evaluated at a random state.

use crate::mutate::{below, boundary, chance, pick, pick_str, replaced};
use crate::{finite_or_bug, judged, Class};
use gendyn_codegen::constraint::{ConstraintSet, Interpreted};
use gendyn_core::random::SplitMix64;
use gendyn_core::{Constraint, ConstraintBuffers, ConstraintState, Model};
use std::sync::OnceLock;

/// The arm the expressions are written for (two revolute joints; links `base`, `link1`,
/// `link2`, `tip`).
fn model() -> &'static Model {
    static MODEL: OnceLock<Model> = OnceLock::new();
    MODEL.get_or_init(|| {
        Model::from_urdf_str(
            include_str!("../../robots/urdf/planar2.urdf"),
            "planar2.urdf",
        )
        .expect("the shipped planar2 loads")
    })
}

/// A constraint text.
pub struct Input {
    /// The text.
    pub text: String,
    /// Why it must be refused, if the generator made it invalid on purpose.
    pub invalid: Option<String>,
}

const LITERALS: [&str; 12] = [
    "0", "1", "2.5", "0.1", "1e308", "1e-320", "3", "1e300", "0.0", "7", "1e400", "1e-5",
];
const LINKS: [&str; 4] = ["base", "link1", "link2", "tip"];
const SCALAR_FUNCTIONS: [&str; 7] = ["sin", "cos", "tan", "exp", "ln", "sqrt", "abs"];

/// Mostly a valid choice, sometimes (5 %) an invalid one: the expressions should mostly
/// derive, so that evaluation is exercised too.
fn mostly<'a>(rng: &mut SplitMix64, valid: &[&'a str], invalid: &[&'a str]) -> &'a str {
    if chance(rng, 0.05) {
        pick_str(rng, invalid)
    } else {
        pick_str(rng, valid)
    }
}

fn link(rng: &mut SplitMix64) -> &'static str {
    mostly(rng, &LINKS, &["link3", "Tip", ""])
}

/// A random scalar expression of at most `depth` levels.
fn scalar(rng: &mut SplitMix64, depth: usize) -> String {
    if depth == 0 || chance(rng, 0.25) {
        return match below(rng, 9) {
            0 | 1 => pick(rng, &LITERALS).to_string(),
            2 => format!("q({})", mostly(rng, &["0", "1"], &["2", "-1"])),
            3 => format!("qd({})", mostly(rng, &["0", "1"], &["2"])),
            4 => format!(
                "q(\"{}\")",
                mostly(rng, &["joint1", "joint2"], &["joint9", "tip_joint"])
            ),
            5 => "t".into(),
            6 => format!(
                "param(\"{}\")",
                mostly(rng, &["r", "x0"], &["not an ident"])
            ),
            7 => format!(
                "reference(\"{}\", {})",
                pick(rng, &["s", "r"]),
                mostly(
                    rng,
                    &["0", "1", "2", "1023"],
                    &["1024", "1000000000", "18446744073709551615"]
                )
            ),
            _ => "PI".into(),
        };
    }
    let d = depth - 1;
    match below(rng, 9) {
        0..=2 => format!(
            "{} {} {}",
            scalar(rng, d),
            pick(rng, &["+", "-", "*", "/"]),
            scalar(rng, d)
        ),
        3 => format!("-{}", scalar(rng, d)),
        4 => format!("({})", scalar(rng, d)),
        5 => format!(
            "{}({})",
            mostly(rng, &SCALAR_FUNCTIONS, &["unknown", "Sin"]),
            scalar(rng, d)
        ),
        6 => format!(
            "{}({}, {})",
            pick(rng, &["pow", "atan2"]),
            scalar(rng, d),
            scalar(rng, d)
        ),
        7 => format!(
            "{}.{}",
            vector(rng, d),
            mostly(rng, &["x", "y", "z"], &["w", "0"])
        ),
        _ => format!("dot({}, {})", vector(rng, d), vector(rng, d)),
    }
}

/// A random 3-vector (or 3×3 matrix) expression.
fn vector(rng: &mut SplitMix64, depth: usize) -> String {
    let d = depth.saturating_sub(1);
    match below(rng, 7) {
        0 => format!("position(\"{}\")", link(rng)),
        1 => format!(
            "position(\"{}\", [{}, {}, {}])",
            link(rng),
            scalar(rng, d),
            scalar(rng, d),
            scalar(rng, d)
        ),
        2 => format!("velocity(\"{}\")", link(rng)),
        3 => format!("angular_velocity(\"{}\")", link(rng)),
        4 => format!("rotation(\"{}\") * {}", link(rng), vector(rng, d)),
        5 => format!("cross({}, {})", vector(rng, d), vector(rng, d)),
        _ => format!(
            "axis(\"{}\", {})",
            link(rng),
            mostly(rng, &["0", "1", "2"], &["3"])
        ),
    }
}

/// Generate one constraint text: random rows, sometimes with `let` bindings, sometimes
/// mutated as text, sometimes made invalid on purpose.
pub fn generate(rng: &mut SplitMix64) -> Input {
    let rows = 1 + below(rng, 3);
    let depth = 1 + below(rng, 4);
    let mut lets = String::new();
    if chance(rng, 0.3) {
        lets = format!("let a = {};\n", scalar(rng, depth));
    }
    // A row must depend on the motion: most rows get a coordinate term.
    let body: Vec<String> = (0..rows)
        .map(|_| {
            let row = scalar(rng, depth);
            if chance(rng, 0.8) {
                format!(
                    "{row} + {}",
                    pick(rng, &["q(0)", "q(1)", "position(\"tip\").x", "qd(1)"])
                )
            } else {
                row
            }
        })
        .collect();
    let mut text = if rows == 1 {
        format!("{lets}{}", body[0])
    } else {
        format!("{lets}[{}]", body.join(", "))
    };
    let mut invalid = None;
    if chance(rng, 0.25) {
        let (t, why) = match below(rng, 6) {
            0 => ("[]".to_string(), "the rows expression is empty"),
            1 => (
                format!(
                    "{}q(0){}",
                    "(".repeat(200 + below(rng, 3000)),
                    ")".repeat(200 + below(rng, 3000))
                ),
                "the parentheses nest beyond the bound (or do not balance)",
            ),
            2 => (
                format!("{}q(0)", "-".repeat(129 + below(rng, 3000))),
                "unary minus nests beyond the bound",
            ),
            3 => (
                vec!["q(0)"; 1100 + below(rng, 4000)].join(" + "),
                "the text is longer than the bound",
            ),
            4 => (
                format!("q(0) - reference(\"s\", {})", 1024 + below(rng, 1 << 30)),
                "the reference index is out of range",
            ),
            _ => (
                format!("{text}\n{} = 1", pick(rng, &["let", "q(0)", "x"])),
                "a statement follows the rows",
            ),
        };
        text = t;
        invalid = Some(why.to_string());
    } else if chance(rng, 0.3) {
        // Token-level damage: delete, duplicate or insert characters.
        let at = boundary(&text, below(rng, text.len() + 1));
        text = match below(rng, 3) {
            0 => {
                let end = boundary(&text, at + 1 + below(rng, 4));
                replaced(&text, at..end.max(at), "")
            }
            1 => {
                let end = boundary(&text, at + below(rng, 12));
                let piece = text[at..end.max(at)].to_string();
                replaced(&text, at..at, &piece)
            }
            _ => replaced(
                &text,
                at..at,
                pick_str(
                    rng,
                    &[
                        "(", ")", "[", "]", ",", ";", "\"", "'", ".", "-", "!", "&", "*", "{", "}",
                        "é", "\0", "#",
                    ],
                ),
            ),
        };
    }
    Input { text, invalid }
}

/// Derive the set; evaluate an accepted one at a random state.
pub fn check(input: &Input, rng: &mut SplitMix64) -> (Class, String) {
    let model = model();
    let set = match ConstraintSet::from_text(model, "fuzz", &input.text) {
        Ok(s) => s,
        Err(e) => return judged(Some(e), input.invalid.as_deref()),
    };
    if input.invalid.is_some() {
        return judged(None, input.invalid.as_deref());
    }
    let mut con = Interpreted::new(&set);
    let n = model.nv();
    let q = rng.vector(n, 3.0);
    let qd = rng.vector(n, 3.0);
    let params = rng.vector(con.parameter_count(), 2.0);
    let refs = rng.vector(con.reference_count(), 2.0);
    let state = ConstraintState::new(&q, &qd, rng.range(0.0, 10.0), &params)
        .with_reference(&refs, &refs, &refs);
    let mut out = ConstraintBuffers::new(&con);
    if let Err(e) = con.evaluate(&state, &mut out.terms()) {
        return judged(Some(format!("evaluation: {e}")), None);
    }
    for (name, values) in [
        ("A", &out.a),
        ("b", &out.b),
        ("phi", &out.phi),
        ("psi", &out.psi),
    ] {
        if let Err(bug) = finite_or_bug(name, values) {
            return bug;
        }
    }
    (Class::Accepted, String::new())
}
