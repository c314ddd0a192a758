//! Grid refinement (docs/theory.md §5, "Grid refinement"): solve on the starting grid and on
//! its every-other-point subgrid, read each coarse stage's share of the discretisation error
//! from the difference of their stage times, bisect the stages that carry most of it (Dörfler
//! marking), solve again, and repeat until the estimated error of the duration is within the
//! tolerance (with a safety factor of 2). Only new grid points are evaluated
//! ([`PathTable::on_grid`] reuses the rest).
//!
//! The estimate: for a method of first order in the stage length, the duration error of the
//! finer of two nested grids is about their difference. Per stage of the finer grid, `e` is
//! its share of the last difference it took part in: a bisected stage's halves share the
//! difference of the coarse stage, plus (in proportion) the change the refinement caused in
//! stages it did not touch (speeds entering and leaving a refined region move with it); a
//! stage left alone keeps its estimate. The solution's estimate is `Σ e`.
//!
//! A grid on which the solve fails at a point that admits motion on its own, or whose profile
//! stalls (`ṡ ≈ 0` at both ends of a stage: a coarse stage near a singular point forcing `ṡ`
//! to 0), is bisected around there and solved again — on a fixed grid too, which then says
//! so in the solution's warnings — until it succeeds or the rounds run out. A point whose own
//! bounds admit no motion fails at once: no grid can help.

use super::solution::{grid_times, GridReport};
use super::{PathTable, Profile, ToppError, ToppLimits, ToppOptions};

/// Share of the estimated error the marked stages must carry (Dörfler's θ).
const MARKED_SHARE: f64 = 0.7;
/// The estimate must be within this share of the tolerance: it is a first-order estimate,
/// and a stage's error can exceed its share of a difference.
const SAFETY: f64 = 0.5;
/// Rounds of local bisection tried where a grid fails or stalls before giving up.
const RESCUE_ROUNDS: usize = 12;
/// Stages on each side of the failing one that a rescue round bisects.
const RESCUE_WINDOW: usize = 2;
/// The most stages a fixed grid may grow to when rescued (or twice its own).
const RESCUE_STAGES: usize = 100_000;
/// A stage is stalled when its end speeds are below this share of what its controllable
/// sets allow.
const STALLED: f64 = 1e-6;

/// Makes the table on a grid, reusing a coarser table's points where given.
pub(crate) type Tabulate<'a> =
    dyn FnMut(Vec<f64>, Option<&PathTable>) -> Result<PathTable, ToppError> + 'a;

/// A solved grid: its table, profile and grid-point times.
struct Solved {
    table: PathTable,
    profile: Profile,
    t: Vec<f64>,
}

