//! `gendyn topp`: the time-optimal motion along a spline path (docs/theory.md §5) on a robot,
//! from a problem file or a seeded random problem: duration, solve time, which bounds are
//! active, a phase-plane plot and the resampled joint trajectory.

use gendyn_core::{Dynamics, Model};
use gendyn_planning::path::{CubicSpline, Path as GeometricPath, SplineEnd};
use gendyn_planning::topp::{
    solve, solve_general, ActiveBound, Actuation, Discretisation, GeneralSystem, Method,
    Refinement, ToppLimits, ToppOptions, ToppSolution, WaypointProblem,
};
use serde::Deserialize;
use serde_json::json;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `gendyn topp`.
#[derive(clap::Args)]
pub struct ToppArgs {
    /// A shipped robot (default panda; generated kernels).
    #[arg(long, conflicts_with = "urdf")]
    robot: Option<String>,
    /// Or a URDF file (generic model).
    #[arg(long)]
    urdf: Option<PathBuf>,
    /// A problem file: `{"waypoints": [[…], …], "ss_waypoints": […], "spline":
    /// "not-a-knot", "velocity_limit": […], "torque_limit": […]}` (waypoint columns in the
    /// robot's coordinate order, as `gendyn inspect` prints it; limits symmetric, one value
    /// per joint, default the URDF's; optional "acceleration_limit").
    #[arg(long, conflicts_with = "seed")]
    problem: Option<PathBuf>,
    /// Or a seeded random problem: 5 waypoints uniform in the central 80 % of each joint's
    /// range at s = 0, ¼, ½, ¾, 1, not-a-knot spline, URDF limits.
    #[arg(long)]
    seed: Option<u64>,
    /// Number of stages N (N + 1 grid points, as toppra counts): the starting grid, refined
    /// where the profile needs it until the duration converges to --tolerance; with
    /// --fixed-grid, the grid.
    #[arg(long, default_value_t = 1000, allow_negative_numbers = true,
          value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    grid: u32,
    /// Solve on the uniform --grid alone, without refinement (toppra's behaviour: for
    /// like-with-like comparisons and speed bars).
    #[arg(long)]
    fixed_grid: bool,
    /// Relative tolerance on the duration's estimated discretisation error when refining.
    #[arg(long, default_value_t = 0.005, conflicts_with = "fixed_grid")]
    tolerance: f64,
    /// Algorithm: `reach` (reachability, TOPP-RA) or `integrate` (bang-bang numerical
    /// integration with switching points).
    #[arg(long, default_value = "reach")]
    method: String,
    /// Where bounds are enforced: `interpolation` (both ends of every stage) or
    /// `collocation` (the stage's start, as toppra's default).
    #[arg(long, default_value = "interpolation")]
    discretisation: String,
    /// Which bounds apply: `all` (torques and the velocity limits) or `torque` (torque
    /// bounds only: Theorem 4's setting).
    #[arg(long, default_value = "all")]
    limits: String,
    /// Solve every stage as the general LP over (τ, λ, s̈, ṡ²) instead of the closed form
    /// (the same answer for one actuator per coordinate; slower).
    #[arg(long)]
    lp: bool,
    /// Solves to time (the reported solve time is their median).
    #[arg(long, default_value_t = 10)]
    repeat: usize,
    /// Write an SVG: the phase plane (ṡ over s: maximum velocity curve, optimal profile,
    /// switching points) and the normalised torques.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Write the joint trajectory resampled at --rate as CSV (t, s, ṡ, s̈, q…, q̇…, q̈…, τ…).
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Output rate of --csv (Hz).
    #[arg(long, default_value_t = 1000.0)]
    rate: f64,
    /// Print JSON: `{"duration", "solve_seconds", "grid" (stages solved on), "initial_grid",
    /// "fixed_grid", "refinement_rounds", "estimated_error" (relative, null on a fixed grid),
    /// "converged", "method", …, "warnings"}`.
    #[arg(long)]
    json: bool,
}

/// A problem file.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProblemFile {
    waypoints: Vec<Vec<f64>>,
    #[serde(default)]
    ss_waypoints: Option<Vec<f64>>,
    #[serde(default)]
    spline: Option<String>,
    #[serde(default)]
    velocity_limit: Option<Vec<f64>>,
    #[serde(default)]
    torque_limit: Option<Vec<f64>>,
    #[serde(default)]
    acceleration_limit: Option<Vec<f64>>,
}

