//! A reusable, allocation-free thin SVD of an m×n matrix: faer's bidiagonal SVD, or the
//! warm-started Jacobi SVD of [`crate::jacobi`] with faer as its cold start and fallback (or
//! started from Q = I, for a result that depends on its matrix alone at Jacobi's speed).

use crate::jacobi::{Build, Jacobi, Outcome};
use crate::MAX_TASK_ROWS;
use dyn_stack::{MemBuffer, MemStack};
use faer::linalg::svd::{svd, svd_scratch, ComputeSvdVectors, SvdError};
use faer::{Col, ColRef, Mat, MatRef, Par};

/// Sweep bound of a warm start. Along a control trajectory the warm start converges in two
/// sweeps (up to four on entering the singular region, where the weighting starts to move);
/// from an unrelated start (a jump to a new configuration) Jacobi needs 4–6, so most jumps still converge within the bound, to the same accuracy, and faster
/// than faer. The bound caps what a hopeless start costs before the fallback.
const MAX_SWEEPS: u32 = 6;
/// Sweep bound of a start from Q = I ([`Svd::start_from_identity`]), which has no
/// information to start from.
const MAX_IDENTITY_SWEEPS: u32 = 12;

/// How [`Svd::compute`] decomposes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum SvdMethod {
    /// faer's bidiagonal SVD every time: the reference.
    Faer,
    /// One-sided Jacobi warm-started from the previous decomposition's vectors; faer for the
    /// first decomposition and whenever the warm start does not converge within the sweep
    /// bound. Same factors as faer to rounding (up to the signs of singular-vector pairs and the
    /// basis chosen within repeated singular values). Matrices beyond min(m, n) ≤ 6,
    /// max(m, n) ≤ 16 (larger than any task Jacobian ikd serves) always use faer.
    #[default]
    Warm,
}

/// What an [`Svd`] has done since it was made: how often the warm start worked.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SvdStats {
    /// Decompositions by faer with no warm start tried (the method is Faer, or there was no
    /// previous decomposition to start from).
    pub cold: u64,
    /// Decompositions by the Jacobi SVD, warm-started or from Q = I
    /// ([`Svd::start_from_identity`]).
    pub warm: u64,
    /// Warm starts abandoned for faer: not converged within the sweep bound.
    pub fallbacks: u64,
    /// Sweeps of the successful warm decompositions (mean = sweeps / warm); none for a matrix
    /// identical to the previous one, whose factors are kept (and counted as warm).
    pub sweeps: u64,
}

impl std::ops::Add for SvdStats {
    type Output = Self;
    fn add(self, other: Self) -> Self {
        Self {
            cold: self.cold + other.cold,
            warm: self.warm + other.warm,
            fallbacks: self.fallbacks + other.fallbacks,
            sweeps: self.sweeps + other.sweeps,
        }
    }
}

/// The columns of a factor, each a slice: the kernel's arrays, or faer's matrix. Taken once
/// per stage, so that a column costs an offset, not a matrix view (which costs more than the
/// column's arithmetic at these sizes).
#[derive(Clone, Copy)]
pub(crate) enum Columns<'a> {
    /// Column i is `data[i · stride ..][.. len]`.
    Flat(crate::jacobi::FlatColumns<'a>),
    Owned(MatRef<'a, f64>),
}

impl<'a> Columns<'a> {
    #[inline]
    pub(crate) fn col(&self, i: usize) -> &'a [f64] {
        match self {
            Columns::Flat(flat) => flat.col(i),
            Columns::Owned(m) => m
                .col(i)
                .try_as_col_major()
                .expect("an owned matrix has contiguous columns")
                .as_slice(),
        }
    }
}

/// Thin SVD `A = U diag(s) Vᵀ` with U m×k, V n×k orthonormal, k = min(m, n), s nonincreasing
/// and nonnegative. All storage is sized in [`Svd::new`]; [`Svd::compute`] reuses it, so a
/// decomposition allocates nothing.
pub struct Svd {
    u: Mat<f64>,
    s: Col<f64>,
    v: Mat<f64>,
    method: SvdMethod,
    /// The warm method's kernel, if this shape has one.
    jacobi: Option<Jacobi>,
    /// Whether `jacobi` holds the vectors of a previous decomposition of this matrix (always
    /// false without a kernel).
    warm_ready: bool,
    /// Whether the warm start in `jacobi` is Q = I ([`Svd::start_from_identity`]).
    from_identity: bool,
    /// Whether the factors of the last matrix given are known (the last compute succeeded).
    factors_valid: bool,
    /// Whether those factors are in `jacobi` (the last decomposition was warm) rather than in
    /// u, s, v. [`Svd::u`], [`Svd::s`] and [`Svd::v`] then view the kernel's arrays, so that a
    /// warm decomposition copies nothing out.
    in_kernel: bool,
    stats: SvdStats,
    /// The warm method's orthogonality tolerance ([`Svd::set_tolerance`]).
    tolerance: f64,
    scratch: MemBuffer,
}

