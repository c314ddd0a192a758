//! The secondary objective of the underactuated law that keeps the contact forces inside
//! their friction cones: among all exact tracking torques, the one whose forces have the
//! largest margin to the nearest cone face (docs/theory.md §3, "Robots in contact").
//!
//! With the law's affine force map `λ(τ) = λ₀ + Λ τ` and task equations `E τ = r`, and the
//! cones `G λ ≤ 0` (rows `Gᵢ`, e.g. from `ContactSet::cone_matrix`), the linear program
//!
//! ```text
//! maximise s   over (τ, s)
//! subject to  E τ = E τ*                                 (the same task accelerations as τ*)
//!             Gᵢ (λ₀ + Λ τ) + ‖Gᵢ‖ s ≤ 0   for every face i
//!             τ_lo ≤ τ ≤ τ_hi,  s ≤ s_cap
//! ```
//!
//! (`τ*` the law's torque) moves only the null-space part of the torque, so the task and the
//! contacts hold exactly as before; `s` is the smallest distance of a force to a face. A
//! negative optimum says no torque keeps every force inside its cone (the task then needs
//! other contacts, or less acceleration); an infeasible program says the torque limits
//! cannot realise the task at all. Solved by the vertex simplex of `gendyn_core::lp`,
//! allocation-free after its first solve (the simplex sizes its tableau then).

// Index loops over small matrices read as the formulas do.
#![allow(clippy::needless_range_loop)]

use super::UnderactuatedLaw;
use gendyn_core::dynamics::{check_input, check_output};
use gendyn_core::error::DynamicsError;
use gendyn_core::lp::{LpSolver, LpStatus};

/// What [`FrictionMargin::solve`] found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MarginOutcome {
    /// The largest smallest margin `s` (N; ≥ 0: every force inside its cone).
    pub margin: f64,
    /// The margin of the law's own torque `τ*`, for comparison.
    pub margin_before: f64,
    /// Simplex pivots taken.
    pub pivots: usize,
}

/// The friction-margin objective (see the module docs) for one law's sizes and a cone
/// matrix.
#[derive(Clone, Debug)]
pub struct FrictionMargin {
    p: usize,
    mc: usize,
    faces: usize,
    cone: Vec<f64>,
    norms: Vec<f64>,
    cap: f64,
    lp: LpSolver,
    e: Vec<f64>,
    f: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    c: Vec<f64>,
    column: Vec<f64>,
    gl: Vec<f64>,
    lambda: Vec<f64>,
}

impl FrictionMargin {
    /// For `p` actuators, `m_c` contact forces and the cone `G` (row-major, `faces × m_c`);
    /// the margin is capped at `cap` (N, > 0) to keep the program bounded. Errs on sizes or
    /// a face that is all zeros.
    pub fn new(p: usize, mc: usize, cone: &[f64], cap: f64) -> Result<Self, DynamicsError> {
        if mc == 0 || cone.len() % mc != 0 || cone.is_empty() {
            return Err(DynamicsError::InvalidArgument {
                name: "cone",
                reason: format!(
                    "needs whole rows of {mc} entries, got {} entries",
                    cone.len()
                ),
            });
        }
        check_input("cone", cone, cone.len())?;
        if !(cap.is_finite() && cap > 0.0) {
            return Err(DynamicsError::InvalidArgument {
                name: "cap",
                reason: format!("must be finite and > 0, got {cap}"),
            });
        }
        let faces = cone.len() / mc;
        let norms: Vec<f64> = cone
            .chunks(mc)
            .map(|row| row.iter().map(|x| x * x).sum::<f64>().sqrt())
            .collect();
        if let Some(i) = norms.iter().position(|n| *n == 0.0) {
            return Err(DynamicsError::InvalidArgument {
                name: "cone",
                reason: format!("face {i} is all zeros"),
            });
        }
        let vars = p + 1 + faces;
        Ok(FrictionMargin {
            p,
            mc,
            faces,
            cone: cone.to_vec(),
            norms,
            cap,
            lp: LpSolver::new(),
            e: Vec::with_capacity(vars * (faces + 64)),
            f: Vec::with_capacity(faces + 64),
            lo: vec![0.0; vars],
            hi: vec![0.0; vars],
            c: vec![0.0; vars],
            column: vec![0.0; mc],
            gl: vec![0.0; faces * p],
            lambda: vec![0.0; mc],
        })
    }

