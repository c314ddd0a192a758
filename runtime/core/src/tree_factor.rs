//! `M = U Uᵀ` along the tree of a robot's velocity coordinates, over any [`Scalar`]: the
//! numeric factor of the underactuated tracking law, and the symbolic one the code
//! generator runs to emit `M⁻¹` products (the ABA derivatives).
//!
//! Matrices are column-major `m[i + n·j]`; the solves act on blocks stored row by row
//! (`x[k·c + j]`, `c` columns), so every update is a contiguous row operation across the
//! block's columns.

use crate::scalar::Scalar;

/// Why [`TreeFactor::factor`] failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TreeFactorError {
    /// The pivot of this column is not positive and finite (not positive definite, or NaN).
    NotPositiveDefinite(usize),
    /// The entry `(row, column)` is non-zero although neither coordinate is an ancestor of
    /// the other in the tree.
    OutsideTree(usize, usize),
}

/// `M = Ū D Ūᵀ` with `Ū` unit upper triangular and `D` diagonal, factored from the last
/// coordinate to the first along a tree of the coordinates — Featherstone's `LᵀDL`
/// factorisation (Rigid Body Dynamics Algorithms, §6.5), square-root free. `U = Ū D^½`
/// gives `M = U Uᵀ` for the solves with `U` the tracking law uses. When `M` is zero outside
/// the pairs of a coordinate and its ancestors (a rigid-body tree's inertia matrix, parents
/// numbered before children) the factor has no fill-in: `Ū_ik ≠ 0` only for `i` an
/// ancestor of `k`, and every solve runs along the ancestors only. A chain
/// (`parent(k) = k − 1`) is the dense case.
#[derive(Clone, Debug)]
pub struct TreeFactor<S = f64> {
    n: usize,
    /// `ancestors[start[k]..start[k + 1]]`: the strict ancestors of `k`, nearest first.
    ancestors: Vec<usize>,
    start: Vec<usize>,
    /// `related[i + n·j]`: `i` and `j` are equal or one is an ancestor of the other.
    related: Vec<bool>,
    /// Every pair is related (a chain): no pattern check.
    dense: bool,
    /// `Ū_ik` (i a strict ancestor of k) at `l[k + n·i]`.
    l: Vec<S>,
    /// `1 / D_k`.
    inv_d: Vec<S>,
    /// `D_k^½` and `D_k^−½`.
    sqrt_d: Vec<S>,
    inv_sqrt_d: Vec<S>,
}

impl<S: Scalar> TreeFactor<S> {
    /// For the tree `parents` (`parents[k]`: the coordinate `k` hangs from, `None` at a
    /// root). Errs with the first `k` whose parent is not numbered before it.
    pub fn new(parents: &[Option<usize>]) -> Result<Self, usize> {
        let n = parents.len();
        let (mut ancestors, mut start) = (Vec::new(), vec![0]);
        let mut related = vec![false; n * n];
        for k in 0..n {
            related[k + n * k] = true;
            let mut a = parents[k];
            while let Some(i) = a {
                if i >= k {
                    return Err(k);
                }
                ancestors.push(i);
                related[k + n * i] = true;
                related[i + n * k] = true;
                a = parents[i];
            }
            start.push(ancestors.len());
        }
        Ok(TreeFactor {
            n,
            dense: related.iter().all(|r| *r),
            ancestors,
            start,
            related,
            l: vec![S::zero(); n * n],
            inv_d: vec![S::zero(); n],
            sqrt_d: vec![S::zero(); n],
            inv_sqrt_d: vec![S::zero(); n],
        })
    }

    /// The chain `0 ← 1 ← … ← n−1`: a dense factorisation.
    pub fn chain(n: usize) -> Self {
        let parents: Vec<Option<usize>> = (0..n).map(|k| k.checked_sub(1)).collect();
        TreeFactor::new(&parents).expect("a chain numbers parents first")
    }

    /// Number of coordinates.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Whether `i` and `j` are equal or one is an ancestor of the other (the entries of
    /// `M` the factorisation reads).
    pub fn related(&self, i: usize, j: usize) -> bool {
        self.related[i + self.n * j]
    }

    #[inline(always)]
    fn ancestors_of(&self, k: usize) -> &[usize] {
        &self.ancestors[self.start[k]..self.start[k + 1]]
    }

