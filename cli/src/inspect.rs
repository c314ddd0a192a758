//! `gendyn inspect`.

use gendyn_core::model::{JointKind, Model, Root};
use serde_json::json;

fn fmt_limit(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.4}")
    } else {
        "-".into()
    }
}

pub fn run(urdf: &str, floating_base: bool, as_json: bool) -> Result<(), String> {
    let model = crate::load_model(urdf, floating_base)?;
    if as_json {
        println!(
            "{}",
            serde_json::to_string_pretty(&to_json(&model)).map_err(|e| e.to_string())?
        );
        return Ok(());
    }
    print!("{}", render(&model));
    Ok(())
}

fn to_json(model: &Model) -> serde_json::Value {
    let joints: Vec<_> = model
        .joints()
        .iter()
        .map(|j| {
            json!({
                "name": j.name, "type": j.kind.urdf_name(), "nq": j.nq(), "nv": j.nv(),
                "idx_q": j.idx_q, "idx_v": j.idx_v, "parent_body": model.bodies()[j.parent].name,
                "child_link": j.child_link, "axis": j.axis,
                "lower": j.limits.lower.is_finite().then_some(j.limits.lower),
                "upper": j.limits.upper.is_finite().then_some(j.limits.upper),
                "velocity": j.limits.velocity, "effort": j.limits.effort,
                "damping": j.damping, "friction": j.friction,
            })
        })
        .collect();
    let bodies: Vec<_> = model
        .bodies()
        .iter()
        .enumerate()
        .map(|(b, body)| {
            let links: Vec<&str> = model.frames().iter().filter(|f| f.body == b).map(|f| f.name.as_str()).collect();
            json!({"link": body.name, "mass": body.inertia.mass, "com": body.inertia.com().0, "links": links})
        })
        .collect();
    let mimics: Vec<_> = model
        .mimics()
        .iter()
        .map(|m| {
            json!({"joint": model.joints()[m.joint].name, "leader": model.joints()[m.leader].name,
                   "multiplier": m.multiplier, "offset": m.offset})
        })
        .collect();
    json!({
        "robot": model.name, "nq": model.nq(), "nv": model.nv(),
        "root": match model.root() { Root::Fixed => "fixed", Root::FreeFlyer => "free-flyer" },
        "root_link": model.root_link(), "total_mass": model.total_mass(),
        "gravity": model.gravity(), "joint_names": model.joint_names(),
        "configuration_names": model.configuration_names(), "velocity_names": model.velocity_names(),
        "joints": joints, "bodies": bodies,
        "mimics": mimics, "warnings": model.warnings(),
    })
}

/// `k` or `k..k+n-1`: the entries a joint owns.
fn span(k: usize, n: usize) -> String {
    if n == 1 {
        k.to_string()
    } else {
        format!("{k}..{}", k + n - 1)
    }
}

fn render(model: &Model) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "robot \"{}\": {}, {} bodies, {} links, total mass {:.4} kg, root link \"{}\"{}, gravity {:?}",
        model.name,
        if model.is_one_coordinate_per_joint() {
            format!("{} coordinates", model.nv())
        } else {
            format!("nq = {} configuration entries, nv = {} velocities", model.nq(), model.nv())
        },
        model.bodies().len(),
        model.frames().len(),
        model.total_mass(),
        model.root_link(),
        if model.root() == Root::FreeFlyer {
            " (free-flyer root_joint)"
        } else {
            ""
        },
        model.gravity()
    );
    let _ = writeln!(s, "\njoints (coordinate order):");
    let _ = writeln!(
        s,
        "  {:>2}  {:>5} {:>5}  {:<24} {:<10} {:<20} {:<20} {:>8} {:>8} {:>8} {:>8} {:>7} {:>7}",
        "#",
        "q",
        "v",
        "name",
        "type",
        "parent body",
        "child link",
        "lower",
        "upper",
        "vel",
        "effort",
        "damp",
        "frict"
    );
    for (i, j) in model.joints().iter().enumerate() {
        let _ = writeln!(
            s,
            "  {:>2}  {:>5} {:>5}  {:<24} {:<10} {:<20} {:<20} {:>8} {:>8} {:>8} {:>8} {:>7.3} {:>7.3}",
            i,
            span(j.idx_q, j.nq()),
            span(j.idx_v, j.nv()),
            j.name,
            j.kind.urdf_name(),
            model.bodies()[j.parent].name,
            j.child_link,
            fmt_limit(j.limits.lower),
            fmt_limit(j.limits.upper),
            fmt_limit(j.limits.velocity),
            fmt_limit(j.limits.effort),
            j.damping,
            j.friction
        );
        let axis = j.axis;
        let one_coordinate = j.nv() == 1;
        if one_coordinate
            && (j.kind == JointKind::Continuous || axis.iter().filter(|a| **a != 0.0).count() > 1)
        {
            let _ = writeln!(
                s,
                "      axis [{:.4}, {:.4}, {:.4}]",
                axis[0], axis[1], axis[2]
            );
        }
    }
    let _ = writeln!(s, "\nbodies (fixed joints merged):");
    for (b, body) in model.bodies().iter().enumerate() {
        let links: Vec<&str> = model
            .frames()
            .iter()
            .filter(|f| f.body == b && f.name != body.name)
            .map(|f| f.name.as_str())
            .collect();
        let c = body.inertia.com().0;
        let merged = if links.is_empty() {
            String::new()
        } else {
            format!("  + {}", links.join(", "))
        };
        let _ = writeln!(
            s,
            "  {:>2}  {:<24} mass {:>9.4} kg  com [{:>7.4}, {:>7.4}, {:>7.4}]{}",
            b, body.name, body.inertia.mass, c[0], c[1], c[2], merged
        );
    }
    if !model.mimics().is_empty() {
        let _ = writeln!(s, "\nmimic joints (own coordinate; relation recorded):");
        for m in model.mimics() {
            let _ = writeln!(
                s,
                "  {} = {} · {} + {}",
                model.joints()[m.joint].name,
                m.multiplier,
                model.joints()[m.leader].name,
                m.offset
            );
        }
    }
    if !model.warnings().is_empty() {
        let _ = writeln!(s, "\nwarnings:");
        for w in model.warnings() {
            let _ = writeln!(s, "  {w}");
        }
    }
    s
}
