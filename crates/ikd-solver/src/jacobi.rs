//! Warm-started one-sided (Hestenes) Jacobi SVD of a small matrix, after Maciejewski and
//! Klein's incremental SVD for real-time robot control.
//!
//! Write the m×n matrix A as a tall L×k matrix G (G = Aᵀ when m ≤ n, G = A otherwise;
//! k = min(m, n), L = max(m, n)). For any orthogonal k×k Q, B = G Q has the singular values of
//! G; one-sided Jacobi rotates pairs of columns of B (and of Q) until every pair is orthogonal,
//! and then B = P Σ with P's columns orthonormal, so G = P Σ Qᵀ. From an unrelated start that
//! takes 5–7 sweeps at these sizes; but the Q of the previous control step already nearly orthogonalises the
//! columns of the current G (the singular vectors move by O(h) per step of length h), and
//! extrapolating it by the last step's rotation leaves O(h²): the warm start then converges
//! quadratically in one or two sweeps, plus the sweep that confirms convergence.
//!
//! The rotations keep what makes one-sided Jacobi accurate: every column keeps a small
//! *relative* rounding error, the convergence test is a relative orthogonality test on
//! freshly computed dot products, and σᵢ = ‖bᵢ‖ at the end is as accurate as a backward-stable
//! SVD allows (error ≲ k·ε·σ₁, as for faer's bidiagonal SVD).
//!
//! The sizes are tiny (k ≤ 6, L ≤ 16), so the kernel works on fixed-size arrays whose lengths
//! are compile-time constants (L padded with zero rows to 6, 8 or 16): every inner loop unrolls
//! into straight SSE2 code, which is most of the speed at this size.

use faer::{Col, Mat, MatRef};

/// Most columns k = min(m, n) the kernel takes: the task's rows.
const MAX_SHORT: usize = crate::MAX_TASK_ROWS;
/// Pairs of columns in one sweep.
const MAX_PAIRS: usize = MAX_SHORT * (MAX_SHORT - 1) / 2;

/// Rotations stop when every pair of columns satisfies `|bᵢ·bⱼ| ≤ TOLERANCE · √L · ‖bᵢ‖‖bⱼ‖`:
/// about the rounding error of a length-L dot product, so that a converged P is orthonormal
/// to ~1e-15 while no sweep is spent chasing rounding noise.
const TOLERANCE: f64 = f64::EPSILON;

/// A column bⱼ = G qⱼ with ‖bⱼ‖ ≤ `NEGLIGIBLE · √L · ‖G‖_F` is zero to working precision:
/// forming G qⱼ alone rounds by that much, so qⱼ is a null vector of G as far as the arithmetic
/// can tell and its σⱼ = ‖bⱼ‖ (≤ √(Lk)·ε·σ₁) is within what any backward-stable SVD gets wrong.
/// Such a column is not rotated (it is rounding noise with no direction: in an exactly
/// rank-deficient matrix, as the Jacobian at a wrist singularity can be to the last bit, each
/// rotation would leave a new noise column ε times smaller, never orthogonal to the others), and
/// its column of P is completed to an orthonormal basis instead of being normalised.
const NEGLIGIBLE: f64 = f64::EPSILON;

/// G is used as it is when ‖G‖²_F is in this range: then no product of squares below (at most
/// ‖G‖⁴_F) overflows, and none of columns above the negligible threshold (at least
/// (ε²L‖G‖²_F)², ~1e-264) underflows. Outside it (never for a robot's Jacobian), G is first
/// scaled by the power of two that brings its largest entry into [½, 1), exactly.
const UNSCALED: std::ops::RangeInclusive<f64> = 1e-100..=1e100;

/// The last step's rotation R = Q_{k−1}ᵀ Q_k is repeated only if it came from a smooth step: the
/// solve that produced Q_k took at most this many sweeps (quadratic convergence from a start
/// off by ≲ 1e-2; a jump to a new configuration takes 5–7, and its R says nothing about the
/// next step)...
const SMOOTH_SWEEPS: u32 = 4;

/// ... and R has no diagonal entry below this (two singular values crossed and the sort
/// swapped their vectors: that permutation does not repeat either).
const SMOOTH_STEP: f64 = 0.5;

