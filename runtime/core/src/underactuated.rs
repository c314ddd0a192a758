//! The regular case of the underactuated exact-tracking law, written once over a
//! [`Scalar`] in two forms: the code generator runs them symbolically to emit a robot's law
//! for one contact and task structure as straight-line code ([`UnderactuatedLawKernel`]),
//! and the tests run them numerically. [`regular_law`] serves every structure;
//! [`determined_law`] serves the structures whose rows fix the motion (`m_c + m_t = n`, `B` a
//! selection of coordinates: a legged robot's feet and a base pose task), with no `M⁻¹`
//! and less than half the operations.
//!
//! The law (docs/theory.md §3, "Robots in contact"; `gendyn_control::tracking`'s
//! `UnderactuatedLaw` derives it): with `M = U Uᵀ` factored along the velocity tree,
//! `[Y | V | u] = U⁻¹ [A_cᵀ | A_tᵀ | h]`, `G_c = YᵀY`,
//!
//! ```text
//! [λ₀ | W₁] = G_c⁻¹ [b_c + Yᵀu | YᵀV],   r = b_t + Vᵀu − (YᵀV)ᵀ λ₀,   E = (U⁻ᵀ (V − Y W₁))ᵀ B,
//! τ = Eᵀ G_t⁻¹ r  (G_t = E Eᵀ),   λ = λ₀ − G_c⁻¹ Yᵀ U⁻¹ B τ,   q̈ = U⁻ᵀ (U⁻¹ B τ − u + Y λ)
//! ```
//!
//! — the `I`-weighted minimum torque (`W = I`, no secondary objective). *Regular* means
//! `G_c` and `G_t` have full rank: both are factored `L D Lᵀ` without pivoting, and the
//! pivots `D` are outputs, so the caller can check them and fall back to the
//! rank-revealing numeric law when one is small (redundant contact rows, a task the
//! actuators cannot move).
//!
//! The determined form (docs/theory.md §3, "When the rows fix the motion") takes `q̈` from
//! the rows alone and the least torque from the dynamics' actuated and unactuated rows;
//! see [`determined_law`].
//!
//! A [`LawStructure`] says which entries of `A_c` and `A_t` can be non-zero (a contact or
//! task row on a link moves with the coordinates that carry it) and gives the constant
//! actuation matrix `B`: the symbolic run then drops every product with a structural zero.

// Index loops over small matrices read as the formulas do.
#![allow(clippy::needless_range_loop)]

use crate::error::DynamicsError;
use crate::tree_factor::TreeFactor;
use crate::{Model, Scalar};

/// The sizes and zero structure of one underactuated law: `n` velocities, `p` actuators,
/// `m_c` contact rows, `m_t` task rows.
#[derive(Clone, Debug, PartialEq)]
pub struct LawStructure {
    /// Velocities.
    pub n: usize,
    /// Actuators.
    pub p: usize,
    /// Contact rows.
    pub mc: usize,
    /// Task rows.
    pub mt: usize,
    /// The tree of the velocity coordinates (`Model::velocity_parents`).
    pub velocity_parents: Vec<Option<usize>>,
    /// `B` (n×p column-major, constant).
    pub actuation: Vec<f64>,
    /// Whether entry `(i, k)` of `A_c` (m_c×n column-major) can be non-zero.
    pub contact_support: Vec<bool>,
    /// Whether entry `(i, k)` of `A_t` (m_t×n column-major) can be non-zero.
    pub task_support: Vec<bool>,
}

/// The velocity coordinates that move frame `frame` of `model` (those of the joints on
/// its path from the root).
pub fn frame_support(model: &Model, frame: usize) -> Vec<bool> {
    let body = model.frames()[frame].body;
    (0..model.nv())
        .map(|v| model.is_in_subtree(body, model.velocity_joint(v) + 1))
        .collect()
}

/// The number of actuators `p` of an actuation matrix `B` (n×p column-major); errs when
/// its length is not a positive multiple of `n`.
pub fn actuator_count(n: usize, actuation: &[f64]) -> Result<usize, DynamicsError> {
    if actuation.is_empty() || !actuation.len().is_multiple_of(n) {
        return Err(DynamicsError::InvalidArgument {
            name: "actuation",
            reason: format!("must be n×p with n = {n}, got {} entries", actuation.len()),
        });
    }
    Ok(actuation.len() / n)
}

impl LawStructure {
    /// For `model` with actuation `B` (n×p column-major): `rows_per_contact` contact rows
    /// on each frame of `contact_frames` (3 for a point foot, 6 for a flat one), in that
    /// order, and `task_rows` task rows on the frames `task_frames` (`None`: on every
    /// coordinate, e.g. a centre-of-mass task). Errs on a `B` that is not n×p.
    pub fn for_frames(
        model: &Model,
        actuation: Vec<f64>,
        contact_frames: &[usize],
        rows_per_contact: usize,
        task_frames: Option<&[usize]>,
        task_rows: usize,
    ) -> Result<Self, DynamicsError> {
        let n = model.nv();
        let p = actuator_count(n, &actuation)?;
        let mc = contact_frames.len() * rows_per_contact;
        let mut contact_support = vec![false; mc * n];
        for (c, &f) in contact_frames.iter().enumerate() {
            for (k, moves) in frame_support(model, f).into_iter().enumerate() {
                for i in c * rows_per_contact..(c + 1) * rows_per_contact {
                    contact_support[i + mc * k] = moves;
                }
            }
        }
        let task_columns: Vec<bool> = match task_frames {
            None => vec![true; n],
            Some(frames) => {
                let mut any = vec![false; n];
                for &f in frames {
                    for (k, moves) in frame_support(model, f).into_iter().enumerate() {
                        any[k] |= moves;
                    }
                }
                any
            }
        };
        let mt = task_rows;
        let task_support = (0..mt * n).map(|e| task_columns[e / mt]).collect();
        Ok(LawStructure {
            n,
            p,
            mc,
            mt,
            velocity_parents: model.velocity_parents(),
            actuation,
            contact_support,
            task_support,
        })
    }