    /// The margin of the forces `λ`: `min −Gᵢλ / ‖Gᵢ‖`.
    pub fn margin_of(&self, lambda: &[f64]) -> f64 {
        (0..self.faces)
            .map(|i| {
                let row = &self.cone[i * self.mc..(i + 1) * self.mc];
                -row.iter().zip(lambda).map(|(a, b)| a * b).sum::<f64>() / self.norms[i]
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Replace `tau` (the law's torque from its last run, length p) by the exact tracking
    /// torque of largest friction margin within `torque_limits` (`(lower, upper)`, or
    /// unbounded). Errs when the limits cannot realise the task (`tau` is left as it was).
    pub fn solve(
        &mut self,
        law: &mut UnderactuatedLaw,
        torque_limits: Option<(&[f64], &[f64])>,
        tau: &mut [f64],
    ) -> Result<MarginOutcome, DynamicsError> {
        let (_, p, mc, mt) = law.sizes();
        if p != self.p || mc != self.mc {
            return Err(DynamicsError::InvalidArgument {
                name: "friction margin",
                reason: format!(
                    "sized for {} actuators and {} contact rows, the law has {p} and {mc}",
                    self.p, self.mc
                ),
            });
        }
        check_output("tau", tau, p)?;
        check_input("tau", tau, p)?;
        let faces = self.faces;
        let vars = p + 1 + faces;
        let rows = mt + faces;
        let margin_before = self.margin_of(law.contact_force());
        // G Λ, column by column of Λ.
        for j in 0..p {
            law.contact_force_column(j, &mut self.column);
            for i in 0..faces {
                let row = &self.cone[i * mc..(i + 1) * mc];
                self.gl[i * p + j] = row.iter().zip(&self.column).map(|(a, b)| a * b).sum();
            }
        }
        let lambda0 = law.contact_force_at_zero_torque();
        let e_task = law.task_matrix();
        self.e.clear();
        self.e.resize(rows * vars, 0.0);
        self.f.clear();
        self.f.resize(rows, 0.0);
        for k in 0..mt {
            for j in 0..p {
                self.e[k * vars + j] = e_task[k + mt * j];
            }
            self.f[k] = (0..p).map(|j| e_task[k + mt * j] * tau[j]).sum();
        }
        for i in 0..faces {
            let r = mt + i;
            for j in 0..p {
                self.e[r * vars + j] = self.gl[i * p + j];
            }
            self.e[r * vars + p] = self.norms[i];
            self.e[r * vars + p + 1 + i] = 1.0;
            let row = &self.cone[i * mc..(i + 1) * mc];
            self.f[r] = -row.iter().zip(lambda0).map(|(a, b)| a * b).sum::<f64>();
        }
        for j in 0..p {
            let (lo, hi) = match torque_limits {
                Some((lo, hi)) => (lo[j], hi[j]),
                None => (f64::NEG_INFINITY, f64::INFINITY),
            };
            self.lo[j] = lo;
            self.hi[j] = hi;
            self.c[j] = 0.0;
        }
        self.lo[p] = f64::NEG_INFINITY;
        self.hi[p] = self.cap;
        self.c[p] = 1.0;
        for i in 0..faces {
            self.lo[p + 1 + i] = 0.0;
            self.hi[p + 1 + i] = f64::INFINITY;
            self.c[p + 1 + i] = 0.0;
        }
        if let Some((lo, hi)) = torque_limits {
            check_input("torque lower limits", lo, p)?;
            check_input("torque upper limits", hi, p)?;
        }
        match self
            .lp
            .maximize(&self.e, &self.f, &self.lo, &self.hi, &self.c)
        {
            LpStatus::Optimal => {}
            LpStatus::Infeasible => {
                return Err(DynamicsError::InvalidArgument {
                    name: "torque limits",
                    reason: "no torque within the limits realises the task with these contacts"
                        .into(),
                })
            }
            // The margin is capped and τ carries no cost: only numerical trouble ends here.
            LpStatus::Unbounded | LpStatus::IterationLimit => {
                return Err(DynamicsError::NotConverged {
                    what: "friction-margin LP",
                    residual: f64::INFINITY,
                })
            }
        }
        let y = self.lp.solution();
        tau.copy_from_slice(&y[..p]);
        self.lambda.copy_from_slice(lambda0);
        for j in 0..p {
            law.contact_force_column(j, &mut self.column);
            for i in 0..mc {
                self.lambda[i] += self.column[i] * tau[j];
            }
        }
        Ok(MarginOutcome {
            margin: self.margin_of(&self.lambda),
            margin_before,
            pivots: self.lp.pivots,
        })
    }

    /// The contact forces `λ(τ)` of the last [`FrictionMargin::solve`].
    pub fn contact_force(&self) -> &[f64] {
        &self.lambda
    }
}
