//! The TOPP target: random spline paths, limits and options solved on a planar arm.

use crate::mutate::{below, chance, pick};
use crate::{finite_or_bug, judged, Class};
use gendyn_core::random::SplitMix64;
use gendyn_core::{Model, ModelDynamics};
use gendyn_planning::path::{CubicSpline, SplineEnd};
use gendyn_planning::topp::{
    self, Bounds, Discretisation, Method, Refinement, ToppLimits, ToppOptions,
};

/// Values a waypoint entry or a knot may take: ordinary, extreme, not finite.
const COORDINATES: [f64; 10] = [
    0.0,
    0.5,
    -1.0,
    2.0,
    1e-9,
    1e3,
    1e12,
    f64::NAN,
    f64::INFINITY,
    -3.0,
];
/// Values a bound may take.
const LIMITS: [f64; 10] = [
    1.0,
    5.0,
    0.5,
    100.0,
    0.0,
    -1.0,
    1e-9,
    1e300,
    f64::NAN,
    f64::INFINITY,
];

/// A TOPP problem on the planar arm.
pub struct Input {
    knots: Vec<f64>,
    waypoints: Vec<Vec<f64>>,
    velocity: Vec<f64>,
    torque: Vec<f64>,
    options: ToppOptions,
    /// Why it must be refused, if the generator made it invalid on purpose.
    invalid: Option<String>,
}

impl Input {
    /// The problem in words, for the report.
    pub fn describe(&self) -> String {
        format!(
            "knots {:?}\nwaypoints {:?}\nvelocity limit {:?}\ntorque limit {:?}\noptions {:?}",
            self.knots, self.waypoints, self.velocity, self.torque, self.options
        )
    }
}

/// Generate one problem; about a third are made invalid on purpose.
pub fn generate(rng: &mut SplitMix64) -> Input {
    let n = 2;
    let k = 2 + below(rng, 5);
    let mut knots: Vec<f64> = (0..k).map(|i| i as f64 / (k - 1) as f64).collect();
    if chance(rng, 0.1) {
        let scale = *pick(rng, &[1e-9, 1e9, 3.0]);
        knots.iter_mut().for_each(|s| *s *= scale);
    }
    let mut waypoints: Vec<Vec<f64>> = (0..k).map(|_| rng.vector(n, 1.5)).collect();
    let mut velocity = vec![*pick(rng, &[1.0, 2.0, 0.5]); n];
    let mut torque = vec![*pick(rng, &[5.0, 20.0, 50.0]); n];
    let mut options = ToppOptions {
        stages: *pick(rng, &[1, 2, 10, 50, 100]),
        method: if chance(rng, 0.5) {
            Method::Reach
        } else {
            Method::Integrate
        },
        discretisation: if chance(rng, 0.5) {
            Discretisation::Interpolation
        } else {
            Discretisation::Collocation
        },
        refinement: if chance(rng, 0.5) {
            None
        } else {
            Some(Refinement {
                tolerance: *pick(rng, &[0.005, 1e-4, 0.5]),
                max_stages: *pick(rng, &[100, 1000, 20_000]),
            })
        },
        ..ToppOptions::default()
    };
    if chance(rng, 0.2) {
        // Generic extremes: no oracle but "no panic, no NaN".
        let i = below(rng, k);
        waypoints[i][below(rng, n)] = *pick(rng, &COORDINATES);
        velocity[below(rng, n)] = *pick(rng, &LIMITS);
        torque[below(rng, n)] = *pick(rng, &LIMITS);
        if chance(rng, 0.3) {
            waypoints = vec![waypoints[0].clone(); k];
        }
    }
    let mut invalid = None;
    if chance(rng, 0.3) {
        let why = match below(rng, 7) {
            0 => {
                velocity[below(rng, n)] = *pick(rng, &[f64::NAN, -1.0]);
                "a velocity bound is NaN or negative"
            }
            1 => {
                torque[below(rng, n)] = *pick(rng, &[f64::NAN, -2.0]);
                "a torque bound is NaN or negative"
            }
            2 => {
                let i = below(rng, k);
                waypoints[i][below(rng, n)] = *pick(rng, &[f64::NAN, f64::INFINITY]);
                "a waypoint is not finite"
            }
            3 => {
                options.stages = 0;
                "the grid has no stage"
            }
            4 => {
                if k > 2 {
                    knots.swap(0, 1);
                } else {
                    knots[1] = knots[0];
                }
                "the knots do not increase"
            }
            5 => {
                waypoints[below(rng, k)].push(0.0);
                "a waypoint has the wrong length"
            }
            _ => {
                options.sd_start = *pick(rng, &[-1.0, f64::NAN]);
                "the start speed is negative or NaN"
            }
        };
        invalid = Some(why.to_string());
    }
    Input {
        knots,
        waypoints,
        velocity,
        torque,
        options,
        invalid,
    }
}

fn model() -> &'static Model {
    static MODEL: std::sync::OnceLock<Model> = std::sync::OnceLock::new();
    MODEL.get_or_init(|| {
        Model::from_urdf_str(
            include_str!("../../robots/urdf/planar2.urdf"),
            "planar2.urdf",
        )
        .expect("the shipped planar2 loads")
    })
}

/// Build and solve the problem; check an accepted solution's numbers.
pub fn check(input: &Input, _rng: &mut SplitMix64) -> (Class, String) {
    let invalid = input.invalid.as_deref();
    let path = match CubicSpline::new(&input.knots, &input.waypoints, SplineEnd::NotAKnot) {
        Ok(p) => p,
        Err(e) => return judged(Some(format!("path: {e}")), invalid),
    };
    let limits = match ToppLimits::new(
        2,
        Bounds::symmetric(&input.torque),
        Bounds::symmetric(&input.velocity),
        None,
    ) {
        Ok(l) => l,
        Err(e) => return judged(Some(format!("limits: {e}")), invalid),
    };
    let mut robot = ModelDynamics::new(model().clone());
    let solution = match topp::solve(&mut robot, &path, &limits, &input.options) {
        Ok(s) => s,
        Err(e) => return judged(Some(e.to_string()), invalid),
    };
    if invalid.is_some() {
        return judged(None, invalid);
    }
    for (name, values) in [
        ("sd", &solution.sd),
        ("sdd", &solution.sdd),
        ("t", &solution.t),
    ] {
        if let Err(bug) = finite_or_bug(name, values) {
            return bug;
        }
    }
    if let Err(bug) = finite_or_bug("duration", &[solution.duration]) {
        return bug;
    }
    if solution.duration < 0.0 || solution.sd.iter().any(|&v| v < 0.0) {
        return (
            Class::NonFinite,
            format!(
                "duration {} or a negative ṡ returned without an error",
                solution.duration
            ),
        );
    }
    (Class::Accepted, String::new())
}
