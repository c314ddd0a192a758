//! TOPP on grids of any size against converged references: seeded random problems on the
//! Panda and the UR5 (2–12 waypoints, velocity limits 0.5–5×, torque limits 0.3–1.5× the
//! URDF's) with toppra's durations at a fine grid (tests/reference/topp_sweep.json, written
//! by topp_sweep.py). Every feasible problem must be solved at every setting; with the
//! default refinement the duration must be within its tolerance (0.5 %) of the reference; on
//! toppra's fixed grid (200 stages, collocation) within 1.3× of it.
//!
//! `cargo test` runs the first 50 problems; `GENDYN_TOPP_SWEEP=all` (or a count) runs more
//! and prints the worst error per setting:
//! `GENDYN_TOPP_SWEEP=all cargo test --release -p gendyn-tests --test topp_sweep -- --nocapture`.

use gendyn_core::Dynamics;
use gendyn_planning::path::CubicSpline;
use gendyn_planning::topp::{solve, Discretisation, Method, Refinement, ToppLimits, ToppOptions};
use gendyn_tests::ToppProblem;
use serde::Deserialize;

#[derive(Deserialize)]
struct Entry {
    index: usize,
    robot: String,
    problem: ToppProblem,
    feasible: bool,
    #[serde(default)]
    duration: f64,
    #[serde(default)]
    bracket: Option<f64>,
    #[serde(default)]
    toppra_collocation_200: Option<f64>,
}

#[derive(Deserialize)]
struct Reference {
    problems: Vec<Entry>,
}

fn reference() -> Reference {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/reference/topp_sweep.json"
    ))
    .expect("tests/reference/topp_sweep.json");
    serde_json::from_str(&text).unwrap()
}

/// How many problems to run: 50, or `GENDYN_TOPP_SWEEP` (`all` or a count).
fn count(total: usize) -> usize {
    match std::env::var("GENDYN_TOPP_SWEEP").as_deref() {
        Ok("all") => total,
        Ok(n) => n.parse::<usize>().unwrap_or(50).min(total),
        Err(_) => 50.min(total),
    }
}

/// A setting of the sweep: a name, its options, and the largest ratio to the reference it
/// must stay within (above and below).
struct Setting {
    name: &'static str,
    options: ToppOptions,
    within: Option<f64>,
}

fn settings() -> Vec<Setting> {
    let fixed = |stages, discretisation| ToppOptions {
        stages,
        discretisation,
        refinement: None,
        method: Method::Reach,
        ..Default::default()
    };
    vec![
        Setting {
            name: "default (refined from 1000 stages, interpolation, 0.5 %)",
            options: ToppOptions::default(),
            within: Some(1.005),
        },
        Setting {
            name: "refined from 200 stages, collocation",
            options: ToppOptions {
                stages: 200,
                discretisation: Discretisation::Collocation,
                ..Default::default()
            },
            within: Some(1.005),
        },
        Setting {
            name: "fixed 200 stages, collocation (toppra's setting)",
            options: fixed(200, Discretisation::Collocation),
            within: Some(1.3),
        },
        Setting {
            name: "fixed 1000 stages, interpolation",
            options: fixed(1000, Discretisation::Interpolation),
            within: Some(1.3),
        },
        Setting {
            name: "fixed 200 stages, interpolation",
            options: fixed(200, Discretisation::Interpolation),
            within: Some(1.3),
        },
    ]
}

fn setup(e: &Entry) -> (Box<dyn Dynamics>, CubicSpline, ToppLimits) {
    let robot: Box<dyn Dynamics> = match e.robot.as_str() {
        "panda" => Box::new(gendyn_robots::Panda),
        "ur5" => Box::new(gendyn_robots::Ur5),
        other => panic!("unknown robot {other}"),
    };
    (robot, e.problem.spline(), e.problem.limits())
}

/// The problems whose fixed coarse grids stalled (4.3·10⁷ s for a 11.9 s motion: the largest
/// `ṡ` at one point forced `ṡ = 0` at the next, twice in a row) or failed although feasible
/// (the backward pass found no stage reaching the next controllable set) before the rescue.
#[test]
fn coarse_fixed_grids_that_stalled_or_failed_are_rescued() {
    let r = reference();
    for index in [283, 439, 567, 931, 956] {
        let e = &r.problems[index];
        assert!(e.feasible);
        let (mut robot, path, limits) = setup(e);
        for d in [Discretisation::Collocation, Discretisation::Interpolation] {
            let options = ToppOptions {
                stages: 200,
                discretisation: d,
                refinement: None,
                ..Default::default()
            };
            let sol = solve(robot.as_mut(), &path, &limits, &options)
                .unwrap_or_else(|err| panic!("problem {index} {d:?}: {err}"));
            let ratio = sol.duration / e.duration;
            assert!(
                (1.0 / 1.3..=1.3).contains(&ratio),
                "problem {index} {d:?}: {} s for {} s",
                sol.duration,
                e.duration
            );
            // A rescued grid says so; an untouched one keeps its 200 stages.
            let rescued = sol.warnings.iter().any(|w| w.contains("bisected"));
            assert_eq!(rescued, sol.stages() > 200, "problem {index} {d:?}");
            assert!(!sol.grid.converged && sol.grid.estimated_error.is_none());
        }
    }
}

