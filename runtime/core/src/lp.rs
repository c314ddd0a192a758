//! A small dense linear-programming solver: maximise `cᵀy` subject to `E y = f` and
//! `lo ≤ y ≤ hi` (bounds may be infinite), with a few tens of variables and rows — the TOPP
//! stage problems of docs/theory.md §5 (McCarthy & Bobrow's eqs. 7–11) and the friction
//! margin of the underactuated tracking law (§3).
//!
//! Bounded-variable primal simplex on a dense tableau `B⁻¹ [E | Σ | f]`, two phases
//! (artificial variables `Σ` on the equalities, their sum minimised first). Non-basic
//! variables sit at a bound (or at 0 if free), so the optimum returned is a **vertex** of
//! the feasible set — which the saturation count of McCarthy & Bobrow's Theorem 4 needs (an
//! interior-point method would answer inside an optimal face). Dantzig's entering rule,
//! switching to Bland's after a run of degenerate pivots (no cycling); the basic values are
//! recomputed from `B⁻¹ f` at the end. The solver keeps its buffers between calls and does
//! not allocate once sized.

// Index loops over tableau rows and columns read as the algorithm does.
#![allow(clippy::needless_range_loop)]

/// Outcome of [`LpSolver::maximize`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LpStatus {
    /// An optimal vertex was found.
    Optimal,
    /// No `y` satisfies the equalities within the bounds.
    Infeasible,
    /// The objective is unbounded above.
    Unbounded,
    /// The iteration limit was reached (numerical trouble); no answer.
    IterationLimit,
}

/// Where a non-basic variable sits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum At {
    Lower,
    Upper,
    Zero,
    Basic,
}

/// The reusable solver (buffers sized on first use and grown as needed).
#[derive(Clone, Debug, Default)]
pub struct LpSolver {
    /// Tableau, row-major, `m × (n + m + 1)`: `B⁻¹ E`, `B⁻¹ Σ`, `B⁻¹ f`.
    t: Vec<f64>,
    /// Basic variable of each row.
    basis: Vec<usize>,
    state: Vec<At>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    cost: Vec<f64>,
    value: Vec<f64>,
    reduced: Vec<f64>,
    n: usize,
    m: usize,
    /// Pivots of the last solve (both phases).
    pub pivots: usize,
    warm: bool,
    have_basis: bool,
    assigned: Vec<bool>,
    new_basis_row: Vec<usize>,
    scratch_basis: Vec<usize>,
    /// Phase 1 of a cold start: the artificial columns `B⁻¹ Σ` are live. Afterwards the
    /// artificials are fixed at 0, never enter, and their columns are not read, so pivots
    /// and pricing skip them (and a warm start never builds them).
    phase_one: bool,
}

/// Relative tolerances.
const PIVOT_TOL: f64 = 1e-11;
const COST_TOL: f64 = 1e-11;
const FEAS_TOL: f64 = 1e-9;

impl LpSolver {
    /// An empty solver.
    pub fn new() -> Self {
        Self::default()
    }

    /// The solution of the last optimal solve (`n` values).
    pub fn solution(&self) -> &[f64] {
        &self.value[..self.n]
    }

    /// Whether variable `j` of the last solve is basic (strictly between its bounds or at
    /// one by degeneracy) rather than held at a bound.
    pub fn is_basic(&self, j: usize) -> bool {
        self.state[j] == At::Basic
    }