/// Solve on the starting `grid` and refine as `options.refinement` asks.
/// `tabulate(grid, reuse)` makes the table on a grid (reusing `reuse`'s points);
/// `profile_of` runs the algorithm; `point_feasible(table, i)` says whether grid point `i`
/// admits any motion on its own.
pub(crate) fn solve_on_grids(
    grid: Vec<f64>,
    limits: &ToppLimits,
    options: &ToppOptions,
    tabulate: &mut Tabulate<'_>,
    profile_of: &mut dyn FnMut(&PathTable) -> Result<Profile, ToppError>,
    point_feasible: &mut dyn FnMut(&PathTable, usize) -> bool,
) -> Result<(PathTable, Profile, GridReport), ToppError> {
    let first = tabulate(grid, None)?;
    let initial = first.stages();
    let mut report = GridReport {
        initial_stages: initial,
        stages: initial,
        rounds: 0,
        estimated_error: None,
        converged: false,
    };
    let max_stages = options
        .refinement
        .map_or(RESCUE_STAGES.max(2 * initial), |r| r.max_stages);
    // A failure hands the table back (boxed: a table is large) for bisection.
    let mut solve_table = |table: PathTable| -> Result<Solved, Box<(ToppError, PathTable)>> {
        match profile_of(&table).and_then(|p| Ok((grid_times(&table.s, &p.x)?, p))) {
            Ok((t, profile)) => Ok(Solved { table, profile, t }),
            Err(e) => Err(Box::new((e, table))),
        }
    };
    let coarse = match options.refinement {
        Some(_) => first
            .every_other(limits)
            .and_then(|sub| solve_table(sub).ok()),
        None => None,
    };

    // The starting grid, bisected where its failure or a stage without speed may be the
    // grid's own: the stages around stage `at`, unless the rounds or the stages run out.
    let rescue_grid = |table: &PathTable, at: usize, rescued: usize| -> Option<Vec<f64>> {
        let marked: Vec<bool> = (0..table.stages())
            .map(|k| k + RESCUE_WINDOW >= at && k <= at + RESCUE_WINDOW)
            .collect();
        let grid = bisected(&table.s, &marked);
        (rescued < RESCUE_ROUNDS && grid.len() > table.s.len() && grid.len() - 1 <= max_stages)
            .then_some(grid)
    };
    let mut current = first;
    let mut rescued = 0;
    let mut fine = loop {
        current = match solve_table(current) {
            Ok(solved) => {
                let grid =
                    stalled_stage(&solved).and_then(|j| rescue_grid(&solved.table, j, rescued));
                match grid {
                    Some(grid) => tabulate(grid, Some(&solved.table))?,
                    None => break solved,
                }
            }
            Err(failed) => {
                let (e, table) = *failed;
                let ToppError::Infeasible { s, .. } = e else {
                    return Err(e);
                };
                let i = table.s.partition_point(|x| *x < s).min(table.stages());
                let grid = point_feasible(&table, i)
                    .then(|| rescue_grid(&table, i.min(table.stages() - 1), rescued))
                    .flatten();
                match grid {
                    Some(grid) => tabulate(grid, Some(&table))?,
                    None => return Err(e),
                }
            }
        };
        rescued += 1;
        report.rounds += 1;
    };
    if rescued > 0 {
        fine.table.warnings.push(format!(
            "the grid of {initial} stages admits no motion with nonzero speed (the bounds nearly \
             singular at its coarse stages); {rescued} rounds bisected the stages there, solved \
             on {} stages",
            fine.table.stages()
        ));
    }
    let Some(refinement) = options.refinement else {
        report.stages = fine.table.stages();
        return Ok((fine.table, fine.profile, report));
    };
    // From here on `report.stages` is set once, at the end.

    // Per-stage error estimates of the current grid.
    let mut estimate: Vec<f64> = match &coarse {
        Some(c) if rescued == 0 => shares(c, &fine, &vec![0.0; c.table.stages()]),
        // Nothing to compare with: every stage is suspect.
        _ => vec![f64::INFINITY; fine.table.stages()],
    };
    loop {
        let duration = *fine.t.last().expect("at least one stage");
        let total: f64 = estimate.iter().sum();
        report.estimated_error = total.is_finite().then(|| total / duration);
        if total <= SAFETY * refinement.tolerance * duration {
            report.converged = true;
            break;
        }
        let stages = fine.table.stages();
        if stages >= refinement.max_stages {
            break;
        }
        let marked = mark(&estimate, refinement.max_stages - stages);
        let grid = bisected(&fine.table.s, &marked);
        if grid.len() == fine.table.s.len() {
            break; // stages too short to bisect in floating point
        }
        let table = tabulate(grid, Some(&fine.table))?;
        report.rounds += 1;
        match solve_table(table) {
            Ok(finer) => {
                estimate = shares(&fine, &finer, &estimate);
                fine = finer;
            }
            // A finer grid that fails where the coarser one did not: keep the coarser
            // solution (not converged) rather than fail a solved problem.
            Err(_) => break,
        }
    }
    report.stages = fine.table.stages();
    Ok((fine.table, fine.profile, report))
}

