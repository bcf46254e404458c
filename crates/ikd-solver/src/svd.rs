//! A reusable, allocation-free thin SVD of an m×n matrix on faer's low-level API.

use dyn_stack::{MemBuffer, MemStack};
use faer::linalg::svd::{svd, svd_scratch, ComputeSvdVectors};
use faer::{Col, Mat, MatRef, Par};

/// Thin SVD `A = U diag(s) Vᵀ` with U m×k, V n×k, k = min(m, n), s nonincreasing. All storage
/// is sized in [`Svd::new`]; [`Svd::compute`] reuses it.
pub struct Svd {
    pub u: Mat<f64>,
    pub s: Col<f64>,
    pub v: Mat<f64>,
    scratch: MemBuffer,
}

impl std::fmt::Debug for Svd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Svd")
            .field("s", &self.s)
            .finish_non_exhaustive()
    }
}

impl Svd {
    pub fn new(rows: usize, cols: usize) -> Self {
        let k = rows.min(cols);
        let req = svd_scratch::<f64>(
            rows,
            cols,
            ComputeSvdVectors::Thin,
            ComputeSvdVectors::Thin,
            Par::Seq,
            Default::default(),
        );
        Self {
            u: Mat::zeros(rows, k),
            s: Col::zeros(k),
            v: Mat::zeros(cols, k),
            scratch: MemBuffer::new(req),
        }
    }

    pub fn compute(&mut self, a: MatRef<'_, f64>) -> Result<(), faer::linalg::svd::SvdError> {
        svd(
            a,
            self.s.as_mut().as_diagonal_mut(),
            Some(self.u.as_mut()),
            Some(self.v.as_mut()),
            Par::Seq,
            MemStack::new(&mut self.scratch),
            Default::default(),
        )
    }

    /// The smallest singular value.
    pub fn smallest(&self) -> f64 {
        self.s[self.s.nrows() - 1]
    }
}
