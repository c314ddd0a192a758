//! The result of [`super::solve`]: the optimal `ṡ(s)` on the grid, `s̈` per stage, time
//! stamps, torques, the active bounds, and the joint trajectory resampled at a rate.

use super::{Discretisation, Method, PathTable, Profile, ToppError, ToppLimits, ToppOptions};
use crate::path::{Path, PathError};
use crate::topp::stage::StageStore;
use gendyn_core::trajectory::{sample_times, JointTrajectory};

/// A bound that holds with equality (to 1e-6 of its size) at a grid point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActiveBound {
    /// The torque of actuator `joint` at its upper (`upper = true`) or lower bound.
    Torque {
        /// Actuator index (the coordinate for one actuator per coordinate).
        joint: usize,
        /// Which side.
        upper: bool,
    },
    /// The velocity of `joint` at its bound.
    Velocity {
        /// Coordinate index.
        joint: usize,
    },
    /// The acceleration of `joint` at its upper or lower bound.
    Acceleration {
        /// Coordinate index.
        joint: usize,
        /// Which side.
        upper: bool,
    },
}

/// What kind of point of the maximum velocity curve a switch of the bang-bang control
/// happens at (McCarthy & Bobrow; Pham 2014).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SwitchingKind {
    /// The curve's slope equals the admissible `s̈` there.
    Tangent,
    /// A joint's path inertia `aⱼ` crosses zero on the curve (zero-inertia / singular point).
    Singular,
    /// The curve jumps down (e.g. a path-curvature discontinuity at a spline knot).
    Discontinuity,
    /// Where a velocity-limited arc of the curve can be followed.
    Velocity,
}

/// A switching point used by [`super::Method::Integrate`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwitchingPoint {
    /// Grid index.
    pub index: usize,
    /// Path parameter.
    pub s: f64,
    /// `ṡ` the backward integration started from.
    pub sd: f64,
    /// Why it is a switching point.
    pub kind: SwitchingKind,
}

/// The time-optimal parameterisation on the grid. Stage `i` is `[s[i], s[i+1]]` with
/// constant `s̈ = sdd[i]`, so `ṡ²` is linear and `s(t)` quadratic on it.
#[derive(Clone, Debug, PartialEq)]
pub struct ToppSolution {
    /// Grid points (`N + 1`).
    pub s: Vec<f64>,
    /// `ṡ` at the grid points.
    pub sd: Vec<f64>,
    /// `s̈` per stage (`N`).
    pub sdd: Vec<f64>,
    /// Time at the grid points, from 0.
    pub t: Vec<f64>,
    /// Total time.
    pub duration: f64,
    /// The options solved with (method, discretisation, starting grid, refinement).
    pub options: ToppOptions,
    /// The grid solved on: its stages (after refinement) and the duration's estimated
    /// discretisation error.
    pub grid: GridReport,
    /// The `ṡ²` interval the algorithm kept the profile in at each grid point: the
    /// controllable sets (reach) or `[0, backward profile]` (integrate).
    pub envelope: Vec<(f64, f64)>,
    /// Switching points (integrate; empty for reach).
    pub switching: Vec<SwitchingPoint>,
    /// Stage LPs solved (general systems; 0 for the closed form).
    pub lp_solves: usize,
    /// What the solve noticed about the problem without refusing it: where the path leaves
    /// the robot's joint position limits (TOPP times the path it is given; a spline can
    /// overshoot the limits between waypoints).
    pub warnings: Vec<String>,
    pub(crate) table: PathTable,
    limits: ToppLimits,
}

/// Theorem 4 checked on a solution ([`ToppSolution::saturation_summary`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SaturationSummary {
    /// `L = p + m + 1 − n`.
    pub bound: i64,
    /// The fewest bounds active at a point on a bang-bang arc (`s̈` at the LP's max or min);
    /// the theorem says at least `L`. `None` if no point is on one.
    pub min_on_arcs: Option<usize>,
    /// The fewest over all grid points.
    pub min_all_points: Option<usize>,
    /// Grid points on bang-bang arcs.
    pub points_on_arcs: usize,
    /// The largest `(G [τ; λ] − g)ᵢ` at the points' vertices (0 when every row holds or
    /// there are no inequalities).
    pub max_inequality_violation: f64,
}

