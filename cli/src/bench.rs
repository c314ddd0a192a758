//! `gendyn bench`: median ns per call of every kernel, generated and generic, on
//! precomputed random states — dynamics, the Coriolis matrix and the derivatives
//! (`∂τ/∂(q, q̇)`, the ABA derivatives, `Σ ∂M/∂qₖ vₖ` along `q̇`), the path coefficients,
//! and the batch methods over all the states at once (per state; SIMD lanes where the robot
//! has the batch kernel), all through the `Dynamics` trait; a kernel a robot was generated
//! without shows `-`.

use gendyn_core::{Dynamics, ModelDynamics};
use serde_json::json;
use std::hint::black_box;
use std::time::Instant;

/// Arguments of `gendyn bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// A shipped robot (generated and generic are both timed).
    #[arg(long, conflicts_with = "urdf")]
    robot: Option<String>,
    /// Any URDF (generic path only).
    #[arg(long)]
    urdf: Option<String>,
    /// With `--urdf`: attach the root link by a free-flyer joint `root_joint`.
    #[arg(long, requires = "urdf")]
    floating_base: bool,
    /// Timing rounds per kernel (the median over rounds is reported).
    #[arg(long, default_value_t = 300, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    rounds: u32,
    /// Print JSON: {"robot", "kernels": {"M": {"generated_ns", "generic_ns"}, …}} (kernels M,
    /// h, g, rnea, aba, coriolis, rnea_derivatives, aba_derivatives, mass_matrix_derivative,
    /// path_coefficients, and per state over one call for all the states M_batch, h_batch,
    /// g_batch, rnea_batch, aba_batch, path_coefficients_batch; null where a robot has no
    /// such kernel).
    #[arg(long)]
    json: bool,
}

const STATES: usize = 64;

struct States {
    q: Vec<Vec<f64>>,
    qd: Vec<Vec<f64>>,
    qdd: Vec<Vec<f64>>,
}

/// Median over `rounds` of the mean ns per call over all states; `None` if the kernel is
/// not available (its first call errs).
fn time(rounds: usize, mut call: impl FnMut(usize) -> bool) -> Option<f64> {
    if !call(0) {
        return None;
    }
    for k in 0..STATES {
        call(k); // warm-up
    }
    let mut per_call: Vec<f64> = (0..rounds)
        .map(|_| {
            let t0 = Instant::now();
            for k in 0..STATES {
                black_box(call(black_box(k)));
            }
            t0.elapsed().as_nanos() as f64 / STATES as f64
        })
        .collect();
    per_call.sort_by(|a, b| a.total_cmp(b));
    Some(per_call[per_call.len() / 2])
}

