//! Bang-bang numerical integration (McCarthy & Bobrow; Bobrow, Shin–McKay, Pham 2014) in `x = ṡ²`:
//! integrate forward with the maximum `s̈` from the start; where that curve would cross the
//! maximum velocity curve (MVC), find the next switching point on the MVC, integrate backward
//! from it with the minimum `s̈` (maximum deceleration) until the backward curve meets the
//! profile, and go on forward from the switching point; finally integrate backward from the
//! end. The profile is the lower envelope of these arcs, and a last forward pass with the
//! maximum `s̈` under that envelope places the acceleration-to-deceleration switches exactly.
//!
//! Steps are one grid stage, with the stage bounds of the chosen discretisation: forward
//! `x_{i+1} = x_i + 2Δ s̈_max(s_i, x_i)`; backward implicitly, `x_i` the largest `x` whose
//! maximum deceleration reaches `x_{i+1}` (stable where the MVC falls steeply). A point `j`
//! of the MVC is a switching point where it becomes possible to leave the MVC forward
//! (`x_j + 2Δ s̈_min(x_j) ≤ MVC_{j+1}`) just after a stretch where it was not: the grid form
//! of the tangent, singular (zero-inertia) and discontinuity points; where a velocity-limited
//! arc of the MVC can be followed, the forward integration slides along it.

use super::reach::end_set;
use super::stages::Stages;
use super::{
    velocity_cap_sq, PathTable, Profile, SwitchingKind, SwitchingPoint, ToppError, ToppLimits,
    ToppOptions,
};

/// Relative slack in comparisons against the MVC.
const TOL: f64 = 1e-12;

/// Solve by numerical integration.
pub(crate) fn solve<S: Stages + ?Sized>(
    table: &PathTable,
    limits: &ToppLimits,
    stages: &mut S,
    options: &ToppOptions,
) -> Result<Profile, ToppError> {
    let n_stages = table.stages();
    let x_end = end_set(table, stages, options)?.0;
    // The MVC: cap[i] the largest x at which stage i (for i = N the last point) admits
    // some s̈.
    let mut cap = vec![0.0; n_stages + 1];
    for i in 0..=n_stages {
        cap[i] = stages.max_x(i, None).ok_or_else(|| ToppError::Infeasible {
            s: table.s[i],
            reason: stages.why_infeasible(i),
        })?;
    }
    let two_delta = |i: usize| 2.0 * (table.s[i + 1] - table.s[i]);
    // Can the profile leave the MVC forward at j without crossing it at j + 1?
    let exitable = |stages: &mut S, j: usize| -> bool {
        let (lo, _) = stages.u_interval(j, cap[j], None);
        cap[j] + two_delta(j) * lo <= cap[j + 1] * (1.0 + TOL) + TOL
    };

    let x0 = options.sd_start * options.sd_start;
    if x0 > cap[0] * (1.0 + 1e-9) {
        return Err(ToppError::Infeasible {
            s: table.s[0],
            reason: format!(
                "the start speed ṡ = {} is above the maximum velocity curve there ({:.6})",
                options.sd_start,
                cap[0].sqrt()
            ),
        });
    }
    let mut x = vec![f64::NAN; n_stages + 1];
    x[0] = x0.min(cap[0]);
    let mut switching = Vec::new();
    let mut i = 0;
    loop {
        // Forward with the maximum s̈, sliding along the MVC where it can be followed.
        while i < n_stages {
            let (lo, hi) = stages.u_interval(i, x[i], None);
            let next = x[i] + two_delta(i) * hi;
            if next <= cap[i + 1] {
                x[i + 1] = next.max(0.0);
            } else if x[i] + two_delta(i) * lo <= cap[i + 1] * (1.0 + TOL) {
                x[i + 1] = cap[i + 1];
            } else {
                break;
            }
            i += 1;
        }
        if i == n_stages {
            break;
        }
        // The forward curve would cross the MVC after i: the next switching point.
        let mut found = None;
        let mut previous = exitable(stages, i);
        for j in i + 1..n_stages {
            let here = exitable(stages, j);
            if here && !previous {
                found = Some(j);
                break;
            }
            previous = here;
        }
        let Some(j) = found else {
            // None ahead: the end's backward integration bounds the rest.
            x[i + 1..].copy_from_slice(&cap[i + 1..]);
            break;
        };
        switching.push(SwitchingPoint {
            index: j,
            s: table.s[j],
            sd: cap[j].sqrt(),
            kind: classify(table, limits, &cap, j),
        });
        x[i + 1..j].fill(f64::INFINITY);
        x[j] = cap[j];
        integrate_backward(table, stages, &mut x, j)?;
        i = j;
    }
    x[n_stages] = x_end;
    integrate_backward(table, stages, &mut x, n_stages)?;
    if x[0] < x0 * (1.0 - 1e-9) {
        return Err(ToppError::Infeasible {
            s: table.s[0],
            reason: format!(
                "from the start speed ṡ = {} the robot cannot slow down in time (at most {:.6})",
                options.sd_start,
                x[0].sqrt()
            ),
        });
    }
    // Forward under the envelope: maximum s̈, switching to the backward arcs where they meet.
    let envelope: Vec<(f64, f64)> = x.iter().map(|&v| (0.0, v)).collect();
    let mut u = vec![0.0; n_stages];
    x[0] = x0.min(envelope[0].1);
    for i in 0..n_stages {
        let hi = stages
            .u_max(i, x[i], Some((0.0, envelope[i + 1].1)))
            .unwrap_or((envelope[i + 1].1 - x[i]) / two_delta(i));
        let next = (x[i] + two_delta(i) * hi).clamp(0.0, envelope[i + 1].1);
        u[i] = (next - x[i]) / two_delta(i);
        x[i + 1] = next;
    }
    Ok(Profile {
        x,
        u,
        envelope,
        switching,
        lp_solves: 0,
    })
}

