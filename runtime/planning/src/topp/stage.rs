//! The per-stage problem of the reachability and integration passes, in `(u, x) = (s̈, ṡ²)`:
//! rows `lo ≤ p u + r x ≤ hi` (torques, accelerations, the move to the next stage) and a box
//! on `x`. Eliminating `u` (Fourier–Motzkin) leaves, for every row with `p ≠ 0`, a lower and
//! an upper *line* `u ≥ α_lo + β x`, `u ≤ α_hi + β x` (one slope per row); `x` is feasible
//! when the highest lower line is below the lowest upper line. That gap is concave and
//! piecewise linear in `x`, so the largest (smallest) feasible `x` is found exactly by Newton
//! steps from the top (bottom) of the box: each step lands on the root of an active pair of
//! lines, never past the answer, and there are finitely many pairs — in practice one to
//! three steps, O(n) each.
//!
//! Storage is structure of arrays: per row *slot*, `β`, `α_lo` and `α_hi` in three flat
//! arrays, every stage of a solve `width` slots long (its rows padded to a multiple of
//! [`LANES`]). A bound that is absent or infinite is the neutral line `α = ∓∞`, a padding
//! slot is neutral on both sides, so building and querying a stage are branch-free loops
//! over whole slots that the compiler vectorises (compiled a second time for AVX2 and
//! chosen at run time, with the same operations in the same order: results are bit for bit
//! those of the portable build).

use super::{velocity_cap_sq, Discretisation, PathTable, Point, ToppLimits};

/// `u ≥ α + β x` (a lower line) or `u ≤ α + β x` (an upper line).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Line {
    pub alpha: f64,
    pub beta: f64,
}

/// Slots a stage is padded to a multiple of: the lanes of the AVX envelope loop.
pub(crate) const LANES: usize = 4;

/// `|p|` at or below this fraction of the largest `|p|` of a row group counts as zero: the
/// row bounds only `x` (a joint without inertia along the path).
const ZERO_P: f64 = 1e-12;

/// Relative tolerance on the line gap at which `x` counts as feasible.
pub(crate) const GAP_TOL: f64 = 1e-12;

/// Which row groups a stage holds, in slot order: the torques at its point, the
/// accelerations there (if bounded), then (interpolation) the same at the next point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Layout {
    /// Joints: rows per group.
    pub n: usize,
    /// Acceleration bounds present.
    pub acceleration: bool,
    /// The next point's rows present (interpolation).
    pub next: bool,
}

impl Layout {
    fn of(n: usize, limits: &ToppLimits, d: Discretisation) -> Self {
        Layout {
            n,
            acceleration: limits.acceleration.is_some(),
            next: d == Discretisation::Interpolation,
        }
    }

    /// Slots per stage: the rows, padded to a multiple of [`LANES`].
    fn width(&self) -> usize {
        let groups = (1 + self.acceleration as usize) * (1 + self.next as usize);
        (groups * self.n).div_ceil(LANES) * LANES
    }

    /// The row index of slot `k` (see [`super::row_kind`]: torques at the point, its
    /// accelerations, torques at the next point, its accelerations).
    fn row(&self, k: usize) -> u32 {
        let (group, j) = (k / self.n, k % self.n);
        let kind = if self.acceleration { group } else { 2 * group };
        (kind * self.n + j) as u32
    }
}

/// The `x` box of a stage: the velocity bounds, `x ≥ 0`, and rows without `u`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct XBox {
    x_lo: f64,
    x_hi: f64,
    /// A row without `u` and without `x` is violated (`lo ≤ 0 ≤ hi` fails): the stage is
    /// infeasible at every `(u, x)`; the row's index.
    violated: Option<u32>,
}

/// The lines of any number of stages of one layout, flat.
#[derive(Clone, Debug, Default)]
pub(crate) struct StageStore {
    layout: Layout,
    width: usize,
    beta: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    boxes: Vec<XBox>,
}

/// Buffers kept between solves: the store's slots are the largest arrays of a solve, and
/// fresh pages cost a fault each (a fifth of a 1000-stage interpolation solve's time on a
/// VM).
const KEPT_SLOTS: usize = 1 << 18;

/// Stores kept per thread: a refinement round's and the last round's.
const KEPT_STORES: usize = 2;

thread_local! {
    static KEPT: std::cell::RefCell<Vec<StageStore>> = const { std::cell::RefCell::new(Vec::new()) };
}

impl StageStore {
    /// The buffers the thread's last solve left ([`StageStore::keep_for_thread`]), or new
    /// ones.
    pub(crate) fn from_thread() -> Self {
        KEPT.with_borrow_mut(|kept| kept.pop()).unwrap_or_default()
    }

    /// Keep the buffers for the thread's next solve, unless they are large (over
    /// `KEPT_SLOTS` slots, 6 MiB: a solve of ~16 000 interpolation stages).
    pub(crate) fn keep_for_thread(self) {
        if self.beta.capacity() <= KEPT_SLOTS {
            KEPT.with_borrow_mut(|kept| {
                if kept.len() < KEPT_STORES {
                    kept.push(self);
                }
            });
        }
    }