    /// Whether entry `(i, j)` of `M` (n×n) can be non-zero: `i` and `j` equal or one an
    /// ancestor of the other in the velocity tree.
    pub fn mass_support(&self) -> Vec<bool> {
        let factor = TreeFactor::<f64>::new(&self.velocity_parents)
            .expect("velocity parents are numbered before their children");
        let n = self.n;
        (0..n * n).map(|e| factor.related(e % n, e / n)).collect()
    }

    /// Scalars in a [`RegularLaw::to_vec`] output.
    pub fn output_len(&self) -> usize {
        regular_law_len(self.n, self.p, self.mc, self.mt)
    }
}

/// The lengths of the parts of a regular law's output with `n` velocities, `p` actuators,
/// `m_c` contact and `m_t` task rows, in [`RegularLaw::parts`] order: `τ`, `λ`, `q̈`, `λ₀`,
/// `E`, `r`, `G_c`'s pivots, its trace, `G_t`'s pivots, its trace.
pub const fn regular_law_part_lengths(n: usize, p: usize, mc: usize, mt: usize) -> [usize; 10] {
    [p, mc, n, mc, mt * p, mt, mc, 1, mt, 1]
}

/// Scalars in the output of a regular law ([`RegularLaw::to_vec`]).
pub const fn regular_law_len(n: usize, p: usize, mc: usize, mt: usize) -> usize {
    sum(&regular_law_part_lengths(n, p, mc, mt))
}

/// The sum of `lengths`.
const fn sum(lengths: &[usize]) -> usize {
    let (mut total, mut k) = (0, 0);
    while k < lengths.len() {
        total += lengths[k];
        k += 1;
    }
    total
}

/// `out` cut into consecutive parts of `lengths` (a law's output and its part lengths,
/// e.g. [`regular_law_part_lengths`]). Panics when `out` is shorter than their sum.
pub fn split_parts<T, const K: usize>(out: &[T], lengths: [usize; K]) -> [&[T]; K] {
    let mut rest = out;
    lengths.map(|len| {
        let (part, tail) = rest.split_at(len);
        rest = tail;
        part
    })
}

/// What [`regular_law`] computes.
#[derive(Clone, Debug)]
pub struct RegularLaw<S> {
    /// The torque `τ` (p).
    pub tau: Vec<S>,
    /// The contact forces `λ(τ)` (m_c).
    pub lambda: Vec<S>,
    /// `q̈(τ)` (n).
    pub qdd: Vec<S>,
    /// `λ₀ = λ(0)` (m_c).
    pub lambda0: Vec<S>,
    /// `E` (m_t×p column-major): `A_t q̈ = b_t ⇔ E τ = r`.
    pub e: Vec<S>,
    /// `r` (m_t).
    pub r: Vec<S>,
    /// The pivots `D` of `G_c = L D Lᵀ` (m_c).
    pub contact_pivots: Vec<S>,
    /// `trace G_c`.
    pub contact_trace: S,
    /// The pivots `D` of `G_t = L D Lᵀ` (m_t).
    pub task_pivots: Vec<S>,
    /// `trace G_t`.
    pub task_trace: S,
}

impl<S: Scalar> RegularLaw<S> {
    /// Every part, in the order of [`regular_law_part_lengths`].
    pub fn parts(&self) -> [&[S]; 10] {
        [
            &self.tau,
            &self.lambda,
            &self.qdd,
            &self.lambda0,
            &self.e,
            &self.r,
            &self.contact_pivots,
            core::slice::from_ref(&self.contact_trace),
            &self.task_pivots,
            core::slice::from_ref(&self.task_trace),
        ]
    }

    /// Every part, concatenated ([`regular_law_len`] scalars; [`split_parts`] with
    /// [`regular_law_part_lengths`] takes them apart).
    pub fn to_vec(&self) -> Vec<S> {
        self.parts().concat()
    }
}

/// `G = L D Lᵀ` in place (the strict lower triangle of the m×m column-major `g` becomes
/// `L`), without pivoting; returns `D`.
fn ldl<S: Scalar>(g: &mut [S], m: usize) -> Vec<S> {
    let mut d = vec![S::zero(); m];
    for j in 0..m {
        let mut dj = g[j + m * j];
        for k in 0..j {
            dj -= g[j + m * k] * g[j + m * k] * d[k];
        }
        d[j] = dj;
        let inv = S::one() / dj;
        for i in j + 1..m {
            let mut s = g[i + m * j];
            for k in 0..j {
                s -= g[i + m * k] * g[j + m * k] * d[k];
            }
            g[i + m * j] = s * inv;
        }
    }
    d
}

/// The symmetric m×m matrix with entries `entry(a, b)` for `a ≤ b` (evaluated in that
/// order), factored by [`ldl`]: `(factor, the matrix's diagonal, D)`.
fn factored_symmetric<S: Scalar>(
    m: usize,
    entry: impl Fn(usize, usize) -> S,
) -> (Vec<S>, Vec<S>, Vec<S>) {
    let mut g = vec![S::zero(); m * m];
    for a in 0..m {
        for b in a..m {
            let v = entry(a, b);
            g[a + m * b] = v;
            g[b + m * a] = v;
        }
    }
    let diagonal = (0..m).map(|a| g[a + m * a]).collect();
    let pivots = ldl(&mut g, m);
    (g, diagonal, pivots)
}

/// `Σ xᵢ`, from zero.
fn sum_of<S: Scalar>(x: &[S]) -> S {
    x.iter().fold(S::zero(), |acc, &v| acc + v)
}

