//! Closed-loop simulation: a plant (forward dynamics of a [`Dynamics`], with joint damping,
//! Coulomb friction and torque limits applied at the plant) driven by a controller, either
//! evaluated at every integrator stage (a continuous-time law) or sampled with a
//! zero-order hold (a real control loop). Fixed-step RK4 ([`simulate`]) or adaptive
//! Dormand–Prince 5(4) ([`simulate_adaptive`]).
//!
//! The plant may differ from the controller's model: build it from an edited
//! [`Model`](gendyn_core::Model) (payloads, scaled masses) through [`ModelDynamics`].
//!
//! Robots whose configuration is not a vector space (free-flyer, spherical, planar joints;
//! [`Dynamics::configuration_space`]) are stepped on their Lie group: RK4 runs on the tangent
//! coordinates `θ` of `q = q₀ ⊕ θ` (Munthe-Kaas' RKMK), with `θ̇ = J_r(θ)⁻¹ v` (the exact
//! inverse of the right Jacobian of `exp`), and the step ends with `q ← q₀ ⊕ θ` — so
//! quaternions stay unit and no coordinate is added to an angle it does not belong to.
//! The adaptive integrator runs on vector spaces only.

use crate::tracking::{Secondary, UnderactuatedLaw, UnderactuatedOptions};
use gendyn_core::configuration::{self, JointSpan, Layout};
use gendyn_core::constraint::{Constraint, ConstraintBuffers, ConstraintState};
use gendyn_core::dynamics::{check_input, Dynamics, ModelDynamics};
use gendyn_core::error::DynamicsError;
use gendyn_core::nalgebra::{DMatrix, DVector};
use gendyn_core::trajectory::JointTrajectory;

/// The simulated robot: its forward dynamics plus the effects a real joint adds.
pub struct Plant<'a> {
    dynamics: &'a mut dyn Dynamics,
    /// Effort limits (|τᵢ| is clamped to them when `clamp_torque`).
    pub effort: Vec<f64>,
    /// Clamp commanded torques to `effort` (default true).
    pub clamp_torque: bool,
    /// Viscous damping per joint (N·m·s/rad), `τ −= dᵢ q̇ᵢ` (default 0).
    pub damping: Vec<f64>,
    /// Coulomb friction per joint (N·m), `τ −= fᵢ sign(q̇ᵢ)` (default 0).
    pub friction: Vec<f64>,
    /// With `v_s > 0`, Coulomb friction is regularised to `fᵢ tanh(q̇ᵢ / v_s)` (rad/s;
    /// default 0, the ideal `sign`). The ideal law makes an explicit integrator chatter
    /// while a joint sticks (measured on the Panda: 670k adaptive steps for 2 s against 30k
    /// with `v_s = 0.01`); the regularised force has the same bound `fᵢ`.
    pub coulomb_velocity: f64,
    tau: Vec<f64>,
    /// The joints' spans and `nq` when the configuration is not a vector space.
    manifold: Option<(Vec<JointSpan>, usize)>,
    /// Ideal constraints the plant's motion obeys (contacts, closed chains).
    constrained: Option<PlantConstraints<'a>>,
}

/// Ideal constraint rows a [`Plant`] moves on: with `M q̈ + h = Q + Aᵀλ`, `A q̈ = b̃`, where
/// `b̃ = b − 2αΦ̇ − α²Φ` holds the drift of the integrated rows at the rate `α` (feet stay on
/// the ground to the integration error). The acceleration is the explicit equation of
/// motion with these rows (docs/theory.md §3, "Robots in contact", with `B = I`).
struct PlantConstraints<'a> {
    rows: &'a mut dyn Constraint,
    terms: ConstraintBuffers,
    b: Vec<f64>,
    alpha: f64,
    law: UnderactuatedLaw,
    identity: Vec<f64>,
    m: Vec<f64>,
    h: Vec<f64>,
    q_acc: Vec<f64>,
}

