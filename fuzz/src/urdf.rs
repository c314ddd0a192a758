//! The URDF target: shipped URDFs mutated as text, loaded, and (when accepted) evaluated.

use crate::mutate::{
    attribute_values, below, boundary, chance, elements, pick, pick_str, replaced, values_of,
    NUMBER_GARBAGE,
};
use crate::{finite_or_bug, judged, Class};
use gendyn_core::configuration::random_configuration;
use gendyn_core::model::urdf::URDF_JOINT_TYPES;
use gendyn_core::random::SplitMix64;
use gendyn_core::{Dynamics, Model, ModelDynamics, Root};

/// The URDFs mutated, with the root they are loaded with by default.
const SEEDS: [(&str, &str, Root); 6] = [
    (
        "planar2.urdf",
        include_str!("../../robots/urdf/planar2.urdf"),
        Root::Fixed,
    ),
    (
        "planar3.urdf",
        include_str!("../../robots/urdf/planar3.urdf"),
        Root::Fixed,
    ),
    (
        "testbot.urdf",
        include_str!("../../robots/urdf/testbot.urdf"),
        Root::Fixed,
    ),
    (
        "ur5.urdf",
        include_str!("../../robots/urdf/ur5.urdf"),
        Root::Fixed,
    ),
    (
        "panda.urdf",
        include_str!("../../robots/urdf/panda.urdf"),
        Root::Fixed,
    ),
    (
        "solo12.urdf",
        include_str!("../../robots/urdf/solo12.urdf"),
        Root::FreeFlyer,
    ),
];

/// A mutated URDF.
pub struct Input {
    /// Its text.
    pub text: String,
    /// The seed file it came from.
    pub file: &'static str,
    /// The root it is loaded with.
    pub root: Root,
    /// Why it must be refused, if the generator made it invalid on purpose.
    pub invalid: Option<String>,
}

/// Generate one mutated URDF: one to three mutations, at most one of them a deliberate
/// invalidity the loader must refuse.
pub fn generate(rng: &mut SplitMix64) -> Input {
    let &(file, text, root) = pick(rng, &SEEDS);
    let root = if chance(rng, 0.2) {
        Root::FreeFlyer
    } else {
        root
    };
    let mut text = text.to_string();
    let mut invalid = None;
    if chance(rng, 0.35) {
        if let Some((t, why)) = invalid_mutation(rng, &text) {
            text = t;
            invalid = Some(why);
        }
    }
    let generic = if chance(rng, 0.7) {
        1
    } else {
        2 + below(rng, 2)
    };
    for _ in 0..generic {
        if invalid.is_some() && chance(rng, 0.7) {
            break;
        }
        text = generic_mutation(rng, &text);
        // A generic mutation may have undone what made the input invalid: judge the input
        // only on the panic and finiteness oracles then.
        invalid = None;
    }
    Input {
        text,
        file,
        root,
        invalid,
    }
}

/// A mutation that makes the file invalid in a way the loader must refuse, with the reason.
fn invalid_mutation(rng: &mut SplitMix64, text: &str) -> Option<(String, String)> {
    let choice = below(rng, 10);
    let swap = |rng: &mut SplitMix64, tag: &str, attr: &str, values: &[&str]| {
        let ranges = values_of(text, tag, attr);
        if ranges.is_empty() {
            return None;
        }
        let r = pick(rng, &ranges).clone();
        let v = *pick(rng, values);
        Some((
            replaced(text, r, v),
            format!("<{tag} {attr}=\"{v}\"> is not a valid value"),
        ))
    };
    match choice {
        0 => swap(
            rng,
            "mass",
            "value",
            &["nan", "inf", "-1", "abc", "", "1 2", "1e999"],
        ),
        1 => swap(rng, "inertia", "ixx", &["nan", "abc", "1e999", "", "-5"]),
        2 => swap(rng, "inertia", "izz", &["-inf", "x", "1 1"]),
        // A fixed joint's `<limit>` is not read (as in Pinocchio), so a NaN there is not
        // an invalidity; any joint's non-number is.
        3 => swap(rng, "limit", "velocity", &["abc", "", "1 2"]),
        8 => in_moving_joint(
            rng,
            text,
            "limit",
            "velocity",
            &["nan", "abc"],
            "a moving joint's velocity limit is not a number",
        ),
        4 => swap(rng, "parent", "link", &["no_such_link"]),
        5 => swap(rng, "child", "link", &["no_such_link"]),
        6 => {
            // A duplicated link: a duplicate name.
            let links = elements(text, "link");
            let r = pick(rng, &links).clone();
            let copy = text[r.clone()].to_string();
            Some((
                replaced(text, r.end..r.end, &copy),
                "a link is listed twice".into(),
            ))
        }
        _ => in_moving_joint(
            rng,
            text,
            "axis",
            "xyz",
            &["0 0 0"],
            "a moving joint's axis is zero",
        ),
    }
}

/// Replace attribute `attr` of element `tag` inside a revolute, prismatic or continuous
/// joint (the joints whose axis and limits the loader reads) by one of `values`.
fn in_moving_joint(
    rng: &mut SplitMix64,
    text: &str,
    tag: &str,
    attr: &str,
    values: &[&str],
    why: &str,
) -> Option<(String, String)> {
    let joints: Vec<_> = elements(text, "joint")
        .into_iter()
        .filter(|r| {
            let joint = &text[r.clone()];
            ["revolute", "prismatic", "continuous"]
                .iter()
                .any(|t| joint.contains(&format!("type=\"{t}\"")))
                && !values_of(joint, tag, attr).is_empty()
        })
        .collect();
    if joints.is_empty() {
        return None;
    }
    let j = pick(rng, &joints).clone();
    let found = values_of(&text[j.clone()], tag, attr);
    let a = found.first()?.clone();
    let value = pick_str(rng, values);
    Some((
        replaced(text, j.start + a.start..j.start + a.end, value),
        why.to_string(),
    ))
}