/// `y := (L D Lᵀ)⁻¹ y` from [`ldl`]'s factor.
fn ldl_solve<S: Scalar>(l: &[S], d: &[S], m: usize, y: &mut [S]) {
    for i in 0..m {
        for k in 0..i {
            let t = l[i + m * k] * y[k];
            y[i] -= t;
        }
    }
    for i in 0..m {
        y[i] = y[i] / d[i];
    }
    for i in (0..m).rev() {
        for k in i + 1..m {
            let t = l[k + m * i] * y[k];
            y[i] -= t;
        }
    }
}

/// `B x` (n) for the constant `B`, skipping its zeros.
fn actuate<S: Scalar>(s: &LawStructure, x: &[S]) -> Vec<S> {
    let mut out = vec![S::zero(); s.n];
    for j in 0..s.p {
        for k in 0..s.n {
            let b = s.actuation[k + s.n * j];
            if b != 0.0 {
                out[k] += x[j].scale(b);
            }
        }
    }
    out
}

/// The regular law at `M` (n×n column-major; only the entries along the velocity tree are
/// read), `h`, `A_c` (m_c×n), `b_c`, `A_t` (m_t×n), `b_t` (see the module docs). Entries
/// outside `structure`'s supports are taken as zero.
#[allow(clippy::too_many_arguments)]
pub fn regular_law<S: Scalar>(
    structure: &LawStructure,
    m: &[S],
    h: &[S],
    a_c: &[S],
    b_c: &[S],
    a_t: &[S],
    b_t: &[S],
) -> RegularLaw<S> {
    let s = structure;
    let (n, p, mc, mt) = (s.n, s.p, s.mc, s.mt);
    let mut factor = TreeFactor::<S>::new(&s.velocity_parents)
        .expect("velocity parents are numbered before their children");
    factor.factor_unchecked(m);
    // [Y | V | u] = U⁻¹ [A_cᵀ | A_tᵀ | h], row k of the block: column k of A_c and A_t, h_k.
    let c = mc + mt + 1;
    let mut x = vec![S::zero(); n * c];
    for k in 0..n {
        for i in 0..mc {
            if s.contact_support[i + mc * k] {
                x[c * k + i] = a_c[i + mc * k];
            }
        }
        for i in 0..mt {
            if s.task_support[i + mt * k] {
                x[c * k + mc + i] = a_t[i + mt * k];
            }
        }
        x[c * k + c - 1] = h[k];
    }
    factor.solve_upper(&mut x, c);
    let column_dot =
        |i: usize, j: usize| (0..n).fold(S::zero(), |acc, k| acc + x[c * k + i] * x[c * k + j]);
    let (g_c, contact_diagonal, contact_pivots) = factored_symmetric(mc, |j, i| column_dot(i, j));
    let contact_trace = sum_of(&contact_diagonal);
    // λ₀ = G_c⁻¹ (b_c + Yᵀu), W₁ = G_c⁻¹ YᵀV (column k: task row k).
    let mut lambda0: Vec<S> = (0..mc).map(|i| b_c[i] + column_dot(i, c - 1)).collect();
    ldl_solve(&g_c, &contact_pivots, mc, &mut lambda0);
    let y_v: Vec<Vec<S>> = (0..mt)
        .map(|k| (0..mc).map(|i| column_dot(i, mc + k)).collect())
        .collect();
    let w1: Vec<Vec<S>> = y_v
        .iter()
        .map(|col| {
            let mut w = col.clone();
            ldl_solve(&g_c, &contact_pivots, mc, &mut w);
            w
        })
        .collect();
    let r: Vec<S> = (0..mt)
        .map(|k| {
            let yv_l = (0..mc).fold(S::zero(), |acc, i| acc + y_v[k][i] * lambda0[i]);
            b_t[k] + column_dot(mc + k, c - 1) - yv_l
        })
        .collect();
    // P V = V − Y W₁, then U⁻ᵀ P V; E = (U⁻ᵀ P V)ᵀ B.
    let mut pv = vec![S::zero(); n * mt];
    for row in 0..n {
        for k in 0..mt {
            let yw = (0..mc).fold(S::zero(), |acc, i| acc + x[c * row + i] * w1[k][i]);
            pv[mt * row + k] = x[c * row + mc + k] - yw;
        }
    }
    factor.solve_upper_transpose(&mut pv, mt);
    let mut e = vec![S::zero(); mt * p];
    for j in 0..p {
        for row in 0..n {
            let b = s.actuation[row + n * j];
            if b != 0.0 {
                for k in 0..mt {
                    e[k + mt * j] += pv[mt * row + k].scale(b);
                }
            }
        }
    }
    // G_t = E Eᵀ; τ = Eᵀ G_t⁻¹ r.
    let (g_t, task_diagonal, task_pivots) = factored_symmetric(mt, |a, b| {
        (0..p).fold(S::zero(), |acc, j| acc + e[a + mt * j] * e[b + mt * j])
    });
    let task_trace = sum_of(&task_diagonal);
    let mut y = r.clone();
    ldl_solve(&g_t, &task_pivots, mt, &mut y);
    let tau: Vec<S> = (0..p)
        .map(|j| (0..mt).fold(S::zero(), |acc, k| acc + e[k + mt * j] * y[k]))
        .collect();
    // λ(τ) = λ₀ − G_c⁻¹ Yᵀ Z τ, q̈ = U⁻ᵀ (Z τ − u + Y λ), Z τ = U⁻¹ B τ.
    let mut z = actuate(s, &tau);
    factor.solve_upper(&mut z, 1);
    let mut yz: Vec<S> = (0..mc)
        .map(|i| (0..n).fold(S::zero(), |acc, k| acc + x[c * k + i] * z[k]))
        .collect();
    ldl_solve(&g_c, &contact_pivots, mc, &mut yz);
    let lambda: Vec<S> = (0..mc).map(|i| lambda0[i] - yz[i]).collect();
    let mut qdd: Vec<S> = (0..n)
        .map(|k| {
            let yl = (0..mc).fold(S::zero(), |acc, i| acc + x[c * k + i] * lambda[i]);
            z[k] - x[c * k + c - 1] + yl
        })
        .collect();
    factor.solve_upper_transpose(&mut qdd, 1);
    RegularLaw {
        tau,
        lambda,
        qdd,
        lambda0,
        e,
        r,
        contact_pivots,
        contact_trace,
        task_pivots,
        task_trace,
    }
}