/// A path and its limits, ready to solve.
pub struct Problem {
    /// The path.
    pub path: Box<dyn GeometricPath>,
    /// Its limits.
    pub limits: ToppLimits,
    /// Where it came from (for the report).
    pub source: String,
}

/// The seeded random problem of `--seed`.
pub fn seeded_problem(model: &Model, seed: u64, robot: &dyn Dynamics) -> Result<Problem, String> {
    let mut rng = gendyn_core::random::SplitMix64::new(seed);
    let ranges: Vec<(f64, f64)> = model
        .joints()
        .iter()
        .map(|j| {
            let (lo, hi) = (j.limits.lower, j.limits.upper);
            if lo.is_finite() && hi.is_finite() && hi > lo {
                (lo, hi)
            } else {
                (-std::f64::consts::PI, std::f64::consts::PI)
            }
        })
        .collect();
    let waypoints: Vec<Vec<f64>> = (0..5)
        .map(|_| {
            ranges
                .iter()
                .map(|(lo, hi)| lo + (hi - lo) * (0.1 + 0.8 * rng.uniform()))
                .collect()
        })
        .collect();
    let ss = [0.0, 0.25, 0.5, 0.75, 1.0];
    let path = CubicSpline::new(&ss, &waypoints, SplineEnd::NotAKnot).map_err(|e| e.to_string())?;
    let limits = ToppLimits::from_robot(robot).map_err(|e| e.to_string())?;
    Ok(Problem {
        path: Box::new(path),
        limits,
        source: format!("--seed {seed}: 5 random waypoints, not-a-knot spline, URDF limits"),
    })
}

/// Read a problem file for `robot`.
pub fn read_problem(file: &Path, robot: &dyn Dynamics) -> Result<Problem, String> {
    let at = |what: &str| format!("{}: {what}", file.display());
    let text =
        gendyn_core::text_file::read_bounded(file).map_err(|e| at(&format!("cannot read: {e}")))?;
    let value: serde_json::Value = serde_json::from_str(&text).map_err(|e| at(&e.to_string()))?;
    // serde reads a struct from an array too (fields by position); a problem file is an
    // object with named keys.
    if !value.is_object() {
        return Err(at(
            "the top level must be an object with \"waypoints\" (and optional \"ss_waypoints\", \"spline\", limits)",
        ));
    }
    let p: ProblemFile = serde_json::from_value(value).map_err(|e| at(&e.to_string()))?;
    let (path, limits) = WaypointProblem {
        waypoints: p.waypoints,
        ss_waypoints: p.ss_waypoints,
        spline: p.spline,
        velocity_limit: p.velocity_limit,
        torque_limit: p.torque_limit,
        acceleration_limit: p.acceleration_limit,
    }
    .build(robot)
    .map_err(|e| at(&e.to_string()))?;
    Ok(Problem {
        path: Box::new(path),
        limits,
        source: file.display().to_string(),
    })
}

/// A solved run: the solution, its median solve time, and the problem.
pub struct ToppRun {
    /// The solution of the last solve.
    pub solution: ToppSolution,
    /// Median wall time of the full solve (path dynamics + algorithm), s.
    pub solve_seconds: f64,
    /// The problem.
    pub problem: Problem,
    /// Joint names.
    pub joints: Vec<String>,
    /// Internal-force names (examples with constraint forces; empty otherwise).
    pub forces: Vec<String>,
    /// The dynamics solved with (for replaying the output).
    pub robot: Box<dyn Dynamics>,
}

fn parse_method(method: &str, discretisation: &str) -> Result<(Method, Discretisation), String> {
    Ok((
        Method::from_name(method).map_err(|e| format!("--method: {e}"))?,
        Discretisation::from_name(discretisation).map_err(|e| format!("--discretisation: {e}"))?,
    ))
}

