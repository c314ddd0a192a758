//! A 1 kHz control loop on the Panda, as a user crate writes it with `gendyn::robot!`.
//!
//! The macro generates `Panda` (M, h, g, RNEA and forward dynamics, no kernel named) and
//! `PandaHold`, the constraint set "the hand keeps its x and y and moves on a sine in z":
//!
//! ```text
//! Φ(q, t) = [p.x − x0,  p.y − y0,  p.z − (z0 + amplitude · sin(omega · t))],  p = hand position
//! ```
//!
//! [`HoldLoop::new`] starts on the constraints ([`consistent_state`]); each
//! [`HoldLoop::step`] computes the exact-tracking torque at the sample ([`Tracker`], Baumgarte
//! gains for the sample rate, a posture PD in the null space) and holds it over the period
//! while the generated robot, as the plant, is integrated with RK4 on its forward dynamics
//! (ABA). A step allocates nothing; [`run`] runs the loop and summarises it.
//!
//! ```
//! use gendyn_example_panda_loop::{run, LoopSettings};
//! let summary = run(&LoopSettings { duration: 0.5, ..LoopSettings::default() })?;
//! assert_eq!(summary.steps, 500);
//! assert!(summary.max_residual < 1e-5); // metres, sampled at 1 kHz
//! # Ok::<(), gendyn::DynamicsError>(())
//! ```

use gendyn::control::tracking::{consistent_state, Baumgarte, Posture, Tracker, TrackerOptions};
use gendyn::nalgebra::{Const, SVector, Vector3};
use gendyn::{ConstraintState, DynamicsError};

gendyn::robot! {
    name: Panda,
    // Relative to this crate's Cargo.toml: the repository's Panda (a copy in your crate works
    // the same; the file is include_bytes!'d, so editing it rebuilds).
    urdf: "../../robots/urdf/panda.urdf",
    links: ["panda_hand"],
    constraints: {
        hold = {
            let p = position("panda_hand");
            [p.x - param("x0"),
             p.y - param("y0"),
             p.z - (param("z0") + param("amplitude") * sin(param("omega") * t))]
        },
    },
}

/// Joint coordinates of the Panda (7).
pub type Joints = SVector<f64, 7>;

/// The Panda's "ready" pose (rad): the start and the posture objective.
pub const READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

/// What the loop runs.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopSettings {
    /// Control rate (Hz); the torque is held over each period.
    pub rate_hz: f64,
    /// Simulated time (s).
    pub duration: f64,
    /// Amplitude of the hand's vertical sine (m).
    pub amplitude: f64,
    /// Its angular frequency (rad/s).
    pub omega: f64,
}

impl Default for LoopSettings {
    fn default() -> Self {
        LoopSettings {
            rate_hz: 1000.0,
            duration: 5.0,
            amplitude: 0.1,
            omega: 2.0,
        }
    }
}

/// What the loop measured.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopSummary {
    /// Control steps taken.
    pub steps: usize,
    /// The largest `‖Φ‖` at a sample (m).
    pub max_residual: f64,
    /// The largest `|τᵢ| / τᵢ,max` over the run (the URDF's effort limits).
    pub max_torque_ratio: f64,
    /// The hand's position at the end.
    pub hand: Vector3<f64>,
    /// Where the constraint puts it at the end.
    pub target: Vector3<f64>,
    /// The parameters used (`x0, y0` from the ready pose's hand, `z0` its height).
    pub params: PandaHoldParams,
    /// The joint coordinates at the end.
    pub q: Joints,
}

/// The hand's position at `q` from the generated kinematics.
pub fn hand_position(q: &Joints) -> Vector3<f64> {
    Panda::link_panda_hand(q).0.translation()
}

/// The running loop: the controller's buffers, the plant's state and the clock. Built once
/// ([`HoldLoop::new`], which allocates); [`HoldLoop::step`] allocates nothing.
#[derive(Clone, Debug)]
pub struct HoldLoop {
    tracker: Tracker<Const<7>, Const<3>>,
    params: PandaHoldParams,
    param_values: SVector<f64, 5>,
    effort: [f64; 7],
    dt: f64,
    steps: usize,
    /// Joint coordinates of the plant.
    pub q: Joints,
    /// Joint velocities of the plant.
    pub qd: Joints,
    /// Time of the next sample (s).
    pub t: f64,
}

/// One control period's record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    /// `‖Φ‖` at the sample, as the law saw it (m).
    pub residual: f64,
    /// `max |τᵢ| / τᵢ,max` of the torque applied over the period.
    pub torque_ratio: f64,
}

