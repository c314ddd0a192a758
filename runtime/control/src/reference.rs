//! Joint-space references for tracking controllers: piecewise quintic segments
//! ([`QuinticSegments`], C² through knots or waypoints). The [`JointReference`] trait and
//! [`reference_bounds`] live in the core (`gendyn_core::trajectory`) and are re-exported
//! here; a TOPP solution's motion along its path is `gendyn_planning::topp::ToppReference`.
//!
//! Outside `[0, duration]` a reference holds its end values (`q` at the nearer end, the
//! velocity and acceleration of that end).

use gendyn_core::error::DynamicsError;
pub use gendyn_core::trajectory::{reference_bounds, weighted_reference_bounds, JointReference};

/// Piecewise quintic polynomials: on each segment `[t_k, t_{k+1}]` the quintic that meets
/// the knots' positions, velocities and accelerations — C² in time, with `q̇_d`, `q̈_d` as
/// given at the knots.
#[derive(Clone, Debug, PartialEq)]
pub struct QuinticSegments {
    n: usize,
    times: Vec<f64>,
    /// Per segment, per joint: the six coefficients in `τ = (t − t_k)/T_k ∈ [0, 1]`.
    coefficients: Vec<[f64; 6]>,
}

impl QuinticSegments {
    /// Segments through knots at strictly increasing `times` with positions `q[k]`,
    /// velocities `qd[k]` and accelerations `qdd[k]` (each of one length `n ≥ 1`).
    pub fn new(
        times: &[f64],
        q: &[Vec<f64>],
        qd: &[Vec<f64>],
        qdd: &[Vec<f64>],
    ) -> Result<Self, DynamicsError> {
        let knots = times.len();
        if knots < 2 {
            return Err(DynamicsError::Dimension {
                name: "times (at least two knots)",
                got: knots,
                expected: 2,
            });
        }
        let n = q.first().map_or(0, Vec::len);
        if n == 0 {
            return Err(DynamicsError::Dimension {
                name: "waypoint",
                got: 0,
                expected: 1,
            });
        }
        for (name, rows) in [("q", q), ("qd", qd), ("qdd", qdd)] {
            if rows.len() != knots {
                return Err(DynamicsError::Dimension {
                    name,
                    got: rows.len(),
                    expected: knots,
                });
            }
            for row in rows {
                gendyn_core::dynamics::check_input(name, row, n)?;
            }
        }
        if let Some(k) = (0..knots).find(|&k| {
            !times[k].is_finite()
                || (k > 0 && times[k] <= times[k - 1])
                || (k == 0 && times[0] != 0.0)
        }) {
            return Err(DynamicsError::InvalidArgument {
                name: "times",
                reason: format!(
                    "must start at 0 and increase strictly; knot {k} is at {}",
                    times[k]
                ),
            });
        }
        let mut coefficients = Vec::with_capacity((knots - 1) * n);
        for k in 0..knots - 1 {
            let h = times[k + 1] - times[k];
            for i in 0..n {
                let (p0, v0, a0) = (q[k][i], qd[k][i] * h, qdd[k][i] * h * h);
                let (p1, v1, a1) = (q[k + 1][i], qd[k + 1][i] * h, qdd[k + 1][i] * h * h);
                let d = p1 - p0;
                coefficients.push([
                    p0,
                    v0,
                    0.5 * a0,
                    10.0 * d - 6.0 * v0 - 4.0 * v1 - 1.5 * a0 + 0.5 * a1,
                    -15.0 * d + 8.0 * v0 + 7.0 * v1 + 1.5 * a0 - a1,
                    6.0 * d - 3.0 * (v0 + v1) - 0.5 * (a0 - a1),
                ]);
            }
        }
        Ok(QuinticSegments {
            n,
            times: times.to_vec(),
            coefficients,
        })
    }

    /// Segments through `waypoints` at `times`, accelerations zero at every knot, velocities
    /// zero at the two ends (rest to rest) and the central difference
    /// `(q_{k+1} − q_{k−1}) / (t_{k+1} − t_{k−1})` at interior knots (so the motion does not
    /// stop at each waypoint).
    pub fn through(times: &[f64], waypoints: &[Vec<f64>]) -> Result<Self, DynamicsError> {
        let knots = waypoints.len();
        let n = waypoints.first().map_or(0, Vec::len);
        let mut qd = vec![vec![0.0; n]; knots];
        if times.len() == knots {
            for k in 1..knots.saturating_sub(1) {
                let h = times[k + 1] - times[k - 1];
                for i in 0..n.min(waypoints[k + 1].len()).min(waypoints[k - 1].len()) {
                    qd[k][i] = (waypoints[k + 1][i] - waypoints[k - 1][i]) / h;
                }
            }
        }
        QuinticSegments::new(times, waypoints, &qd, &vec![vec![0.0; n]; knots])
    }

    /// The knot times.
    pub fn times(&self) -> &[f64] {
        &self.times
    }
}

impl JointReference for QuinticSegments {
    fn nv(&self) -> usize {
        self.n
    }
    fn duration(&self) -> f64 {
        self.times[self.times.len() - 1]
    }
    fn sample(
        &self,
        t: f64,
        q: &mut [f64],
        qd: &mut [f64],
        qdd: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let last = self.times.len() - 2;
        let k = match self.times.binary_search_by(|x| x.total_cmp(&t)) {
            Ok(k) => k.min(last),
            Err(k) => k.saturating_sub(1).min(last),
        };
        let h = self.times[k + 1] - self.times[k];
        let tau = ((t - self.times[k]) / h).clamp(0.0, 1.0);
        for i in 0..self.n {
            let c = &self.coefficients[k * self.n + i];
            let p = c[0] + tau * (c[1] + tau * (c[2] + tau * (c[3] + tau * (c[4] + tau * c[5]))));
            let v = c[1]
                + tau * (2.0 * c[2] + tau * (3.0 * c[3] + tau * (4.0 * c[4] + tau * 5.0 * c[5])));
            let a = 2.0 * c[2] + tau * (6.0 * c[3] + tau * (12.0 * c[4] + tau * 20.0 * c[5]));
            q[i] = p;
            qd[i] = v / h;
            qdd[i] = a / (h * h);
        }
        Ok(())
    }
}