/// Solve the problem described by `args`.
pub fn run_topp(args: &ToppArgs) -> Result<ToppRun, String> {
    let (method, discretisation) = parse_method(&args.method, &args.discretisation)?;
    if !(1..=10_000).contains(&args.repeat) {
        return Err(format!(
            "--repeat must be in [1, 10000], got {}",
            args.repeat
        ));
    }
    // A seed-002 example with its own path and internal forces (`--robot ur5-plane`).
    let example = match args
        .robot
        .as_deref()
        .and_then(gendyn_robots::topp_examples::topp_example)
    {
        Some(built) => {
            if args.problem.is_some() || args.seed.is_some() {
                return Err(format!(
                    "--robot {}: the example has its built-in path on its constraint manifold; \
                     --problem and --seed are for free robots",
                    args.robot.as_deref().unwrap_or_default()
                ));
            }
            Some(built?)
        }
        None => None,
    };
    let mut forces = Vec::new();
    let (mut robot, mut problem, mut internal, actuation): (Box<dyn Dynamics>, Problem, _, _) =
        match example {
            Some(ex) => {
                let problem = Problem {
                    path: ex.path,
                    limits: ex.limits,
                    source: format!(
                        "{}: {}",
                        args.robot.as_deref().unwrap_or_default(),
                        ex.about
                    ),
                };
                forces = ex.force_names;
                (
                    ex.robot,
                    problem,
                    Some((ex.constraint, ex.params)),
                    ex.actuation,
                )
            }
            None => {
                let names = gendyn_robots::topp_examples::TOPP_EXAMPLES.join(", ");
                let (shipped, model) =
                    crate::select_robot(args.robot.as_deref(), args.urdf.as_deref())
                        .map_err(|e| format!("{e}; TOPP examples: {names}"))?;
                let robot = crate::robot_dynamics(shipped, &model);
                let problem = match &args.problem {
                    Some(file) => read_problem(file, robot.as_ref())?,
                    None => seeded_problem(&model, args.seed.unwrap_or(0), robot.as_ref())?,
                };
                (robot, problem, None, None)
            }
        };
    match args.limits.as_str() {
        "all" => {}
        "torque" => problem.limits = problem.limits.forces_only(),
        other => return Err(format!("--limits: `{other}` is not all or torque")),
    }
    if !(args.tolerance > 0.0 && args.tolerance < 1.0) {
        return Err(format!(
            "--tolerance must be in (0, 1) (a relative error), got {}",
            args.tolerance
        ));
    }
    let refinement = (!args.fixed_grid).then_some(Refinement {
        tolerance: args.tolerance,
        ..Default::default()
    });
    let options = ToppOptions {
        stages: args.grid as usize,
        refinement,
        method,
        discretisation,
        ..Default::default()
    };
    let mut times = Vec::with_capacity(args.repeat);
    let mut solution = None;
    for _ in 0..args.repeat {
        let start = Instant::now();
        let sol = if args.lp || internal.is_some() {
            let mut system = match internal.as_mut() {
                Some((c, params)) => GeneralSystem::with_forces(c.as_mut(), params),
                None => GeneralSystem::fully_actuated(),
            };
            if let Some(b) = &actuation {
                system.actuation = Actuation::Constant {
                    actuators: problem.limits.torque.lower.len(),
                    matrix: b,
                };
            }
            solve_general(
                robot.as_mut(),
                &problem.path,
                &mut system,
                &problem.limits,
                &options,
            )
        } else {
            solve(robot.as_mut(), &problem.path, &problem.limits, &options)
        }
        .map_err(|e| e.to_string())?;
        times.push(start.elapsed().as_secs_f64());
        solution = Some(sol);
    }
    times.sort_by(|a, b| a.total_cmp(b));
    let joints = (0..robot.nv())
        .map(|j| robot.joint_name(j).to_string())
        .collect();
    Ok(ToppRun {
        solution: solution.expect("repeat ≥ 1"),
        solve_seconds: times[times.len() / 2],
        problem,
        joints,
        forces,
        robot,
    })
}

