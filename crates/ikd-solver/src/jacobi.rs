//! Warm-started one-sided (Hestenes) Jacobi SVD of a small matrix, after Maciejewski and
//! Klein's incremental SVD for real-time robot control.
//!
//! Write the m×n matrix A as a tall L×k matrix G (G = Aᵀ when m < n, G = A otherwise;
//! k = min(m, n), L = max(m, n)). For any orthogonal k×k Q, B = G Q has the singular values of
//! G; one-sided Jacobi rotates pairs of columns of B (and of Q) until every pair is orthogonal,
//! and then B = P Σ with P's columns orthonormal, so G = P Σ Qᵀ. From an unrelated start that
//! takes 5–7 sweeps at these sizes; but the Q of the previous control step already nearly
//! orthogonalises the columns of the current G (the singular vectors move by O(h) per step of
//! length h), and repeating the last step's rotations on it, each pair's angle extrapolated
//! from the last two steps, leaves O(h³) and the rounding of that angle arithmetic: the warm
//! start then converges quadratically in one or two sweeps, the last of which is predicted to
//! leave the columns orthogonal, so that no further sweep is needed to confirm it. Q changes by Givens
//! rotations only, each orthogonal to rounding, and one Björck step every few solves holds
//! the drift that their roundings add up to.
//!
//! The rotations keep what makes one-sided Jacobi accurate: every column keeps a small
//! *relative* rounding error, the convergence test is a relative orthogonality test on
//! freshly computed dot products, and σᵢ = ‖bᵢ‖ at the end is as accurate as a backward-stable
//! SVD allows (error ≲ k·ε·σ₁, as for faer's bidiagonal SVD).
//!
//! The sizes are tiny (k ≤ 6, L ≤ 16), so the kernel works on fixed-size arrays whose lengths
//! are compile-time constants (L padded with zero rows to 6, 8 or 16, k to 6 where that costs
//! nothing): every inner loop unrolls into straight vector code, which is most of the speed at
//! this size. What is left is latency: each round of a sweep waits on the one before (dot
//! products, a division, the rotations), so a sweep handles the independent pairs of a round
//! together and small angles avoid square roots.
//!
//! The kernel is compiled three times and the CPU picks one when the kernel is made
//! ([`Build`]): portable (baseline SSE2), AVX (the same operations in wider registers, so the
//! same bits), and AVX2 + FMA, where every `a·b + c` of the dot products, the matrix products
//! and the rotations is fused. Fusing shortens the dependent chains of a sweep and halves the
//! instructions of the products (≈ 50 ns of an IRB 2000 decomposition on a 2-vCPU Xeon VM, 2026-12-15), but it rounds once where
//! the others round twice, so the FMA build's bits differ from the portable one's. Each is as
//! accurate as the other (the error bounds above count roundings, and fusing only removes
//! some), and each is checked on its own: the tests that compare the warm SVD with faer run the
//! build this CPU selects and the portable build, and the two builds agree to rounding
//! (`fma_and_portable_builds_agree_to_rounding`).

use faer::{Col, Mat, MatRef};

/// Most columns k = min(m, n) the kernel takes: the task's rows.
const MAX_SHORT: usize = crate::MAX_TASK_ROWS;
/// Most pairs of columns in one round of a sweep (pairs that share no column).
const MAX_ROUND: usize = MAX_SHORT / 2;
/// The pairs of a sweep's rounds, padding included.
const PAIRS: usize = MAX_SHORT * MAX_ROUND;

/// Q is re-orthogonalised ([`Kernel::reorthogonalize_q`]) once in this many solves. Between
/// two it changes by Givens rotations only, each orthogonal to rounding, whose roundings add
/// up: re-orthogonalised every 4th solve, U and V stay orthonormal to 11–17.5 ε over
/// `svd_warm`'s long runs (every solve: 5–10 ε, every 8th: 17–23.5 ε), and a Björck step,
/// a tenth of the kernel's time, is paid once in four solves.
const REORTHOGONALIZE_EVERY: u32 = 4;

/// A sweep is predicted to have converged ([`Kernel::sweep_until_orthogonal`]) when the
/// squared bound on the coupling it left is below this fraction of the squared tolerance:
/// the bound is 10× below the tolerance itself.
const PREDICTION_MARGIN: f64 = 1e-2;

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

/// The last solve's rotations are repeated ([`Kernel::extrapolate`]) only if it was a smooth
/// step: it took at most this many sweeps (quadratic convergence from a start off by ≲ 1e-2;
/// a jump to a new configuration takes 4–6, and its rotations say nothing about the next
/// step), and its sort moved no column (two singular values crossed: that permutation does
/// not repeat either).
const SMOOTH_SWEEPS: u32 = 3;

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
    Six(Box<Kernel<6, 12>>),
    Eight(Box<Kernel<8, 14>>),
    Sixteen(Box<Kernel<16, 22>>),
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
    /// U (m < n) or V (m ≥ n).
    pub(crate) fn seed(&mut self, u: MatRef<'_, f64>, v: MatRef<'_, f64>) {
        on_kernel!(self, kernel => kernel.seed(u, v))
    }

    /// Starts the next solve from Q = I, a start that depends on nothing: the solve's result
    /// then depends on its matrix alone, as faer's does.
    pub(crate) fn seed_identity(&mut self) {
        on_kernel!(self, kernel => kernel.seed_identity())
    }

    /// Takes the warm start from another instance of the same shape: the vectors of a matrix
    /// close to the next one.
    pub(crate) fn seed_from(&mut self, other: &Jacobi) {
        let (u, v) = other.factors();
        self.seed(u, v);
    }

    /// Copies `a` in for [`Jacobi::solve`]; whether it equals the matrix loaded before (bit for
    /// bit, and not scaled since).
    pub(crate) fn load(&mut self, a: MatRef<'_, f64>) -> bool {
        on_kernel!(self, kernel => kernel.load(a))
    }

    /// The SVD of the loaded matrix from the current warm start.
    pub(crate) fn solve(&mut self, max_sweeps: u32) -> Outcome {
        on_kernel!(self, kernel => kernel.solve_dispatched(max_sweeps))
    }

    /// Writes the factors of the last converged solve: A = U diag(s) Vᵀ.
    pub(crate) fn write(&self, u: &mut Mat<f64>, s: &mut Col<f64>, v: &mut Mat<f64>) {
        on_kernel!(self, kernel => kernel.write(u, s, v))
    }

    /// U and V of the last converged solve, as views of the kernel's arrays.
    pub(crate) fn factors(&self) -> (MatRef<'_, f64>, MatRef<'_, f64>) {
        on_kernel!(self, kernel => kernel.factors())
    }

    /// The columns of U and of V of the last converged solve, in the kernel's arrays.
    #[inline]
    pub(crate) fn u_columns(&self) -> FlatColumns<'_> {
        on_kernel!(self, kernel => kernel.columns(kernel.transposed))
    }
    #[inline]
    pub(crate) fn v_columns(&self) -> FlatColumns<'_> {
        on_kernel!(self, kernel => kernel.columns(!kernel.transposed))
    }

    /// V diag(`gains`) Uᵀ `x` over the last converged solve's factors into `out` (its n
    /// entries), `gains` those of its singular values in order: the SVD form of a damped
    /// least-squares step, on the kernel's fixed-size columns in its build's vector code.
    pub(crate) fn combine(&self, gains: &[f64; MAX_SHORT], x: &[f64], out: &mut [f64]) {
        on_kernel!(self, kernel => kernel.combine_dispatched(gains, x, out))
    }

    /// The singular values of the last converged solve.
    pub(crate) fn singular_values(&self) -> &[f64] {
        on_kernel!(self, kernel => &kernel.norms[..kernel.k])
    }

    /// Stops the sweeps once every pair's relative coupling |bᵢ·bⱼ|/(‖bᵢ‖‖bⱼ‖) is below
    /// `tolerance · √L` instead of [`TOLERANCE`] · √L: the factors are then those of a matrix
    /// within about `tolerance` (relative) of the input, for a caller that needs no more (pose
    /// IK far from its target). Clamped to [`TOLERANCE`, 1e-2].
    pub(crate) fn set_tolerance(&mut self, tolerance: f64) {
        on_kernel!(self, kernel => kernel.tolerance = tolerance.clamp(TOLERANCE, 1e-2))
    }

    /// Runs `build` from now on instead of the detected one. Only ever to a build the CPU has
    /// (the portable one always is): the tests check each build on its own.
    pub(crate) fn set_build(&mut self, build: Build) {
        on_kernel!(self, kernel => kernel.build = build)
    }
}

