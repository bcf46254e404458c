use crate::pose::SeedTable;
use crate::settings::{add_finite_probes, all_finite, domain};
use crate::svd::{dot, Svd, SvdMethod, SvdStats};
use crate::{
    JointLimits, Overrides, Policy, SolveError, StepReport, StepSettings, MAX_JOINTS, MAX_TASK_ROWS,
};
use faer::Mat;
use ikd_model::{Chain, ChainData, Task};
use std::sync::OnceLock;

/// The immutable part of a robot's IK: its chain, task and joint limits. Shared by every
/// caller; each caller steps it with its own [`Workspace`].
#[derive(Debug, Clone)]
pub struct Solver {
    chain: Chain,
    task: Task,
    limits: JointLimits,
    /// Pose IK's restart table, drawn by the first [`Solver::pose_workspace`].
    pub(crate) seeds: OnceLock<SeedTable>,
}

/// One step's inputs.
#[derive(Debug, Clone, Copy)]
pub struct StepInput<'a> {
    /// Current joint positions (n).
    pub q: &'a [f64],
    /// Requested task increment δx = ẋ δt (m), in the task's components and frames.
    pub dx: &'a [f64],
    /// Control period δt in seconds, against which joint speed limits are enforced.
    pub dt: f64,
}

/// Every piece of scratch one step needs, sized for one solver. Create it once with
/// [`Solver::workspace`] and pass it to every [`Solver::step`].
#[derive(Debug)]
pub struct Workspace {
    chain_data: ChainData,
    geometric: Mat<f64>,
    pub(crate) task_jacobian: Mat<f64>,
    weighted: Mat<f64>,
    svds: Decompositions,
    weighted_dx: [f64; MAX_TASK_ROWS],
    /// D = diag(√w) of the step's joint weights, `None` for unit weights.
    joint_scale: Option<[f64; MAX_JOINTS]>,
    pub(crate) report: StepReport,
}

/// A step's two decompositions.
#[derive(Debug)]
struct Decompositions {
    /// SVD of W₀J, the weighting outside the singular region.
    base: Svd,
    /// SVD of W(σ̂)J inside the region. A second instance so that each warm start follows its
    /// own matrix from step to step: W(σ̂)J's vectors differ from W₀J's as w → w_min.
    reweighted: Svd,
    /// Whether the previous step decomposed W(σ̂)J, i.e. `reweighted` is a warm start for it.
    reweighted_recent: bool,
}

impl Decompositions {
    /// The decomposition of the W that `policy` chose.
    fn chosen(&self, policy: &Policy) -> &Svd {
        if policy.reweighted {
            &self.reweighted
        } else {
            &self.base
        }
    }
}

impl Workspace {
    /// The report of the last successful step.
    pub fn report(&self) -> &StepReport {
        &self.report
    }
    /// The m×n task Jacobian of the last step (unweighted).
    pub fn task_jacobian(&self) -> faer::MatRef<'_, f64> {
        self.task_jacobian.as_ref()
    }
    /// The 6×n geometric Jacobian of the last step (base axes).
    pub fn geometric_jacobian(&self) -> faer::MatRef<'_, f64> {
        self.geometric.as_ref()
    }
    /// The chain evaluation of the last step (tip pose).
    pub fn chain_data(&self) -> &ChainData {
        &self.chain_data
    }
    /// The SVD method of the steps (default [`SvdMethod::Warm`]).
    pub fn svd_method(&self) -> SvdMethod {
        self.svds.base.method()
    }
    /// Chooses the SVD method of the following steps; a warm method starts cold.
    pub fn set_svd_method(&mut self, method: SvdMethod) {
        self.svds.base.set_method(method);
        self.svds.reweighted.set_method(method);
    }
    /// Forgets the previous steps' decompositions: the next step starts cold (faer), so that
    /// what follows depends on its own inputs alone.
    pub fn start_cold(&mut self) {
        self.svds.base.start_cold();
        self.svds.reweighted.start_cold();
        self.svds.reweighted_recent = false;
    }
    /// Forgets the previous steps' decompositions like [`Workspace::start_cold`], but the next
    /// step starts the Jacobi SVD from nothing ([`Svd::start_from_identity`]) instead of
    /// running faer: what follows depends on its own inputs alone, at Jacobi's cost (pose IK's
    /// determinism).
    pub fn start_from_identity(&mut self) {
        self.svds.base.start_from_identity();
        self.svds.reweighted.start_from_identity();
        self.svds.reweighted_recent = false;
    }
    /// The Jacobi SVD's orthogonality tolerance for both decompositions: `f64::EPSILON`, the
    /// exact default, for every served step; `pose::SVD_TOLERANCE` for pose IK's iterations.
    pub(crate) fn set_svd_tolerance(&mut self, tolerance: f64) {
        self.svds.base.set_tolerance(tolerance);
        self.svds.reweighted.set_tolerance(tolerance);
    }
    /// How the steps' decompositions went (both W₀J and W(σ̂)J), e.g. how often the warm
    /// start fell back to faer.
    pub fn svd_stats(&self) -> SvdStats {
        self.svds.base.stats() + self.svds.reweighted.stats()
    }
}

