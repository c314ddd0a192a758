//! The stage problems of a discretised TOPP instance as the algorithms query them, so that
//! reachability and integration are written once for every system: [`LineStages`] for the
//! fully actuated closed form (the line envelopes of [`super::stage`]) and
//! [`super::general::LpStages`] for the general LP over torques, internal forces and `s̈`.
//!
//! Stage `i < N` is `[sᵢ, sᵢ₊₁]` with the chosen discretisation; "stage" `N` is the last
//! point alone. `next = Some((lo, hi))` adds the move `lo ≤ x + 2Δu ≤ hi` to stage `i`.

use super::stage::{transition, Line, StageStore, StageView};
use super::{describe_row, diagnose_point, Discretisation, PathTable, ToppLimits};

/// What the algorithms ask of a stage.
pub(crate) trait Stages {
    /// The largest `x = ṡ²` at which stage `i` admits some `s̈` (and the move, if given).
    fn max_x(&mut self, i: usize, next: Option<(f64, f64)>) -> Option<f64>;
    /// The smallest such `x`.
    fn min_x(&mut self, i: usize, next: Option<(f64, f64)>) -> Option<f64>;
    /// The admissible `s̈` at `x` as `(lowest, highest)`; empty (`lowest > highest`) if none.
    fn u_interval(&mut self, i: usize, x: f64, next: Option<(f64, f64)>) -> (f64, f64);
    /// The largest admissible `s̈` at `x`, if any (the forward pass's question).
    fn u_max(&mut self, i: usize, x: f64, next: Option<(f64, f64)>) -> Option<f64> {
        let (lo, hi) = self.u_interval(i, x, next);
        (hi >= lo - 1e-9 * (1.0 + lo.abs())).then_some(hi)
    }
    /// Why point `i` admits no motion at all (for errors).
    fn why_infeasible(&mut self, i: usize) -> String;
    /// Which bounds pin `s̈` at `x` on stage `i` (for errors).
    fn binding(&mut self, i: usize, x: f64, next: Option<(f64, f64)>) -> String;
    /// Why the robot cannot be held at rest at point `i` (`ṡ = s̈ = 0`), if that is so and
    /// the system can say (for errors where the path starts or ends at rest). The default
    /// (general systems, where the torques are not the joint forces) says nothing.
    fn rest_conflict(&mut self, i: usize) -> Option<String> {
        let _ = i;
        None
    }
}

/// The closed form: every stage's lines, built once.
pub(crate) struct LineStages<'a> {
    table: &'a PathTable,
    limits: &'a ToppLimits,
    discretisation: Discretisation,
    store: StageStore,
}

impl<'a> LineStages<'a> {
    /// Build the `N + 1` stages in `store`'s buffers (a refinement round reuses the last
    /// round's buffers, [`LineStages::into_store`], and with `kept` copies the lines of the
    /// stages it kept from the last round's store: [`StageStore::build`]).
    pub fn new(
        table: &'a PathTable,
        limits: &'a ToppLimits,
        d: Discretisation,
        mut store: StageStore,
        kept: Option<(&StageStore, &[Option<usize>])>,
    ) -> Self {
        store.build(table, limits, d, kept);
        LineStages {
            table,
            limits,
            discretisation: d,
            store,
        }
    }

    /// The buffers, for the next build.
    pub fn into_store(self) -> StageStore {
        self.store
    }

    #[inline]
    fn with<R>(
        &self,
        i: usize,
        next: Option<(f64, f64)>,
        f: impl FnOnce(StageView<'_>, Option<(&Line, &Line)>) -> R,
    ) -> R {
        let v = self.store.view(i);
        match next {
            Some(k) => {
                let (lo, hi) = transition(2.0 * (self.table.s[i + 1] - self.table.s[i]), k);
                f(v, Some((&lo, &hi)))
            }
            None => f(v, None),
        }
    }
}

impl Stages for LineStages<'_> {
    #[inline]
    fn max_x(&mut self, i: usize, next: Option<(f64, f64)>) -> Option<f64> {
        self.with(i, next, |v, e| v.max_x(e))
    }
    #[inline]
    fn min_x(&mut self, i: usize, next: Option<(f64, f64)>) -> Option<f64> {
        self.with(i, next, |v, e| v.min_x(e))
    }
    #[inline]
    fn u_interval(&mut self, i: usize, x: f64, next: Option<(f64, f64)>) -> (f64, f64) {
        self.with(i, next, |v, e| v.u_interval(x, e))
    }
    fn why_infeasible(&mut self, i: usize) -> String {
        diagnose_point(self.table, self.limits, i)
    }
    fn rest_conflict(&mut self, i: usize) -> Option<String> {
        // At rest on the path the torque is `c` (gravity along it).
        let c = self.table.point(i).c;
        let torque = &self.limits.torque;
        let j = (0..c.len()).find(|&j| c[j] < torque.lower[j] || c[j] > torque.upper[j])?;
        Some(format!(
            "holding the robot at rest there needs {:.6} at joint \"{}\", beyond its torque \
             bound [{}, {}] (gravity beyond the torque bounds)",
            c[j], self.table.names[j], torque.lower[j], torque.upper[j]
        ))
    }
    fn binding(&mut self, i: usize, x: f64, next: Option<(f64, f64)>) -> String {
        let mut st = StageStore::default();
        st.single(self.table, i, self.limits, self.discretisation);
        let names = |j: usize| format!("\"{}\"", self.table.names[j]);
        let lines = next.map(|k| transition(2.0 * (self.table.s[i + 1] - self.table.s[i]), k));
        let (a, b) = st
            .view(0)
            .binding_rows(x, lines.as_ref().map(|(l, h)| (l, h)));
        format!(
            "{} against {}",
            a.map_or("?".into(), |r| describe_row(r, self.table.n, &names)),
            b.map_or("?".into(), |r| describe_row(r, self.table.n, &names))
        )
    }
}