/// Columns stored one after the other: column i is `data[i · stride ..][.. len]`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FlatColumns<'a> {
    data: &'a [f64],
    stride: usize,
    len: usize,
}

impl<'a> FlatColumns<'a> {
    #[inline]
    pub(crate) fn col(&self, i: usize) -> &'a [f64] {
        &self.data[i * self.stride..][..self.len]
    }
}

/// The Jacobi SVD with the long side padded to `L` (even; rows beyond the real L are zero,
/// and rotations keep them zero). Column j of B and column j of Q are stored one after the
/// other, `columns[j]`, W = L + `MAX_SHORT` entries: a rotation turns both in one pass (three
/// 4-wide registers at L = 6, where separately each took a 4-wide and a 2-wide one).
#[derive(Debug, Clone)]
pub(crate) struct Kernel<const L: usize, const W: usize> {
    /// m < n: G = Aᵀ, so that U = Q and V = P; otherwise G = A, U = P and V = Q (a square
    /// A is taken as it is: its columns copy in whole, where Aᵀ would scatter them).
    transposed: bool,
    /// The real L and k.
    rows: usize,
    k: usize,
    /// G, scaled by a power of two.
    g: [[f64; L]; MAX_SHORT],
    /// Column j: bⱼ, then qⱼ ([`b`], [`q`] and their `_mut`). B = G Q, rotated to orthogonal
    /// columns, normalised to P at the end; Q the orthogonal accumulator (the warm start on
    /// entry, the new vectors on exit).
    columns: [[f64; W]; MAX_SHORT],
    /// tan θ of each pair's rotation over the last solve, the extrapolation's and the sweeps'
    /// summed (in the order of `rounds`), for [`Kernel::extrapolate`] to repeat; valid when
    /// `smooth`.
    turned: [f64; PAIRS],
    /// The sweeps' part of `turned`: how much the last solve's rotation differed from the one
    /// before, for a second-order extrapolation.
    change: [f64; PAIRS],
    /// Smooth solves in a row (at most 2): after one, `turned` is that solve's rotation; after
    /// two, `change` its change too.
    smooth: u8,
    /// Solves since Q was last re-orthogonalised ([`REORTHOGONALIZE_EVERY`]).
    since_reorthogonalized: u32,
    /// Sweeps of the last solve.
    last_sweeps: u32,
    /// Whether `g` holds the last input as it was (not scaled), to compare the next one with.
    loaded: bool,
    /// ‖bⱼ‖² during the sweeps, σⱼ after a solve.
    norms: [f64; MAX_SHORT],
    /// The pairs (i < j) of a sweep as the rounds of a round-robin tournament, the first
    /// `round_count` rounds: the pairs of a round share no column, so their rotations are
    /// independent and a sweep handles a round at a time (see
    /// [`Kernel::sweep_until_orthogonal`]). Every round has `MAX_ROUND` pairs, so that its loops
    /// have a constant length; below k = 6 the missing ones are `(MAX_SHORT − 1, MAX_SHORT − 1)`,
    /// a zero column, which the sweeps never rotate (its norm is not above `negligible`).
    rounds: [[(usize, usize); MAX_ROUND]; MAX_SHORT],
    round_count: usize,
    /// Which compilation of the kernel runs ([`Kernel::solve_dispatched`]).
    build: Build,
    /// The relative coupling below which a pair is orthogonal ([`TOLERANCE`] unless
    /// [`Jacobi::set_tolerance`] loosened it).
    tolerance: f64,
}

/// The compilations of the kernel, each selected only on a CPU that has its features.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Build {
    /// Baseline x86-64 (SSE2), or whatever the target architecture has.
    Portable,
    /// AVX: the portable arithmetic, bit for bit, in 4-wide registers.
    #[cfg(target_arch = "x86_64")]
    Avx,
    /// AVX2 + FMA: fused multiply–adds (one rounding instead of two), see the module comment.
    #[cfg(target_arch = "x86_64")]
    Fma,
}

impl Build {
    /// The fastest build this CPU (and OS) supports.
    fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::is_x86_feature_detected;
            if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
                return Build::Fma;
            }
            if is_x86_feature_detected!("avx") {
                return Build::Avx;
            }
        }
        Build::Portable
    }
}

/// k ≤ 6 columns of k ≤ 6 (zero-padded) entries.
type Columns = [[f64; MAX_SHORT]; MAX_SHORT];

impl<const L: usize, const W: usize> Kernel<L, W> {
    fn new(rows: usize, cols: usize) -> Self {
        const { assert!(L.is_multiple_of(2), "the kernel's loops run on whole pairs") };
        const { assert!(W == L + MAX_SHORT, "a column holds bⱼ and then qⱼ") };
        let k = rows.min(cols);
        let mut columns = [[0.0; W]; MAX_SHORT];
        for (j, column) in columns.iter_mut().enumerate().take(k) {
            column[L + j] = 1.0;
        }
        let (rounds, round_count) = round_robin(k);
        Self {
            transposed: rows < cols,
            rows: rows.max(cols),
            k,
            g: [[0.0; L]; MAX_SHORT],
            columns,
            turned: [0.0; PAIRS],
            change: [0.0; PAIRS],
            smooth: 0,
            since_reorthogonalized: 0,
            last_sweeps: 0,
            loaded: false,
            norms: [0.0; MAX_SHORT],
            rounds,
            round_count,
            build: Build::detect(),
            tolerance: TOLERANCE,
        }
    }

    /// bⱼ of a column.
    #[inline(always)]
    fn b(column: &[f64; W]) -> &[f64; L] {
        column.first_chunk().expect("W = L + MAX_SHORT")
    }
    #[inline(always)]
    fn b_mut(column: &mut [f64; W]) -> &mut [f64; L] {
        column.first_chunk_mut().expect("W = L + MAX_SHORT")
    }
    /// qⱼ of a column.
    #[inline(always)]
    fn q(column: &[f64; W]) -> &[f64; MAX_SHORT] {
        column.last_chunk().expect("W = L + MAX_SHORT")
    }
    #[inline(always)]
    fn q_mut(column: &mut [f64; W]) -> &mut [f64; MAX_SHORT] {
        column.last_chunk_mut().expect("W = L + MAX_SHORT")
    }
    /// bⱼ and qⱼ of a column, both mutable.
    #[inline(always)]
    fn b_and_q_mut(column: &mut [f64; W]) -> (&mut [f64; L], &mut [f64; MAX_SHORT]) {
        let (b, q) = column.split_first_chunk_mut().expect("W = L + MAX_SHORT");
        (b, q.try_into().expect("W = L + MAX_SHORT"))
    }