impl Solver {
    pub fn new(chain: Chain, task: Task, limits: JointLimits) -> Result<Self, SolveError> {
        if chain.dof() > MAX_JOINTS {
            return Err(SolveError::TooManyJoints(chain.dof()));
        }
        if limits.joints().len() != chain.dof() {
            return Err(SolveError::LimitCount {
                limits: limits.joints().len(),
                joints: chain.dof(),
            });
        }
        Ok(Self {
            chain,
            task,
            limits,
            seeds: OnceLock::new(),
        })
    }

    pub fn chain(&self) -> &Chain {
        &self.chain
    }
    pub fn task(&self) -> &Task {
        &self.task
    }
    pub fn limits(&self) -> &JointLimits {
        &self.limits
    }
    /// n, the number of joints.
    pub fn joints(&self) -> usize {
        self.chain.dof()
    }
    /// m, the number of task rows.
    pub fn rows(&self) -> usize {
        self.task.rows()
    }

    pub fn workspace(&self) -> Workspace {
        let (m, n) = (self.rows(), self.joints());
        Workspace {
            chain_data: ChainData::new(&self.chain),
            geometric: Mat::zeros(6, n),
            task_jacobian: Mat::zeros(m, n),
            weighted: Mat::zeros(m, n),
            svds: Decompositions {
                base: Svd::new(m, n, SvdMethod::default()),
                reweighted: Svd::new(m, n, SvdMethod::default()),
                reweighted_recent: false,
            },
            weighted_dx: [0.0; MAX_TASK_ROWS],
            joint_scale: None,
            report: StepReport::empty(n, m),
        }
    }

    /// Checks a step's input and the settings `overrides` make of `defaults`, and returns
    /// those settings (exactly `overrides.apply(defaults)`). This is all of a step's
    /// validation, in this order, the first fault reported:
    ///
    /// 1. counts: q has n entries, dx has m ([`SolveError::WrongJointCount`],
    ///    [`SolveError::WrongTaskSize`]);
    /// 2. finiteness ([`SolveError::NonFinite`]): q, dx, dt, every value `overrides` gives,
    ///    then every value of the resulting settings;
    /// 3. conflicting overrides ([`SolveError::Conflict`]);
    /// 4. domains ([`SolveError::InvalidSetting`]): dt > 0, then the settings'
    ///    ([`StepSettings::check_domains`]);
    /// 5. joint ranges ([`SolveError::OutOfRange`]).
    ///
    /// [`Solver::step`] with the returned settings checks the same again (without the
    /// override steps) and may still refuse weights that make W·J non-finite.
    pub fn resolve(
        &self,
        input: &StepInput<'_>,
        defaults: &StepSettings,
        overrides: &Overrides,
    ) -> Result<StepSettings, SolveError> {
        self.check_counts(input)?;
        check_finite_input(input)?;
        overrides.check_finite(self.rows())?;
        let settings = overrides.merge(defaults);
        settings.check_finite(self.rows())?;
        overrides.check_conflicts()?;
        self.check_domains_and_ranges(input, &settings)?;
        Ok(settings)
    }