/// How a [`Jacobi::solve`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Outcome {
    /// Converged after this many sweeps (the last one rotated nothing).
    Converged(u32),
    /// Not orthogonal after the sweep bound (the warm start was too far off), or an entry that
    /// is not finite or whose square overflows.
    Unconverged,
}

/// The Jacobi SVD for one matrix shape, its kernel instantiated for the padded long side.
/// Boxed: the kernels hold their arrays inline (up to ~2.5 kB).
#[derive(Debug, Clone)]
pub(crate) enum Jacobi {
    Six(Box<Kernel<6>>),
    Eight(Box<Kernel<8>>),
    Sixteen(Box<Kernel<16>>),
}

/// Runs the same call on whichever kernel `$jacobi` holds.
macro_rules! on_kernel {
    ($jacobi:expr, $kernel:ident => $call:expr) => {
        match $jacobi {
            Jacobi::Six($kernel) => $call,
            Jacobi::Eight($kernel) => $call,
            Jacobi::Sixteen($kernel) => $call,
        }
    };
}

impl Jacobi {
    /// The kernel for an m×n matrix, or `None` beyond min(m, n) ≤ 6 and max(m, n) ≤ 16 (every
    /// task Jacobian ikd serves is within).
    pub(crate) fn new(rows: usize, cols: usize) -> Option<Self> {
        let (long, short) = (rows.max(cols), rows.min(cols));
        if short > MAX_SHORT {
            return None;
        }
        match long {
            0..=6 => Some(Jacobi::Six(Box::new(Kernel::new(rows, cols)))),
            7..=8 => Some(Jacobi::Eight(Box::new(Kernel::new(rows, cols)))),
            9..=16 => Some(Jacobi::Sixteen(Box::new(Kernel::new(rows, cols)))),
            _ => None,
        }
    }

    /// Takes the warm start from a decomposition computed elsewhere (faer's cold start): its
    /// U (m ≤ n) or V (m > n).
    pub(crate) fn seed(&mut self, u: MatRef<'_, f64>, v: MatRef<'_, f64>) {
        on_kernel!(self, kernel => kernel.seed(u, v))
    }

    /// Takes the warm start from another instance of the same shape: the vectors of a matrix
    /// close to the next one.
    pub(crate) fn seed_from(&mut self, other: &Jacobi) {
        let (u, v) = on_kernel!(other, kernel => kernel.factors());
        self.seed(u, v);
    }

    /// Copies `a` in for [`Jacobi::solve`]; whether it equals the matrix loaded before (bit for
    /// bit, and not scaled since).
    pub(crate) fn load(&mut self, a: MatRef<'_, f64>) -> bool {
        on_kernel!(self, kernel => kernel.load(a))
    }

    /// The SVD of the loaded matrix from the current warm start.
    pub(crate) fn solve(&mut self, max_sweeps: u32) -> Outcome {
        on_kernel!(self, kernel => kernel.solve(max_sweeps))
    }

    /// Writes the factors of the last converged solve: A = U diag(s) Vᵀ.
    pub(crate) fn write(&self, u: &mut Mat<f64>, s: &mut Col<f64>, v: &mut Mat<f64>) {
        on_kernel!(self, kernel => kernel.write(u, s, v))
    }
}

/// The Jacobi SVD with the long side padded to `L` (even; rows beyond the real L are zero,
/// and rotations keep them zero). Column j of B is `b[j]`, of Q `qs[current][j]`.
#[derive(Debug, Clone)]
pub(crate) struct Kernel<const L: usize> {
    /// m ≤ n: G = Aᵀ, so that U = Q and V = P; otherwise G = A, U = P and V = Q.
    transposed: bool,
    /// The real L and k.
    rows: usize,
    k: usize,
    /// G, scaled by a power of two.
    g: [[f64; L]; MAX_SHORT],
    /// B = G Q, rotated to orthogonal columns, normalised to P at the end.
    b: [[f64; L]; MAX_SHORT],
    /// Q, the orthogonal accumulator (the warm start on entry, the new vectors on exit), is
    /// `qs[current]`; `qs[1 − current]` holds the Q of the solve before when `has_previous`.
    /// Two buffers, so that the extrapolation writes its result over the older one and flips
    /// `current` instead of copying matrices around.
    qs: [Columns; 2],
    current: usize,
    has_previous: bool,
    /// Sweeps of the last solve.
    last_sweeps: u32,
    /// Whether `g` holds the last input as it was (not scaled), to compare the next one with.
    loaded: bool,
    /// ‖bⱼ‖² during the sweeps, σⱼ after a solve.
    norms: [f64; MAX_SHORT],
    /// The pairs (i < j) of a sweep in round-robin order: consecutive pairs share no column, so
    /// the square-root/division chains of consecutive rotations overlap in the CPU instead of
    /// waiting on each other (row-cyclic order would chain them all).
    pairs: [(usize, usize); MAX_PAIRS],
    pair_count: usize,
}