/// A time-optimal motion sampled at a fixed rate: the path state `s, ṡ, s̈` per sample and
/// the joint motion ([`JointTrajectory`], the layout of every sampled motion); the last
/// sample is at the end of the motion.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TimedPath {
    /// `s` per sample.
    pub s: Vec<f64>,
    /// `ṡ` per sample.
    pub sd: Vec<f64>,
    /// `s̈` per sample.
    pub sdd: Vec<f64>,
    /// `q = γ(s)`, `q̇ = γ′ ṡ`, `q̈ = γ″ ṡ² + γ′ s̈` at the sample times.
    pub motion: JointTrajectory,
}

/// The grid a solution was found on and how far its duration is from converged (see
/// [`super::Refinement`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridReport {
    /// Stages of the starting grid (`ToppOptions::stages`).
    pub initial_stages: usize,
    /// Stages of the grid solved on last (the solution's).
    pub stages: usize,
    /// Refinement rounds: grids solved after the starting one and its subgrid.
    pub rounds: usize,
    /// The estimated discretisation error of the duration, relative to it (`None` on a
    /// fixed grid, or when no coarser grid could be solved to compare with).
    pub estimated_error: Option<f64>,
    /// Whether the estimate met the tolerance (`false` on a fixed grid, or when the grid
    /// reached `max_stages` first).
    pub converged: bool,
}

/// Time at the grid points of a profile `x = ṡ²` with constant `s̈` per stage (`t` from 0).
/// Errs where the speed is 0 at both ends of a stage (no motion from rest there).
pub(crate) fn grid_times(s: &[f64], x: &[f64]) -> Result<Vec<f64>, ToppError> {
    let mut t = vec![0.0; s.len()];
    for i in 0..s.len() - 1 {
        let v = x[i].max(0.0).sqrt() + x[i + 1].max(0.0).sqrt();
        if v <= 0.0 {
            return Err(ToppError::Infeasible {
                s: s[i],
                reason: "the path speed stays 0 over a whole stage: the bounds allow no \
                         motion from rest there"
                    .into(),
            });
        }
        t[i + 1] = t[i] + 2.0 * (s[i + 1] - s[i]) / v;
    }
    Ok(t)
}

impl ToppSolution {
    pub(crate) fn new(
        table: PathTable,
        limits: ToppLimits,
        options: ToppOptions,
        profile: Profile,
        grid: GridReport,
    ) -> Result<Self, ToppError> {
        let stages = table.stages();
        let sd: Vec<f64> = profile.x.iter().map(|x| x.max(0.0).sqrt()).collect();
        let t = grid_times(&table.s, &profile.x)?;
        Ok(ToppSolution {
            s: table.s.clone(),
            sd,
            sdd: profile.u,
            duration: t[stages],
            t,
            options,
            grid,
            envelope: profile.envelope,
            switching: profile.switching,
            lp_solves: profile.lp_solves,
            warnings: table.warnings.clone(),
            table,
            limits,
        })
    }

    /// Number of stages.
    pub fn stages(&self) -> usize {
        self.sdd.len()
    }

    /// Number of coordinates.
    pub fn nv(&self) -> usize {
        self.table.n
    }

    /// The method solved with.
    pub fn method(&self) -> Method {
        self.options.method
    }

    /// The discretisation solved with.
    pub fn discretisation(&self) -> Discretisation {
        self.options.discretisation
    }

    /// The limits solved with.
    pub fn limits(&self) -> &ToppLimits {
        &self.limits
    }

    /// Number of configuration entries (`nv` on a vector space).
    pub fn nq(&self) -> usize {
        self.table.nq
    }

    /// `γ(s_i)` (`nq` entries), `γ′(s_i)` (`nv`) at grid point `i`.
    pub fn path_point(&self, i: usize) -> (&[f64], &[f64]) {
        let (n, nq) = (self.table.n, self.table.nq);
        (
            &self.table.q[i * nq..(i + 1) * nq],
            &self.table.dq[i * n..(i + 1) * n],
        )
    }

    /// The stage whose `s̈` applies at grid point `i` going forward (the last point takes
    /// the last stage's).
    fn stage_of(&self, i: usize) -> usize {
        i.min(self.stages() - 1)
    }

    /// Whether the solve was for a general system (actuation matrix or internal forces)
    /// rather than one actuator per coordinate.
    pub fn is_general(&self) -> bool {
        !self.table.actuation.is_empty() || self.table.m > 0
    }

    /// Number of actuators `p`.
    pub fn actuators(&self) -> usize {
        self.table.p
    }

    /// Number of internal forces `m`.
    pub fn internal_forces(&self) -> usize {
        self.table.m
    }

