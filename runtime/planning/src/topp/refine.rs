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

/// What a refinement round carries over from the round before: its profile and, per stage
/// of the new grid, the last grid's stage it equals (the same two points; stage `N`, the
/// last point alone, is always the last grid's). Equal stages have equal lines, and a pass
/// given the same stage and the same neighbouring answers gives the same answer, bit for
/// bit: the round computes only where the grid changed, and copies the rest.
pub(crate) struct Prior<'a> {
    /// The last round's profile.
    pub profile: &'a Profile,
    /// `kept[i] = Some(j)`: stage `i` of this grid is stage `j` of the last.
    pub kept: Vec<Option<usize>>,
}

impl<'a> Prior<'a> {
    fn new(last: &'a Solved, grid: &[f64]) -> Self {
        Prior {
            profile: &last.profile,
            kept: kept_stages(&last.table.s, grid),
        }
    }

    /// The last round's profile and its stage equal to stage `i`, if it kept one.
    pub fn last_stage(&self, i: usize) -> Option<(&'a Profile, usize)> {
        self.kept[i].map(|j| (self.profile, j))
    }
}

/// Per stage of the grid `new`, the stage of `old` with the same two points (stage `N`: the
/// last point, when it is the same).
fn kept_stages(old: &[f64], new: &[f64]) -> Vec<Option<usize>> {
    let mut kept = vec![None; new.len()];
    let mut j = 0;
    for i in 0..new.len().saturating_sub(1) {
        while j < old.len() && old[j] < new[i] {
            j += 1;
        }
        if j + 1 < old.len() && old[j] == new[i] && old[j + 1] == new[i + 1] {
            kept[i] = Some(j);
        }
    }
    if let (Some(a), Some(b)) = (old.last(), new.last()) {
        if a == b {
            kept[new.len() - 1] = Some(old.len() - 1);
        }
    }
    kept
}

