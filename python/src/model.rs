//! `gendyn.Model`: one robot's dynamics behind Pinocchio-like method names, NumPy in and
//! out. A shipped robot answers from its generated kernels (`mass_matrix`, `rnea`, `aba`,
//! the RNEA and ABA derivatives, …, and the WORLD kinematics of its generated links); a URDF
//! loaded at run time from the generic model (`gendyn_core::ModelDynamics`). Both check their
//! inputs the same way.

use crate::arrays::{
    copy_vector, matrix_out, readonly, store, tensor_out, transpose_into, tuple, value_error,
    vector_out,
};
use gendyn_core::dynamics::check_input;
use gendyn_core::{Dynamics, DynamicsError, JacobianFrame, ModelDynamics, Root, UrdfOptions};
use gendyn_robots::ShippedRobot;
use numpy::{PyArray1, PyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyUserWarning;
use pyo3::prelude::*;
use rayon::prelude::*;
use std::borrow::Cow;
use std::sync::Mutex;

/// A library error as Python's `ValueError`, its message the CLI's.
pub fn dynamics_error(e: DynamicsError) -> PyErr {
    value_error(e.to_string())
}

/// The evaluators of one robot.
pub struct Evaluators<'a> {
    /// The generated kernels of a shipped robot.
    generated: Option<Box<dyn Dynamics + Send>>,
    /// The generic model (every robot: what generated robots do not have kernels for);
    /// borrowed by a batch's per-thread evaluators and cloned only if a row needs it.
    generic: Cow<'a, ModelDynamics>,
}

impl Evaluators<'_> {
    /// The fastest evaluator: the generated kernels, else the generic model.
    pub fn dynamics(&mut self) -> &mut (dyn Dynamics + Send) {
        match self.generated.as_mut() {
            Some(g) => g.as_mut(),
            None => self.generic.to_mut(),
        }
    }

    /// The generic model.
    pub fn generic(&mut self) -> &mut ModelDynamics {
        self.generic.to_mut()
    }

    /// The generic model's `Model`.
    pub fn model(&self) -> &gendyn_core::Model {
        self.generic.model()
    }

    /// `f` on the generated kernels, or on the generic model when there are none or the
    /// robot was generated without that kernel (Talos has no Coriolis kernel).
    fn run<T>(
        &mut self,
        mut f: impl FnMut(&mut dyn Dynamics) -> Result<T, DynamicsError>,
    ) -> Result<T, DynamicsError> {
        if let Some(g) = self.generated.as_mut() {
            match f(g.as_mut()) {
                Err(DynamicsError::KernelNotGenerated { .. }) => {}
                result => return result,
            }
        }
        f(self.generic.to_mut())
    }
}

/// The evaluators and the per-call argument buffers (Pinocchio's `Data`).
pub struct Kernels {
    /// The evaluators.
    pub eval: Evaluators<'static>,
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    out: Vec<f64>,
    out2: Vec<f64>,
}

/// A robot's rigid-body dynamics: `M(q) q̈ + h(q, q̇) = τ`.
///
/// `Model.from_urdf(path)` reads any URDF the `gendyn` CLI accepts (the generic model);
/// `gendyn.robots.panda()` and the other shipped robots have generated kernels behind the
/// same methods. Arrays are float64 NumPy arrays (lists and other real dtypes are
/// converted); matrices are C-ordered. Every method that returns an array takes an
/// optional `out=` array of the result's shape to fill instead of allocating.
#[pyclass(name = "Model", module = "gendyn")]
pub struct Model {
    kernels: Mutex<Kernels>,
    shipped: Option<&'static ShippedRobot>,
    name: String,
    nq: usize,
    nv: usize,
}

