//! The per-stage problem of the reachability and integration passes, in `(u, x) = (s̈, ṡ²)`:
//! rows `lo ≤ p u + r x ≤ hi` (torques, accelerations, the move to the next stage) and a box
//! on `x`. Eliminating `u` (Fourier–Motzkin) leaves, for every row with `p ≠ 0`, a lower or
//! an upper *line* `u ≥ α + β x`, `u ≤ α + β x`; `x` is feasible when the highest lower line
//! is below the lowest upper line. That gap is concave and piecewise linear in `x`, so the
//! largest (smallest) feasible `x` is found exactly by Newton steps from the top (bottom) of
//! the box: each step lands on the root of an active pair of lines, never past the answer,
//! and there are finitely many pairs — in practice one to three steps, O(n) each.

/// `u ≥ α + β x` (a lower line) or `u ≤ α + β x` (an upper line).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Line {
    pub alpha: f64,
    pub beta: f64,
}

impl Line {
    #[inline(always)]
    fn at(&self, x: f64) -> f64 {
        self.alpha + self.beta * x
    }
}

/// One row `lo ≤ p u + r x ≤ hi`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Row {
    pub p: f64,
    pub r: f64,
    pub lo: f64,
    pub hi: f64,
}

/// The lines and the `x` box of one stage, built once from its rows.
#[derive(Clone, Debug, Default)]
pub(crate) struct Stage {
    pub lower: Vec<Line>,
    pub upper: Vec<Line>,
    /// The row index of each line (for reports of the binding bound).
    pub lower_rows: Vec<u32>,
    pub upper_rows: Vec<u32>,
    /// `x` box: the velocity bounds, `x ≥ 0`, and rows without `u` (zero inertia).
    pub x_lo: f64,
    pub x_hi: f64,
    /// A row without `u` and without `x` is violated (`lo ≤ 0 ≤ hi` fails): the stage is
    /// infeasible at every `(u, x)`; the row's index.
    pub violated: Option<u32>,
}

/// `|p|` at or below this fraction of the largest `|p|` of the stage counts as zero: the
/// row bounds only `x` (a joint without inertia along the path).
const ZERO_P: f64 = 1e-12;

/// Relative tolerance on the line gap at which `x` counts as feasible.
pub(crate) const GAP_TOL: f64 = 1e-12;

impl Stage {
    /// Clear, keeping capacity, with `x ∈ [x_lo, x_hi]`.
    pub fn reset(&mut self, x_lo: f64, x_hi: f64) {
        self.lower.clear();
        self.upper.clear();
        self.lower_rows.clear();
        self.upper_rows.clear();
        self.x_lo = x_lo;
        self.x_hi = x_hi;
        self.violated = None;
    }

    /// Add one row, given `1/p` (computed by the caller, several rows at once).
    #[inline(always)]
    pub fn add_row(&mut self, row: &Row, inv_p: f64, index: u32, scale: f64) {
        let Row { p, r, lo, hi } = *row;
        if p.abs() <= ZERO_P * scale {
            // lo ≤ r x ≤ hi.
            if r > 0.0 {
                self.x_lo = self.x_lo.max(lo / r);
                self.x_hi = self.x_hi.min(hi / r);
            } else if r < 0.0 {
                self.x_lo = self.x_lo.max(hi / r);
                self.x_hi = self.x_hi.min(lo / r);
            } else if lo > 0.0 || hi < 0.0 {
                self.violated = Some(index);
            }
            return;
        }
        let inv = inv_p;
        let beta = -r * inv;
        let (l, h) = if p > 0.0 { (lo, hi) } else { (hi, lo) };
        if l.is_finite() {
            self.lower.push(Line {
                alpha: l * inv,
                beta,
            });
            self.lower_rows.push(index);
        }
        if h.is_finite() {
            self.upper.push(Line {
                alpha: h * inv,
                beta,
            });
            self.upper_rows.push(index);
        }
    }

    /// The rows of the highest lower line and of the lowest upper line at `x` (for
    /// messages; `extra` lines report as [`super::TRANSITION`]).
    pub fn binding_rows(
        &self,
        x: f64,
        extra: Option<(&Line, &Line)>,
    ) -> (Option<u32>, Option<u32>) {
        let pick = |lines: &[Line], rows: &[u32], extra: Option<&Line>, lower: bool| {
            let mut best: Option<(f64, u32)> = None;
            let all = lines.iter().zip(rows.iter().copied());
            for (l, row) in all.chain(extra.map(|e| (e, super::TRANSITION))) {
                let v = l.at(x);
                if best.is_none_or(|(b, _)| if lower { v > b } else { v < b }) {
                    best = Some((v, row));
                }
            }
            best.map(|(_, r)| r)
        };
        (
            pick(&self.lower, &self.lower_rows, extra.map(|e| e.0), true),
            pick(&self.upper, &self.upper_rows, extra.map(|e| e.1), false),
        )
    }

    /// The stage's lines and box, for queries.
    pub fn view(&self) -> StageView<'_> {
        StageView {
            lower: &self.lower,
            upper: &self.upper,
            x_lo: self.x_lo,
            x_hi: self.x_hi,
            violated: self.violated,
        }
    }
}

/// A stage's lines and box, borrowed (from a [`Stage`] or from the passes' flat storage).
#[derive(Clone, Copy, Debug)]
pub(crate) struct StageView<'a> {
    pub lower: &'a [Line],
    pub upper: &'a [Line],
    pub x_lo: f64,
    pub x_hi: f64,
    pub violated: Option<u32>,
}