type Row = (&'static str, Option<f64>, Option<f64>);

fn time_all(d: &mut dyn Dynamics, s: &States, rounds: usize) -> Vec<(&'static str, Option<f64>)> {
    let n = d.nv();
    let (mut m, mut v) = (vec![0.0; n * n], vec![0.0; n]);
    let mut out = Vec::new();
    out.push((
        "M",
        time(rounds, |k| d.mass_matrix(&s.q[k], &mut m).is_ok()),
    ));
    out.push((
        "h",
        time(rounds, |k| {
            d.nonlinear_effects(&s.q[k], &s.qd[k], &mut v).is_ok()
        }),
    ));
    out.push((
        "g",
        time(rounds, |k| d.gravity_torque(&s.q[k], &mut v).is_ok()),
    ));
    out.push((
        "rnea",
        time(rounds, |k| {
            d.inverse_dynamics(&s.q[k], &s.qd[k], &s.qdd[k], &mut v)
                .is_ok()
        }),
    ));
    out.push((
        "aba",
        time(rounds, |k| {
            d.forward_dynamics(&s.q[k], &s.qd[k], &s.qdd[k], &mut v)
                .is_ok()
        }),
    ));
    out.push((
        "coriolis",
        time(rounds, |k| {
            d.coriolis_matrix(&s.q[k], &s.qd[k], &mut m).is_ok()
        }),
    ));
    let (mut m2, mut m3) = (vec![0.0; n * n], vec![0.0; n * n]);
    out.push((
        "rnea_derivatives",
        time(rounds, |k| {
            d.inverse_dynamics_derivatives(&s.q[k], &s.qd[k], &s.qdd[k], &mut m, &mut m2)
                .is_ok()
        }),
    ));
    out.push((
        "aba_derivatives",
        time(rounds, |k| {
            d.forward_dynamics_derivatives(&s.q[k], &s.qd[k], &s.qdd[k], &mut m, &mut m2, &mut m3)
                .is_ok()
        }),
    ));
    out.push((
        "mass_matrix_derivative",
        time(rounds, |k| {
            d.mass_matrix_derivative(&s.q[k], &s.qd[k], &mut m).is_ok()
        }),
    ));
    let mut abc = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    out.push((
        "path_coefficients",
        time(rounds, |k| {
            let [a, b, c] = &mut abc;
            d.path_coefficients(&s.q[k], &s.qd[k], &s.qdd[k], a, b, c)
                .is_ok()
        }),
    ));
    out.extend(time_batches(d, s, rounds));
    out
}

/// The batch methods over all the states in one call, ns per state (`{kernel}_batch`):
/// the lanes where the robot has the batch kernel, the per-state default otherwise.
fn time_batches(
    d: &mut dyn Dynamics,
    s: &States,
    rounds: usize,
) -> Vec<(&'static str, Option<f64>)> {
    let n = d.nv();
    let flat = |v: &[Vec<f64>]| v.concat();
    let (q, qd, qdd) = (flat(&s.q), flat(&s.qd), flat(&s.qdd));
    let mut m = vec![0.0; STATES * n * n];
    let [mut v, mut b, mut c] = std::array::from_fn(|_| vec![0.0; STATES * n]);
    // Median over rounds of one call for all the states, per state.
    let batch = |call: &mut dyn FnMut() -> bool| -> Option<f64> {
        if !call() {
            return None;
        }
        let mut per_state: Vec<f64> = (0..rounds)
            .map(|_| {
                let t0 = Instant::now();
                black_box(call());
                t0.elapsed().as_nanos() as f64 / STATES as f64
            })
            .collect();
        per_state.sort_by(|a, b| a.total_cmp(b));
        Some(per_state[per_state.len() / 2])
    };
    vec![
        (
            "M_batch",
            batch(&mut || d.mass_matrix_batch(&q, &mut m).is_ok()),
        ),
        (
            "h_batch",
            batch(&mut || d.nonlinear_effects_batch(&q, &qd, &mut v).is_ok()),
        ),
        (
            "g_batch",
            batch(&mut || d.gravity_torque_batch(&q, &mut v).is_ok()),
        ),
        (
            "rnea_batch",
            batch(&mut || d.inverse_dynamics_batch(&q, &qd, &qdd, &mut v).is_ok()),
        ),
        (
            "aba_batch",
            batch(&mut || d.forward_dynamics_batch(&q, &qd, &qdd, &mut v).is_ok()),
        ),
        (
            "path_coefficients_batch",
            batch(&mut || {
                d.path_coefficients_batch(&q, &qd, &qdd, &mut v, &mut b, &mut c)
                    .is_ok()
            }),
        ),
    ]
}

pub fn run(args: &BenchArgs) -> Result<(), String> {
    let (name, model, mut generated): (String, _, Option<Box<dyn Dynamics + Send>>) =
        match (&args.robot, &args.urdf) {
            (_, Some(urdf)) => {
                let m = crate::load_model(urdf, args.floating_base)?;
                (m.name.clone(), m, None)
            }
            (robot, None) => {
                let name = robot.as_deref().unwrap_or("panda");
                let r = gendyn_robots::by_name(name).ok_or_else(|| {
                    let names: Vec<&str> = gendyn_robots::ALL.iter().map(|r| r.name).collect();
                    format!(
                        "--robot: unknown robot `{name}` (shipped: {})",
                        names.join(", ")
                    )
                })?;
                (
                    r.name.to_string(),
                    r.model().map_err(|e| e.to_string())?,
                    Some((r.generated)()),
                )
            }
        };
    let rounds = args.rounds as usize;
    let n = model.nv();
    let mut rng = gendyn_core::random::SplitMix64::new(7);
    // One-coordinate robots keep their historical states (entries in ±2); others sample
    // the configuration space (unit quaternions).
    let q = if model.is_one_coordinate_per_joint() {
        (0..STATES).map(|_| rng.vector(n, 2.0)).collect()
    } else {
        (0..STATES)
            .map(|_| gendyn_core::configuration::random_configuration(&model, &mut rng))
            .collect()
    };
    let mut gen_vec = |a: f64| -> Vec<Vec<f64>> { (0..STATES).map(|_| rng.vector(n, a)).collect() };
    let states = States {
        q,
        qd: gen_vec(1.0),
        qdd: gen_vec(2.0),
    };
    let mut generic = ModelDynamics::new(model);
    let generic_t = time_all(&mut generic, &states, rounds);
    let generated_t = generated
        .as_mut()
        .map(|g| time_all(g.as_mut(), &states, rounds));
    let rows: Vec<Row> = generic_t
        .iter()
        .enumerate()
        .map(|(i, (k, t))| (*k, generated_t.as_ref().and_then(|g| g[i].1), *t))
        .collect();
    if args.json {
        let kernels: serde_json::Map<String, serde_json::Value> = rows
            .iter()
            .map(|(k, g, c)| (k.to_string(), json!({"generated_ns": g, "generic_ns": c})))
            .collect();
        let out = json!({"robot": name, "nq": generic.model().nq(), "nv": n, "states": STATES, "rounds": args.rounds, "kernels": kernels});
        println!(
            "{}",
            serde_json::to_string_pretty(&out).map_err(|e| e.to_string())?
        );
        return Ok(());
    }
    println!("robot \"{name}\" ({n} coordinates): median ns per call over {} rounds of {STATES} random states", args.rounds);
    println!(
        "(through the slice-based Dynamics trait, input checks included; a `_batch` row is one"
    );
    println!("call for all {STATES} states, per state)\n");
    println!(
        "{:<22} {:>14} {:>12} {:>8}",
        "kernel", "generated ns", "generic ns", "ratio"
    );
    let cell = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.0}"));
    for (k, g, c) in &rows {
        let ratio = match (g, c) {
            (Some(g), Some(c)) => format!("{:.2}", g / c),
            _ => "-".into(),
        };
        println!("{k:<22} {:>14} {:>12} {:>8}", cell(*g), cell(*c), ratio);
    }
    Ok(())
}