/// k ≤ 6 columns of k ≤ 6 (zero-padded) entries.
type Columns = [[f64; MAX_SHORT]; MAX_SHORT];

impl<const L: usize> Kernel<L> {
    fn new(rows: usize, cols: usize) -> Self {
        const { assert!(L.is_multiple_of(2), "the kernel's loops run on whole pairs") };
        let k = rows.min(cols);
        let mut q = [[0.0; MAX_SHORT]; MAX_SHORT];
        for (j, column) in q.iter_mut().enumerate().take(k) {
            column[j] = 1.0;
        }
        let (pairs, pair_count) = round_robin(k);
        Self {
            transposed: rows <= cols,
            rows: rows.max(cols),
            k,
            g: [[0.0; L]; MAX_SHORT],
            b: [[0.0; L]; MAX_SHORT],
            qs: [q, q],
            current: 0,
            has_previous: false,
            last_sweeps: 0,
            loaded: false,
            norms: [0.0; MAX_SHORT],
            pairs,
            pair_count,
        }
    }

    fn q(&self) -> &Columns {
        &self.qs[self.current]
    }

    fn q_mut(&mut self) -> &mut Columns {
        &mut self.qs[self.current]
    }

    fn seed(&mut self, u: MatRef<'_, f64>, v: MatRef<'_, f64>) {
        let small = if self.transposed { u } else { v };
        let k = self.k;
        for (j, column) in self.q_mut().iter_mut().enumerate().take(k) {
            for (i, x) in column.iter_mut().enumerate().take(k) {
                *x = small[(i, j)];
            }
        }
        self.has_previous = false;
    }

    /// (U, V) of the last solve, as views of P and Q.
    fn factors(&self) -> (MatRef<'_, f64>, MatRef<'_, f64>) {
        let p = MatRef::from_column_major_slice_with_stride(
            self.b.as_flattened(),
            self.rows,
            self.k,
            L,
        );
        let q = MatRef::from_column_major_slice_with_stride(
            self.q().as_flattened(),
            self.k,
            self.k,
            MAX_SHORT,
        );
        if self.transposed {
            (q, p)
        } else {
            (p, q)
        }
    }

    /// Copies P, Q and σ out, column by column (faer's generic `copy_from` costs more than
    /// the copy at this size).
    fn write(&self, u: &mut Mat<f64>, s: &mut Col<f64>, v: &mut Mat<f64>) {
        let (p, q) = if self.transposed { (v, u) } else { (u, v) };
        for (j, b) in self.b.iter().enumerate().take(self.k) {
            p.col_as_slice_mut(j).copy_from_slice(&b[..self.rows]);
        }
        for (j, column) in self.q().iter().enumerate().take(self.k) {
            q.col_as_slice_mut(j).copy_from_slice(&column[..self.k]);
        }
        for (j, sigma) in self.norms.iter().enumerate().take(self.k) {
            s[j] = *sigma;
        }
    }

    /// Copies `a` in as G; whether it is the same matrix as the one loaded before.
    fn load(&mut self, a: MatRef<'_, f64>) -> bool {
        let mut unchanged = self.loaded;
        for (i, column) in self.g.iter_mut().enumerate().take(self.k) {
            let source = if self.transposed {
                a.transpose().col(i)
            } else {
                a.col(i)
            };
            for (x, y) in column.iter_mut().zip(source.iter()) {
                unchanged &= *x == *y;
                *x = *y;
            }
        }
        self.loaded = true;
        unchanged
    }

