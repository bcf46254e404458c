//! Pose IK: joint positions within limits that bring the tip to a target pose, by iterating
//! the weighted DLS step (the same stages as [`Solver::step`]) on the pose error.
//!
//! One attempt, from the seed or from a random q:
//! 1. evaluate FK and J at q; the error twist `[p* − p; θa]` (base axes) projected on the
//!    task's components is the step's δx, and its linear and angular norms are the position
//!    and rotation errors: below the tolerance, the attempt has converged;
//! 2. if the error grew since the last accepted q, go back and take half the last δq
//!    (at most [`MAX_HALVINGS`] halvings in a row): the step-size control;
//! 3. otherwise accept q and step: σ̂, the singular-region λ and W, and the weighted DLS δq,
//!    as in a served step; so iterations cross singular configurations damped instead of
//!    taking the pseudo-inverse's huge steps. λ and W's departure from W₀ are scaled by
//!    min(1, ‖e‖/ε), so that near the target the last iterations converge quadratically in
//!    every component, a weighted one too. Where the normal equations (J̃J̃ᵀ + λ²I) are
//!    certified well conditioned, σ̂ and δq come from them (module `normal_step`: the same
//!    δq to about 1e-8 at a fraction of the cost); elsewhere from the SVD of W₀J, as in a
//!    served step;
//! 4. joints at a bound that δq pushes further out are taken out of J (their columns
//!    zeroed) and δq is solved again, so that the other joints make up for them: clipping
//!    alone would leave the arm pressed against the limit (KDL NR_JL's failure);
//! 5. δq is scaled uniformly to at most [`MAX_JOINT_STEP`] per joint, then clipped into the
//!    ranges; continuous joints are wrapped into (−π, π].
//!
//! An attempt whose error has not fallen below [`STALL_RATIO`] times what it was
//! [`STALL_WINDOW`] accepted iterations before, or that has run `max_iterations`, is abandoned
//! for a restart, until the time budget or `max_restarts` is spent. The first
//! [`TABLE_RESTARTS`] restarts start from the solver's seed-table entries whose tips are
//! nearest the target (module `seeds`), the later ones at uniform random joint positions. The table
//! is drawn by a fixed generator, the random sequence is seeded from the request (target and
//! seed), and each attempt starts its Jacobi SVD from Q = I instead of from the
//! decompositions before it ([`Workspace::start_from_identity`]), so the same request gives
//! the same answer; only a search the budget cuts short depends on the machine's speed.

mod normal_step;
mod random;
mod seeds;

pub(crate) use seeds::SeedTable;
pub use seeds::{SEED_TABLE_SIZE, TABLE_RESTARTS};

use crate::normal::NormalEquations;
use crate::{JointLimits, SolveError, Solver, StepInput, StepSettings, Workspace, MAX_JOINTS};
use ikd_model::{Motion, Pose, MAX_TASK_ROWS, ROTATION_TOLERANCE};
use random::SplitMix64;
use seeds::Nearest;
use std::f64::consts::PI;
use std::time::{Duration, Instant};