    /// The factorisation of the symmetric n×n column-major `m` (its lower triangle along
    /// the tree is read), `pivot(d, k)` told each pivot `D_k` before it is used (it stops
    /// the factorisation by returning an error).
    #[inline(always)]
    fn factor_with<E>(
        &mut self,
        m: &[S],
        mut pivot: impl FnMut(S, usize) -> Result<(), E>,
    ) -> Result<(), E> {
        let n = self.n;
        let l = &mut self.l;
        l.copy_from_slice(&m[..n * n]);
        for k in (0..n).rev() {
            let d = l[k + n * k];
            pivot(d, k)?;
            let r = S::one() / d;
            self.inv_d[k] = r;
            let anc = &self.ancestors[self.start[k]..self.start[k + 1]];
            // M_ij −= M_ik M_jk / D_k over the ancestors (M_ik still unscaled), then
            // Ū_ik = M_ik / D_k.
            for (a, &i) in anc.iter().enumerate() {
                let mki = l[k + n * i];
                let uki = mki * r;
                l[i + n * i] -= uki * mki;
                for &j in &anc[a + 1..] {
                    let mkj = l[k + n * j];
                    l[i + n * j] -= uki * mkj;
                }
            }
            for &i in anc {
                l[k + n * i] *= r;
            }
        }
        for k in 0..n {
            let s = l[k + n * k].sqrt();
            self.sqrt_d[k] = s;
            self.inv_sqrt_d[k] = S::one() / s;
        }
        Ok(())
    }

    /// Factor `m` without checking it (a symbolic matrix, whose pattern comes from the
    /// tree by construction and whose pivots cannot be compared).
    pub fn factor_unchecked(&mut self, m: &[S]) {
        let unchecked: Result<(), core::convert::Infallible> = self.factor_with(m, |_, _| Ok(()));
        let Ok(()) = unchecked;
    }

    /// `x := Ū⁻¹ x` for the n×c block `x` stored row by row.
    #[inline(always)]
    fn solve_unit_upper(&self, x: &mut [S], c: usize) {
        for k in (0..self.n).rev() {
            let (head, tail) = x.split_at_mut(k * c);
            let row = &tail[..c];
            for &i in self.ancestors_of(k) {
                let s = -self.l[k + self.n * i];
                for (y, &v) in head[i * c..(i + 1) * c].iter_mut().zip(row) {
                    *y += s * v;
                }
            }
        }
    }

    /// `x := Ū⁻ᵀ x` for the n×c block `x` stored row by row.
    #[inline(always)]
    fn solve_unit_upper_transpose(&self, x: &mut [S], c: usize) {
        for k in 0..self.n {
            let (head, tail) = x.split_at_mut(k * c);
            let row = &mut tail[..c];
            for &i in self.ancestors_of(k) {
                let s = -self.l[k + self.n * i];
                for (y, &v) in row.iter_mut().zip(&head[i * c..(i + 1) * c]) {
                    *y += s * v;
                }
            }
        }
    }

    /// Row `k` of the n×c block `x` times `scale[k]`.
    #[inline(always)]
    fn scale_rows(x: &mut [S], c: usize, scale: &[S]) {
        for (row, &s) in x.chunks_exact_mut(c.max(1)).zip(scale) {
            row.iter_mut().for_each(|v| *v *= s);
        }
    }

    /// `x := U⁻¹ x = D^−½ Ū⁻¹ x` for the n×c block `x` stored row by row.
    #[inline(always)]
    pub fn solve_upper(&self, x: &mut [S], c: usize) {
        self.solve_unit_upper(x, c);
        Self::scale_rows(x, c, &self.inv_sqrt_d);
    }

    /// `x := U⁻ᵀ x = Ū⁻ᵀ D^−½ x` for the n×c block `x` stored row by row.
    #[inline(always)]
    pub fn solve_upper_transpose(&self, x: &mut [S], c: usize) {
        Self::scale_rows(x, c, &self.inv_sqrt_d);
        self.solve_unit_upper_transpose(x, c);
    }

    /// `x := M⁻¹ x = Ū⁻ᵀ D⁻¹ Ū⁻¹ x` for the n×c block `x` stored row by row (no square
    /// roots).
    #[inline(always)]
    pub fn solve(&self, x: &mut [S], c: usize) {
        self.solve_unit_upper(x, c);
        Self::scale_rows(x, c, &self.inv_d);
        self.solve_unit_upper_transpose(x, c);
    }

    /// `y = Uᵀ x = D^½ Ūᵀ x` (vectors of n).
    #[inline(always)]
    pub fn upper_transpose_times(&self, x: &[S], y: &mut [S]) {
        for k in 0..self.n {
            let mut s = x[k];
            for &i in self.ancestors_of(k) {
                s += self.l[k + self.n * i] * x[i];
            }
            y[k] = self.sqrt_d[k] * s;
        }
    }
}

