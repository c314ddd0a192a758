//! Small dense linear algebra on column-major `f64` slices, allocation-free, for the
//! real-time paths (the tracking law): Cholesky, triangular solves, and the symmetric
//! eigendecomposition (cyclic Jacobi) used as the rank-revealing fallback.
//!
//! Matrices are `a[i + n·j]`. Sizes are small (n ≤ ~30); the routines are written for
//! clarity and predictable cost, not blocking. Public linear algebra stays nalgebra.

// Index loops over small matrices read as the formulas do.
#![allow(clippy::needless_range_loop)]

/// In-place Cholesky `A = L Lᵀ` of a symmetric n×n matrix (only the lower triangle is
/// read; `L` overwrites it, the strict upper triangle is zeroed) and the reciprocals of its
/// diagonal in `inv_diag` (the solves multiply by them: a division's latency dominates
/// small triangular solves). Errs with the column whose pivot is not positive and finite
/// (`A` not positive definite, or NaN).
#[inline(always)]
pub fn cholesky(a: &mut [f64], n: usize, inv_diag: &mut [f64]) -> Result<(), usize> {
    debug_assert!(a.len() >= n * n && inv_diag.len() >= n);
    // Right-looking, column by column: every inner loop runs down a contiguous column.
    for k in 0..n {
        let d = a[k + n * k];
        if !(d > 0.0 && d.is_finite()) {
            return Err(k);
        }
        let d = d.sqrt();
        let r = 1.0 / d;
        inv_diag[k] = r;
        let (head, tail) = a.split_at_mut(n * (k + 1));
        let col = &mut head[n * k..];
        col[k] = d;
        col[..k].iter_mut().for_each(|x| *x = 0.0);
        col[k + 1..].iter_mut().for_each(|x| *x *= r);
        for j in k + 1..n {
            let ljk = col[j];
            let target = &mut tail[n * (j - k - 1)..n * (j - k)];
            for (t, lik) in target[j..].iter_mut().zip(&col[j..]) {
                *t -= lik * ljk;
            }
        }
    }
    Ok(())
}

/// In-place `A = L D Lᵀ` of a symmetric positive-definite n×n matrix (lower triangle
/// read): `L` unit lower triangular in the strict lower triangle, `D` on the diagonal,
/// `1/D` in `inv_diag`, the strict upper triangle zeroed. No square roots: the dependency
/// chain per column is one division shorter than Cholesky's. Errs with the column whose
/// pivot is not positive and finite.
#[inline(always)]
pub fn ldlt(a: &mut [f64], n: usize, inv_diag: &mut [f64]) -> Result<(), usize> {
    debug_assert!(a.len() >= n * n && inv_diag.len() >= n);
    for k in 0..n {
        let d = a[k + n * k];
        if !(d > 0.0 && d.is_finite()) {
            return Err(k);
        }
        let r = 1.0 / d;
        inv_diag[k] = r;
        let (head, tail) = a.split_at_mut(n * (k + 1));
        let col = &mut head[n * k..];
        col[..k].iter_mut().for_each(|x| *x = 0.0);
        // col[i] = L_ik d for i > k: update the trailing block, then scale.
        for j in k + 1..n {
            let ljk = col[j] * r;
            let target = &mut tail[n * (j - k - 1)..n * (j - k)];
            for (t, cik) in target[j..].iter_mut().zip(&col[j..]) {
                *t -= cik * ljk;
            }
        }
        col[k + 1..].iter_mut().for_each(|x| *x *= r);
    }
    Ok(())
}

/// Solve `L y = x` in place for a unit lower triangular `L` (from [`ldlt`]).
#[inline(always)]
pub fn solve_unit_lower(l: &[f64], n: usize, x: &mut [f64]) {
    for k in 0..n {
        let xk = x[k];
        for (xi, lik) in x[k + 1..n].iter_mut().zip(&l[n * k + k + 1..n * (k + 1)]) {
            *xi -= lik * xk;
        }
    }
}

/// Solve `Lᵀ y = x` in place for a unit lower triangular `L`.
#[inline(always)]
pub fn solve_unit_lower_transpose(l: &[f64], n: usize, x: &mut [f64]) {
    for i in (0..n).rev() {
        let col = &l[n * i + i + 1..n * (i + 1)];
        let s: f64 = col.iter().zip(&x[i + 1..n]).map(|(a, b)| a * b).sum();
        x[i] -= s;
    }
}

/// Solve `L D Lᵀ y = x` in place (a factor from [`ldlt`]).
#[inline(always)]
pub fn ldlt_solve(l: &[f64], inv_diag: &[f64], n: usize, x: &mut [f64]) {
    solve_unit_lower(l, n, x);
    for (xi, r) in x[..n].iter_mut().zip(inv_diag) {
        *xi *= r;
    }
    solve_unit_lower_transpose(l, n, x);
}