/// Most halvings of one step before a worse q is accepted anyway (half the step). Each
/// halving is an iteration (FK and J at the trial q); where half the step does not reduce the
/// error either, further halvings mostly cost iterations, and the next step, taken from the
/// accepted q, is the better correction.
pub const MAX_HALVINGS: u32 = 1;
/// Largest change of one joint in one iteration (rad or m), or half its range if smaller.
pub const MAX_JOINT_STEP: f64 = 1.0;
/// Largest change of one joint in one iteration by the null-space objectives (rad or m).
pub const MAX_NULL_STEP: f64 = 0.1;
/// The relative orthogonality to which an iteration's Jacobi SVD converges, instead of the
/// served step's f64::EPSILON: the factors are those of a matrix about 1e-5 (relative) from J,
/// so δq is within about that of the exact step's. A search step needs no more (near the
/// target the error still falls quadratically, to 1e-9 from 1e-4), and a converged answer is
/// judged by FK alone. It saves 0.5–0.8 of a sweep per decomposition (4.56 → 3.88 on the
/// IRB 2000) and 11 %, 12 % and 8 % of a solve's instructions on the IRB 2000, the Kinova Gen2
/// and the TR400 (callgrind, 1,000 targets of ikd-bench's `examples/pose_loop.rs`,
/// 2026-12-25), at the same iterations per target. The solve again with joints taken
/// out is exact: its Jacobian has zeroed columns, and from a loosely converged start the
/// rounding noise of its null direction stalled the sweeps until faer took over.
pub const SVD_TOLERANCE: f64 = 1e-5;
/// Accepted iterations over which an attempt has to reduce its error by [`STALL_RATIO`], or
/// be abandoned. Most abandoned attempts sit in a local minimum of the error (0.1–1), where
/// the steps keep being accepted but gain almost nothing: a short window gives them up after
/// a few iterations instead of the ten or twenty a longer one spends. A converging attempt
/// gains far more than the ratio in this many accepted iterations, quadratically at the end.
pub const STALL_WINDOW: u32 = 3;
/// The largest error, relative to the error [`STALL_WINDOW`] accepted iterations before, of
/// an attempt that is still making progress.
pub const STALL_RATIO: f64 = 0.9;

/// What a pose solve may spend and must reach.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseOptions {
    /// Largest position error (m) and rotation error (rad) of a converged solution.
    pub tolerance: f64,
    /// The solve's time budget, checked before every iteration: a solve returns within it
    /// and one iteration (microseconds).
    pub timeout: Duration,
    /// Most restarts (from the seed table, then at random joint positions) after the seed's
    /// attempt.
    pub max_restarts: u32,
    /// Most iterations of one attempt.
    pub max_iterations: u32,
}

impl PoseOptions {
    /// TRAC-IK's defaults (tolerance 1e-5, 5 ms), restarts until the budget is spent.
    pub const DEFAULT: Self = Self {
        tolerance: 1e-5,
        timeout: Duration::from_millis(5),
        max_restarts: u32::MAX,
        max_iterations: 100,
    };
}

impl Default for PoseOptions {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// What a pose solve asks: the target and where to start.
#[derive(Debug, Clone, Copy)]
pub struct PoseRequest<'a> {
    /// The tip pose wanted, in the base frame. Its rotation must be orthonormal within
    /// [`ROTATION_TOLERANCE`]; it is orthonormalised before use.
    pub target: &'a Pose,
    /// Joint positions to start from, within the ranges; `None` for the middle of each range
    /// (0 for a continuous joint).
    pub seed: Option<&'a [f64]>,
    pub options: PoseOptions,
}

/// Why a pose solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PoseStop {
    /// The error is within the tolerance.
    Converged,
    /// The time budget was spent.
    TimedOut,
    /// Every allowed restart was tried.
    OutOfRestarts,
}

impl PoseStop {
    pub fn as_str(self) -> &'static str {
        match self {
            PoseStop::Converged => "converged",
            PoseStop::TimedOut => "timed_out",
            PoseStop::OutOfRestarts => "out_of_restarts",
        }
    }
}

/// The result of a pose solve. On failure, q is the best one found (least error), still
/// within the ranges.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseReport {
    pub joints: usize,
    /// The solution (first `joints` entries).
    pub q: [f64; MAX_JOINTS],
    pub stop: PoseStop,
    /// |p* − p| over the task's linear components (m).
    pub position_error: f64,
    /// The rotation error over the task's angular components (rad); for a task with all
    /// three, the angle between the two rotations.
    pub rotation_error: f64,
    /// Iterations (evaluations of FK and J) over all attempts.
    pub iterations: u32,
    /// Attempts after the seed's.
    pub restarts: u32,
    pub elapsed: Duration,
}

