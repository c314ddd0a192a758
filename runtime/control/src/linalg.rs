//! Small dense linear algebra on column-major `f64` slices, allocation-free, for the
//! real-time paths (the tracking law): Cholesky, triangular solves, and the symmetric
//! eigendecomposition (cyclic Jacobi) used as the rank-revealing fallback.
//!
//! Matrices are `a[i + n·j]`. Sizes are small (n ≤ ~30); the routines are written for
//! clarity and predictable cost, not blocking. Public linear algebra stays nalgebra.

// Index loops over small matrices read as the formulas do.
#![allow(clippy::needless_range_loop)]

/// The factorisation of `M` along the velocity tree (generic over the scalar, in
/// `gendyn-core`: the code generator factors symbolically with it).
pub use gendyn_core::tree_factor::{TreeFactor, TreeFactorError};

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