/// `y = L x` for a unit lower triangular `L`.
#[inline(always)]
pub fn unit_lower_times(l: &[f64], n: usize, x: &[f64], y: &mut [f64]) {
    y[..n].copy_from_slice(&x[..n]);
    for k in 0..n {
        let xk = x[k];
        for (yi, lik) in y[k + 1..n].iter_mut().zip(&l[n * k + k + 1..n * (k + 1)]) {
            *yi += lik * xk;
        }
    }
}

/// Solve `L y = x` in place (`L` lower triangular n×n, `inv_diag` its diagonal's
/// reciprocals).
#[inline(always)]
pub fn solve_lower(l: &[f64], inv_diag: &[f64], n: usize, x: &mut [f64]) {
    for k in 0..n {
        let xk = x[k] * inv_diag[k];
        x[k] = xk;
        for (xi, lik) in x[k + 1..n].iter_mut().zip(&l[n * k + k + 1..n * (k + 1)]) {
            *xi -= lik * xk;
        }
    }
}

/// Solve `Lᵀ y = x` in place (`L` lower triangular n×n, `inv_diag` as above).
#[inline(always)]
pub fn solve_lower_transpose(l: &[f64], inv_diag: &[f64], n: usize, x: &mut [f64]) {
    for i in (0..n).rev() {
        let col = &l[n * i + i + 1..n * (i + 1)];
        let s: f64 = col.iter().zip(&x[i + 1..n]).map(|(a, b)| a * b).sum();
        x[i] = (x[i] - s) * inv_diag[i];
    }
}

/// Solve `L Lᵀ y = x` in place (a factor from [`cholesky`]).
#[inline(always)]
pub fn cholesky_solve(l: &[f64], inv_diag: &[f64], n: usize, x: &mut [f64]) {
    solve_lower(l, inv_diag, n, x);
    solve_lower_transpose(l, inv_diag, n, x);
}

/// `y = L x` (`L` lower triangular, n×n).
#[inline(always)]
pub fn lower_times(l: &[f64], n: usize, x: &[f64], y: &mut [f64]) {
    y[..n].iter_mut().for_each(|v| *v = 0.0);
    for k in 0..n {
        let xk = x[k];
        for (yi, lik) in y[k..n].iter_mut().zip(&l[n * k + k..n * (k + 1)]) {
            *yi += lik * xk;
        }
    }
}

/// `y = Lᵀ x` (`L` lower triangular, n×n).
#[inline(always)]
pub fn lower_transpose_times(l: &[f64], n: usize, x: &[f64], y: &mut [f64]) {
    for i in 0..n {
        y[i] = l[n * i + i..n * (i + 1)]
            .iter()
            .zip(&x[i..n])
            .map(|(a, b)| a * b)
            .sum();
    }
}

/// Dot product of two equal-length slices.
#[inline(always)]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `y += s · x`.
#[inline(always)]
pub fn axpy(s: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += s * xi;
    }
}

/// Why [`TreeFactor::factor`] failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TreeFactorError {
    /// The pivot of this column is not positive and finite (not positive definite, or NaN).
    NotPositiveDefinite(usize),
    /// The entry `(row, column)` is non-zero although neither coordinate is an ancestor of
    /// the other in the tree.
    OutsideTree(usize, usize),
}

/// `M = U Uᵀ` with `U = Lᵀ` upper triangular, factored from the last coordinate to the
/// first along a tree of the coordinates — Featherstone's `LᵀL` factorisation (Rigid Body
/// Dynamics Algorithms, §6.5). When `M` is zero outside the pairs of a coordinate and its
/// ancestors (a rigid-body tree's inertia matrix, parents numbered before children) the
/// factor has no fill-in: `L_ki ≠ 0` only for `i` an ancestor of `k`, and every solve runs
/// along the ancestors only. A chain (`parent(k) = k − 1`) is the dense case.
///
/// The solves act on blocks stored row by row (`x[k·c + j]`, `c` columns), so every
/// update is a contiguous row operation across the block's columns.
#[derive(Clone, Debug)]
pub struct TreeFactor {
    n: usize,
    /// `ancestors[start[k]..start[k + 1]]`: the strict ancestors of `k`, nearest first.
    ancestors: Vec<usize>,
    start: Vec<usize>,
    /// `related[i + n·j]`: `i` and `j` are equal or one is an ancestor of the other.
    related: Vec<bool>,
    /// Every pair is related (a chain): no pattern check.
    dense: bool,
    /// `L_ki` (i an ancestor of k or k itself) at `l[k + n·i]`.
    l: Vec<f64>,
    inv_diag: Vec<f64>,
}