    /// The SVD of the loaded G from the current warm start in at most `max_sweeps` sweeps. On
    /// `Unconverged` the state is garbage and must be re-seeded.
    fn solve(&mut self, max_sweeps: u32) -> Outcome {
        let k = self.k;
        // ‖G‖²_F, also the test for NaN, ∞ and entries beyond ~1e154 (their squares overflow;
        // faer scales for itself), with independent dot products instead of a chain of max.
        let mut frobenius = self.frobenius();
        if !frobenius.is_finite() {
            return Outcome::Unconverged;
        }
        let mut unscale = 1.0;
        if !UNSCALED.contains(&frobenius) {
            let largest = self.g[..k]
                .iter()
                .flatten()
                .fold(0.0f64, |m, x| m.max(x.abs()));
            let scale;
            (scale, unscale) = power_of_two_scale(largest);
            self.loaded = false;
            for column in &mut self.g[..k] {
                column.iter_mut().for_each(|x| *x *= scale);
            }
            frobenius = self.frobenius();
        }
        // Squared: compared with ‖bⱼ‖², identically in the sweeps and below.
        let negligible = NEGLIGIBLE * NEGLIGIBLE * self.rows as f64 * frobenius;
        self.extrapolate();
        // Rotations and the extrapolation round: a Q carried over thousands of steps would
        // drift away from orthogonal (and B = G Q away from G's singular values) without this.
        self.reorthogonalize_q();
        for (b, q) in self.b.iter_mut().zip(&self.qs[self.current]).take(k) {
            *b = [0.0; L];
            for (g, qij) in self.g.iter().zip(q).take(k) {
                axpy(*qij, g, b);
            }
        }
        let Some(sweeps) = self.sweep_until_orthogonal(max_sweeps, negligible) else {
            self.has_previous = false;
            return Outcome::Unconverged;
        };
        self.last_sweeps = sweeps;
        // The same squared norms as the last sweep saw, so a column it skipped as negligible
        // is completed here, and every other column passed its orthogonality test.
        for (norm, b) in self.norms.iter_mut().zip(&self.b).take(k) {
            *norm = dot(b, b);
        }
        self.sort_descending();
        for j in 0..k {
            let square = self.norms[j];
            let sigma = square.sqrt();
            if square <= negligible {
                self.complete(j);
            } else {
                let inverse = 1.0 / sigma;
                self.b[j].iter_mut().for_each(|x| *x *= inverse);
            }
            self.norms[j] = sigma * unscale;
        }
        Outcome::Converged(sweeps)
    }

    /// Replaces the warm start Q_k by Q_k R with R = Q_{k−1}ᵀ Q_k, the rotation of the last
    /// step applied once more: along a smooth path the singular vectors turn at a nearly
    /// constant rate, so this start is off by O(h²) instead of O(h) and saves a sweep. Not
    /// after a cold start (no Q_{k−1}), nor after a jump ([`SMOOTH_SWEEPS`]) or a swap
    /// ([`SMOOTH_STEP`]).
    fn extrapolate(&mut self) {
        let k = self.k;
        let (first, second) = self.qs.split_at_mut(1);
        let (current, older) = if self.current == 0 {
            (&first[0], &mut second[0])
        } else {
            (&second[0], &mut first[0])
        };
        if self.has_previous && self.last_sweeps <= SMOOTH_SWEEPS {
            let mut rotation: Columns = [[0.0; MAX_SHORT]; MAX_SHORT];
            for (r, q) in rotation.iter_mut().zip(current).take(k) {
                for (rij, p) in r.iter_mut().zip(older.iter()).take(k) {
                    *rij = dot(p, q);
                }
            }
            if (0..k).all(|j| rotation[j][j] >= SMOOTH_STEP) {
                // Q_k R over Q_{k−1}, which becomes the warm start; Q_k the previous.
                for (q, r) in older.iter_mut().zip(&rotation).take(k) {
                    *q = [0.0; MAX_SHORT];
                    for (c, rij) in current.iter().zip(r).take(k) {
                        axpy(*rij, c, q);
                    }
                }
                self.current = 1 - self.current;
                return;
            }
        }
        // No extrapolation: Q_k stays the warm start and becomes the previous too.
        *older = *current;
        self.has_previous = true;
    }