impl<'a> Plant<'a> {
    /// A plant from any [`Dynamics`] (effort limits from its joint limits; no damping or
    /// friction).
    pub fn new(dynamics: &'a mut dyn Dynamics) -> Plant<'a> {
        let n = dynamics.nv();
        let effort = (0..n).map(|i| dynamics.joint_limits(i).effort).collect();
        let manifold = dynamics
            .configuration_space()
            .map(|l| (l.spans.to_vec(), l.nq));
        Plant {
            manifold,
            dynamics,
            effort,
            clamp_torque: true,
            damping: vec![0.0; n],
            friction: vec![0.0; n],
            coulomb_velocity: 0.0,
            tau: vec![0.0; n],
            constrained: None,
        }
    }

    /// The plant moving on the ideal rows `rows` (e.g. a `ContactSet`: the feet hold), their
    /// drift held at the rate `alpha` (1/s, ≥ 0). The rows take no parameters or reference
    /// signals (they are evaluated at `t = 0`). Errs on a size mismatch or such inputs.
    pub fn with_constraint(
        mut self,
        rows: &'a mut dyn Constraint,
        alpha: f64,
    ) -> Result<Plant<'a>, DynamicsError> {
        let n = self.nv();
        if rows.nv() != n || rows.nq() != self.nq() {
            return Err(DynamicsError::Dimension {
                name: "plant constraint coordinates",
                got: rows.nv(),
                expected: n,
            });
        }
        if rows.parameter_count() > 0 || rows.reference_count() > 0 {
            return Err(DynamicsError::InvalidArgument {
                name: "plant constraint",
                reason: format!(
                    "`{}` takes parameters or reference signals; a plant's rows take none",
                    rows.name()
                ),
            });
        }
        if !(alpha.is_finite() && alpha >= 0.0) {
            return Err(DynamicsError::InvalidArgument {
                name: "alpha",
                reason: format!("must be finite and ≥ 0 (1/s), got {alpha}"),
            });
        }
        let m = rows.rows();
        let mut identity = vec![0.0; n * n];
        for i in 0..n {
            identity[i + n * i] = 1.0;
        }
        self.constrained = Some(PlantConstraints {
            terms: ConstraintBuffers::new(rows),
            rows,
            b: vec![0.0; m],
            alpha,
            law: UnderactuatedLaw::new(n, n, m, 0, UnderactuatedOptions::default())?,
            identity,
            m: vec![0.0; n * n],
            h: vec![0.0; n],
            q_acc: vec![0.0; n],
        });
        Ok(self)
    }

    /// The constraint forces `λ` of the last [`Plant::acceleration`] (empty without rows).
    pub fn constraint_force(&self) -> &[f64] {
        self.constrained
            .as_ref()
            .map_or(&[], |c| c.law.contact_force())
    }

    /// A plant from a generic model, with the URDF's `<dynamics damping friction>` (per
    /// velocity entry: a joint's values on each of its entries).
    pub fn from_model(model: &'a mut ModelDynamics) -> Plant<'a> {
        let m = model.model();
        let (damping, friction): (Vec<f64>, Vec<f64>) = (0..m.nv())
            .map(|v| {
                let j = &m.joints()[m.velocity_joint(v)];
                (j.damping, j.friction)
            })
            .unzip();
        let mut p = Plant::new(model);
        p.damping = damping;
        p.friction = friction;
        p
    }

    /// Number of velocity entries.
    pub fn nv(&self) -> usize {
        self.dynamics.nv()
    }

    /// Number of configuration entries.
    pub fn nq(&self) -> usize {
        self.manifold.as_ref().map_or(self.nv(), |m| m.1)
    }

    /// The configuration space, when it is not a vector space.
    fn layout(&self) -> Option<Layout<'_>> {
        self.manifold.as_ref().map(|(spans, nq)| Layout {
            spans,
            nq: *nq,
            nv: self.dynamics.nv(),
        })
    }

    /// `q ⊕ θ` into `out` (adding, on a vector space).
    fn step_configuration(&self, q: &[f64], theta: &[f64], out: &mut [f64]) {
        match self.layout() {
            Some(l) => configuration::integrate(&l, q, theta, out)
                .expect("lengths checked at the start of the run"),
            None => {
                for ((o, a), b) in out.iter_mut().zip(q).zip(theta) {
                    *o = a + b;
                }
            }
        }
    }

    /// `θ̇ = J_r(θ)⁻¹ v` in place (nothing on a vector space): the rate of the tangent
    /// coordinates of `q = q₀ ⊕ θ` moving with body velocity `v`.
    fn tangent_rate(&self, q: &[f64], theta: &[f64], v: &mut [f64]) -> Result<(), DynamicsError> {
        let Some(l) = self.layout() else {
            return Ok(());
        };
        if theta.iter().all(|&x| x == 0.0) {
            return Ok(());
        }
        let n = v.len();
        let (mut dq, mut dv) = (vec![0.0; n * n], vec![0.0; n * n]);
        configuration::integrate_jacobians(&l, q, theta, &mut dq, &mut dv)?;
        let x = DMatrix::from_column_slice(n, n, &dv)
            .lu()
            .solve(&DVector::from_column_slice(v))
            .ok_or(DynamicsError::NonFiniteResult {
                name: "tangent rate (singular exp Jacobian: a rotation step near 2π)",
                index: 0,
            })?;
        v.copy_from_slice(x.as_slice());
        Ok(())
    }

