//! The damped least-squares step through the normal equations:
//! `δq = Ãᵀ (Ã Ãᵀ + λ²I)⁻¹ W δx` for `Ã = W J D`, by a Cholesky factorisation (in its
//! square-root-free form L D Lᵀ) of the m×m matrix `Ã Ãᵀ + λ²I`, with the shifted
//! factorisation that certifies what the step's accuracy rests on: `Ã Ãᵀ − s I` is positive
//! definite, i.e. every singular value of Ã exceeds √s, exactly when its factorisation has
//! only positive pivots; and the smallest eigenvalue of `Ã Ãᵀ` (σ_min(Ã)²) where that
//! certificate fails.
//!
//! It gives none of the SVD's diagnostics (singular vectors, the other singular values), and
//! it squares Ã's condition number, so it is exact only where Ã Ãᵀ + λ²I is well
//! conditioned. Pose IK uses it for the iterations where that is certified (module
//! [`pose`](crate::pose)); the benchmarks' Cholesky floor, the lower bound an exact step is
//! measured against, is this step. Written by hand, on fixed-size arrays, because at m ≤ 6
//! the factorisation is a few dozen multiply-adds: a dynamic-size library factorisation
//! (faer's, nalgebra's) costs more in set-up and dispatch than the arithmetic.

use crate::{MAX_JOINTS, MAX_TASK_ROWS};
use faer::MatRef;
use std::cmp::Ordering;

/// Six entries: a column of Ã, a matrix row, a vector of the m ≤ 6 task rows.
type Row = [f64; ROWS];
/// An m×m matrix (m ≤ 6) in a 6×6 array.
type Square = [Row; ROWS];

/// The rows of the largest task.
const ROWS: usize = MAX_TASK_ROWS;

/// Most Newton steps of [`NormalEquations::smallest_eigenvalue`]: a double eigenvalue, whose
/// steps halve the distance, reaches 1e-9 of the scale from an eigenvalue at the scale in
/// about 30.
const SMALLEST_EIGENVALUE_ITERATIONS: usize = 40;

/// Ã = W J D (columns), its Gram matrix Ã Ãᵀ and the last L D Lᵀ factorisation, for a task
/// of m ≤ n rows. Reused from step to step: [`NormalEquations::set`] loads a matrix,
/// [`NormalEquations::factor`] factors it for a λ, and [`NormalEquations::solve`] uses that
/// factor.
///
/// Every vector and matrix row is six entries wide, those beyond m zero (the factor has an
/// identity block there), and every operation works on whole rows: constant bounds that the
/// compiler unrolls and vectorises, instead of loops over triangles.
#[derive(Debug, Clone)]
pub struct NormalEquations {
    rows: usize,
    joints: usize,
    /// Column j of Ã.
    columns: [Row; MAX_JOINTS],
    /// Ã Ãᵀ.
    gram: Square,
    /// The unit lower factor L of the last factorisation L D Lᵀ, as the rows of Lᵀ with their
    /// (unit) diagonal left out: row j holds lₖⱼ at k > j, zeros elsewhere.
    upper: Square,
    /// 1 / dⱼ, D's reciprocals.
    reciprocal_pivots: Row,
}

impl Default for NormalEquations {
    fn default() -> Self {
        Self {
            rows: 0,
            joints: 0,
            columns: [[0.0; ROWS]; MAX_JOINTS],
            gram: [[0.0; ROWS]; ROWS],
            upper: [[0.0; ROWS]; ROWS],
            reciprocal_pivots: [0.0; ROWS],
        }
    }
}

impl NormalEquations {
    /// Loads Ã = diag(`row_weights`) · `jacobian` · diag(`column_scale`) (none: D = I) and
    /// computes Ã Ãᵀ. `jacobian` is m×n with m ≤ 6 and n ≤ [`MAX_JOINTS`].
    pub fn set(
        &mut self,
        jacobian: MatRef<'_, f64>,
        row_weights: &[f64],
        column_scale: Option<&[f64; MAX_JOINTS]>,
    ) {
        let (m, n) = (jacobian.nrows(), jacobian.ncols());
        (self.rows, self.joints) = (m, n);
        let mut weights = [0.0; ROWS];
        weights[..m].copy_from_slice(&row_weights[..m]);
        // Accumulated in a local, which the compiler can keep in registers.
        let mut gram = [[0.0; ROWS]; ROWS];
        for (j, column) in self.columns.iter_mut().enumerate().take(n) {
            let scale = column_scale.map_or(1.0, |d| d[j]);
            let mut entries = [0.0; ROWS];
            match jacobian.col(j).try_as_col_major() {
                Some(source) => entries[..m].copy_from_slice(source.as_slice()),
                None => (0..m).for_each(|r| entries[r] = jacobian[(r, j)]),
            }
            let a: Row = std::array::from_fn(|r| weights[r] * entries[r] * scale);
            *column = a;
            for (row, x) in gram.iter_mut().zip(a) {
                axpy(row, x, &a);
            }
        }
        self.gram = gram;
    }

