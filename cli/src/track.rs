//! `gendyn track`: simulate the exact tracking law (docs/theory.md §3) on a robot and a
//! constraint set, and report residuals, peak torques and the cost of a control step.

use crate::constraint::parse_params;
use crate::eval::parse_vector;
use gendyn_codegen::{ConstraintSet, Interpreted};
use gendyn_control::simulate::{simulate, ControlMode, Plant, SimOptions, Trajectory};
use gendyn_control::tracking::{
    consistent_state, Baumgarte, Posture, Tracker, TrackerOptions, TrackingOptions,
};
use gendyn_core::{Constraint, ConstraintBuffers, ConstraintState, ModelDynamics};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `gendyn track`.
#[derive(clap::Args)]
pub struct TrackArgs {
    /// A shipped robot (default panda; generated kernels).
    #[arg(long, conflicts_with = "urdf")]
    pub(crate) robot: Option<String>,
    /// Or a URDF file (generic model + interpreted constraint).
    #[arg(long)]
    pub(crate) urdf: Option<PathBuf>,
    /// A shipped constraint set of the robot (default: its first, e.g. `circle` on panda),
    /// or on a floating-base robot a contact scenario (`--robot solo12 --constraint
    /// stand_sway`: the base sways while the four feet stand).
    #[arg(long, conflicts_with = "expr")]
    pub(crate) constraint: Option<String>,
    /// Or a constraint expression (interpreted).
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) expr: Option<String>,
    /// Parameters `name=value`, comma-separated. Shipped sets have defaults that start on
    /// the constraints: the circle radius 0.1 m, one revolution in 5 s, centred 0.1 m behind
    /// the hand; the four-bar's ground pivot at the tip; the UR5 table at the tool height.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub(crate) param: Vec<String>,
    /// Start coordinates (default: the Panda's ready pose, the UR5 tool pointing down, else
    /// the middle of the limits);
    /// projected onto the constraints before the run.
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) q0: Option<String>,
    /// Duration (s).
    #[arg(long, default_value_t = 10.0)]
    pub(crate) duration: f64,
    /// Continuous mode: the RK4 step rate (Hz). With --sampled: the control rate, the
    /// integrator runs 10× faster.
    #[arg(long, default_value_t = 1000.0)]
    pub(crate) rate: f64,
    /// Sample the controller with a zero-order hold (a real control loop).
    #[arg(long)]
    pub(crate) sampled: bool,
    /// Baumgarte gains `α,β` (default: off in continuous mode, rate/50 with --sampled).
    #[arg(long, value_delimiter = ',')]
    pub(crate) baumgarte: Option<Vec<f64>>,
    /// Posture the secondary objective pulls towards (default: the start posture). A
    /// different one changes the joint motion, not the tracked rows.
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) rest: Option<String>,
    /// Start velocities (default zero), projected onto the constraints.
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) qd0: Option<String>,
    /// No actuation: the constraints are physical (a closed chain, a contact) and the run is
    /// the explicit constrained motion of docs/theory.md §4, with joint friction `--friction`
    /// as the non-ideal force; reports the energy balance. The torques shown are the
    /// constraint forces.
    #[arg(long)]
    pub(crate) passive: bool,
    /// Non-ideal joint friction coefficient for --passive (N·m·s/rad): `F_ni = −c q̇`.
    #[arg(long, default_value_t = 0.0)]
    pub(crate) friction: f64,
    /// No posture objective (z = 0, τ₀ = 0: the null space is free).
    #[arg(long)]
    pub(crate) no_posture: bool,
    /// Write an SVG plot of the residual and the torques.
    #[arg(long)]
    pub(crate) plot: Option<PathBuf>,
    /// Write the logged run as CSV (t, q…, τ…, residual).
    #[arg(long)]
    pub(crate) csv: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub(crate) json: bool,
}

/// The result of a tracking run.
pub struct TrackReport {
    /// Logged run.
    pub trajectory: Trajectory,
    /// ‖Φ‖₂ per logged sample (holonomic rows; ‖Ψ‖ for a purely nonholonomic set).
    pub residual: Vec<f64>,
    /// max |τᵢ| per joint (commanded, before the plant's clamp).
    pub peak_torque: Vec<f64>,
    /// max over the run and joints of |τᵢ| / effortᵢ.
    pub torque_limit_ratio: f64,
    /// Median wall time of one control step (ns).
    pub control_step_ns_median: f64,
    /// Integrator steps.
    pub steps: usize,
    /// Joint names.
    pub joints: Vec<String>,
    /// With --passive: `(E(0), E(T), ∫ q̇ᵀ F_ni dt)` (kinetic + potential energy, J).
    pub energy: Option<(f64, f64, f64)>,
}