impl PoseReport {
    pub fn converged(&self) -> bool {
        self.stop == PoseStop::Converged
    }
    /// The joint positions (n).
    pub fn q(&self) -> &[f64] {
        &self.q[..self.joints]
    }
}

/// Scratch of pose solves for one solver: a step [`Workspace`] and the iteration's vectors.
/// Create it once with [`Solver::pose_workspace`]; a solve then allocates nothing.
#[derive(Debug)]
pub struct PoseWorkspace {
    step: Workspace,
    /// The q being evaluated.
    current: [f64; MAX_JOINTS],
    /// The last accepted q, which `dq` starts from.
    accepted: [f64; MAX_JOINTS],
    dq: [f64; MAX_JOINTS],
    /// The pose error in the task's components (δx of the next step).
    error: [f64; MAX_TASK_ROWS],
    /// Continuous joints whose q may be wrapped by 2π without moving the tip (bit j).
    wrappable: u32,
    /// The norm of `error` (m and rad together).
    error_norm: f64,
    report: PoseReport,
    best_norm: f64,
    /// The seed-table entries nearest this solve's target, drawn at its first restart.
    nearest: Nearest,
    /// The iterations' normal equations (module `normal_step`).
    normal: NormalEquations,
}

impl PoseWorkspace {
    /// The step workspace of the last iteration (its Jacobian and SVD).
    pub fn step_workspace(&self) -> &Workspace {
        &self.step
    }
}

/// How one attempt ended.
enum Attempt {
    Converged,
    TimedOut,
    Abandoned,
}

impl Solver {
    pub fn pose_workspace(&self) -> PoseWorkspace {
        self.seed_table();
        let n = self.joints();
        let mut wrappable = 0u32;
        for (j, limit) in self.limits().joints().iter().enumerate() {
            // A mimic joint with a non-integer multiplier would move under a 2π wrap.
            let integral = self
                .chain()
                .joints()
                .iter()
                .filter(|joint| joint.variable == j)
                .all(|joint| joint.multiplier.fract() == 0.0);
            if limit.position.is_none() && integral {
                wrappable |= 1 << j;
            }
        }
        PoseWorkspace {
            step: self.workspace(),
            current: [0.0; MAX_JOINTS],
            accepted: [0.0; MAX_JOINTS],
            dq: [0.0; MAX_JOINTS],
            error: [0.0; MAX_TASK_ROWS],
            wrappable,
            error_norm: 0.0,
            report: PoseReport {
                joints: n,
                q: [0.0; MAX_JOINTS],
                stop: PoseStop::OutOfRestarts,
                position_error: f64::INFINITY,
                rotation_error: f64::INFINITY,
                iterations: 0,
                restarts: 0,
                elapsed: Duration::ZERO,
            },
            best_norm: f64::INFINITY,
            nearest: Nearest::default(),
            normal: NormalEquations::default(),
        }
    }

    /// Checks a pose request: the target is finite and its rotation a rotation, the seed has
    /// n finite entries within the ranges, the options and settings are in their domains.
    pub fn check_pose(
        &self,
        request: &PoseRequest<'_>,
        settings: &StepSettings,
    ) -> Result<(), SolveError> {
        let target = request.target;
        crate::settings::all_finite("position", target.position.as_slice())?;
        crate::settings::all_finite("rotation", target.rotation.as_slice())?;
        let defect = target.rotation_defect();
        if defect > ROTATION_TOLERANCE {
            return Err(SolveError::NotARotation { defect });
        }
        if let Some(seed) = request.seed {
            if seed.len() != self.joints() {
                return Err(SolveError::WrongJointCount {
                    expected: self.joints(),
                    got: seed.len(),
                });
            }
            crate::settings::all_finite("seed", seed)?;
        }
        let options = &request.options;
        crate::settings::domain(
            options.tolerance > 0.0 && options.tolerance.is_finite(),
            "tolerance",
            None,
            options.tolerance,
            "> 0 and finite",
        )?;
        crate::settings::domain(
            !options.timeout.is_zero(),
            "timeout",
            None,
            options.timeout.as_secs_f64(),
            "> 0",
        )?;
        crate::settings::domain(
            options.max_iterations > 0,
            "max_iterations",
            None,
            f64::from(options.max_iterations),
            ">= 1",
        )?;
        settings.validate(self.rows(), self.joints())?;
        if let Some(seed) = request.seed {
            self.limits().check_position(seed)?;
        }
        Ok(())
    }