    /// trace(Ã Ãᵀ) = ‖Ã‖²_F, the sum of the squared singular values.
    pub fn trace(&self) -> f64 {
        (0..self.rows).map(|r| self.gram[r][r]).sum()
    }

    /// The smallest eigenvalue of Ã Ãᵀ, σ_min(Ã)², to about 1e-9 of `scale` (absolute): the
    /// Householder reduction of Ã Ãᵀ to a tridiagonal T (backward stable: T's eigenvalues are
    /// those of Ã Ãᵀ to round-off of its norm), then Newton's method on det(T − sI) from
    /// s = 0. A polynomial whose roots are all real is convex-then-monotone left of its
    /// smallest root, so from below the iterates rise to that root without overshooting it:
    /// quadratically for a simple eigenvalue, halving the distance per step for a double one.
    /// The result is therefore at most the eigenvalue (within round-off), and 0 for a
    /// singular Ã Ãᵀ. `scale` is the size of the eigenvalues that matter (pose IK: ε²).
    pub fn smallest_eigenvalue(&self, scale: f64) -> f64 {
        let m = self.rows;
        if m == 0 {
            return 0.0;
        }
        let (diagonal, off) = self.tridiagonal();
        let mut s = 0.0f64;
        for _ in 0..SMALLEST_EIGENVALUE_ITERATIONS {
            // det(T − sI) and its derivative by the three-term recurrence.
            let (mut p, mut p_before) = (diagonal[0] - s, 1.0);
            let (mut dp, mut dp_before) = (-1.0, 0.0);
            for i in 1..m {
                let (a, b2) = (diagonal[i] - s, off[i - 1] * off[i - 1]);
                let next = a * p - b2 * p_before;
                let dnext = -p + a * dp - b2 * dp_before;
                (p_before, p, dp_before, dp) = (p, next, dp, dnext);
            }
            if p.partial_cmp(&0.0) != Some(Ordering::Greater)
                || dp.partial_cmp(&0.0) != Some(Ordering::Less)
            {
                // At (or by round-off past) the smallest eigenvalue.
                break;
            }
            let step = -p / dp;
            s += step;
            if step <= 1e-9 * scale {
                break;
            }
        }
        s
    }

    /// The Householder reduction of the Gram matrix's m×m block to a symmetric tridiagonal:
    /// its diagonal and its first m − 1 off-diagonal entries.
    fn tridiagonal(&self) -> (Row, Row) {
        let m = self.rows;
        let mut a = self.gram;
        let mut off = [0.0; ROWS];
        for k in 0..m.saturating_sub(2) {
            // Reflect column k (= row k) below the diagonal onto its first entry: x ↦ α e₁.
            let mut v = a[k];
            v[..=k].fill(0.0);
            let norm = dot(&v, &v).sqrt();
            if norm == 0.0 {
                continue;
            }
            let alpha = if v[k + 1] > 0.0 { -norm } else { norm };
            off[k] = alpha;
            v[k + 1] -= alpha;
            let beta = 2.0 / dot(&v, &v);
            // A₂₂ ← H A₂₂ H with H = I − β v vᵀ: p = β A₂₂ v, w = p − (β/2)(vᵀp) v,
            // A₂₂ ← A₂₂ − v wᵀ − w vᵀ (v and w are zero outside rows k+1..m).
            let mut p: Row = std::array::from_fn(|i| beta * dot(&a[i], &v));
            p[..=k].fill(0.0);
            let half = 0.5 * beta * dot(&v, &p);
            let w: Row = std::array::from_fn(|i| p[i] - half * v[i]);
            for (i, row) in a.iter_mut().enumerate().skip(k + 1) {
                axpy(row, -v[i], &w);
                axpy(row, -w[i], &v);
            }
        }
        if m >= 2 {
            off[m - 2] = a[m - 1][m - 2];
        }
        (std::array::from_fn(|i| a[i][i]), off)
    }

    /// Whether every singular value of Ã exceeds √`bound`: the factorisation of
    /// Ã Ãᵀ − bound·I succeeds. Overwrites the factor.
    pub fn singular_values_exceed(&mut self, bound: f64) -> bool {
        self.factor_shifted(-bound)
    }