impl Model {
    fn new(
        model: gendyn_core::Model,
        shipped: Option<&'static ShippedRobot>,
        name: String,
    ) -> Self {
        let (nq, nv) = (model.nq(), model.nv());
        Model {
            kernels: Mutex::new(Kernels {
                eval: Evaluators {
                    generated: shipped.map(|s| (s.generated)()),
                    generic: Cow::Owned(ModelDynamics::new(model)),
                },
                q: vec![0.0; nq],
                v: vec![0.0; nv],
                a: vec![0.0; nv],
                out: vec![0.0; 12 + 6 * nv + nv * nv],
                out2: vec![0.0; nv * nv],
            }),
            shipped,
            name,
            nq,
            nv,
        }
    }

    /// The evaluators (exclusive: Python's borrow of `self` is).
    pub fn kernels(&mut self) -> &mut Kernels {
        self.kernels.get_mut().unwrap_or_else(|e| e.into_inner())
    }

    /// Number of configuration entries.
    pub fn nq(&self) -> usize {
        self.nq
    }

    /// Number of velocities.
    pub fn nv(&self) -> usize {
        self.nv
    }

    /// Copy `q` (nq), and optionally `v`, `a` (nv), into the argument buffers.
    fn arguments(
        &mut self,
        q: &Bound<'_, PyAny>,
        v: Option<(&str, &Bound<'_, PyAny>)>,
        a: Option<(&str, &Bound<'_, PyAny>)>,
    ) -> PyResult<&mut Kernels> {
        let (nq, nv) = (self.nq, self.nv);
        let k = self.kernels();
        copy_vector("q", q, nq, &mut k.q)?;
        if let Some((name, v)) = v {
            copy_vector(name, v, nv, &mut k.v)?;
        }
        if let Some((name, a)) = a {
            copy_vector(name, a, nv, &mut k.a)?;
        }
        Ok(k)
    }

    /// A vector result of `nv` entries computed by `f` into a buffer, then into a new array
    /// or `out`.
    fn vector_result<'py>(
        &mut self,
        py: Python<'py>,
        out: Option<Bound<'py, PyAny>>,
        values: impl FnOnce(&mut Kernels) -> Result<(), DynamicsError>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nv = self.nv;
        let k = self.kernels();
        values(k).map_err(dynamics_error)?;
        store(py, out, &[nv], |t| t.copy_from_slice(&k.out[..nv]))
    }

    /// An `nv × nv` (column-major in the buffer) result, likewise.
    fn matrix_result<'py>(
        &mut self,
        py: Python<'py>,
        out: Option<Bound<'py, PyAny>>,
        values: impl FnOnce(&mut Kernels) -> Result<(), DynamicsError>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nv = self.nv;
        let k = self.kernels();
        values(k).map_err(dynamics_error)?;
        store(py, out, &[nv, nv], |t| {
            transpose_into(t, &k.out[..nv * nv], nv, nv)
        })
    }

    /// Placement (12 values) and, when `jacobian` is given, the 6×nv Jacobian of `link` in
    /// `frame`, into `k.out` (placement first, then the Jacobian column-major). The
    /// generated kinematics answer for a fixed-base shipped robot's generated links in the
    /// WORLD frame; the generic model for everything else.
    fn kinematics(&mut self, link: &str, jacobian: Option<JacobianFrame>) -> PyResult<()> {
        let (nq, nv) = (self.nq, self.nv);
        let shipped = self.shipped;
        let k = self.kernels();
        check_input("q", &k.q, nq).map_err(dynamics_error)?;
        if let Some(robot) = shipped {
            if robot.is_fixed_base()
                && matches!(jacobian, None | Some(JacobianFrame::World))
                && robot.generated_links.contains(&link)
            {
                let out = &mut k.out[..12 + 6 * nv];
                if (robot.link_kinematics)(link, &k.q, out) {
                    return Ok(());
                }
            }
        }
        let placement = k
            .eval
            .generic()
            .link_placement(&k.q, link)
            .map_err(dynamics_error)?;
        k.out[..12].copy_from_slice(&placement.to_array());
        if let Some(frame) = jacobian {
            let tail = &mut k.out[12..];
            k.eval
                .generic()
                .link_jacobian(&k.q, link, [0.0; 3], frame, &mut tail[..6 * nv])
                .map_err(dynamics_error)?;
        }
        Ok(())
    }
}