    /// Checks a step's input against its settings, in [`Solver::resolve`]'s order without the
    /// override steps: counts, finiteness (q, dx, dt, settings), domains (dt, settings), joint
    /// ranges. The first thing [`Solver::step`] does; the stages after it assume input this
    /// accepted (given other input they panic or compute meaningless numbers).
    pub fn check(&self, input: &StepInput<'_>, settings: &StepSettings) -> Result<(), SolveError> {
        self.check_counts(input)?;
        check_finite_input(input)?;
        settings.check_finite(self.rows())?;
        self.check_domains_and_ranges(input, settings)
    }

    fn check_counts(&self, input: &StepInput<'_>) -> Result<(), SolveError> {
        if input.q.len() != self.joints() {
            return Err(SolveError::WrongJointCount {
                expected: self.joints(),
                got: input.q.len(),
            });
        }
        if input.dx.len() != self.rows() {
            return Err(SolveError::WrongTaskSize {
                expected: self.rows(),
                got: input.dx.len(),
            });
        }
        Ok(())
    }

    fn check_domains_and_ranges(
        &self,
        input: &StepInput<'_>,
        settings: &StepSettings,
    ) -> Result<(), SolveError> {
        domain(input.dt > 0.0, "dt", None, input.dt, "> 0 seconds")?;
        settings.check_domains(self.rows(), self.joints())?;
        self.limits.check_position(input.q)
    }