impl std::fmt::Debug for Svd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Svd")
            .field("method", &self.method)
            .field("s", &self.s)
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

impl Svd {
    pub fn new(rows: usize, cols: usize, method: SvdMethod) -> Self {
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
            method,
            jacobi: Jacobi::new(rows, cols),
            warm_ready: false,
            from_identity: false,
            factors_valid: false,
            in_kernel: false,
            stats: SvdStats::default(),
            tolerance: f64::EPSILON,
            scratch: MemBuffer::new(req),
        }
    }

    pub fn method(&self) -> SvdMethod {
        self.method
    }

    /// Switches method; the next warm decomposition starts cold.
    pub fn set_method(&mut self, method: SvdMethod) {
        self.method = method;
        self.start_cold();
    }

    /// Forgets the previous decomposition: the next one starts cold, so that its result
    /// depends on its matrix alone.
    pub fn start_cold(&mut self) {
        self.warm_ready = false;
        self.from_identity = false;
        self.factors_valid = false;
    }

    /// Forgets the previous decomposition, like [`Svd::start_cold`], but the next warm
    /// decomposition runs Jacobi from Q = I instead of faer: its result too depends on its
    /// matrix alone, and from no start at all the kernel converges in 5–6 sweeps at robot
    /// Jacobians, about 4× faster than faer at these sizes. faer if it does not converge within
    /// its sweep bound; with the faer method, or a shape without a kernel, the same as
    /// [`Svd::start_cold`].
    pub fn start_from_identity(&mut self) {
        self.start_cold();
        if let (SvdMethod::Warm, Some(jacobi)) = (self.method, self.jacobi.as_mut()) {
            jacobi.seed_identity();
            self.warm_ready = true;
            self.from_identity = true;
        }
    }

    /// The warm method's orthogonality tolerance from the next decomposition on (see
    /// `Jacobi::set_tolerance`; `f64::EPSILON` is the exact default). A changed tolerance
    /// decomposes the next matrix even if it equals the last one.
    pub fn set_tolerance(&mut self, tolerance: f64) {
        if let Some(jacobi) = self.jacobi.as_mut() {
            jacobi.set_tolerance(tolerance);
        }
        if tolerance != self.tolerance {
            self.tolerance = tolerance;
            self.factors_valid = false;
        }
    }

    pub fn stats(&self) -> SvdStats {
        self.stats
    }

    /// Makes the warm method run the portable (baseline) build of its kernel instead of the
    /// one this CPU selects (with FMA, where it has it: other bits, see `jacobi`), so that
    /// tests can check both builds against faer on one machine. Not for anything else.
    #[doc(hidden)]
    pub fn use_portable_kernel(&mut self) {
        if let Some(jacobi) = self.jacobi.as_mut() {
            jacobi.set_build(Build::Portable);
        }
    }

    /// Decomposes `a` (m×n as given to [`Svd::new`]). With the warm method, the same matrix as
    /// last time keeps its factors, bit for bit: a caller that steps one input twice gets one
    /// answer, as from faer, instead of two that differ by the rounding of the warm start.
    pub fn compute(&mut self, a: MatRef<'_, f64>) -> Result<(), SvdError> {
        let result = self.decompose(a);
        self.factors_valid = result.is_ok();
        result
    }

    fn decompose(&mut self, a: MatRef<'_, f64>) -> Result<(), SvdError> {
        match self.jacobi.as_mut() {
            Some(jacobi) if self.method == SvdMethod::Warm => {
                if jacobi.load(a) && self.factors_valid {
                    self.stats.warm += 1;
                    return Ok(());
                }
                if self.warm_ready {
                    let bound = match self.from_identity {
                        true => MAX_IDENTITY_SWEEPS,
                        false => MAX_SWEEPS,
                    };
                    self.from_identity = false;
                    match jacobi.solve(bound) {
                        Outcome::Converged(sweeps) => {
                            self.in_kernel = true;
                            self.stats.warm += 1;
                            self.stats.sweeps += u64::from(sweeps);
                            return Ok(());
                        }
                        Outcome::Unconverged => self.stats.fallbacks += 1,
                    }
                } else {
                    self.stats.cold += 1;
                }
            }
            _ => self.stats.cold += 1,
        }
        self.warm_ready = false;
        self.in_kernel = false;
        svd(
            a,
            self.s.as_mut().as_diagonal_mut(),
            Some(self.u.as_mut()),
            Some(self.v.as_mut()),
            Par::Seq,
            MemStack::new(&mut self.scratch),
            Default::default(),
        )?;
        if let (SvdMethod::Warm, Some(jacobi)) = (self.method, self.jacobi.as_mut()) {
            jacobi.seed(self.u.as_ref(), self.v.as_ref());
            self.warm_ready = true;
        }
        Ok(())
    }

    /// Makes the next warm decomposition start from `other`'s last vectors (same shape), for a
    /// matrix that has just become close to `other`'s: the weighted Jacobian W(σ̂)J on entering
    /// the singular region, where W(σ̂) starts from W₀. Does nothing if `other` has none.
    pub fn warm_start_from(&mut self, other: &Svd) {
        if let (SvdMethod::Warm, true, Some(mine), Some(theirs)) = (
            self.method,
            other.warm_ready,
            self.jacobi.as_mut(),
            other.jacobi.as_ref(),
        ) {
            // Seeding overwrites the kernel's vectors: keep this decomposition's factors.
            if self.in_kernel {
                mine.write(&mut self.u, &mut self.s, &mut self.v);
                self.in_kernel = false;
            }
            mine.seed_from(theirs);
            self.warm_ready = true;
            self.from_identity = false;
        }
    }

    /// U, m×k.
    pub fn u(&self) -> MatRef<'_, f64> {
        match self.kernel() {
            Some(jacobi) => jacobi.factors().0,
            None => self.u.as_ref(),
        }
    }
    /// The singular values, nonincreasing.
    pub fn s(&self) -> ColRef<'_, f64> {
        ColRef::from_slice(self.singular_values())
    }
    /// V, n×k.
    pub fn v(&self) -> MatRef<'_, f64> {
        match self.kernel() {
            Some(jacobi) => jacobi.factors().1,
            None => self.v.as_ref(),
        }
    }

    /// The columns of U (m entries each), as slices.
    #[inline]
    pub(crate) fn u_columns(&self) -> Columns<'_> {
        match self.kernel() {
            Some(jacobi) => Columns::Flat(jacobi.u_columns()),
            None => Columns::Owned(self.u.as_ref()),
        }
    }
    /// The columns of V (n entries each), as slices.
    #[inline]
    pub(crate) fn v_columns(&self) -> Columns<'_> {
        match self.kernel() {
            Some(jacobi) => Columns::Flat(jacobi.v_columns()),
            None => Columns::Owned(self.v.as_ref()),
        }
    }

    /// V diag(`gains`) Uᵀ `x` into `out` (n entries), `gains` those of the singular values in
    /// order (the rest ignored): the SVD form of a DLS step. In the kernel's vector code when
    /// it holds the factors (its build's rounding), otherwise each uᵢ · x and each entry of
    /// the sum over i added in order.
    pub(crate) fn combine(&self, gains: &[f64; MAX_TASK_ROWS], x: &[f64], out: &mut [f64]) {
        if let Some(jacobi) = self.kernel() {
            return jacobi.combine(gains, x, out);
        }
        let (u, v) = (self.u_columns(), self.v_columns());
        out.fill(0.0);
        for (i, gain) in gains.iter().take(self.s.nrows()).enumerate() {
            let coefficient = gain * dot(u.col(i), x);
            for (o, x) in out.iter_mut().zip(v.col(i)) {
                *o += coefficient * x;
            }
        }
    }

    /// The smallest singular value.
    pub fn smallest(&self) -> f64 {
        let s = self.singular_values();
        s[s.len() - 1]
    }

    /// The singular values as a slice.
    pub(crate) fn singular_values(&self) -> &[f64] {
        match self.kernel() {
            Some(jacobi) => jacobi.singular_values(),
            None => self
                .s
                .try_as_col_major()
                .expect("an owned column is contiguous")
                .as_slice(),
        }
    }

    /// The kernel, if it holds the factors.
    #[inline]
    fn kernel(&self) -> Option<&Jacobi> {
        self.jacobi.as_ref().filter(|_| self.in_kernel)
    }
}

/// x · y, summed in order.
pub(crate) fn dot(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).fold(0.0, |sum, (a, b)| sum + a * b)
}