fn jacobian_frame(frame: &str) -> PyResult<JacobianFrame> {
    match frame.to_ascii_lowercase().as_str() {
        "world" => Ok(JacobianFrame::World),
        "local" => Ok(JacobianFrame::Local),
        "local_world_aligned" => Ok(JacobianFrame::LocalWorldAligned),
        _ => Err(value_error(format!(
            "frame: `{frame}` is not one of world, local, local_world_aligned"
        ))),
    }
}

/// Which batch kernel to run per row.
#[derive(Clone, Copy)]
enum BatchKernel {
    Rnea,
    Aba,
    MassMatrix,
}

#[pymethods]
impl Model {
    /// Load a URDF file (the generic model). `floating_base=True` attaches the root link by
    /// a free-flyer joint (legged robots, humanoids; `q` then starts with the base position
    /// and unit quaternion `x, y, z, w`). `repair_inertia=True` uses the nearest positive
    /// semi-definite tensor for inertia tensors that are indefinite beyond the loader's
    /// tolerance. The loader's warnings are issued as Python `UserWarning`s.
    #[staticmethod]
    #[pyo3(signature = (path, floating_base = false, repair_inertia = false))]
    fn from_urdf(
        py: Python<'_>,
        path: std::path::PathBuf,
        floating_base: bool,
        repair_inertia: bool,
    ) -> PyResult<Model> {
        let root = if floating_base {
            Root::FreeFlyer
        } else {
            Root::Fixed
        };
        let model = gendyn_core::Model::from_urdf_file_with_options(
            &path,
            root,
            UrdfOptions { repair_inertia },
        )
        .map_err(|e| value_error(e.to_string()))?;
        for w in model.warnings() {
            PyErr::warn(
                py,
                &py.get_type::<PyUserWarning>(),
                &std::ffi::CString::new(format!("{}: {w}", path.display())).unwrap_or_default(),
                1,
            )?;
        }
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        Ok(Model::new(model, None, name))
    }

    /// A shipped robot by name, with its generated kernels (`gendyn.robots` has one function
    /// per robot).
    #[staticmethod]
    fn shipped(name: &str) -> PyResult<Model> {
        let robot = gendyn_robots::by_name(name).ok_or_else(|| {
            let all: Vec<&str> = gendyn_robots::ALL.iter().map(|r| r.name).collect();
            value_error(format!(
                "no shipped robot `{name}` (there are: {})",
                all.join(", ")
            ))
        })?;
        let model = robot.model().map_err(|e| value_error(e.to_string()))?;
        Ok(Model::new(model, Some(robot), robot.name.to_string()))
    }

    /// The robot's name (the shipped name, or the URDF file's stem).
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// Number of configuration entries (the length of `q`).
    #[getter(nq)]
    fn py_nq(&self) -> usize {
        self.nq
    }

    /// Number of velocities (the length of `v`, `a`, `tau`).
    #[getter(nv)]
    fn py_nv(&self) -> usize {
        self.nv
    }

    /// Whether generated kernels answer (a shipped robot) rather than the generic model.
    #[getter]
    fn is_generated(&self) -> bool {
        self.shipped.is_some()
    }

    /// The joints with coordinates, in coordinate order.
    #[getter]
    fn joint_names(&mut self) -> Vec<String> {
        let k = self.kernels();
        k.eval
            .generic()
            .model()
            .joints()
            .iter()
            .map(|j| j.name.clone())
            .collect()
    }

    /// The name of the joint that owns each velocity entry (`nv` names).
    #[getter]
    fn velocity_names(&mut self) -> Vec<String> {
        let nv = self.nv;
        let k = self.kernels();
        (0..nv)
            .map(|i| k.eval.dynamics().joint_name(i).to_string())
            .collect()
    }

