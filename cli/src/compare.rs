//! `gendyn compare`: four tracking controllers on one Panda plant the controllers do not know
//! exactly — PD with gravity compensation, computed torque, the Moore–Penrose
//! tracking law on joint-reference rows, and the DCAL-like robust law with its predicted
//! bounds.
//!
//! Same reference ([`panda_reference`], or with `--reference topp` the time-optimal motion
//! along a spline through the same waypoints under half the URDF limits), same plant ([`panda_plant`]: a payload at the flange,
//! links 3 % heavier, viscous and Coulomb friction), same nominal bandwidth `ω`, critically
//! damped:
//! - computed torque `τ = M₀(q)(q̈_d + 2ω ė + ω² e) + h₀(q, q̇)` — exactly `ω` on the nominal
//!   model;
//! - tracking: rows `q_i − qd_i(t)` with Baumgarte `α = β = ω` (`Φ̈ + 2ωΦ̇ + ω²Φ = 0`); with
//!   `A = I` the law is computed torque, so the two columns agree (a check);
//! - DCAL: [`DcalGains::critically_damped`] at `ω` for the largest inertia `m₂` (every mode
//!   at least as fast), `λ = 1`, `k_n = 10`, `ρ` from the uncertainty, `ε` given;
//! - PD: the DCAL's linear part, `τ = (K_p + λK_v) e + K_v ė + g₀(q)`.
//!
//! The plant's Coulomb friction is regularised (`tanh(q̇/0.01)`, the same bound) and its
//! torques are not clamped (the analysis assumes no saturation; peak torques are reported).
//! Integration: adaptive Dormand–Prince 5(4), `rtol = 1e-8`, `atol = 1e-10`, steps ≤ 1 ms —
//! the stiff DCAL and PD gains (`K_v/m₁` ≈ 4·10⁴ /s) need steps of ~15 µs, which a fixed
//! 1 ms RK4 step cannot take (docs/theory.md §6).

use gendyn_codegen::{ConstraintSet, Interpreted};
use gendyn_control::dcal::{BoundOptions, DcalAnalysis, DcalBounds, DcalError, DcalGains, DcalLaw};
use gendyn_control::reference::JointReference;
use gendyn_control::simulate::{
    simulate_adaptive, AdaptiveOptions, ControlMode, Plant, Trajectory,
};
use gendyn_control::tracking::{Tracker, TrackingOptions};
use gendyn_core::nalgebra::{SMatrix, SVector};
use gendyn_core::{ConstraintState, Dynamics, DynamicsError, Model, ModelDynamics};
use gendyn_planning::path::{CubicSpline, SplineEnd};
use gendyn_planning::topp::ToppReference;
use gendyn_planning::topp::{solve, ToppLimits, ToppOptions};
use gendyn_robots::robust_example::{
    panda_plant, panda_reference, panda_uncertainty, panda_waypoints,
};
use serde_json::json;
use std::path::PathBuf;

type V7 = SVector<f64, 7>;
type M7 = SMatrix<f64, 7, 7>;
/// A controller on fixed-size vectors: `(t, q, q̇) → τ`.
type JointController<'a> = dyn FnMut(f64, &V7, &V7, &mut V7) -> Result<(), DynamicsError> + 'a;