impl HoldLoop {
    /// Start at the ready pose moved onto the constraints (`x0, y0, z0` are the ready pose's
    /// hand); errs on a rate that is not finite and positive.
    pub fn new(settings: &LoopSettings) -> Result<Self, DynamicsError> {
        for (name, v) in [
            ("rate_hz", settings.rate_hz),
            ("duration", settings.duration),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(DynamicsError::InvalidArgument {
                    name,
                    reason: format!("must be finite and > 0, got {v}"),
                });
            }
        }
        let ready = Joints::from(READY);
        let start = hand_position(&ready);
        let params = PandaHoldParams {
            x0: start.x,
            y0: start.y,
            z0: start.z,
            amplitude: settings.amplitude,
            omega: settings.omega,
        };
        let param_values = params.to_vector();

        // Start on the constraints: at t = 0 the hand must already move up at amplitude·omega.
        // (The state gives time and parameters; q, q̇ are the arguments it moves.)
        let (mut q, mut qd) = (ready, Joints::zeros());
        consistent_state(
            &mut PandaHold,
            &ConstraintState::new(&[], &[], 0.0, param_values.as_slice()),
            q.as_mut_slice(),
            qd.as_mut_slice(),
            1e-12,
            20,
        )?;

        let options = TrackerOptions {
            posture: Some(Posture::pd(READY.to_vec())),
            compensate_null_space: true,
            baumgarte: Baumgarte::for_sample_rate(settings.rate_hz),
            ..TrackerOptions::default()
        };
        Ok(HoldLoop {
            tracker: Tracker::fixed(&Panda, &PandaHold, options)?,
            params,
            param_values,
            effort: Panda::JOINT_LIMITS.map(|l| l.effort),
            dt: 1.0 / settings.rate_hz,
            steps: (settings.duration * settings.rate_hz).round() as usize,
            q,
            qd,
            t: 0.0,
        })
    }

    /// The constraint's parameters.
    pub fn params(&self) -> &PandaHoldParams {
        &self.params
    }

    /// Where the constraint puts the hand at time `t`.
    pub fn target(&self, t: f64) -> Vector3<f64> {
        let p = &self.params;
        Vector3::new(p.x0, p.y0, p.z0 + p.amplitude * (p.omega * t).sin())
    }

    /// One period: the exact-tracking torque at the sample, held while the plant moves on.
    /// No allocation.
    pub fn step(&mut self) -> Result<StepReport, DynamicsError> {
        let state = ConstraintState::new(
            self.q.as_slice(),
            self.qd.as_slice(),
            self.t,
            self.param_values.as_slice(),
        );
        let tau =
            Joints::from_column_slice(self.tracker.control(&mut Panda, &mut PandaHold, &state)?);
        let residual = norm(&self.tracker.terms().phi);
        let torque_ratio = (0..7).fold(0.0f64, |r, i| r.max(tau[i].abs() / self.effort[i]));
        (self.q, self.qd) = rk4_step(&self.q, &self.qd, &tau, self.dt);
        if !self.q.iter().chain(self.qd.iter()).all(|x| x.is_finite()) {
            return Err(DynamicsError::InvalidArgument {
                name: "simulation",
                reason: format!("the state left the finite numbers after t = {} s", self.t),
            });
        }
        self.t += self.dt;
        Ok(StepReport {
            residual,
            torque_ratio,
        })
    }
}

/// Run the loop for `settings.duration` at `settings.rate_hz` and summarise it.
pub fn run(settings: &LoopSettings) -> Result<LoopSummary, DynamicsError> {
    let mut control = HoldLoop::new(settings)?;
    let (mut max_residual, mut max_torque_ratio) = (0.0f64, 0.0f64);
    for _ in 0..control.steps {
        let report = control.step()?;
        max_residual = max_residual.max(report.residual);
        max_torque_ratio = max_torque_ratio.max(report.torque_ratio);
    }
    Ok(LoopSummary {
        steps: control.steps,
        max_residual,
        max_torque_ratio,
        hand: hand_position(&control.q),
        target: control.target(control.t),
        params: control.params,
        q: control.q,
    })
}

/// One RK4 step of `q̈ = ABA(q, q̇, τ)` with `τ` held over `dt` (a zero-order hold).
pub fn rk4_step(q: &Joints, qd: &Joints, tau: &Joints, dt: f64) -> (Joints, Joints) {
    let f = |q: &Joints, qd: &Joints| Panda::forward_dynamics(q, qd, tau);
    let a1 = f(q, qd);
    let (q2, v2) = (q + qd * (dt / 2.0), qd + a1 * (dt / 2.0));
    let a2 = f(&q2, &v2);
    let (q3, v3) = (q + v2 * (dt / 2.0), qd + a2 * (dt / 2.0));
    let a3 = f(&q3, &v3);
    let (q4, v4) = (q + v3 * dt, qd + a3 * dt);
    let a4 = f(&q4, &v4);
    (
        q + (qd + v2 * 2.0 + v3 * 2.0 + v4) * (dt / 6.0),
        qd + (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (dt / 6.0),
    )
}

fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}