/// Integrate backward with the maximum deceleration from `x[from]` while the backward curve
/// is below the profile already there (unset entries are `∞` or NaN), lowering it.
fn integrate_backward<S: Stages + ?Sized>(
    table: &PathTable,
    stages: &mut S,
    x: &mut [f64],
    from: usize,
) -> Result<(), ToppError> {
    let mut next = x[from];
    for k in (0..from).rev() {
        let Some(xb) = stages.max_x(k, Some((0.0, next))) else {
            return Err(ToppError::Infeasible {
                s: table.s[k],
                reason: format!(
                    "no admissible deceleration there reaches ṡ = {:.6} at s = {:.6}",
                    next.sqrt(),
                    table.s[k + 1]
                ),
            });
        };
        if x[k] <= xb {
            return Ok(()); // met the profile: it stays below the backward curve from here
        }
        x[k] = xb;
        next = xb;
    }
    Ok(())
}

/// What makes `j` a switching point, for the report.
fn classify(table: &PathTable, limits: &ToppLimits, cap: &[f64], j: usize) -> SwitchingKind {
    let p = table.point(j);
    let vel = velocity_cap_sq(p.dq, &limits.velocity);
    if cap[j] >= vel * (1.0 - 1e-9) {
        return SwitchingKind::Velocity;
    }
    // A joint's path inertia changing sign next to j explains a cusp of the MVC. A jump of
    // the path's curvature shows as a drop over one stage far larger than over the stages
    // beside it (a steep but smooth MVC drops alike over neighbouring stages).
    let last = cap.len() - 1;
    let (before, after) = (table.point(j - 1), table.point((j + 1).min(last)));
    if (0..table.n).any(|m| before.a[m] * after.a[m] <= 0.0) {
        return SwitchingKind::Singular;
    }
    let drop = |k: usize| {
        if k >= 1 && k <= last {
            cap[k - 1] - cap[k]
        } else {
            0.0
        }
    };
    let here = drop(j);
    if here > 0.01 * cap[j] && here > 3.0 * drop(j - 1).abs().max(drop(j + 1).abs()) {
        return SwitchingKind::Discontinuity;
    }
    SwitchingKind::Tangent
}