    /// Theorem 4's lower bound on the saturated actuators and internal forces,
    /// `L = p + m + 1 − n` (may be ≤ 0: no guarantee).
    pub fn theorem_bound(&self) -> i64 {
        self.table.p as i64 + self.table.m as i64 + 1 - self.table.n as i64
    }

    /// The actuator torques and internal forces at grid point `i` and which are at a bound
    /// (within `rel` of its size), from a vertex of the point's LP at the profile's
    /// `(s̈, ṡ²)` (see [`super::general::Saturation`] for the rule; at the last point, where
    /// no stage starts, the minimum `s̈`). `None` if the point's LP
    /// has no solution there (cannot happen on a solved collocation problem).
    pub fn saturation(&self, i: usize, rel: f64) -> Option<super::general::Saturation> {
        if !self.is_general() {
            return self.saturation_closed_form(i, rel);
        }
        let mut lp =
            super::general::LpStages::new(&self.table, &self.limits, self.options.discretisation);
        let x = self.sd[i] * self.sd[i];
        let u = (i < self.stages()).then(|| self.sdd[i]);
        lp.saturation(i, u, x, rel)
    }

    /// [`ToppSolution::saturation`] for one actuator per coordinate and no internal forces,
    /// in O(n): the torque `τ = a s̈ + b ṡ² + c` is unique at `(s̈, ṡ²)`, so the point's LP
    /// has one vertex per `s̈`, and its largest and smallest `s̈` are the closed-form
    /// interval of the point's stage. (The LP costs O(n³) a point: a 1000-joint chain's
    /// 100-stage report took minutes.)
    fn saturation_closed_form(&self, i: usize, rel: f64) -> Option<super::general::Saturation> {
        use super::general::{at_bound, near, Arc, Saturation};
        let x = self.sd[i] * self.sd[i];
        let stage = StageStore::point(&self.table.point(i), &self.limits);
        let view = stage.view(0);
        if view.violated.is_some() {
            return None;
        }
        let (lo, hi) = view.u_interval(x, None);
        if !(lo.is_finite() || hi.is_finite()) || (lo > hi && !near(lo, hi, rel)) {
            return None;
        }
        let near = |a: f64, b: f64| near(a, b, rel);
        // As the LP rule: the maximum s̈ when the profile takes it, else the minimum, else
        // the profile's own s̈; the last point (no stage starts there) takes the minimum.
        let (u, arc) = match (i < self.stages()).then(|| self.sdd[i]) {
            Some(u) if hi.is_finite() && near(hi, u) => (hi, Arc::Accelerating),
            Some(u) if lo.is_finite() && near(lo, u) => (lo, Arc::Decelerating),
            Some(u) => (u, Arc::Interior),
            None => (lo, Arc::Decelerating),
        };
        let p = self.table.point(i);
        let tau: Vec<f64> = (0..self.table.n)
            .map(|j| p.a[j] * u + p.b[j] * x + p.c[j])
            .collect();
        let torque = &self.limits.torque;
        let actuators = (0..self.table.n)
            .filter(|&j| at_bound(tau[j], torque.lower[j], torque.upper[j], rel))
            .collect();
        Some(Saturation {
            tau,
            lambda: Vec::new(),
            actuators,
            forces: Vec::new(),
            faces: Vec::new(),
            arc,
        })
    }

    /// Theorem 4 over the grid: at every point, the vertex of [`ToppSolution::saturation`]
    /// (bounds active within `rel`), the fewest saturated actuator, internal-force and
    /// inequality bounds on the bang-bang arcs and over all points, and the largest
    /// violation of the inequalities `G [τ; λ] ≤ g` there.
    pub fn saturation_summary(&self, rel: f64) -> SaturationSummary {
        let mut out = SaturationSummary {
            bound: self.theorem_bound(),
            min_on_arcs: None,
            min_all_points: None,
            points_on_arcs: 0,
            max_inequality_violation: 0.0,
        };
        for i in 0..self.s.len() {
            let Some(sat) = self.saturation(i, rel) else {
                continue;
            };
            let c = sat.count();
            out.min_all_points = Some(out.min_all_points.map_or(c, |m| m.min(c)));
            if sat.arc != super::Arc::Interior {
                out.points_on_arcs += 1;
                out.min_on_arcs = Some(out.min_on_arcs.map_or(c, |m| m.min(c)));
            }
            if let Some(g) = &self.limits.inequalities {
                out.max_inequality_violation = out
                    .max_inequality_violation
                    .max(g.violation(&sat.tau, &sat.lambda));
            }
        }
        out
    }