/// A mutation with no oracle but "no panic, no NaN".
fn generic_mutation(rng: &mut SplitMix64, text: &str) -> String {
    match below(rng, 9) {
        0 => {
            let values = attribute_values(text);
            if values.is_empty() {
                return text.to_string();
            }
            let r = pick(rng, &values).clone();
            replaced(text, r, pick_str(rng, &NUMBER_GARBAGE))
        }
        1 => {
            let tag = *pick(
                rng,
                &[
                    "link", "joint", "inertial", "origin", "axis", "limit", "mass", "mimic",
                    "parent", "child",
                ],
            );
            let found = elements(text, tag);
            if found.is_empty() {
                return text.to_string();
            }
            replaced(text, pick(rng, &found).clone(), "")
        }
        2 => {
            let tag = *pick(
                rng,
                &[
                    "joint", "inertial", "origin", "axis", "limit", "mass", "mimic",
                ],
            );
            let found = elements(text, tag);
            if found.is_empty() {
                return text.to_string();
            }
            let r = pick(rng, &found).clone();
            let copy = text[r.clone()].to_string();
            replaced(text, r.end..r.end, &copy)
        }
        3 => {
            // Cut the text.
            let at = boundary(text, below(rng, text.len() + 1));
            text[..at].to_string()
        }
        4 => {
            let at = boundary(text, below(rng, text.len() + 1));
            let depth = 1 + below(rng, 100);
            let garbage = *pick(
                rng,
                &[
                    "<",
                    ">",
                    "&",
                    "&amp;",
                    "\0",
                    "<x>",
                    "</robot>",
                    "<!--",
                    "<![CDATA[",
                    "é",
                    "\"",
                    "<robot name=\"b\"/>",
                    "</x>",
                ],
            );
            let insert = if chance(rng, 0.2) {
                format!("{}{}", "<a>".repeat(depth), "</a>".repeat(depth))
            } else {
                garbage.to_string()
            };
            replaced(text, at..at, &insert)
        }
        5 => {
            // Flip one byte to another printable ASCII character.
            let at = boundary(text, below(rng, text.len().max(1)));
            let end = boundary(text, at + 1).max(at);
            let end = if end == at && at < text.len() {
                at + text[at..].chars().next().map_or(0, char::len_utf8)
            } else {
                end
            };
            let c = (b' ' + below(rng, 95) as u8) as char;
            replaced(text, at..end, &c.to_string())
        }
        6 => {
            let types = values_of(text, "joint", "type");
            if types.is_empty() {
                return text.to_string();
            }
            let r = pick(rng, &types).clone();
            let types: Vec<&str> = URDF_JOINT_TYPES.into_iter().chain(["bogus", ""]).collect();
            let t = *pick(rng, &types);
            replaced(text, r, t)
        }
        7 => {
            // Rename a reference to another existing or missing name.
            let refs: Vec<_> = values_of(text, "parent", "link")
                .into_iter()
                .chain(values_of(text, "child", "link"))
                .chain(values_of(text, "mimic", "joint"))
                .collect();
            let names: Vec<String> = values_of(text, "link", "name")
                .into_iter()
                .chain(values_of(text, "joint", "name"))
                .map(|r| text[r].to_string())
                .collect();
            if refs.is_empty() || names.is_empty() {
                return text.to_string();
            }
            let r = pick(rng, &refs).clone();
            let name = pick(rng, &names).clone();
            replaced(text, r, &name)
        }
        _ => {
            // Limits: reversed, negative, extreme.
            let tag_attr = *pick(rng, &["lower", "upper", "effort", "velocity"]);
            let values = values_of(text, "limit", tag_attr);
            if values.is_empty() {
                return text.to_string();
            }
            let r = pick(rng, &values).clone();
            replaced(
                text,
                r,
                pick_str(rng, &["-1", "1e308", "-1e308", "0", "5", "-5"]),
            )
        }
    }
}

/// Load the input; evaluate an accepted model at a random state.
pub fn check(input: &Input, rng: &mut SplitMix64) -> (Class, String) {
    evaluate(input, rng).unwrap_or_else(|bug| bug)
}

fn evaluate(input: &Input, rng: &mut SplitMix64) -> Result<(Class, String), (Class, String)> {
    let model = match Model::from_urdf_str_with_root(&input.text, input.file, input.root) {
        Ok(m) => m,
        Err(e) => return Ok(judged(Some(e.to_string()), input.invalid.as_deref())),
    };
    if input.invalid.is_some() {
        return Ok(judged(None, input.invalid.as_deref()));
    }
    let n = model.nv();
    let q = random_configuration(&model, rng);
    let qd = rng.vector(n, 2.0);
    let qdd = rng.vector(n, 2.0);
    let mut d = ModelDynamics::new(model);
    let mut m = vec![0.0; n * n];
    if d.mass_matrix(&q, &mut m).is_ok() {
        finite_or_bug("M", &m)?;
    }
    let mut v = vec![0.0; n];
    if d.nonlinear_effects(&q, &qd, &mut v).is_ok() {
        finite_or_bug("h", &v)?;
    }
    if d.inverse_dynamics(&q, &qd, &qdd, &mut v).is_ok() {
        finite_or_bug("tau", &v)?;
    }
    if d.forward_dynamics(&q, &qd, &qdd, &mut v).is_ok() {
        finite_or_bug("qdd", &v)?;
    }
    Ok((Class::Accepted, String::new()))
}