    /// Solves for joint positions that bring the tip to `request.target` within the
    /// tolerance (see the [module](self) for the method), the steps' λ and W chosen by
    /// `settings` as in [`Solver::step`]. Allocates nothing. A request [`Solver::check_pose`]
    /// refuses is an error; a target not reached in the budget is a report whose `stop` says
    /// why, with the best q found.
    pub fn solve_pose<'w>(
        &self,
        ws: &'w mut PoseWorkspace,
        request: &PoseRequest<'_>,
        settings: &StepSettings,
    ) -> Result<&'w PoseReport, SolveError> {
        let started = Instant::now();
        self.check_pose(request, settings)?;
        let options = request.options;
        let deadline = started.checked_add(options.timeout);
        let target = request.target.orthonormalized();
        let n = self.joints();
        match request.seed {
            Some(seed) => ws.current[..n].copy_from_slice(seed),
            None => ws.current[..n].copy_from_slice(&self.limits().middle()[..n]),
        }
        let mut random = SplitMix64::from_words(request_words(&target, request.seed));
        ws.report.iterations = 0;
        ws.report.restarts = 0;
        ws.report.position_error = f64::INFINITY;
        ws.report.rotation_error = f64::INFINITY;
        ws.best_norm = f64::INFINITY;
        ws.report.q[..n].copy_from_slice(&ws.current[..n]);
        ws.report.stop = loop {
            match self.attempt(ws, &target, settings, &options, deadline)? {
                Attempt::Converged => break PoseStop::Converged,
                Attempt::TimedOut => break PoseStop::TimedOut,
                Attempt::Abandoned if ws.report.restarts == options.max_restarts => {
                    break PoseStop::OutOfRestarts
                }
                Attempt::Abandoned => {
                    ws.report.restarts += 1;
                    let table = self.seed_table();
                    if ws.report.restarts == 1 {
                        table.nearest(self.task(), &target, &mut ws.nearest);
                    }
                    match ws.nearest.get(ws.report.restarts as usize - 1) {
                        Some(entry) => ws.current[..n].copy_from_slice(table.q(entry)),
                        None => {
                            let margin = restart_margin(settings);
                            self.random_q(&mut random, margin, &mut ws.current[..n]);
                        }
                    }
                }
            }
        };
        ws.report.elapsed = started.elapsed();
        Ok(&ws.report)
    }

    /// The restart table, drawn on first use (a few hundred FK evaluations).
    fn seed_table(&self) -> &SeedTable {
        self.seeds.get_or_init(|| SeedTable::new(self))
    }

    /// One attempt from `ws.current`; keeps the best q in the report.
    fn attempt(
        &self,
        ws: &mut PoseWorkspace,
        target: &Pose,
        settings: &StepSettings,
        options: &PoseOptions,
        deadline: Option<Instant>,
    ) -> Result<Attempt, SolveError> {
        let n = self.joints();
        // The warm SVD would start from the last decomposition: a solve must not depend on the
        // solves before it, and the last attempt's q is unrelated to this one's.
        ws.step.start_from_identity();
        let mut last_norm = f64::INFINITY;
        let mut halvings = 0;
        let mut fraction = 1.0;
        // The errors of the last STALL_WINDOW accepted iterations, the oldest at
        // `accepted % STALL_WINDOW` (none yet: infinite).
        let mut window = [f64::INFINITY; STALL_WINDOW as usize];
        let mut accepted = 0;
        for _ in 0..options.max_iterations {
            if deadline.is_some_and(|d| Instant::now() >= d) {
                return Ok(Attempt::TimedOut);
            }
            let (position, rotation) = self.pose_error(ws, target);
            ws.report.iterations += 1;
            // Not `hypot`, whose overflow-safe libm call costs a few % of an iteration: the
            // errors are norms of finite task errors, far from overflowing when squared.
            let norm = (position * position + rotation * rotation).sqrt();
            let converged = position <= options.tolerance && rotation <= options.tolerance;
            // A converged q is the answer even where an earlier q had the smaller norm: that
            // one may have had one error within the tolerance and the other not.
            if converged || norm < ws.best_norm {
                ws.best_norm = norm;
                ws.report.q[..n].copy_from_slice(&ws.current[..n]);
                ws.report.position_error = position;
                ws.report.rotation_error = rotation;
            }
            if converged {
                return Ok(Attempt::Converged);
            }
            if norm >= last_norm && halvings < MAX_HALVINGS {
                halvings += 1;
                fraction *= 0.5;
                self.advance(ws, fraction);
                continue;
            }
            halvings = 0;
            let oldest = &mut window[accepted % window.len()];
            if norm > STALL_RATIO * *oldest {
                return Ok(Attempt::Abandoned);
            }
            *oldest = norm;
            accepted += 1;
            last_norm = norm;
            ws.error_norm = norm;
            ws.accepted[..n].copy_from_slice(&ws.current[..n]);
            self.pose_step(ws, settings)?;
            fraction = 1.0;
            self.advance(ws, fraction);
        }
        Ok(Attempt::Abandoned)
    }

    /// Evaluates FK and J at `ws.current` and writes the pose error in the task's components
    /// to `ws.error`; returns the position and rotation errors.
    fn pose_error(&self, ws: &mut PoseWorkspace, target: &Pose) -> (f64, f64) {
        let (m, n) = (self.rows(), self.joints());
        let input = StepInput {
            q: &ws.current[..n],
            dx: &ws.error[..m],
            dt: 1.0,
        };
        self.evaluate(&mut ws.step, &input);
        let pose = ws.step.chain_data().tip_pose();
        let twist = pose.error_to(target);
        self.task()
            .project_twist(&twist, &pose.rotation, &mut ws.error[..m]);
        let (mut position, mut rotation) = (0.0f64, 0.0f64);
        for (e, c) in ws.error[..m].iter().zip(self.task().components()) {
            match c.motion {
                Motion::Linear => position += e * e,
                Motion::Angular => rotation += e * e,
            }
        }
        (position.sqrt(), rotation.sqrt())
    }

    /// δq from `ws.accepted` for δx = `ws.error` (J already evaluated there), into `ws.dq`:
    /// the weighted DLS step, joints pushing against a bound taken out, size-limited and
    /// clipped into range.
    fn pose_step(&self, ws: &mut PoseWorkspace, settings: &StepSettings) -> Result<(), SolveError> {
        let n = self.joints();
        self.solve_for_error(ws, settings, false)?;
        let locked =
            pushing_out_of_range(self.limits(), &ws.accepted[..n], &ws.step.report.dq[..n]);
        if locked != 0 {
            for j in (0..n).filter(|j| locked & (1 << j) != 0) {
                ws.step.task_jacobian.col_as_slice_mut(j).fill(0.0);
            }
            self.solve_for_error(ws, settings, true)?;
        }
        let dq = &mut ws.dq[..n];
        // The null-space part is limited on its own, to MAX_NULL_STEP and to the error's norm:
        // a steep objective (the limit barrier near a bound) must not shrink the task's part
        // through the common scaling, and its motion, exact only to first order, moves the
        // tip by O(|δq_null|²), which near the target must stay below the error it leaves.
        let report = &ws.step.report;
        let null = &report.dq_null[..n];
        let largest_null = null.iter().fold(0.0f64, |l, x| l.max(x.abs()));
        let null_scale = (MAX_NULL_STEP.min(ws.error_norm) / largest_null).min(1.0);
        for (j, ((d, t), z)) in dq.iter_mut().zip(&report.dq_task).zip(null).enumerate() {
            *d = if locked & (1 << j) != 0 {
                0.0
            } else {
                t + null_scale * z
            };
        }
        let mut scale = 1.0f64;
        for (d, limit) in dq.iter().zip(self.limits().joints()) {
            let largest = match limit.position {
                Some((lower, upper)) => MAX_JOINT_STEP.min(0.5 * (upper - lower)),
                None => MAX_JOINT_STEP,
            };
            if d.abs() * scale > largest {
                scale = largest / d.abs();
            }
        }
        dq.iter_mut().for_each(|d| *d *= scale);
        self.limits().clip_to_range(&ws.accepted[..n], dq);
        Ok(())
    }

    /// δq for δx = `ws.error` at `ws.accepted` from the Jacobian in `ws.step`, into its
    /// report: by the normal equations where they are certified well conditioned (module
    /// `normal_step`), otherwise by the step stages decompose → policy → decompose_reweighted
    /// → solve. `locked` for the solve again with joints taken out (columns zeroed), whose SVD
    /// is exact (see [`SVD_TOLERANCE`]).
    fn solve_for_error(
        &self,
        ws: &mut PoseWorkspace,
        settings: &StepSettings,
        locked: bool,
    ) -> Result<(), SolveError> {
        let fade = (ws.error_norm / settings.epsilon).min(1.0);
        if self.step_by_normal_equations(ws, settings, fade) {
            return Ok(());
        }
        let tolerance = match locked {
            false => SVD_TOLERANCE,
            true => f64::EPSILON,
        };
        self.step_by_svd(ws, settings, fade, tolerance)
    }

    /// The SVD form of the iteration's step, the policy faded by `fade`, the Jacobi SVD
    /// converged to `tolerance`.
    fn step_by_svd(
        &self,
        ws: &mut PoseWorkspace,
        settings: &StepSettings,
        fade: f64,
        tolerance: f64,
    ) -> Result<(), SolveError> {
        let (m, n) = (self.rows(), self.joints());
        let input = StepInput {
            q: &ws.accepted[..n],
            dx: &ws.error[..m],
            dt: 1.0,
        };
        ws.step.set_svd_tolerance(tolerance);
        self.decompose(&mut ws.step, settings)?;
        let policy = self
            .policy(&ws.step, &input, settings)
            .faded(settings, m, fade);
        self.decompose_reweighted(&mut ws.step, &policy)?;
        self.solve(&mut ws.step, &input, &policy, settings);
        Ok(())
    }

    /// `ws.current = ws.accepted + fraction · ws.dq`, continuous joints wrapped.
    fn advance(&self, ws: &mut PoseWorkspace, fraction: f64) {
        let n = self.joints();
        for (j, ((q, a), d)) in ws.current[..n]
            .iter_mut()
            .zip(&ws.accepted[..n])
            .zip(&ws.dq[..n])
            .enumerate()
        {
            *q = a + fraction * d;
            if ws.wrappable & (1 << j) != 0 {
                *q = wrap(*q);
            }
        }
    }

    /// Uniform random joint positions within the ranges, `margin` (a fraction of each range)
    /// away from either bound; (−π, π] for a continuous joint.
    fn random_q(&self, random: &mut SplitMix64, margin: f64, q: &mut [f64]) {
        for (q, limit) in q.iter_mut().zip(self.limits().joints()) {
            let (lower, upper) = match limit.position {
                Some((lower, upper)) => {
                    let inset = margin * (upper - lower);
                    (lower + inset, upper - inset)
                }
                None => (-PI, PI),
            };
            *q = (lower + random.unit() * (upper - lower)).clamp(lower, upper);
        }
    }
}