    fn seed(&mut self, u: MatRef<'_, f64>, v: MatRef<'_, f64>) {
        let small = if self.transposed { u } else { v };
        let k = self.k;
        for (j, column) in self.columns.iter_mut().enumerate().take(k) {
            for (i, x) in Self::q_mut(column).iter_mut().enumerate().take(k) {
                *x = small[(i, j)];
            }
        }
        self.smooth = 0;
        self.since_reorthogonalized = 0;
    }

    fn seed_identity(&mut self) {
        let k = self.k;
        for (j, column) in self.columns.iter_mut().enumerate() {
            let q = Self::q_mut(column);
            *q = [0.0; MAX_SHORT];
            if j < k {
                q[j] = 1.0;
            }
        }
        self.smooth = 0;
        self.since_reorthogonalized = 0;
    }

    /// The columns of Q (`of_q`) or of P.
    #[inline]
    fn columns(&self, of_q: bool) -> FlatColumns<'_> {
        match of_q {
            true => FlatColumns {
                data: &self.columns.as_flattened()[L..],
                stride: W,
                len: self.k,
            },
            false => FlatColumns {
                data: self.columns.as_flattened(),
                stride: W,
                len: self.rows,
            },
        }
    }

    /// (U, V) of the last solve, as views of P and Q.
    fn factors(&self) -> (MatRef<'_, f64>, MatRef<'_, f64>) {
        let flat = self.columns.as_flattened();
        let p = MatRef::from_column_major_slice_with_stride(flat, self.rows, self.k, W);
        let q = MatRef::from_column_major_slice_with_stride(&flat[L..], self.k, self.k, W);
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
        for (j, column) in self.columns.iter().enumerate().take(self.k) {
            p.col_as_slice_mut(j)
                .copy_from_slice(&Self::b(column)[..self.rows]);
            q.col_as_slice_mut(j)
                .copy_from_slice(&Self::q(column)[..self.k]);
        }
        for (j, sigma) in self.norms.iter().enumerate().take(self.k) {
            s[j] = *sigma;
        }
    }

    /// Copies `a` in as G; whether it is the same matrix as the one loaded before, bit for
    /// bit (an OR of XORs of the bits, where a float comparison per entry cost four
    /// instructions more). Column by column of `a`, as a slice where it is contiguous (a task
    /// Jacobian is): faer's strided element iterator costs several times the copy at this size.
    fn load(&mut self, a: MatRef<'_, f64>) -> bool {
        let mut difference = 0;
        for c in 0..a.ncols() {
            let column = a.col(c);
            difference |= match column
                .try_as_col_major()
                .map(|contiguous| contiguous.as_slice())
            {
                // As long as G's columns (G = A with m = L): a copy of constant length, in
                // vector registers.
                Some(slice) if slice.len() == L => {
                    let full: &[f64; L] = slice.try_into().expect("L entries");
                    self.load_column(c, full)
                }
                Some(slice) => self.load_column(c, slice),
                None => self.load_column(c, column.iter()),
            };
        }
        let unchanged = self.loaded && difference == 0;
        self.loaded = true;
        unchanged
    }

    /// Copies column `c` of the input into G (with G = Aᵀ, scattered across G's columns);
    /// the OR of the XORs of the old and new entries' bits (0 if it was there already).
    #[inline(always)]
    fn load_column<'a>(&mut self, c: usize, source: impl IntoIterator<Item = &'a f64>) -> u64 {
        let mut difference = 0;
        let mut take = |x: &mut f64, y: f64| {
            difference |= x.to_bits() ^ y.to_bits();
            *x = y;
        };
        if self.transposed {
            self.g
                .iter_mut()
                .zip(source)
                .for_each(|(g, &y)| take(&mut g[c], y));
        } else {
            self.g[c]
                .iter_mut()
                .zip(source)
                .for_each(|(x, &y)| take(x, y));
        }
        difference
    }

    /// [`Kernel::combine`] in the build selected for this CPU ([`Build`]).
    fn combine_dispatched(&self, gains: &[f64; MAX_SHORT], x: &[f64], out: &mut [f64]) {
        match self.build {
            Build::Portable => self.combine::<false>(gains, x, out),
            // SAFETY: as in `solve_dispatched`.
            #[cfg(target_arch = "x86_64")]
            Build::Avx => unsafe { self.combine_avx(gains, x, out) },
            // SAFETY: as in `solve_dispatched`.
            #[cfg(target_arch = "x86_64")]
            Build::Fma => unsafe { self.combine_fma(gains, x, out) },
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn combine_avx(&self, gains: &[f64; MAX_SHORT], x: &[f64], out: &mut [f64]) {
        self.combine::<false>(gains, x, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx,avx2,fma")]
    fn combine_fma(&self, gains: &[f64; MAX_SHORT], x: &[f64], out: &mut [f64]) {
        self.combine::<true>(gains, x, out)
    }

    /// Σᵢ gainsᵢ (uᵢ · x) vᵢ: with G = Aᵀ, U = Q and V = P (the B parts), otherwise the
    /// other way round. `x` is zero-padded to the columns' length, and the rows past the real
    /// ones are zero in both factors.
    #[inline(always)]
    fn combine<const FMA: bool>(&self, gains: &[f64; MAX_SHORT], x: &[f64], out: &mut [f64]) {
        let columns = self.columns.iter().zip(gains).take(self.k);
        if self.transposed {
            let mut padded = [0.0; MAX_SHORT];
            padded[..x.len()].copy_from_slice(x);
            let mut sum = [0.0; L];
            for (column, gain) in columns {
                let coefficient = gain * dot::<FMA, MAX_SHORT>(Self::q(column), &padded);
                axpy::<FMA, L>(coefficient, Self::b(column), &mut sum);
            }
            out.copy_from_slice(&sum[..out.len()]);
        } else {
            let mut padded = [0.0; L];
            padded[..x.len()].copy_from_slice(x);
            let mut sum = [0.0; MAX_SHORT];
            for (column, gain) in columns {
                let coefficient = gain * dot::<FMA, L>(Self::b(column), &padded);
                axpy::<FMA, MAX_SHORT>(coefficient, Self::q(column), &mut sum);
            }
            out.copy_from_slice(&sum[..out.len()]);
        }
    }

    /// [`Kernel::solve`] in the build selected for this CPU ([`Build`]).
    fn solve_dispatched(&mut self, max_sweeps: u32) -> Outcome {
        match self.build {
            Build::Portable => self.solve::<false>(max_sweeps),
            // SAFETY: `Build::detect` chose `Avx` only where `is_x86_feature_detected!("avx")`
            // said that the CPU (and the OS) support AVX, the one requirement of `solve_avx`
            // (and `set_build` is only given builds the CPU has).
            #[cfg(target_arch = "x86_64")]
            Build::Avx => unsafe { self.solve_avx(max_sweeps) },
            // SAFETY: likewise for AVX2 and FMA, the requirements of `solve_fma`.
            #[cfg(target_arch = "x86_64")]
            Build::Fma => unsafe { self.solve_fma(max_sweeps) },
        }
    }

    /// [`Kernel::solve`] with AVX enabled: everything it calls is `#[inline(always)]`, so the
    /// whole kernel is compiled for AVX here. AVX's 4-wide registers take a column of six in
    /// two instructions instead of three; the arithmetic is the same operations in the same
    /// order (Rust neither fuses nor reassociates floating-point operations on its own), so the
    /// portable and the AVX build give the same bits.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn solve_avx(&mut self, max_sweeps: u32) -> Outcome {
        self.solve::<false>(max_sweeps)
    }

    /// [`Kernel::solve`] with AVX2 and FMA enabled and its multiply–adds fused ([`mul_add`]).
    /// (AVX-512 with a column of six or eight in one register was slower: ≈ 100 ns more on a 2-vCPU Xeon VM, 2026-12-15.)
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx,avx2,fma")]
    fn solve_fma(&mut self, max_sweeps: u32) -> Outcome {
        self.solve::<true>(max_sweeps)
    }

    /// The SVD of the loaded G from the current warm start in at most `max_sweeps` sweeps, its
    /// multiply–adds fused if `FMA`. On `Unconverged` the state is garbage and must be re-seeded.
    #[inline(always)]
    fn solve<const FMA: bool>(&mut self, max_sweeps: u32) -> Outcome {
        let k = self.k;
        // ‖G‖²_F, also the test for NaN, ∞ and entries beyond ~1e154 (their squares overflow;
        // faer scales for itself), with independent dot products instead of a chain of max.
        let mut frobenius = self.frobenius::<FMA>();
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
            frobenius = self.frobenius::<FMA>();
        }
        // Squared: compared with ‖bⱼ‖², identically in the sweeps and below.
        let negligible = NEGLIGIBLE * NEGLIGIBLE * self.rows as f64 * frobenius;
        self.extrapolate::<FMA>();
        // Every rotation rounds: a Q carried over thousands of steps would drift away from
        // orthogonal (and B = G Q away from G's singular values) without this.
        self.since_reorthogonalized += 1;
        if self.since_reorthogonalized >= REORTHOGONALIZE_EVERY {
            self.since_reorthogonalized = 0;
            self.reorthogonalize_q::<FMA>();
        }
        for column in self.columns.iter_mut().take(k) {
            let (b, q) = Self::b_and_q_mut(column);
            *b = [0.0; L];
            for (g, qij) in self.g.iter().zip(q).take(k) {
                axpy::<FMA, L>(*qij, g, b);
            }
        }
        let Some(sweeps) = self.sweep_until_orthogonal::<FMA>(max_sweeps, negligible) else {
            self.smooth = 0;
            return Outcome::Unconverged;
        };
        self.last_sweeps = sweeps;
        // `norms` holds the squared norms the last sweep tested with (updated through its
        // rotations, if it was predicted to converge), so a column it skipped as negligible is
        // completed here, and every other column passed its orthogonality test (or is
        // predicted to).
        self.sort_descending();
        // Every σ and 1/σ first, in vector registers, instead of a square root and a division
        // per column in turn.
        let sigmas = self.norms.map(f64::sqrt);
        let inverses = sigmas.map(|sigma| 1.0 / sigma);
        for j in 0..k {
            if self.norms[j] <= negligible {
                self.complete::<FMA>(j);
            } else {
                Self::b_mut(&mut self.columns[j])
                    .iter_mut()
                    .for_each(|x| *x *= inverses[j]);
            }
            self.norms[j] = sigmas[j] * unscale;
        }
        Outcome::Converged(sweeps)
    }

    /// Turns Q by the rotation the next solve is expected to need: pair by pair in the sweeps'
    /// order, by the tangent each pair turned over the last solve (its angles summed, a
    /// first-order composition) plus, after two smooth solves, that tangent's change from the
    /// solve before. Along a smooth path the singular vectors turn at a smoothly changing rate,
    /// so the start is off by O(h³) instead of O(h): from the IRB 2000's bench path at 100 Hz
    /// it converges in 2.05 sweeps on average, against 2.98 with the last rotation repeated
    /// alone (`ikd bench --only inproc`). Givens rotations only, so Q stays orthogonal to
    /// rounding.
    /// Not after a cold start, a jump ([`SMOOTH_SWEEPS`]) or a reordering of the singular
    /// values (`sort_descending`).
    #[inline(always)]
    fn extrapolate<const FMA: bool>(&mut self) {
        if self.last_sweeps > SMOOTH_SWEEPS {
            self.smooth = 0;
        }
        match self.smooth {
            // Nothing to repeat: the sweeps' rotations become `turned`.
            0 => {
                self.turned = [0.0; PAIRS];
                self.smooth = 1;
                return;
            }
            // One rotation known, not yet its change: the sweeps' part becomes `change`.
            1 => {
                self.change = [0.0; PAIRS];
                self.smooth = 2;
            }
            _ => {
                for (t, d) in self.turned.iter_mut().zip(&self.change) {
                    *t += d;
                }
            }
        }
        let pairs = self.rounds.as_flattened();
        for (&t, &(i, j)) in self
            .turned
            .iter()
            .zip(pairs)
            .take(self.round_count * MAX_ROUND)
        {
            if t == 0.0 {
                continue;
            }
            let c = cosine_of_tangent::<FMA>(t);
            let (ci, cj) = pair_mut(&mut self.columns, i, j);
            rotate::<FMA, MAX_SHORT>(Self::q_mut(ci), Self::q_mut(cj), c, c * t);
        }
    }

    /// One Björck (Newton–Schulz) step on Q: with QᵀQ = I + E, Q ← Q (I − E/2) has
    /// QᵀQ = I + O(E²). Q is orthogonal to rounding (E ~ 1e-15), so one step leaves it
    /// orthonormal to ~ε; unlike Gram–Schmidt its dot products are independent of each other,
    /// with no chain of square roots and divisions, and every column is corrected from the
    /// uncorrected Q, so that the columns' updates do not wait on each other either. Over all
    /// `MAX_SHORT` columns whatever k, for loops of constant length: a zero column beyond k has
    /// Eⱼⱼ = −1 and stays zero, and adds nothing to the others.
    #[inline(always)]
    fn reorthogonalize_q<const FMA: bool>(&mut self) {
        let mut original: Columns = [[0.0; MAX_SHORT]; MAX_SHORT];
        for (q, column) in original.iter_mut().zip(&self.columns) {
            *q = *Self::q(column);
        }
        let mut e: Columns = [[0.0; MAX_SHORT]; MAX_SHORT];
        for j in 0..MAX_SHORT {
            for i in 0..=j {
                let eij = dot::<FMA, MAX_SHORT>(&original[i], &original[j])
                    - if i == j { 1.0 } else { 0.0 };
                e[j][i] = eij;
                e[i][j] = eij;
            }
        }
        for (column, ej) in self.columns.iter_mut().zip(&e) {
            let qj = Self::q_mut(column);
            for (qi, eij) in original.iter().zip(ej) {
                axpy::<FMA, MAX_SHORT>(-0.5 * eij, qi, qj);
            }
        }
    }

    /// ‖G‖²_F.
    #[inline(always)]
    fn frobenius<const FMA: bool>(&self) -> f64 {
        self.g[..self.k].iter().map(|g| dot::<FMA, L>(g, g)).sum()
    }

    /// One-sided Jacobi sweeps over the columns of B, the same rotations applied to Q; columns
    /// with ‖bⱼ‖² ≤ `negligible` are left alone. Returns the number of sweeps, or `None` if
    /// `max_sweeps` did not suffice; `norms` then holds ‖bⱼ‖², computed at the last sweep's
    /// start and updated through its rotations.
    ///
    /// The last sweep is one that rotated nothing, or one after which the pairs are predicted
    /// orthogonal to within the tolerance: Jacobi converges quadratically, and a sweep whose
    /// rotations all have small angles leaves each pair's relative coupling |γ|/√(αβ)
    /// perturbed only by the later rotations of its columns, each by at most
    /// max(|tan θ|, r)·r, r the largest coupling the sweep met (a rotation of columns i, l
    /// changes γᵢⱼ by −sin θ·γₗⱼ, and |tan θ| ≈ r·√(αᵢ/αₗ) when αₗ ≫ αᵢ). With 2(k − 1) such
    /// rotations at most, the sweep stops when that bound is [`PREDICTION_MARGIN`] below the
    /// tolerance: from a warm start, after the second sweep (couplings ~1e-10), instead of
    /// running a third that would only confirm it. The tests against faer are the arbiter.
    ///
    /// A round at a time, in three passes: its dot products, its rotation angles, then the
    /// rotations. The pairs of a round share no column, so this is exactly the arithmetic of
    /// taking the pairs one after the other, but the angle computations (a division, or two
    /// square roots and two divisions, each waiting on the last) of the round's pairs are
    /// independent of each other and overlap in the CPU, instead of each waiting for the
    /// previous pair's rotation: the sweeps are latency-bound, not arithmetic-bound, at k ≤ 6.
    /// (Each pair's angle and rotation in one pass was no faster at the median and put ≈ 1 % of
    /// `ikd bench`'s IRB 2000 steps at 2.2 µs: the step's p99 went from 1.3–1.9 to 2.1–2.2 µs on a 2-vCPU Xeon VM, 2026-12-15.)
    #[inline(always)]
    fn sweep_until_orthogonal<const FMA: bool>(
        &mut self,
        max_sweeps: u32,
        negligible: f64,
    ) -> Option<u32> {
        let k = self.k;
        // Squared, compared with γ²/(αβ): no square roots on the test.
        let tolerance = self.tolerance * self.tolerance * self.rows as f64;
        for sweep in 1..=max_sweeps {
            // Fresh norms each sweep; within it, the exact updates below.
            self.fresh_norms::<FMA>();
            // For the couplings γ²/(αβ) below: with the norms at the sweep's start, which its
            // rotations change by a relative r² (r the coupling), and without a division per
            // pair (a quarter of a round's time at k = 6).
            let inverse_norms = self.norms.map(|norm| 1.0 / norm);
            let mut rotated = false;
            // The largest γ²/(αβ) and tan²θ of the pairs rotated, for the prediction below.
            let (mut coupling, mut turn) = (0.0f64, 0.0f64);
            for (r, round) in self.rounds[..self.round_count].iter().enumerate() {
                let mut gammas = [0.0; MAX_ROUND];
                for (gamma, &(i, j)) in gammas.iter_mut().zip(round) {
                    *gamma = dot::<FMA, L>(Self::b(&self.columns[i]), Self::b(&self.columns[j]));
                }
                // (tan θ, cos θ) of each pair, None for a pair left alone.
                let mut angles = [None; MAX_ROUND];
                for ((angle, &gamma), &(i, j)) in angles.iter_mut().zip(&gammas).zip(round) {
                    let (alpha, beta) = (self.norms[i], self.norms[j]);
                    // A negligible column (or a zero one) has nothing to orthogonalise.
                    let orthogonal = gamma * gamma <= tolerance * alpha * beta;
                    if alpha > negligible && beta > negligible && !orthogonal {
                        let (t, c) = rotation::<FMA>(beta - alpha, gamma);
                        *angle = Some((t, c));
                        coupling =
                            coupling.max(gamma * gamma * inverse_norms[i] * inverse_norms[j]);
                        turn = turn.max(t * t);
                    }
                }
                let turned = &mut self.turned[r * MAX_ROUND..][..MAX_ROUND];
                let change = &mut self.change[r * MAX_ROUND..][..MAX_ROUND];
                for ((((angle, &gamma), &(i, j)), sum), difference) in angles
                    .iter()
                    .zip(&gammas)
                    .zip(round)
                    .zip(turned)
                    .zip(change)
                {
                    let Some((t, c)) = *angle else { continue };
                    *sum += t;
                    *difference += t;
                    let (ci, cj) = pair_mut(&mut self.columns, i, j);
                    rotate::<FMA, W>(ci, cj, c, c * t);
                    self.norms[i] -= t * gamma;
                    self.norms[j] += t * gamma;
                    rotated = true;
                }
            }
            if !rotated {
                return Some(sweep);
            }
            // Predicted converged: the sweep that would only confirm it is left out. Its norms
            // are the fresh ones it started from, updated exactly through its rotations (each
            // changes them by a relative r², r the coupling, so that recomputing them would
            // move σ by a rounding, not more).
            let left = ((2 * (k - 1)) as f64).powi(2) * turn.max(coupling) * coupling;
            if left <= PREDICTION_MARGIN * tolerance {
                return Some(sweep);
            }
        }
        None
    }

    /// ‖bⱼ‖² of every column into `norms`.
    #[inline(always)]
    fn fresh_norms<const FMA: bool>(&mut self) {
        for (norm, column) in self.norms.iter_mut().zip(&self.columns).take(self.k) {
            let b = Self::b(column);
            *norm = dot::<FMA, L>(b, b);
        }
    }

    /// Orders σ nonincreasing, moving the columns of B and Q along. Selection sort: k ≤ 6 and,
    /// along a trajectory, the order is already right except when two singular values cross.
    #[inline(always)]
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
                self.columns.swap(j, best);
                self.smooth = 0;
            }
        }
    }

    /// Replaces column `j` of P by a unit vector orthogonal to columns `0..j`, which are
    /// orthonormal: the basis vector with the largest component outside their span, projected
    /// out twice (classical Gram–Schmidt twice is orthogonal to rounding).
    #[inline(always)]
    fn complete<const FMA: bool>(&mut self, j: usize) {
        let (done, rest) = self.columns.split_at_mut(j);
        let pj = Self::b_mut(&mut rest[0]);
        let mut best = (0, f64::NEG_INFINITY);
        for r in 0..self.rows {
            let outside = 1.0 - done.iter().map(|c| Self::b(c)[r].powi(2)).sum::<f64>();
            if outside > best.1 {
                best = (r, outside);
            }
        }
        *pj = [0.0; L];
        pj[best.0] = 1.0;
        for _ in 0..2 {
            for p in done.iter().map(Self::b) {
                axpy::<FMA, L>(-dot::<FMA, L>(p, pj), p, pj);
            }
        }
        let inverse = 1.0 / dot::<FMA, L>(pj, pj).sqrt();
        pj.iter_mut().for_each(|x| *x *= inverse);
    }
}

