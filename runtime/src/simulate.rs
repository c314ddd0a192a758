//! Closed-loop simulation: a plant (forward dynamics of a [`Dynamics`], with joint damping,
//! Coulomb friction and torque limits applied at the plant) driven by a controller, either
//! evaluated at every integrator stage (a continuous-time law) or sampled with a
//! zero-order hold (a real control loop). Fixed-step RK4.
//!
//! The plant may differ from the controller's model: build it from an edited
//! [`Model`](crate::Model) (payloads, scaled masses) through [`ModelDynamics`].

use crate::dynamics::{check_input, Dynamics, ModelDynamics};
use crate::error::DynamicsError;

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
    tau: Vec<f64>,
}

impl<'a> Plant<'a> {
    /// A plant from any [`Dynamics`] (effort limits from its joint limits; no damping or
    /// friction).
    pub fn new(dynamics: &'a mut dyn Dynamics) -> Plant<'a> {
        let n = dynamics.nv();
        let effort = (0..n).map(|i| dynamics.joint_limits(i).effort).collect();
        Plant {
            dynamics,
            effort,
            clamp_torque: true,
            damping: vec![0.0; n],
            friction: vec![0.0; n],
            tau: vec![0.0; n],
        }
    }

    /// A plant from a generic model, with the URDF's `<dynamics damping friction>`.
    pub fn from_model(model: &'a mut ModelDynamics) -> Plant<'a> {
        let (damping, friction): (Vec<f64>, Vec<f64>) = model
            .model()
            .joints()
            .iter()
            .map(|j| (j.damping, j.friction))
            .unzip();
        let mut p = Plant::new(model);
        p.damping = damping;
        p.friction = friction;
        p
    }

    /// Number of coordinates.
    pub fn nv(&self) -> usize {
        self.dynamics.nv()
    }

    /// The torque that reaches the joints for a command `tau` at velocity `qd`.
    pub fn applied_torque(&self, qd: &[f64], tau: &[f64], out: &mut [f64]) {
        for i in 0..tau.len() {
            let mut t = tau[i];
            if self.clamp_torque {
                t = t.clamp(-self.effort[i], self.effort[i]);
            }
            let sign = if qd[i] > 0.0 {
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
        let r = self.dynamics.forward_dynamics(q, qd, &applied, qdd);
        self.tau = applied;
        r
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

/// The logged run: samples at the logged steps.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory {
    /// Times.
    pub t: Vec<f64>,
    /// Coordinates.
    pub q: Vec<Vec<f64>>,
    /// Velocities.
    pub qd: Vec<Vec<f64>>,
    /// Commanded torques (before the plant's clamp), as the controller returned them at the
    /// start of the step.
    pub tau: Vec<Vec<f64>>,
    /// Controller evaluations.
    pub control_calls: usize,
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
    check_input("q0", q0, n)?;
    check_input("qd0", qd0, n)?;
    let bad = |name: &'static str| DynamicsError::NonFinite { name, index: 0 };
    if !(options.dt > 0.0 && options.dt.is_finite()) {
        return Err(bad("dt"));
    }
    if !(options.duration >= 0.0 && options.duration.is_finite()) {
        return Err(bad("duration"));
    }
    let steps = (options.duration / options.dt).round() as usize;
    let substeps = match options.mode {
        ControlMode::Continuous => 0,
        ControlMode::Sampled { period } => {
            let k = (period / options.dt).round();
            if !(k >= 1.0 && (k * options.dt - period).abs() <= 1e-9 * period) {
                return Err(DynamicsError::Dimension {
                    name: "control period in integrator steps",
                    got: (period / options.dt) as usize,
                    expected: k.max(1.0) as usize,
                });
            }
            k as usize
        }
    };
    let (mut q, mut qd) = (q0.to_vec(), qd0.to_vec());
    let mut tau = vec![0.0; n];
    let mut held = vec![0.0; n];
    let mut log = Trajectory::default();
    // Stage derivatives (q̇, q̈) of the four RK4 stages.
    let mut kq = vec![vec![0.0; n]; 4];
    let mut kv = vec![vec![0.0; n]; 4];
    let (mut qs, mut vs) = (vec![0.0; n], vec![0.0; n]);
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
            push(&mut log, t, &q, &qd, &tau);
            break;
        }
        let mut calls = 0;
        // Classical RK4: stage s at t + cₛ dt from (q, q̇) + cₛ dt · k_{s−1}.
        for (st, c) in [0.0, 0.5, 0.5, 1.0].into_iter().enumerate() {
            if st == 0 {
                qs.copy_from_slice(&q);
                vs.copy_from_slice(&qd);
            } else {
                for i in 0..n {
                    qs[i] = q[i] + c * dt * kq[st - 1][i];
                    vs[i] = qd[i] + c * dt * kv[st - 1][i];
                }
            }
            stage(
                plant,
                controller,
                substeps,
                t + c * dt,
                (&qs, &vs),
                (&mut kq[st], &mut kv[st]),
                &held,
                &mut tau,
                &mut calls,
            )?;
            if st == 0 && step % log_every == 0 {
                push(&mut log, t, &q, &qd, &tau);
            }
        }
        log.control_calls += calls;
        for i in 0..n {
            q[i] += dt / 6.0 * (kq[0][i] + 2.0 * kq[1][i] + 2.0 * kq[2][i] + kq[3][i]);
            qd[i] += dt / 6.0 * (kv[0][i] + 2.0 * kv[1][i] + 2.0 * kv[2][i] + kv[3][i]);
        }
        if q.iter().chain(&qd).any(|x| !x.is_finite()) {
            return Err(DynamicsError::NonFiniteResult {
                name: "simulated state (index = step)",
                index: step,
            });
        }
    }
    Ok(log)
}

/// One RK4 stage: the derivative of `(q, q̇)` at time `t` (the controller runs here in
/// continuous mode; sampled mode uses the held torque).
#[allow(clippy::too_many_arguments)]
fn stage(
    plant: &mut Plant<'_>,
    controller: &mut Controller<'_>,
    substeps: usize,
    t: f64,
    (q, qd): (&[f64], &[f64]),
    (dq, dqd): (&mut [f64], &mut [f64]),
    held: &[f64],
    tau: &mut [f64],
    calls: &mut usize,
) -> Result<(), DynamicsError> {
    if substeps == 0 {
        controller(t, q, qd, tau)?;
        *calls += 1;
    } else {
        tau.copy_from_slice(held);
    }
    dq.copy_from_slice(qd);
    plant.acceleration(q, qd, tau, dqd)
}

fn push(log: &mut Trajectory, t: f64, q: &[f64], qd: &[f64], tau: &[f64]) {
    log.t.push(t);
    log.q.push(q.to_vec());
    log.qd.push(qd.to_vec());
    log.tau.push(tau.to_vec());
}
