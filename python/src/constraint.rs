//! `gendyn.Constraint` (constraint text derived at run time: the interpreter, no build
//! step) and `gendyn.Tracker` (one step of the exact tracking law on a model and a
//! constraint), NumPy in and out.

use crate::arrays::{copy_vector, store, transpose_into, value_error, vector_out};
use crate::model::{dynamics_error, Model};
use gendyn_codegen::{ConstraintSet, Interpreted};
use gendyn_control::tracking::{Baumgarte, Posture, Tracker as TrackingStep, TrackerOptions};
use gendyn_core::{Constraint as _, ConstraintBuffers, ConstraintState};
use numpy::{PyArray1, PyArrayDyn};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A constraint set `A(q, q̇, t) q̈ = b` derived from text in the constraint language
/// (docs/theory.md §2), interpreted at run time on a model.
#[pyclass(name = "Constraint", module = "gendyn")]
pub struct Constraint {
    set: ConstraintSet,
    interpreted: Interpreted,
    buffers: ConstraintBuffers,
    inputs: Inputs,
}

/// The per-call state of a constraint evaluation: `q`, `q̇`, parameters, references.
#[derive(Clone)]
struct Inputs {
    nq: usize,
    nv: usize,
    rows: usize,
    parameters: Vec<String>,
    q: Vec<f64>,
    v: Vec<f64>,
    params: Vec<f64>,
    reference: [Vec<f64>; 3],
}

impl Inputs {
    fn new(nq: usize, nv: usize, set: &ConstraintSet) -> Self {
        let r = set.references.len();
        Inputs {
            nq,
            nv,
            rows: set.rows.len(),
            parameters: set.parameters.clone(),
            q: vec![0.0; nq],
            v: vec![0.0; nv],
            params: vec![0.0; set.parameters.len()],
            reference: [vec![0.0; r], vec![0.0; r], vec![0.0; r]],
        }
    }

    /// Read `q`, `v`, `t`, the parameters (a dict by name or a sequence in the set's order)
    /// and the reference signals (default zero) into the buffers.
    #[allow(clippy::too_many_arguments)]
    fn load(
        &mut self,
        q: &Bound<'_, PyAny>,
        v: &Bound<'_, PyAny>,
        t: f64,
        params: Option<&Bound<'_, PyAny>>,
        references: [Option<&Bound<'_, PyAny>>; 3],
    ) -> PyResult<()> {
        copy_vector("q", q, self.nq, &mut self.q)?;
        copy_vector("v", v, self.nv, &mut self.v)?;
        if !t.is_finite() {
            return Err(value_error(format!("t: must be finite, got {t}")));
        }
        load_params(&self.parameters, params, &mut self.params)?;
        let r = self.reference[0].len();
        for ((name, given), buffer) in ["reference", "reference_d", "reference_dd"]
            .into_iter()
            .zip(references)
            .zip(self.reference.iter_mut())
        {
            match given {
                Some(x) => copy_vector(name, x, r, buffer)?,
                None => buffer.fill(0.0),
            }
        }
        Ok(())
    }

    fn state(&self, t: f64) -> ConstraintState<'_> {
        ConstraintState::new(&self.q, &self.v, t, &self.params).with_reference(
            &self.reference[0],
            &self.reference[1],
            &self.reference[2],
        )
    }
}

/// Parameter values in the set's order from a dict (every name given once, none unknown)
/// or a sequence of the set's length.
fn load_params(
    names: &[String],
    given: Option<&Bound<'_, PyAny>>,
    out: &mut [f64],
) -> PyResult<()> {
    let listed = || names.join(", ");
    match given {
        None if names.is_empty() => Ok(()),
        None => Err(value_error(format!(
            "params: the constraint has parameters {}: give them as a dict or in that order",
            listed()
        ))),
        Some(d) if d.is_instance_of::<PyDict>() => {
            let d = d.cast::<PyDict>()?;
            let mut seen = vec![false; names.len()];
            for (key, value) in d.iter() {
                let key: String = key
                    .extract()
                    .map_err(|_| PyTypeError::new_err("params: keys must be parameter names"))?;
                let i = names.iter().position(|n| *n == key).ok_or_else(|| {
                    value_error(format!(
                        "params: the constraint has no parameter `{key}` (it has: {})",
                        listed()
                    ))
                })?;
                let x: f64 = value.extract().map_err(|_| {
                    PyTypeError::new_err(format!("params[{key:?}]: expected a real number"))
                })?;
                if !x.is_finite() {
                    return Err(value_error(format!("params[{key:?}]: {x} is not finite")));
                }
                out[i] = x;
                seen[i] = true;
            }
            match seen.iter().position(|s| !s) {
                Some(i) => Err(value_error(format!("params: `{}` is not given", names[i]))),
                None => Ok(()),
            }
        }
        Some(x) => copy_vector("params", x, names.len(), out),
    }
}