impl TreeFactor<f64> {
    /// Factor the symmetric n×n column-major `m` (its lower triangle is read). Errs on a
    /// non-zero entry outside the tree or a pivot that is not positive and finite.
    #[inline(always)]
    pub fn factor(&mut self, m: &[f64]) -> Result<(), TreeFactorError> {
        let n = self.n;
        if !self.dense {
            for j in 0..n {
                for i in j + 1..n {
                    if m[i + n * j] != 0.0 && !self.related[i + n * j] {
                        return Err(TreeFactorError::OutsideTree(i, j));
                    }
                }
            }
        }
        self.factor_with(m, |d, k| {
            if d > 0.0 && d.is_finite() {
                Ok(())
            } else {
                Err(TreeFactorError::NotPositiveDefinite(k))
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tree-patterned SPD matrix: `Σ_k d_k e_k e_kᵀ + ` couplings only between a
    /// coordinate and its ancestors (a product `Lᵀ L` with `L` on the tree).
    fn tree_matrix(parents: &[Option<usize>]) -> Vec<f64> {
        let n = parents.len();
        let mut l = vec![0.0; n * n];
        for k in 0..n {
            l[k + n * k] = 1.0 + 0.3 * k as f64;
            let mut a = parents[k];
            while let Some(i) = a {
                l[k + n * i] = 0.1 * (k as f64 - 1.7 * i as f64).sin();
                a = parents[i];
            }
        }
        let mut m = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                m[i + n * j] = (0..n).map(|k| l[k + n * i] * l[k + n * j]).sum();
            }
        }
        m
    }

    #[test]
    fn the_tree_factor_reproduces_m_and_solves_with_it() {
        // A floating base (a chain of 6) with two legs of 3, and the dense chain.
        let mut parents: Vec<Option<usize>> = (0..6).map(|k: usize| k.checked_sub(1)).collect();
        parents.extend([Some(5), Some(6), Some(7), Some(5), Some(9), Some(10)]);
        let n = parents.len();
        let m = tree_matrix(&parents);
        for mut f in [
            TreeFactor::<f64>::new(&parents).unwrap(),
            TreeFactor::chain(n),
        ] {
            f.factor(&m).unwrap();
            // U Uᵀ = M, U = Ū D^½.
            let u = |i: usize, k: usize| {
                let unit = if i == k {
                    1.0
                } else if i < k && f.related[k + n * i] {
                    f.l[k + n * i]
                } else {
                    0.0
                };
                unit * f.sqrt_d[k]
            };
            for i in 0..n {
                for j in 0..n {
                    let r: f64 = (0..n).map(|k| u(i, k) * u(j, k)).sum();
                    assert!((r - m[i + n * j]).abs() < 1e-12, "({i}, {j})");
                }
            }
            // U Uᵀ y = b through both solves, on a 2-column block.
            let b: Vec<f64> = (0..2 * n).map(|k| (k as f64 * 0.7).cos()).collect();
            let mut y = b.clone();
            f.solve_upper(&mut y, 2);
            f.solve_upper_transpose(&mut y, 2);
            let mut z = b.clone();
            f.solve(&mut z, 2);
            for c in 0..2 {
                for i in 0..n {
                    for y in [&y, &z] {
                        let r: f64 = (0..n).map(|j| m[i + n * j] * y[j * 2 + c]).sum();
                        assert!((r - b[i * 2 + c]).abs() < 1e-12);
                    }
                }
            }
            // ‖Uᵀ x‖² = xᵀ M x.
            let x: Vec<f64> = (0..n).map(|k| 1.0 - 0.2 * k as f64).collect();
            let mut ux = vec![0.0; n];
            f.upper_transpose_times(&x, &mut ux);
            let xmx: f64 = (0..n)
                .map(|i| (0..n).map(|j| x[i] * m[i + n * j] * x[j]).sum::<f64>())
                .sum();
            assert!((ux.iter().map(|v| v * v).sum::<f64>() - xmx).abs() < 1e-12);
        }
        // An entry outside the tree, a non-positive pivot, a parent after its child.
        let mut bad = m.clone();
        bad[7 + n * 10] = 1e-3;
        bad[10 + n * 7] = 1e-3;
        let mut f = TreeFactor::new(&parents).unwrap();
        assert_eq!(f.factor(&bad), Err(TreeFactorError::OutsideTree(10, 7)));
        let mut bad = m.clone();
        bad[4 + n * 4] = -1.0;
        assert!(matches!(
            f.factor(&bad),
            Err(TreeFactorError::NotPositiveDefinite(_))
        ));
        assert_eq!(
            TreeFactor::<f64>::new(&[None, Some(2), Some(0)]).err(),
            Some(1)
        );
    }
}