    /// The `N + 1` stages of a table under a discretisation (stage `N`: the last point
    /// alone), reusing this store's buffers. With `kept`, `(last, kept)`: `last` holds the
    /// previous round's stages and `kept[i] = Some(j)` says stage `i` is its stage `j` (the
    /// same points and length, [`crate::topp::refine`]), whose lines are copied, not built.
    pub(crate) fn build(
        &mut self,
        table: &PathTable,
        limits: &ToppLimits,
        d: Discretisation,
        kept: Option<(&StageStore, &[Option<usize>])>,
    ) {
        #[cfg(target_arch = "x86_64")]
        if gendyn_core::scalar::x86_level() != gendyn_core::scalar::X86Level::Baseline {
            // SAFETY: the CPU has AVX2 and FMA (checked above).
            return unsafe { self.build_avx2(table, limits, d, kept) };
        }
        self.build_body(table, limits, d, kept)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn build_avx2(
        &mut self,
        table: &PathTable,
        limits: &ToppLimits,
        d: Discretisation,
        kept: Option<(&StageStore, &[Option<usize>])>,
    ) {
        self.build_body(table, limits, d, kept)
    }

    #[inline(always)]
    fn build_body(
        &mut self,
        table: &PathTable,
        limits: &ToppLimits,
        d: Discretisation,
        kept: Option<(&StageStore, &[Option<usize>])>,
    ) {
        let stages = table.stages();
        let layout = Layout::of(table.n, limits, d);
        self.reset(layout, stages + 1);
        // Stages built from the table: all of them unless the last round's store has this
        // layout.
        let kept = kept.filter(|(last, kept)| last.layout == layout && kept.len() == stages + 1);
        let Some((last, kept)) = kept else {
            for i in 0..=stages {
                self.write(i, &table.point(i), next_point(table, i, d).as_ref(), limits);
            }
            return;
        };
        let w = self.width;
        let mut i = 0;
        while i <= stages {
            let Some(j) = kept[i] else {
                self.write(i, &table.point(i), next_point(table, i, d).as_ref(), limits);
                i += 1;
                continue;
            };
            // A run of kept stages that were consecutive in the last round: one copy each.
            let run = (i..=stages)
                .take_while(|&k| kept[k] == Some(j + (k - i)))
                .count();
            let (to, from) = (i * w..(i + run) * w, j * w..(j + run) * w);
            self.beta[to.clone()].copy_from_slice(&last.beta[from.clone()]);
            self.lower[to.clone()].copy_from_slice(&last.lower[from.clone()]);
            self.upper[to].copy_from_slice(&last.upper[from]);
            self.boxes[i..i + run].copy_from_slice(&last.boxes[j..j + run]);
            i += run;
        }
    }

    /// Stage `i` of a table alone (no move-to-next rows; stage `N` is the last point).
    pub(crate) fn single(
        &mut self,
        table: &PathTable,
        i: usize,
        limits: &ToppLimits,
        d: Discretisation,
    ) {
        self.reset(Layout::of(table.n, limits, d), 1);
        self.write(0, &table.point(i), next_point(table, i, d).as_ref(), limits);
    }

    /// One point's own bounds, `0 ≤ x ≤ min(velocity cap², x_max)`, as a one-stage store.
    pub(crate) fn point(pt: &Point<'_>, limits: &ToppLimits) -> Self {
        let mut store = StageStore::default();
        store.set_point(pt, limits);
        store
    }

    /// [`StageStore::point`] into this store's buffers.
    pub(crate) fn set_point(&mut self, pt: &Point<'_>, limits: &ToppLimits) {
        self.reset(
            Layout::of(pt.a.len(), limits, Discretisation::Collocation),
            1,
        );
        self.write(0, pt, None, limits);
    }

    /// Lay out `stages` stages. Invariant: every slot past a stage's rows (its padding)
    /// holds the neutral line; `write` overwrites the rows only, so the padding is written
    /// here, when the layout changes or the store grows.
    fn reset(&mut self, layout: Layout, stages: usize) {
        if layout != self.layout {
            self.beta.clear();
            self.lower.clear();
            self.upper.clear();
        }
        self.layout = layout;
        self.width = layout.width();
        let len = stages * self.width;
        self.beta.resize(len, 0.0);
        self.lower.resize(len, f64::NEG_INFINITY);
        self.upper.resize(len, f64::INFINITY);
        let empty = XBox {
            x_lo: 0.0,
            x_hi: 0.0,
            violated: None,
        };
        self.boxes.resize(stages, empty);
    }

    /// Stage `k`: point `pt`'s rows, and `next = (point, 2Δ)`'s reached with `x + 2Δu`
    /// (`p = a + 2Δ b`); the next point's slots neutral where there is none.
    #[inline(always)]
    fn write(
        &mut self,
        k: usize,
        pt: &Point<'_>,
        next: Option<&(Point<'_>, f64)>,
        limits: &ToppLimits,
    ) {
        let (n, w) = (self.layout.n, self.width);
        let r = k * w..(k + 1) * w;
        let (beta, lower, upper) = (
            &mut self.beta[r.clone()],
            &mut self.lower[r.clone()],
            &mut self.upper[r],
        );
        let mut bx = XBox {
            x_lo: 0.0,
            x_hi: velocity_cap_sq(pt.dq, &limits.velocity).min(pt.x_max),
            violated: None,
        };
        let mut slot = 0;
        for (p, h, kind) in [Some((pt, 0.0, 0)), next.map(|(p, h)| (p, *h, 2))]
            .into_iter()
            .flatten()
        {
            let torque = &limits.torque;
            let s = slot..slot + n;
            write_rows(
                (p.a, p.b, h),
                (&torque.lower, &torque.upper, Some(p.c)),
                (&mut beta[s.clone()], &mut lower[s.clone()], &mut upper[s]),
                &mut bx,
                (kind * n) as u32,
            );
            slot += n;
            if let Some(acc) = &limits.acceleration {
                let s = slot..slot + n;
                write_rows(
                    (p.dq, p.ddq, h),
                    (&acc.lower, &acc.upper, None),
                    (&mut beta[s.clone()], &mut lower[s.clone()], &mut upper[s]),
                    &mut bx,
                    ((kind + 1) * n) as u32,
                );
                slot += n;
            }
        }
        if next.is_none() && self.layout.next {
            // The last stage of an interpolation layout: no next point's rows.
            let rows = slot..2 * slot;
            beta[rows.clone()].fill(0.0);
            lower[rows.clone()].fill(f64::NEG_INFINITY);
            upper[rows].fill(f64::INFINITY);
        }
        self.boxes[k] = bx;
    }

    /// Stage `k`'s lines and box, for queries.
    pub(crate) fn view(&self, k: usize) -> StageView<'_> {
        let r = k * self.width..(k + 1) * self.width;
        let bx = self.boxes[k];
        StageView {
            layout: self.layout,
            beta: &self.beta[r.clone()],
            lower: &self.lower[r.clone()],
            upper: &self.upper[r],
            x_lo: bx.x_lo,
            x_hi: bx.x_hi,
            violated: bx.violated,
        }
    }
}

/// The next point of stage `i` and the stage's `2Δ`, where the discretisation takes its
/// rows (interpolation, `i < N`).
#[inline(always)]
fn next_point(table: &PathTable, i: usize, d: Discretisation) -> Option<(Point<'_>, f64)> {
    (d == Discretisation::Interpolation && i < table.stages())
        .then(|| (table.point(i + 1), 2.0 * (table.s[i + 1] - table.s[i])))
}

/// The lines of the rows `lo_j − c_j ≤ (p_j + h r_j) u + r_j x ≤ hi_j − c_j` of one group
/// (torques: `c` the path's gravity term; accelerations: no `c`) into its slots; a row whose
/// `p` counts as zero bounds `x` only and is folded into `bx` (its slot neutral). Row
/// indices start at `first`.
#[inline(always)]
fn write_rows(
    (p, r, h): (&[f64], &[f64], f64),
    (lo, hi, c): (&[f64], &[f64], Option<&[f64]>),
    (beta, lower, upper): (&mut [f64], &mut [f64], &mut [f64]),
    bx: &mut XBox,
    first: u32,
) {
    let n = p.len();
    let (r, lo, hi, c) = (&r[..n], &lo[..n], &hi[..n], c.map(|c| &c[..n]));
    let (beta, lower, upper) = (&mut beta[..n], &mut lower[..n], &mut upper[..n]);
    let rows = RowGroup { p, r, h, lo, hi, c };
    let lines = (&mut *beta, &mut *lower, &mut *upper);
    #[cfg(target_arch = "x86_64")]
    // SAFETY: the CPU has AVX2 (checked); every slice is `n` long (cut above).
    let zero = if is_x86_feature_detected!("avx2") {
        unsafe { rows.lines_avx2(lines) }
    } else {
        rows.lines(lines)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let zero = rows.lines(lines);
    let Some(zero) = zero else {
        return;
    };
    for j in 0..n {
        let pj = p[j] + h * r[j];
        if pj.abs() > zero {
            continue;
        }
        (beta[j], lower[j], upper[j]) = (0.0, f64::NEG_INFINITY, f64::INFINITY);
        // lo ≤ r x ≤ hi.
        let (lo, hi) = rows.bounds(j);
        let r = r[j];
        if r > 0.0 {
            bx.x_lo = bx.x_lo.max(lo / r);
            bx.x_hi = bx.x_hi.min(hi / r);
        } else if r < 0.0 {
            bx.x_lo = bx.x_lo.max(hi / r);
            bx.x_hi = bx.x_hi.min(lo / r);
        } else if lo > 0.0 || hi < 0.0 {
            bx.violated = Some(first + j as u32);
        }
    }
}

/// One group's rows `lo_j − c_j ≤ (p_j + h r_j) u + r_j x ≤ hi_j − c_j`, every slice `n`
/// long.
#[derive(Clone, Copy)]
struct RowGroup<'a> {
    p: &'a [f64],
    r: &'a [f64],
    h: f64,
    lo: &'a [f64],
    hi: &'a [f64],
    c: Option<&'a [f64]>,
}

/// A group's three line arrays.
type LinesMut<'a> = (&'a mut [f64], &'a mut [f64], &'a mut [f64]);

