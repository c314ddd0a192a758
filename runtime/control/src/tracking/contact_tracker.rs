//! One control step of a robot in contact: `M`, `h` from a [`Dynamics`], the contact rows
//! and their cones from a [`ContactSet`], the task rows from any [`Constraint`] (e.g. a
//! `FramePoseTask` on the base), Baumgarte terms on both, the [`UnderactuatedLaw`], and
//! optionally the [`FrictionMargin`] objective for the null-space torque. Configured once,
//! allocation-free per step (the friction LP after its first solve).

// Index loops over small vectors read as the formulas do.
#![allow(clippy::needless_range_loop)]

use super::{
    Baumgarte, FrictionMargin, MarginOutcome, Secondary, UnderactuatedLaw, UnderactuatedOptions,
};
use gendyn_core::constraint::{Constraint, ConstraintBuffers, ConstraintState};
use gendyn_core::contact::ContactSet;
use gendyn_core::dynamics::{check_input, Dynamics};
use gendyn_core::error::DynamicsError;

/// How a [`ContactTracker`] runs.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactTrackerOptions {
    /// The law's torque weight and rank tolerance.
    pub law: UnderactuatedOptions,
    /// Stabilisation of the task rows (default off: the continuous-time law).
    pub task_baumgarte: Baumgarte,
    /// Stabilisation of the contact rows (default off).
    pub contact_baumgarte: Baumgarte,
    /// Pick the null-space torque of largest friction margin (default true), the margin
    /// capped at this many newtons; `None`: the `W`-minimum torque.
    pub friction_margin_cap: Option<f64>,
    /// Torque limits `(lower, upper)` for the friction objective (default none).
    pub torque_limits: Option<(Vec<f64>, Vec<f64>)>,
    /// A posture for the motion the task and contacts leave free (a humanoid's arms): among
    /// the exact torques, the one whose motion is `M`-closest to `w = k_p (q_rest ⊖ q) −
    /// k_d q̇` (`rest`: `nq` entries; default none: the `W`-minimum torque).
    pub posture: Option<super::Posture>,
}

impl Default for ContactTrackerOptions {
    fn default() -> Self {
        ContactTrackerOptions {
            law: UnderactuatedOptions::default(),
            task_baumgarte: Baumgarte::OFF,
            contact_baumgarte: Baumgarte::OFF,
            friction_margin_cap: Some(1e4),
            torque_limits: None,
            posture: None,
        }
    }
}

/// A complete control step for a robot in contact (see the module docs).
#[derive(Clone, Debug)]
pub struct ContactTracker {
    law: UnderactuatedLaw,
    margin: Option<FrictionMargin>,
    last_margin: Option<MarginOutcome>,
    actuation: Vec<f64>,
    task_baumgarte: Baumgarte,
    contact_baumgarte: Baumgarte,
    torque_limits: Option<(Vec<f64>, Vec<f64>)>,
    mass: Vec<f64>,
    h: Vec<f64>,
    contact_terms: ConstraintBuffers,
    task_terms: ConstraintBuffers,
    b_c: Vec<f64>,
    b_t: Vec<f64>,
    tau: Vec<f64>,
    posture: Option<super::Posture>,
    w: Vec<f64>,
}

impl ContactTracker {
    /// For `robot` with actuation matrix `actuation` (n×p column-major, e.g.
    /// `Model::actuation_matrix`), the contacts and the task. Errs on sizes that do not
    /// agree or options out of range.
    pub fn new(
        robot: &dyn Dynamics,
        actuation: Vec<f64>,
        contacts: &ContactSet,
        task: &dyn Constraint,
        options: ContactTrackerOptions,
    ) -> Result<Self, DynamicsError> {
        let n = robot.nv();
        let p = gendyn_core::underactuated::actuator_count(n, &actuation)?;
        check_input("actuation", &actuation, actuation.len())?;
        for (name, c) in [
            ("contact coordinates", contacts as &dyn Constraint),
            ("task coordinates", task),
        ] {
            if c.nv() != n || c.nq() != robot.nq() {
                return Err(DynamicsError::Dimension {
                    name,
                    got: c.nv(),
                    expected: n,
                });
            }
        }
        let (mc, mt) = (contacts.rows(), task.rows());
        if let Some((lo, hi)) = &options.torque_limits {
            check_input("torque lower limits", lo, p)?;
            check_input("torque upper limits", hi, p)?;
        }
        if let Some(posture) = &options.posture {
            let bad = |reason: String| DynamicsError::InvalidArgument {
                name: "posture",
                reason,
            };
            let rest = posture
                .rest
                .as_ref()
                .ok_or_else(|| bad("needs a rest configuration".into()))?;
            check_input("posture rest", rest, robot.nq())?;
            if !(posture.kp.is_finite()
                && posture.kp >= 0.0
                && posture.kd.is_finite()
                && posture.kd >= 0.0)
            {
                return Err(bad(format!(
                    "gains must be finite and ≥ 0, got kp = {}, kd = {}",
                    posture.kp, posture.kd
                )));
            }
        }
        let margin = match options.friction_margin_cap {
            Some(cap) => {
                let mut cone = vec![0.0; contacts.cone_rows() * mc];
                contacts.cone_matrix(&mut cone)?;
                Some(FrictionMargin::new(n, p, mc, &cone, cap)?)
            }
            None => None,
        };
        Ok(ContactTracker {
            law: UnderactuatedLaw::new(n, p, mc, mt, options.law)?,
            margin,
            last_margin: None,
            actuation,
            task_baumgarte: options.task_baumgarte,
            contact_baumgarte: options.contact_baumgarte,
            torque_limits: options.torque_limits,
            mass: vec![0.0; n * n],
            h: vec![0.0; n],
            contact_terms: ConstraintBuffers::new(contacts),
            task_terms: ConstraintBuffers::new(task),
            b_c: vec![0.0; mc],
            b_t: vec![0.0; mt],
            tau: vec![0.0; p],
            posture: options.posture,
            w: vec![0.0; n],
        })
    }