/// Largest `|τ|/limit` and `|q̇|/limit` over the grid, and the share of grid points with a
/// torque or a velocity bound active.
fn usage(sol: &ToppSolution) -> (f64, f64, f64, f64) {
    let (p, l) = (sol.actuators(), sol.limits());
    let tau = sol.torques();
    let (mut torque, mut velocity) = (0.0f64, 0.0f64);
    let (mut t_active, mut v_active) = (0usize, 0usize);
    for i in 0..sol.s.len() {
        let (_, dq) = sol.path_point(i);
        for j in 0..p {
            torque = torque.max(tau[i * p + j].abs() / l.torque.upper[j].max(-l.torque.lower[j]));
        }
        for (j, d) in dq.iter().enumerate() {
            velocity =
                velocity.max((d * sol.sd[i]).abs() / l.velocity.upper[j].max(-l.velocity.lower[j]));
        }
        let active = sol.active_bounds(i);
        t_active += usize::from(
            active
                .iter()
                .any(|b| matches!(b, ActiveBound::Torque { .. })),
        );
        v_active += usize::from(
            active
                .iter()
                .any(|b| matches!(b, ActiveBound::Velocity { .. })),
        );
    }
    let points = sol.s.len() as f64;
    (
        torque,
        velocity,
        t_active as f64 / points,
        v_active as f64 / points,
    )
}

fn write_csv(path: &Path, run: &mut ToppRun, rate: f64) -> Result<(), String> {
    let traj = run
        .solution
        .resample(&run.problem.path, rate)
        .map_err(|e| format!("--csv: {e}"))?;
    let n = traj.motion.nv();
    let mut s = String::from("t,s,sd,sdd");
    for prefix in ["q", "qd", "qdd", "tau"] {
        for j in &run.joints {
            s.push_str(&format!(",{prefix}_{j}"));
        }
    }
    s.push('\n');
    let mut tau = vec![0.0; n];
    for k in 0..traj.motion.len() {
        let (q, qd, qdd) = traj.motion.state(k);
        // τ by inverse dynamics of the resampled state (what a controller would feed forward).
        run.robot
            .inverse_dynamics(q, qd, qdd, &mut tau)
            .map_err(|e| e.to_string())?;
        s.push_str(&format!(
            "{},{},{},{}",
            traj.motion.times()[k],
            traj.s[k],
            traj.sd[k],
            traj.sdd[k]
        ));
        for x in q.iter().chain(qd).chain(qdd).chain(&tau) {
            s.push_str(&format!(",{x}"));
        }
        s.push('\n');
    }
    std::fs::write(path, s).map_err(|e| format!("{}: cannot write: {e}", path.display()))
}