/// How far from the bounds restarts are drawn, as a fraction of each range: with limit
/// avoidance on, restarts prefer configurations away from the limits (the middle 80 %, where
/// the barrier's gradient is under 3 per half-range); otherwise the whole range.
fn restart_margin(settings: &StepSettings) -> f64 {
    if settings.redundancy.limit_avoidance > 0.0 {
        RESTART_MARGIN
    } else {
        0.0
    }
}

/// The restarts' margin from each bound with limit avoidance on.
pub const RESTART_MARGIN: f64 = 0.1;

/// Joints at a bound (within round-off) whose δq points further out (bit j).
fn pushing_out_of_range(limits: &JointLimits, q: &[f64], dq: &[f64]) -> u32 {
    let mut mask = 0;
    for (j, ((&q, &d), limit)) in q.iter().zip(dq).zip(limits.joints()).enumerate() {
        if let Some((lower, upper)) = limit.position {
            let slack = 1e-12 * (upper - lower).abs().max(1.0);
            if (q <= lower + slack && d < 0.0) || (q >= upper - slack && d > 0.0) {
                mask |= 1 << j;
            }
        }
    }
    mask
}

/// An angle in (−π, π].
fn wrap(angle: f64) -> f64 {
    if angle > -PI && angle <= PI {
        return angle;
    }
    let wrapped = angle.rem_euclid(2.0 * PI);
    if wrapped > PI {
        wrapped - 2.0 * PI
    } else {
        wrapped
    }
}