#[test]
fn every_feasible_problem_is_solved_and_converged_at_any_grid() {
    let r = reference();
    assert!(r.problems.len() >= 1000, "the sweep has ≥ 1000 problems");
    let n = count(r.problems.len());
    let settings = settings();
    // Per setting: worst ratio above and below, its problem, failures, stages used.
    let mut worst = vec![(1.0f64, 0usize, 1.0f64, 0usize, 0usize, 0usize); settings.len()];
    let mut toppra_worst = (1.0f64, 1.0f64);
    let (mut feasible, mut infeasible_agreed, mut infeasible_solved) = (0, 0, 0);
    let mut failures = Vec::new();
    for e in &r.problems[..n] {
        let (mut robot, path, limits) = setup(e);
        if !e.feasible {
            // toppra found no motion at its fine grid: neither may gendyn on the default.
            match solve(robot.as_mut(), &path, &limits, &ToppOptions::default()) {
                Err(_) => infeasible_agreed += 1,
                Ok(sol) => {
                    infeasible_solved += 1;
                    failures.push(format!(
                        "problem {} ({}): toppra infeasible, gendyn {} s",
                        e.index, e.robot, sol.duration
                    ));
                }
            }
            continue;
        }
        feasible += 1;
        if let Some(t) = e.toppra_collocation_200 {
            toppra_worst.0 = toppra_worst.0.max(t / e.duration);
            toppra_worst.1 = toppra_worst.1.min(t / e.duration);
        }
        for (k, setting) in settings.iter().enumerate() {
            match solve(robot.as_mut(), &path, &limits, &setting.options) {
                Ok(sol) => {
                    let ratio = sol.duration / e.duration;
                    let w = &mut worst[k];
                    if ratio > w.0 {
                        (w.0, w.1) = (ratio, e.index);
                    }
                    if ratio < w.2 {
                        (w.2, w.3) = (ratio, e.index);
                    }
                    w.5 = w.5.max(sol.grid.stages);
                    if setting.options.refinement.is_some() {
                        assert!(sol.grid.converged, "problem {}: {:?}", e.index, sol.grid);
                    }
                    if let Some(limit) = setting.within {
                        if ratio > limit || ratio < 1.0 / limit {
                            failures.push(format!(
                                "problem {} ({}), {}: {} s for the reference's {} s (ratio {ratio:.5}, bracket {:?}, {} stages, estimate {:?})",
                                e.index, e.robot, setting.name, sol.duration, e.duration,
                                e.bracket, sol.grid.stages, sol.grid.estimated_error
                            ));
                        }
                    }
                }
                Err(err) => {
                    worst[k].4 += 1;
                    failures.push(format!(
                        "problem {} ({}), {}: failed although feasible: {err}",
                        e.index, e.robot, setting.name
                    ));
                }
            }
        }
    }
    println!(
        "{n} problems: {feasible} feasible, {infeasible_agreed} infeasible for both, {infeasible_solved} solved by gendyn only"
    );
    for (s, w) in settings.iter().zip(&worst) {
        println!(
            "{}: worst ratio {:.5} (problem {}), lowest {:.5} (problem {}), {} failed, most stages {}",
            s.name, w.0, w.1, w.2, w.3, w.4, w.5
        );
    }
    println!(
        "toppra at 200 stages, collocation: worst ratio {:.4}, lowest {:.4}",
        toppra_worst.0, toppra_worst.1
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn refinement_options_are_checked() {
    let r = reference();
    let e = r.problems.iter().find(|e| e.feasible).unwrap();
    let path = e.problem.spline();
    let mut robot = gendyn_robots::Panda;
    let limits = ToppLimits::from_robot(&robot).unwrap();
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let options = ToppOptions {
            refinement: Some(Refinement {
                tolerance: bad,
                ..Default::default()
            }),
            ..Default::default()
        };
        let err = solve(&mut robot, &path, &limits, &options).unwrap_err();
        assert!(err.to_string().contains("tolerance"), "{err}");
    }
    let options = ToppOptions {
        stages: 500,
        refinement: Some(Refinement {
            max_stages: 100,
            ..Default::default()
        }),
        ..Default::default()
    };
    let err = solve(&mut robot, &path, &limits, &options).unwrap_err();
    assert!(err.to_string().contains("max_stages"), "{err}");
}