    /// One Björck (Newton–Schulz) step on Q: with QᵀQ = I + E, Q ← Q (I − E/2) has
    /// QᵀQ = I + O(E²). Q is orthogonal to rounding (E ~ 1e-15), so one step leaves it
    /// orthonormal to ~ε; unlike Gram–Schmidt its dot products are independent of each other,
    /// with no chain of square roots and divisions. In place: a column updated before it is
    /// used differs by O(E), which changes the result by O(E²).
    fn reorthogonalize_q(&mut self) {
        let k = self.k;
        let q = &mut self.qs[self.current];
        let mut e: Columns = [[0.0; MAX_SHORT]; MAX_SHORT];
        for j in 0..k {
            for i in 0..=j {
                let eij = dot(&q[i], &q[j]) - if i == j { 1.0 } else { 0.0 };
                e[j][i] = eij;
                e[i][j] = eij;
            }
        }
        for (j, ej) in e.iter().enumerate().take(k) {
            for (i, eij) in ej.iter().enumerate().take(k) {
                let qi = q[i];
                axpy(-0.5 * eij, &qi, &mut q[j]);
            }
        }
    }

    /// ‖G‖²_F.
    fn frobenius(&self) -> f64 {
        self.g[..self.k].iter().map(|g| dot(g, g)).sum()
    }

    /// One-sided Jacobi sweeps over the columns of B, the same rotations applied to Q; columns
    /// with ‖bⱼ‖² ≤ `negligible` are left alone. Returns the number of sweeps, the last of which
    /// rotated nothing, or `None` if `max_sweeps` did not suffice.
    fn sweep_until_orthogonal(&mut self, max_sweeps: u32, negligible: f64) -> Option<u32> {
        let k = self.k;
        // Squared, compared with γ²/(αβ): no square roots on the test.
        let tolerance = TOLERANCE * TOLERANCE * self.rows as f64;
        for sweep in 1..=max_sweeps {
            // Fresh norms each sweep; within it, the exact updates below.
            for (norm, b) in self.norms.iter_mut().zip(&self.b).take(k) {
                *norm = dot(b, b);
            }
            let mut rotated = false;
            for &(i, j) in &self.pairs[..self.pair_count] {
                let (alpha, beta) = (self.norms[i], self.norms[j]);
                // A negligible column (or a zero one) has nothing to orthogonalise.
                if alpha <= negligible || beta <= negligible {
                    continue;
                }
                let gamma = dot(&self.b[i], &self.b[j]);
                if gamma * gamma <= tolerance * alpha * beta {
                    continue;
                }
                let (t, c) = rotation(beta - alpha, gamma);
                let (bi, bj) = pair_mut(&mut self.b, i, j);
                rotate(bi, bj, c, c * t);
                let (qi, qj) = pair_mut(&mut self.qs[self.current], i, j);
                rotate(qi, qj, c, c * t);
                self.norms[i] = alpha - t * gamma;
                self.norms[j] = beta + t * gamma;
                rotated = true;
            }
            if !rotated {
                return Some(sweep);
            }
        }
        None
    }

    /// Orders σ nonincreasing, moving the columns of B and Q along. Selection sort: k ≤ 6 and,
    /// along a trajectory, the order is already right except when two singular values cross.
    fn sort_descending(&mut self) {
        let k = self.k;
        for j in 0..k {
            let mut best = j;
            for i in j + 1..k {
                if self.norms[i] > self.norms[best] {
                    best = i;
                }
            }
            if best != j {
                self.norms.swap(j, best);
                self.b.swap(j, best);
                self.qs[self.current].swap(j, best);
            }
        }
    }

    /// Replaces column `j` of P by a unit vector orthogonal to columns `0..j`, which are
    /// orthonormal: the basis vector with the largest component outside their span, projected
    /// out twice (classical Gram–Schmidt twice is orthogonal to rounding).
    fn complete(&mut self, j: usize) {
        let (done, rest) = self.b.split_at_mut(j);
        let pj = &mut rest[0];
        let mut best = (0, f64::NEG_INFINITY);
        for r in 0..self.rows {
            let outside = 1.0 - done.iter().map(|p| p[r] * p[r]).sum::<f64>();
            if outside > best.1 {
                best = (r, outside);
            }
        }
        *pj = [0.0; L];
        pj[best.0] = 1.0;
        for _ in 0..2 {
            for p in done.iter() {
                axpy(-dot(p, pj), p, pj);
            }
        }
        let inverse = 1.0 / dot(pj, pj).sqrt();
        pj.iter_mut().for_each(|x| *x *= inverse);
    }
}