/// The terms of a constraint at one state.
#[pyclass(name = "ConstraintTerms", module = "gendyn", frozen)]
pub struct ConstraintTerms {
    rows: usize,
    nv: usize,
    terms: ConstraintBuffers,
}

#[pymethods]
impl ConstraintTerms {
    /// `A`, rows × nv.
    #[getter(A)]
    fn a<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (m, n) = (self.rows, self.nv);
        store(py, None, &[m, n], |t| {
            transpose_into(t, &self.terms.a, m, n)
        })
    }
    /// `b`, one per row.
    #[getter]
    fn b<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(py, &self.terms.b)
    }
    /// `Φ`, one per holonomic row.
    #[getter]
    fn phi<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(py, &self.terms.phi)
    }
    /// `Φ̇ = A_h q̇ + ∂Φ/∂t`, one per holonomic row.
    #[getter]
    fn phi_dot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(py, &self.terms.phi_dot)
    }
    /// `Ψ`, one per nonholonomic row.
    #[getter]
    fn psi<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(py, &self.terms.psi)
    }
}

#[pymethods]
impl Constraint {
    /// Derive the rows of `text` (the constraint language: `position("link").z -
    /// param("z0")`, a `[row, …]` list, `let` bindings) on `model`. A syntax or meaning error
    /// raises `ValueError` with the line, the column and the reason.
    #[new]
    #[pyo3(signature = (model, text, name = "constraint"))]
    fn new(mut model: PyRefMut<'_, Model>, text: &str, name: &str) -> PyResult<Self> {
        let (nq, nv) = (model.nq(), model.nv());
        let generic = model.kernels().eval.model();
        let set = ConstraintSet::from_text(generic, name, text).map_err(value_error)?;
        let interpreted = Interpreted::new(&set);
        let buffers = ConstraintBuffers::new(&interpreted);
        let inputs = Inputs::new(nq, nv, &set);
        Ok(Constraint {
            set,
            interpreted,
            buffers,
            inputs,
        })
    }

    /// Number of rows.
    #[getter]
    fn rows(&self) -> usize {
        self.set.rows.len()
    }

    /// Number of holonomic rows (first; `Φ(q, t) = 0`).
    #[getter]
    fn holonomic_rows(&self) -> usize {
        self.set.holonomic
    }

    /// The rows' source text.
    #[getter]
    fn row_sources(&self) -> Vec<String> {
        self.set.rows.iter().map(|r| r.source.clone()).collect()
    }

    /// The parameters, in the order a sequence of values takes them.
    #[getter]
    fn parameters(&self) -> Vec<String> {
        self.set.parameters.clone()
    }

    /// The reference-signal components, in the order `reference=` takes them.
    #[getter]
    fn references(&self) -> Vec<String> {
        self.set.references.clone()
    }