    /// `τ = a s̈ + b ṡ² + c` at grid point `i` with the `s̈` of `stage` (`i` or `i − 1`:
    /// the torque jumps where `s̈` does), for one actuator per coordinate; for a general
    /// system, the actuator torques of [`ToppSolution::saturation`] (`stage` ignored).
    pub fn torque_at(&self, i: usize, stage: usize, tau: &mut [f64]) {
        if self.is_general() {
            if let Some(sat) = self.saturation(i, 1e-9) {
                tau.copy_from_slice(&sat.tau);
            }
            return;
        }
        let p = self.table.point(i);
        let (u, x) = (self.sdd[stage], self.sd[i] * self.sd[i]);
        for j in 0..self.table.n {
            tau[j] = p.a[j] * u + p.b[j] * x + p.c[j];
        }
    }

    /// Actuator torques at every grid point (with the stage starting there), flat
    /// `(N + 1) × p`.
    pub fn torques(&self) -> Vec<f64> {
        let p = self.table.p;
        let mut out = vec![0.0; self.s.len() * p];
        for i in 0..self.s.len() {
            self.torque_at(i, self.stage_of(i), &mut out[i * p..(i + 1) * p]);
        }
        out
    }

    /// The bounds active at grid point `i` (with the `s̈` of the stage starting there).
    pub fn active_bounds(&self, i: usize) -> Vec<ActiveBound> {
        let n = self.table.n;
        let p = self.table.point(i);
        let mut tau = vec![0.0; self.table.p];
        self.torque_at(i, self.stage_of(i), &mut tau);
        let (u, sd) = (self.sdd[self.stage_of(i)], self.sd[i]);
        let near = |v: f64, bound: f64| {
            bound.is_finite() && (v - bound).abs() <= 1e-6 * bound.abs().max(1e-9)
        };
        let mut out = Vec::new();
        let l = &self.limits;
        for j in 0..self.table.p {
            if near(tau[j], l.torque.upper[j]) || near(tau[j], l.torque.lower[j]) {
                out.push(ActiveBound::Torque {
                    joint: j,
                    upper: near(tau[j], l.torque.upper[j]),
                });
            }
        }
        for j in 0..n {
            let v = p.dq[j] * sd;
            if near(v, l.velocity.upper[j]) || near(v, l.velocity.lower[j]) {
                out.push(ActiveBound::Velocity { joint: j });
            }
            if let Some(acc) = &l.acceleration {
                let a = p.dq[j] * u + p.ddq[j] * sd * sd;
                if near(a, acc.upper[j]) || near(a, acc.lower[j]) {
                    out.push(ActiveBound::Acceleration {
                        joint: j,
                        upper: near(a, acc.upper[j]),
                    });
                }
            }
        }
        out
    }

    /// The maximum velocity curve (`ṡ`) at the grid points: the fastest the bounds allow
    /// at each point on its own ([`super::maximum_velocity`]); 0 where even rest is
    /// infeasible (cannot happen on a solved problem).
    pub fn maximum_velocity_curve(&self) -> Vec<f64> {
        if self.is_general() {
            use super::stages::Stages;
            let mut lp = super::general::LpStages::new(
                &self.table,
                &self.limits,
                Discretisation::Collocation,
            );
            return (0..self.s.len())
                .map(|i| lp.max_x(i, None).map_or(0.0, f64::sqrt))
                .collect();
        }
        let mut st = StageStore::default();
        (0..self.s.len())
            .map(|i| {
                st.set_point(&self.table.point(i), &self.limits);
                st.view(0).max_x(None).map_or(0.0, f64::sqrt)
            })
            .collect()
    }

    /// `(s, ṡ, s̈)` at time `t` (clamped to `[0, duration]`).
    pub fn path_state(&self, t: f64) -> (f64, f64, f64) {
        let i = match self.t.binary_search_by(|x| x.total_cmp(&t)) {
            Ok(i) => i.min(self.stages() - 1),
            Err(i) => i.saturating_sub(1).min(self.stages() - 1),
        };
        self.state_in_stage(i, t)
    }