/// Below this |τ| = |2γ/d| the rotation's series are exact to rounding (next terms ~τ⁴/8).
const SMALL_ANGLE: f64 = 1e-6;

/// tan θ and cos θ of the rotation that makes two columns with ‖y‖² − ‖x‖² = d and x·y = γ
/// orthogonal: tan 2θ = τ = 2γ/d, the smaller of the two angles (|θ| ≤ π/4, so that columns keep
/// their order from one step to the next).
///
/// With r = √(d² + 4γ²) and w = |d| + r: tan θ = 2γ sign(d) / w and cos θ = √(w / 2r), two
/// square roots and a division on the dependency chain. Once the warm start is close (every
/// rotation after the first sweep), |τ| < 1e-6 and the series tan θ = τ/2 (1 − τ²/4),
/// cos θ = 1 − tan²θ / 2 need only the division τ = 2γ/d.
fn rotation(d: f64, gamma: f64) -> (f64, f64) {
    if 2.0 * gamma.abs() < SMALL_ANGLE * d.abs() {
        let tau = 2.0 * gamma / d;
        let t = 0.5 * tau * (1.0 - 0.25 * tau * tau);
        (t, 1.0 - 0.5 * t * t)
    } else {
        let r = (d * d + 4.0 * gamma * gamma).sqrt();
        let w = d.abs() + r;
        (2.0 * gamma * 1f64.copysign(d) / w, (w / (2.0 * r)).sqrt())
    }
}

/// The exact power of two 2⁻ᵉ with `largest · 2⁻ᵉ` in [½, 1), and 2ᵉ. A zero or subnormal
/// `largest` (an all-but-zero matrix) is left unscaled: every column is then negligible.
fn power_of_two_scale(largest: f64) -> (f64, f64) {
    if largest < f64::MIN_POSITIVE {
        return (1.0, 1.0);
    }
    let exponent = ((largest.to_bits() >> 52) & 0x7ff) as i32 - 1022;
    (2f64.powi(-exponent), 2f64.powi(exponent))
}

/// All pairs (i < j) of `k` columns, ordered as the rounds of a round-robin tournament (the
/// circle method; an odd k gets a bye): within a round no two pairs share a column.
fn round_robin(k: usize) -> ([(usize, usize); MAX_PAIRS], usize) {
    let players = k.next_multiple_of(2);
    let mut circle = [0; MAX_SHORT];
    for (p, c) in circle.iter_mut().enumerate() {
        *c = p;
    }
    let mut pairs = [(0, 0); MAX_PAIRS];
    let mut count = 0;
    for _ in 1..players {
        for p in 0..players / 2 {
            let (a, b) = (circle[p], circle[players - 1 - p]);
            if a < k && b < k {
                pairs[count] = (a.min(b), a.max(b));
                count += 1;
            }
        }
        circle[1..players].rotate_right(1);
    }
    (pairs, count)
}

/// Columns `i < j` of `columns`, both mutable.
fn pair_mut<T>(columns: &mut [T], i: usize, j: usize) -> (&mut T, &mut T) {
    let (left, right) = columns.split_at_mut(j);
    (&mut left[i], &mut right[0])
}

/// Dot product with two accumulators (N is even), so that the additions do not wait on each
/// other; N is a constant, so the loop unrolls.
fn dot<const N: usize>(x: &[f64; N], y: &[f64; N]) -> f64 {
    let mut acc = [0.0; 2];
    for (a, b) in x.chunks_exact(2).zip(y.chunks_exact(2)) {
        acc[0] += a[0] * b[0];
        acc[1] += a[1] * b[1];
    }
    acc[0] + acc[1]
}

/// `y ← y + a x`.
fn axpy<const N: usize>(a: f64, x: &[f64; N], y: &mut [f64; N]) {
    y.iter_mut().zip(x).for_each(|(yi, xi)| *yi += a * xi);
}

/// `(x, y) ← (c x − s y, s x + c y)`.
fn rotate<const N: usize>(x: &mut [f64; N], y: &mut [f64; N], c: f64, s: f64) {
    for (xi, yi) in x.iter_mut().zip(y.iter_mut()) {
        let (a, b) = (*xi, *yi);
        *xi = c * a - s * b;
        *yi = s * a + c * b;
    }
}