    /// Run the robot's generated law for these contacts and this task (see
    /// [`UnderactuatedLaw::with_kernel`]) wherever it applies. Errs on a kernel of other
    /// sizes or with a torque weight set.
    pub fn with_law_kernel(
        mut self,
        kernel: gendyn_core::UnderactuatedLawKernel,
    ) -> Result<Self, DynamicsError> {
        self.law = self.law.with_kernel(kernel)?;
        Ok(self)
    }

    /// The actuator torques (p) at `state` (the robot's `q`, `q̇`, the time and the task's
    /// parameters and reference signals; the contacts take none). With a determined law
    /// kernel attached and no posture, the rows come first and the robot's inverse
    /// dynamics at the `q̈` they fix gives `M q̈ + h` (`UnderactuatedLaw::run_rows_first`);
    /// otherwise, or where that does not apply, `M` and `h` and the law from them.
    pub fn control(
        &mut self,
        robot: &mut dyn Dynamics,
        contacts: &mut ContactSet,
        task: &mut dyn Constraint,
        state: &ConstraintState<'_>,
    ) -> Result<&[f64], DynamicsError> {
        contacts.evaluate(
            &ConstraintState::new(state.q, state.qd, state.t, &[]),
            &mut self.contact_terms.terms(),
        )?;
        task.evaluate(state, &mut self.task_terms.terms())?;
        let Baumgarte { alpha, beta, gamma } = self.contact_baumgarte;
        self.contact_terms
            .stabilised_b(alpha, beta, gamma, &mut self.b_c);
        let Baumgarte { alpha, beta, gamma } = self.task_baumgarte;
        self.task_terms
            .stabilised_b(alpha, beta, gamma, &mut self.b_t);
        let secondary = match &self.posture {
            Some(posture) => {
                let n = self.w.len();
                let rest = posture.rest.as_deref().unwrap_or(state.q);
                match robot.configuration_space() {
                    Some(space) => {
                        gendyn_core::configuration::difference(&space, state.q, rest, &mut self.w)?
                    }
                    None => {
                        for i in 0..n {
                            self.w[i] = rest[i] - state.q[i];
                        }
                    }
                }
                for i in 0..n {
                    self.w[i] = posture.kp * self.w[i] - posture.kd * state.qd[i];
                }
                Secondary::Acceleration(&self.w)
            }
            None => Secondary::None,
        };
        // A determined law kernel takes `f = M q̈ + h` from the robot's inverse dynamics
        // at the `q̈` the rows fix: no `M` at all. Otherwise (or where it does not apply)
        // the law from `M` and `h`.
        let rows_first = matches!(secondary, Secondary::None)
            && self.law.run_rows_first(
                |qdd, f| robot.inverse_dynamics(state.q, state.qd, qdd, f),
                &self.actuation,
                &self.contact_terms.a,
                &self.b_c,
                &self.task_terms.a,
                &self.b_t,
                &mut self.tau,
            )?;
        if !rows_first {
            robot.mass_matrix_and_nonlinear_effects(
                state.q,
                state.qd,
                &mut self.mass,
                &mut self.h,
            )?;
            self.law.run(
                &self.mass,
                &self.h,
                &self.actuation,
                &self.contact_terms.a,
                &self.b_c,
                &self.task_terms.a,
                &self.b_t,
                secondary,
                &mut self.tau,
            )?;
        }
        self.last_margin = match &mut self.margin {
            Some(objective) => {
                let limits = self
                    .torque_limits
                    .as_ref()
                    .map(|(lo, hi)| (lo.as_slice(), hi.as_slice()));
                Some(objective.solve(
                    &self.law,
                    &self.actuation,
                    &self.contact_terms.a,
                    limits,
                    &mut self.tau,
                )?)
            }
            None => None,
        };
        Ok(&self.tau)
    }

    /// The contact forces the last torque implies (the friction objective's when it ran).
    pub fn contact_force(&self) -> &[f64] {
        match (&self.margin, &self.last_margin) {
            (Some(objective), Some(_)) => objective.contact_force(),
            _ => self.law.contact_force(),
        }
    }
    /// The friction objective's outcome of the last step (`None` when it is off).
    pub fn margin(&self) -> Option<MarginOutcome> {
        self.last_margin
    }
    /// The law (its parts and residuals after the last step).
    pub fn law(&self) -> &UnderactuatedLaw {
        &self.law
    }
    /// The contact rows of the last step.
    pub fn contact_terms(&self) -> &ConstraintBuffers {
        &self.contact_terms
    }
    /// The task rows of the last step.
    pub fn task_terms(&self) -> &ConstraintBuffers {
        &self.task_terms
    }
    /// The actuation matrix `B` (n×p).
    pub fn actuation(&self) -> &[f64] {
        &self.actuation
    }
}