    /// `A, b, Φ, Φ̇, Ψ` at `(q, v, t)`: `params` by name (a dict) or in order; `reference`,
    /// `reference_d`, `reference_dd` the reference signals and their derivatives (default 0).
    #[pyo3(signature = (q, v, t = 0.0, params = None, reference = None, reference_d = None, reference_dd = None))]
    #[allow(clippy::too_many_arguments)]
    fn evaluate(
        &mut self,
        q: &Bound<'_, PyAny>,
        v: &Bound<'_, PyAny>,
        t: f64,
        params: Option<&Bound<'_, PyAny>>,
        reference: Option<&Bound<'_, PyAny>>,
        reference_d: Option<&Bound<'_, PyAny>>,
        reference_dd: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<ConstraintTerms> {
        self.inputs
            .load(q, v, t, params, [reference, reference_d, reference_dd])?;
        self.interpreted
            .evaluate(&self.inputs.state(t), &mut self.buffers.terms())
            .map_err(dynamics_error)?;
        Ok(ConstraintTerms {
            rows: self.set.rows.len(),
            nv: self.inputs.nv,
            terms: self.buffers.clone(),
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "gendyn.Constraint({:?}, rows={}, holonomic={}, parameters={:?}, references={:?})",
            self.set.name,
            self.set.rows.len(),
            self.set.holonomic,
            self.set.parameters,
            self.set.references
        )
    }
}

/// `posture=`: a name (`"damping"`) or a rest configuration.
#[derive(FromPyObject)]
pub enum PostureArg {
    /// A named objective.
    Name(String),
    /// Hold this configuration in the null space (PD).
    Rest(Vec<f64>),
}

/// The exact tracking law (docs/theory.md §3, the Moore–Penrose set of all tracking
/// controllers) as one control step on a model and a constraint: `τ` making `A q̈ = b`
/// hold, with optional Baumgarte stabilisation and a posture objective in the null space.
#[pyclass(name = "Tracker", module = "gendyn")]
pub struct Tracker {
    model: Py<Model>,
    interpreted: Interpreted,
    step: TrackingStep,
    inputs: Inputs,
}

#[pymethods]
impl Tracker {
    /// A tracker for `model` and `constraint`. `baumgarte`: `ω` (1/s) of critically damped
    /// stabilisation (0: none, the continuous-time law; a sampled loop wants about rate/50).
    /// `posture`: `"damping"` (default: damp the null-space motion), `None` (no secondary
    /// objective), or a rest configuration to hold in the null space. `compensate_null_space`: apply `h` as the
    /// known torque so the posture holds the redundant joints against gravity.
    #[new]
    #[pyo3(signature = (
        model, constraint, baumgarte = 0.0,
        posture = Some(PostureArg::Name("damping".into())), compensate_null_space = false
    ), text_signature = "(model, constraint, baumgarte=0.0, posture='damping', compensate_null_space=False)")]
    fn new(
        py: Python<'_>,
        model: Py<Model>,
        constraint: PyRef<'_, Constraint>,
        baumgarte: f64,
        posture: Option<PostureArg>,
        compensate_null_space: bool,
    ) -> PyResult<Self> {
        let mut m = model.borrow_mut(py);
        let (nq, nv) = (m.nq(), m.nv());
        if (constraint.inputs.nq, constraint.inputs.nv) != (nq, nv) {
            return Err(value_error(format!(
                "constraint: derived on a model with nq = {}, nv = {}; this one has nq = {nq}, nv = {nv}",
                constraint.inputs.nq, constraint.inputs.nv
            )));
        }
        let posture = match posture {
            None => None,
            Some(PostureArg::Name(s)) if s == "damping" => Some(Posture::damping()),
            Some(PostureArg::Name(s)) => {
                return Err(value_error(format!(
                    "posture: `{s}` is not \"damping\", None or a rest configuration"
                )))
            }
            Some(PostureArg::Rest(rest)) if rest.len() != nv => {
                return Err(value_error(format!(
                    "posture: expected shape ({nv},), got ({},)",
                    rest.len()
                )))
            }
            Some(PostureArg::Rest(rest)) => Some(Posture::pd(rest)),
        };
        if !(baumgarte.is_finite() && baumgarte >= 0.0) {
            return Err(value_error(format!(
                "baumgarte: ω must be finite and ≥ 0 (1/s), got {baumgarte}"
            )));
        }
        let options = TrackerOptions {
            baumgarte: Baumgarte::critically_damped(baumgarte),
            posture,
            compensate_null_space,
            ..Default::default()
        };
        let interpreted = constraint.interpreted.clone();
        let step = TrackingStep::new(m.kernels().eval.dynamics(), &interpreted, options)
            .map_err(dynamics_error)?;
        drop(m);
        Ok(Tracker {
            model,
            interpreted,
            step,
            inputs: constraint.inputs.clone(),
        })
    }

    /// The torque `τ` (nv) at the robot's state `(q, v)` and time `t`; parameters and
    /// references as `Constraint.evaluate` takes them. `out=` fills an array instead.
    #[pyo3(signature = (q, v, t = 0.0, params = None, reference = None, reference_d = None, reference_dd = None, out = None))]
    #[allow(clippy::too_many_arguments)]
    fn control<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        t: f64,
        params: Option<&Bound<'py, PyAny>>,
        reference: Option<&Bound<'py, PyAny>>,
        reference_d: Option<&Bound<'py, PyAny>>,
        reference_dd: Option<&Bound<'py, PyAny>>,
        out: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        self.inputs
            .load(q, v, t, params, [reference, reference_d, reference_dd])?;
        let mut model = self.model.borrow_mut(py);
        let robot = model.kernels().eval.dynamics();
        let tau = self
            .step
            .control(robot, &mut self.interpreted, &self.inputs.state(t))
            .map_err(dynamics_error)?;
        let nv = self.inputs.nv;
        store(py, out, &[nv], |o| o.copy_from_slice(&tau[..nv]))
    }

    /// `A q̈ − b` of the law's acceleration after the last step (zero when the task is
    /// consistent).
    #[getter]
    fn residual<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(py, self.step.law().residual())
    }

    /// The rank of `A M⁻¹ᐟ²` found in the last step (rows − rank constraints were
    /// redundant or conflicting).
    #[getter]
    fn rank(&self) -> usize {
        self.step.law().rank()
    }

    /// The acceleration `q̈` the last step's torque gives (nv).
    #[getter]
    fn acceleration<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(py, self.step.law().acceleration())
    }

    /// The constraint terms of the last step (`A` rows × nv).
    #[getter]
    fn terms(&self) -> PyResult<ConstraintTerms> {
        Ok(ConstraintTerms {
            rows: self.inputs.rows,
            nv: self.inputs.nv,
            terms: self.step.terms().clone(),
        })
    }
}
