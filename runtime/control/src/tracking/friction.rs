//! The secondary objective of the underactuated law that keeps the contact forces inside
//! their friction cones: among all exact tracking torques, the one whose forces have the
//! largest margin to the nearest cone face (docs/theory.md §3, "Robots in contact").
//!
//! The same motion `q̈` as the law's torque `τ*` (with its forces `λ*`) means, by
//! `M q̈ + h = Bτ + A_cᵀλ`, the same generalised force: `Bτ + A_cᵀλ = Bτ* + A_cᵀλ*`. So with
//! the cones `G λ ≤ 0` (rows `Gᵢ`, e.g. from `ContactSet::cone_matrix`) the linear program
//!
//! ```text
//! maximise s   over (τ, λ, s)
//! subject to  B τ + A_cᵀ λ = B τ* + A_cᵀ λ*             (the same motion as τ*)
//!             Gᵢ λ + ‖Gᵢ‖ s ≤ 0            for every face i
//!             τ_lo ≤ τ ≤ τ_hi,  s ≤ s_cap
//! ```
//!
//! changes only the internal forces between the contacts: every acceleration — the
//! task's, the contacts', a posture's — is `τ*`'s (and `A_c q̈ = b_c` still holds, so the
//! new `λ` is the force the contacts exert under the new `τ`); `s` is the smallest distance
//! of a force to a face. A
//! negative optimum says no torque keeps every force inside its cone (the task then needs
//! other contacts, or less acceleration); an infeasible program says the torque limits
//! cannot realise the task at all. Solved by the vertex simplex of `gendyn_core::lp`,
//! allocation-free after its first solve (the simplex sizes its tableau then).

// Index loops over small matrices read as the formulas do.
#![allow(clippy::needless_range_loop)]

use super::UnderactuatedLaw;
use gendyn_core::dynamics::check_input;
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
    n: usize,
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
    lambda: Vec<f64>,
}

impl FrictionMargin {
    /// For `n` velocities, `p` actuators, `m_c` contact forces and the cone `G` (row-major,
    /// `faces × m_c`);
    /// the margin is capped at `cap` (N, > 0) to keep the program bounded. Errs on sizes or
    /// a face that is all zeros.
    pub fn new(
        n: usize,
        p: usize,
        mc: usize,
        cone: &[f64],
        cap: f64,
    ) -> Result<Self, DynamicsError> {
        if mc == 0 || !cone.len().is_multiple_of(mc) || cone.is_empty() {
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
        let vars = p + mc + 1 + faces;
        Ok(FrictionMargin {
            n,
            p,
            mc,
            faces,
            cone: cone.to_vec(),
            norms,
            cap,
            lp: {
                // Consecutive control steps start from the last optimal basis: while it stays
                // optimal the torque moves continuously with the state instead of jumping
                // between equally good vertices (and fewer pivots remain).
                let mut lp = LpSolver::new();
                lp.set_warm_start(true);
                lp
            },
            e: Vec::with_capacity(vars * (faces + n)),
            f: Vec::with_capacity(faces + n),
            lo: vec![0.0; vars],
            hi: vec![0.0; vars],
            c: vec![0.0; vars],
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

    /// Replace `tau` (the law's torque from its last run, length p) by the torque of the
    /// same motion with the largest friction margin within `torque_limits` (`(lower,
    /// upper)`, or unbounded); `actuation` (`B`, n×p) and `a_c` (m_c×n) are the law's, both
    /// column-major. Errs when the limits cannot give that motion (`tau` is left as it was).
    pub fn solve(
        &mut self,
        law: &UnderactuatedLaw,
        actuation: &[f64],
        a_c: &[f64],
        torque_limits: Option<(&[f64], &[f64])>,
        tau: &mut [f64],
    ) -> Result<MarginOutcome, DynamicsError> {
        let (n, p, mc, _) = law.sizes();
        if n != self.n || p != self.p || mc != self.mc {
            return Err(DynamicsError::InvalidArgument {
                name: "friction margin",
                reason: format!(
                    "sized for {} velocities, {} actuators and {} contact rows, the law has {n}, {p} and {mc}",
                    self.n, self.p, self.mc
                ),
            });
        }
        check_input("actuation", actuation, n * p)?;
        check_input("A_c", a_c, mc * n)?;
        check_input("tau", tau, p)?;
        if let Some((lo, hi)) = torque_limits {
            check_input("torque lower limits", lo, p)?;
            check_input("torque upper limits", hi, p)?;
        }
        let faces = self.faces;
        let vars = p + mc + 1 + faces;
        let rows = n + faces;
        let lambda_star = law.contact_force();
        let margin_before = self.margin_of(lambda_star);
        self.e.clear();
        self.e.resize(rows * vars, 0.0);
        self.f.clear();
        self.f.resize(rows, 0.0);
        // B τ + A_cᵀ λ = B τ* + A_cᵀ λ*.
        for k in 0..n {
            let row = &mut self.e[k * vars..(k + 1) * vars];
            let mut rhs = 0.0;
            for j in 0..p {
                row[j] = actuation[k + n * j];
                rhs += row[j] * tau[j];
            }
            for i in 0..mc {
                row[p + i] = a_c[i + mc * k];
                rhs += row[p + i] * lambda_star[i];
            }
            self.f[k] = rhs;
        }
        // Gᵢ λ + ‖Gᵢ‖ s + slackᵢ = 0.
        for i in 0..faces {
            let row = &mut self.e[(n + i) * vars..(n + i + 1) * vars];
            row[p..p + mc].copy_from_slice(&self.cone[i * mc..(i + 1) * mc]);
            row[p + mc] = self.norms[i];
            row[p + mc + 1 + i] = 1.0;
        }
        for j in 0..p {
            (self.lo[j], self.hi[j]) = match torque_limits {
                Some((lo, hi)) => (lo[j], hi[j]),
                None => (f64::NEG_INFINITY, f64::INFINITY),
            };
        }
        for i in 0..mc {
            (self.lo[p + i], self.hi[p + i]) = (f64::NEG_INFINITY, f64::INFINITY);
        }
        (self.lo[p + mc], self.hi[p + mc]) = (f64::NEG_INFINITY, self.cap);
        for i in 0..faces {
            (self.lo[p + mc + 1 + i], self.hi[p + mc + 1 + i]) = (0.0, f64::INFINITY);
        }
        self.c.iter_mut().for_each(|x| *x = 0.0);
        self.c[p + mc] = 1.0;
        match self
            .lp
            .maximize(&self.e, &self.f, &self.lo, &self.hi, &self.c)
        {
            LpStatus::Optimal => {}
            LpStatus::Infeasible => {
                return Err(DynamicsError::InvalidArgument {
                    name: "torque limits",
                    reason: "no torque within the limits gives this motion with these contacts"
                        .into(),
                })
            }
            // The margin is capped and τ, λ carry no cost: only numerical trouble ends here.
            LpStatus::Unbounded | LpStatus::IterationLimit => {
                return Err(DynamicsError::NotConverged {
                    what: "friction-margin LP",
                    residual: f64::INFINITY,
                })
            }
        }
        let y = self.lp.solution();
        tau.copy_from_slice(&y[..p]);
        self.lambda.copy_from_slice(&y[p..p + mc]);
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