impl TreeFactor {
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
            l: vec![0.0; n * n],
            inv_diag: vec![0.0; n],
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

    #[inline(always)]
    fn ancestors_of(&self, k: usize) -> &[usize] {
        &self.ancestors[self.start[k]..self.start[k + 1]]
    }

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
        let l = &mut self.l;
        l.copy_from_slice(&m[..n * n]);
        for k in (0..n).rev() {
            let d = l[k + n * k];
            if !(d > 0.0 && d.is_finite()) {
                return Err(TreeFactorError::NotPositiveDefinite(k));
            }
            let d = d.sqrt();
            let r = 1.0 / d;
            l[k + n * k] = d;
            self.inv_diag[k] = r;
            let anc = &self.ancestors[self.start[k]..self.start[k + 1]];
            for &i in anc {
                l[k + n * i] *= r;
            }
            for (a, &i) in anc.iter().enumerate() {
                let lki = l[k + n * i];
                l[i + n * i] -= lki * lki;
                for &j in &anc[a + 1..] {
                    l[i + n * j] -= lki * l[k + n * j];
                }
            }
        }
        Ok(())
    }

    /// `x := U⁻¹ x` for the n×c block `x` stored row by row.
    #[inline(always)]
    pub fn solve_upper(&self, x: &mut [f64], c: usize) {
        for k in (0..self.n).rev() {
            let (head, tail) = x.split_at_mut(k * c);
            let row = &mut tail[..c];
            let r = self.inv_diag[k];
            row.iter_mut().for_each(|v| *v *= r);
            for &i in self.ancestors_of(k) {
                axpy(-self.l[k + self.n * i], row, &mut head[i * c..(i + 1) * c]);
            }
        }
    }

    /// `x := U⁻ᵀ x` for the n×c block `x` stored row by row.
    #[inline(always)]
    pub fn solve_upper_transpose(&self, x: &mut [f64], c: usize) {
        for k in 0..self.n {
            let (head, tail) = x.split_at_mut(k * c);
            let row = &mut tail[..c];
            for &i in self.ancestors_of(k) {
                axpy(-self.l[k + self.n * i], &head[i * c..(i + 1) * c], row);
            }
            let r = self.inv_diag[k];
            row.iter_mut().for_each(|v| *v *= r);
        }
    }

    /// `y = Uᵀ x` (vectors of n).
    #[inline(always)]
    pub fn upper_transpose_times(&self, x: &[f64], y: &mut [f64]) {
        for k in 0..self.n {
            y[k] = self.l[k + self.n * k] * x[k]
                + self
                    .ancestors_of(k)
                    .iter()
                    .map(|&i| self.l[k + self.n * i] * x[i])
                    .sum::<f64>();
        }
    }
}