    /// Lower position limit per configuration entry (`-inf` where none: continuous joints,
    /// free-flyers, quaternions).
    #[getter]
    fn lower_position_limit<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(py, &self.position_limits().0)
    }

    /// Upper position limit per configuration entry (`inf` where none).
    #[getter]
    fn upper_position_limit<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(py, &self.position_limits().1)
    }

    /// Velocity limit per velocity entry (the URDF's; 0 where the file gives none).
    #[getter]
    fn velocity_limit<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let nv = self.nv;
        let k = self.kernels();
        let v: Vec<f64> = (0..nv)
            .map(|i| k.eval.dynamics().joint_limits(i).velocity)
            .collect();
        vector_out(py, &v)
    }

    /// Effort (torque or force) limit per velocity entry (the URDF's; 0 where none).
    #[getter]
    fn effort_limit<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let nv = self.nv;
        let k = self.kernels();
        let v: Vec<f64> = (0..nv)
            .map(|i| k.eval.dynamics().joint_limits(i).effort)
            .collect();
        vector_out(py, &v)
    }

    /// The neutral configuration (zeros; identity quaternions).
    fn neutral<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let k = self.kernels();
        vector_out(py, &gendyn_core::configuration::neutral(k.eval.model()))
    }

    /// A random configuration within the position limits (uniform; ±π where a joint has
    /// none; a uniformly random unit quaternion), from the seeded sampler.
    #[pyo3(signature = (seed = 0))]
    fn random_configuration<'py>(
        &mut self,
        py: Python<'py>,
        seed: u64,
    ) -> Bound<'py, PyArray1<f64>> {
        let k = self.kernels();
        let mut rng = gendyn_core::random::SplitMix64::new(seed);
        vector_out(
            py,
            &gendyn_core::configuration::random_configuration(k.eval.model(), &mut rng),
        )
    }

    /// `q` with every quaternion scaled to unit norm (Pinocchio's `normalize`); the
    /// methods refuse configurations whose quaternions are not unit.
    fn normalize<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let nq = self.nq;
        let k = self.arguments(q, None, None)?;
        check_input("q", &k.q, nq).map_err(dynamics_error)?;
        gendyn_core::configuration::normalize(k.eval.model(), &mut k.q).map_err(dynamics_error)?;
        Ok(vector_out(py, &k.q))
    }

    /// `q ⊕ v`: the configuration reached from `q` by moving along the tangent vector `v`
    /// for unit time (Pinocchio's `integrate`; on a free-flyer, `v` in the base frame).
    fn integrate<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let nq = self.nq;
        let k = self.arguments(q, Some(("v", v)), None)?;
        let nv = k.v.len();
        check_input("q", &k.q, nq)
            .and_then(|()| check_input("v", &k.v, nv))
            .and_then(|()| {
                gendyn_core::configuration::integrate(k.eval.model(), &k.q, &k.v, &mut k.out[..nq])
            })
            .and_then(|()| gendyn_core::constraint::check_result("q", &k.out[..nq]))
            .map_err(dynamics_error)?;
        Ok(vector_out(py, &k.out[..nq]))
    }

    /// `q1 ⊖ q0`: the tangent vector `v` with `q0 ⊕ v = q1` (Pinocchio's `difference`).
    fn difference<'py>(
        &mut self,
        py: Python<'py>,
        q0: &Bound<'py, PyAny>,
        q1: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (nq, nv) = (self.nq, self.nv);
        let k = self.kernels();
        copy_vector("q0", q0, nq, &mut k.q)?;
        let mut second = vec![0.0; nq];
        copy_vector("q1", q1, nq, &mut second)?;
        check_input("q0", &k.q, nq)
            .and_then(|()| check_input("q1", &second, nq))
            .and_then(|()| {
                gendyn_core::configuration::difference(
                    k.eval.model(),
                    &k.q,
                    &second,
                    &mut k.out[..nv],
                )
            })
            .and_then(|()| gendyn_core::constraint::check_result("v", &k.out[..nv]))
            .map_err(dynamics_error)?;
        Ok(vector_out(py, &k.out[..nv]))
    }

    /// The joint-space inertia matrix `M(q)` (full, symmetric; Pinocchio's `crba` fills only
    /// the upper triangle).
    #[pyo3(signature = (q, out = None))]
    fn mass_matrix<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nv = self.nv;
        self.arguments(q, None, None)?;
        self.matrix_result(py, out, |k| {
            let (q, m) = (&k.q, &mut k.out[..nv * nv]);
            k.eval.run(|d| d.mass_matrix(q, m))
        })
    }

    /// Inverse dynamics `τ = M(q) a + h(q, v)` (RNEA).
    #[pyo3(signature = (q, v, a, out = None))]
    fn rnea<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        a: &Bound<'py, PyAny>,
        out: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nv = self.nv;
        self.arguments(q, Some(("v", v)), Some(("a", a)))?;
        self.vector_result(py, out, |k| {
            let tau = &mut k.out[..nv];
            k.eval.run(|d| d.inverse_dynamics(&k.q, &k.v, &k.a, tau))
        })
    }

    /// The nonlinear effects `h(q, v) = C(q, v) v + g(q)`.
    #[pyo3(signature = (q, v, out = None))]
    fn nonlinear_effects<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        out: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nv = self.nv;
        self.arguments(q, Some(("v", v)), None)?;
        self.vector_result(py, out, |k| {
            let h = &mut k.out[..nv];
            k.eval.run(|d| d.nonlinear_effects(&k.q, &k.v, h))
        })
    }

    /// The generalized gravity `g(q)`.
    #[pyo3(signature = (q, out = None))]
    fn gravity<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nv = self.nv;
        self.arguments(q, None, None)?;
        self.vector_result(py, out, |k| {
            let g = &mut k.out[..nv];
            k.eval.run(|d| d.gravity_torque(&k.q, g))
        })
    }

    /// Forward dynamics `a = M(q)⁻¹ (τ − h(q, v))` (ABA).
    #[pyo3(signature = (q, v, tau, out = None))]
    fn aba<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        out: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nv = self.nv;
        self.arguments(q, Some(("v", v)), Some(("tau", tau)))?;
        self.vector_result(py, out, |k| {
            let qdd = &mut k.out[..nv];
            k.eval.run(|d| d.forward_dynamics(&k.q, &k.v, &k.a, qdd))
        })
    }

    /// The Coriolis matrix `C(q, v)` in Christoffel form (`Ṁ − 2C` skew; Pinocchio's
    /// `computeCoriolisMatrix`).
    #[pyo3(signature = (q, v, out = None))]
    fn coriolis<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        out: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nv = self.nv;
        self.arguments(q, Some(("v", v)), None)?;
        self.matrix_result(py, out, |k| {
            let c = &mut k.out[..nv * nv];
            k.eval.run(|d| d.coriolis_matrix(&k.q, &k.v, c))
        })
    }

    /// The placement of `link` at `q` in the root frame, as a 4×4 homogeneous matrix
    /// (`[[R, p], [0, 1]]`, Pinocchio's `oMf[...].homogeneous`).
    fn frame_placement<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        link: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.arguments(q, None, None)?;
        self.kinematics(link, None)?;
        let x = &self.kernels().out[..12];
        let h = vec![
            x[0], x[1], x[2], x[9], x[3], x[4], x[5], x[10], x[6], x[7], x[8], x[11], 0.0, 0.0,
            0.0, 1.0,
        ];
        Ok(matrix_out(py, h, 4, 4)?.into_any())
    }

    /// The 6×nv Jacobian of `link` (rows `[v; ω]`) at `q` in `frame`: `"world"` (the
    /// body's spatial velocity at the root origin, Pinocchio's WORLD), `"local"` or
    /// `"local_world_aligned"`.
    #[pyo3(signature = (q, link, frame = "world", out = None))]
    fn jacobian<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        link: &str,
        frame: &str,
        out: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nv = self.nv;
        let frame = jacobian_frame(frame)?;
        self.arguments(q, None, None)?;
        self.kinematics(link, Some(frame))?;
        let j = &self.kernels().out[12..12 + 6 * nv];
        store(py, out, &[6, nv], |t| transpose_into(t, j, 6, nv))
    }

    /// The partial derivatives of inverse dynamics at `(q, v, a)`: `(dtau_dq, dtau_dv,
    /// dtau_da)`, each nv×nv, `dtau_dq` in the tangent space, `dtau_da = M(q)` (Pinocchio's
    /// `computeRNEADerivatives`).
    fn rnea_derivatives<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        a: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let nv = self.nv;
        let k = self.arguments(q, Some(("v", v)), Some(("a", a)))?;
        let n2 = nv * nv;
        k.eval
            .run(|d| {
                d.inverse_dynamics_derivatives(
                    &k.q,
                    &k.v,
                    &k.a,
                    &mut k.out[..n2],
                    &mut k.out2[..n2],
                )
            })
            .map_err(dynamics_error)?;
        let transpose = |x: &[f64]| -> Vec<f64> {
            let mut t = vec![0.0; n2];
            transpose_into(&mut t, x, nv, nv);
            t
        };
        let dtau_dq = transpose(&k.out[..n2]);
        let dtau_dv = transpose(&k.out2[..n2]);
        k.eval
            .generic()
            .mass_matrix(&k.q, &mut k.out[..n2])
            .map_err(dynamics_error)?;
        let m = transpose(&k.out[..n2]);
        tuple(
            py,
            vec![
                matrix_out(py, dtau_dq, nv, nv)?.into_any(),
                matrix_out(py, dtau_dv, nv, nv)?.into_any(),
                matrix_out(py, m, nv, nv)?.into_any(),
            ],
        )
    }

    /// The partial derivatives of forward dynamics at `(q, v, tau)`: `(ddq_dq, ddq_dv,
    /// ddq_dtau)`, each nv×nv, `ddq_dq` in the tangent space, `ddq_dtau = M(q)⁻¹`
    /// (Pinocchio's `computeABADerivatives`).
    fn aba_derivatives<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let nv = self.nv;
        let k = self.arguments(q, Some(("v", v)), Some(("tau", tau)))?;
        let n2 = nv * nv;
        let mut minv = vec![0.0; n2];
        k.eval
            .run(|d| {
                d.forward_dynamics_derivatives(
                    &k.q,
                    &k.v,
                    &k.a,
                    &mut k.out[..n2],
                    &mut k.out2[..n2],
                    &mut minv,
                )
            })
            .map_err(dynamics_error)?;
        let arrays = [&k.out[..n2], &k.out2[..n2], &minv[..]]
            .iter()
            .map(|m| {
                let mut t = vec![0.0; n2];
                transpose_into(&mut t, m, nv, nv);
                Ok(matrix_out(py, t, nv, nv)?.into_any())
            })
            .collect::<PyResult<Vec<_>>>()?;
        tuple(py, arrays)
    }

    /// The centre of mass at `q` (root frame; the world-fixed root body left out, as in
    /// Pinocchio).
    fn center_of_mass<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let k = self.arguments(q, None, None)?;
        let c = k
            .eval
            .run(|d| d.center_of_mass(&k.q, None))
            .map_err(dynamics_error)?;
        Ok(vector_out(py, &c))
    }

    /// Kinetic energy `½ vᵀ M(q) v`.
    fn kinetic_energy(&mut self, q: &Bound<'_, PyAny>, v: &Bound<'_, PyAny>) -> PyResult<f64> {
        let k = self.arguments(q, Some(("v", v)), None)?;
        k.eval
            .generic()
            .kinetic_energy(&k.q, &k.v)
            .map_err(dynamics_error)
    }

    /// Potential energy in gravity (zero at the root origin's height).
    fn potential_energy(&mut self, q: &Bound<'_, PyAny>) -> PyResult<f64> {
        let k = self.arguments(q, None, None)?;
        k.eval
            .generic()
            .potential_energy(&k.q)
            .map_err(dynamics_error)
    }

    /// RNEA over a batch: rows of `Q` (N×nq), `V`, `A` (N×nv) → `τ` (N×nv). The GIL is
    /// released and the rows are spread over the cores.
    fn rnea_batch<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        a: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.batch(py, BatchKernel::Rnea, q, Some(("V", v)), Some(("A", a)))
    }

    /// ABA over a batch: rows of `Q` (N×nq), `V`, `TAU` (N×nv) → accelerations (N×nv); GIL
    /// released, rows over the cores.
    fn aba_batch<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.batch(py, BatchKernel::Aba, q, Some(("V", v)), Some(("TAU", tau)))
    }

    /// `M(q)` over a batch: rows of `Q` (N×nq) → N×nv×nv; GIL released, rows over the cores.
    fn mass_matrix_batch<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.batch(py, BatchKernel::MassMatrix, q, None, None)
    }

    fn __repr__(&self) -> String {
        format!(
            "gendyn.Model({:?}, nq={}, nv={}, {})",
            self.name,
            self.nq,
            self.nv,
            if self.shipped.is_some() {
                "generated kernels"
            } else {
                "generic model"
            }
        )
    }
}