impl StageView<'_> {
    /// The highest lower line and the lowest upper line at `x`, and their slopes.
    #[inline(always)]
    fn envelope(&self, x: f64, extra: Option<(&Line, &Line)>) -> (f64, Line, f64, Line) {
        let (mut lo, mut lo_line) = (f64::NEG_INFINITY, Line::default());
        let (mut hi, mut hi_line) = (f64::INFINITY, Line::default());
        let mut low = |l: &Line| {
            let v = l.at(x);
            if v > lo {
                lo = v;
                lo_line = *l;
            }
        };
        for l in self.lower {
            low(l);
        }
        if let Some((l, _)) = extra {
            low(l);
        }
        let mut high = |l: &Line| {
            let v = l.at(x);
            if v < hi {
                hi = v;
                hi_line = *l;
            }
        };
        for l in self.upper {
            high(l);
        }
        if let Some((_, h)) = extra {
            high(h);
        }
        (lo, lo_line, hi, hi_line)
    }

    /// The interval of `u` at `x`, with an optional extra pair of lines (the move to the
    /// next stage), as `(lowest, highest)`; may be empty (`lowest > highest`).
    #[inline(always)]
    pub fn u_interval(&self, x: f64, extra: Option<(&Line, &Line)>) -> (f64, f64) {
        let (lo, _, hi, _) = self.envelope(x, extra);
        (lo, hi)
    }

    /// Whether the gap at `x` counts as non-negative.
    #[inline(always)]
    fn feasible(lo: f64, hi: f64) -> bool {
        hi - lo >= -GAP_TOL * (1.0 + lo.abs().max(hi.abs()))
    }

    /// The largest `x` in the box at which some `u` satisfies every line (and `extra`).
    pub fn max_x(&self, extra: Option<(&Line, &Line)>) -> Option<f64> {
        self.extreme_x(extra, true)
    }

    /// The smallest such `x`.
    pub fn min_x(&self, extra: Option<(&Line, &Line)>) -> Option<f64> {
        self.extreme_x(extra, false)
    }

    fn extreme_x(&self, extra: Option<(&Line, &Line)>, from_top: bool) -> Option<f64> {
        if self.violated.is_some() || self.x_lo > self.x_hi {
            return None;
        }
        let mut x = if from_top { self.x_hi } else { self.x_lo };
        // Each step moves to the root of an active pair; a pair is never chosen twice, so
        // 2 + (lines) steps bound the loop (the bound only guards against rounding cycles).
        for _ in 0..(4 + self.lower.len() + self.upper.len()) {
            let (lo, lo_line, hi, hi_line) = self.envelope(x, extra);
            if Self::feasible(lo, hi) {
                return Some(x);
            }
            // gap(x′) ≥ (hi − lo) + (hi_slope − lo_slope)(x′ − x) fails to reach 0 on the
            // side we move to unless the slope points the right way.
            let slope = hi_line.beta - lo_line.beta;
            if (from_top && slope >= 0.0) || (!from_top && slope <= 0.0) {
                return None;
            }
            // The pair's crossing from its own coefficients, not x − gap/slope: that would
            // cancel digits when x starts far away (X_MAX where nothing bounds ṡ).
            let next = (lo_line.alpha - hi_line.alpha) / slope;
            if !next.is_finite() {
                return None;
            }
            if (from_top && next >= x) || (!from_top && next <= x) {
                // The step is below the resolution of x: the root is x, up to rounding in
                // the lines (steep lines at zero-inertia points carry large α, β).
                return Some(x);
            }
            if (from_top && next < self.x_lo) || (!from_top && next > self.x_hi) {
                // Past the box: only its edge can be feasible (up to rounding).
                let edge = if from_top { self.x_lo } else { self.x_hi };
                let (lo, _, hi, _) = self.envelope(edge, extra);
                return Self::feasible(lo, hi).then_some(edge);
            }
            x = next;
        }
        None
    }
}

/// The lines of every stage, flat, with per-stage offsets.
#[derive(Default)]
pub(crate) struct StageStore {
    lower: Vec<Line>,
    upper: Vec<Line>,
    /// `(lower end, upper end, x_lo, x_hi)` per stage.
    ends: Vec<(usize, usize, f64, f64)>,
}

impl StageStore {
    pub(crate) fn with_capacity(stages: usize, lines: usize) -> Self {
        StageStore {
            lower: Vec::with_capacity(stages * lines),
            upper: Vec::with_capacity(stages * lines),
            ends: Vec::with_capacity(stages),
        }
    }

    /// Append a stage.
    pub(crate) fn push(&mut self, st: &Stage) {
        self.lower.extend_from_slice(&st.lower);
        self.upper.extend_from_slice(&st.upper);
        self.ends
            .push((self.lower.len(), self.upper.len(), st.x_lo, st.x_hi));
    }

    /// The `k`-th pushed stage.
    pub(crate) fn view(&self, k: usize) -> StageView<'_> {
        let (l0, u0) = if k == 0 {
            (0, 0)
        } else {
            (self.ends[k - 1].0, self.ends[k - 1].1)
        };
        let (l1, u1, x_lo, x_hi) = self.ends[k];
        StageView {
            lower: &self.lower[l0..l1],
            upper: &self.upper[u0..u1],
            x_lo,
            x_hi,
            violated: None,
        }
    }
}

/// The lines `K_lo ≤ x + 2Δu ≤ K_hi` as a lower and an upper line in `u`.
pub(crate) fn transition(two_delta: f64, k: (f64, f64)) -> (Line, Line) {
    let inv = 1.0 / two_delta;
    let line = |x: f64| Line {
        alpha: x * inv,
        beta: -inv,
    };
    (line(k.0), line(k.1))
}