    /// One weighted DLS step: δq for the task increment `input.dx` at `input.q`, with λ and W
    /// chosen by `settings`, then limited to the joints' speed and range. Allocates nothing.
    ///
    /// It is [`Solver::check`] followed by the public stages in order, and nothing else, so
    /// that whoever times or reuses a stage runs the product's code:
    /// [`Solver::evaluate`] → [`Solver::decompose`] → [`Solver::policy`] →
    /// [`Solver::decompose_reweighted`] → [`Solver::solve`] → [`Solver::limit`] →
    /// [`Solver::report`], whose report is refused ([`SolveError::Overflow`]) if the
    /// arithmetic overflowed on the way.
    pub fn step<'w>(
        &self,
        ws: &'w mut Workspace,
        input: &StepInput<'_>,
        settings: &StepSettings,
    ) -> Result<&'w StepReport, SolveError> {
        self.check(input, settings)?;
        self.evaluate(ws, input);
        self.decompose(ws, settings)?;
        let policy = self.policy(ws, input, settings);
        self.decompose_reweighted(ws, &policy)?;
        self.solve(ws, input, &policy, settings);
        self.limit(ws, input);
        let report = self.report(ws, input, &policy);
        match report.first_non_finite() {
            None => Ok(report),
            Some(what) => Err(SolveError::Overflow { what }),
        }
    }

    /// Stage 1, evaluate: forward kinematics at `input.q`, the 6×n geometric Jacobian (base
    /// axes, tip origin) and from it the m×n task Jacobian J, into `ws`.
    pub fn evaluate(&self, ws: &mut Workspace, input: &StepInput<'_>) {
        self.chain
            .jacobian(input.q, &mut ws.chain_data, ws.geometric.as_mut());
        let rotation = ws.chain_data.tip_pose().rotation;
        self.task
            .task_jacobian(ws.geometric.as_ref(), &rotation, ws.task_jacobian.as_mut());
    }

    /// Stage 2, decompose: the SVD of W₀J (W₀JD with joint weights, D = diag(√w)), W₀ being
    /// the weighting outside the singular region ([`StepSettings::base_weights`]), which
    /// decides σ̂. Refuses weights that make W₀J
    /// non-finite ([`SolveError::InvalidSetting`]) and an SVD that fails
    /// ([`SolveError::SvdFailed`]).
    pub fn decompose(&self, ws: &mut Workspace, settings: &StepSettings) -> Result<(), SolveError> {
        let weights = settings.base_weights(self.rows());
        ws.joint_scale = settings.redundancy.joint_scale(self.joints());
        weigh_and_decompose(
            &mut ws.svds.base,
            &mut ws.weighted,
            &ws.task_jacobian,
            &weights,
            ws.joint_scale.as_ref(),
        )
    }

    /// Stage 3, policy: σ̂ (from the SVD of W₀J or from q, as the settings define it), then λ
    /// and W ([`Policy::choose`]).
    pub fn policy(&self, ws: &Workspace, input: &StepInput<'_>, settings: &StepSettings) -> Policy {
        let sigma_hat = settings
            .sigma_hat
            .estimate(input.q, || ws.svds.base.smallest());
        Policy::choose(settings, sigma_hat, self.rows())
    }

    /// The second half of stage 2, after the policy: when the policy moved W away from W₀
    /// ([`Policy::reweighted`]), the SVD of W(σ̂)J, into the workspace's second decomposition
    /// so that each warm start follows its own matrix from step to step; otherwise nothing.
    /// Fails as [`Solver::decompose`] does.
    pub fn decompose_reweighted(
        &self,
        ws: &mut Workspace,
        policy: &Policy,
    ) -> Result<(), SolveError> {
        let svds = &mut ws.svds;
        if policy.reweighted {
            // On entering the region W(σ̂) ≈ W₀: W₀J's vectors are the better warm start.
            if !svds.reweighted_recent {
                svds.reweighted.warm_start_from(&svds.base);
            }
            weigh_and_decompose(
                &mut svds.reweighted,
                &mut ws.weighted,
                &ws.task_jacobian,
                &policy.weights,
                ws.joint_scale.as_ref(),
            )?;
        }
        svds.reweighted_recent = policy.reweighted;
        Ok(())
    }

    /// Stage 4, solve: the SVD form `δq = Σ gᵢ (ũᵢᵀ W δx) ṽᵢ` over the decomposition the policy
    /// chose, with `gᵢ = σ̃ᵢ/(σ̃ᵢ² + λ²)`, or for λ = 0 the pseudo-inverse's `1/σ̃ᵢ` with singular
    /// values at or below `rank_tolerance · σ̃₁` dropped; with joint weights, D times that
    /// (the decomposition being of W J D). Then the null-space objectives' part, projected
    /// with the same decomposition (see [`Redundancy`](crate::Redundancy)). Writes the
    /// report's δq = dq_task + dq_null.
    pub fn solve(
        &self,
        ws: &mut Workspace,
        input: &StepInput<'_>,
        policy: &Policy,
        settings: &StepSettings,
    ) {
        let (m, n) = (self.rows(), self.joints());
        for ((weighted, w), dx) in ws.weighted_dx.iter_mut().zip(&policy.weights).zip(input.dx) {
            *weighted = w * dx;
        }
        let svd = ws.svds.chosen(policy);
        let report = &mut ws.report;
        let dq = &mut report.dq_task;
        *dq = [0.0; MAX_JOINTS];
        let (s, v) = (svd.singular_values(), svd.v_columns());
        let (sigma_max, lambda) = (s[0], policy.lambda);
        let gain = |sigma: f64| gain(sigma, sigma_max, lambda, settings.rank_tolerance);
        let mut gains = [0.0; MAX_TASK_ROWS];
        for (g, &sigma) in gains.iter_mut().zip(s) {
            *g = gain(sigma);
        }
        svd.combine(&gains, &ws.weighted_dx[..m], &mut dq[..n]);
        if let Some(scale) = &ws.joint_scale {
            dq[..n].iter_mut().zip(scale).for_each(|(d, s)| *d *= s);
        }
        report.dq_null = [0.0; MAX_JOINTS];
        let redundancy = &settings.redundancy;
        if redundancy.has_objective() {
            let y = &mut report.dq_null;
            redundancy.objective_step(input.q, &self.limits, input.dt, &mut y[..n]);
            if let Some(scale) = &ws.joint_scale {
                y[..n].iter_mut().zip(scale).for_each(|(y, s)| *y *= s);
            }
            // y − Σ (σ̃ᵢ gᵢ) (ṽᵢ · y) ṽᵢ: σ̃ᵢgᵢ is σ̃ᵢ²/(σ̃ᵢ² + λ²), or 1 and 0 for the
            // pseudo-inverse's kept and dropped singular values.
            for (i, &sigma) in s.iter().enumerate() {
                let vi = v.col(i);
                let coefficient = sigma * gain(sigma) * dot(vi, &y[..n]);
                for (y, x) in y[..n].iter_mut().zip(vi) {
                    *y -= coefficient * x;
                }
            }
            if let Some(scale) = &ws.joint_scale {
                y[..n].iter_mut().zip(scale).for_each(|(y, s)| *y *= s);
            }
            for ((d, t), z) in report.dq[..n]
                .iter_mut()
                .zip(&report.dq_task)
                .zip(&report.dq_null)
            {
                *d = t + z;
            }
        } else {
            report.dq = report.dq_task;
        }
        report.joint_weights = redundancy.weights_or_ones();
    }

    /// Stage 5, limit: scales the report's δq (and its task and null-space parts) uniformly to
    /// the joints' speed limits over `input.dt`, then clips δq so that q + δq stays in range.
    pub fn limit(&self, ws: &mut Workspace, input: &StepInput<'_>) {
        let n = self.joints();
        let report = &mut ws.report;
        report.velocity_scale = self.limits.scale_to_velocity(&mut report.dq[..n], input.dt);
        report.scaled = report.velocity_scale < 1.0;
        if report.scaled {
            let scale = report.velocity_scale;
            report.dq_task[..n].iter_mut().for_each(|d| *d *= scale);
            report.dq_null[..n].iter_mut().for_each(|d| *d *= scale);
        }
        report.clipped_joints = self.limits.clip_to_range(input.q, &mut report.dq[..n]);
        report.clipped = report.clipped_joints != 0;
    }

    /// The last stage, report: what the limited δq achieves (J δq, δx − J δq), the singular
    /// values, degenerate direction and condition number of the decomposition the policy chose,
    /// and the policy's σ̂, λ and W. Completes and returns the report the stages wrote.
    pub fn report<'w>(
        &self,
        ws: &'w mut Workspace,
        input: &StepInput<'_>,
        policy: &Policy,
    ) -> &'w StepReport {
        let (m, n) = (self.rows(), self.joints());
        let k = m.min(n);
        let svd = ws.svds.chosen(policy);
        let report = &mut ws.report;
        report.achieved_dx = jacobian_times(&ws.task_jacobian, &report.dq[..n]);
        let achieved = &report.achieved_dx[..m];
        for ((error, a), dx) in report.task_error.iter_mut().zip(achieved).zip(input.dx) {
            *error = dx - a;
        }
        let s = svd.singular_values();
        report.singular_values[..k].copy_from_slice(s);
        let degenerate = svd.u_columns().col(k - 1);
        let largest = degenerate
            .iter()
            .fold(0.0f64, |l, &x| if x.abs() > l.abs() { x } else { l });
        let sign = if largest < 0.0 { -1.0 } else { 1.0 };
        for (d, x) in report.degenerate_direction.iter_mut().zip(degenerate) {
            *d = sign * x;
        }
        report.lambda = policy.lambda;
        report.weights = policy.weights;
        report.sigma_hat = policy.sigma_hat;
        report.in_singular_region = policy.in_region;
        report.condition_number = s[0] / s[k - 1];
        report
    }
}