/// Which law a generated [`UnderactuatedLawKernel`] computes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LawForm {
    /// [`regular_law`]: any contact and task structure.
    Regular,
    /// [`determined_law`]: contact and task rows that fix `q̈` (`m_c + m_t = n`), `B` a
    /// selection of coordinates.
    Determined,
}

/// How [`determined_law`] runs for one [`LawStructure`] (from
/// [`LawStructure::determined_plan`]): the actuated and unactuated coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct DeterminedPlan {
    /// The coordinate actuator `j` drives (`B`'s column `j` is that unit vector).
    actuated: Vec<usize>,
    /// The coordinates no actuator drives, in order.
    unactuated: Vec<usize>,
}

impl DeterminedPlan {
    /// The actuated coordinates (one per actuator, in `B`'s column order).
    pub fn actuated(&self) -> &[usize] {
        &self.actuated
    }

    /// The unactuated coordinates.
    pub fn unactuated(&self) -> &[usize] {
        &self.unactuated
    }
}

impl LawStructure {
    /// Whether entry `(row, k)` of `S = [A_c; A_t]` can be non-zero.
    fn stacked_support(&self, row: usize, k: usize) -> bool {
        match row < self.mc {
            true => self.contact_support[row + self.mc * k],
            false => self.task_support[row - self.mc + self.mt * k],
        }
    }

    /// The plan of [`determined_law`] when it applies to this structure: as many contact
    /// and task rows as velocities (`m_c + m_t = n`, so the rows fix `q̈`), `B` a selection
    /// (each column a unit vector, no coordinate driven twice) with at least as many
    /// actuators as contact rows and no more unactuated coordinates than contact rows,
    /// and `S = [A_c; A_t]` structurally regular (its non-zeros hold a perfect matching of
    /// rows to columns). `None` otherwise ([`regular_law`] serves every structure).
    pub fn determined_plan(&self) -> Option<DeterminedPlan> {
        let (n, p, mc) = (self.n, self.p, self.mc);
        if mc + self.mt != n || p < mc || n - p > mc {
            return None;
        }
        let mut driven = vec![false; n];
        let mut actuated = Vec::with_capacity(p);
        for j in 0..p {
            let column = &self.actuation[n * j..n * (j + 1)];
            let mut non_zero = (0..n).filter(|&k| column[k] != 0.0);
            let (Some(k), None) = (non_zero.next(), non_zero.next()) else {
                return None;
            };
            if column[k] != 1.0 || driven[k] {
                return None;
            }
            driven[k] = true;
            actuated.push(k);
        }
        // A perfect matching of S's rows to its columns through its non-zeros (Kuhn's
        // augmenting paths): without one, S is singular for every value of its entries.
        fn augment(
            s: &LawStructure,
            row: usize,
            seen: &mut [bool],
            owner: &mut [Option<usize>],
        ) -> bool {
            for k in 0..s.n {
                if s.stacked_support(row, k) && !seen[k] {
                    seen[k] = true;
                    if owner[k].is_none_or(|other| augment(s, other, seen, owner)) {
                        owner[k] = Some(row);
                        return true;
                    }
                }
            }
            false
        }
        let mut owner = vec![None; n];
        if !(0..n).all(|row| augment(self, row, &mut vec![false; n], &mut owner)) {
            return None;
        }
        Some(DeterminedPlan {
            actuated,
            unactuated: (0..n).filter(|&k| !driven[k]).collect(),
        })
    }
}

/// The lengths of the parts of the determined form's first stage ([`determined_motion`])
/// with `n` velocities, in [`DeterminedMotion::parts`] order: `q̈`, the pivots of `SᵀS`,
/// its diagonal.
pub const fn determined_motion_part_lengths(n: usize) -> [usize; 3] {
    [n, n, n]
}

/// The lengths of the parts of the determined form's second stage ([`determined_forces`])
/// with `n` velocities, `p` actuators and `m_c` contact rows, in [`DeterminedForces::parts`]
/// order: `τ`, `λ`, the unactuated rows' misfit, `G`'s pivots, its trace, `H`'s pivots,
/// its trace.
pub const fn determined_forces_part_lengths(n: usize, p: usize, mc: usize) -> [usize; 7] {
    [p, mc, n - p, mc, 1, n - p, 1]
}

/// The lengths of the parts of a determined law's output ([`DeterminedLaw::parts`]): the
/// second stage's, then the first stage's.
pub const fn determined_law_part_lengths(n: usize, p: usize, mc: usize) -> [usize; 10] {
    let [tau, lambda, misfit, g, g_trace, hp, h_trace] = determined_forces_part_lengths(n, p, mc);
    let [qdd, pivots, diagonal] = determined_motion_part_lengths(n);
    [
        tau, lambda, misfit, g, g_trace, hp, h_trace, qdd, pivots, diagonal,
    ]
}

/// Scalars in the output of [`determined_motion`] ([`DeterminedMotion::to_vec`]).
pub const fn determined_motion_len(n: usize) -> usize {
    sum(&determined_motion_part_lengths(n))
}

