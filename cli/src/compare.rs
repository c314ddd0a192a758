//! `gendyn compare`: four tracking controllers on one plant the controllers do not know
//! exactly — PD with gravity compensation, computed torque, the Moore–Penrose
//! tracking law on joint-reference rows, and the DCAL-like robust law with its predicted
//! bounds — on any shipped robot (default the Panda).
//!
//! Same reference ([`RobustExample::reference`], or with `--reference topp` the time-optimal
//! motion along a spline through the same waypoints under half the URDF limits), same plant
//! ([`RobustExample::plant`]: a payload at the flange, links 3 % heavier, viscous and Coulomb
//! friction), same nominal bandwidth `ω`, critically damped:
//! - computed torque ([`ComputedTorqueLaw`]) `τ = M₀(q)(q̈_d + 2ω ė + ω² e) + h₀(q, q̇)` —
//!   exactly `ω` on the nominal model;
//! - tracking: rows `q_i − qd_i(t)` with Baumgarte `α = β = ω` (`Φ̈ + 2ωΦ̇ + ω²Φ = 0`); with
//!   `A = I` the law is computed torque, so the two columns agree (a check);
//! - DCAL: [`DcalGains::shaped`] (`--gains shaped`, the default): critically damped at `ω`
//!   in the inertia metric `W = mean M₀(q_d)` for the largest inertia `m₂` there, `λ = 1`,
//!   `k_n = 100`, the constants sampled in a tube around the reference that the bound keeps
//!   the motion in; or `--gains isotropic`: [`DcalGains::critically_damped`] in joint
//!   coordinates for the largest inertia, `k_n = 10`, constants over full turns; `ρ` from
//!   the uncertainty, `ε` given (the DCAL module docs, "Shaped gains");
//! - PD ([`PdGravityLaw`]): the DCAL's linear part, `τ = (K_p + λK_v) e + K_v ė + g₀(q)`.
//!
//! With `--rate HZ` every controller runs behind a zero-order hold at that rate while the
//! plant is integrated finely (steps end on the sample times); a loop that diverges (a joint
//! speed past [`DIVERGED_VELOCITY`]) is stopped and reported, not an error. The DCAL run is
//! then checked against the sampled-data bound of [`DcalAnalysis::sampled`] (the DCAL module
//! docs, step 7); a period longer than [`DcalAnalysis::largest_period`] is an error naming it,
//! unless `--unverified-rate` (the continuous-time bounds are then evaluated, not claimed).
//! The plant's Coulomb friction is regularised (`tanh(q̇/0.01)`, the same bound) and its
//! torques are not clamped unless `--saturate` (the analysis assumes no saturation; peak
//! torques are reported). Integration: adaptive Dormand–Prince 5(4), `rtol = 1e-8`,
//! `atol = 1e-10`, steps ≤ 1 ms — the stiff isotropic DCAL and PD gains (`K_v/m₁` ≈ 4·10⁴ /s
//! on the Panda) need steps of ~15 µs, which a fixed 1 ms RK4 step cannot take
//! (docs/theory.md §6).

use gendyn_codegen::{ConstraintSet, Interpreted};
use gendyn_control::baseline::{ComputedTorqueLaw, PdGravityLaw};
use gendyn_control::dcal::{
    inertia_metric, BoundCheck, BoundOptions, DcalAnalysis, DcalBounds, DcalError, DcalGains,
    DcalLaw, SampledBound, Zeta,
};
use gendyn_control::reference::JointReference;
use gendyn_control::simulate::{
    simulate_adaptive, AdaptiveOptions, ControlMode, Plant, Trajectory,
};
use gendyn_control::tracking::{Baumgarte, Tracker, TrackerOptions};
use gendyn_core::nalgebra::{DMatrix, SMatrix, SVector};
use gendyn_core::{ConstraintState, Dynamics, DynamicsError, Model, ModelDynamics};
use gendyn_planning::path::{CubicSpline, SplineEnd};
use gendyn_planning::topp::ToppReference;
use gendyn_planning::topp::{solve, ToppLimits, ToppOptions, ToppSolution};
use gendyn_robots::robust_example::RobustExample;
use serde_json::json;
use std::path::PathBuf;

/// A controller on fixed-size vectors: `(t, q, q̇) → τ`.
type JointController<'a, const N: usize> = dyn FnMut(
        f64,
        &SVector<f64, N>,
        &SVector<f64, N>,
        &mut SVector<f64, N>,
    ) -> Result<(), DynamicsError>
    + 'a;