/// Arguments of `gendyn compare`.
#[derive(clap::Args)]
pub struct CompareArgs {
    /// Payload the controllers do not know (kg, a point mass 5 cm below the flange).
    #[arg(long, default_value_t = 2.0)]
    pub payload: f64,
    /// Duration (s), rounded up to whole 1.25 s reference segments (with `--reference topp`:
    /// the waypoints of that many segments, the run as long as the time-optimal motion).
    #[arg(long, default_value_t = 10.0)]
    pub duration: f64,
    /// Nominal closed-loop bandwidth ω (rad/s), critically damped.
    #[arg(long, default_value_t = 10.0)]
    pub omega: f64,
    /// Boundary layer ε of the DCAL robust term.
    #[arg(long, default_value_t = 1.0)]
    pub epsilon: f64,
    /// Start offset from the reference on every joint (rad).
    #[arg(long, default_value_t = 0.05, allow_hyphen_values = true)]
    pub offset: f64,
    /// The reference: `quintic` (C² segments through waypoints around the ready pose) or
    /// `topp` (the time-optimal motion along a spline through the same waypoints, under half
    /// the URDF's torque and velocity limits).
    #[arg(long, default_value = "quintic")]
    pub reference: String,
    /// The plant is the nominal model exactly (no payload, mass change or friction).
    #[arg(long)]
    pub exact: bool,
    /// Write an SVG of the error norms over time with the predicted DCAL bound.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// The share of the URDF's torque and velocity limits the time-optimal reference may use
/// (the rest is the controllers' margin).
pub const TOPP_FRACTION: f64 = 0.5;

/// One controller's run.
pub struct ControllerRun {
    /// `pd`, `computed_torque`, `tracking` or `dcal`.
    pub name: &'static str,
    /// Logged times.
    pub t: Vec<f64>,
    /// `‖e(t)‖₂` (rad) at the logged times.
    pub error: Vec<f64>,
    /// Time-weighted RMS of `‖e‖`.
    pub rms_error: f64,
    /// Largest `‖e‖`.
    pub max_error: f64,
    /// Largest `‖e‖` over the last half of the run.
    pub ultimate_error: f64,
    /// Largest `|τᵢ|` (N·m).
    pub peak_torque: f64,
    /// Accepted integrator steps.
    pub steps: usize,
}

/// The DCAL-specific results.
pub struct DcalReport {
    /// `V(t) ≤ V(0)e^{−(λ₃/λ₂)t} + (λ₂ε/λ₃)(1 − e^{…})` at every logged step.
    pub v_bound_held: bool,
    /// `‖e(t)‖ ≤ √(2 V_bound(t) / k_p,min)` at every logged step.
    pub error_bound_held: bool,
    /// The time from which `‖e‖` stays inside the asymptotic error bound (`None`: it never
    /// settled there).
    pub entered_at: Option<f64>,
    /// `max V(t) / V_bound(t)` over the last half of the run (how much of the bound the
    /// ultimate motion uses).
    pub v_ratio: f64,
    /// The error bound from the level of V along the run.
    pub error_bound: Vec<f64>,
    /// The analysis.
    pub analysis: DcalAnalysis<7>,
    /// `ρ` and the constants.
    pub bounds: DcalBounds,
}

/// Everything `gendyn compare` computed.
pub struct CompareReport {
    /// PD, computed torque, tracking, DCAL.
    pub runs: Vec<ControllerRun>,
    /// The DCAL bounds and their check.
    pub dcal: DcalReport,
    /// Reference duration (s).
    pub duration: f64,
    /// Wall time of the DCAL bounds (`ρ`, the sampled constants) and of the four simulations (s).
    pub wall_time: (f64, f64),
}

fn sample(reference: &dyn JointReference, t: f64) -> (V7, V7, V7) {
    let (mut q, mut qd, mut qdd) = (V7::zeros(), V7::zeros(), V7::zeros());
    reference.sample(t, q.as_mut_slice(), qd.as_mut_slice(), qdd.as_mut_slice());
    (q, qd, qdd)
}

fn summarise(
    name: &'static str,
    run: &Trajectory,
    reference: &dyn JointReference,
) -> ControllerRun {
    let error: Vec<f64> = (0..run.t.len())
        .map(|k| (sample(reference, run.t[k]).0 - V7::from_column_slice(&run.q[k])).norm())
        .collect();
    let t_end = run.t.last().copied().unwrap_or(0.0);
    let mut integral = 0.0;
    for k in 1..run.t.len() {
        integral +=
            0.5 * (run.t[k] - run.t[k - 1]) * (error[k] * error[k] + error[k - 1] * error[k - 1]);
    }
    let ultimate_error = (0..run.t.len())
        .filter(|&k| run.t[k] >= 0.5 * t_end)
        .fold(0.0f64, |a, k| a.max(error[k]));
    ControllerRun {
        name,
        rms_error: (integral / t_end.max(1e-12)).sqrt(),
        max_error: error.iter().fold(0.0f64, |a, b| a.max(*b)),
        ultimate_error,
        peak_torque: run.tau.iter().flatten().fold(0.0f64, |a, b| a.max(b.abs())),
        steps: run.t.len().saturating_sub(1),
        t: run.t.clone(),
        error,
    }
}

/// The joint-reference rows `q("jointᵢ") − reference("qd", i)` for the tracking law.
pub fn joint_reference_rows(model: &Model) -> String {
    let rows: Vec<String> = model
        .joint_names()
        .iter()
        .enumerate()
        .map(|(i, j)| format!("q(\"{j}\") - reference(\"qd\", {i})"))
        .collect();
    format!("[{}]", rows.join(", "))
}

/// Run the comparison.
pub fn run_compare(args: &CompareArgs) -> Result<CompareReport, String> {
    let e = |e: DynamicsError| e.to_string();
    if !(args.duration > 0.0 && args.duration <= 120.0) {
        return Err(format!(
            "--duration must be in (0, 120] s, got {}",
            args.duration
        ));
    }
    if !(args.payload.is_finite() && (0.0..=20.0).contains(&args.payload)) {
        return Err(format!(
            "--payload must be in [0, 20] kg, got {}",
            args.payload
        ));
    }
    if !(args.omega.is_finite() && args.omega > 2.0 && args.omega <= 100.0) {
        return Err(format!(
            "--omega must be in (2, 100] rad/s, got {}",
            args.omega
        ));
    }
    if !(args.epsilon.is_finite() && args.epsilon > 0.0) {
        return Err(format!("--epsilon must be > 0, got {}", args.epsilon));
    }
    if !(args.offset.is_finite() && args.offset.abs() <= 0.5) {
        return Err(format!(
            "--offset must be in [-0.5, 0.5] rad, got {}",
            args.offset
        ));
    }
    let nominal = gendyn_robots::by_name("panda")
        .expect("shipped")
        .model()
        .map_err(|e| e.to_string())?;
    // The reference: quintic segments, or the time-optimal motion along a spline through
    // the same waypoints.
    let quintic = panda_reference(args.duration);
    let (topp_solution, spline, topp_reference);
    let reference: &dyn JointReference = match args.reference.as_str() {
        "quintic" => &quintic,
        "topp" => {
            let (times, waypoints) = panda_waypoints(args.duration);
            spline = CubicSpline::new(&times, &waypoints, SplineEnd::NotAKnot)
                .map_err(|e| e.to_string())?;
            let mut limits =
                ToppLimits::from_robot(&gendyn_robots::Panda).map_err(|e| e.to_string())?;
            for b in [&mut limits.torque, &mut limits.velocity] {
                b.lower
                    .iter_mut()
                    .chain(b.upper.iter_mut())
                    .for_each(|x| *x *= TOPP_FRACTION);
            }
            topp_solution = solve(
                &mut gendyn_robots::Panda,
                &spline,
                &limits,
                &ToppOptions::default(),
            )
            .map_err(|e| format!("time-optimal reference: {e}"))?;
            topp_reference =
                ToppReference::new(&topp_solution, &spline).map_err(|e| e.to_string())?;
            &topp_reference
        }
        other => {
            return Err(format!(
                "--reference must be `quintic` or `topp`, got `{other}`"
            ));
        }
    };
    let duration = reference.duration();
    let (plant_model, uncertainty) = if args.exact {
        (nominal.clone(), gendyn_control::dcal::Uncertainty::none(7))
    } else {
        (
            panda_plant(&nominal, args.payload).map_err(|e| e.to_string())?,
            panda_uncertainty(args.payload),
        )
    };
    // DCAL bounds and gains.
    let start = std::time::Instant::now();
    let bounds = DcalBounds::estimate(&nominal, &uncertainty, reference, &BoundOptions::default())
        .map_err(|e| e.to_string())?;
    let (lambda, kn) = (1.0, 10.0);
    let gains = DcalGains::<7>::critically_damped(
        args.omega,
        bounds.dynamics.m_max,
        lambda,
        kn,
        bounds.robust.rho,
        args.epsilon,
    )
    .map_err(|e| e.to_string())?;
    let analysis = DcalAnalysis::new(&gains, &bounds).map_err(|e| match e {
        DcalError::GainCondition { .. } => format!(
            "{e}: the analysis predicts no bound for this reference at ω = {} rad/s (raise --omega)",
            args.omega
        ),
        e => e.to_string(),
    })?;
    let law = DcalLaw::new(&gendyn_robots::Panda, gains).map_err(|e| e.to_string())?;
    let (mut q0, _, _) = sample(reference, 0.0);
    q0.add_scalar_mut(args.offset);
    let options = AdaptiveOptions {
        duration,
        rtol: 1e-8,
        atol: 1e-10,
        max_step: 1e-3,
        mode: ControlMode::Continuous,
    };
    let exact = args.exact;
    let simulate = |control: &mut JointController<'_>| {
        let mut dynamics = ModelDynamics::new(plant_model.clone());
        // The exact plant is the controllers' model: no friction (the URDF's `<dynamics>`
        // would add some); the mismatched one has `panda_plant`'s.
        let mut plant = if exact {
            Plant::new(&mut dynamics)
        } else {
            Plant::from_model(&mut dynamics)
        };
        plant.clamp_torque = false;
        plant.coulomb_velocity = 0.01;
        let mut f = |t: f64, q: &[f64], qd: &[f64], tau: &mut [f64]| {
            let mut out = V7::zeros();
            control(
                t,
                &V7::from_column_slice(q),
                &V7::from_column_slice(qd),
                &mut out,
            )?;
            tau.copy_from_slice(out.as_slice());
            Ok(())
        };
        simulate_adaptive(&mut plant, &mut f, q0.as_slice(), &[0.0; 7], &options)
    };
    let mut nom = gendyn_robots::Panda;
    let kp_pd = gains.kp + gains.kv * lambda;
    let bounds_time = start.elapsed().as_secs_f64();
    let start = std::time::Instant::now();
    // PD with gravity compensation.
    let pd = simulate(&mut |t, q, qd, tau| {
        let (q_d, qd_d, _) = sample(reference, t);
        nom.gravity_torque(q.as_slice(), tau.as_mut_slice())?;
        *tau += kp_pd * (q_d - q) + gains.kv * (qd_d - qd);
        Ok(())
    })
    .map_err(e)?;
    // Computed torque.
    let w = args.omega;
    let (mut m, mut h) = (M7::zeros(), V7::zeros());
    let ct = simulate(&mut |t, q, qd, tau| {
        let (q_d, qd_d, qdd_d) = sample(reference, t);
        nom.mass_matrix_and_nonlinear_effects(
            q.as_slice(),
            qd.as_slice(),
            m.as_mut_slice(),
            h.as_mut_slice(),
        )?;
        *tau = m * (qdd_d + (qd_d - qd) * (2.0 * w) + (q_d - q) * (w * w)) + h;
        Ok(())
    })
    .map_err(e)?;
    // The Moore–Penrose law on the joint-reference rows.
    let set =
        ConstraintSet::from_text(&nominal, "joint_reference", &joint_reference_rows(&nominal))?;
    let mut rows = Interpreted::new(&set);
    let mut tracker = Tracker::new(&nom, &rows, TrackingOptions::default()).map_err(e)?;
    tracker.posture = None;
    tracker.baumgarte = (w, w, w);
    let tracking = simulate(&mut |t, q, qd, tau| {
        let (q_d, qd_d, qdd_d) = sample(reference, t);
        let s = ConstraintState {
            q: q.as_slice(),
            qd: qd.as_slice(),
            t,
            params: &[],
            reference: q_d.as_slice(),
            reference_d: qd_d.as_slice(),
            reference_dd: qdd_d.as_slice(),
        };
        tau.copy_from_slice(tracker.control(&mut nom, &mut rows, &s)?);
        Ok(())
    })
    .map_err(e)?;
    // DCAL.
    let dcal = simulate(&mut |t, q, qd, tau| {
        let (q_d, qd_d, qdd_d) = sample(reference, t);
        *tau = law.control(&mut nom, q, qd, &q_d, &qd_d, &qdd_d)?.tau;
        Ok(())
    })
    .map_err(e)?;
    let simulation_time = start.elapsed().as_secs_f64();
    // V along the DCAL run, with the plant's M.
    let mut plant_dynamics = ModelDynamics::new(plant_model.clone());
    let mut v = Vec::with_capacity(dcal.t.len());
    for k in 0..dcal.t.len() {
        let (q_d, qd_d, _) = sample(reference, dcal.t[k]);
        let e_k = q_d - V7::from_column_slice(&dcal.q[k]);
        let r_k = qd_d - V7::from_column_slice(&dcal.qd[k]) + e_k * lambda;
        plant_dynamics
            .mass_matrix(&dcal.q[k], m.as_mut_slice())
            .map_err(e)?;
        v.push(analysis.lyapunov(&m, &e_k, &r_k));
    }
    let v0 = v[0];
    let mut v_ratio = 0.0f64;
    let mut held = true;
    for (&v_k, &t) in v.iter().zip(&dcal.t) {
        let bound = analysis.v_bound(t, v0);
        held &= v_k <= bound * (1.0 + 1e-9) + 1e-15;
        if t >= 0.5 * duration && bound > 0.0 {
            v_ratio = v_ratio.max(v_k / bound);
        }
    }
    let error_bound: Vec<f64> = dcal
        .t
        .iter()
        .map(|&t| analysis.error_bound(t, v0))
        .collect();
    let dcal_run = summarise("dcal", &dcal, reference);
    // When ‖e‖ entered the asymptotic error bound for good (the first logged time after
    // which it never leaves), if it did.
    let ultimate = analysis.ultimate_error_bound();
    let entered_at = match dcal_run.error.iter().rposition(|e| *e > ultimate) {
        None => Some(0.0),
        Some(k) if k + 1 < dcal_run.t.len() => Some(dcal_run.t[k + 1]),
        Some(_) => None,
    };
    let error_bound_held = dcal_run
        .error
        .iter()
        .zip(&error_bound)
        .all(|(e, b)| *e <= b * (1.0 + 1e-9) + 1e-15);
    Ok(CompareReport {
        runs: vec![
            summarise("pd", &pd, reference),
            summarise("computed_torque", &ct, reference),
            summarise("tracking", &tracking, reference),
            dcal_run,
        ],
        dcal: DcalReport {
            v_bound_held: held,
            error_bound_held,
            entered_at,
            v_ratio,
            error_bound,
            analysis,
            bounds,
        },
        duration,
        wall_time: (bounds_time, simulation_time),
    })
}

