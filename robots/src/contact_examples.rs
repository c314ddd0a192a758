//! Robots in contact, as `gendyn track --robot solo12 --constraint stand_sway` runs them:
//! the scenario (contacts, task, reference, start), and the closed-loop run with the feet
//! held by the plant's ideal contacts (docs/theory.md §3, "Robots in contact").
//!
//! `stand_sway`: Solo-12 standing on its four point feet (μ = 0.6, 4-face pyramids) at its
//! SRDF `standing` pose, the base following a 6-DoF sway — height ±2 cm at 0.5 Hz, roll
//! ±0.08 rad at 0.3 Hz, pitch ±0.06 rad at 0.4 Hz, yaw ±0.1 rad at 0.25 Hz — with the
//! underactuated law (12 motors, 12 contact rows, 6 task rows) and the friction-margin
//! objective for the internal forces.
//!
//! `double_support_com`: Talos on both flat soles (20 × 10 cm rectangles, half-lengths
//! 0.1 × 0.05 m, μ = 0.6, the 16-face contact wrench cones) at its SRDF `half_sitting` pose,
//! its centre of mass on a horizontal circle of 5 cm radius through its start (one turn in
//! 5 s, the far side 10 cm towards the left foot) at constant height, the torso's attitude
//! held, and a posture objective (`k_p = 25 /s²`, `k_d = 10 /s` to `half_sitting`) for the 32
//! degrees of freedom the contacts and the task leave free (50 − 12 − 6).

use crate::ShippedRobot;
use gendyn_control::simulate::{simulate, ControlMode, Plant, SimOptions, Trajectory};
use gendyn_control::tracking::{
    Baumgarte, ContactTracker, ContactTrackerOptions, Posture, UnderactuatedOptions,
};
use gendyn_core::nalgebra::{DMatrix, DVector};
use gendyn_core::{
    CenterOfMassTask, Constraint, ConstraintBuffers, ConstraintStack, ConstraintState, Contact,
    ContactSet, Dynamics, DynamicsError, FramePoseTask, Model, ModelDynamics,
    UnderactuatedLawKernel,
};
use std::time::Instant;

/// The shipped contact scenarios: `(robot, name)`.
pub const CONTACT_SCENARIOS: [(&str, &str); 2] =
    [("solo12", "stand_sway"), ("talos", "double_support_com")];

/// Talos' soles.
pub const TALOS_SOLES: [&str; 2] = ["left_sole_link", "right_sole_link"];

/// The link whose attitude Talos holds.
pub const TALOS_TORSO: &str = "torso_2_link";

/// Solo-12's feet.
pub const SOLO12_FEET: [&str; 4] = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"];

/// One sinusoid per task component: `(amplitude, frequency in Hz)` about the start.
type Waves = [(f64, f64); 6];

/// What a scenario's task is.
#[derive(Clone, Debug)]
enum TaskKind {
    /// A link's pose on sinusoids about its start (`FramePoseTask`).
    Pose {
        link: &'static str,
        start: [f64; 6],
        waves: Waves,
    },
    /// The centre of mass on a horizontal circle (`CenterOfMassTask`) and a link's attitude
    /// held (`FramePoseTask`, rows roll, pitch, yaw).
    ComCircle {
        start: [f64; 3],
        radius: f64,
        frequency: f64,
        link: &'static str,
        attitude: [f64; 3],
    },
}

/// A robot in contact with a task: everything a run needs.
#[derive(Clone, Debug)]
pub struct ContactScenario {
    /// The scenario's name.
    pub name: &'static str,
    /// The robot.
    pub robot: &'static ShippedRobot,
    /// Its model (free-flyer root).
    pub model: Model,
    /// The start configuration (on the contacts: they are anchored here).
    pub q0: Vec<f64>,
    /// The contacts.
    pub contacts: Vec<Contact>,
    /// The posture objective for the motion the task leaves free, if any.
    pub posture: Option<Posture>,
    kind: TaskKind,
}

