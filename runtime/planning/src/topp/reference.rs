//! A time-optimal solution as a joint reference: [`ToppReference`] follows a
//! [`ToppSolution`] along the path it was solved on, for tracking controllers.

use crate::path::Path;
use crate::topp::ToppSolution;
use gendyn_core::error::DynamicsError;
use gendyn_core::trajectory::JointReference;

/// The motion of a [`ToppSolution`] along its path: `q = γ(s(t))`, `q̇ = γ′ ṡ`,
/// `q̈ = γ″ ṡ² + γ′ s̈`, with `s(t)` exact within each stage (constant `s̈`).
pub struct ToppReference<'a> {
    solution: &'a ToppSolution,
    path: &'a dyn Path,
}

impl<'a> ToppReference<'a> {
    /// The reference of `solution` on `path` (the path it was solved on).
    pub fn new(solution: &'a ToppSolution, path: &'a dyn Path) -> Result<Self, DynamicsError> {
        if path.dof() != solution.nv() {
            return Err(DynamicsError::Dimension {
                name: "path coordinates",
                got: path.dof(),
                expected: solution.nv(),
            });
        }
        if path.nq() != path.dof() {
            return Err(DynamicsError::InvalidArgument {
                name: "path",
                reason: format!(
                    "its configuration has {} entries for {} coordinates: a joint reference runs on a vector space (resample the solution instead, ToppSolution::resample)",
                    path.nq(),
                    path.dof()
                ),
            });
        }
        Ok(ToppReference { solution, path })
    }
}

impl JointReference for ToppReference<'_> {
    fn nv(&self) -> usize {
        self.path.dof()
    }
    fn duration(&self) -> f64 {
        self.solution.duration
    }
    fn sample(
        &self,
        t: f64,
        q: &mut [f64],
        qd: &mut [f64],
        qdd: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let (s, sd, sdd) = self
            .solution
            .path_state(t.clamp(0.0, self.solution.duration));
        self.path
            .eval(s, q, qd, qdd)
            .map_err(|e| DynamicsError::Reference {
                t,
                reason: e.to_string(),
            })?;
        for i in 0..qd.len() {
            let (d1, d2) = (qd[i], qdd[i]);
            qd[i] = d1 * sd;
            qdd[i] = d2 * sd * sd + d1 * sdd;
        }
        Ok(())
    }
}