/// Below this |τ| = |2γ/d| the rotation's series below are exact to rounding: their first
/// omitted terms are 5τ⁶/64 (relative, in tan θ) and 69τ⁶/1024 (in cos θ), below 5·10⁻¹⁸ here.
/// Along a trajectory every rotation but a few in a thousand is below it, the first sweep's
/// included (|τ| ~ 10⁻⁴ from a warm start).
const SMALL_ANGLE: f64 = 2e-3;

/// tan θ and cos θ of the rotation that makes two columns with ‖y‖² − ‖x‖² = d and x·y = γ
/// orthogonal: tan 2θ = τ = 2γ/d, the smaller of the two angles (|θ| ≤ π/4, so that columns keep
/// their order from one step to the next).
///
/// With r = √(d² + 4γ²) and w = |d| + r: tan θ = 2γ sign(d) / w and cos θ = √(w / 2r), two
/// square roots and two divisions, each waiting on the one before. For a small angle the series
/// in x = τ², tan θ = τ/2 (1 − x/4 + x²/8) and cos θ = 1 − x/8 + 11x²/128 (in Horner form,
/// two multiply–adds each), need only the division τ = 2γ/d; cos θ is computed from τ, not
/// from tan θ, so that both polynomials start together. Both are accurate to rounding, so the
/// rotation stays orthogonal to rounding (cos²θ (1 + tan²θ) = 1), which is what keeps B's
/// columns and Q orthonormal.
#[inline(always)]
fn rotation<const FMA: bool>(d: f64, gamma: f64) -> (f64, f64) {
    if 2.0 * gamma.abs() < SMALL_ANGLE * d.abs() {
        let tau = 2.0 * gamma / d;
        let x = tau * tau;
        let t = (0.5 * tau) * mul_add::<FMA>(x, mul_add::<FMA>(x, 0.125, -0.25), 1.0);
        let c = mul_add::<FMA>(x, mul_add::<FMA>(x, 11.0 / 128.0, -0.125), 1.0);
        (t, c)
    } else {
        let r = (d * d + 4.0 * gamma * gamma).sqrt();
        let w = d.abs() + r;
        (2.0 * gamma * 1f64.copysign(d) / w, (w / (2.0 * r)).sqrt())
    }
}