/// The scenario `name` of `robot`; errs naming the shipped ones otherwise.
pub fn contact_scenario(robot: &str, name: &str) -> Result<ContactScenario, String> {
    let known = || {
        CONTACT_SCENARIOS
            .iter()
            .map(|(r, n)| format!("{r} {n}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    if !CONTACT_SCENARIOS.contains(&(robot, name)) {
        return Err(format!(
            "no contact scenario `{name}` for `{robot}` (shipped: {})",
            known()
        ));
    }
    let shipped = crate::by_name(robot).ok_or_else(|| format!("unknown robot `{robot}`"))?;
    let model = shipped.model().map_err(|e| e.to_string())?;
    let err = |e: DynamicsError| e.to_string();
    if name == "stand_sway" {
        let q0 = shipped
            .named_configuration("standing")
            .map_err(|e| e.to_string())?;
        let contacts = SOLO12_FEET
            .iter()
            .map(|f| Contact::point(f, [0.0; 3], 0.6))
            .collect();
        return Ok(ContactScenario {
            name: "stand_sway",
            robot: shipped,
            model,
            // The SRDF pose has the base level.
            kind: TaskKind::Pose {
                link: "base_link",
                start: [q0[0], q0[1], q0[2], 0.0, 0.0, 0.0],
                waves: [
                    (0.0, 0.0),
                    (0.0, 0.0),
                    (0.02, 0.5),
                    (0.08, 0.3),
                    (0.06, 0.4),
                    (0.1, 0.25),
                ],
            },
            q0,
            contacts,
            posture: None,
        });
    }
    let q0 = shipped
        .named_configuration("half_sitting")
        .map_err(|e| e.to_string())?;
    let contacts = TALOS_SOLES
        .iter()
        .map(|s| Contact::flat(s, [0.0; 3], 0.1, 0.05, 0.6))
        .collect();
    let mut dynamics = ModelDynamics::new(model.clone());
    let com = dynamics.center_of_mass(&q0, None).map_err(err)?;
    let torso = dynamics
        .link_placement(&q0, TALOS_TORSO)
        .map_err(err)?
        .rotation();
    let (roll, pitch, yaw) =
        gendyn_core::nalgebra::Rotation3::from_matrix_unchecked(torso).euler_angles();
    Ok(ContactScenario {
        name: "double_support_com",
        robot: shipped,
        model,
        kind: TaskKind::ComCircle {
            start: com,
            radius: 0.05,
            frequency: 0.2,
            link: TALOS_TORSO,
            attitude: [roll, pitch, yaw],
        },
        posture: Some(Posture::pd(q0.clone())),
        q0,
        contacts,
    })
}

impl ContactScenario {
    /// The task reference at `t`: values, rates and accelerations of the task's signals
    /// (`x, y, z, roll, pitch, yaw` of the pose; `com_x, com_y, com_z` then the torso's
    /// `x, y, z, roll, pitch, yaw` for the centre-of-mass circle).
    pub fn reference(&self, t: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        match &self.kind {
            TaskKind::Pose { start, waves, .. } => {
                let (mut r, mut rd, mut rdd) = (start.to_vec(), vec![0.0; 6], vec![0.0; 6]);
                for (k, (a, f)) in waves.iter().enumerate() {
                    let w = std::f64::consts::TAU * f;
                    r[k] += a * (w * t).sin();
                    rd[k] = a * w * (w * t).cos();
                    rdd[k] = -a * w * w * (w * t).sin();
                }
                (r, rd, rdd)
            }
            TaskKind::ComCircle {
                start,
                radius,
                frequency,
                attitude,
                ..
            } => {
                // c(t) = c₀ + ρ (sin ωt, 1 − cos ωt, 0): through c₀, its far side 2ρ
                // towards the left foot (the support is wide across the feet, short along
                // them).
                let w = std::f64::consts::TAU * frequency;
                let (c, sn) = ((w * t).cos(), (w * t).sin());
                let mut r = vec![
                    start[0] + radius * sn,
                    start[1] + radius * (1.0 - c),
                    start[2],
                ];
                let mut rd = vec![radius * w * c, radius * w * sn, 0.0];
                let mut rdd = vec![-radius * w * w * sn, radius * w * w * c, 0.0];
                // The torso's position signals are unused (its rows are the attitude).
                r.extend([0.0, 0.0, 0.0]);
                r.extend(attitude);
                rd.extend([0.0; 6]);
                rdd.extend([0.0; 6]);
                (r, rd, rdd)
            }
        }
    }

    /// The task rows.
    pub fn task(&self) -> Result<Box<dyn Constraint + Send>, DynamicsError> {
        match &self.kind {
            TaskKind::Pose { link, .. } => Ok(Box::new(self.pose_task("base", link)?)),
            TaskKind::ComCircle { link, .. } => Ok(Box::new(ConstraintStack::new(
                "com_and_torso",
                vec![
                    Box::new(CenterOfMassTask::new("com", &self.model)?),
                    Box::new(self.pose_task("torso", link)?.select_rows(&[3, 4, 5])?),
                ],
            )?)),
        }
    }

    /// The robot's generated underactuated law for these contacts and this task
    /// (`ShippedRobot::underactuated_law`), if it ships one.
    pub fn law_kernel(&self) -> Option<UnderactuatedLawKernel> {
        let rows = self.contacts.first()?.rows();
        if self.contacts.iter().any(|c| c.rows() != rows) {
            return None;
        }
        let links: Vec<&str> = self.contacts.iter().map(|c| c.link.as_str()).collect();
        // The base pose: the base's coordinates; the centre of mass: every coordinate.
        let task_links: Vec<&str> = match &self.kind {
            TaskKind::Pose { link, .. } => vec![link],
            TaskKind::ComCircle { .. } => vec![],
        };
        let task_rows = self.task().ok()?.rows();
        self.robot
            .underactuated_law(&links, rows, &task_links, task_rows)
    }

    /// The contact rows, anchored at the start.
    pub fn contact_set(&self) -> Result<ContactSet, DynamicsError> {
        let set = ContactSet::new("stance", &self.model, self.contacts.clone(), &self.q0)?;
        let links: Vec<&str> = self.contacts.iter().map(|c| c.link.as_str()).collect();
        match self.robot.link_motion(&links) {
            Some(kernel) => set.with_link_motion(kernel),
            None => Ok(set),
        }
    }

    /// The pose task `name` of `link`'s origin, its rows from the generated link motion
    /// when the robot has it for that link.
    fn pose_task(&self, name: &str, link: &str) -> Result<FramePoseTask, DynamicsError> {
        let task = FramePoseTask::new(name, &self.model, link, [0.0; 3])?;
        match self.robot.link_motion(&[link]) {
            Some(kernel) => task.with_link_motion(kernel),
            None => Ok(task),
        }
    }

    /// The start velocity on the contacts and the task: `[A_c; A_t] v = [0; ṙ(0)]` (least
    /// squares, minimum norm).
    pub fn start_velocity(&self) -> Result<Vec<f64>, DynamicsError> {
        let n = self.model.nv();
        let (mut contacts, mut task) = (self.contact_set()?, self.task()?);
        let (r, rd, rdd) = self.reference(0.0);
        let zero = vec![0.0; n];
        let mut tc = ConstraintBuffers::new(&contacts);
        let mut tt = ConstraintBuffers::new(task.as_ref());
        contacts.evaluate(
            &ConstraintState::new(&self.q0, &zero, 0.0, &[]),
            &mut tc.terms(),
        )?;
        task.evaluate(
            &ConstraintState::new(&self.q0, &zero, 0.0, &[]).with_reference(&r, &rd, &rdd),
            &mut tt.terms(),
        )?;
        let (mc, mt) = (contacts.rows(), task.rows());
        let mut a = DMatrix::zeros(mc + mt, n);
        a.view_mut((0, 0), (mc, n))
            .copy_from(&DMatrix::from_column_slice(mc, n, &tc.a));
        a.view_mut((mc, 0), (mt, n))
            .copy_from(&DMatrix::from_column_slice(mt, n, &tt.a));
        let mut rhs = DVector::zeros(mc + mt);
        for k in 0..mt {
            rhs[mc + k] = -tt.phi_dot[k]; // Φ̇ = A v − ṙ at v = 0
        }
        let v = a.svd(true, true).solve(&rhs, 1e-12).map_err(|reason| {
            DynamicsError::InvalidArgument {
                name: "start velocity",
                reason: reason.to_string(),
            }
        })?;
        Ok(v.as_slice().to_vec())
    }
}

/// How a contact run goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactRunOptions {
    /// Simulated time (s).
    pub duration: f64,
    /// Continuous: the RK4 rate (Hz). Sampled: the control rate, the integrator 10× faster.
    pub rate: f64,
    /// A zero-order-hold controller at `rate`.
    pub sampled: bool,
    /// Stabilisation of the task and contact rows in the controller.
    pub baumgarte: Baumgarte,
}

/// What a contact run measured, per logged sample.
#[derive(Clone, Debug)]
pub struct ContactRun {
    /// The plant's motion; its torques are the generalised forces `Bτ` (base rows zero).
    pub trajectory: Trajectory,
    /// The actuated joints, in torque order.
    pub actuators: Vec<String>,
    /// The actuator torques `τ` per logged sample (p each).
    pub torques: Vec<f64>,
    /// `‖Φ_t‖∞` of the task per logged sample (m or rad).
    pub task_residual: Vec<f64>,
    /// `‖Φ_c‖∞` of the contacts per logged sample (m).
    pub contact_residual: Vec<f64>,
    /// The smallest friction margin of the forces over each logged interval (N).
    pub friction_margin: Vec<f64>,
    /// max over the run of `|τᵢ| / effortᵢ`.
    pub torque_limit_ratio: f64,
    /// Median wall time of one control step (ns), friction LP included.
    pub control_step_ns_median: f64,
}

impl ContactRun {
    /// The worst task residual.
    pub fn max_task_residual(&self) -> f64 {
        self.task_residual.iter().fold(0.0, |a: f64, b| a.max(*b))
    }
    /// The worst contact residual.
    pub fn max_contact_residual(&self) -> f64 {
        self.contact_residual
            .iter()
            .fold(0.0, |a: f64, b| a.max(*b))
    }
    /// The smallest friction margin (≥ 0: every force inside its cone throughout).
    pub fn min_friction_margin(&self) -> f64 {
        self.friction_margin
            .iter()
            .fold(f64::INFINITY, |a, b| a.min(*b))
    }
}

/// Simulate `scenario`: the generated kernels' `M`, `h` in the controller, the generic model
/// with the ideal contacts as the plant.
pub fn run_contact_tracking(
    scenario: &ContactScenario,
    options: &ContactRunOptions,
) -> Result<ContactRun, DynamicsError> {
    let model = &scenario.model;
    let n = model.nv();
    let (mut contacts, mut task) = (scenario.contact_set()?, scenario.task()?);
    let mut ground = contacts.clone();
    let v0 = scenario.start_velocity()?;
    let actuation = model.actuation_matrix(&[])?;
    let p = actuation.len() / n;
    let actuated = model.actuated_velocities(&[])?;
    let effort: Vec<f64> = actuated
        .iter()
        .map(|&v| model.joints()[model.velocity_joint(v)].limits.effort)
        .collect();
    let mut controller_robot = (scenario.robot.generated)();
    let tracker_options = ContactTrackerOptions {
        task_baumgarte: options.baumgarte,
        contact_baumgarte: options.baumgarte,
        posture: scenario.posture.clone(),
        law: UnderactuatedOptions {
            velocity_parents: Some(model.velocity_parents()),
            ..UnderactuatedOptions::default()
        },
        ..ContactTrackerOptions::default()
    };
    let mut tracker = ContactTracker::new(
        controller_robot.as_ref(),
        actuation.clone(),
        &contacts,
        task.as_ref(),
        tracker_options,
    )?;
    if let Some(kernel) = scenario.law_kernel() {
        tracker = tracker.with_law_kernel(kernel)?;
    }
    // Per control call: the margin (folded into the logged intervals below) and the time.
    let mut calls: Vec<(f64, f64, Vec<f64>)> = Vec::new();
    let mut step_ns: Vec<f64> = Vec::new();
    let mut controller = |t: f64, q: &[f64], v: &[f64], force: &mut [f64]| {
        let (r, rd, rdd) = scenario.reference(t);
        let state = ConstraintState::new(q, v, t, &[]).with_reference(&r, &rd, &rdd);
        let start = Instant::now();
        let tau = tracker
            .control(
                controller_robot.as_mut(),
                &mut contacts,
                task.as_mut(),
                &state,
            )?
            .to_vec();
        step_ns.push(start.elapsed().as_secs_f64() * 1e9);
        force.iter_mut().for_each(|x| *x = 0.0);
        for (j, &vj) in actuated.iter().enumerate() {
            force[vj] = tau[j];
        }
        let margin = tracker.margin().map_or(f64::INFINITY, |m| m.margin);
        calls.push((t, margin, tau));
        Ok(())
    };
    let mut plant_robot = ModelDynamics::new(model.clone());
    let mut plant = Plant::new(&mut plant_robot).with_constraint(&mut ground, 0.0)?;
    let sim = if options.sampled {
        SimOptions {
            dt: 1.0 / (10.0 * options.rate),
            duration: options.duration,
            mode: ControlMode::Sampled {
                period: 1.0 / options.rate,
            },
            log_every: 10,
        }
    } else {
        SimOptions {
            dt: 1.0 / options.rate,
            duration: options.duration,
            mode: ControlMode::Continuous,
            log_every: 1,
        }
    };
    let trajectory = simulate(&mut plant, &mut controller, &scenario.q0, &v0, &sim)?;
    // Residuals along the logged motion, evaluated afresh.
    let (mut check_contacts, mut check_task) = (scenario.contact_set()?, scenario.task()?);
    let mut tc = ConstraintBuffers::new(&check_contacts);
    let mut tt = ConstraintBuffers::new(check_task.as_ref());
    let infinity_norm = |x: &[f64]| x.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let (mut task_residual, mut contact_residual) = (Vec::new(), Vec::new());
    let mut torques = Vec::with_capacity(trajectory.len() * p);
    for k in 0..trajectory.len() {
        let t = trajectory.times()[k];
        let (q, v) = (trajectory.motion.q(k), trajectory.motion.qd(k));
        let (r, rd, rdd) = scenario.reference(t);
        check_task.evaluate(
            &ConstraintState::new(q, v, t, &[]).with_reference(&r, &rd, &rdd),
            &mut tt.terms(),
        )?;
        check_contacts.evaluate(&ConstraintState::new(q, v, t, &[]), &mut tc.terms())?;
        task_residual.push(infinity_norm(&tt.phi));
        contact_residual.push(infinity_norm(&tc.phi));
        torques.extend(actuated.iter().map(|&vj| trajectory.tau(k)[vj]));
    }
    // The smallest margin of the control calls since the previous logged time (the last
    // one carried over where no call fell in between).
    let mut friction_margin = Vec::with_capacity(trajectory.len());
    let (mut next, mut last) = (0, f64::INFINITY);
    for &t in trajectory.times() {
        let mut worst: Option<f64> = None;
        while next < calls.len() && calls[next].0 <= t + 1e-12 {
            worst = Some(worst.map_or(calls[next].1, |w| w.min(calls[next].1)));
            next += 1;
        }
        last = worst.unwrap_or(last);
        friction_margin.push(last);
    }
    let torque_limit_ratio = calls
        .iter()
        .flat_map(|(_, _, tau)| tau.iter().zip(&effort).map(|(t, e)| t.abs() / e))
        .fold(0.0, f64::max);
    step_ns.sort_by(f64::total_cmp);
    Ok(ContactRun {
        actuators: actuated
            .iter()
            .map(|&v| model.joints()[model.velocity_joint(v)].name.clone())
            .collect(),
        torques,
        task_residual,
        contact_residual,
        friction_margin,
        torque_limit_ratio,
        control_step_ns_median: step_ns.get(step_ns.len() / 2).copied().unwrap_or(0.0),
        trajectory,
    })
}