    /// The torque that reaches the joints for a command `tau` at velocity `qd`.
    pub fn applied_torque(&self, qd: &[f64], tau: &[f64], out: &mut [f64]) {
        for i in 0..tau.len() {
            let mut t = tau[i];
            if self.clamp_torque {
                t = t.clamp(-self.effort[i], self.effort[i]);
            }
            let sign = if self.coulomb_velocity > 0.0 {
                (qd[i] / self.coulomb_velocity).tanh()
            } else if qd[i] > 0.0 {
                1.0
            } else if qd[i] < 0.0 {
                -1.0
            } else {
                0.0
            };
            out[i] = t - self.damping[i] * qd[i] - self.friction[i] * sign;
        }
    }

    /// `q̈` for command `tau`.
    pub fn acceleration(
        &mut self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        qdd: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let mut applied = std::mem::take(&mut self.tau);
        self.applied_torque(qd, tau, &mut applied);
        let r = match &mut self.constrained {
            None => self.dynamics.forward_dynamics(q, qd, &applied, qdd),
            Some(c) => c.acceleration(&mut *self.dynamics, q, qd, &applied, qdd),
        };
        self.tau = applied;
        r
    }
}

impl PlantConstraints<'_> {
    fn acceleration(
        &mut self,
        dynamics: &mut dyn Dynamics,
        q: &[f64],
        qd: &[f64],
        force: &[f64],
        qdd: &mut [f64],
    ) -> Result<(), DynamicsError> {
        dynamics.mass_matrix_and_nonlinear_effects(q, qd, &mut self.m, &mut self.h)?;
        self.rows.evaluate(
            &ConstraintState::new(q, qd, 0.0, &[]),
            &mut self.terms.terms(),
        )?;
        let a = self.alpha;
        self.terms.stabilised_b(a, a, a, &mut self.b);
        // With B = I and no task rows the law's torque is `force` itself and its
        // acceleration is the explicit equation's.
        self.law.run(
            &self.m,
            &self.h,
            &self.identity,
            &self.terms.a,
            &self.b,
            &[],
            &[],
            Secondary::Torque(force),
            &mut self.q_acc,
        )?;
        qdd.copy_from_slice(self.law.acceleration());
        Ok(())
    }
}

/// When the controller runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ControlMode {
    /// At every RK4 stage (the continuous-time law).
    Continuous,
    /// Every `period` seconds, the torque held in between (zero-order hold); `period` must be
    /// a whole number of integrator steps.
    Sampled {
        /// The control period (s).
        period: f64,
    },
}

/// Simulation settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimOptions {
    /// Integrator step (s).
    pub dt: f64,
    /// Duration (s).
    pub duration: f64,
    /// Controller timing.
    pub mode: ControlMode,
    /// Log every `log_every` integrator steps (and the last).
    pub log_every: usize,
}

/// The logged run: the motion at the logged steps (`q`, `q̇`, and the plant's `q̈` there)
/// and the commanded torques.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory {
    /// The logged motion.
    pub motion: JointTrajectory,
    /// Commanded torques (before the plant's clamp), as the controller returned them at the
    /// start of the step, sample-major like the motion.
    torques: Vec<f64>,
    /// Controller evaluations.
    pub control_calls: usize,
    /// When the run ended early because a joint velocity passed
    /// [`AdaptiveOptions::velocity_limit`] (the time of the last logged step), if it did.
    pub stopped_at: Option<f64>,
}

impl Trajectory {
    fn new(nq: usize, nv: usize) -> Self {
        Trajectory {
            motion: JointTrajectory::on_configuration_space(nq, nv),
            ..Default::default()
        }
    }
    /// Number of logged samples.
    pub fn len(&self) -> usize {
        self.motion.len()
    }
    /// Whether nothing was logged.
    pub fn is_empty(&self) -> bool {
        self.motion.is_empty()
    }
    /// The logged times.
    pub fn times(&self) -> &[f64] {
        self.motion.times()
    }
    /// The commanded torque at sample `k`.
    pub fn tau(&self, k: usize) -> &[f64] {
        let n = self.motion.nv();
        &self.torques[k * n..(k + 1) * n]
    }
    /// Every commanded torque, sample-major.
    pub fn torques(&self) -> &[f64] {
        &self.torques
    }
    fn push(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        tau: &[f64],
    ) -> Result<(), DynamicsError> {
        self.motion.push(t, q, qd, qdd)?;
        self.torques.extend_from_slice(tau);
        Ok(())
    }
}

