//! The Gram-matrix solve of the tracking law: Cholesky when well conditioned, a Jacobi
//! eigendecomposition with a relative rank cut otherwise.

// Index loops over small matrices read as the formulas do.
#![allow(clippy::needless_range_loop)]

use crate::linalg;
use nalgebra::Dim;

/// Whether a Gram matrix of trace `trace` whose least squared Cholesky pivot is
/// `least_square_pivot` is well conditioned enough for the Cholesky solve: the pivot far
/// above the rank tolerance (for the few rows of a constraint set, `λ_min` is at most the
/// least pivot, so a pivot this large means no row is near-dependent).
#[inline(always)]
pub(super) fn well_conditioned(least_square_pivot: f64, trace: f64, tolerance: f64) -> bool {
    least_square_pivot > 1e4 * tolerance * trace
}

/// Solves with the pseudo-inverse of a symmetric positive semi-definite m×m matrix:
/// Cholesky when its pivots are well above the rank tolerance, else a Jacobi
/// eigendecomposition with a relative rank cut.
#[derive(Clone, Debug)]
pub(super) struct GramSolver<M: Dim> {
    m: M,
    factor: Vec<f64>,
    inv_diag: Vec<f64>,
    vectors: Vec<f64>,
    tmp: Vec<f64>,
    column: Vec<f64>,
    /// The factor is a Cholesky factor (full rank, well conditioned).
    cholesky: bool,
    pub(super) rank: usize,
}

impl<M: Dim> GramSolver<M> {
    pub(super) fn new(size: M) -> Self {
        let m = size.value();
        GramSolver {
            m: size,
            factor: vec![0.0; m * m],
            inv_diag: vec![0.0; m],
            vectors: vec![0.0; m * m],
            tmp: vec![0.0; m],
            column: vec![0.0; m],
            cholesky: false,
            rank: 0,
        }
    }

    #[inline(always)]
    pub(super) fn load(&mut self, g: &[f64], damping: f64) {
        let m = self.m.value();
        self.factor.copy_from_slice(&g[..m * m]);
        for i in 0..m {
            self.factor[i + m * i] += damping * damping;
        }
    }

    /// Factor `g + damping²·I` (finite: the law checks its inputs).
    #[inline(always)]
    pub(super) fn factor(&mut self, g: &[f64], damping: f64, tolerance: f64) {
        let m = self.m.value();
        self.load(g, damping);
        let trace: f64 = (0..m).map(|i| self.factor[i + m * i]).sum();
        if linalg::cholesky(&mut self.factor, m, &mut self.inv_diag).is_ok() {
            // A (near-)dependent row shows as a small pivot: λ_min ≤ min pivot, and for the
            // few rows of a constraint set a pivot far above the rank tolerance means the
            // matrix is well conditioned. Otherwise: the eigendecomposition decides the rank.
            let min_pivot = (0..m).fold(f64::INFINITY, |s, i| s.min(self.factor[i + m * i]));
            if damping > 0.0 || well_conditioned(min_pivot * min_pivot, trace, tolerance) {
                self.cholesky = true;
                self.rank = m;
                return;
            }
        }
        self.load(g, damping);
        linalg::symmetric_eigen(&mut self.factor, m, &mut self.vectors, 50);
        let lmax = (0..m).fold(0.0f64, |s, i| s.max(self.factor[i + m * i]));
        self.rank = (0..m)
            .filter(|&i| lmax > 0.0 && self.factor[i + m * i] > tolerance * lmax)
            .count();
        self.cholesky = false;
    }

    /// `y := G⁺ y`.
    #[inline(always)]
    pub(super) fn solve(&mut self, y: &mut [f64], tolerance: f64) {
        let m = self.m.value();
        if self.cholesky {
            linalg::cholesky_solve(&self.factor, &self.inv_diag, m, y);
            return;
        }
        let lmax = (0..m).fold(0.0f64, |s, i| s.max(self.factor[i + m * i]));
        for k in 0..m {
            let lam = self.factor[k + m * k];
            let c: f64 = (0..m).map(|i| self.vectors[i + m * k] * y[i]).sum();
            self.tmp[k] = if lmax > 0.0 && lam > tolerance * lmax {
                c / lam
            } else {
                0.0
            };
        }
        for (i, yi) in y.iter_mut().enumerate().take(m) {
            *yi = (0..m).map(|k| self.vectors[i + m * k] * self.tmp[k]).sum();
        }
    }

    /// `Y := G⁺ Y` for the m×c block `Y` stored row by row (every right-hand side in one
    /// pass: the Cholesky solves run as row operations across the block).
    #[inline(always)]
    pub(super) fn solve_rows(&mut self, y: &mut [f64], c: usize, tolerance: f64) {
        let m = self.m.value();
        if self.cholesky {
            let (l, r) = (&self.factor, &self.inv_diag);
            for k in 0..m {
                let (head, tail) = y.split_at_mut(k * c);
                let row = &mut tail[..c];
                for i in 0..k {
                    linalg::axpy(-l[k + m * i], &head[i * c..(i + 1) * c], row);
                }
                row.iter_mut().for_each(|v| *v *= r[k]);
            }
            for k in (0..m).rev() {
                let (head, tail) = y.split_at_mut((k + 1) * c);
                let row = &mut head[k * c..];
                for i in k + 1..m {
                    let other = &tail[(i - k - 1) * c..(i - k) * c];
                    linalg::axpy(-l[i + m * k], other, row);
                }
                row.iter_mut().for_each(|v| *v *= r[k]);
            }
            return;
        }
        let mut column = std::mem::take(&mut self.column);
        for j in 0..c {
            for i in 0..m {
                column[i] = y[i * c + j];
            }
            self.solve(&mut column, tolerance);
            for i in 0..m {
                y[i * c + j] = column[i];
            }
        }
        self.column = column;
    }
}