    /// Maximise `cᵀy` over `e y = f` (`e` row-major `m × n`), `lo ≤ y ≤ hi`. The solution
    /// is in [`LpSolver::solution`] when the status is `Optimal`.
    pub fn maximize(
        &mut self,
        e: &[f64],
        f: &[f64],
        lo: &[f64],
        hi: &[f64],
        c: &[f64],
    ) -> LpStatus {
        let (m, n) = (f.len(), c.len());
        debug_assert!(e.len() == m * n && lo.len() == n && hi.len() == n);
        if (0..n).any(|j| lo[j] > hi[j] || lo[j].is_nan() || hi[j].is_nan()) {
            return LpStatus::Infeasible;
        }
        // Warm start: the previous optimal basis, if it fits and is feasible here.
        if self.warm && self.try_warm_start(e, f, lo, hi, m, n) {
            for j in 0..n + m {
                self.cost[j] = if j < n { c[j] } else { 0.0 };
            }
            if self.iterate() == LpStatus::Optimal {
                self.recompute_basic_values(true);
                return LpStatus::Optimal;
            }
            // Trouble from the inherited basis: solve from scratch.
        }
        self.have_basis = false;
        self.setup(e, f, lo, hi, m, n);
        // Phase 1: maximise −Σ artificials.
        for j in 0..n + m {
            self.cost[j] = if j >= n { -1.0 } else { 0.0 };
        }
        match self.iterate() {
            LpStatus::Optimal => {}
            // The phase-1 objective is bounded by 0; only the iteration limit can end it.
            _ => return LpStatus::IterationLimit,
        }
        let scale = 1.0 + f.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let infeasibility: f64 = (n..n + m).map(|j| self.value[j].abs()).sum();
        if infeasibility > FEAS_TOL * scale {
            return LpStatus::Infeasible;
        }
        // Phase 2: artificials fixed at 0.
        self.phase_one = false;
        for j in n..n + m {
            self.lo[j] = 0.0;
            self.hi[j] = 0.0;
            if self.state[j] != At::Basic {
                self.state[j] = At::Lower;
                self.value[j] = 0.0;
            }
        }
        for j in 0..n + m {
            self.cost[j] = if j < n { c[j] } else { 0.0 };
        }
        let status = self.iterate();
        if status == LpStatus::Optimal {
            self.recompute_basic_values(true);
            // A basis with an artificial left in it (redundant rows) is not reused.
            self.have_basis = self.basis.iter().all(|&b| b < n);
        }
        status
    }

    /// Solve the next problems from the last optimal basis when they have the same shape
    /// (consecutive TOPP stages differ little, so few pivots remain); the answer is a
    /// vertex as before, only the work changes.
    pub fn set_warm_start(&mut self, on: bool) {
        self.warm = on;
        self.have_basis = false;
    }

    /// Rebuild the tableau for the stored basis on new data; `false` if the shape differs,
    /// the basis is singular here, or its vertex is infeasible for the new bounds.
    fn try_warm_start(
        &mut self,
        e: &[f64],
        f: &[f64],
        lo: &[f64],
        hi: &[f64],
        m: usize,
        n: usize,
    ) -> bool {
        if !self.have_basis || self.m != m || self.n != n {
            return false;
        }
        let w = n + m + 1;
        // Non-basic values on the new bounds, keeping the side they were on.
        for j in 0..n {
            self.lo[j] = lo[j];
            self.hi[j] = hi[j];
            if self.state[j] == At::Basic {
                continue;
            }
            let (state, value) = match self.state[j] {
                At::Upper if hi[j].is_finite() => (At::Upper, hi[j]),
                _ if lo[j].is_finite() => (At::Lower, lo[j]),
                _ if hi[j].is_finite() => (At::Upper, hi[j]),
                _ => (At::Zero, 0.0),
            };
            self.state[j] = state;
            self.value[j] = value;
        }
        for j in n..n + m {
            self.lo[j] = 0.0;
            self.hi[j] = 0.0;
            self.state[j] = At::Lower;
            self.value[j] = 0.0;
        }
        // Tableau [E | 0 | f], then Gauss–Jordan on the basic columns (partial pivoting);
        // the artificial block stays unbuilt.
        self.phase_one = false;
        self.t.clear();
        self.t.resize(m * w, 0.0);
        for i in 0..m {
            self.t[i * w..i * w + n].copy_from_slice(&e[i * n..(i + 1) * n]);
            self.t[i * w + w - 1] = f[i];
        }
        self.assigned.clear();
        self.assigned.resize(m, false);
        self.new_basis_row.clear();
        self.new_basis_row.resize(m, 0);
        for k in 0..m {
            let j = self.basis[k];
            let mut best: Option<(usize, f64)> = None;
            for r in 0..m {
                let v = self.t[r * w + j].abs();
                if !self.assigned[r] && best.is_none_or(|(_, b)| v > b) {
                    best = Some((r, v));
                }
            }
            match best {
                Some((r, v)) if v > 1e-9 => {
                    self.assigned[r] = true;
                    self.pivot(r, j);
                    self.new_basis_row[k] = r;
                }
                _ => {
                    self.have_basis = false;
                    return false;
                }
            }
        }
        self.scratch_basis.clear();
        self.scratch_basis.extend_from_slice(&self.basis);
        for k in 0..m {
            self.basis[self.new_basis_row[k]] = self.scratch_basis[k];
        }
        self.recompute_basic_values(false);
        let scale = 1.0 + f.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for i in 0..m {
            let b = self.basis[i];
            let v = self.value[b];
            if v < self.lo[b] - FEAS_TOL * scale || v > self.hi[b] + FEAS_TOL * scale {
                self.have_basis = false;
                return false;
            }
            self.value[b] = v.clamp(self.lo[b], self.hi[b]);
        }
        self.pivots = 0;
        true
    }