/// Scalars in the output of [`determined_forces`] ([`DeterminedForces::to_vec`]).
pub const fn determined_forces_len(n: usize, p: usize, mc: usize) -> usize {
    sum(&determined_forces_part_lengths(n, p, mc))
}

/// Scalars in the output of a determined law ([`DeterminedLaw::to_vec`]).
pub const fn determined_law_len(n: usize, p: usize, mc: usize) -> usize {
    sum(&determined_law_part_lengths(n, p, mc))
}

/// What [`determined_motion`] computes.
#[derive(Clone, Debug)]
pub struct DeterminedMotion<S> {
    /// `q̈` (n), fixed by the contact and task rows.
    pub qdd: Vec<S>,
    /// The pivots `D` of `SᵀS = L D Lᵀ` (n, in the elimination order: the last coordinate
    /// first).
    pub rows_pivots: Vec<S>,
    /// The diagonal of `SᵀS` in that order (the columns' squared norms): `D_j / (SᵀS)_jj`
    /// is the squared sine of column `j`'s angle to the span of those eliminated before it,
    /// a test of `S`'s rank that no scaling of a column changes.
    pub rows_diagonal: Vec<S>,
}

/// What [`determined_forces`] computes.
#[derive(Clone, Debug)]
pub struct DeterminedForces<S> {
    /// The torque `τ` (p).
    pub tau: Vec<S>,
    /// The contact forces `λ(τ)` (m_c).
    pub lambda: Vec<S>,
    /// `(A_cᵀ λ − M q̈ − h)` on the unactuated coordinates (n − p): zero, to rounding, when
    /// the contacts can hold the motion.
    pub unactuated_residual: Vec<S>,
    /// The pivots `D` of `G = L D Lᵀ` (m_c).
    pub force_pivots: Vec<S>,
    /// `trace G`.
    pub force_trace: S,
    /// The pivots `D` of `H = L D Lᵀ` (n − p).
    pub wrench_pivots: Vec<S>,
    /// `trace H`.
    pub wrench_trace: S,
}

/// What [`determined_law`] computes: its two stages.
#[derive(Clone, Debug)]
pub struct DeterminedLaw<S> {
    /// `τ`, `λ` and the pivots of the second stage.
    pub forces: DeterminedForces<S>,
    /// `q̈` and the pivots of the first stage.
    pub motion: DeterminedMotion<S>,
}

impl<S: Scalar> DeterminedMotion<S> {
    /// Every part, in the order of [`determined_motion_part_lengths`].
    pub fn parts(&self) -> [&[S]; 3] {
        [&self.qdd, &self.rows_pivots, &self.rows_diagonal]
    }

    /// Every part, concatenated ([`determined_motion_len`] scalars).
    pub fn to_vec(&self) -> Vec<S> {
        self.parts().concat()
    }
}

impl<S: Scalar> DeterminedForces<S> {
    /// Every part, in the order of [`determined_forces_part_lengths`].
    pub fn parts(&self) -> [&[S]; 7] {
        [
            &self.tau,
            &self.lambda,
            &self.unactuated_residual,
            &self.force_pivots,
            core::slice::from_ref(&self.force_trace),
            &self.wrench_pivots,
            core::slice::from_ref(&self.wrench_trace),
        ]
    }

    /// Every part, concatenated ([`determined_forces_len`] scalars).
    pub fn to_vec(&self) -> Vec<S> {
        self.parts().concat()
    }
}

impl<S: Scalar> DeterminedLaw<S> {
    /// Every part, concatenated ([`determined_law_len`] scalars; [`split_parts`] with
    /// [`determined_law_part_lengths`] takes them apart): the second stage, then the first.
    pub fn to_vec(&self) -> Vec<S> {
        [self.forces.to_vec(), self.motion.to_vec()].concat()
    }
}

/// The law when the contact and task rows fix the motion (`plan` from
/// [`LawStructure::determined_plan`]; inputs as [`regular_law`]'s), in two stages:
/// [`determined_motion`] gives `q̈` from the rows alone, then [`determined_forces`] gives
/// the least torque and its forces from `f = M q̈ + h` ([`tree_product`]). A step that
/// has the robot's inverse dynamics can take `f` from it instead (RNEA at `q̈`), with no
/// `M` at all.
///
/// It is the same torque as [`regular_law`]: the exact tracking torques are those of the
/// one `q̈` the rows allow, and `λ` is the unique force of each. It has a fraction of the
/// regular form's operations: no `M⁻¹`, and on a legged robot `G` splits into one block
/// per foot. *Regular* here means `SᵀS`, `G` and `H` of full rank; their pivots are
/// outputs.
#[allow(clippy::too_many_arguments)]
pub fn determined_law<S: Scalar>(
    structure: &LawStructure,
    plan: &DeterminedPlan,
    m: &[S],
    h: &[S],
    a_c: &[S],
    b_c: &[S],
    a_t: &[S],
    b_t: &[S],
) -> DeterminedLaw<S> {
    let motion = determined_motion(structure, a_c, b_c, a_t, b_t);
    let mut f = vec![S::zero(); structure.n];
    tree_product(&structure.mass_support(), m, h, &motion.qdd, &mut f);
    DeterminedLaw {
        forces: determined_forces(structure, plan, &f, a_c),
        motion,
    }
}

/// `f = M x + h` reading `M` (n×n column-major) only where `mass_support` is true (the
/// entries along the velocity tree, [`LawStructure::mass_support`]).
pub fn tree_product<S: Scalar>(mass_support: &[bool], m: &[S], h: &[S], x: &[S], f: &mut [S]) {
    let n = h.len();
    for i in 0..n {
        f[i] = (0..n)
            .filter(|&k| mass_support[i + n * k])
            .fold(h[i], |acc, k| acc + m[i + n * k] * x[k]);
    }
}

