//! A TOPP problem written as toppra users write it: joint waypoints, optional path
//! parameters at them, a spline end condition and symmetric per-joint limits, each optional
//! limit defaulting to the robot description's. One checked builder that the CLI's problem
//! files and the Python package both go through, so both refuse the same inputs with the
//! same words.

use super::{Bounds, ToppError, ToppLimits};
use crate::path::{CubicSpline, SplineEnd};
use gendyn_core::dynamics::Dynamics;

/// Joint waypoints and limits (the fields of a `gendyn topp --problem` file).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WaypointProblem {
    /// Waypoints (at least 2), each with one value per coordinate in the robot's order.
    pub waypoints: Vec<Vec<f64>>,
    /// Path parameters at the waypoints, increasing; default evenly spaced on `[0, 1]`.
    pub ss_waypoints: Option<Vec<f64>>,
    /// The spline's end condition: `not-a-knot` (default, scipy's), `natural` or `clamped`
    /// (zero end slopes).
    pub spline: Option<String>,
    /// Symmetric joint velocity limits; default the robot description's.
    pub velocity_limit: Option<Vec<f64>>,
    /// Symmetric joint torque limits; default the robot description's.
    pub torque_limit: Option<Vec<f64>>,
    /// Symmetric joint acceleration limits; default none.
    pub acceleration_limit: Option<Vec<f64>>,
}

/// What is wrong with a [`WaypointProblem`]: the field and the reason.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("\"{field}\": {reason}")]
pub struct WaypointProblemError {
    /// The field (`waypoints`, `ss_waypoints`, `spline`, `velocity_limit`, …).
    pub field: &'static str,
    /// Why, with the values that show it.
    pub reason: String,
}

fn problem_error(field: &'static str, reason: impl Into<String>) -> WaypointProblemError {
    WaypointProblemError {
        field,
        reason: reason.into(),
    }
}

impl WaypointProblem {
    /// The spline through the waypoints and the checked limits for `robot`.
    pub fn build(
        &self,
        robot: &dyn Dynamics,
    ) -> Result<(CubicSpline, ToppLimits), WaypointProblemError> {
        let n = robot.nv();
        let k = self.waypoints.len();
        if k < 2 {
            return Err(problem_error(
                "waypoints",
                format!("need at least 2, got {k}"),
            ));
        }
        if robot.nq() != n {
            return Err(problem_error(
                "waypoints",
                format!(
                    "the robot's configuration has {} entries for {n} velocities (a free-flyer \
                     or spherical joint): joint waypoints need a vector-space robot",
                    robot.nq()
                ),
            ));
        }
        if let Some(i) = self.waypoints.iter().position(|w| w.len() != n) {
            return Err(problem_error(
                "waypoints",
                format!(
                    "[{i}] has {} values, the robot has {n} coordinates ({})",
                    self.waypoints[i].len(),
                    (0..n)
                        .map(|j| robot.joint_name(j))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ));
        }
        let ss = match &self.ss_waypoints {
            Some(ss) if ss.len() != k => {
                return Err(problem_error(
                    "ss_waypoints",
                    format!("has {} values for {k} waypoints", ss.len()),
                ))
            }
            Some(ss) => ss.clone(),
            None => (0..k).map(|i| i as f64 / (k - 1) as f64).collect(),
        };
        let end = match self.spline.as_deref().unwrap_or("not-a-knot") {
            "not-a-knot" => SplineEnd::NotAKnot,
            "natural" => SplineEnd::Natural,
            "clamped" => SplineEnd::Clamped {
                start: vec![0.0; n],
                end: vec![0.0; n],
            },
            other => {
                return Err(problem_error(
                    "spline",
                    format!(
                        "`{other}` is not one of not-a-knot, natural, clamped (zero end slopes)"
                    ),
                ))
            }
        };
        let path = CubicSpline::new(&ss, &self.waypoints, end)
            .map_err(|e| problem_error("waypoints", e.to_string()))?;
        let urdf = ToppLimits::from_robot(robot);
        let defaults = urdf.as_ref().ok();
        let limit = |field: &'static str,
                     given: &Option<Vec<f64>>,
                     default: Option<&Bounds>|
         -> Result<Bounds, WaypointProblemError> {
            match given {
                Some(v) if v.len() != n => Err(problem_error(
                    field,
                    format!("has {} values for {n} joints", v.len()),
                )),
                Some(v) => match v.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
                    Some(j) => Err(problem_error(
                        field,
                        format!(
                            "every value must be finite and > 0; [{j}] ({}) is {}",
                            robot.joint_name(j),
                            v[j]
                        ),
                    )),
                    None => Ok(Bounds::symmetric(v)),
                },
                None => default.cloned().ok_or_else(|| {
                    let why = match &urdf {
                        Err(e) => e.to_string(),
                        Ok(_) => String::new(),
                    };
                    problem_error(
                        field,
                        format!("none given and the robot description's are missing: {why}"),
                    )
                }),
            }
        };
        let torque = limit(
            "torque_limit",
            &self.torque_limit,
            defaults.map(|l| &l.torque),
        )?;
        let velocity = limit(
            "velocity_limit",
            &self.velocity_limit,
            defaults.map(|l| &l.velocity),
        )?;
        let acceleration = match &self.acceleration_limit {
            Some(_) => Some(limit("acceleration_limit", &self.acceleration_limit, None)?),
            None => None,
        };
        let limits = ToppLimits::new(n, torque, velocity, acceleration).map_err(|e| match e {
            ToppError::Limits(e) => problem_error("limits", e.to_string()),
            other => problem_error("limits", other.to_string()),
        })?;
        Ok((path, limits))
    }
}