/// A stage whose speed is (nearly) 0 at both ends although its controllable sets allow
/// more: the discretised problem's answer there costs (nearly) infinite time. On a coarse
/// stage near a singular point the largest `ṡ` at one point can force `ṡ = 0` at the next
/// (the greedy pass is optimal only where a larger `ṡ` never reaches a smaller next one,
/// which holds once the stages are short enough).
fn stalled_stage(solved: &Solved) -> Option<usize> {
    let (x, k) = (&solved.profile.x, &solved.profile.envelope);
    (0..x.len() - 1).find(|&i| {
        let speed = x[i].max(0.0).sqrt() + x[i + 1].max(0.0).sqrt();
        let room = k[i].1.max(0.0).sqrt() + k[i + 1].1.max(0.0).sqrt();
        room > 0.0 && speed <= STALLED * room
    })
}

/// The grid with the stages `marked[i]` bisected.
fn bisected(s: &[f64], marked: &[bool]) -> Vec<f64> {
    let mut grid = Vec::with_capacity(s.len() + marked.iter().filter(|m| **m).count());
    for i in 0..s.len() - 1 {
        grid.push(s[i]);
        let mid = 0.5 * (s[i] + s[i + 1]);
        if marked[i] && mid > s[i] && mid < s[i + 1] {
            grid.push(mid);
        }
    }
    grid.push(s[s.len() - 1]);
    grid
}

/// Dörfler marking: the stages with the largest estimates until they carry
/// [`MARKED_SHARE`] of the total (all of them where an estimate is infinite), at most
/// `room` of them.
fn mark(estimate: &[f64], room: usize) -> Vec<bool> {
    let mut marked = vec![false; estimate.len()];
    let mut order: Vec<usize> = (0..estimate.len()).collect();
    order.sort_by(|&a, &b| estimate[b].total_cmp(&estimate[a]));
    let total: f64 = estimate.iter().sum();
    let mut carried = 0.0;
    for (k, &i) in order.iter().enumerate() {
        if k >= room || (total.is_finite() && carried >= MARKED_SHARE * total) {
            break;
        }
        if estimate[i] <= 0.0 && total > 0.0 {
            break;
        }
        marked[i] = true;
        carried += estimate[i];
    }
    marked
}

/// Per-stage error estimates of `fine`, a refinement of `coarse` (every coarse grid point
/// is a fine one), from their stage times; `previous` holds the coarse stages' estimates,
/// kept by stages that were not bisected.
fn shares(coarse: &Solved, fine: &Solved, previous: &[f64]) -> Vec<f64> {
    let (cs, fs) = (&coarse.table.s, &fine.table.s);
    let mut estimate = vec![0.0; fs.len() - 1];
    // Per coarse stage: (first fine stage, fine stages in it, time difference).
    let mut spans = Vec::with_capacity(cs.len() - 1);
    let mut k = 0;
    for j in 0..cs.len() - 1 {
        let start = k;
        while k < fs.len() - 1 && fs[k + 1] <= cs[j + 1] {
            k += 1;
        }
        let delta = (coarse.t[j + 1] - coarse.t[j]) - (fine.t[k] - fine.t[start]);
        spans.push((start, k - start, delta));
    }
    let split: f64 = spans.iter().filter(|s| s.1 > 1).map(|s| s.2.abs()).sum();
    let moved: f64 = spans
        .iter()
        .filter(|s| s.1 <= 1)
        .map(|s| s.2)
        .sum::<f64>()
        .abs();
    for (j, &(start, count, delta)) in spans.iter().enumerate() {
        if count > 1 {
            let share = delta.abs()
                + if split > 0.0 {
                    moved * delta.abs() / split
                } else {
                    0.0
                };
            for e in &mut estimate[start..start + count] {
                *e = share / count as f64;
            }
        } else if count == 1 {
            estimate[start] = previous[j];
        }
    }
    if split == 0.0 && moved > 0.0 {
        // Nothing bisected changed the time, yet it moved: spread the change evenly.
        let each = moved / estimate.len() as f64;
        estimate.iter_mut().for_each(|e| *e += each);
    }
    estimate
}
