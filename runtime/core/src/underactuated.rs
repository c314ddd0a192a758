//! The regular case of the underactuated exact-tracking law, written once over a
//! [`Scalar`]: the code generator runs it symbolically to emit a robot's law for one
//! contact and task structure as straight-line code ([`UnderactuatedLawKernel`]), and the
//! tests run it numerically.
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
    let lengths = regular_law_part_lengths(n, p, mc, mt);
    let (mut total, mut k) = (0, 0);
    while k < lengths.len() {
        total += lengths[k];
        k += 1;
    }
    total
}

/// The parts of a [`RegularLaw::to_vec`] output (`out`, of [`regular_law_len`] scalars),
/// in [`RegularLaw::parts`] order.
pub fn split_regular_law<T>(out: &[T], n: usize, p: usize, mc: usize, mt: usize) -> [&[T]; 10] {
    let mut rest = out;
    regular_law_part_lengths(n, p, mc, mt).map(|len| {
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

    /// Every part, concatenated ([`regular_law_len`] scalars; [`split_regular_law`] takes
    /// them apart).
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
    let mut g_c = vec![S::zero(); mc * mc];
    for j in 0..mc {
        for i in j..mc {
            let g = column_dot(i, j);
            g_c[i + mc * j] = g;
            g_c[j + mc * i] = g;
        }
    }
    let contact_trace = (0..mc).fold(S::zero(), |acc, i| acc + g_c[i + mc * i]);
    let contact_pivots = ldl(&mut g_c, mc);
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
    let mut g_t = vec![S::zero(); mt * mt];
    for a in 0..mt {
        for b in a..mt {
            let g = (0..p).fold(S::zero(), |acc, j| acc + e[a + mt * j] * e[b + mt * j]);
            g_t[a + mt * b] = g;
            g_t[b + mt * a] = g;
        }
    }
    let task_trace = (0..mt).fold(S::zero(), |acc, i| acc + g_t[i + mt * i]);
    let task_pivots = ldl(&mut g_t, mt);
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

/// The signature of [`UnderactuatedLawKernel::evaluate`]: `(M, h, A_c, b_c, A_t, b_t, out)`.
pub type UnderactuatedLawFn =
    fn(&[f64], &[f64], &[f64], &[f64], &[f64], &[f64], &mut [f64]) -> Result<(), DynamicsError>;

/// A robot's [`regular_law`] for one contact and task structure, generated as
/// straight-line code (the Builder's `underactuated_law`; a generated robot's
/// `UNDERACTUATED_LAWS`). `gendyn_control`'s `UnderactuatedLaw::with_kernel` runs it in
/// place of its own factorisations when its pivots are well above the rank tolerance.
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
    /// [`RegularLaw::to_vec`] layout into `out`. Entries outside the supports are not read.
    pub evaluate: UnderactuatedLawFn,
}

impl UnderactuatedLawKernel {
    /// Whether `M`, `A_c` and `A_t` are zero outside this kernel's supports and `B` is its
    /// actuation matrix — whether the kernel computes the law of these inputs.
    pub fn fits(&self, m: &[f64], actuation: &[f64], a_c: &[f64], a_t: &[f64]) -> bool {
        // Branch-free over the entries (the compiler vectorises the fold).
        let outside_zero = |x: &[f64], support: &[bool]| {
            x.len() == support.len()
                && x.iter()
                    .zip(support)
                    .fold(true, |all, (v, s)| all & (*s | (*v == 0.0)))
        };
        actuation == self.actuation
            && outside_zero(m, self.mass_support)
            && outside_zero(a_c, self.contact_support)
            && outside_zero(a_t, self.task_support)
    }

    /// Scalars of the output.
    pub fn output_len(&self) -> usize {
        let (n, p, mc, mt) = self.sizes;
        regular_law_len(n, p, mc, mt)
    }

    /// The parts of an output of [`Self::evaluate`] (see [`split_regular_law`]).
    pub fn parts<'a>(&self, out: &'a [f64]) -> [&'a [f64]; 10] {
        let (n, p, mc, mt) = self.sizes;
        split_regular_law(out, n, p, mc, mt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        assert_eq!(split_regular_law(&out, n, p, mc, mt), law.parts());
    }
}
