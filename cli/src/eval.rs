//! `gendyn eval`.

use gendyn_core::{Dynamics, ModelDynamics};
use serde_json::json;

/// Arguments of `gendyn eval`.
#[derive(clap::Args)]
pub struct EvalArgs {
    /// A URDF file, or the name of a shipped robot.
    urdf: String,
    /// Attach the root link by a free-flyer joint `root_joint`: `--q` then starts with
    /// `x, y, z, qx, qy, qz, qw` (unit quaternion) and `--qd`, `--qdd` with `vx, vy, vz, wx,
    /// wy, wz` in the base frame.
    #[arg(long)]
    floating_base: bool,
    /// Configuration, comma-separated, nq entries in coordinate order (see `gendyn inspect`):
    /// continuous joints as one angle, quaternions as `qx, qy, qz, qw`, planar joints as
    /// `x, y, theta` (default: the neutral configuration, zeros and identity quaternions).
    #[arg(long, allow_hyphen_values = true)]
    q: Option<String>,
    /// Velocities, nv entries (default zero).
    #[arg(long, allow_hyphen_values = true)]
    qd: Option<String>,
    /// Accelerations, nv entries (default zero).
    #[arg(long, allow_hyphen_values = true)]
    qdd: Option<String>,
    /// Print JSON: {"joint_names", "nq", "nv", "configuration_names", "velocity_names",
    /// "M", "h", "g", "tau"} (nv-sized; matrices row-major).
    #[arg(long)]
    json: bool,
}

/// Parse a comma-separated vector of `n` finite numbers for option `name`.
pub(crate) fn parse_vector(
    name: &str,
    text: Option<&str>,
    n: usize,
    joints: &[&str],
) -> Result<Vec<f64>, String> {
    let Some(text) = text else {
        return Ok(vec![0.0; n]);
    };
    // A robot without coordinates takes the empty vector.
    if n == 0 && text.trim().is_empty() {
        return Ok(Vec::new());
    }
    let values: Vec<f64> = text
        .split(',')
        .map(|t| {
            let t = t.trim();
            t.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("--{name}: `{t}` is not a finite number"))
        })
        .collect::<Result<_, _>>()?;
    if values.len() != n {
        return Err(format!(
            "--{name} has {} values, but the robot has {n} coordinates ({})",
            values.len(),
            joints.join(", ")
        ));
    }
    Ok(values)
}

fn as_str(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

fn rows(m: &gendyn_core::nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect()
}

pub fn run(args: &EvalArgs) -> Result<(), String> {
    let model = crate::load_model(&args.urdf, args.floating_base)?;
    let n = model.nv();
    let names: Vec<String> = model.joint_names().iter().map(|s| s.to_string()).collect();
    let q_names = model.configuration_names();
    let v_names = model.velocity_names();
    let q = match &args.q {
        Some(text) => parse_vector("q", Some(text), model.nq(), &as_str(&q_names))?,
        None => gendyn_core::configuration::neutral(&model),
    };
    let qd = parse_vector("qd", args.qd.as_deref(), n, &as_str(&v_names))?;
    let qdd = parse_vector("qdd", args.qdd.as_deref(), n, &as_str(&v_names))?;
    let mut d = ModelDynamics::new(model);
    let e = |e: gendyn_core::DynamicsError| e.to_string();
    let m = d.mass_matrix_owned(&q).map_err(e)?;
    let (mut h, mut g) = (vec![0.0; n], vec![0.0; n]);
    d.nonlinear_effects(&q, &qd, &mut h).map_err(e)?;
    d.gravity_torque(&q, &mut g).map_err(e)?;
    let tau = d.inverse_dynamics_owned(&q, &qd, &qdd).map_err(e)?;
    if args.json {
        let out = json!({"joint_names": names, "nq": d.model().nq(), "nv": n,
            "configuration_names": q_names, "velocity_names": v_names,
            "M": rows(&m), "h": h, "g": g, "tau": tau.as_slice()});
        println!(
            "{}",
            serde_json::to_string(&out).map_err(|e| e.to_string())?
        );
        return Ok(());
    }
    println!(
        "robot \"{}\", nq = {}, nv = {n}: {}",
        d.model().name,
        d.model().nq(),
        v_names.join(", ")
    );
    println!("M(q) ={m:.6}");
    let vec_line = |label: &str, v: &[f64]| {
        let cells: Vec<String> = v.iter().map(|x| format!("{x:.6}")).collect();
        println!("{label} [{}]", cells.join(", "));
    };
    vec_line("h(q, qd)          =", &h);
    vec_line("g(q)              =", &g);
    vec_line("tau = RNEA(q, qd, qdd) =", tau.as_slice());
    Ok(())
}