/// Arguments of `gendyn compare`.
#[derive(clap::Args)]
pub struct CompareArgs {
    /// A shipped robot (default panda).
    #[arg(long)]
    pub robot: Option<String>,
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
    /// The reference: `quintic` (C² segments through waypoints around the start pose) or
    /// `topp` (the time-optimal motion along a spline through the same waypoints, under half
    /// the URDF's torque and velocity limits).
    #[arg(long, default_value = "quintic")]
    pub reference: String,
    /// The plant is the nominal model exactly (no payload, mass change or friction).
    #[arg(long)]
    pub exact: bool,
    /// Clip the commanded torques at the URDF effort limits in the plant (the DCAL analysis
    /// assumes no saturation and is then not claimed to hold).
    #[arg(long)]
    pub saturate: bool,
    /// Run every controller sampled at this rate (Hz) with a zero-order hold, the plant
    /// integrated finely in between (default: the continuous-time laws).
    #[arg(long)]
    pub rate: Option<f64>,
    /// With `--rate`: apply each computed torque this many samples late (a computation or
    /// communication delay; 0–10).
    #[arg(long, default_value_t = 0)]
    pub delay: usize,
    /// With `--rate`: run at a period longer than the largest the DCAL sampled-data analysis
    /// admits (its bounds are then evaluated on the run, not claimed; without this flag such
    /// a rate is an error naming the largest admitted period).
    #[arg(long)]
    pub unverified_rate: bool,
    /// The DCAL (and PD) gains: `shaped` (critically damped at ω for the inertia of each
    /// direction of motion, in the coordinates of the nominal inertia along the reference)
    /// or `isotropic` (the same gain on every joint, critically damped at ω for the largest
    /// inertia).
    #[arg(long, default_value = "shaped")]
    pub gains: String,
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
    /// Largest commanded `|τᵢ|` (N·m).
    pub peak_torque: f64,
    /// Time (s) during which some commanded `|τᵢ|` exceeded its URDF effort limit (with
    /// `--saturate`: the time the plant clipped it).
    pub saturated_time: f64,
    /// Accepted integrator steps.
    pub steps: usize,
    /// When the loop diverged (some joint speed passed [`DIVERGED_VELOCITY`]; the run and
    /// its statistics end there), if it did.
    pub diverged_at: Option<f64>,
}

/// A joint speed (rad/s or m/s) beyond every shipped robot's limits by far: a run that
/// reaches it has diverged and is stopped there.
pub const DIVERGED_VELOCITY: f64 = 100.0;

/// The DCAL-specific results.
pub struct DcalReport {
    /// The run held against the predicted bounds.
    pub check: BoundCheck,
    /// `ρ` and the constants.
    pub bounds: DcalBounds,
    /// `ε`.
    pub epsilon: f64,
    /// `λ₁, λ₂, λ₃` of the analysis.
    pub lambda: [f64; 3],
    /// `ζ₁…ζ₄`.
    pub zeta: Zeta,
    /// The asymptotic bound on `‖[e; r]‖`.
    pub ultimate_state_bound: f64,
    /// The asymptotic bound on `‖e‖`.
    pub ultimate_error_bound: f64,
    /// Whether the analysis' assumptions hold for the run (false with `--saturate`, with
    /// `--delay`, or with `--rate` beyond the largest admitted period: the bounds are still
    /// evaluated, not claimed).
    pub analysis_applies: bool,
    /// The decay rate `c` of the continuous-time V bound.
    pub decay: f64,
    /// The largest sample period the sampled-data bound holds for from this start (`None`:
    /// not even 1 ns).
    pub max_period: Option<f64>,
    /// With `--rate` at an admitted period: the sampled-data bound the run is checked
    /// against (`check` then refers to it).
    pub sampled: Option<SampledBound>,
}

/// Everything `gendyn compare` computed.
pub struct CompareReport {
    /// The robot's name.
    pub robot: &'static str,
    /// PD, computed torque, tracking, DCAL.
    pub runs: Vec<ControllerRun>,
    /// The DCAL bounds and their check.
    pub dcal: DcalReport,
    /// Reference duration (s).
    pub duration: f64,
    /// The controllers' sample rate (Hz; `None`: continuous).
    pub rate: Option<f64>,
    /// Wall time of the DCAL bounds (`ρ`, the sampled constants) and of the four simulations (s).
    pub wall_time: (f64, f64),
}

type State<const N: usize> = (SVector<f64, N>, SVector<f64, N>, SVector<f64, N>);

fn sample<const N: usize>(
    reference: &dyn JointReference,
    t: f64,
) -> Result<State<N>, DynamicsError> {
    let (mut q, mut qd, mut qdd) = (
        SVector::<f64, N>::zeros(),
        SVector::<f64, N>::zeros(),
        SVector::<f64, N>::zeros(),
    );
    reference.sample(t, q.as_mut_slice(), qd.as_mut_slice(), qdd.as_mut_slice())?;
    Ok((q, qd, qdd))
}