/// cos θ = 1/√(1 + t²) of a rotation with tan θ = t: for |t| below [`SMALL_ANGLE`] its series
/// 1 − t²/2 + 3t⁴/8 (first omitted term 5t⁶/16, below 2·10⁻¹⁷ there), so that c²(1 + t²) = 1
/// to rounding either way.
#[inline(always)]
fn cosine_of_tangent<const FMA: bool>(t: f64) -> f64 {
    let x = t * t;
    if t.abs() < SMALL_ANGLE {
        mul_add::<FMA>(x, mul_add::<FMA>(x, 0.375, -0.5), 1.0)
    } else {
        1.0 / (1.0 + x).sqrt()
    }
}

/// The exact power of two 2⁻ᵉ with `largest · 2⁻ᵉ` in [½, 1), and 2ᵉ. A zero or subnormal
/// `largest` (an all-but-zero matrix) is left unscaled: every column is then negligible.
#[inline(always)]
fn power_of_two_scale(largest: f64) -> (f64, f64) {
    if largest < f64::MIN_POSITIVE {
        return (1.0, 1.0);
    }
    let exponent = ((largest.to_bits() >> 52) & 0x7ff) as i32 - 1022;
    (2f64.powi(-exponent), 2f64.powi(exponent))
}

/// All pairs (i < j) of `k` columns as the rounds of a round-robin tournament (the circle
/// method; an odd k gets a bye each round): within a round no two pairs share a column.
/// Returns the rounds and their number; each round is padded to `MAX_ROUND` pairs with
/// `(MAX_SHORT − 1, MAX_SHORT − 1)`, a column beyond k (so only for k < `MAX_SHORT`), which is
/// zero and never rotated.
fn round_robin(k: usize) -> ([[(usize, usize); MAX_ROUND]; MAX_SHORT], usize) {
    let players = k.next_multiple_of(2);
    let mut circle = [0; MAX_SHORT];
    for (p, c) in circle.iter_mut().enumerate() {
        *c = p;
    }
    let mut rounds = [[(MAX_SHORT - 1, MAX_SHORT - 1); MAX_ROUND]; MAX_SHORT];
    for round in rounds.iter_mut().take(players.saturating_sub(1)) {
        let mut count = 0;
        for p in 0..players / 2 {
            let (a, b) = (circle[p], circle[players - 1 - p]);
            if a < k && b < k {
                round[count] = (a.min(b), a.max(b));
                count += 1;
            }
        }
        circle[1..players].rotate_right(1);
    }
    (rounds, players.saturating_sub(1))
}