/// Plot `‖e‖` of every controller (log scale) with the DCAL bounds.
pub fn write_plot(path: &PathBuf, r: &CompareReport) -> Result<(), String> {
    use plotters::prelude::*;
    let fail = |e: &dyn std::fmt::Display| format!("{}: cannot plot: {e}", path.display());
    let root = SVGBackend::new(path, (900, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    // From a third of the smallest error seen (at least 1e-12) to 3× the largest bound.
    let floor = r
        .runs
        .iter()
        .flat_map(|c| c.error.iter())
        .filter(|e| **e > 0.0)
        .fold(f64::INFINITY, |a, b| a.min(*b))
        .max(1e-12)
        / 3.0;
    let x_bound = r.dcal.analysis.ultimate_state_bound();
    let top = r
        .runs
        .iter()
        .flat_map(|c| c.error.iter())
        .chain(r.dcal.error_bound.iter())
        .fold(floor, |a, b| a.max(*b))
        .max(x_bound)
        * 3.0;
    let mut c = ChartBuilder::on(&root)
        .caption("gendyn compare: ‖q_d − q‖ (rad)", ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..r.duration, (floor..top).log_scale())
        .map_err(|e| fail(&e))?;
    c.configure_mesh()
        .x_desc("t (s)")
        .y_label_formatter(&|y| format!("{y:.0e}"))
        .draw()
        .map_err(|e| fail(&e))?;
    let colours = [BLUE, GREEN, MAGENTA, RED];
    for (run, colour) in r.runs.iter().zip(colours) {
        let every = (run.t.len() / 3000).max(1);
        c.draw_series(LineSeries::new(
            run.t
                .iter()
                .zip(&run.error)
                .step_by(every)
                .map(|(t, e)| (*t, e.max(floor))),
            colour,
        ))
        .map_err(|e| fail(&e))?
        .label(run.name)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
    }
    let dcal = &r.runs[3];
    let every = (dcal.t.len() / 3000).max(1);
    let dashed = RED.mix(0.6);
    c.draw_series(DashedLineSeries::new(
        dcal.t
            .iter()
            .zip(&r.dcal.error_bound)
            .step_by(every)
            .map(|(t, b)| (*t, b.max(floor))),
        6,
        4,
        dashed.stroke_width(2),
    ))
    .map_err(|e| fail(&e))?
    .label("dcal bound on ‖e‖ from V(t)")
    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], dashed));
    let grey = BLACK.mix(0.5);
    c.draw_series(DashedLineSeries::new(
        [(0.0, x_bound), (r.duration, x_bound)],
        3,
        3,
        grey.stroke_width(1),
    ))
    .map_err(|e| fail(&e))?
    .label("dcal asymptotic bound on ‖x‖")
    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], grey));
    c.configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(|e| fail(&e))?;
    root.present().map_err(|e| fail(&e))
}