/// A controller: `(t, q, q̇) → τ`.
pub type Controller<'c> =
    dyn FnMut(f64, &[f64], &[f64], &mut [f64]) -> Result<(), DynamicsError> + 'c;

/// Integrate from `(q0, q̇0)` at `t = 0`. Errs on bad options, controller or plant errors,
/// and a non-finite state (the step and time are named).
pub fn simulate(
    plant: &mut Plant<'_>,
    controller: &mut Controller<'_>,
    q0: &[f64],
    qd0: &[f64],
    options: &SimOptions,
) -> Result<Trajectory, DynamicsError> {
    let n = plant.nv();
    check_input("q0", q0, plant.nq())?;
    check_input("qd0", qd0, n)?;
    let bad = |name: &'static str, what: &str, v: f64| DynamicsError::InvalidArgument {
        name,
        reason: format!("must be finite and {what}, got {v}"),
    };
    if !(options.dt > 0.0 && options.dt.is_finite()) {
        return Err(bad("dt", "> 0", options.dt));
    }
    if !(options.duration >= 0.0 && options.duration.is_finite()) {
        return Err(bad("duration", "≥ 0", options.duration));
    }
    let steps = (options.duration / options.dt).round() as usize;
    let substeps = match options.mode {
        ControlMode::Continuous => 0,
        ControlMode::Sampled { period } => {
            let k = (period / options.dt).round();
            if !(k >= 1.0 && (k * options.dt - period).abs() <= 1e-9 * period) {
                return Err(DynamicsError::InvalidArgument {
                    name: "period",
                    reason: format!(
                        "must be a whole number (≥ 1) of integrator steps dt = {}, got {period}",
                        options.dt
                    ),
                });
            }
            k as usize
        }
    };
    let (mut q, mut qd) = (q0.to_vec(), qd0.to_vec());
    let mut tau = vec![0.0; n];
    let mut held = vec![0.0; n];
    let mut log = Trajectory::new(plant.nq(), n);
    let mut qdd = vec![0.0; n];
    // Stage derivatives (θ̇, q̈) of the four RK4 stages, θ the tangent coordinates of
    // q = q_step ⊕ θ (θ̇ = q̇ on a vector space).
    let mut kq = vec![vec![0.0; n]; 4];
    let mut kv = vec![vec![0.0; n]; 4];
    let (mut qs, mut vs, mut theta) = (vec![0.0; plant.nq()], vec![0.0; n], vec![0.0; n]);
    let dt = options.dt;
    let log_every = options.log_every.max(1);
    for step in 0..=steps {
        let t = step as f64 * dt;
        if substeps > 0 && step % substeps == 0 {
            controller(t, &q, &qd, &mut held)?;
            log.control_calls += 1;
        }
        if step == steps {
            // Log the final state (with the torque a controller would command there).
            if substeps == 0 {
                controller(t, &q, &qd, &mut tau)?;
                log.control_calls += 1;
            } else {
                tau.copy_from_slice(&held);
            }
            plant.acceleration(&q, &qd, &tau, &mut qdd)?;
            log.push(t, &q, &qd, &qdd, &tau)?;
            break;
        }
        let mut calls = 0;
        // Classical RK4: stage s at t + cₛ dt from (q, q̇) + cₛ dt · k_{s−1}.
        for (st, c) in [0.0, 0.5, 0.5, 1.0].into_iter().enumerate() {
            if st == 0 {
                qs.copy_from_slice(&q);
                vs.copy_from_slice(&qd);
                theta.fill(0.0);
            } else {
                for i in 0..n {
                    theta[i] = c * dt * kq[st - 1][i];
                    vs[i] = qd[i] + c * dt * kv[st - 1][i];
                }
                plant.step_configuration(&q, &theta, &mut qs);
            }
            stage(
                plant,
                controller,
                substeps == 0,
                t + c * dt,
                (&qs, &vs),
                (&mut kq[st], &mut kv[st]),
                &held,
                &mut tau,
                &mut calls,
            )?;
            plant.tangent_rate(&q, &theta, &mut kq[st])?;
            if st == 0 && step % log_every == 0 {
                log.push(t, &q, &qd, &kv[0], &tau)?;
            }
        }
        log.control_calls += calls;
        for i in 0..n {
            theta[i] = dt / 6.0 * (kq[0][i] + 2.0 * kq[1][i] + 2.0 * kq[2][i] + kq[3][i]);
            qd[i] += dt / 6.0 * (kv[0][i] + 2.0 * kv[1][i] + 2.0 * kv[2][i] + kv[3][i]);
        }
        qs.copy_from_slice(&q);
        plant.step_configuration(&qs, &theta, &mut q);
        if q.iter().chain(&qd).any(|x| !x.is_finite()) {
            return Err(DynamicsError::NonFiniteResult {
                name: "simulated state (index = step)",
                index: step,
            });
        }
    }
    Ok(log)
}