/// Columns `i < j` of `columns`, both mutable.
#[inline(always)]
fn pair_mut<T>(columns: &mut [T], i: usize, j: usize) -> (&mut T, &mut T) {
    let (left, right) = columns.split_at_mut(j);
    (&mut left[i], &mut right[0])
}

/// Dot product with two accumulators (N is even), so that the additions do not wait on each
/// other; N is a constant, so the loop unrolls. The FMA build takes [`fused::dot`] instead.
#[inline(always)]
fn dot<const FMA: bool, const N: usize>(x: &[f64; N], y: &[f64; N]) -> f64 {
    #[cfg(target_arch = "x86_64")]
    if FMA {
        // SAFETY: `FMA` is true only in the kernel compiled for AVX2 and FMA
        // (`Kernel::solve_fma`), which runs only on CPUs that have both (`Build::detect`).
        return unsafe { fused::dot(x, y) };
    }
    let mut acc = [0.0; 2];
    for (a, b) in x.chunks_exact(2).zip(y.chunks_exact(2)) {
        acc[0] = mul_add::<FMA>(a[0], b[0], acc[0]);
        acc[1] = mul_add::<FMA>(a[1], b[1], acc[1]);
    }
    acc[0] + acc[1]
}

/// The FMA build's vector operations in explicit 4-wide and 2-wide registers. The compiler
/// does not vectorise the portable dot product's reduction by itself (its order is fixed),
/// and at these lengths its scalar loads and adds were a third of the kernel's instructions;
/// here lanes sum entries i ≡ l (mod 4), then pairwise: another rounding order than the
/// portable build's, as accurate (every sum still has at most N terms). `axpy` and `rotate`
/// are the portable operations with the multiply–adds fused, lane for lane.
#[cfg(target_arch = "x86_64")]
mod fused {
    use std::arch::x86_64::*;

    #[inline]
    #[target_feature(enable = "avx,avx2,fma")]
    pub(super) fn dot<const N: usize>(x: &[f64; N], y: &[f64; N]) -> f64 {
        const { assert!(N.is_multiple_of(2)) };
        let (x, y) = (x.as_ptr(), y.as_ptr());
        let mut i = 0;
        let mut wide = _mm256_setzero_pd();
        while i + 4 <= N {
            // SAFETY: i + 4 ≤ N: four entries of each array.
            let (a, b) = unsafe { (_mm256_loadu_pd(x.add(i)), _mm256_loadu_pd(y.add(i))) };
            wide = _mm256_fmadd_pd(a, b, wide);
            i += 4;
        }
        let mut narrow = _mm_add_pd(_mm256_castpd256_pd128(wide), _mm256_extractf128_pd(wide, 1));
        if i + 2 <= N {
            // SAFETY: i + 2 ≤ N: two entries of each array.
            let (a, b) = unsafe { (_mm_loadu_pd(x.add(i)), _mm_loadu_pd(y.add(i))) };
            narrow = _mm_fmadd_pd(a, b, narrow);
        }
        _mm_cvtsd_f64(_mm_add_sd(narrow, _mm_unpackhi_pd(narrow, narrow)))
    }