    fn setup(&mut self, e: &[f64], f: &[f64], lo: &[f64], hi: &[f64], m: usize, n: usize) {
        let (w, total) = (n + m + 1, n + m);
        self.n = n;
        self.m = m;
        self.pivots = 0;
        self.phase_one = true;
        self.t.clear();
        self.t.resize(m * w, 0.0);
        self.basis.clear();
        for v in [
            &mut self.lo,
            &mut self.hi,
            &mut self.cost,
            &mut self.value,
            &mut self.reduced,
        ] {
            v.clear();
            v.resize(total, 0.0);
        }
        self.state.clear();
        self.state.resize(total, At::Lower);
        // The warm start's scratch, sized with the rest so that it never allocates later.
        for v in [&mut self.new_basis_row, &mut self.scratch_basis] {
            v.reserve(m.saturating_sub(v.len()));
        }
        self.assigned.reserve(m.saturating_sub(self.assigned.len()));
        for j in 0..n {
            self.lo[j] = lo[j];
            self.hi[j] = hi[j];
            let (state, value) = if lo[j].is_finite() {
                (At::Lower, lo[j])
            } else if hi[j].is_finite() {
                (At::Upper, hi[j])
            } else {
                (At::Zero, 0.0)
            };
            self.state[j] = state;
            self.value[j] = value;
        }
        for i in 0..m {
            // Residual of the row at the non-basic start; the artificial takes |r| ≥ 0 with
            // column sign σ = sign r, so B = Σ and B⁻¹ = Σ.
            let row = &e[i * n..(i + 1) * n];
            let r = f[i] - (0..n).map(|j| row[j] * self.value[j]).sum::<f64>();
            let sigma = if r < 0.0 { -1.0 } else { 1.0 };
            let t = &mut self.t[i * w..(i + 1) * w];
            for j in 0..n {
                t[j] = sigma * row[j];
            }
            t[n + i] = 1.0;
            t[w - 1] = sigma * f[i];
            let a = n + i;
            self.lo[a] = 0.0;
            self.hi[a] = f64::INFINITY;
            self.state[a] = At::Basic;
            self.value[a] = r.abs();
            self.basis.push(a);
        }
    }

