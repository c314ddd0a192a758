//! Reachability analysis (TOPP-RA, Pham & Pham 2018): backward controllable sets
//! `K_i = {x : some admissible u at stage i gives x + 2Δu ∈ K_{i+1}}` from
//! `K_N = {sd_end²}`, then a forward greedy pass from `x₀ = sd_start²` taking at every stage
//! the largest admissible `u` that keeps `x_{i+1}` in `K_{i+1}`. Both passes solve each stage
//! exactly through [`Stages`] (the closed-form lines or the general LP).
//!
//! In a refinement round ([`Prior`]) a stage the last grid had is not solved again where its
//! input is the last round's, bit for bit: `K_i` is copied where `K_{i+1}` is, and the
//! forward step where `x_i` and `K_{i+1}` are. Only the bisected stages and the stages
//! whose neighbours' answers changed are solved; the profile is the one a solve from
//! scratch gives on the same grid.

use super::refine::Prior;
use super::stages::Stages;
use super::{PathTable, Profile, ToppError, ToppOptions};

/// Check `x_end = sd_end²` against the last point's own bounds.
pub(crate) fn end_set<S: Stages + ?Sized>(
    table: &PathTable,
    stages: &mut S,
    options: &ToppOptions,
) -> Result<(f64, f64), ToppError> {
    let last = table.stages();
    let x_end = options.sd_end * options.sd_end;
    let s = table.s[last];
    match (stages.min_x(last, None), stages.max_x(last, None)) {
        (Some(lo), Some(hi)) if x_end >= lo * (1.0 - 1e-9) && x_end <= hi * (1.0 + 1e-9) => {
            Ok((x_end, x_end))
        }
        (Some(lo), Some(hi)) => Err(ToppError::Infeasible {
            s,
            reason: format!(
                "the end speed ṡ = {} is outside what the bounds admit there ([{:.6}, {:.6}])",
                options.sd_end,
                lo.sqrt(),
                hi.sqrt()
            ),
        }),
        _ => Err(ToppError::Infeasible {
            s,
            reason: stages.why_infeasible(last),
        }),
    }
}

/// Whether two answers are the same bits.
fn same(a: (f64, f64), b: (f64, f64)) -> bool {
    a.0.to_bits() == b.0.to_bits() && a.1.to_bits() == b.1.to_bits()
}

/// The backward pass: controllable sets `K_0 … K_N` (copied from `prior` where its stage and
/// `K_{i+1}` are the same).
fn controllable_sets<S: Stages + ?Sized>(
    table: &PathTable,
    stages: &mut S,
    options: &ToppOptions,
    prior: Option<&Prior<'_>>,
) -> Result<Vec<(f64, f64)>, ToppError> {
    let n_stages = table.stages();
    let mut k = vec![(0.0, 0.0); n_stages + 1];
    k[n_stages] = end_set(table, stages, options)?;
    for i in (0..n_stages).rev() {
        if let Some((last, j)) = prior.and_then(|p| p.last_stage(i)) {
            if same(k[i + 1], last.envelope[j + 1]) {
                k[i] = last.envelope[j];
                continue;
            }
        }
        let next = Some(k[i + 1]);
        match (stages.min_x(i, next), stages.max_x(i, next)) {
            (Some(lo), Some(hi)) => k[i] = (lo, hi.max(lo)),
            _ => {
                // A path from or to rest through a point that cannot hold the robot at
                // rest: say that, at that end.
                for (end, point, speed) in [
                    ("ends", n_stages, options.sd_end),
                    ("starts", 0, options.sd_start),
                ] {
                    if speed == 0.0 && (i + 1 == point || i == point) {
                        if let Some(error) = rest_error(table, stages, point, end) {
                            return Err(error);
                        }
                    }
                }
                return Err(ToppError::Infeasible {
                    s: table.s[i],
                    reason: if stages.max_x(i, None).is_none() {
                        stages.why_infeasible(i)
                    } else {
                        format!(
                            "no admissible s̈ there reaches the speeds from which the rest of \
                             the path can still be followed (ṡ² in [{:.6e}, {:.6e}] at s = {:.6})",
                            k[i + 1].0,
                            k[i + 1].1,
                            table.s[i + 1]
                        )
                    },
                });
            }
        }
    }
    Ok(k)
}

/// The error for a path that `end`s ("starts" or "ends") at rest at `point`, where the robot
/// cannot be held at rest, if the stages can say why.
fn rest_error<S: Stages + ?Sized>(
    table: &PathTable,
    stages: &mut S,
    point: usize,
    end: &str,
) -> Option<ToppError> {
    stages
        .rest_conflict(point)
        .map(|why| ToppError::Infeasible {
            s: table.s[point],
            reason: format!("the path {end} at rest, but {why}"),
        })
}

/// Solve by reachability; `prior`: a refinement round's link to the last (its answers are
/// reused where they are this grid's).
pub(crate) fn solve<S: Stages + ?Sized>(
    table: &PathTable,
    stages: &mut S,
    options: &ToppOptions,
    prior: Option<&Prior<'_>>,
) -> Result<Profile, ToppError> {
    let n_stages = table.stages();
    let k = controllable_sets(table, stages, options, prior)?;
    let x0 = options.sd_start * options.sd_start;
    if x0 < k[0].0 * (1.0 - 1e-9) || x0 > k[0].1 * (1.0 + 1e-9) {
        if x0 == 0.0 {
            if let Some(error) = rest_error(table, stages, 0, "starts") {
                return Err(error);
            }
        }
        return Err(ToppError::Infeasible {
            s: table.s[0],
            reason: format!(
                "the start speed ṡ = {} is outside the controllable set there (ṡ in [{:.6}, {:.6}])",
                options.sd_start,
                k[0].0.sqrt(),
                k[0].1.sqrt()
            ),
        });
    }
    let mut x = vec![0.0; n_stages + 1];
    let mut u = vec![0.0; n_stages];
    x[0] = x0.clamp(k[0].0, k[0].1);
    for i in 0..n_stages {
        if let Some((last, j)) = prior.and_then(|p| p.last_stage(i)) {
            if x[i].to_bits() == last.x[j].to_bits() && same(k[i + 1], last.envelope[j + 1]) {
                x[i + 1] = last.x[j + 1];
                u[i] = last.u[j];
                continue;
            }
        }
        let two_delta = 2.0 * (table.s[i + 1] - table.s[i]);
        let next = Some(k[i + 1]);
        let Some(u_hi) = stages.u_max(i, x[i], next) else {
            return Err(ToppError::Infeasible {
                s: table.s[i],
                reason: format!(
                    "the forward pass left the controllable set ({}); the problem is \
                     numerically degenerate there",
                    stages.binding(i, x[i], next)
                ),
            });
        };
        let next_x = (x[i] + two_delta * u_hi)
            .clamp(k[i + 1].0, k[i + 1].1)
            .max(0.0);
        x[i + 1] = next_x;
        u[i] = (next_x - x[i]) / two_delta;
    }
    Ok(Profile {
        x,
        u,
        envelope: k,
        switching: Vec::new(),
        lp_solves: 0,
    })
}