/// The SVD form's gain of a singular value: `σ/(σ² + λ²)`, or for λ = 0 the pseudo-inverse's
/// `1/σ` for σ above `rank_tolerance · σ₁` and 0 at or below it.
#[inline]
fn gain(sigma: f64, sigma_max: f64, lambda: f64, rank_tolerance: f64) -> f64 {
    if lambda == 0.0 {
        if sigma > rank_tolerance * sigma_max && sigma > 0.0 {
            1.0 / sigma
        } else {
            0.0
        }
    } else {
        sigma / (sigma * sigma + lambda * lambda)
    }
}

/// Runs `f` on each column of `jacobian` (its index and entries). For a task of
/// `MAX_TASK_ROWS` rows the columns' length is that constant, so that `f`'s loops over them
/// unroll and keep their sums in registers.
#[inline(always)]
fn for_each_column(jacobian: &Mat<f64>, mut f: impl FnMut(usize, &[f64])) {
    let mut each = |rows: usize| {
        for j in 0..jacobian.ncols() {
            f(j, &jacobian.col_as_slice(j)[..rows]);
        }
    };
    match jacobian.nrows() {
        MAX_TASK_ROWS => each(MAX_TASK_ROWS),
        rows => each(rows),
    }
}

/// J δq, column by column, each row summed over j in order; zero beyond J's rows. The sums are
/// a local array that stays in registers ([`for_each_column`]): summed in the report's
/// memory, each row's additions waited on a store and a load (a third of the report's time,
/// 2026-12-25).
fn jacobian_times(jacobian: &Mat<f64>, dq: &[f64]) -> [f64; MAX_TASK_ROWS] {
    let mut sum = [0.0; MAX_TASK_ROWS];
    for_each_column(jacobian, |j, column| {
        for (a, x) in sum.iter_mut().zip(column) {
            *a += x * dq[j];
        }
    });
    sum
}