/// `gendyn compare`.
pub fn run(args: &CompareArgs) -> Result<(), String> {
    let r = run_compare(args)?;
    if let Some(path) = &args.plot {
        write_plot(path, &r)?;
    }
    let d = &r.dcal;
    if args.json {
        let mut out = serde_json::Map::new();
        for c in &r.runs {
            out.insert(
                c.name.into(),
                json!({
                    "rms_error": c.rms_error, "max_error": c.max_error,
                    "ultimate_error": c.ultimate_error, "peak_torque": c.peak_torque,
                    "steps": c.steps,
                }),
            );
        }
        let a = &d.analysis;
        let extra = json!({
            "predicted_bound": d.analysis.ultimate_state_bound(),
            "predicted_error_bound": d.analysis.ultimate_error_bound(),
            "v_bound_held": d.v_bound_held, "v_ratio_max": d.v_ratio,
            "error_bound_held": d.error_bound_held,
            "bounds_seconds": r.wall_time.0, "simulation_seconds": r.wall_time.1,
            "entered_bound_at": d.entered_at,
            "rho": d.bounds.robust.rho, "epsilon": a.gains.eps,
            "lambda1": a.lambda1, "lambda2": a.lambda2, "lambda3": a.lambda3,
            "zeta": [a.zeta.z1, a.zeta.z2, a.zeta.z3, a.zeta.z4],
        });
        if let (Some(obj), Some(extra)) = (
            out.get_mut("dcal").and_then(|v| v.as_object_mut()),
            extra.as_object(),
        ) {
            obj.extend(extra.clone());
        }
        println!("{}", serde_json::Value::Object(out));
        return Ok(());
    }
    println!(
        "Panda, {:.2} s {} reference, plant: {}; ω = {} rad/s critically damped",
        r.duration,
        if args.reference == "topp" {
            "time-optimal (half the URDF limits)"
        } else {
            "quintic"
        },
        if args.exact {
            "the nominal model (exact)".to_string()
        } else {
            format!(
                "+{} kg unknown payload at the flange, links +3 %, friction 0.1 N·m·s/rad + 0.3 N·m",
                args.payload
            )
        },
        args.omega
    );
    println!(
        "{:<16} {:>11} {:>11} {:>14} {:>12} {:>8}",
        "controller", "RMS ‖e‖", "max ‖e‖", "ultimate ‖e‖", "peak |τ|", "steps"
    );
    for c in &r.runs {
        println!(
            "{:<16} {:>11.3e} {:>11.3e} {:>14.3e} {:>12.2} {:>8}",
            c.name, c.rms_error, c.max_error, c.ultimate_error, c.peak_torque, c.steps
        );
    }
    let a = &d.analysis;
    println!(
        "dcal: ρ = {:.3} N·m (payload {:.3}, links {:.3}, viscous {:.3}, Coulomb {:.3}), ε = {}, ζ = ({:.1}, {:.1}, {:.1}, {:.1})",
        d.bounds.robust.rho,
        d.bounds.robust.payload,
        d.bounds.robust.link_masses,
        d.bounds.robust.viscous,
        d.bounds.robust.coulomb,
        a.gains.eps,
        a.zeta.z1,
        a.zeta.z2,
        a.zeta.z3,
        a.zeta.z4
    );
    println!(
        "      λ₁ = {:.3e}, λ₂ = {:.3}, λ₃ = {:.3}; ultimate bounds ‖x‖ ≤ {:.3}, ‖e‖ ≤ {:.3e} rad; V(t) under its bound: {} (last half: max V/V_bound = {:.3}); ‖e‖ inside its ultimate bound from t = {}",
        a.lambda1, a.lambda2, a.lambda3, a.ultimate_state_bound(), a.ultimate_error_bound(), d.v_bound_held, d.v_ratio,
        d.entered_at.map_or("never".into(), |t| format!("{t:.3} s"))
    );
    println!(
        "wall time: DCAL bounds {:.2} s, the four simulations {:.2} s",
        r.wall_time.0, r.wall_time.1
    );
    Ok(())
}