/// `f(t, y)` for `y = (q, q̇)` stored contiguously (the adaptive integrator's layout).
#[allow(clippy::too_many_arguments)]
fn derivative(
    plant: &mut Plant<'_>,
    controller: &mut Controller<'_>,
    continuous: bool,
    t: f64,
    y: &[f64],
    out: &mut [f64],
    held: &[f64],
    tau: &mut [f64],
    log: &mut Trajectory,
) -> Result<(), DynamicsError> {
    let n = plant.nv();
    let (dq, dqd) = out.split_at_mut(n);
    stage(
        plant,
        controller,
        continuous,
        t,
        y.split_at(n),
        (dq, dqd),
        held,
        tau,
        &mut log.control_calls,
    )
}

/// One RK4 stage: the derivative of `(q, q̇)` at time `t` (the controller runs here in
/// continuous mode; sampled mode uses the held torque).
#[allow(clippy::too_many_arguments)]
fn stage(
    plant: &mut Plant<'_>,
    controller: &mut Controller<'_>,
    continuous: bool,
    t: f64,
    (q, qd): (&[f64], &[f64]),
    (dq, dqd): (&mut [f64], &mut [f64]),
    held: &[f64],
    tau: &mut [f64],
    calls: &mut usize,
) -> Result<(), DynamicsError> {
    if continuous {
        controller(t, q, qd, tau)?;
        *calls += 1;
    } else {
        tau.copy_from_slice(held);
    }
    dq.copy_from_slice(qd);
    plant.acceleration(q, qd, tau, dqd)
}

/// Settings of the adaptive integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveOptions {
    /// Duration (s).
    pub duration: f64,
    /// Relative tolerance per component of `(q, q̇)`.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Largest step (s); with [`ControlMode::Sampled`] steps also end on sample times.
    pub max_step: f64,
    /// Controller timing.
    pub mode: ControlMode,
    /// End the run early (not an error: [`Trajectory::stopped_at`] says when) once some
    /// `|q̇_i|` exceeds this (rad/s or m/s) — a diverging loop is then reported instead of
    /// integrated until its state overflows. `None`: run to the end.
    pub velocity_limit: Option<f64>,
}