/// The phase plane (ṡ over s: the maximum velocity curve, the profile, the switching
/// points) above the torques normalised by their bounds, over s.
pub fn write_plot(path: &Path, run: &ToppRun, title: &str) -> Result<(), String> {
    use crate::plot::{palette, Axis, Panel, RGBColor, Series, Stroke, BLACK, BLUE};
    const MVC_RED: RGBColor = RGBColor(250, 160, 160);
    let sol = &run.solution;
    let mvc = sol.maximum_velocity_curve();
    let peak = sol.sd.iter().fold(1e-9f64, |a, b| a.max(*b));
    // The MVC shoots up where the path barely moves; show it up to twice the profile's peak.
    let ymax = 2.0 * peak;
    let (s0, s1) = (sol.s[0], sol.s.last().copied().unwrap_or(1.0));
    // The MVC where it lies in the plotted range, as separate pieces (clamping it would draw
    // it along the top border, where it cannot be seen).
    let mut phase_plane: Vec<Series> = Vec::new();
    let mut piece: Vec<(f64, f64)> = Vec::new();
    for (s, v) in sol
        .s
        .iter()
        .zip(&mvc)
        .map(|(s, v)| (*s, *v))
        .chain([(f64::NAN, f64::NAN)])
    {
        if v <= ymax {
            piece.push((s, v));
        } else if !piece.is_empty() {
            let label = phase_plane
                .is_empty()
                .then(|| format!("maximum velocity curve (where below {ymax:.2})"));
            // Wide and pale, under the profile: where the profile rides on the MVC (a
            // velocity bound active) both stay visible.
            phase_plane.push(
                Series::line(label, std::mem::take(&mut piece), MVC_RED).stroke(Stroke::Solid(5)),
            );
        }
    }
    phase_plane.extend([
        Series::line(
            Some("time-optimal ṡ(s)".into()),
            sol.s.iter().zip(&sol.sd).map(|(s, v)| (*s, *v)).collect(),
            BLUE,
        )
        .stroke(Stroke::Solid(2)),
        Series::dots(
            (!sol.switching.is_empty()).then(|| "switching points".into()),
            sol.switching
                .iter()
                .map(|p| (p.s, p.sd.min(ymax)))
                .collect(),
            BLACK,
            4,
        ),
    ]);
    let n = sol.actuators();
    let tau = sol.torques();
    let l = sol.limits();
    // Each actuator's torque over its bound, and dots where it is at the bound (Theorem 4
    // counts them).
    let ratio = |i: usize, j: usize| {
        let t = tau[i * n + j];
        t / if t >= 0.0 {
            l.torque.upper[j]
        } else {
            -l.torque.lower[j]
        }
    };
    let mut torques = Vec::with_capacity(2 * n);
    for j in 0..n {
        let name = run
            .joints
            .get(j)
            .filter(|_| n == sol.nv())
            .cloned()
            .unwrap_or_else(|| format!("actuator {j}"));
        let ratios: Vec<(f64, f64)> = (0..sol.s.len()).map(|i| (sol.s[i], ratio(i, j))).collect();
        let saturated = ratios
            .iter()
            .copied()
            .filter(|(_, r)| r.abs() >= 1.0 - 1e-9)
            .collect();
        torques.push(Series::line(Some(name), ratios, palette(j)));
        torques.push(Series::dots(None, saturated, palette(j), 2));
    }
    let mut panels = vec![
        Panel {
            title: format!(
                "{title}: phase plane, T = {:.4} s ({:?}, {} stages)",
                sol.duration,
                sol.method(),
                sol.stages()
            ),
            height: 420,
            x: (s0, s1),
            x_label: "s",
            y: Axis::Linear(0.0, ymax),
            y_label: Some("ṡ (1/s)"),
            series: phase_plane,
            legend: true,
        },
        Panel {
            title: "actuator torques / bounds (dots: at a bound)".into(),
            height: 330,
            x: (s0, s1),
            x_label: "s",
            // Headroom above ±1 for the legend, so it covers no curve.
            y: Axis::Linear(-1.1, 2.2),
            y_label: None,
            series: torques,
            legend: true,
        },
    ];
    // Contact forces, where cones bound them: what the friction limits act on.
    if sol.internal_forces() > 0 && l.inequalities.is_some() {
        let m = sol.internal_forces();
        let lambda: Vec<Vec<f64>> = (0..sol.s.len())
            .map(|i| sol.saturation(i, 1e-9).map_or(vec![0.0; m], |s| s.lambda))
            .collect();
        let peak = lambda.iter().flatten().fold(1e-9f64, |a, v| a.max(v.abs()));
        let series = (0..m)
            .map(|k| {
                let name = run
                    .forces
                    .get(k)
                    .cloned()
                    .unwrap_or_else(|| format!("λ{k}"));
                let points = (0..sol.s.len()).map(|i| (sol.s[i], lambda[i][k])).collect();
                Series::line(Some(name), points, palette(k))
            })
            .collect();
        panels.push(Panel {
            title: "internal (contact) forces λ, N, at one optimal LP vertex per grid point (their split is not unique)".into(),
            height: 380,
            x: (s0, s1),
            x_label: "s",
            y: Axis::Linear(-1.05 * peak, 2.2 * peak),
            y_label: None,
            series,
            legend: true,
        });
    }
    crate::plot::write_svg(path, 900, &panels)
}

