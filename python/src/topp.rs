//! `gendyn.topp.solve`: time-optimal motion along a spline through joint waypoints, called
//! as toppra users call it, with the CLI's meanings (`gendyn topp --problem`): the same
//! problem builder (`WaypointProblem`), options and error messages.

use crate::arrays::{matrix_out, readonly, tuple, value_error, vector_out};
use crate::model::Model;
use gendyn_planning::path::CubicSpline;
use gendyn_planning::topp::{
    solve, Discretisation, Method, Refinement, ToppError, ToppOptions, ToppSolution,
    WaypointProblem,
};
use numpy::{PyArray1, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

pyo3::create_exception!(
    gendyn,
    InfeasibleError,
    pyo3::exceptions::PyValueError,
    "No motion along the path satisfies the bounds; `s` is where the problem first fails."
);

/// A time-optimal parameterisation: the grid, `ṡ`, `s̈`, times and torques, and
/// `resample(rate)` for the joint trajectory.
#[pyclass(name = "ToppResult", module = "gendyn.topp")]
pub struct ToppResult {
    solution: ToppSolution,
    path: CubicSpline,
}

fn optional_vector(
    name: &str,
    x: Option<&Bound<'_, PyAny>>,
    n: usize,
) -> PyResult<Option<Vec<f64>>> {
    x.map(|x| {
        let view = readonly(name, x, &[Some(n)])?;
        Ok(view.as_array().iter().copied().collect())
    })
    .transpose()
}

/// Solve the time-optimal parameterisation of the spline through `waypoints` (K×nv) on
/// `model` (see `gendyn/topp.py` for the Python documentation).
#[pyfunction]
#[pyo3(signature = (
    model, waypoints, ss = None, velocity_limit = None, torque_limit = None,
    acceleration_limit = None, grid = 1000, method = "reach",
    discretisation = "interpolation", fixed_grid = false, tolerance = 0.005,
    spline = "not-a-knot"
))]
#[allow(clippy::too_many_arguments)]
pub fn solve_waypoints(
    py: Python<'_>,
    model: &mut Model,
    waypoints: &Bound<'_, PyAny>,
    ss: Option<&Bound<'_, PyAny>>,
    velocity_limit: Option<&Bound<'_, PyAny>>,
    torque_limit: Option<&Bound<'_, PyAny>>,
    acceleration_limit: Option<&Bound<'_, PyAny>>,
    grid: i64,
    method: &str,
    discretisation: &str,
    fixed_grid: bool,
    tolerance: f64,
    spline: &str,
) -> PyResult<ToppResult> {
    let nv = model.nv();
    if model.nq() != nv {
        return Err(value_error(
            "model: TOPP along joint waypoints needs a robot whose configuration is a vector \
             space (no free-flyer or spherical joint)",
        ));
    }
    let method = Method::from_name(method).map_err(|e| value_error(format!("method: {e}")))?;
    let discretisation = Discretisation::from_name(discretisation)
        .map_err(|e| value_error(format!("discretisation: {e}")))?;
    if !(1..=1_000_000).contains(&grid) {
        return Err(value_error(format!(
            "grid: the number of stages must be in [1, 1000000], got {grid}"
        )));
    }
    if !(tolerance > 0.0 && tolerance < 1.0) {
        return Err(value_error(format!(
            "tolerance must be in (0, 1) (a relative error), got {tolerance}"
        )));
    }
    let wp = readonly("waypoints", waypoints, &[None, Some(nv)])?;
    let k = wp.shape()[0];
    let waypoints: Vec<Vec<f64>> = wp
        .as_array()
        .rows()
        .into_iter()
        .map(|r| r.iter().copied().collect())
        .collect();
    let problem = WaypointProblem {
        waypoints,
        ss_waypoints: optional_vector("ss", ss, k)?,
        spline: Some(spline.to_string()),
        velocity_limit: optional_vector("velocity_limit", velocity_limit, nv)?,
        torque_limit: optional_vector("torque_limit", torque_limit, nv)?,
        acceleration_limit: optional_vector("acceleration_limit", acceleration_limit, nv)?,
    };
    let robot = model.kernels().eval.dynamics();
    let (path, limits) = problem
        .build(robot)
        .map_err(|e| value_error(e.to_string()))?;
    let options = ToppOptions {
        stages: grid as usize,
        refinement: (!fixed_grid).then_some(Refinement {
            tolerance,
            ..Default::default()
        }),
        method,
        discretisation,
        ..Default::default()
    };
    let result = py.detach(|| solve(robot, &path, &limits, &options));
    match result {
        Ok(solution) => {
            for w in &solution.warnings {
                PyErr::warn(
                    py,
                    &py.get_type::<pyo3::exceptions::PyUserWarning>(),
                    &std::ffi::CString::new(w.as_str()).unwrap_or_default(),
                    // Past `gendyn.topp.solve` to its caller.
                    2,
                )?;
            }
            Ok(ToppResult { solution, path })
        }
        Err(ToppError::Infeasible { s, reason }) => {
            let message = ToppError::Infeasible { s, reason }.to_string();
            let err = InfeasibleError::new_err(message);
            err.value(py).setattr("s", s)?;
            Err(err)
        }
        Err(e) => Err(value_error(e.to_string())),
    }
}