/// The first stage of [`determined_law`]: `S q̈ = [b_c; b_t]` with `S = [A_c; A_t]`, by
/// `SᵀS = L D Lᵀ` without pivoting, eliminating the last coordinate first — the leaves of
/// the velocity tree, whose rows (a foot's) touch only their branch, so the factor fills
/// only the root's block.
pub fn determined_motion<S: Scalar>(
    structure: &LawStructure,
    a_c: &[S],
    b_c: &[S],
    a_t: &[S],
    b_t: &[S],
) -> DeterminedMotion<S> {
    let s = structure;
    let (n, mc, mt) = (s.n, s.mc, s.mt);
    // S's columns (structural zeros as zeros) in the elimination order, and [b_c; b_t].
    let entry = |row: usize, k: usize| match (s.stacked_support(row, k), row < mc) {
        (false, _) => S::zero(),
        (true, true) => a_c[row + mc * k],
        (true, false) => a_t[row - mc + mt * k],
    };
    let columns: Vec<Vec<S>> = (0..n)
        .rev()
        .map(|k| (0..n).map(|row| entry(row, k)).collect())
        .collect();
    let rhs: Vec<S> = b_c.iter().chain(b_t).copied().collect();
    let (normal, rows_diagonal, rows_pivots) =
        factored_symmetric(n, |a, b| dot(&columns[a], &columns[b]));
    let mut x: Vec<S> = columns.iter().map(|col| dot(col, &rhs)).collect();
    ldl_solve(&normal, &rows_pivots, n, &mut x);
    DeterminedMotion {
        qdd: (0..n).map(|k| x[n - 1 - k]).collect(),
        rows_pivots,
        rows_diagonal,
    }
}

/// `Σ aᵢ bᵢ`.
fn dot<S: Scalar>(a: &[S], b: &[S]) -> S {
    a.iter().zip(b).fold(S::zero(), |acc, (&x, &y)| acc + x * y)
}

/// The second stage of [`determined_law`], from `f = M q̈ + h` (n) and `A_c`: with `B` a
/// selection the dynamics split into the actuated rows `τ = f_a − P λ` (`P`: those rows of
/// `A_cᵀ`) and the unactuated ones `Q λ = f_u`, so the least torque is
///
/// ```text
/// min ‖f_a − P λ‖²  s.t.  Q λ = f_u:   G = PᵀP,  H = Q G⁻¹ Qᵀ,  ν = H⁻¹ (Q G⁻¹ Pᵀ f_a − f_u),
/// λ = G⁻¹ (Pᵀ f_a − Qᵀ ν),   τ = f_a − P λ
/// ```
pub fn determined_forces<S: Scalar>(
    structure: &LawStructure,
    plan: &DeterminedPlan,
    f: &[S],
    a_c: &[S],
) -> DeterminedForces<S> {
    let s = structure;
    let mc = s.mc;
    // P (p×m_c) and Q ((n−p)×m_c), row by row: rows of A_cᵀ.
    let force_row = |k: usize| -> Vec<S> {
        (0..mc)
            .map(|i| match s.contact_support[i + mc * k] {
                true => a_c[i + mc * k],
                false => S::zero(),
            })
            .collect()
    };
    let pr: Vec<Vec<S>> = plan.actuated.iter().map(|&k| force_row(k)).collect();
    let qr: Vec<Vec<S>> = plan.unactuated.iter().map(|&k| force_row(k)).collect();
    let nu_len = qr.len();
    let (g, force_diagonal, force_pivots) = factored_symmetric(mc, |i, l| {
        pr.iter().fold(S::zero(), |acc, row| acc + row[i] * row[l])
    });
    let force_trace = sum_of(&force_diagonal);
    // Z = G⁻¹ Qᵀ (a column per unactuated coordinate), y = G⁻¹ Pᵀ f_a.
    let z: Vec<Vec<S>> = qr
        .iter()
        .map(|row| {
            let mut col = row.clone();
            ldl_solve(&g, &force_pivots, mc, &mut col);
            col
        })
        .collect();
    let mut y: Vec<S> = (0..mc)
        .map(|i| {
            pr.iter()
                .zip(&plan.actuated)
                .fold(S::zero(), |acc, (row, &k)| acc + row[i] * f[k])
        })
        .collect();
    ldl_solve(&g, &force_pivots, mc, &mut y);
    let (hm, wrench_diagonal, wrench_pivots) =
        factored_symmetric(nu_len, |u, v| dot(&qr[u], &z[v]));
    let wrench_trace = sum_of(&wrench_diagonal);
    let mut nu: Vec<S> = (0..nu_len)
        .map(|u| dot(&qr[u], &y) - f[plan.unactuated[u]])
        .collect();
    ldl_solve(&hm, &wrench_pivots, nu_len, &mut nu);
    let lambda: Vec<S> = (0..mc)
        .map(|i| (0..nu_len).fold(y[i], |acc, u| acc - z[u][i] * nu[u]))
        .collect();
    let tau: Vec<S> = pr
        .iter()
        .zip(&plan.actuated)
        .map(|(row, &k)| f[k] - dot(row, &lambda))
        .collect();
    let unactuated_residual = qr
        .iter()
        .zip(&plan.unactuated)
        .map(|(row, &k)| dot(row, &lambda) - f[k])
        .collect();
    DeterminedForces {
        tau,
        lambda,
        unactuated_residual,
        force_pivots,
        force_trace,
        wrench_pivots,
        wrench_trace,
    }
}

/// The signature of [`UnderactuatedLawKernel::evaluate`]: `(M, h, A_c, b_c, A_t, b_t, out)`.
pub type UnderactuatedLawFn =
    fn(&[f64], &[f64], &[f64], &[f64], &[f64], &[f64], &mut [f64]) -> Result<(), DynamicsError>;

