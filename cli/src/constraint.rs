//! `gendyn constraint`: derive a constraint set from text at run time (the interpreter, no
//! build step) and evaluate `A`, `b`, `Φ`, `Φ̇`, `Ψ` at one state.

use crate::eval::parse_vector;
use gendyn_codegen::{ConstraintSet, Interpreted};
use gendyn_core::{Constraint, ConstraintBuffers, ConstraintState};
use serde_json::json;

/// Arguments of `gendyn constraint`.
#[derive(clap::Args)]
pub struct ConstraintArgs {
    /// A URDF file, or the name of a shipped robot.
    urdf: String,
    /// The constraint expression (e.g. `position("tip").x - param("x0")`).
    #[arg(long, conflicts_with = "set", allow_hyphen_values = true)]
    expr: Option<String>,
    /// A shipped constraint set of a shipped robot instead (e.g. `circle` on `panda`).
    #[arg(long)]
    set: Option<String>,
    /// Joint coordinates, comma-separated, coordinate order.
    #[arg(long, allow_hyphen_values = true)]
    q: String,
    /// Joint velocities (default zero).
    #[arg(long, allow_hyphen_values = true)]
    qd: Option<String>,
    /// Time.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    t: f64,
    /// Parameters, `name=value`, comma-separated (every parameter is required).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    param: Vec<String>,
    /// Reference-signal values, comma-separated, in the set's order (default zero).
    #[arg(long, allow_hyphen_values = true)]
    reference: Option<String>,
    /// Their first time derivatives (default zero).
    #[arg(long, allow_hyphen_values = true)]
    reference_d: Option<String>,
    /// Their second time derivatives (default zero).
    #[arg(long, allow_hyphen_values = true)]
    reference_dd: Option<String>,
    /// Print JSON: {"rows", "holonomic_rows", "parameters", "references", "A" (row-major),
    /// "b", "phi", "phi_dot", "psi"}.
    #[arg(long)]
    json: bool,
}

/// Parameter values from `name=value` options, in the set's order; `defaults` (if any)
/// fill what is not given. Errs naming unknown, missing, repeated or non-finite parameters.
pub(crate) fn parse_params(
    names: &[String],
    given: &[String],
    defaults: Option<Vec<f64>>,
) -> Result<Vec<f64>, String> {
    let mut values: Vec<Option<f64>> = match defaults {
        Some(d) => d.into_iter().map(Some).collect(),
        None => vec![None; names.len()],
    };
    let mut seen = vec![false; names.len()];
    for g in given {
        let (name, value) = g
            .split_once('=')
            .ok_or_else(|| format!("--param: `{g}` is not `name=value`"))?;
        let i = names.iter().position(|p| p == name.trim()).ok_or_else(|| {
            format!(
                "--param: the constraint has no parameter `{name}` (it has: {})",
                names.join(", ")
            )
        })?;
        if std::mem::replace(&mut seen[i], true) {
            return Err(format!("--param: `{}` is given twice", names[i]));
        }
        values[i] = Some(
            value
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("--param {name}: `{value}` is not a finite number"))?,
        );
    }
    values
        .iter()
        .zip(names)
        .map(|(v, n)| v.ok_or_else(|| format!("--param: `{n}` is not given")))
        .collect()
}

/// A shipped constraint set of `robot` (the first if `set` is `None`): its name and
/// expression text (the mimic set's text from the model). `option` names the flag in errors.
pub(crate) fn shipped_set(
    robot: &str,
    set: Option<&str>,
    model: &gendyn_core::Model,
    option: &str,
) -> Result<(String, String), String> {
    let shipped = gendyn_robots::ALL_CONSTRAINTS
        .iter()
        .find(|c| c.robot == robot && set.is_none_or(|n| n == c.name))
        .ok_or_else(|| {
            let all: Vec<String> = gendyn_robots::ALL_CONSTRAINTS
                .iter()
                .map(|c| format!("{} on {}", c.name, c.robot))
                .collect();
            format!(
                "{option}: no shipped set {}on `{robot}` (there are: {}); use --expr for any robot",
                set.map(|n| format!("`{n}` ")).unwrap_or_default(),
                all.join(", ")
            )
        })?;
    let text = if shipped.expression.is_empty() {
        gendyn_codegen::constraint::mimic_constraint_text(model).unwrap_or_default()
    } else {
        shipped.expression.to_string()
    };
    Ok((shipped.name.to_string(), text))
}

pub fn run(args: &ConstraintArgs) -> Result<(), String> {
    let model = crate::load_model(&args.urdf, false)?;
    let (name, text) = match (&args.expr, &args.set) {
        (Some(e), None) => ("expr".to_string(), e.clone()),
        (None, Some(s)) => shipped_set(&args.urdf, Some(s), &model, "--set")?,
        _ => return Err("give the constraint as --expr TEXT or --set NAME".into()),
    };
    let set = ConstraintSet::from_text(&model, &name, &text)?;
    let n = model.nv();
    let joints = model.joint_names();
    let q = parse_vector("q", Some(&args.q), n, &joints)?;
    let qd = parse_vector("qd", args.qd.as_deref(), n, &joints)?;
    let params = parse_params(&set.parameters, &args.param, None)?;
    let r = set.references.len();
    let refs: Vec<&str> = set.references.iter().map(String::as_str).collect();
    let reference = parse_vector("reference", args.reference.as_deref(), r, &refs)?;
    let reference_d = parse_vector("reference-d", args.reference_d.as_deref(), r, &refs)?;
    let reference_dd = parse_vector("reference-dd", args.reference_dd.as_deref(), r, &refs)?;
    if !args.t.is_finite() {
        return Err("--t is not finite".into());
    }
    let mut con = Interpreted::new(&set);
    let mut out = ConstraintBuffers::new(&con);
    let state = ConstraintState::new(&q, &qd, args.t, &params).with_reference(
        &reference,
        &reference_d,
        &reference_dd,
    );
    con.evaluate(&state, &mut out.terms())
        .map_err(|e| e.to_string())?;
    let m = con.rows();
    let a_rows: Vec<Vec<f64>> = (0..m)
        .map(|i| (0..n).map(|k| out.a[i + m * k]).collect())
        .collect();
    let sources: Vec<&str> = set.rows.iter().map(|r| r.source.as_str()).collect();
    if args.json {
        let j = json!({
            "rows": sources, "holonomic_rows": con.holonomic_rows(),
            "parameters": set.parameters, "references": set.references,
            "A": a_rows, "b": out.b, "phi": out.phi, "phi_dot": out.phi_dot, "psi": out.psi,
        });
        println!("{}", serde_json::to_string(&j).map_err(|e| e.to_string())?);
        return Ok(());
    }
    println!(
        "{m} rows ({} holonomic) on {} coordinates: {}",
        con.holonomic_rows(),
        n,
        joints.join(", ")
    );
    let cells = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.6}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    for (i, row) in set.rows.iter().enumerate() {
        let kind = if row.holonomic { "Φ" } else { "Ψ" };
        let residual = if row.holonomic {
            format!("Φ = {:.6}, Φ̇ = {:.6}", out.phi[i], out.phi_dot[i])
        } else {
            format!("Ψ = {:.6}", out.psi[i - con.holonomic_rows()])
        };
        println!("{i} {kind}: {}", row.source);
        println!(
            "    A = [{}], b = {:.6}, {residual}",
            cells(&a_rows[i]),
            out.b[i]
        );
    }
    Ok(())
}