#[pymethods]
impl ToppResult {
    /// Duration of the motion (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.solution.duration
    }

    /// The grid solved on (`s` at the points; stages + 1 of them).
    #[getter]
    fn grid<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(py, &self.solution.s)
    }

    /// `ṡ` at the grid points.
    #[getter]
    fn sd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(py, &self.solution.sd)
    }

    /// `s̈` per stage (constant on each).
    #[getter]
    fn sdd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(py, &self.solution.sdd)
    }

    /// Time at the grid points, from 0.
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(py, &self.solution.t)
    }

    /// Joint torques at the grid points (with the stage starting there), (stages + 1) × nv.
    #[getter]
    fn torques<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let rows = self.solution.s.len();
        let tau = self.solution.torques();
        let cols = tau.len() / rows.max(1);
        Ok(matrix_out(py, tau, rows, cols)?.into_any())
    }

    /// Stages of the grid solved on (after refinement).
    #[getter]
    fn stages(&self) -> usize {
        self.solution.grid.stages
    }

    /// Stages of the starting grid (`grid=`).
    #[getter]
    fn initial_stages(&self) -> usize {
        self.solution.grid.initial_stages
    }

    /// Refinement rounds after the starting grid.
    #[getter]
    fn refinement_rounds(&self) -> usize {
        self.solution.grid.rounds
    }

    /// The duration's estimated discretisation error, relative (`None` on a fixed grid).
    #[getter]
    fn estimated_error(&self) -> Option<f64> {
        self.solution.grid.estimated_error
    }

    /// Whether the estimate met the tolerance (`False` on a fixed grid).
    #[getter]
    fn converged(&self) -> bool {
        self.solution.grid.converged
    }

    /// `"reach"` or `"integrate"`.
    #[getter]
    fn method(&self) -> &'static str {
        self.solution.method().name()
    }

    /// `"interpolation"` or `"collocation"`.
    #[getter]
    fn discretisation(&self) -> &'static str {
        self.solution.discretisation().name()
    }

    /// What the solve noticed without refusing the problem (the path leaving position limits).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.solution.warnings.clone()
    }

    /// The motion sampled at `rate` Hz from t = 0, with a last sample at the end:
    /// `(t, q, qd, qdd)`, `t` of length K and the others K × nv.
    fn resample<'py>(&self, py: Python<'py>, rate: f64) -> PyResult<Bound<'py, PyTuple>> {
        if !(rate.is_finite() && rate > 0.0) {
            return Err(value_error(format!(
                "rate must be a finite number of samples per second > 0, got {rate}"
            )));
        }
        let samples = self.solution.duration * rate;
        if samples > 1e8 {
            return Err(value_error(format!(
                "rate: {rate} Hz over {:.3} s is {samples:.0} samples (at most 1e8)",
                self.solution.duration
            )));
        }
        let timed = self
            .solution
            .resample(&self.path, rate)
            .map_err(|e| value_error(e.to_string()))?;
        let m = &timed.motion;
        let (count, nv) = (m.len(), m.nv());
        tuple(
            py,
            vec![
                vector_out(py, m.times()).into_any(),
                matrix_out(py, m.positions().to_vec(), count, m.nq())?.into_any(),
                matrix_out(py, m.velocities().to_vec(), count, nv)?.into_any(),
                matrix_out(py, m.accelerations().to_vec(), count, nv)?.into_any(),
            ],
        )
    }

    fn __repr__(&self) -> String {
        format!(
            "gendyn.topp.ToppResult(duration={:.6}, stages={}, method={:?}, discretisation={:?})",
            self.solution.duration,
            self.solution.grid.stages,
            self.solution.method().name(),
            self.solution.discretisation().name()
        )
    }
}