/// The request's numbers as bits, which seed the restarts' random sequence.
fn request_words<'a>(target: &'a Pose, seed: Option<&'a [f64]>) -> impl Iterator<Item = u64> + 'a {
    target
        .position
        .iter()
        .chain(target.rotation.iter())
        .chain(seed.unwrap_or(&[]))
        .map(|x| x.to_bits())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::test_solver;

    #[test]
    fn restarts_keep_their_margin_from_the_bounds() {
        let solver = test_solver("irb2000", ikd_model::Task::full_base());
        let limits = solver.limits();
        let mut random = SplitMix64::from_words([3]);
        let mut q = [0.0; 6];
        for margin in [0.0, RESTART_MARGIN] {
            let mut lowest = f64::INFINITY;
            for _ in 0..2000 {
                solver.random_q(&mut random, margin, &mut q);
                for (x, l) in q.iter().zip(limits.joints()) {
                    let (lo, hi) = l.position.unwrap();
                    let offset = (x - lo).min(hi - x) / (hi - lo);
                    assert!(
                        offset >= margin - 1e-12,
                        "{x} in [{lo}, {hi}], margin {margin}"
                    );
                    lowest = lowest.min(offset);
                }
            }
            // The whole allowed interval is used: its edge is approached.
            assert!(lowest < margin + 0.001, "{lowest}");
        }
    }

    #[test]
    fn wrap_lands_in_the_half_open_interval() {
        assert_eq!(wrap(PI), PI);
        assert!((wrap(-PI) - PI).abs() < 1e-15);
        assert!((wrap(3.0 * PI + 0.5) - (-PI + 0.5)).abs() < 1e-12);
        assert!((wrap(-7.0) - (-7.0 + 2.0 * PI)).abs() < 1e-12);
        assert_eq!(wrap(0.25), 0.25);
    }

    #[test]
    fn the_random_sequence_depends_on_every_word() {
        let a: Vec<u64> = (0..4)
            .map({
                let mut r = SplitMix64::from_words([1, 2]);
                move |_| r.next()
            })
            .collect();
        let b: Vec<u64> = (0..4)
            .map({
                let mut r = SplitMix64::from_words([1, 3]);
                move |_| r.next()
            })
            .collect();
        let c: Vec<u64> = (0..4)
            .map({
                let mut r = SplitMix64::from_words([1, 2]);
                move |_| r.next()
            })
            .collect();
        assert_ne!(a, b);
        assert_eq!(a, c);
        let mut r = SplitMix64::from_words([7]);
        assert!((0..1000).map(|_| r.unit()).all(|u| (0.0..1.0).contains(&u)));
    }
}