/// One-paragraph summary lines of a run (shared with the demo).
pub fn summary(run: &ToppRun) -> Vec<String> {
    let sol = &run.solution;
    let (torque, velocity, t_active, v_active) = usage(sol);
    let grid = &sol.grid;
    let refined = match (sol.options.refinement, grid.estimated_error) {
        (None, _) => "fixed grid".to_string(),
        (Some(r), Some(e)) => format!(
            "refined from {} in {} round{}, estimated error {:.2e} {} {:.1e}",
            grid.initial_stages,
            grid.rounds,
            if grid.rounds == 1 { "" } else { "s" },
            e,
            if grid.converged { "≤" } else { "NOT within" },
            r.tolerance
        ),
        (Some(_), None) => format!(
            "refined from {} in {} round{}, error not estimated",
            grid.initial_stages,
            grid.rounds,
            if grid.rounds == 1 { "" } else { "s" }
        ),
    };
    vec![
        format!(
            "duration {:.6} s — {:?}, {:?}, {} stages ({refined}); full solve (path dynamics + algorithm) median {:.3} ms",
            sol.duration,
            sol.method(),
            sol.discretisation(),
            sol.stages(),
            1e3 * run.solve_seconds
        ),
        format!(
            "bounds at the grid points: max |τ|/limit {torque:.6}, max |q̇|/limit {velocity:.6}; \
             torque active at {:.0} %, velocity at {:.0} % of them{}",
            100.0 * t_active,
            100.0 * v_active,
            if sol.switching.is_empty() {
                String::new()
            } else {
                format!("; {} switching points", sol.switching.len())
            }
        ),
    ]
}

pub fn run(args: &ToppArgs) -> Result<(), String> {
    let mut r = run_topp(args)?;
    if let Some(path) = &args.csv {
        if !(args.rate > 0.0 && args.rate <= 1e6) {
            return Err(format!("--rate must be in (0, 1e6] Hz, got {}", args.rate));
        }
        write_csv(path, &mut r, args.rate)?;
    }
    if let Some(path) = &args.plot {
        write_plot(path, &r, "gendyn topp")?;
    }
    let sol = &r.solution;
    for w in &sol.warnings {
        eprintln!("warning: {w}");
    }
    if sol.options.refinement.is_some() && !sol.grid.converged {
        eprintln!(
            "warning: the grid refinement stopped at {} stages before the duration's estimated error ({}) met --tolerance {}",
            sol.grid.stages,
            sol.grid
                .estimated_error
                .map_or("unknown".to_string(), |e| format!("{e:.2e}")),
            args.tolerance
        );
    }
    if args.json {
        let (torque, velocity, t_active, v_active) = usage(sol);
        let j = json!({
            "duration": sol.duration,
            "solve_seconds": r.solve_seconds,
            "grid": sol.stages(),
            "initial_grid": sol.grid.initial_stages,
            "fixed_grid": args.fixed_grid,
            "refinement_rounds": sol.grid.rounds,
            "estimated_error": sol.grid.estimated_error,
            "converged": sol.grid.converged,
            "method": args.method,
            "discretisation": args.discretisation,
            "repeat": args.repeat,
            "switching_points": sol.switching.len(),
            "max_torque_ratio": torque,
            "max_velocity_ratio": velocity,
            "torque_active_fraction": t_active,
            "velocity_active_fraction": v_active,
            "limits": args.limits,
            "lp_solves": sol.lp_solves,
            "warnings": sol.warnings,
        });
        let theorem = sol.saturation_summary(1e-9);
        let mut j = j;
        j["L"] = json!(theorem.bound);
        j["saturated_min"] = json!(theorem.min_on_arcs.unwrap_or(0));
        j["saturated_min_all_points"] = json!(theorem.min_all_points.unwrap_or(0));
        if sol.limits().inequalities.is_some() {
            j["max_cone_violation"] = json!(theorem.max_inequality_violation);
        }
        println!("{}", serde_json::to_string(&j).map_err(|e| e.to_string())?);
        return Ok(());
    }
    println!("problem: {}", r.problem.source);
    for line in summary(&r) {
        println!("{line}");
    }
    let theorem = sol.saturation_summary(1e-9);
    println!(
        "Theorem 4: L = p + m + 1 − n = {}; saturated actuator/force bounds{}, minimum over the \
         bang-bang arcs {} (over all grid points {}){}",
        theorem.bound,
        if sol.limits().inequalities.is_some() {
            " and active cone faces"
        } else {
            ""
        },
        theorem.min_on_arcs.map_or("–".into(), |c| c.to_string()),
        theorem.min_all_points.map_or("–".into(), |c| c.to_string()),
        if args.limits == "all" {
            " — velocity bounds are not counted; --limits torque is the theorem's setting"
        } else {
            ""
        }
    );
    if sol.limits().inequalities.is_some() {
        println!(
            "friction cones at the grid points' vertices: largest violation {:.2e}",
            theorem.max_inequality_violation
        );
    }
    Ok(())
}