/// The signature of [`DeterminedStages::motion`]: `(A_c, b_c, A_t, b_t, out)`.
pub type DeterminedMotionFn =
    fn(&[f64], &[f64], &[f64], &[f64], &mut [f64]) -> Result<(), DynamicsError>;

/// The signature of [`DeterminedStages::forces`]: `(f, A_c, out)`.
pub type DeterminedForcesFn = fn(&[f64], &[f64], &mut [f64]) -> Result<(), DynamicsError>;

/// The two stages of a generated determined form, behind checked slices, for a step that
/// takes `f = M q̈ + h` from the robot's inverse dynamics at the first stage's `q̈`.
#[derive(Clone, Copy, Debug)]
pub struct DeterminedStages {
    /// [`determined_motion`]: checks every length, then writes the
    /// [`DeterminedMotion::to_vec`] layout into `out`.
    pub motion: DeterminedMotionFn,
    /// [`determined_forces`]: checks every length, then writes the
    /// [`DeterminedForces::to_vec`] layout into `out`.
    pub forces: DeterminedForcesFn,
}

/// A robot's [`regular_law`] or [`determined_law`] (its [`LawForm`]) for one contact and
/// task structure, generated as straight-line code (the Builder's `underactuated_law`; a
/// generated robot's `UNDERACTUATED_LAWS`). `gendyn_control`'s
/// `UnderactuatedLaw::with_kernel` runs it in place of its own factorisations when its
/// pivots are well above the rank tolerance.
#[derive(Clone, Copy, Debug)]
pub struct UnderactuatedLawKernel {
    /// The contact links, `rows_per_contact` rows each, in row order.
    pub contact_links: &'static [&'static str],
    /// Contact rows per link (3: point, 6: flat).
    pub rows_per_contact: usize,
    /// The links the task rows are on (empty: every coordinate).
    pub task_links: &'static [&'static str],
    /// Velocities, actuators, contact rows, task rows.
    pub sizes: (usize, usize, usize, usize),
    /// `B` (n×p column-major) the law was generated with.
    pub actuation: &'static [f64],
    /// Where `M`, `A_c` and `A_t` can be non-zero (column-major, as the inputs).
    pub mass_support: &'static [bool],
    /// See [`Self::mass_support`].
    pub contact_support: &'static [bool],
    /// See [`Self::mass_support`].
    pub task_support: &'static [bool],
    /// `(M, h, A_c, b_c, A_t, b_t, out)`: checks every length, then writes the
    /// [`RegularLaw::to_vec`] or [`DeterminedLaw::to_vec`] layout (by [`Self::form`]) into
    /// `out`. Entries outside the supports are not read.
    pub evaluate: UnderactuatedLawFn,
    /// The determined form's two stages (`None`: the regular form).
    pub stages: Option<DeterminedStages>,
}

/// Where a kernel's `M`, `A_c` and `A_t` must be zero (outside its supports), as runs of
/// consecutive entries — the check a control step makes before every call, built once
/// ([`ZeroRuns::of`]) so that each call compares a few contiguous blocks with zero.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ZeroRuns {
    lengths: [usize; 3],
    runs: [Vec<core::ops::Range<usize>>; 3],
}

impl ZeroRuns {
    /// The runs outside `kernel`'s supports of `M`, `A_c` and `A_t`.
    pub fn of(kernel: &UnderactuatedLawKernel) -> Self {
        let supports = [
            kernel.mass_support,
            kernel.contact_support,
            kernel.task_support,
        ];
        let runs = supports.map(|support| {
            let mut runs: Vec<core::ops::Range<usize>> = Vec::new();
            for (i, _) in support.iter().enumerate().filter(|(_, s)| !**s) {
                match runs.last_mut() {
                    Some(run) if run.end == i => run.end += 1,
                    _ => runs.push(i..i + 1),
                }
            }
            runs
        });
        ZeroRuns {
            lengths: supports.map(<[bool]>::len),
            runs,
        }
    }

    /// Whether `M`, `A_c` and `A_t` have these lengths and are zero on these runs, and `B`
    /// is `kernel`'s actuation matrix — whether `kernel` (the one these runs are of)
    /// computes the law of these inputs.
    pub fn fit(
        &self,
        kernel: &UnderactuatedLawKernel,
        m: &[f64],
        actuation: &[f64],
        a_c: &[f64],
        a_t: &[f64],
    ) -> bool {
        self.zero_on(0, m) && self.fit_rows(kernel, actuation, a_c, a_t)
    }

    /// [`Self::fit`] without `M`: for a step that never forms it.
    pub fn fit_rows(
        &self,
        kernel: &UnderactuatedLawKernel,
        actuation: &[f64],
        a_c: &[f64],
        a_t: &[f64],
    ) -> bool {
        // Branch-free folds (vectorised), not `==` on slices (a branch per entry).
        let same_actuation = actuation.len() == kernel.actuation.len()
            && actuation
                .iter()
                .zip(kernel.actuation)
                .fold(true, |all, (a, b)| all & (a == b));
        same_actuation && self.zero_on(1, a_c) && self.zero_on(2, a_t)
    }

    /// Whether input `k` (`M`, `A_c`, `A_t`) has its length and is zero on its runs.
    fn zero_on(&self, k: usize, x: &[f64]) -> bool {
        x.len() == self.lengths[k]
            && self.runs[k]
                .iter()
                .all(|run| x[run.clone()].iter().fold(true, |all, v| all & (*v == 0.0)))
    }
}

impl UnderactuatedLawKernel {
    /// Which law the kernel computes, and so its output layout.
    pub fn form(&self) -> LawForm {
        match self.stages {
            Some(_) => LawForm::Determined,
            None => LawForm::Regular,
        }
    }