    /// Simplex iterations on the current costs until optimal or unbounded.
    fn iterate(&mut self) -> LpStatus {
        let (n, m) = (self.n, self.m);
        let (w, total) = (n + m + 1, n + m);
        let mut degenerate = 0usize;
        let limit = 50 * (total + 10);
        for _ in 0..limit {
            // Reduced costs d_j = c_j − c_Bᵀ T_j (of the columns that may enter).
            let live = if self.phase_one { total } else { n };
            let cscale = 1.0 + self.cost.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            self.reduced[..live].copy_from_slice(&self.cost[..live]);
            for i in 0..m {
                let cb = self.cost[self.basis[i]];
                if cb != 0.0 {
                    let row = &self.t[i * w..i * w + live];
                    for (d, t) in self.reduced[..live].iter_mut().zip(row) {
                        *d -= cb * t;
                    }
                }
            }
            // Entering variable and direction.
            let bland = degenerate > 2 * total;
            let mut enter: Option<(usize, f64)> = None;
            let mut best = 0.0;
            for j in 0..live {
                let d = self.reduced[j];
                let dir = match self.state[j] {
                    At::Basic => continue,
                    _ if self.lo[j] == self.hi[j] => continue,
                    At::Lower if d > COST_TOL * cscale => 1.0,
                    At::Upper if d < -COST_TOL * cscale => -1.0,
                    At::Zero if d.abs() > COST_TOL * cscale => d.signum(),
                    _ => continue,
                };
                if bland {
                    enter = Some((j, dir));
                    break;
                }
                if d.abs() > best {
                    best = d.abs();
                    enter = Some((j, dir));
                }
            }
            let Some((j, dir)) = enter else {
                return LpStatus::Optimal;
            };
            // Ratio test: the entering variable moves by t·dir; basic i by −t·dir·T[i][j].
            let mut step = self.hi[j] - self.lo[j]; // bound flip (∞ if a bound is infinite)
            let mut leave: Option<(usize, bool)> = None; // (row, leaves at upper)
            let col_scale = (0..m).fold(0.0f64, |a, i| a.max(self.t[i * w + j].abs()));
            for i in 0..m {
                let alpha = dir * self.t[i * w + j];
                if alpha.abs() <= PIVOT_TOL * col_scale.max(1.0) {
                    continue;
                }
                let b = self.basis[i];
                let v = self.value[b];
                // v − t·alpha stays in [lo_b, hi_b].
                let (limit, at_upper) = if alpha > 0.0 {
                    ((v - self.lo[b]) / alpha, false)
                } else {
                    ((self.hi[b] - v) / -alpha, true)
                };
                let limit = limit.max(0.0);
                let better = match leave {
                    None => limit < step,
                    Some((r, _)) => {
                        limit < step || (bland && limit == step && self.basis[i] < self.basis[r])
                    }
                };
                if better {
                    step = limit;
                    leave = Some((i, at_upper));
                }
            }
            if !step.is_finite() {
                return LpStatus::Unbounded;
            }
            degenerate = if step <= 0.0 { degenerate + 1 } else { 0 };
            // Move.
            self.value[j] += dir * step;
            for i in 0..m {
                let b = self.basis[i];
                self.value[b] -= dir * step * self.t[i * w + j];
            }
            match leave {
                None => {
                    // Bound flip.
                    self.state[j] = if dir > 0.0 { At::Upper } else { At::Lower };
                    self.value[j] = if dir > 0.0 { self.hi[j] } else { self.lo[j] };
                }
                Some((r, at_upper)) => {
                    let b = self.basis[r];
                    self.state[b] = if at_upper { At::Upper } else { At::Lower };
                    self.value[b] = if at_upper { self.hi[b] } else { self.lo[b] };
                    self.pivot(r, j);
                    self.basis[r] = j;
                    self.state[j] = At::Basic;
                    self.pivots += 1;
                }
            }
        }
        LpStatus::IterationLimit
    }

    /// Gauss–Jordan step on `(r, j)` over the live columns (all in phase 1; the real ones
    /// and `B⁻¹ f` after it).
    fn pivot(&mut self, r: usize, j: usize) {
        let w = self.n + self.m + 1;
        let live = if self.phase_one { w - 1 } else { self.n };
        let (before, rest) = self.t.split_at_mut(r * w);
        let (row_r, after) = rest.split_at_mut(w);
        let p = 1.0 / row_r[j];
        for v in row_r[..live].iter_mut() {
            *v *= p;
        }
        row_r[w - 1] *= p;
        for row in before.chunks_exact_mut(w).chain(after.chunks_exact_mut(w)) {
            let factor = row[j];
            if factor != 0.0 {
                for (v, pv) in row[..live].iter_mut().zip(&row_r[..live]) {
                    *v -= factor * pv;
                }
                row[w - 1] -= factor * row_r[w - 1];
            }
        }
    }

    /// `x_B = B⁻¹ f − Σ_{non-basic} T_j v_j`, clamped to the bounds (rounding) if asked.
    fn recompute_basic_values(&mut self, clamp: bool) {
        let (n, m) = (self.n, self.m);
        let w = n + m + 1;
        for i in 0..m {
            let row = &self.t[i * w..(i + 1) * w];
            let mut v = row[w - 1];
            // Non-basic artificials are 0 (and their columns stale after phase 1).
            for j in 0..n {
                if self.state[j] != At::Basic {
                    v -= row[j] * self.value[j];
                }
            }
            let b = self.basis[i];
            self.value[b] = if clamp {
                v.clamp(self.lo[b], self.hi[b])
            } else {
                v
            };
        }
    }
}