// Dormand–Prince 5(4) tableau.
const DP_C: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
const DP_A: [[f64; 6]; 7] = [
    [0.0; 6],
    [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
const DP_B: [f64; 7] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
    0.0,
];
const DP_B4: [f64; 7] = [
    5179.0 / 57600.0,
    0.0,
    7571.0 / 16695.0,
    393.0 / 640.0,
    -92097.0 / 339200.0,
    187.0 / 2100.0,
    1.0 / 40.0,
];

/// Integrate with the adaptive Dormand–Prince 5(4) method (error per step within
/// `atol + rtol·|y|` in the RMS norm, step ×0.2…×5 per attempt). Logs every accepted step.
/// Errs like [`simulate`], and when the step falls below 1e-12 s (a stiff or singular
/// problem).
pub fn simulate_adaptive(
    plant: &mut Plant<'_>,
    controller: &mut Controller<'_>,
    q0: &[f64],
    qd0: &[f64],
    options: &AdaptiveOptions,
) -> Result<Trajectory, DynamicsError> {
    if plant.manifold.is_some() {
        return Err(DynamicsError::InvalidArgument {
            name: "plant",
            reason: "has free-flyer, spherical or planar joints; the adaptive integrator runs on vector spaces — use simulate (RK4 on the configuration manifold)".into(),
        });
    }
    let n = plant.nv();
    check_input("q0", q0, n)?;
    check_input("qd0", qd0, n)?;
    let bad = |name: &'static str, v: f64| DynamicsError::InvalidArgument {
        name,
        reason: format!("must be finite and > 0, got {v}"),
    };
    for (name, v) in [
        ("duration", options.duration),
        ("rtol", options.rtol),
        ("atol", options.atol),
        ("max_step", options.max_step),
        ("velocity_limit", options.velocity_limit.unwrap_or(1.0)),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(bad(name, v));
        }
    }
    let velocity_limit = options.velocity_limit.unwrap_or(f64::INFINITY);
    let period = match options.mode {
        ControlMode::Continuous => None,
        ControlMode::Sampled { period } if period > 0.0 && period.is_finite() => Some(period),
        ControlMode::Sampled { period } => return Err(bad("period", period)),
    };
    let mut y: Vec<f64> = q0.iter().chain(qd0).copied().collect();
    let mut k = vec![vec![0.0; 2 * n]; 7];
    let (mut ys, mut ynew) = (vec![0.0; 2 * n], vec![0.0; 2 * n]);
    let (mut tau, mut held) = (vec![0.0; n], vec![0.0; n]);
    let mut log = Trajectory::new(n, n);
    let mut t = 0.0f64;
    let mut next_sample = f64::INFINITY;
    let mut h = options.max_step.min(options.duration);
    // A sampled controller runs at the start and at every sample time.
    let sample = |t: f64,
                  y: &[f64],
                  held: &mut [f64],
                  controller: &mut Controller<'_>,
                  log: &mut Trajectory|
     -> Result<(), DynamicsError> {
        let (q, qd) = y.split_at(n);
        controller(t, q, qd, held)?;
        log.control_calls += 1;
        Ok(())
    };
    if let Some(p) = period {
        sample(t, &y, &mut held, controller, &mut log)?;
        next_sample = p;
    }
    derivative(
        plant,
        controller,
        period.is_none(),
        t,
        &y,
        &mut k[0],
        &held,
        &mut tau,
        &mut log,
    )?;
    log.push(t, &y[..n], &y[n..], &k[0][n..], &tau)?;
    while t < options.duration - 1e-12 * options.duration {
        let mut end = (t + h).min(options.duration);
        if period.is_some() {
            end = end.min(next_sample);
        }
        let step = end - t;
        if step < 1e-12 {
            return Err(DynamicsError::NotConverged {
                what: "adaptive step (below 1e-12 s)",
                residual: t,
            });
        }
        // Stages 2…7 (stage 1 is k[0], first-same-as-last).
        for s in 1..7 {
            for i in 0..2 * n {
                ys[i] = y[i] + step * (0..s).map(|j| DP_A[s][j] * k[j][i]).sum::<f64>();
            }
            derivative(
                plant,
                controller,
                period.is_none(),
                t + DP_C[s] * step,
                &ys,
                &mut k[s],
                &held,
                &mut tau,
                &mut log,
            )?;
        }
        let mut err2 = 0.0;
        for i in 0..2 * n {
            ynew[i] = y[i] + step * (0..7).map(|j| DP_B[j] * k[j][i]).sum::<f64>();
            let e = step * (0..7).map(|j| (DP_B[j] - DP_B4[j]) * k[j][i]).sum::<f64>();
            let scale = options.atol + options.rtol * y[i].abs().max(ynew[i].abs());
            err2 += (e / scale) * (e / scale);
        }
        let err = (err2 / (2 * n) as f64).sqrt();
        if !err.is_finite() {
            return Err(DynamicsError::NonFiniteResult {
                name: "simulated state (index = accepted steps)",
                index: log.len(),
            });
        }
        let factor = if err == 0.0 {
            5.0
        } else {
            (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
        };
        if err <= 1.0 {
            t = end;
            y.copy_from_slice(&ynew);
            if let Some(p) = period {
                if t >= next_sample - 1e-12 {
                    sample(t, &y, &mut held, controller, &mut log)?;
                    next_sample += p;
                }
            }
            // f at the new point (re-evaluated rather than reused from stage 7, so a
            // sampled torque change and the logged torque are exact).
            derivative(
                plant,
                controller,
                period.is_none(),
                t,
                &y,
                &mut k[0],
                &held,
                &mut tau,
                &mut log,
            )?;
            log.push(t, &y[..n], &y[n..], &k[0][n..], &tau)?;
            if y[n..].iter().any(|v| v.abs() > velocity_limit) {
                log.stopped_at = Some(t);
                break;
            }
        }
        h = (step * factor).min(options.max_step);
    }
    Ok(log)
}