fn check_args(args: &TrackArgs) -> Result<(), String> {
    if !(args.duration > 0.0 && args.duration <= 600.0) {
        return Err(format!(
            "--duration must be in (0, 600] s, got {}",
            args.duration
        ));
    }
    if !(args.rate >= 10.0 && args.rate <= 1e6) {
        return Err(format!("--rate must be in [10, 1e6] Hz, got {}", args.rate));
    }
    if !(args.friction >= 0.0 && args.friction.is_finite()) {
        return Err(format!(
            "--friction must be a non-negative number, got {}",
            args.friction
        ));
    }
    Ok(())
}

/// The tracked set: a shipped one (generated kernels when the robot is shipped and the set
/// is its own, so `M`, `h` may come from the fused kernel) or `--expr` (interpreted).
/// Returns the set, its evaluator, and whether the evaluator is generated.
fn select_constraint(
    args: &TrackArgs,
    robot: Option<&gendyn_robots::ShippedRobot>,
    model: &gendyn_core::Model,
) -> Result<(ConstraintSet, Box<dyn Constraint>, bool), String> {
    let (set_name, text) = match (&args.constraint, &args.expr) {
        (_, Some(expr)) => ("expr".to_string(), expr.clone()),
        (name, None) => crate::constraint::shipped_set(
            robot.map(|r| r.name).unwrap_or_default(),
            name.as_deref(),
            model,
            "--constraint",
        )?,
    };
    let set = ConstraintSet::from_text(model, &set_name, &text)?;
    if !set.references.is_empty() {
        return Err(format!(
            "constraint `{set_name}` uses reference signals ({}); `gendyn track` has no signal source — use the library",
            set.references.join(", ")
        ));
    }
    let generated = robot
        .and_then(|r| gendyn_robots::generated_constraint(r.name, &set_name))
        .filter(|_| args.expr.is_none());
    let fused = generated.is_some();
    let constraint: Box<dyn Constraint> = match generated {
        Some(c) => c,
        None => Box::new(Interpreted::new(&set)),
    };
    Ok((set, constraint, fused))
}

impl TrackArgs {
    /// `--baumgarte α,β` (default: off in continuous mode, rate/50 with --sampled).
    pub(crate) fn baumgarte_gains(&self) -> Result<Baumgarte, String> {
        match &self.baumgarte {
            Some(g) if g.len() == 2 && g.iter().all(|x| x.is_finite() && *x >= 0.0) => {
                Ok(Baumgarte {
                    alpha: g[0],
                    beta: g[1],
                    gamma: g[0],
                })
            }
            Some(_) => Err("--baumgarte takes two non-negative gains `α,β`".into()),
            None if self.sampled => Ok(Baumgarte::for_sample_rate(self.rate)),
            None => Ok(Baumgarte::OFF),
        }
    }

    /// The options a contact scenario does not take (it brings its own start, task and
    /// contacts), named if given; and the duration and rate checks.
    pub(crate) fn reject_for_contacts(&self) -> Result<(), String> {
        check_args(self)?;
        let given: Vec<&str> = [
            ("--expr", self.expr.is_some()),
            ("--param", !self.param.is_empty()),
            ("--q0", self.q0.is_some()),
            ("--qd0", self.qd0.is_some()),
            ("--rest", self.rest.is_some()),
            ("--passive", self.passive),
            ("--no-posture", self.no_posture),
            ("--csv", self.csv.is_some()),
        ]
        .into_iter()
        .filter_map(|(name, on)| on.then_some(name))
        .collect();
        if given.is_empty() {
            Ok(())
        } else {
            Err(format!(
                "{} not used by a contact scenario (it brings its own start, task and contacts)",
                given.join(", ")
            ))
        }
    }
}

/// Baumgarte gains and posture from the arguments (`rest` defaults to the start `q0`).
fn tracker_options(
    args: &TrackArgs,
    q0: &[f64],
    joints: &[&str],
    fused: bool,
) -> Result<TrackerOptions, String> {
    let baumgarte = args.baumgarte_gains()?;
    let posture = if args.no_posture {
        None
    } else {
        let rest = match &args.rest {
            Some(text) => parse_vector("rest", Some(text), q0.len(), joints)?,
            None => q0.to_vec(),
        };
        Some(Posture::pd(rest))
    };
    Ok(TrackerOptions {
        baumgarte,
        compensate_null_space: posture.is_some(),
        posture,
        fused_kernels: fused,
        ..TrackerOptions::default()
    })
}