    /// Factors Ã Ãᵀ + λ²I for [`NormalEquations::solve`]; false if that is not positive
    /// definite to working precision.
    pub fn factor(&mut self, lambda: f64) -> bool {
        self.factor_shifted(lambda * lambda)
    }

    /// LDLᵀ (Cholesky without square roots, whose latency chained through the six pivots
    /// cost more than the arithmetic), right-looking by rows: the pivot dⱼ is row j's diagonal
    /// after the earlier rows' eliminations, every later row i loses lᵢⱼ = aᵢⱼ/dⱼ times row j,
    /// and row j of Lᵀ is row j over dⱼ. Positive definite exactly when every pivot is
    /// positive.
    fn factor_shifted(&mut self, shift: f64) -> bool {
        let m = self.rows;
        let a = &mut self.upper;
        *a = self.gram;
        for (r, row) in a.iter_mut().enumerate() {
            row[r] = if r < m { row[r] + shift } else { 1.0 };
        }
        for j in 0..ROWS {
            let pivot = a[j][j];
            // NaN fails too.
            if pivot.partial_cmp(&0.0) != Some(Ordering::Greater) {
                return false;
            }
            let reciprocal = 1.0 / pivot;
            self.reciprocal_pivots[j] = reciprocal;
            let row = a[j];
            for later in a.iter_mut().skip(j + 1) {
                let multiplier = later[j] * reciprocal;
                axpy(later, -multiplier, &row);
            }
            let mut unit = row.map(|x| x * reciprocal);
            unit[..=j].fill(0.0);
            a[j] = unit;
        }
        true
    }

    /// Solves (Ã Ãᵀ + λ²I) x = b in place (b: m), with the factor of the last successful
    /// [`NormalEquations::factor`]: L y = b forward, z = D⁻¹y, Lᵀ x = z backward.
    pub fn solve(&self, b: &mut [f64]) {
        let m = self.rows;
        let mut rest = [0.0; ROWS];
        rest[..m].copy_from_slice(&b[..m]);
        let mut z = [0.0; ROWS];
        for (j, row) in self.upper.iter().enumerate() {
            let y = rest[j];
            z[j] = y * self.reciprocal_pivots[j];
            axpy(&mut rest, -y, row);
        }
        let mut x = [0.0; ROWS];
        for (j, row) in self.upper.iter().enumerate().rev() {
            x[j] = z[j] - dot(row, &x);
        }
        b[..m].copy_from_slice(&x[..m]);
    }

    /// `out` = Ã x (x: n, out: m).
    pub fn times(&self, x: &[f64], out: &mut [f64]) {
        let mut sum = [0.0; ROWS];
        for (column, &x) in self.columns[..self.joints].iter().zip(x) {
            axpy(&mut sum, x, column);
        }
        out[..self.rows].copy_from_slice(&sum[..self.rows]);
    }

    /// `out` = Ãᵀ y (y: m, out: n).
    pub fn transpose_times(&self, y: &[f64], out: &mut [f64]) {
        let mut padded = [0.0; ROWS];
        padded[..self.rows].copy_from_slice(&y[..self.rows]);
        for (o, column) in out[..self.joints].iter_mut().zip(&self.columns) {
            *o = dot(column, &padded);
        }
    }
}

/// y += a x over a whole row.
#[inline(always)]
fn axpy(y: &mut Row, a: f64, x: &Row) {
    y.iter_mut().zip(x).for_each(|(y, x)| *y += a * x);
}