/// The rows of a batch argument as one row-major slice: read in place where NumPy's layout
/// is that already, else one copy. (`as_slice` also accepts Fortran order, whose rows are
/// not contiguous.)
fn flat<'a>(x: &'a numpy::PyReadonlyArrayDyn<'_, f64>) -> Cow<'a, [f64]> {
    match x.as_slice() {
        Ok(s) if x.is_c_contiguous() => Cow::Borrowed(s),
        _ => Cow::Owned(x.as_array().iter().copied().collect()),
    }
}

/// Row `r` of a flat `rows × n` batch argument (empty when the kernel has no such argument).
fn row(x: Option<&[f64]>, r: usize, n: usize) -> &[f64] {
    x.map_or(&[][..], |x| &x[r * n..(r + 1) * n])
}

impl Model {
    fn position_limits(&mut self) -> (Vec<f64>, Vec<f64>) {
        let nq = self.nq;
        let k = self.kernels();
        let mut lower = vec![f64::NEG_INFINITY; nq];
        let mut upper = vec![f64::INFINITY; nq];
        for j in k.eval.model().joints() {
            if j.nq() == 1 {
                lower[j.idx_q] = j.limits.lower;
                upper[j.idx_q] = j.limits.upper;
            }
        }
        (lower, upper)
    }