    /// The lengths of the output's parts ([`regular_law_part_lengths`] or
    /// [`determined_law_part_lengths`]).
    pub fn part_lengths(&self) -> [usize; 10] {
        let (n, p, mc, mt) = self.sizes;
        match self.form() {
            LawForm::Regular => regular_law_part_lengths(n, p, mc, mt),
            LawForm::Determined => determined_law_part_lengths(n, p, mc),
        }
    }

    /// Scalars of the output.
    pub fn output_len(&self) -> usize {
        sum(&self.part_lengths())
    }

    /// The parts of an output of [`Self::evaluate`], in the order of
    /// [`Self::part_lengths`].
    pub fn parts<'a>(&self, out: &'a [f64]) -> [&'a [f64]; 10] {
        split_parts(out, self.part_lengths())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4-coordinate chain, the first unactuated: 2 contact and 2 task rows on every
    /// coordinate, so the rows fix `q̈`; `B` selects coordinates 1, 2, 3.
    fn chain_structure() -> LawStructure {
        let (n, p, mc, mt) = (4, 3, 2, 2);
        let mut actuation = vec![0.0; n * p];
        for j in 0..p {
            actuation[j + 1 + n * j] = 1.0;
        }
        LawStructure {
            n,
            p,
            mc,
            mt,
            velocity_parents: vec![None, Some(0), Some(1), Some(2)],
            actuation,
            contact_support: vec![true; mc * n],
            task_support: vec![true; mt * n],
        }
    }

    #[test]
    fn the_determined_form_applies_where_the_rows_fix_the_motion_and_is_the_regular_law() {
        let s = chain_structure();
        let plan = s.determined_plan().expect("4 rows on 4 coordinates");
        assert_eq!(
            (plan.actuated(), plan.unactuated()),
            (&[1, 2, 3][..], &[0][..])
        );
        for seed in 0..20 {
            let mut rng = crate::random::SplitMix64::new(seed);
            // M = J Jᵀ + I (dense: every coordinate of a chain is related).
            let j = rng.vector(16, 1.0);
            let mut m = vec![0.0; 16];
            for a in 0..4 {
                for b in 0..4 {
                    m[a + 4 * b] = (0..4).map(|k| j[a + 4 * k] * j[b + 4 * k]).sum::<f64>()
                        + if a == b { 1.0 } else { 0.0 };
                }
            }
            let (h, a_c, b_c) = (rng.vector(4, 1.0), rng.vector(8, 1.0), rng.vector(2, 1.0));
            let (a_t, b_t) = (rng.vector(8, 1.0), rng.vector(2, 1.0));
            let regular = regular_law(&s, &m, &h, &a_c, &b_c, &a_t, &b_t);
            let determined = determined_law(&s, &plan, &m, &h, &a_c, &b_c, &a_t, &b_t);
            let scale = 1.0 + regular.tau.iter().fold(0.0f64, |a, t| a.max(t.abs()));
            for (what, ours, theirs) in [
                ("τ", &determined.forces.tau, &regular.tau),
                ("λ", &determined.forces.lambda, &regular.lambda),
                ("q̈", &determined.motion.qdd, &regular.qdd),
            ] {
                for (a, b) in ours.iter().zip(theirs) {
                    assert!(
                        (a - b).abs() < 1e-8 * scale,
                        "seed {seed} {what}: {a} vs {b}"
                    );
                }
            }
            // The dynamics hold on every row: M q̈ + h = B τ + A_cᵀ λ.
            for k in 0..4 {
                let lhs = (0..4)
                    .map(|c| m[k + 4 * c] * determined.motion.qdd[c])
                    .sum::<f64>()
                    + h[k];
                let force = (0..2)
                    .map(|i| a_c[i + 2 * k] * determined.forces.lambda[i])
                    .sum::<f64>();
                let actuated = if k == 0 {
                    0.0
                } else {
                    determined.forces.tau[k - 1]
                };
                assert!(
                    (lhs - actuated - force).abs() < 1e-8 * scale,
                    "seed {seed} row {k}"
                );
            }
        }
        // Where it does not apply: rows that leave motion free, B not a selection, a
        // coordinate no row moves (structurally singular S).
        let mut fewer = chain_structure();
        fewer.mt = 1;
        fewer.task_support.truncate(4);
        assert!(fewer.determined_plan().is_none());
        let mut geared = chain_structure();
        geared.actuation[1] = 2.0;
        assert!(geared.determined_plan().is_none());
        let mut shared = chain_structure();
        shared.actuation[2] = 1.0;
        assert!(shared.determined_plan().is_none());
        let mut singular = chain_structure();
        for i in 0..2 {
            singular.contact_support[i + 2 * 3] = false;
            singular.task_support[i + 2 * 3] = false;
        }
        assert!(singular.determined_plan().is_none());
    }

    #[test]
    fn the_output_splits_back_into_its_parts() {
        // Distinct values in every part, so a part read at the wrong offset shows.
        let (n, p, mc, mt) = (5, 3, 4, 2);
        let mut next = 0.0;
        let mut part = |len: usize| -> Vec<f64> {
            (0..len)
                .map(|_| {
                    next += 1.0;
                    next
                })
                .collect()
        };
        let law = RegularLaw {
            tau: part(p),
            lambda: part(mc),
            qdd: part(n),
            lambda0: part(mc),
            e: part(mt * p),
            r: part(mt),
            contact_pivots: part(mc),
            contact_trace: part(1)[0],
            task_pivots: part(mt),
            task_trace: part(1)[0],
        };
        let out = law.to_vec();
        assert_eq!(out.len(), regular_law_len(n, p, mc, mt));
        assert_eq!(
            split_parts(&out, regular_law_part_lengths(n, p, mc, mt)),
            law.parts()
        );
    }
}