/// Σ x·0 over the entries of `jacobian`: 0, or NaN if one is not finite, summed row by row
/// across the columns ([`add_finite_probes`]).
fn jacobian_probe(jacobian: &Mat<f64>) -> f64 {
    let mut lanes = [0.0; MAX_TASK_ROWS];
    for_each_column(jacobian, |_, column| add_finite_probes(&mut lanes, column));
    lanes.iter().sum()
}

/// q, dx and dt are finite.
fn check_finite_input(input: &StepInput<'_>) -> Result<(), SolveError> {
    all_finite("q", input.q)?;
    all_finite("dx", input.dx)?;
    if input.dt.is_finite() {
        Ok(())
    } else {
        Err(SolveError::NonFinite {
            what: "dt",
            index: None,
            value: input.dt,
        })
    }
}

/// SVD of `diag(weights) · task_jacobian` (formed in `weighted`), times `diag(joint_scale)`
/// on the right if given, into `svd`.
///
/// Refuses weights so large that W·J's squared norm overflows (1e308 on a unit-scale
/// Jacobian), as an [`SolveError::InvalidSetting`] naming the largest weight: then some σ²
/// (in the SVD and in the step's gains) is not finite and the step is meaningless. A finite
/// ‖W·J‖² bounds every σ². If no weight exceeds 1, the Jacobian itself is to blame and the
/// SVD reports it.
fn weigh_and_decompose(
    svd: &mut Svd,
    weighted: &mut Mat<f64>,
    task_jacobian: &Mat<f64>,
    weights: &[f64; MAX_TASK_ROWS],
    joint_scale: Option<&[f64; MAX_JOINTS]>,
) -> Result<(), SolveError> {
    let m = task_jacobian.nrows();
    if joint_scale.is_none() && weights[..m].iter().all(|&w| w == 1.0) {
        // W = I: the task Jacobian itself, no copy (finite, since its norm cannot overflow
        // the decomposition: the kernel scales large matrices exactly).
        if jacobian_probe(task_jacobian) != 0.0 {
            return Err(SolveError::Overflow {
                what: "the task Jacobian",
            });
        }
        return svd
            .compute(task_jacobian.as_ref())
            .map_err(|_| SolveError::SvdFailed);
    }
    // ‖W J D‖², summed row by row across the columns: one running sum was a chain of m·n
    // dependent additions.
    let mut squares = [0.0; MAX_TASK_ROWS];
    for j in 0..weighted.ncols() {
        let column = weighted.col_as_slice_mut(j);
        for ((out, x), w) in column
            .iter_mut()
            .zip(task_jacobian.col_as_slice(j))
            .zip(weights)
        {
            *out = w * x;
        }
        if let Some(scale) = joint_scale {
            column.iter_mut().for_each(|x| *x *= scale[j]);
        }
        for (square, x) in squares.iter_mut().zip(&*column) {
            *square += x * x;
        }
    }
    let squared_norm: f64 = squares.iter().sum();
    if !squared_norm.is_finite() {
        let largest = weights[..weighted.nrows()]
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()));
        if let Some((r, &w)) = largest.filter(|(_, w)| w.abs() > 1.0) {
            return Err(SolveError::InvalidSetting {
                setting: "weights",
                index: Some(r),
                value: w,
                rule: "small enough that |W·J|² is finite",
            });
        }
        // Finite q through finite kinematics can still overflow (a mimic joint's
        // multiplier · q beyond f64).
        let jacobian_finite = (0..task_jacobian.ncols())
            .all(|j| task_jacobian.col_as_slice(j).iter().all(|x| x.is_finite()));
        if !jacobian_finite {
            return Err(SolveError::Overflow {
                what: "the task Jacobian",
            });
        }
    }
    svd.compute(weighted.as_ref())
        .map_err(|_| SolveError::SvdFailed)
}