impl RowGroup<'_> {
    #[inline(always)]
    fn bounds(&self, j: usize) -> (f64, f64) {
        match self.c {
            Some(c) => (self.lo[j] - c[j], self.hi[j] - c[j]),
            None => (self.lo[j], self.hi[j]),
        }
    }

    /// Every row's lines (`β = −r/p`, `α = bound/p`, the bounds swapped where `p < 0`, an
    /// infinite bound the neutral `∓∞`), and `Some(ZERO_P · max |p|)` if some row's `|p|`
    /// is at or below it (those slots are then overwritten by the caller).
    #[inline(always)]
    fn lines(&self, (beta, lower, upper): LinesMut<'_>) -> Option<f64> {
        let (p, r, h, n) = (self.p, self.r, self.h, self.p.len());
        let mut scale = 0.0f64;
        for j in 0..n {
            let a = (p[j] + h * r[j]).abs();
            scale = if a > scale { a } else { scale };
        }
        let zero = ZERO_P * scale;
        let mut any_zero = false;
        for j in 0..n {
            let pj = p[j] + h * r[j];
            let inv = 1.0 / pj;
            let (lo, hi) = self.bounds(j);
            let positive = pj > 0.0;
            let (l, u) = (
                if positive { lo } else { hi },
                if positive { hi } else { lo },
            );
            beta[j] = -r[j] * inv;
            lower[j] = if l.is_finite() {
                l * inv
            } else {
                f64::NEG_INFINITY
            };
            upper[j] = if u.is_finite() {
                u * inv
            } else {
                f64::INFINITY
            };
            any_zero |= pj.abs() <= zero;
        }
        any_zero.then_some(zero)
    }

    /// [`RowGroup::lines`] four rows at a time (the last block masked), the same
    /// operations in the same order: bit for bit its answer.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn lines_avx2(&self, (beta, lower, upper): LinesMut<'_>) -> Option<f64> {
        use core::arch::x86_64::*;
        let (p, r, n) = (self.p, self.r, self.p.len());
        assert!(r.len() == n && self.lo.len() == n && self.hi.len() == n);
        assert!(beta.len() == n && lower.len() == n && upper.len() == n);
        let h = _mm256_set1_pd(self.h);
        let abs = _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX));
        let (inf, neg_inf) = (
            _mm256_set1_pd(f64::INFINITY),
            _mm256_set1_pd(f64::NEG_INFINITY),
        );
        let lane = _mm256_setr_epi64x(0, 1, 2, 3);
        let mask = |j: usize| _mm256_cmpgt_epi64(_mm256_set1_epi64x((n - j) as i64), lane);
        // SAFETY (every load and store below): lanes at or past `n` are masked off.
        let load = |v: &[f64], j: usize, m: __m256i| _mm256_maskload_pd(v.as_ptr().add(j), m);
        let p_at =
            |j: usize, m: __m256i| _mm256_add_pd(load(p, j, m), _mm256_mul_pd(h, load(r, j, m)));
        let mut scale_v = _mm256_setzero_pd();
        for j in (0..n).step_by(4) {
            let a = _mm256_and_pd(p_at(j, mask(j)), abs);
            scale_v = _mm256_max_pd(a, scale_v);
        }
        let mut lanes = [0.0; 4];
        _mm256_storeu_pd(lanes.as_mut_ptr(), scale_v);
        let scale = lanes.iter().fold(0.0f64, |s, &a| if a > s { a } else { s });
        let zero = ZERO_P * scale;
        let (zero_v, one) = (_mm256_set1_pd(zero), _mm256_set1_pd(1.0));
        let sign = _mm256_set1_pd(-0.0);
        let finite = |x: __m256d| _mm256_cmp_pd::<_CMP_LT_OQ>(_mm256_and_pd(x, abs), inf);
        let mut any_zero = 0;
        for j in (0..n).step_by(4) {
            let m = mask(j);
            let pj = p_at(j, m);
            let inv = _mm256_div_pd(one, pj);
            let (mut lo, mut hi) = (load(self.lo, j, m), load(self.hi, j, m));
            if let Some(c) = self.c {
                let c = load(c, j, m);
                (lo, hi) = (_mm256_sub_pd(lo, c), _mm256_sub_pd(hi, c));
            }
            let positive = _mm256_cmp_pd::<_CMP_GT_OQ>(pj, _mm256_setzero_pd());
            let (l, u) = (
                _mm256_blendv_pd(hi, lo, positive),
                _mm256_blendv_pd(lo, hi, positive),
            );
            let b = _mm256_mul_pd(_mm256_xor_pd(load(r, j, m), sign), inv);
            let l = _mm256_blendv_pd(neg_inf, _mm256_mul_pd(l, inv), finite(l));
            let u = _mm256_blendv_pd(inf, _mm256_mul_pd(u, inv), finite(u));
            _mm256_maskstore_pd(beta.as_mut_ptr().add(j), m, b);
            _mm256_maskstore_pd(lower.as_mut_ptr().add(j), m, l);
            _mm256_maskstore_pd(upper.as_mut_ptr().add(j), m, u);
            let small = _mm256_cmp_pd::<_CMP_LE_OQ>(_mm256_and_pd(pj, abs), zero_v);
            any_zero |= _mm256_movemask_pd(_mm256_and_pd(small, _mm256_castsi256_pd(m)));
        }
        (any_zero != 0).then_some(zero)
    }
}