/// Time during which some commanded `|τᵢ|` is above `effort[i]`, each logged torque held
/// over the step that follows it.
fn time_beyond_limits(run: &Trajectory, effort: &[f64]) -> f64 {
    let t = run.times();
    (0..t.len().saturating_sub(1))
        .filter(|&k| run.tau(k).iter().zip(effort).any(|(x, e)| x.abs() > *e))
        .fold(0.0, |acc, k| acc + (t[k + 1] - t[k]))
}

fn summarise<const N: usize>(
    name: &'static str,
    run: &Trajectory,
    reference: &dyn JointReference,
    effort: &[f64],
) -> Result<ControllerRun, DynamicsError> {
    let error = (0..run.len())
        .map(|k| {
            let (q_d, _, _) = sample::<N>(reference, run.times()[k])?;
            Ok((q_d - SVector::<f64, N>::from_column_slice(run.motion.q(k))).norm())
        })
        .collect::<Result<Vec<f64>, DynamicsError>>()?;
    let t_end = run.times().last().copied().unwrap_or(0.0);
    let mut integral = 0.0;
    for k in 1..run.len() {
        integral += 0.5
            * (run.times()[k] - run.times()[k - 1])
            * (error[k] * error[k] + error[k - 1] * error[k - 1]);
    }
    let ultimate_error = (0..run.len())
        .filter(|&k| run.times()[k] >= 0.5 * t_end)
        .fold(0.0f64, |a, k| a.max(error[k]));
    Ok(ControllerRun {
        name,
        rms_error: (integral / t_end.max(1e-12)).sqrt(),
        max_error: error.iter().fold(0.0f64, |a, b| a.max(*b)),
        ultimate_error,
        peak_torque: run.torques().iter().fold(0.0f64, |a, b| a.max(b.abs())),
        saturated_time: time_beyond_limits(run, effort),
        steps: run.len().saturating_sub(1),
        diverged_at: run.stopped_at,
        t: run.times().to_vec(),
        error,
    })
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

fn check_args(args: &CompareArgs) -> Result<(), String> {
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
    if let Some(rate) = args.rate {
        if !(rate.is_finite() && (1.0..=1e6).contains(&rate)) {
            return Err(format!(
                "--rate must be a sample rate in [1, 1e6] Hz, got {rate}"
            ));
        }
    }
    if args.unverified_rate && args.rate.is_none() {
        return Err("--unverified-rate needs --rate".into());
    }
    if args.delay > 10 || (args.delay > 0 && args.rate.is_none()) {
        return Err(format!(
            "--delay must be 0–10 samples, with --rate; got {}{}",
            args.delay,
            if args.rate.is_none() {
                " without --rate"
            } else {
                ""
            }
        ));
    }
    if !matches!(args.gains.as_str(), "shaped" | "isotropic") {
        return Err(format!(
            "--gains must be `shaped` or `isotropic`, got `{}`",
            args.gains
        ));
    }
    if !(args.offset.is_finite() && args.offset.abs() <= 0.5) {
        return Err(format!(
            "--offset must be in [-0.5, 0.5] rad, got {}",
            args.offset
        ));
    }
    Ok(())
}

/// Run the comparison on `--robot` (a shipped robot; its size picks the fixed-size laws).
pub fn run_compare(args: &CompareArgs) -> Result<CompareReport, String> {
    check_args(args)?;
    let (robot, _) = crate::select_robot(args.robot.as_deref(), None)?;
    let robot = robot.expect("a shipped robot");
    let example = RobustExample::new(robot).map_err(|e| e.to_string())?;
    match example.nv() {
        2 => compare_on::<2>(robot, &example, args),
        3 => compare_on::<3>(robot, &example, args),
        5 => compare_on::<5>(robot, &example, args),
        6 => compare_on::<6>(robot, &example, args),
        7 => compare_on::<7>(robot, &example, args),
        n => Err(format!(
            "--robot {}: the comparison's fixed-size laws are built for 2, 3, 5, 6 or 7 coordinates, not {n}",
            robot.name
        )),
    }
}

/// The time-optimal motion along a not-a-knot spline through the example's waypoints,
/// under [`TOPP_FRACTION`] of the URDF's torque and velocity limits.
fn time_optimal_reference(
    robot: &gendyn_robots::ShippedRobot,
    example: &RobustExample,
    duration: f64,
) -> Result<(CubicSpline, ToppSolution), String> {
    let (times, waypoints) = example.waypoints(duration);
    let spline =
        CubicSpline::new(&times, &waypoints, SplineEnd::NotAKnot).map_err(|e| e.to_string())?;
    let mut dynamics = (robot.generated)();
    let mut limits = ToppLimits::from_robot(dynamics.as_ref()).map_err(|e| e.to_string())?;
    for b in [&mut limits.torque, &mut limits.velocity] {
        b.lower
            .iter_mut()
            .chain(b.upper.iter_mut())
            .for_each(|x| *x *= TOPP_FRACTION);
    }
    // A uniform grid: refinement would follow the singular points' short bursts of s̈ (the
    // converged optimum has them), and the robust analysis bounds the reference's largest
    // acceleration; a 0.5 % longer duration costs a tracking reference nothing.
    let options = ToppOptions {
        refinement: None,
        ..Default::default()
    };
    let solution = solve(dynamics.as_mut(), &spline, &limits, &options)
        .map_err(|e| format!("time-optimal reference: {e}"))?;
    Ok((spline, solution))
}

/// `λ` of the comparison's DCAL gains.
const DCAL_LAMBDA: f64 = 1.0;
/// `k_n` of the isotropic and of the shaped gains (the shaped analysis' `ζ₄ = λc_b` is
/// larger in the inertia metric, and `b` spends `ζ₄²/(2k_n)` of `k̄_v`).
const DCAL_KN: [f64; 2] = [10.0, 100.0];

/// The DCAL bounds for the uncertainty along the reference, the gains critically damped at
/// `--omega` (shaped: in the inertia metric `W = mean M₀(q_d)`, for the largest inertia in
/// it, the constants sampled in a tube around the reference that the bound from the start
/// state `V(0)` must stay in; isotropic: in joint coordinates for the largest inertia, over
/// full turns), and their analysis. `start` gives the start state's `(e(0), r(0), M(q(0)))`
/// for `V(0)`. An error names the failed gain condition and suggests a higher `--omega`.
fn dcal_design<const N: usize>(
    nominal: &Model,
    uncertainty: &gendyn_control::dcal::Uncertainty,
    reference: &dyn JointReference,
    args: &CompareArgs,
    start: &(SVector<f64, N>, SVector<f64, N>, SMatrix<f64, N, N>),
) -> Result<(DcalBounds, DcalGains<N>, DcalAnalysis<N>), String> {
    let shaped = args.gains == "shaped";
    let metric = if shaped {
        inertia_metric(nominal, reference).map_err(|e| e.to_string())?
    } else {
        DMatrix::identity(N, N)
    };
    let metric_n = SMatrix::<f64, N, N>::from_column_slice(metric.as_slice());
    let (e0, r0, m0) = start;
    // The tube: twice the start error in the metric (at least 0.1), widened twice if the
    // bound from V(0) leaves it.
    let start_error = e0.dot(&(metric_n * e0)).sqrt();
    let mut tube = (2.0 * start_error).max(0.1);
    let mut attempt = 0;
    loop {
        let options = BoundOptions {
            tube: shaped.then_some(tube),
            ..Default::default()
        };
        let bounds = DcalBounds::estimate_in(nominal, uncertainty, reference, &options, &metric)
            .map_err(|e| e.to_string())?;
        let gains = DcalGains::<N>::shaped(
            args.omega,
            &metric_n,
            bounds.dynamics.m_max,
            DCAL_LAMBDA,
            DCAL_KN[shaped as usize],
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
        match analysis.check_tube(analysis.lyapunov(m0, e0, r0)) {
            Ok(()) => return Ok((bounds, gains, analysis)),
            Err(_) if attempt < 2 => {
                attempt += 1;
                tube *= 2.0;
            }
            Err(e) => return Err(format!("{e} (lower --offset)")),
        }
    }
}

/// The plant integrator: adaptive Dormand–Prince on the plant model, the controller on
/// fixed-size vectors, from `q0` at rest; with `delay > 0` (sampled runs) each torque is
/// applied `delay` samples after it was computed (the first one until then).
#[allow(clippy::too_many_arguments)]
fn simulate_plant<const N: usize>(
    plant_model: &Model,
    exact: bool,
    saturate: bool,
    delay: usize,
    q0: &SVector<f64, N>,
    options: &AdaptiveOptions,
    control: &mut JointController<'_, N>,
) -> Result<Trajectory, DynamicsError> {
    let mut pending: std::collections::VecDeque<SVector<f64, N>> = Default::default();
    let mut dynamics = ModelDynamics::new(plant_model.clone());
    // The exact plant is the controllers' model: no friction (the URDF's `<dynamics>`
    // would add some); the mismatched one has the example plant's.
    let mut plant = if exact {
        Plant::new(&mut dynamics)
    } else {
        Plant::from_model(&mut dynamics)
    };
    plant.clamp_torque = saturate;
    plant.coulomb_velocity = 0.01;
    let mut f = |t: f64, q: &[f64], qd: &[f64], tau: &mut [f64]| {
        let mut out = SVector::<f64, N>::zeros();
        control(
            t,
            &SVector::from_column_slice(q),
            &SVector::from_column_slice(qd),
            &mut out,
        )?;
        if delay > 0 {
            // The controller runs once per sample: apply the torque of `delay` samples ago.
            pending.push_back(out);
            if pending.len() > delay + 1 {
                pending.pop_front();
            }
            out = pending[0];
        }
        tau.copy_from_slice(out.as_slice());
        Ok(())
    };
    simulate_adaptive(&mut plant, &mut f, q0.as_slice(), &[0.0; N], options)
}

fn compare_on<const N: usize>(
    robot: &gendyn_robots::ShippedRobot,
    example: &RobustExample,
    args: &CompareArgs,
) -> Result<CompareReport, String> {
    let e = |e: DynamicsError| e.to_string();
    let nominal = &example.nominal;
    let quintic = example.reference(args.duration);
    let (topp, topp_reference);
    let reference: &dyn JointReference = match args.reference.as_str() {
        "quintic" => &quintic,
        "topp" => {
            topp = time_optimal_reference(robot, example, args.duration)?;
            topp_reference = ToppReference::new(&topp.1, &topp.0).map_err(|e| e.to_string())?;
            &topp_reference
        }
        other => {
            return Err(format!(
                "--reference must be `quintic` or `topp`, got `{other}`"
            ))
        }
    };
    let duration = reference.duration();
    let (plant_model, uncertainty) = if args.exact {
        (nominal.clone(), gendyn_control::dcal::Uncertainty::none(N))
    } else {
        (
            example.plant(args.payload).map_err(|e| e.to_string())?,
            example.uncertainty(args.payload),
        )
    };
    // The start state (at rest, `--offset` from the reference) for V(0).
    let (mut q0, qd_d0, _) = sample::<N>(reference, 0.0).map_err(e)?;
    let e0 = SVector::<f64, N>::repeat(-args.offset);
    q0.add_scalar_mut(args.offset);
    let mut m0 = SMatrix::<f64, N, N>::zeros();
    ModelDynamics::new(plant_model.clone())
        .mass_matrix(q0.as_slice(), m0.as_mut_slice())
        .map_err(e)?;
    // DCAL bounds and gains.
    let start = std::time::Instant::now();
    let (bounds, gains, analysis) = dcal_design::<N>(
        nominal,
        &uncertainty,
        reference,
        args,
        &(e0, qd_d0 + e0 * DCAL_LAMBDA, m0),
    )?;
    let v0 = analysis.lyapunov(&m0, &e0, &(qd_d0 + e0 * DCAL_LAMBDA));
    let max_period = analysis.largest_period(v0).ok();
    let sampled = match args.rate {
        None => None,
        Some(rate) => match analysis.sampled(1.0 / rate, v0) {
            Ok(bound) => Some(bound),
            Err(_) if args.unverified_rate => None,
            Err(e) => {
                return Err(format!(
                    "--rate {rate} Hz: the DCAL sampled-data analysis does not hold at T = {:.3e} s ({e}); {}; pass --unverified-rate to run it anyway, the bounds evaluated on the run, not claimed",
                    1.0 / rate,
                    match max_period {
                        Some(t) => format!("it admits periods up to {t:.3e} s (rates from {:.0} Hz)", (1.0 / t).ceil()),
                        None => "it admits no period".into(),
                    }
                ))
            }
        },
    };
    let lambda = gains.lambda;
    let mut nom = (robot.generated)();
    let dcal_law = DcalLaw::new(nom.as_ref(), gains).map_err(|e| e.to_string())?;
    let pd_law =
        PdGravityLaw::new(nom.as_ref(), gains.kp + gains.kv * lambda, gains.kv).map_err(e)?;
    let ct_law = ComputedTorqueLaw::<N>::new(nom.as_ref(), args.omega).map_err(e)?;
    let options = AdaptiveOptions {
        duration,
        rtol: 1e-8,
        atol: 1e-10,
        max_step: 1e-3,
        mode: args
            .rate
            .map_or(ControlMode::Continuous, |rate| ControlMode::Sampled {
                period: 1.0 / rate,
            }),
        velocity_limit: Some(DIVERGED_VELOCITY),
    };
    let simulate = |control: &mut JointController<'_, N>| {
        simulate_plant::<N>(
            &plant_model,
            args.exact,
            args.saturate,
            args.delay,
            &q0,
            &options,
            control,
        )
    };
    let bounds_time = start.elapsed().as_secs_f64();
    let start = std::time::Instant::now();
    let pd = simulate(&mut |t, q, qd, tau| {
        let (q_d, qd_d, _) = sample::<N>(reference, t)?;
        *tau = pd_law.control(nom.as_mut(), q, qd, &q_d, &qd_d)?;
        Ok(())
    })
    .map_err(e)?;
    let ct = simulate(&mut |t, q, qd, tau| {
        let (q_d, qd_d, qdd_d) = sample::<N>(reference, t)?;
        *tau = ct_law.control(nom.as_mut(), q, qd, &q_d, &qd_d, &qdd_d)?;
        Ok(())
    })
    .map_err(e)?;
    // The Moore–Penrose law on the joint-reference rows.
    let set = ConstraintSet::from_text(nominal, "joint_reference", &joint_reference_rows(nominal))?;
    let mut rows = Interpreted::new(&set);
    let options = TrackerOptions {
        baumgarte: Baumgarte::critically_damped(args.omega),
        posture: None,
        ..TrackerOptions::default()
    };
    let mut tracker = Tracker::new(nom.as_ref(), &rows, options).map_err(e)?;
    let tracking = simulate(&mut |t, q, qd, tau| {
        let (q_d, qd_d, qdd_d) = sample::<N>(reference, t)?;
        let s = ConstraintState::new(q.as_slice(), qd.as_slice(), t, &[]).with_reference(
            q_d.as_slice(),
            qd_d.as_slice(),
            qdd_d.as_slice(),
        );
        tau.copy_from_slice(tracker.control(nom.as_mut(), &mut rows, &s)?);
        Ok(())
    })
    .map_err(e)?;
    let dcal = simulate(&mut |t, q, qd, tau| {
        let (q_d, qd_d, qdd_d) = sample::<N>(reference, t)?;
        *tau = dcal_law
            .control(nom.as_mut(), q, qd, &q_d, &qd_d, &qdd_d)?
            .tau;
        Ok(())
    })
    .map_err(e)?;
    let simulation_time = start.elapsed().as_secs_f64();
    // V along the DCAL run, with the plant's M.
    let mut plant_dynamics = ModelDynamics::new(plant_model.clone());
    let check = match &sampled {
        Some(bound) => {
            analysis.check_sampled_run(bound, &mut plant_dynamics, reference, &dcal.motion)
        }
        None => analysis.check_run(&mut plant_dynamics, reference, &dcal.motion),
    }
    .map_err(e)?;
    let effort: Vec<f64> = nominal.joints().iter().map(|j| j.limits.effort).collect();
    Ok(CompareReport {
        robot: robot.name,
        runs: vec![
            summarise::<N>("pd", &pd, reference, &effort).map_err(e)?,
            summarise::<N>("computed_torque", &ct, reference, &effort).map_err(e)?,
            summarise::<N>("tracking", &tracking, reference, &effort).map_err(e)?,
            summarise::<N>("dcal", &dcal, reference, &effort).map_err(e)?,
        ],
        dcal: DcalReport {
            check,
            bounds,
            epsilon: gains.eps,
            lambda: [analysis.lambda1, analysis.lambda2, analysis.lambda3],
            zeta: analysis.zeta,
            ultimate_state_bound: sampled.map_or(analysis.ultimate_state_bound(), |b| {
                b.ultimate_state_bound()
            }),
            ultimate_error_bound: sampled.map_or(analysis.ultimate_error_bound(), |b| {
                b.ultimate_error_bound()
            }),
            analysis_applies: !args.saturate
                && args.delay == 0
                && (args.rate.is_none() || sampled.is_some()),
            decay: analysis.decay,
            max_period,
            sampled,
        },
        duration,
        rate: args.rate,
        wall_time: (bounds_time, simulation_time),
    })
}

/// Plot `‖e‖` of every controller (log scale) with the DCAL bounds.
pub fn write_plot(path: &std::path::Path, r: &CompareReport) -> Result<(), String> {
    use crate::plot::{Axis, Panel, Series, Stroke, BLACK, BLUE, GREEN, MAGENTA, RED};
    // From a third of the smallest error seen (at least 1e-12) to 30× the largest error or
    // bound (headroom for the legend); the asymptotic bound is drawn only when it falls
    // within a decade of that, else its value goes in the title.
    let floor = r
        .runs
        .iter()
        .flat_map(|c| c.error.iter())
        .filter(|e| **e > 0.0)
        .fold(f64::INFINITY, |a, b| a.min(*b))
        .max(1e-12)
        / 3.0;
    let x_bound = r.dcal.ultimate_state_bound;
    let data_top = r
        .runs
        .iter()
        .flat_map(|c| c.error.iter())
        .chain(r.dcal.check.error_bound.iter())
        .fold(floor, |a, b| a.max(*b));
    let draw_x_bound = x_bound.is_finite() && x_bound <= 10.0 * data_top;
    let top = if draw_x_bound {
        data_top.max(x_bound)
    } else {
        data_top
    } * 30.0;
    let above_floor = |t: &[f64], v: &[f64]| -> Vec<(f64, f64)> {
        t.iter().zip(v).map(|(t, v)| (*t, v.max(floor))).collect()
    };
    // The earlier run whose errors coincide with run k's on the plot (within 0.1 %,
    // invisible on a log axis), if any.
    let same_as = |k: usize| {
        r.runs[..k].iter().find(|o| {
            o.error.len() == r.runs[k].error.len()
                && o.error
                    .iter()
                    .zip(&r.runs[k].error)
                    .all(|(a, b)| (a - b).abs() <= 1e-3 * a.abs().max(b.abs()))
        })
    };
    // Runs with coinciding errors (here computed torque and the Moore–Penrose tracking law:
    // the same torques up to rounding) would hide one another: the later is drawn dashed, on
    // top, and its legend says so.
    let (mut series, mut repeats): (Vec<Series>, Vec<Series>) = (Vec::new(), Vec::new());
    for (k, (run, colour)) in r.runs.iter().zip([BLUE, GREEN, MAGENTA, RED]).enumerate() {
        let points = above_floor(&run.t, &run.error);
        match same_as(k) {
            Some(earlier) => repeats.push(
                Series::line(
                    Some(format!(
                        "{} (coincides with {}: dashed)",
                        run.name, earlier.name
                    )),
                    points,
                    colour,
                )
                .stroke(Stroke::Dashed {
                    dash: 8,
                    gap: 6,
                    width: 2,
                }),
            ),
            None => series.push(Series::line(Some(run.name.into()), points, colour)),
        }
    }
    series.append(&mut repeats);
    let dcal = &r.runs[3];
    series.push(
        Series::line(
            Some("dcal bound on ‖e‖ from V(t)".into()),
            above_floor(&dcal.t, &r.dcal.check.error_bound),
            RED,
        )
        .alpha(0.6)
        .stroke(Stroke::Dashed {
            dash: 6,
            gap: 4,
            width: 2,
        }),
    );
    let mut title = "gendyn compare: ‖q_d − q‖ (rad)".to_string();
    if draw_x_bound {
        series.push(
            Series::line(
                Some("dcal asymptotic bound on ‖x‖".into()),
                vec![(0.0, x_bound), (r.duration, x_bound)],
                BLACK,
            )
            .alpha(0.5)
            .stroke(Stroke::Dashed {
                dash: 3,
                gap: 3,
                width: 1,
            }),
        );
    } else {
        title.push_str(&format!(
            "; dcal asymptotic bound on ‖x‖: {x_bound:.3} (off the plot)"
        ));
    }
    crate::plot::write_svg(
        path,
        900,
        &[Panel {
            title,
            height: 500,
            x: (0.0, r.duration),
            x_label: "t (s)",
            y: Axis::Log(floor, top),
            y_label: None,
            series,
            legend: true,
        }],
    )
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
                    "saturated_seconds": c.saturated_time, "steps": c.steps,
                    "diverged_at": c.diverged_at,
                }),
            );
        }
        let c = &d.check;
        let extra = json!({
            "predicted_bound": d.ultimate_state_bound,
            "predicted_error_bound": d.ultimate_error_bound,
            "v_bound_held": c.v_bound_held, "v_ratio_max": c.v_ratio,
            "error_bound_held": c.error_bound_held,
            "bounds_seconds": r.wall_time.0, "simulation_seconds": r.wall_time.1,
            "entered_bound_at": c.entered_at,
            "rho": d.bounds.robust.rho, "epsilon": d.epsilon,
            "lambda1": d.lambda[0], "lambda2": d.lambda[1], "lambda3": d.lambda[2],
            "zeta": [d.zeta.z1, d.zeta.z2, d.zeta.z3, d.zeta.z4],
            "analysis_applies": d.analysis_applies,
            "gains": args.gains, "tube": d.bounds.tube, "decay_rate": d.decay,
            "max_period": d.max_period,
            "sampled": d.sampled.map(|b| json!({
                "period": b.period, "level": b.level, "decay_rate": b.decay,
                "epsilon": b.epsilon, "ultimate_error_bound": b.ultimate_error_bound(),
                "robust_tangent": b.robust_tangent,
            })),
        });
        if let (Some(obj), Some(extra)) = (
            out.get_mut("dcal").and_then(|v| v.as_object_mut()),
            extra.as_object(),
        ) {
            obj.extend(extra.clone());
        }
        out.insert("rate".into(), json!(r.rate));
        out.insert("delay_samples".into(), json!(args.delay));
        println!("{}", serde_json::Value::Object(out));
        return Ok(());
    }
    println!(
        "{}, {:.2} s {} reference, plant: {}; ω = {} rad/s critically damped ({} gains), {}",
        display_name(r.robot),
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
        args.omega,
        args.gains,
        match r.rate {
            Some(rate) if args.delay > 0 => format!(
                "every controller sampled at {rate} Hz (zero-order hold), its torque applied {} sample(s) late",
                args.delay
            ),
            Some(rate) => format!("every controller sampled at {rate} Hz (zero-order hold)"),
            None => "continuous-time controllers".into(),
        }
    );
    println!(
        "{:<16} {:>11} {:>11} {:>14} {:>12} {:>8}",
        "controller", "RMS ‖e‖", "max ‖e‖", "ultimate ‖e‖", "peak |τ|", "steps"
    );
    for c in &r.runs {
        println!(
            "{:<16} {:>11.3e} {:>11.3e} {:>14.3e} {:>12.2} {:>8}{}",
            c.name,
            c.rms_error,
            c.max_error,
            c.ultimate_error,
            c.peak_torque,
            c.steps,
            c.diverged_at.map_or(String::new(), |t| format!(
                "  diverged at t = {t:.3} s (a joint speed passed {DIVERGED_VELOCITY} rad/s; statistics up to there)"
            ))
        );
    }
    if args.saturate {
        let times: Vec<String> = r
            .runs
            .iter()
            .map(|c| format!("{} {:.3} s", c.name, c.saturated_time))
            .collect();
        println!(
            "--saturate: torques clipped at the URDF effort limits in the plant, for {}; the DCAL analysis assumes no saturation, so its bounds below are evaluated, not claimed",
            times.join(", ")
        );
    }
    let admitted = d.max_period.map_or("no period".to_string(), |t| {
        format!(
            "periods up to T_max = {t:.3e} s (rates from {:.0} Hz)",
            (1.0 / t).ceil()
        )
    });
    match (r.rate, &d.sampled) {
        (Some(rate), Some(b)) => println!(
            "--rate {rate}: the DCAL bounds below are the sampled-data analysis' at T = {:.3e} s (V̇ ≤ −c_T V + ε_T, c_T = {:.3}, ε_T = {:.3}; it admits {admitted}){}",
            b.period,
            b.decay,
            b.epsilon,
            if args.delay > 0 {
                "; it assumes no delay, so with --delay they are evaluated, not claimed"
            } else {
                ""
            }
        ),
        (Some(rate), None) => println!(
            "--rate {rate} --unverified-rate: the DCAL sampled-data analysis admits {admitted}, so the bounds below are the continuous-time analysis' — evaluated on the sampled run, not claimed for it"
        ),
        (None, _) => println!("dcal: the sampled-data analysis admits {admitted}"),
    }
    println!(
        "dcal: ρ = {:.3} N·m (payload {:.3}, links {:.3}, viscous {:.3}, Coulomb {:.3}), ε = {}, ζ = ({:.1}, {:.1}, {:.1}, {:.1})",
        d.bounds.robust.rho,
        d.bounds.robust.payload,
        d.bounds.robust.link_masses,
        d.bounds.robust.viscous,
        d.bounds.robust.coulomb,
        d.epsilon,
        d.zeta.z1,
        d.zeta.z2,
        d.zeta.z3,
        d.zeta.z4
    );
    println!(
        "      λ₁ = {:.3e}, λ₂ = {:.3}, λ₃ = {:.3}; ultimate bounds ‖x‖ ≤ {:.3}, ‖e‖ ≤ {:.3e} rad; V(t) under its bound: {} (last half: max V/V_bound = {:.3}); ‖e‖ inside its ultimate bound from t = {}",
        d.lambda[0], d.lambda[1], d.lambda[2], d.ultimate_state_bound, d.ultimate_error_bound, d.check.v_bound_held, d.check.v_ratio,
        d.check.entered_at.map_or("never".into(), |t| format!("{t:.3} s"))
    );
    println!(
        "wall time: DCAL bounds {:.2} s, the four simulations {:.2} s",
        r.wall_time.0, r.wall_time.1
    );
    Ok(())
}

/// How the report names a shipped robot.
fn display_name(robot: &str) -> String {
    match robot {
        "panda" => "Panda".into(),
        "ur5" => "UR5".into(),
        "iiwa14" => "iiwa 14".into(),
        other => other.into(),
    }
}