/// Continuous: RK4 at `--rate`, every step logged. Sampled: the controller at `--rate`
/// under a zero-order hold, the integrator 10× faster, every sample logged.
fn sim_options(args: &TrackArgs) -> SimOptions {
    if args.sampled {
        SimOptions {
            dt: 1.0 / (10.0 * args.rate),
            duration: args.duration,
            mode: ControlMode::Sampled {
                period: 1.0 / args.rate,
            },
            log_every: 10,
        }
    } else {
        SimOptions {
            dt: 1.0 / args.rate,
            duration: args.duration,
            mode: ControlMode::Continuous,
            log_every: 1,
        }
    }
}

/// `‖Φ‖₂` at every logged sample (`‖Ψ‖₂` for a purely nonholonomic set).
fn residuals(
    constraint: &mut dyn Constraint,
    trajectory: &Trajectory,
    params: &[f64],
) -> Result<Vec<f64>, String> {
    let mut out = ConstraintBuffers::new(constraint);
    (0..trajectory.len())
        .map(|k| {
            let s = ConstraintState::new(
                trajectory.motion.q(k),
                trajectory.motion.qd(k),
                trajectory.times()[k],
                params,
            );
            constraint
                .evaluate(&s, &mut out.terms())
                .map_err(|e| e.to_string())?;
            let v = if out.phi.is_empty() {
                &out.psi
            } else {
                &out.phi
            };
            Ok(v.iter().map(|x| x * x).sum::<f64>().sqrt())
        })
        .collect()
}

/// `max |τᵢ|` per joint and `max |τᵢ| / effortᵢ` over the run (joints with a limit).
fn peak_torques(trajectory: &Trajectory, effort: &[f64]) -> (Vec<f64>, f64) {
    let mut peak = vec![0.0f64; effort.len()];
    let mut ratio = 0.0f64;
    for k in 0..trajectory.len() {
        let tau = trajectory.tau(k);
        for (i, (p, e)) in peak.iter_mut().zip(effort).enumerate() {
            *p = p.max(tau[i].abs());
            if *e > 0.0 && e.is_finite() {
                ratio = ratio.max(tau[i].abs() / e);
            }
        }
    }
    (peak, ratio)
}

/// `(E(0), E(T), ∫ q̇ᵀ F_ni dt)` with `E = T + V` and `F_ni = −c q̇`, the work by the
/// trapezoid rule on the logged steps.
fn energy_balance(
    model: &gendyn_core::Model,
    trajectory: &Trajectory,
    friction: f64,
) -> Result<(f64, f64, f64), String> {
    let e = |e: gendyn_core::DynamicsError| e.to_string();
    let mut generic = ModelDynamics::new(model.clone());
    let mut energy_at = |k: usize| -> Result<f64, String> {
        let (q, qd) = (trajectory.motion.q(k), trajectory.motion.qd(k));
        Ok(generic.kinetic_energy(q, qd).map_err(e)? + generic.potential_energy(q).map_err(e)?)
    };
    let last = trajectory.len() - 1;
    let (e0, e1) = (energy_at(0)?, energy_at(last)?);
    let power = |k: usize| -> f64 {
        -friction * trajectory.motion.qd(k).iter().map(|v| v * v).sum::<f64>()
    };
    let work: f64 = (0..last)
        .map(|k| {
            0.5 * (trajectory.times()[k + 1] - trajectory.times()[k]) * (power(k) + power(k + 1))
        })
        .sum();
    Ok((e0, e1, work))
}