/// A stage's lines and box, borrowed from a [`StageStore`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct StageView<'a> {
    layout: Layout,
    beta: &'a [f64],
    lower: &'a [f64],
    upper: &'a [f64],
    pub x_lo: f64,
    pub x_hi: f64,
    pub violated: Option<u32>,
}

/// The highest lower line and the lowest upper line at `x`: `(lo, its line, hi, its line)`.
type Envelope = (f64, Line, f64, Line);

impl StageView<'_> {
    /// The highest lower line and the lowest upper line at `x`, and their lines, with an
    /// optional extra pair (the move to the next stage) compared after the slots. Ties go
    /// to the first slot; a side without lines is `∓∞` with the zero line.
    #[inline(always)]
    fn envelope(&self, x: f64, extra: Option<(&Line, &Line)>) -> Envelope {
        let (mut lo, lo_k, mut hi, hi_k) = self.slot_envelope(x);
        let line = |alpha: &[f64], v: f64, k: usize| {
            if v.is_finite() {
                Line {
                    alpha: alpha[k],
                    beta: self.beta[k],
                }
            } else {
                Line::default()
            }
        };
        let (mut lo_line, mut hi_line) = (line(self.lower, lo, lo_k), line(self.upper, hi, hi_k));
        if let Some((l, h)) = extra {
            let v = l.alpha + l.beta * x;
            if v > lo {
                (lo, lo_line) = (v, *l);
            }
            let v = h.alpha + h.beta * x;
            if v < hi {
                (hi, hi_line) = (v, *h);
            }
        }
        (lo, lo_line, hi, hi_line)
    }

    /// `(max_k α_lo,k + β_k x, its first slot, min_k α_hi,k + β_k x, its first slot)`.
    #[inline(always)]
    fn slot_envelope(&self, x: f64) -> (f64, usize, f64, usize) {
        #[cfg(target_arch = "x86_64")]
        if is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX (checked above); the three slices have the same
            // length, a multiple of LANES = 4 (`Layout::width`).
            return unsafe { slot_envelope_avx(self.beta, self.lower, self.upper, x) };
        }
        slot_envelope_portable(self.beta, self.lower, self.upper, x)
    }

    /// The rows of the highest lower line and of the lowest upper line at `x` (for
    /// messages; `extra` lines report as [`super::TRANSITION`]); `None` where no line
    /// bounds that side. The same choice as [`StageView::envelope`]'s.
    pub fn binding_rows(
        &self,
        x: f64,
        extra: Option<(&Line, &Line)>,
    ) -> (Option<u32>, Option<u32>) {
        let (lo, lo_k, hi, hi_k) = self.slot_envelope(x);
        let pick = |v: f64, k: usize, extra: Option<&Line>, lower: bool| {
            let slot = v.is_finite().then(|| self.layout.row(k));
            match extra.map(|e| e.alpha + e.beta * x) {
                Some(e) if (lower && e > v) || (!lower && e < v) => Some(super::TRANSITION),
                _ => slot,
            }
        };
        (
            pick(lo, lo_k, extra.map(|e| e.0), true),
            pick(hi, hi_k, extra.map(|e| e.1), false),
        )
    }

    /// The interval of `u` at `x`, with an optional extra pair of lines (the move to the
    /// next stage), as `(lowest, highest)`; may be empty (`lowest > highest`).
    #[inline]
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
    #[inline]
    pub fn max_x(&self, extra: Option<(&Line, &Line)>) -> Option<f64> {
        self.extreme_x(extra, true)
    }

    /// The smallest such `x`.
    #[inline]
    pub fn min_x(&self, extra: Option<(&Line, &Line)>) -> Option<f64> {
        self.extreme_x(extra, false)
    }

    #[inline]
    fn extreme_x(&self, extra: Option<(&Line, &Line)>, from_top: bool) -> Option<f64> {
        if self.violated.is_some() || self.x_lo > self.x_hi {
            return None;
        }
        let mut x = if from_top { self.x_hi } else { self.x_lo };
        // Each step moves to the root of an active pair; a pair is never chosen twice, so
        // 2 + (lines) steps bound the loop (the bound only guards against rounding cycles).
        for _ in 0..(5 + 2 * self.beta.len()) {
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

/// [`StageView::slot_envelope`] one slot at a time.
#[inline(always)]
fn slot_envelope_portable(
    beta: &[f64],
    lower: &[f64],
    upper: &[f64],
    x: f64,
) -> (f64, usize, f64, usize) {
    let n = beta.len();
    let (lower, upper) = (&lower[..n], &upper[..n]);
    let (mut lo, mut lo_k, mut hi, mut hi_k) = (f64::NEG_INFINITY, 0, f64::INFINITY, 0);
    for k in 0..n {
        let bx = beta[k] * x;
        let v = lower[k] + bx;
        if v > lo {
            (lo, lo_k) = (v, k);
        }
        let v = upper[k] + bx;
        if v < hi {
            (hi, hi_k) = (v, k);
        }
    }
    (lo, lo_k, hi, hi_k)
}

/// [`StageView::slot_envelope`] four slots at a time: each lane keeps its own best (its
/// first slot on ties), then the lanes are merged, ties to the lower slot — the portable
/// loop's answer, with the same operations (`α + β x`, no FMA).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn slot_envelope_avx(
    beta: &[f64],
    lower: &[f64],
    upper: &[f64],
    x: f64,
) -> (f64, usize, f64, usize) {
    use core::arch::x86_64::*;
    let n = beta.len();
    assert!(lower.len() == n && upper.len() == n && n.is_multiple_of(LANES));
    let xs = _mm256_set1_pd(x);
    let (mut lo, mut hi) = (
        _mm256_set1_pd(f64::NEG_INFINITY),
        _mm256_set1_pd(f64::INFINITY),
    );
    let (mut lo_k, mut hi_k) = (_mm256_setzero_pd(), _mm256_setzero_pd());
    let mut k = _mm256_setr_pd(0.0, 1.0, 2.0, 3.0);
    let step = _mm256_set1_pd(LANES as f64);
    for s in (0..n).step_by(LANES) {
        // SAFETY: s + 4 ≤ n for all three slices (asserted above).
        let bx = _mm256_mul_pd(_mm256_loadu_pd(beta.as_ptr().add(s)), xs);
        let v = _mm256_add_pd(_mm256_loadu_pd(lower.as_ptr().add(s)), bx);
        let better = _mm256_cmp_pd::<_CMP_GT_OQ>(v, lo);
        lo = _mm256_blendv_pd(lo, v, better);
        lo_k = _mm256_blendv_pd(lo_k, k, better);
        let v = _mm256_add_pd(_mm256_loadu_pd(upper.as_ptr().add(s)), bx);
        let better = _mm256_cmp_pd::<_CMP_LT_OQ>(v, hi);
        hi = _mm256_blendv_pd(hi, v, better);
        hi_k = _mm256_blendv_pd(hi_k, k, better);
        k = _mm256_add_pd(k, step);
    }
    let lanes = |v: __m256d| {
        let mut a = [0.0; LANES];
        // SAFETY: `a` holds four f64.
        _mm256_storeu_pd(a.as_mut_ptr(), v);
        a
    };
    let (lo, lo_k, hi, hi_k) = (lanes(lo), lanes(lo_k), lanes(hi), lanes(hi_k));
    let (mut best_lo, mut best_lo_k, mut best_hi, mut best_hi_k) = (lo[0], lo_k[0], hi[0], hi_k[0]);
    for l in 1..LANES {
        if lo[l] > best_lo || (lo[l] == best_lo && lo_k[l] < best_lo_k) {
            (best_lo, best_lo_k) = (lo[l], lo_k[l]);
        }
        if hi[l] < best_hi || (hi[l] == best_hi && hi_k[l] < best_hi_k) {
            (best_hi, best_hi_k) = (hi[l], hi_k[l]);
        }
    }
    (best_lo, best_lo_k as usize, best_hi, best_hi_k as usize)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::topp::{Bounds, PathTable, X_MAX};
    use gendyn_core::random::SplitMix64;

    /// A table of `points` random points of `n` joints (some rows of zero inertia along the
    /// path), unit velocity bounds and torque bounds of 5.
    fn table(n: usize, points: usize, seed: u64) -> (PathTable, ToppLimits) {
        let mut rng = SplitMix64::new(seed);
        let mut v = |len: usize, zero_every: usize| -> Vec<f64> {
            (0..len)
                .map(|k| {
                    let x = 2.0 * rng.uniform() - 1.0;
                    if zero_every > 0 && k % zero_every == 3 {
                        0.0
                    } else {
                        x
                    }
                })
                .collect()
        };
        let len = n * points;
        let table = PathTable {
            n,
            nq: n,
            p: n,
            m: 0,
            actuation: Vec::new(),
            forces: Vec::new(),
            faces: None,
            names: (0..n).map(|j| format!("j{j}")).collect(),
            s: (0..points)
                .map(|i| i as f64 / (points - 1) as f64)
                .collect(),
            q: vec![0.0; len],
            dq: v(len, 0),
            ddq: v(len, 0),
            a: v(len, 11),
            b: v(len, 0),
            c: v(len, 0),
            x_max: X_MAX,
            warnings: Vec::new(),
        };
        let limits = ToppLimits::new(
            n,
            Bounds::symmetric(&vec![5.0; n]),
            Bounds::symmetric(&vec![1.0; n]),
            Some(Bounds::symmetric(&vec![3.0; n])),
        )
        .unwrap();
        (table, limits)
    }

    /// The gap `min upper − max lower` at `x`, from the rows directly (no lines).
    fn gap_from_rows(table: &PathTable, limits: &ToppLimits, i: usize, x: f64) -> (f64, f64) {
        let pt = table.point(i);
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        let mut row = |p: f64, r: f64, l: f64, h: f64| {
            if p.abs() < 1e-300 {
                return;
            }
            let (a, b) = ((l - r * x) / p, (h - r * x) / p);
            lo = lo.max(a.min(b));
            hi = hi.min(a.max(b));
        };
        let acc = limits.acceleration.as_ref().unwrap();
        for j in 0..table.n {
            let t = &limits.torque;
            row(pt.a[j], pt.b[j], t.lower[j] - pt.c[j], t.upper[j] - pt.c[j]);
            row(pt.dq[j], pt.ddq[j], acc.lower[j], acc.upper[j]);
        }
        (lo, hi)
    }

    #[test]
    fn the_vector_envelope_is_the_portable_loop_ties_and_neutral_slots_included() {
        let mut rng = SplitMix64::new(7);
        for trial in 0..2000 {
            let n = 4 * (1 + trial % 5);
            let mut draw = || (4.0 * rng.uniform()).floor() - 1.5;
            // Few distinct values: many ties.
            let beta: Vec<f64> = (0..n).map(|_| draw()).collect();
            let mut lower: Vec<f64> = (0..n).map(|_| draw()).collect();
            let mut upper: Vec<f64> = (0..n).map(|_| draw()).collect();
            for k in (trial % 3..n).step_by(3) {
                lower[k] = f64::NEG_INFINITY;
                upper[(k + 1) % n] = f64::INFINITY;
            }
            let x = [0.0, 1.0, 0.5, 2.0][trial % 4];
            let portable = slot_envelope_portable(&beta, &lower, &upper, x);
            #[cfg(target_arch = "x86_64")]
            if is_x86_feature_detected!("avx") {
                // SAFETY: AVX checked; equal lengths, a multiple of 4.
                let avx = unsafe { slot_envelope_avx(&beta, &lower, &upper, x) };
                assert_eq!(avx, portable, "trial {trial}");
            }
            let lo = (0..n)
                .map(|k| lower[k] + beta[k] * x)
                .fold(f64::NEG_INFINITY, f64::max);
            let first = (0..n).find(|&k| lower[k] + beta[k] * x == lo && lo.is_finite());
            assert_eq!(portable.0, lo);
            assert_eq!(first.unwrap_or(0), portable.1);
        }
    }

    #[test]
    fn the_largest_and_smallest_feasible_speed_are_those_of_the_rows() {
        for (seed, d) in [
            (1, Discretisation::Collocation),
            (2, Discretisation::Collocation),
            (3, Discretisation::Interpolation),
        ] {
            let (table, limits) = table(7, 60, seed);
            let mut store = StageStore::default();
            store.build(&table, &limits, d, None);
            let mut seen = 0;
            for i in 0..table.s.len() {
                let view = store.view(i);
                let (Some(hi), Some(lo)) = (view.max_x(None), view.min_x(None)) else {
                    // Infeasible: no x of the box passes the rows (checked on a sweep).
                    if d == Discretisation::Collocation {
                        for k in 0..=200 {
                            let x = view.x_hi * k as f64 / 200.0;
                            let (l, h) = gap_from_rows(&table, &limits, i, x);
                            assert!(l > h - 1e-9, "point {i}: x = {x} is feasible");
                        }
                    }
                    continue;
                };
                seen += 1;
                assert!(lo <= hi && lo >= view.x_lo && hi <= view.x_hi);
                if d == Discretisation::Collocation {
                    for x in [lo, hi, 0.5 * (lo + hi)] {
                        let (l, h) = gap_from_rows(&table, &limits, i, x);
                        assert!(h - l >= -1e-9 * (1.0 + l.abs()), "point {i}: x = {x}");
                    }
                    // Past either end the rows conflict, unless that end is the box's.
                    let step = 1e-7 * (1.0 + hi);
                    if hi < view.x_hi - step {
                        let (l, h) = gap_from_rows(&table, &limits, i, hi + step);
                        assert!(l > h, "point {i}: max_x {hi} is not the largest");
                    }
                    if lo > view.x_lo + step {
                        let (l, h) = gap_from_rows(&table, &limits, i, lo - step);
                        assert!(l > h, "point {i}: min_x {lo} is not the smallest");
                    }
                }
            }
            assert!(seen > 5, "seed {seed}: only {seen} feasible stages");
        }
    }

    #[test]
    fn a_row_without_inertia_or_speed_that_fails_makes_the_stored_stage_infeasible() {
        let (mut table, limits) = table(3, 4, 9);
        // Point 2, joint 1: a = b = 0 and gravity beyond the torque bound.
        let k = 2 * table.n + 1;
        (table.a[k], table.b[k], table.c[k]) = (0.0, 0.0, 6.0);
        let mut store = StageStore::default();
        store.build(&table, &limits, Discretisation::Collocation, None);
        let view = store.view(2);
        assert_eq!(view.violated, Some(1));
        assert_eq!(view.max_x(None), None);
        assert_eq!(view.min_x(None), None);
        // Within the bound, the row only drops out (its slot neutral).
        table.c[k] = 4.0;
        store.build(&table, &limits, Discretisation::Collocation, None);
        assert_eq!(store.view(2).violated, None);
        // A row with inertia but no speed term bounds x through the box.
        (table.a[k], table.b[k], table.c[k]) = (0.0, 2.0, 1.0);
        store.build(&table, &limits, Discretisation::Collocation, None);
        let view = store.view(2);
        assert!(view.x_hi <= (5.0 - 1.0) / 2.0);
    }

    #[test]
    fn the_vector_rows_and_velocity_cap_are_the_portable_loops() {
        let mut rng = SplitMix64::new(11);
        for trial in 0..3000 {
            let n = 1 + trial % 13;
            let mut v = |scale: f64| -> Vec<f64> {
                (0..n)
                    .map(|k| match (trial + 3 * k) % 17 {
                        0 => 0.0,
                        1 => -0.0,
                        2 => 1e-14 * scale,
                        _ => scale * (2.0 * rng.uniform() - 1.0),
                    })
                    .collect()
            };
            let (p, r, c) = (v(3.0), v(2.0), v(1.0));
            let mut lo: Vec<f64> = v(4.0).iter().map(|x| -x.abs() - 0.5).collect();
            let mut hi: Vec<f64> = v(4.0).iter().map(|x| x.abs() + 0.5).collect();
            if trial % 5 == 0 {
                lo[trial % n] = f64::NEG_INFINITY;
                hi[(trial + 1) % n] = f64::INFINITY;
            }
            let h = [0.0, 0.02, -0.3][trial % 3];
            let rows = RowGroup {
                p: &p,
                r: &r,
                h,
                lo: &lo,
                hi: &hi,
                c: (trial % 2 == 0).then_some(&c[..]),
            };
            let (mut b, mut l, mut u) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let zero = rows.lines((&mut b, &mut l, &mut u));
            let cap = crate::topp::velocity_cap_sq_portable(&p, &lo, &hi);
            #[cfg(target_arch = "x86_64")]
            if is_x86_feature_detected!("avx2") {
                let (mut bv, mut lv, mut uv) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
                // SAFETY: AVX2 checked; every slice is n long.
                let zero_avx = unsafe { rows.lines_avx2((&mut bv, &mut lv, &mut uv)) };
                assert_eq!(zero_avx.map(f64::to_bits), zero.map(f64::to_bits));
                let all = |x: &[f64], y: &[f64], z: &[f64]| [x, y, z].concat();
                for (a, c) in all(&bv, &lv, &uv).iter().zip(&all(&b, &l, &u)) {
                    assert!(
                        a.to_bits() == c.to_bits() || (a.is_nan() && c.is_nan()),
                        "trial {trial}: {a} against {c}"
                    );
                }
                // SAFETY: as above.
                let cap_avx = unsafe { crate::topp::velocity_cap_sq_avx2(&p, &lo, &hi) };
                assert_eq!(cap_avx.to_bits(), cap.to_bits(), "trial {trial}");
            }
            // The lines are the rows: α_lo + β x ≤ u ≤ α_hi + β x ⇔ lo ≤ p u + r x ≤ hi.
            for j in 0..n {
                let pj = p[j] + h * r[j];
                if zero.is_some_and(|z| pj.abs() <= z) {
                    continue;
                }
                let (x, bound) = (0.7, if trial % 2 == 0 { c[j] } else { 0.0 });
                let (ul, uu) = (l[j] + b[j] * x, u[j] + b[j] * x);
                for (uv, side) in [(ul, lo[j]), (uu, hi[j])] {
                    if uv.is_finite() && side.is_finite() {
                        let t = pj * uv + r[j] * x;
                        let want = [lo[j] - bound, hi[j] - bound];
                        let near = want.iter().any(|w| (t - w).abs() <= 1e-9 * (1.0 + w.abs()));
                        assert!(near, "trial {trial} row {j}: {t} not at {want:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn the_binding_rows_are_those_of_the_highest_and_lowest_lines() {
        let (table, limits) = table(5, 12, 8);
        let mut store = StageStore::default();
        store.build(&table, &limits, Discretisation::Interpolation, None);
        let extra = transition(0.1, (0.2, 0.9));
        for i in 0..table.stages() {
            let view = store.view(i);
            for (x, e) in [(0.0, None), (0.3, Some((&extra.0, &extra.1))), (0.8, None)] {
                // Every finite line with its row, the move's last; the first best wins.
                let best = |alpha: &[f64], e: Option<&Line>, lower: bool| {
                    let lines = (0..alpha.len())
                        .map(|k| (alpha[k] + view.beta[k] * x, view.layout.row(k)))
                        .chain(e.map(|e| (e.alpha + e.beta * x, crate::topp::TRANSITION)));
                    let mut out: Option<(f64, u32)> = None;
                    for (v, row) in lines.filter(|(v, _)| v.is_finite()) {
                        if out.is_none_or(|(b, _)| if lower { v > b } else { v < b }) {
                            out = Some((v, row));
                        }
                    }
                    out.map(|(_, row)| row)
                };
                let want = (
                    best(view.lower, e.map(|e| e.0), true),
                    best(view.upper, e.map(|e| e.1), false),
                );
                assert_eq!(view.binding_rows(x, e), want, "stage {i}, x = {x}");
            }
        }
    }

    #[test]
    fn a_reused_store_is_a_fresh_one() {
        let (big, limits) = table(7, 60, 4);
        let (small, _) = table(7, 9, 5);
        let no_acc = ToppLimits {
            acceleration: None,
            ..limits.clone()
        };
        let mut reused = StageStore::default();
        for (t, l, d) in [
            (&big, &limits, Discretisation::Interpolation),
            (&small, &limits, Discretisation::Collocation),
            (&big, &no_acc, Discretisation::Interpolation),
            (&small, &no_acc, Discretisation::Interpolation),
            (&big, &no_acc, Discretisation::Interpolation),
        ] {
            reused.build(t, l, d, None);
            let mut fresh = StageStore::default();
            fresh.build(t, l, d, None);
            assert_eq!(reused.width, fresh.width);
            for i in 0..t.s.len() {
                let (a, b) = (reused.view(i), fresh.view(i));
                assert_eq!(
                    (a.beta, a.lower, a.upper),
                    (b.beta, b.lower, b.upper),
                    "stage {i}"
                );
                assert_eq!((a.x_lo, a.x_hi, a.violated), (b.x_lo, b.x_hi, b.violated));
            }
        }
    }

    #[test]
    fn slot_rows_follow_the_groups() {
        let with = Layout {
            n: 3,
            acceleration: true,
            next: true,
        };
        let rows: Vec<u32> = (0..12).map(|k| with.row(k)).collect();
        assert_eq!(rows, (0..12).collect::<Vec<u32>>());
        let without = Layout {
            acceleration: false,
            ..with
        };
        let rows: Vec<u32> = (0..6).map(|k| without.row(k)).collect();
        assert_eq!(rows, vec![0, 1, 2, 6, 7, 8]);
        assert_eq!(with.width(), 12);
        assert_eq!(without.width(), 8);
    }
}