/// Symmetric eigendecomposition by cyclic Jacobi rotations: on return the diagonal of `a`
/// (n×n, symmetric, overwritten) holds the eigenvalues and the columns of `v` the
/// eigenvectors, `A = V diag(λ) Vᵀ`. Stops when the off-diagonal mass is below
/// `1e-15·‖A‖_F` or after `max_sweeps` sweeps; returns whether it converged. Inputs must be
/// finite (check first: the iteration does not detect NaN).
pub fn symmetric_eigen(a: &mut [f64], n: usize, v: &mut [f64], max_sweeps: usize) -> bool {
    for j in 0..n {
        for i in 0..n {
            v[i + n * j] = if i == j { 1.0 } else { 0.0 };
        }
    }
    let norm: f64 = a[..n * n].iter().map(|x| x * x).sum::<f64>().sqrt();
    if norm == 0.0 {
        return true;
    }
    for _ in 0..max_sweeps {
        let off: f64 = (0..n)
            .flat_map(|j| (0..n).filter(move |&i| i != j).map(move |i| (i, j)))
            .map(|(i, j)| a[i + n * j] * a[i + n * j])
            .sum::<f64>()
            .sqrt();
        if off <= 1e-15 * norm {
            return true;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = a[p + n * q];
                if apq == 0.0 {
                    continue;
                }
                let (app, aqq) = (a[p + n * p], a[q + n * q]);
                let theta = (aqq - app) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (akp, akq) = (a[k + n * p], a[k + n * q]);
                    a[k + n * p] = c * akp - s * akq;
                    a[k + n * q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[p + n * k], a[q + n * k]);
                    a[p + n * k] = c * apk - s * aqk;
                    a[q + n * k] = s * apk + c * aqk;
                }
                for k in 0..n {
                    let (vkp, vkq) = (v[k + n * p], v[k + n * q]);
                    v[k + n * p] = c * vkp - s * vkq;
                    v[k + n * q] = s * vkp + c * vkq;
                }
            }
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spd(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        let mut r = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let x: Vec<f64> = (0..n * n).map(|_| r()).collect();
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                a[i + n * j] = (0..n).map(|k| x[i + n * k] * x[j + n * k]).sum::<f64>()
                    + if i == j { 0.1 } else { 0.0 };
            }
        }
        a
    }

    #[test]
    fn cholesky_solves_and_factors() {
        let n = 7;
        let a = spd(n, 3);
        let mut l = a.clone();
        let mut d = vec![0.0; n];
        cholesky(&mut l, n, &mut d).unwrap();
        let x: Vec<f64> = (0..n).map(|i| i as f64 - 2.0).collect();
        let mut y = x.clone();
        cholesky_solve(&l, &d, n, &mut y);
        for i in 0..n {
            let ay: f64 = (0..n).map(|k| a[i + n * k] * y[k]).sum();
            assert!((ay - x[i]).abs() < 1e-10);
        }
        let (mut lx, mut ltx) = (vec![0.0; n], vec![0.0; n]);
        lower_transpose_times(&l, n, &x, &mut ltx);
        lower_times(&l, n, &ltx, &mut lx);
        for i in 0..n {
            let ax: f64 = (0..n).map(|k| a[i + n * k] * x[k]).sum();
            assert!((lx[i] - ax).abs() < 1e-12);
        }
        let mut bad = a.clone();
        bad[2 + n * 2] = -10.0;
        assert_eq!(cholesky(&mut bad, n, &mut d), Err(2));
        let mut nan = a;
        nan[0] = f64::NAN;
        assert_eq!(cholesky(&mut nan, n, &mut d), Err(0));
    }

    #[test]
    fn ldlt_solves_and_factors() {
        let n = 6;
        let a = spd(n, 9);
        let (mut l, mut d) = (a.clone(), vec![0.0; n]);
        ldlt(&mut l, n, &mut d).unwrap();
        let x: Vec<f64> = (0..n).map(|i| 1.5 - i as f64).collect();
        let mut y = x.clone();
        ldlt_solve(&l, &d, n, &mut y);
        for i in 0..n {
            let ay: f64 = (0..n).map(|k| a[i + n * k] * y[k]).sum();
            assert!((ay - x[i]).abs() < 1e-10);
        }
        // L D Lᵀ x reproduces A x.
        let mut ltx = x.clone();
        for i in 0..n {
            ltx[i] = x[i] + (i + 1..n).map(|k| l[k + n * i] * x[k]).sum::<f64>();
        }
        let dl: Vec<f64> = ltx.iter().zip(&d).map(|(v, r)| v / r).collect();
        let mut lx = vec![0.0; n];
        unit_lower_times(&l, n, &dl, &mut lx);
        for i in 0..n {
            let ax: f64 = (0..n).map(|k| a[i + n * k] * x[k]).sum();
            assert!((lx[i] - ax).abs() < 1e-12);
        }
        let mut bad = a;
        bad[0] = 0.0;
        assert_eq!(ldlt(&mut bad, n, &mut d), Err(0));
    }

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
        for mut f in [TreeFactor::new(&parents).unwrap(), TreeFactor::chain(n)] {
            f.factor(&m).unwrap();
            // U Uᵀ = M, U = Lᵀ.
            let u = |i: usize, k: usize| {
                if i <= k && f.related[k + n * i] {
                    f.l[k + n * i]
                } else {
                    0.0
                }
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
            for c in 0..2 {
                for i in 0..n {
                    let r: f64 = (0..n).map(|j| m[i + n * j] * y[j * 2 + c]).sum();
                    assert!((r - b[i * 2 + c]).abs() < 1e-12);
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
        assert_eq!(TreeFactor::new(&[None, Some(2), Some(0)]).err(), Some(1));
    }

    #[test]
    fn jacobi_reconstructs_a_rank_deficient_matrix() {
        let n = 4;
        // rank 2: u uᵀ + w wᵀ
        let (u, w) = ([1.0, 2.0, 0.0, -1.0], [0.5, -1.0, 3.0, 0.0]);
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                a[i + n * j] = u[i] * u[j] + w[i] * w[j];
            }
        }
        let orig = a.clone();
        let mut v = vec![0.0; n * n];
        assert!(symmetric_eigen(&mut a, n, &mut v, 30));
        let lam: Vec<f64> = (0..n).map(|i| a[i + n * i]).collect();
        assert_eq!(lam.iter().filter(|l| l.abs() > 1e-9).count(), 2);
        for i in 0..n {
            for j in 0..n {
                let r: f64 = (0..n).map(|k| v[i + n * k] * lam[k] * v[j + n * k]).sum();
                assert!((r - orig[i + n * j]).abs() < 1e-12);
            }
        }
    }
}