/// x · y over a whole row, summed as a tree (pairs, then pairs of pairs), which the compiler
/// can keep in vector registers.
#[inline(always)]
fn dot(x: &Row, y: &Row) -> f64 {
    let p: Row = std::array::from_fn(|i| x[i] * y[i]);
    ((p[0] + p[1]) + (p[2] + p[3])) + (p[4] + p[5])
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::linalg::solvers::Solve;
    use faer::Mat;

    fn matrix(m: usize, n: usize, seed: f64) -> Mat<f64> {
        // Quadratic phases: sines of a linear one would make a rank-2 matrix.
        Mat::from_fn(m, n, |r, c| {
            let (r, c) = (r as f64, c as f64);
            (1.3 * r * r + 0.7 * c * c + 0.37 * r * c + seed).sin()
        })
    }

    /// (ÃÃᵀ + λ²I) x = b against faer's LU of the same matrix, with weights and a scale.
    #[test]
    fn solve_matches_faer() {
        for m in 1..=MAX_TASK_ROWS {
            let j = matrix(m, 7, 0.2);
            let weights = [0.5, 1.0, 2.0, 1.5, 0.7, 1.1];
            let mut scale = [1.0; MAX_JOINTS];
            scale[..7].copy_from_slice(&[1.0, 0.5, 2.0, 1.0, 1.3, 0.9, 1.0]);
            let a = Mat::from_fn(m, 7, |r, c| weights[r] * j[(r, c)] * scale[c]);
            let lambda = 0.3;
            let full =
                &a * a.transpose() + Mat::<f64>::identity(m, m) * faer::Scale(lambda * lambda);
            let mut normal = NormalEquations::default();
            normal.set(j.as_ref(), &weights, Some(&scale));
            let mut b = [0.0; MAX_TASK_ROWS];
            for (i, x) in b.iter_mut().enumerate().take(m) {
                *x = 1.0 + i as f64;
            }
            let rhs = Mat::from_fn(m, 1, |r, _| b[r]);
            let expected = full.partial_piv_lu().solve(&rhs);
            assert!(normal.factor(lambda));
            normal.solve(&mut b);
            for r in 0..m {
                assert!((b[r] - expected[(r, 0)]).abs() < 1e-12, "m = {m}, row {r}");
            }
            let mut y = [0.0; MAX_JOINTS];
            normal.transpose_times(&b[..m], &mut y);
            let expected_y = a.transpose() * &expected;
            for c in 0..7 {
                assert!(
                    (y[c] - expected_y[(c, 0)]).abs() < 1e-12,
                    "m = {m}, column {c}"
                );
            }
            let mut back = [0.0; MAX_TASK_ROWS];
            normal.times(&y[..7], &mut back);
            let expected_back = &a * &expected_y;
            for r in 0..m {
                assert!((back[r] - expected_back[(r, 0)]).abs() < 1e-12);
            }
        }
    }

    /// The certificate against faer's singular values: true just below σ_min², false just
    /// above, and false for a rank-deficient matrix at any positive bound.
    #[test]
    fn the_shifted_factorisation_certifies_the_smallest_singular_value() {
        for (m, n, seed) in [(6, 6, 0.1), (6, 7, 0.4), (5, 5, 0.9), (3, 6, 1.3)] {
            let j = matrix(m, n, seed);
            let smallest = *j.singular_values().unwrap().last().unwrap();
            let mut normal = NormalEquations::default();
            normal.set(j.as_ref(), &[1.0; 6], None);
            let square = smallest * smallest;
            assert!(
                normal.singular_values_exceed(square * (1.0 - 1e-6)),
                "{m}x{n}"
            );
            assert!(
                !normal.singular_values_exceed(square * (1.0 + 1e-6)),
                "{m}x{n}"
            );
            let trace: f64 = j.singular_values().unwrap().iter().map(|s| s * s).sum();
            assert!((normal.trace() - trace).abs() < 1e-12 * trace);
        }
        let mut deficient = matrix(6, 6, 0.5);
        for r in 0..6 {
            deficient[(r, 2)] = 0.0;
        }
        let mut normal = NormalEquations::default();
        normal.set(deficient.as_ref(), &[1.0; 6], None);
        assert!(!normal.singular_values_exceed(1e-12));
    }

    /// σ_min² against faer's singular values: well conditioned, near singular, singular, with
    /// a double smallest singular value, and for every task size.
    #[test]
    fn the_smallest_eigenvalue_is_the_smallest_singular_value_squared() {
        let check = |j: &Mat<f64>, what: &str| {
            let mut normal = NormalEquations::default();
            normal.set(j.as_ref(), &[1.0; 6], None);
            let smallest = *j.singular_values().unwrap().last().unwrap();
            let scale = 0.05f64.powi(2);
            let got = normal.smallest_eigenvalue(scale);
            assert!(
                (got - smallest * smallest).abs() <= 1e-9 * scale + 1e-13,
                "{what}: {got} against {}",
                smallest * smallest
            );
        };
        for m in 1..=6 {
            check(&matrix(m, 7, 0.3), &format!("{m}x7"));
        }
        // U diag(σ) Vᵀ with chosen σ, from the factors of a generic matrix.
        let generic = matrix(6, 6, 0.8).svd().unwrap();
        let with = |sigma: [f64; 6]| {
            generic.U()
                * Mat::from_fn(6, 6, |r, c| if r == c { sigma[r] } else { 0.0 })
                * generic.V().transpose()
        };
        check(&with([2.0, 1.5, 1.0, 0.7, 0.3, 0.04]), "inside the region");
        check(&with([2.0, 1.5, 1.0, 0.7, 0.3, 1e-5]), "near singular");
        check(&with([2.0, 1.5, 1.0, 0.7, 0.3, 0.0]), "singular");
        check(&with([2.0, 1.5, 1.0, 0.7, 0.03, 0.03]), "double");
        check(&with([2.0, 1.5, 1.0, 0.0, 0.0, 0.0]), "rank 3");
    }
}