    fn state_in_stage(&self, i: usize, t: f64) -> (f64, f64, f64) {
        let tau = (t - self.t[i]).clamp(0.0, self.t[i + 1] - self.t[i]);
        let u = self.sdd[i];
        let s = (self.s[i] + self.sd[i] * tau + 0.5 * u * tau * tau).min(self.s[i + 1]);
        let sd = (self.sd[i] + u * tau).max(0.0);
        (s, sd, u)
    }

    /// The joint trajectory at `rate` samples per second from `t = 0`, with a last sample
    /// at the end: `q = γ(s(t))`, `q̇ = γ′ ṡ`, `q̈ = γ″ ṡ² + γ′ s̈` on the path solved for
    /// (`path` must be that path). Errs where the path has no value or has another size.
    pub fn resample(&self, path: &dyn Path, rate: f64) -> Result<TimedPath, PathError> {
        let (n, nq) = (self.table.n, self.table.nq);
        if path.dof() != n || path.nq() != nq {
            return Err(PathError::Waypoints(format!(
                "resample: the path has {} coordinates ({} configuration entries), the solution {n} ({nq})",
                path.dof(),
                path.nq()
            )));
        }
        let times = sample_times(self.duration, rate);
        let count = times.len();
        let mut out = TimedPath {
            s: Vec::with_capacity(count),
            sd: Vec::with_capacity(count),
            sdd: Vec::with_capacity(count),
            motion: if nq == n {
                JointTrajectory::with_capacity(n, count)
            } else {
                JointTrajectory::on_configuration_space(nq, n)
            },
        };
        let (mut q, mut dq, mut ddq) = (vec![0.0; nq], vec![0.0; n], vec![0.0; n]);
        let (mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n]);
        let mut i = 0;
        for &t in &times {
            while i + 1 < self.stages() && self.t[i + 1] <= t {
                i += 1;
            }
            let (s, sd, sdd) = self.state_in_stage(i, t);
            path.eval(s, &mut q, &mut dq, &mut ddq)?;
            for j in 0..n {
                qd[j] = dq[j] * sd;
                qdd[j] = ddq[j] * sd * sd + dq[j] * sdd;
            }
            out.s.push(s);
            out.sd.push(sd);
            out.sdd.push(sdd);
            out.motion
                .push(t, &q, &qd, &qdd)
                .map_err(|e| PathError::Evaluation {
                    s,
                    reason: e.to_string(),
                })?;
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use crate::path::{CubicSpline, SplineEnd};
    use crate::topp::{self, general::LpStages, ToppLimits, ToppOptions};
    use gendyn_core::random::SplitMix64;
    use gendyn_core::{Model, ModelDynamics};

    /// The closed-form saturation is the point LP's vertex: same arc, same active actuators,
    /// same torques, at every grid point of seeded UR5 problems.
    #[test]
    fn the_closed_form_saturation_is_the_point_lp_vertex() {
        let urdf = include_str!("../../../../robots/urdf/ur5.urdf");
        let model = Model::from_urdf_str(urdf, "ur5.urdf").unwrap();
        let mut robot = ModelDynamics::new(model);
        let limits = ToppLimits::from_robot(&robot).unwrap();
        let mut rng = SplitMix64::new(3);
        let mut compared = 0;
        for _ in 0..4 {
            let waypoints: Vec<Vec<f64>> = (0..4).map(|_| rng.vector(6, 1.5)).collect();
            let path =
                CubicSpline::new(&[0.0, 0.3, 0.7, 1.0], &waypoints, SplineEnd::NotAKnot).unwrap();
            let options = ToppOptions {
                stages: 60,
                refinement: None,
                ..ToppOptions::default()
            };
            let sol = topp::solve(&mut robot, &path, &limits, &options).unwrap();
            for i in 0..sol.s.len() {
                let closed = sol.saturation(i, 1e-9).unwrap();
                let mut lp = LpStages::new(&sol.table, &sol.limits, sol.options.discretisation);
                let x = sol.sd[i] * sol.sd[i];
                let u = (i < sol.stages()).then(|| sol.sdd[i]);
                let vertex = lp.saturation(i, u, x, 1e-9).unwrap();
                assert_eq!(closed.arc, vertex.arc, "point {i}");
                assert_eq!(closed.actuators, vertex.actuators, "point {i}");
                for (a, b) in closed.tau.iter().zip(&vertex.tau) {
                    assert!(
                        (a - b).abs() <= 1e-7 * (1.0 + b.abs()),
                        "point {i}: τ {a} vs {b}"
                    );
                }
                compared += 1;
            }
        }
        assert_eq!(compared, 4 * 61);
    }
}