/// Run the simulation described by `args`.
pub fn run_tracking(args: &TrackArgs) -> Result<TrackReport, String> {
    let e = |e: gendyn_core::DynamicsError| e.to_string();
    check_args(args)?;
    // Robot (controller model and plant) and constraint.
    let (robot_name, model) = crate::select_robot(args.robot.as_deref(), args.urdf.as_deref())?;
    let n = model.nv();
    let joints: Vec<String> = model.joint_names().iter().map(|s| s.to_string()).collect();
    let joint_refs: Vec<&str> = joints.iter().map(String::as_str).collect();
    let new_dynamics = || crate::robot_dynamics(robot_name, &model);
    let (mut controller_model, mut plant_model) = (new_dynamics(), new_dynamics());
    let (set, mut constraint, fused) = select_constraint(args, robot_name, &model)?;
    // The start: given or the robot's default, with the set's default parameters there,
    // projected onto the constraints.
    let mut q0 = match &args.q0 {
        Some(text) => parse_vector("q0", Some(text), n, &joint_refs)?,
        None => gendyn_robots::defaults::start_pose(robot_name.map(|r| r.name), &model),
    };
    let defaults = match robot_name {
        Some(r) if args.expr.is_none() => {
            gendyn_robots::defaults::constraint_parameters(r.name, &set.name, &q0, &model)
                .map_err(e)?
        }
        _ => None,
    };
    let params = parse_params(&set.parameters, &args.param, defaults)?;
    let mut qd0 = parse_vector("qd0", args.qd0.as_deref(), n, &joint_refs)?;
    consistent_state(
        constraint.as_mut(),
        &ConstraintState::new(&[], &[], 0.0, &params),
        &mut q0,
        &mut qd0,
        1e-12,
        50,
    )
    .map_err(|err| format!("cannot start on the constraints: {err}"))?;
    // Controller: the tracker, or with --passive the constraint force of docs/theory.md §4
    // (the law with P = M, τ₀ = F_ni = −c q̇).
    let options = tracker_options(args, &q0, &joint_refs, fused)?;
    let mut tracker =
        Tracker::new(controller_model.as_ref(), constraint.as_ref(), options).map_err(e)?;
    let mut law = gendyn_control::tracking::TrackingLaw::new(
        n,
        constraint.rows(),
        TrackingOptions::default(),
    )
    .map_err(e)?;
    let (mut mm, mut hh, mut f) = (vec![0.0; n * n], vec![0.0; n], vec![0.0; n]);
    let mut terms = ConstraintBuffers::new(constraint.as_ref());
    let (friction, passive) = (args.friction, args.passive);
    let mut step_ns: Vec<f64> = Vec::new();
    let mut control = |t: f64, q: &[f64], qd: &[f64], tau: &mut [f64]| {
        let s = ConstraintState::new(q, qd, t, &params);
        let start = Instant::now();
        if passive {
            constraint.evaluate(&s, &mut terms.terms())?;
            controller_model.mass_matrix_and_nonlinear_effects(q, qd, &mut mm, &mut hh)?;
            for i in 0..n {
                f[i] = -friction * qd[i];
            }
            law.control(&mm, &hh, None, &terms.a, &terms.b, None, Some(&f), tau)?;
        } else {
            tau.copy_from_slice(tracker.control(
                controller_model.as_mut(),
                constraint.as_mut(),
                &s,
            )?);
        }
        step_ns.push(start.elapsed().as_nanos() as f64);
        Ok(())
    };
    let sim = sim_options(args);
    let mut plant = Plant::new(plant_model.as_mut());
    // Constraint forces are not actuator torques: no clamp in a passive run.
    plant.clamp_torque = !args.passive;
    let trajectory = simulate(&mut plant, &mut control, &q0, &qd0, &sim).map_err(e)?;
    let steps = (args.duration / sim.dt).round() as usize;
    let residual = residuals(constraint.as_mut(), &trajectory, &params)?;
    let effort: Vec<f64> = (0..n)
        .map(|i| controller_model.joint_limits(i).effort)
        .collect();
    let (peak_torque, mut ratio) = peak_torques(&trajectory, &effort);
    step_ns.sort_by(|a, b| a.total_cmp(b));
    let control_step_ns_median = step_ns.get(step_ns.len() / 2).copied().unwrap_or(0.0);
    let energy = if args.passive {
        ratio = 0.0;
        Some(energy_balance(&model, &trajectory, args.friction)?)
    } else {
        None
    };
    Ok(TrackReport {
        trajectory,
        residual,
        peak_torque,
        torque_limit_ratio: ratio,
        control_step_ns_median,
        steps,
        joints,
        energy,
    })
}

fn write_csv(path: &PathBuf, r: &TrackReport) -> Result<(), String> {
    let mut s = String::from("t");
    for j in &r.joints {
        s.push_str(&format!(",q_{j}"));
    }
    for j in &r.joints {
        s.push_str(&format!(",tau_{j}"));
    }
    s.push_str(",residual\n");
    for k in 0..r.trajectory.len() {
        s.push_str(&format!("{}", r.trajectory.times()[k]));
        for x in r.trajectory.motion.q(k).iter().chain(r.trajectory.tau(k)) {
            s.push_str(&format!(",{x}"));
        }
        s.push_str(&format!(",{}\n", r.residual[k]));
    }
    std::fs::write(path, s).map_err(|e| format!("{}: cannot write: {e}", path.display()))
}