    /// `y ← fma(a, x, y)`, entry by entry.
    #[inline]
    #[target_feature(enable = "avx,avx2,fma")]
    pub(super) fn axpy<const N: usize>(a: f64, x: &[f64; N], y: &mut [f64; N]) {
        const { assert!(N.is_multiple_of(2)) };
        let (x, y) = (x.as_ptr(), y.as_mut_ptr());
        let mut i = 0;
        while i + 4 <= N {
            // SAFETY: i + 4 ≤ N: four entries of each array.
            unsafe {
                let r = _mm256_fmadd_pd(
                    _mm256_set1_pd(a),
                    _mm256_loadu_pd(x.add(i)),
                    _mm256_loadu_pd(y.add(i)),
                );
                _mm256_storeu_pd(y.add(i), r);
            }
            i += 4;
        }
        if i + 2 <= N {
            // SAFETY: i + 2 ≤ N: two entries of each array.
            unsafe {
                let r = _mm_fmadd_pd(
                    _mm_set1_pd(a),
                    _mm_loadu_pd(x.add(i)),
                    _mm_loadu_pd(y.add(i)),
                );
                _mm_storeu_pd(y.add(i), r);
            }
        }
    }

    /// `(x, y) ← (fma(c, x, −s y), fma(s, x, c y))`, entry by entry: the portable build's
    /// `rotate` with its multiply–adds fused.
    #[inline]
    #[target_feature(enable = "avx,avx2,fma")]
    pub(super) fn rotate<const N: usize>(x: &mut [f64; N], y: &mut [f64; N], c: f64, s: f64) {
        const { assert!(N.is_multiple_of(2)) };
        let (x, y) = (x.as_mut_ptr(), y.as_mut_ptr());
        let mut i = 0;
        while i + 4 <= N {
            // SAFETY: i + 4 ≤ N: four entries of each array.
            unsafe {
                let (a, b) = (_mm256_loadu_pd(x.add(i)), _mm256_loadu_pd(y.add(i)));
                let (c, s) = (_mm256_set1_pd(c), _mm256_set1_pd(s));
                _mm256_storeu_pd(x.add(i), _mm256_fmsub_pd(c, a, _mm256_mul_pd(s, b)));
                _mm256_storeu_pd(y.add(i), _mm256_fmadd_pd(s, a, _mm256_mul_pd(c, b)));
            }
            i += 4;
        }
        if i + 2 <= N {
            // SAFETY: i + 2 ≤ N: two entries of each array.
            unsafe {
                let (a, b) = (_mm_loadu_pd(x.add(i)), _mm_loadu_pd(y.add(i)));
                let (c, s) = (_mm_set1_pd(c), _mm_set1_pd(s));
                _mm_storeu_pd(x.add(i), _mm_fmsub_pd(c, a, _mm_mul_pd(s, b)));
                _mm_storeu_pd(y.add(i), _mm_fmadd_pd(s, a, _mm_mul_pd(c, b)));
            }
        }
    }
}