    /// One kernel over the rows of `Q` (and `V`, `A`), in parallel with the GIL released.
    /// Inputs are checked for finiteness first, row by row, so the error names the first
    /// bad row whatever the thread schedule.
    fn batch<'py>(
        &mut self,
        py: Python<'py>,
        kernel: BatchKernel,
        q: &Bound<'py, PyAny>,
        v: Option<(&str, &Bound<'py, PyAny>)>,
        a: Option<(&str, &Bound<'py, PyAny>)>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (nq, nv) = (self.nq, self.nv);
        let q = readonly("Q", q, &[None, Some(nq)])?;
        let rows = q.shape()[0];
        let second = |x: Option<(&str, &Bound<'py, PyAny>)>| -> PyResult<_> {
            x.map(|(name, x)| {
                let view = readonly(name, x, &[None, Some(nv)])?;
                if view.shape()[0] != rows {
                    return Err(value_error(format!(
                        "{name}: has {} rows, Q has {rows}",
                        view.shape()[0]
                    )));
                }
                Ok(view)
            })
            .transpose()
        };
        let (v, a) = (second(v)?, second(a)?);
        let qs = flat(&q);
        let vs = v.as_ref().map(flat);
        let as_ = a.as_ref().map(flat);
        let (qs, vs, as_) = (&*qs, vs.as_deref(), as_.as_deref());
        let width = match kernel {
            BatchKernel::MassMatrix => nv * nv,
            _ => nv,
        };
        // One vectorisable pass over everything; the row-by-row check that names the first
        // bad row only when it fails.
        let all_finite = [Some(qs), vs, as_]
            .iter()
            .flatten()
            .all(|x| x.iter().all(|v| v.is_finite()));
        if !all_finite {
            for r in 0..rows {
                check_input("Q", &qs[r * nq..(r + 1) * nq], nq)
                    .and_then(|()| check_input("V", row(vs, r, nv), row(vs, r, nv).len()))
                    .and_then(|()| {
                        let name = if matches!(kernel, BatchKernel::Aba) {
                            "TAU"
                        } else {
                            "A"
                        };
                        check_input(name, row(as_, r, nv), row(as_, r, nv).len())
                    })
                    .map_err(|e| value_error(format!("row {r}: {e}")))?;
            }
        }
        let mut results = vec![0.0; rows * width];
        let shipped = self.shipped;
        let generic: &ModelDynamics = &self.kernels().eval.generic;
        // A few blocks of rows per thread, each with its own evaluators (cloning the generic
        // model per block, not per row).
        let block = rows.div_ceil(4 * rayon::current_num_threads()).max(1);
        let outcome: Result<(), (usize, DynamicsError)> = py.detach(|| {
            results
                .par_chunks_mut(block * width)
                .enumerate()
                .try_for_each(|(b, outputs)| {
                    let mut d = Evaluators {
                        generated: shipped.map(|r| (r.generated)()),
                        generic: Cow::Borrowed(generic),
                    };
                    // The block through the trait's batch methods (SIMD lanes where the
                    // robot has batch kernels); if it errs, row by row to name the row.
                    let (r0, here) = (b * block, outputs.len() / width);
                    let q = &qs[r0 * nq..(r0 + here) * nq];
                    let v = vs.map_or(&[][..], |x| &x[r0 * nv..(r0 + here) * nv]);
                    let a = as_.map_or(&[][..], |x| &x[r0 * nv..(r0 + here) * nv]);
                    // M's column-major results before the transpose (M only).
                    let mass = matches!(kernel, BatchKernel::MassMatrix);
                    let mut m = vec![0.0; if mass { here * nv * nv } else { 0 }];
                    let batch = match kernel {
                        BatchKernel::Rnea => d.run(|d| d.inverse_dynamics_batch(q, v, a, outputs)),
                        BatchKernel::Aba => d.run(|d| d.forward_dynamics_batch(q, v, a, outputs)),
                        BatchKernel::MassMatrix => d.run(|d| d.mass_matrix_batch(q, &mut m)),
                    };
                    if batch.is_ok() {
                        if mass {
                            for (out, m) in outputs.chunks_mut(width).zip(m.chunks(width)) {
                                transpose_into(out, m, nv, nv);
                            }
                        }
                        return Ok(());
                    }
                    let m = &mut vec![0.0; if mass { nv * nv } else { 0 }];
                    for (i, out) in outputs.chunks_mut(width).enumerate() {
                        let r = r0 + i;
                        let q = &qs[r * nq..(r + 1) * nq];
                        let (v, a) = (row(vs, r, nv), row(as_, r, nv));
                        let result = match kernel {
                            BatchKernel::Rnea => d.run(|d| d.inverse_dynamics(q, v, a, out)),
                            BatchKernel::Aba => d.run(|d| d.forward_dynamics(q, v, a, out)),
                            BatchKernel::MassMatrix => d
                                .run(|d| d.mass_matrix(q, m))
                                .map(|()| transpose_into(out, m, nv, nv)),
                        };
                        result.map_err(|e| (r, e))?;
                    }
                    batch.map_err(|e| (r0, e))
                })
        });
        outcome.map_err(|(r, e)| value_error(format!("row {r}: {e}")))?;
        Ok(match kernel {
            BatchKernel::MassMatrix => tensor_out(py, results, [rows, nv, nv])?.into_any(),
            _ => matrix_out(py, results, rows, nv)?.into_any(),
        })
    }
}