/// Plot the residual (log scale) and the torques over time as SVG.
pub fn write_plot(path: &std::path::Path, r: &TrackReport, title: &str) -> Result<(), String> {
    use crate::plot::{palette, Axis, Panel, Series, BLUE};
    let tr = &r.trajectory;
    let t_end = tr.times().last().copied().unwrap_or(1.0).max(1e-9);
    let floor = 1e-16f64;
    let rmax = r.residual.iter().fold(floor * 10.0, |a, b| a.max(*b)) * 10.0;
    let residual = tr
        .times()
        .iter()
        .zip(&r.residual)
        .map(|(t, v)| (*t, v.max(floor)))
        .collect();
    // The torques' range, with headroom above for the legend (it covers no curve).
    let (lo, hi) = (0..tr.len())
        .flat_map(|k| tr.tau(k).iter().copied())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        });
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (-1.0, 1.0) };
    let span = (hi - lo).max(1e-3 * hi.abs().max(lo.abs())).max(1e-9);
    let torque_axis = Axis::Linear(lo - 0.05 * span, hi + 1.1 * span);
    let torques = (0..r.joints.len())
        .map(|j| {
            let points = (0..tr.len())
                .map(|k| (tr.times()[k], tr.tau(k)[j]))
                .collect();
            Series::line(Some(r.joints[j].clone()), points, palette(j))
        })
        .collect();
    crate::plot::write_svg(
        path,
        900,
        &[
            Panel {
                title: format!("{title}: residual ‖Φ‖ (m)"),
                height: 330,
                x: (0.0, t_end),
                x_label: "t (s)",
                y: Axis::Log(floor, rmax),
                y_label: None,
                series: vec![Series::line(None, residual, BLUE)],
                legend: false,
            },
            Panel {
                title: "commanded torques (N·m)".into(),
                height: 370,
                x: (0.0, t_end),
                x_label: "t (s)",
                y: torque_axis,
                y_label: None,
                series: torques,
                legend: true,
            },
        ],
    )
}

pub fn run(args: &TrackArgs) -> Result<(), String> {
    if crate::contact::is_contact_run(args) {
        return crate::contact::run(args);
    }
    let r = run_tracking(args)?;
    let max_residual = r.residual.iter().fold(0.0f64, |a, b| a.max(*b));
    let rms_residual =
        (r.residual.iter().map(|x| x * x).sum::<f64>() / r.residual.len().max(1) as f64).sqrt();
    if let Some(path) = &args.csv {
        write_csv(path, &r)?;
    }
    if let Some(path) = &args.plot {
        write_plot(path, &r, "gendyn track")?;
    }
    if args.json {
        let mut j = json!({
            "max_residual": max_residual, "rms_residual": rms_residual,
            "peak_torque": r.peak_torque, "torque_limit_ratio": r.torque_limit_ratio,
            "steps": r.steps, "control_step_ns_median": r.control_step_ns_median,
        });
        if let Some((e0, e1, work)) = r.energy {
            j["energy_change"] = json!(e1 - e0);
            j["friction_work"] = json!(work);
        }
        println!("{}", serde_json::to_string(&j).map_err(|e| e.to_string())?);
        return Ok(());
    }
    println!(
        "{} s, {} integrator steps ({}), {} control steps",
        args.duration,
        r.steps,
        if args.sampled {
            format!("control sampled at {} Hz, zero-order hold", args.rate)
        } else {
            format!("continuous-time law, RK4 at {} Hz", args.rate)
        },
        r.trajectory.control_calls
    );
    println!("residual ‖Φ‖: max {max_residual:.3e}, RMS {rms_residual:.3e}");
    if let Some((e0, e1, work)) = r.energy {
        println!(
            "passive constrained motion (§5.3): E(0) = {e0:.6} J, E(T) = {e1:.6} J, ΔE = {:.6e} J, friction work = {work:.6e} J (trapezoid on the log)",
            e1 - e0
        );
    }
    let peaks: Vec<String> = r
        .joints
        .iter()
        .zip(&r.peak_torque)
        .map(|(j, t)| format!("{j} {t:.2}"))
        .collect();
    println!("peak |τ| (N·m): {}", peaks.join(", "));
    println!(
        "max |τ|/effort: {:.3}{}",
        r.torque_limit_ratio,
        if r.torque_limit_ratio > 1.0 {
            "  (exceeds the limits; the plant clamps)"
        } else {
            ""
        }
    );
    println!(
        "control step (M, h, A, b, law): median {:.0} ns",
        r.control_step_ns_median
    );
    Ok(())
}