/// `a b + c`: fused (one rounding) in the FMA build, two roundings otherwise. With `FMA` it
/// belongs inside [`Kernel::solve_fma`], where it is one instruction (elsewhere, as in a test,
/// `mul_add` is a call into libm: correct, but slow).
#[inline(always)]
fn mul_add<const FMA: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FMA {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

/// `y ← y + a x`. The FMA build takes [`fused::axpy`] (the same operations, in registers
/// it chooses).
#[inline(always)]
fn axpy<const FMA: bool, const N: usize>(a: f64, x: &[f64; N], y: &mut [f64; N]) {
    #[cfg(target_arch = "x86_64")]
    if FMA {
        // SAFETY: as in `dot`.
        return unsafe { fused::axpy(a, x, y) };
    }
    y.iter_mut()
        .zip(x)
        .for_each(|(yi, xi)| *yi = mul_add::<FMA>(a, *xi, *yi));
}

/// `(x, y) ← (c x − s y, s x + c y)`. The FMA build takes [`fused::rotate`] (the same
/// operations, so the same bits, in registers it chooses).
#[inline(always)]
fn rotate<const FMA: bool, const N: usize>(x: &mut [f64; N], y: &mut [f64; N], c: f64, s: f64) {
    #[cfg(target_arch = "x86_64")]
    if FMA {
        // SAFETY: as in `dot`.
        return unsafe { fused::rotate(x, y, c, s) };
    }
    for (xi, yi) in x.iter_mut().zip(y.iter_mut()) {
        let (a, b) = (*xi, *yi);
        *xi = mul_add::<FMA>(c, a, -(s * b));
        *yi = mul_add::<FMA>(s, a, c * b);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The small-angle series against the closed form, up to the threshold and down to tiny
    /// angles, in both builds: the same angle to rounding, and an orthogonal rotation
    /// (cos²θ (1 + tan²θ) = 1).
    #[test]
    fn small_angle_series_are_exact_to_rounding() {
        let eps = f64::EPSILON;
        let linear = (0..=1000).map(|i| SMALL_ANGLE * (f64::from(i) / 1000.0) * 0.999_999);
        let tiny = (8..=20).map(|e| 10f64.powi(-e) * 0.999_999);
        for tau in linear.chain(tiny) {
            for tau in [tau, -tau] {
                // d = 1, γ = τ/2.
                for (t, c) in [
                    rotation::<false>(1.0, 0.5 * tau),
                    rotation::<true>(1.0, 0.5 * tau),
                ] {
                    let r = (1.0 + tau * tau).sqrt();
                    let (exact_t, exact_c) = (tau / (1.0 + r), ((1.0 + r) / (2.0 * r)).sqrt());
                    assert!(
                        (t - exact_t).abs() <= 2.0 * eps * exact_t.abs(),
                        "τ = {tau:e}"
                    );
                    assert!((c - exact_c).abs() <= 2.0 * eps, "τ = {tau:e}");
                    assert!(
                        (c * c * (1.0 + t * t) - 1.0).abs() <= 4.0 * eps,
                        "τ = {tau:e}"
                    );
                }
            }
        }
    }

    /// Every kernel size, wide and tall.
    const SHAPES: [(usize, usize); 7] = [(6, 6), (5, 5), (3, 12), (6, 7), (7, 6), (16, 6), (2, 2)];

    /// One step's outcome and factors (U, σ, V).
    type Step = (Outcome, Mat<f64>, Col<f64>, Mat<f64>);

    /// The kernel in `build` along a smooth path of m×n matrices, one of whose rows is small
    /// (a spread of singular values), from a cold start.
    fn smooth_path(m: usize, n: usize, build: Build) -> Vec<Step> {
        let mut jacobi = Jacobi::new(m, n).unwrap();
        jacobi.set_build(build);
        let k = m.min(n);
        (0..100)
            .map(|step| {
                let t = 0.01 * f64::from(step);
                let a = Mat::from_fn(m, n, |r, c| {
                    ((1.3 * r as f64 + 0.7 * c as f64 + t).sin() + 0.1 * (r * c) as f64)
                        * if r == 0 { 1e-3 } else { 1.0 }
                });
                jacobi.load(a.as_ref());
                let outcome = jacobi.solve(if step == 0 { 40 } else { 6 });
                assert!(
                    matches!(outcome, Outcome::Converged(_)),
                    "{m}×{n} {build:?}"
                );
                let (mut u, mut s, mut v) = (Mat::zeros(m, k), Col::zeros(k), Mat::zeros(n, k));
                jacobi.write(&mut u, &mut s, &mut v);
                (outcome, u, s, v)
            })
            .collect()
    }

    /// A loosened tolerance ([`Jacobi::set_tolerance`]) stops the sweeps sooner, and its
    /// factors are still an SVD to about that tolerance: U and V orthonormal and U Σ Vᵀ = A
    /// within 10·tolerance·σ₁, σ within that of faer's. Set back to ε, the kernel is exact
    /// again (1e-13).
    #[test]
    fn a_loosened_tolerance_gives_factors_to_that_tolerance_in_fewer_sweeps() {
        let mut total = [0u32; 2];
        for (m, n) in SHAPES {
            let k = m.min(n);
            let matrices: Vec<Mat<f64>> = (0..20)
                .map(|i| {
                    Mat::from_fn(m, n, |r, c| {
                        (1.7 * r as f64 + 0.9 * c as f64 + 0.37 * i as f64).sin()
                            + 0.2 * ((r + 2 * c + i) % 5) as f64
                    })
                })
                .collect();
            let mut sweeps = [0u32; 2];
            for (which, tolerance) in [(0, f64::EPSILON), (1, 1e-5), (0, f64::EPSILON)] {
                let mut jacobi = Jacobi::new(m, n).unwrap();
                jacobi.set_tolerance(tolerance);
                let bound = tolerance.max(1e-13) * 10.0;
                sweeps[which] = 0;
                for a in &matrices {
                    jacobi.seed_identity();
                    jacobi.load(a.as_ref());
                    let Outcome::Converged(used) = jacobi.solve(40) else {
                        panic!("{m}×{n} at {tolerance:e}: not converged");
                    };
                    sweeps[which] += used;
                    let (mut u, mut s, mut v) = (Mat::zeros(m, k), Col::zeros(k), Mat::zeros(n, k));
                    jacobi.write(&mut u, &mut s, &mut v);
                    let reference = a.as_ref().singular_values().unwrap();
                    let scale = reference[0];
                    for i in 0..k {
                        assert!((s[i] - reference[i]).abs() <= bound * scale, "{m}×{n} σ{i}");
                    }
                    let mut product = u.clone();
                    for j in 0..k {
                        product.col_mut(j).iter_mut().for_each(|x| *x *= s[j]);
                    }
                    let residual = &product * v.transpose() - a;
                    assert!(residual.norm_max() <= bound * scale, "{m}×{n} U Σ Vᵀ − A");
                    for (f, name) in [(&u, "U"), (&v, "V")] {
                        let defect = f.transpose() * f - Mat::<f64>::identity(k, k);
                        assert!(defect.norm_max() <= bound, "{m}×{n} {name}ᵀ{name} − I");
                    }
                }
            }
            // A 2×2 is diagonal after one rotation, at any tolerance.
            assert!(sweeps[1] <= sweeps[0], "{m}×{n}: {sweeps:?} sweeps");
            total[0] += sweeps[0];
            total[1] += sweeps[1];
        }
        assert!(total[1] < total[0], "{total:?} sweeps");
    }

    /// `combine` is V diag(g) Uᵀ x, computed here from the written factors with faer, for every
    /// shape (wide ones take U from Q, tall ones from P) and in every build this CPU has.
    #[test]
    fn combine_is_v_diag_g_u_transpose_x() {
        let mut builds = vec![Build::Portable];
        #[cfg(target_arch = "x86_64")]
        builds.push(Build::detect());
        for build in builds {
            for (m, n) in SHAPES {
                let k = m.min(n);
                let a = Mat::from_fn(m, n, |r, c| (1.1 * r as f64 + 0.6 * c as f64).sin() + 0.1);
                let mut jacobi = Jacobi::new(m, n).unwrap();
                jacobi.set_build(build);
                jacobi.seed_identity();
                jacobi.load(a.as_ref());
                assert!(matches!(jacobi.solve(40), Outcome::Converged(_)));
                let (mut u, mut s, mut v) = (Mat::zeros(m, k), Col::zeros(k), Mat::zeros(n, k));
                jacobi.write(&mut u, &mut s, &mut v);
                let gains: [f64; MAX_SHORT] = std::array::from_fn(|i| 0.5 + i as f64);
                let x = Col::from_fn(m, |r| 0.3 * r as f64 - 0.7);
                let mut coefficients = u.transpose() * &x;
                for i in 0..k {
                    coefficients[i] *= gains[i];
                }
                let expected = &v * &coefficients;
                let mut out = vec![f64::NAN; n];
                let x: Vec<f64> = x.iter().copied().collect();
                jacobi.combine(&gains, &x, &mut out);
                for (j, value) in out.iter().enumerate() {
                    let scale = expected.norm_max();
                    assert!(
                        (value - expected[j]).abs() <= 1e-13 * scale,
                        "{m}×{n} {build:?}: entry {j} {value} against {}",
                        expected[j]
                    );
                }
            }
        }
    }

    /// The AVX build of the kernel computes the same bits as the portable one, so every check
    /// of either holds for both.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx_and_portable_builds_agree_bit_for_bit() {
        if !std::arch::is_x86_feature_detected!("avx") {
            return;
        }
        for (m, n) in SHAPES {
            assert!(
                smooth_path(m, n, Build::Avx) == smooth_path(m, n, Build::Portable),
                "{m}×{n}"
            );
        }
    }

    /// The FMA build rounds differently, so it is not the portable one's bits, but it is the
    /// same decomposition to rounding: σ to 1e-14·σ₁ (≈ 50 ε) and the singular vectors of
    /// separated singular values (relative gap ≥ 1e-2) to 1e-12, up to sign. (Each build is
    /// also checked against faer on its own, in tests/svd_warm.rs.)
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn fma_and_portable_builds_agree_to_rounding() {
        if !(std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma"))
        {
            return;
        }
        for (m, n) in SHAPES {
            let fused = smooth_path(m, n, Build::Fma);
            let portable = smooth_path(m, n, Build::Portable);
            for (step, (f, p)) in fused.iter().zip(&portable).enumerate() {
                let (s, sp) = (&f.2, &p.2);
                let k = s.nrows();
                for i in 0..k {
                    let context = format!("{m}×{n} step {step} σ{i}");
                    assert!((s[i] - sp[i]).abs() <= 1e-14 * sp[0], "{context}");
                    let gap = (0..k)
                        .filter(|&j| j != i)
                        .map(|j| (sp[i] - sp[j]).abs())
                        .fold(f64::INFINITY, f64::min);
                    if gap < 1e-2 * sp[0] {
                        continue;
                    }
                    for (x, y) in [(&f.1, &p.1), (&f.3, &p.3)] {
                        let cosine = (x.col(i).transpose() * y.col(i)).abs();
                        assert!(cosine >= 1.0 - 1e-12, "{context}: |cos| = {cosine}");
                    }
                }
            }
        }
    }
}