/// Runs the algorithm on a table (`Some(prior)` in a refinement round: the round before).
pub(crate) type ProfileOf<'a> =
    dyn FnMut(&PathTable, Option<&Prior<'_>>) -> Result<Profile, ToppError> + 'a;

/// A solved grid: its table, profile and grid-point times.
struct Solved {
    table: PathTable,
    profile: Profile,
    t: Vec<f64>,
}

/// Solve on the starting `grid` and refine as `options.refinement` asks.
/// `tabulate(grid, reuse)` makes the table on a grid (reusing `reuse`'s points);
/// `profile_of(table, prior)` runs the algorithm (`prior`: a refinement round's link to the
/// last solve, which `profile_of` was called for just before); `point_feasible(table, i)`
/// says whether grid point `i` admits any motion on its own.
pub(crate) fn solve_on_grids(
    grid: Vec<f64>,
    limits: &ToppLimits,
    options: &ToppOptions,
    tabulate: &mut Tabulate<'_>,
    profile_of: &mut ProfileOf<'_>,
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
    let mut solve_table = |table: PathTable,
                           prior: Option<&Prior<'_>>|
     -> Result<Solved, Box<(ToppError, PathTable)>> {
        match profile_of(&table, prior).and_then(|p| Ok((grid_times(&table.s, &p.x)?, p))) {
            Ok((t, profile)) => Ok(Solved { table, profile, t }),
            Err(e) => Err(Box::new((e, table))),
        }
    };
    let coarse = match options.refinement {
        Some(_) => first
            .every_other(limits)
            .and_then(|sub| solve_table(sub, None).ok()),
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
        current = match solve_table(current, None) {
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
        let prior = Prior::new(&fine, &table.s);
        match solve_table(table, Some(&prior)) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::path::{CubicSpline, SplineEnd};
    use crate::topp::stage::StageStore;
    use crate::topp::stages::{LineStages, Stages};
    use crate::topp::{reach, Discretisation, ToppOptions};
    use gendyn_core::random::SplitMix64;
    use gendyn_core::{Model, ModelDynamics};

    /// A stage problem that counts the queries it answers.
    struct Counted<'a> {
        inner: LineStages<'a>,
        queries: usize,
    }

    impl Stages for Counted<'_> {
        fn max_x(&mut self, i: usize, next: Option<(f64, f64)>) -> Option<f64> {
            self.queries += 1;
            self.inner.max_x(i, next)
        }
        fn min_x(&mut self, i: usize, next: Option<(f64, f64)>) -> Option<f64> {
            self.queries += 1;
            self.inner.min_x(i, next)
        }
        fn u_interval(&mut self, i: usize, x: f64, next: Option<(f64, f64)>) -> (f64, f64) {
            self.queries += 1;
            self.inner.u_interval(i, x, next)
        }
        fn why_infeasible(&mut self, i: usize) -> String {
            self.inner.why_infeasible(i)
        }
        fn binding(&mut self, i: usize, x: f64, next: Option<(f64, f64)>) -> String {
            self.inner.binding(i, x, next)
        }
    }

    fn ur5() -> ModelDynamics {
        let urdf = include_str!("../../../../robots/urdf/ur5.urdf");
        ModelDynamics::new(Model::from_urdf_str(urdf, "ur5.urdf").unwrap())
    }

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    fn pair_bits(v: &[(f64, f64)]) -> Vec<(u64, u64)> {
        v.iter().map(|x| (x.0.to_bits(), x.1.to_bits())).collect()
    }

    #[test]
    fn kept_stages_are_those_with_both_points_in_the_last_grid() {
        let old = [0.0, 1.0, 2.0, 3.0];
        let new = [0.0, 0.5, 1.0, 2.0, 2.5, 3.0];
        let kept = kept_stages(&old, &new);
        assert_eq!(kept, vec![None, None, Some(1), None, None, Some(3)]);
        assert_eq!(
            kept_stages(&old, &old),
            vec![Some(0), Some(1), Some(2), Some(3)]
        );
    }

    /// A refinement round that reuses the last round's lines and answers gives the profile
    /// of a solve from scratch on its grid, bit for bit, and asks the stages less.
    #[test]
    fn a_round_that_reuses_the_last_one_is_a_solve_from_scratch() {
        let mut robot = ur5();
        let slow = ToppLimits::from_robot(&robot).unwrap();
        // Velocity bounds 20× the URDF's: the torques bind, so a bisected stage changes the
        // answers upstream and downstream of it.
        let mut fast = slow.clone();
        for v in fast
            .velocity
            .lower
            .iter_mut()
            .chain(&mut fast.velocity.upper)
        {
            *v *= 20.0;
        }
        let mut rng = SplitMix64::new(11);
        let mut moved = 0;
        for (case, (d, limits)) in [Discretisation::Interpolation, Discretisation::Collocation]
            .into_iter()
            .flat_map(|d| [(d, &slow), (d, &fast)])
            .cycle()
            .take(8)
            .enumerate()
        {
            let waypoints: Vec<Vec<f64>> = (0..4).map(|_| rng.vector(6, 1.5)).collect();
            let path =
                CubicSpline::new(&[0.0, 0.3, 0.7, 1.0], &waypoints, SplineEnd::NotAKnot).unwrap();
            let options = ToppOptions {
                stages: 200,
                discretisation: d,
                ..ToppOptions::default()
            };
            let grid: Vec<f64> = (0..=200).map(|i| i as f64 / 200.0).collect();
            let last_table = PathTable::on_grid(&mut robot, &path, grid, None).unwrap();
            let cold = |table: &PathTable| {
                let mut stages = Counted {
                    inner: LineStages::new(table, limits, d, StageStore::default(), None),
                    queries: 0,
                };
                let p = reach::solve(table, &mut stages, &options, None).unwrap();
                (p, stages.queries)
            };
            let (last_profile, _) = cold(&last_table);
            let last = Solved {
                t: grid_times(&last_table.s, &last_profile.x).unwrap(),
                table: last_table,
                profile: last_profile,
            };
            // Bisect a few stages spread over the path.
            let marked: Vec<bool> = (0..200).map(|k| k % 67 == 5 + case).collect();
            let table = PathTable::on_grid(
                &mut robot,
                &path,
                bisected(&last.table.s, &marked),
                Some(&last.table),
            )
            .unwrap();
            let prior = Prior::new(&last, &table.s);
            let mut last_store = StageStore::default();
            last_store.build(&last.table, limits, d, None);
            let mut warm = Counted {
                inner: LineStages::new(
                    &table,
                    limits,
                    d,
                    StageStore::default(),
                    Some((&last_store, &prior.kept)),
                ),
                queries: 0,
            };
            let reused = reach::solve(&table, &mut warm, &options, Some(&prior)).unwrap();
            let (fresh, cold_queries) = cold(&table);
            assert_eq!(bits(&reused.x), bits(&fresh.x), "case {case}");
            assert_eq!(bits(&reused.u), bits(&fresh.u), "case {case}");
            assert_eq!(
                pair_bits(&reused.envelope),
                pair_bits(&fresh.envelope),
                "case {case}"
            );
            // Grid points whose answers the bisection moved (they were solved again).
            moved += (0..=table.stages())
                .filter(|&i| {
                    prior.kept[i].is_some_and(|j| {
                        reused.envelope[i].0.to_bits() != last.profile.envelope[j].0.to_bits()
                            || reused.x[i].to_bits() != last.profile.x[j].to_bits()
                    })
                })
                .count();
            // Where the velocity bounds bind (the slow cases), the answers meet again at
            // once; where the torques do, they meet a stretch later.
            let share = if case % 2 == 0 { 4 } else { 1 };
            assert!(
                warm.queries * share < cold_queries,
                "case {case}: {} queries reusing, {cold_queries} from scratch",
                warm.queries
            );
        }
        assert!(
            moved > 0,
            "no bisection moved an answer elsewhere: the reuse went untested"
        );
    }

    /// Through the solve: the refined solution is the solve from scratch on the final grid
    /// (the last round's stages are the ones its store holds).
    #[test]
    fn a_refined_solve_is_a_solve_from_scratch_on_its_final_grid() {
        let mut robot = ur5();
        let limits = ToppLimits::from_robot(&robot).unwrap();
        let mut rng = SplitMix64::new(5);
        let mut refined = 0;
        for _ in 0..4 {
            let waypoints: Vec<Vec<f64>> = (0..5).map(|_| rng.vector(6, 1.5)).collect();
            let path =
                CubicSpline::new(&[0.0, 0.2, 0.5, 0.8, 1.0], &waypoints, SplineEnd::NotAKnot)
                    .unwrap();
            let options = ToppOptions {
                stages: 100,
                ..ToppOptions::default()
            };
            let sol = crate::topp::solve(&mut robot, &path, &limits, &options).unwrap();
            if sol.grid.rounds == 0 {
                continue;
            }
            refined += 1;
            let mut stages = LineStages::new(
                &sol.table,
                sol.limits(),
                options.discretisation,
                StageStore::default(),
                None,
            );
            let fresh = reach::solve(&sol.table, &mut stages, &options, None).unwrap();
            let sd: Vec<f64> = fresh.x.iter().map(|x| x.max(0.0).sqrt()).collect();
            assert_eq!(bits(&sol.sd), bits(&sd));
            assert_eq!(bits(&sol.sdd), bits(&fresh.u));
            assert_eq!(pair_bits(&sol.envelope), pair_bits(&fresh.envelope));
        }
        assert!(refined >= 2, "only {refined} of 4 problems were refined");
    }
}
