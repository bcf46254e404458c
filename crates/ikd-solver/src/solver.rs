use crate::settings::{all_finite, domain};
use crate::svd::{Svd, SvdMethod, SvdStats};
use crate::{
    region, JointLimits, LambdaRule, Mode, Overrides, SigmaHat, SolveError, StepReport,
    StepSettings, WeightRule, MAX_JOINTS, MAX_TASK_ROWS,
};
use faer::Mat;
use ikd_model::{Chain, ChainData, Task};

/// The immutable part of a robot's IK: its chain, task and joint limits. Shared by every
/// caller; each caller steps it with its own [`Workspace`].
#[derive(Debug, Clone)]
pub struct Solver {
    chain: Chain,
    task: Task,
    limits: JointLimits,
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
    task_jacobian: Mat<f64>,
    weighted: Mat<f64>,
    /// SVD of W₀J, the weighting outside the singular region.
    svd: Svd,
    /// SVD of W(σ̂)J inside the region. A second instance so that each warm start follows its
    /// own matrix from step to step: W(σ̂)J's vectors differ from W₀J's as w → w_min.
    weighted_svd: Svd,
    /// Whether the previous step decomposed W(σ̂)J, i.e. `weighted_svd` is a warm start for it.
    weighted_svd_recent: bool,
    weighted_dx: [f64; MAX_TASK_ROWS],
    report: StepReport,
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
        self.svd.method()
    }
    /// Chooses the SVD method of the following steps; a warm method starts cold.
    pub fn set_svd_method(&mut self, method: SvdMethod) {
        self.svd.set_method(method);
        self.weighted_svd.set_method(method);
    }
    /// How the steps' decompositions went (both W₀J and W(σ̂)J), e.g. how often the warm
    /// start fell back to faer.
    pub fn svd_stats(&self) -> SvdStats {
        self.svd.stats() + self.weighted_svd.stats()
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
            svd: Svd::new(m, n, SvdMethod::default()),
            weighted_svd: Svd::new(m, n, SvdMethod::default()),
            weighted_svd_recent: false,
            weighted_dx: [0.0; MAX_TASK_ROWS],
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

    /// [`Solver::resolve`]'s order without the overrides: counts, finiteness (q, dx, dt,
    /// settings), domains (dt, settings), joint ranges.
    fn check_input(
        &self,
        input: &StepInput<'_>,
        settings: &StepSettings,
    ) -> Result<(), SolveError> {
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
    pub fn step<'w>(
        &self,
        ws: &'w mut Workspace,
        input: &StepInput<'_>,
        settings: &StepSettings,
    ) -> Result<&'w StepReport, SolveError> {
        self.check_input(input, settings)?;
        let (m, n) = (self.rows(), self.joints());
        let k = m.min(n);

        self.chain
            .jacobian(input.q, &mut ws.chain_data, ws.geometric.as_mut());
        let rotation = ws.chain_data.tip_pose().rotation;
        self.task
            .task_jacobian(ws.geometric.as_ref(), &rotation, ws.task_jacobian.as_mut());

        // The weighting outside the region decides σ̂; inside, W may move away from it.
        let mut weights = [1.0; MAX_TASK_ROWS];
        if let (Mode::Wdls, WeightRule::Fixed(w)) = (settings.mode, settings.weights) {
            weights[..m].copy_from_slice(&w[..m]);
        }
        decompose(&mut ws.svd, &mut ws.weighted, &ws.task_jacobian, &weights)?;
        let sigma_hat = match settings.sigma_hat {
            SigmaHat::Exact => ws.svd.smallest(),
            SigmaHat::AbsCosJoint(j) => input.q[j].cos().abs(),
        };
        let in_region = settings.uses_region() && sigma_hat < settings.epsilon;

        let lambda = match (settings.mode, settings.lambda) {
            (Mode::Pinv, _) => 0.0,
            (_, LambdaRule::Fixed(l)) => l,
            (_, LambdaRule::Region { lambda_max }) => {
                region::damping(sigma_hat, settings.epsilon, lambda_max)
            }
        };
        let mut reweighted = false;
        if let (Mode::Wdls, WeightRule::Region { w_min, variable }) =
            (settings.mode, settings.weights)
        {
            let w = region::weight(sigma_hat, settings.epsilon, w_min);
            if w != 1.0 {
                for (weight, _) in weights[..m].iter_mut().zip(variable).filter(|(_, v)| *v) {
                    *weight = w;
                }
                // On entering the region W(σ̂) ≈ W₀: W₀J's vectors are the better warm start.
                if !ws.weighted_svd_recent {
                    ws.weighted_svd.warm_start_from(&ws.svd);
                }
                decompose(
                    &mut ws.weighted_svd,
                    &mut ws.weighted,
                    &ws.task_jacobian,
                    &weights,
                )?;
                reweighted = true;
            }
        }
        ws.weighted_svd_recent = reweighted;
        let svd = if reweighted {
            &ws.weighted_svd
        } else {
            &ws.svd
        };

        for ((weighted, w), dx) in ws.weighted_dx.iter_mut().zip(&weights).zip(input.dx) {
            *weighted = w * dx;
        }
        let report = &mut ws.report;
        report.dq = [0.0; MAX_JOINTS];
        // Column slices rather than indexing (one bounds check per column, not per entry).
        let (u, s, v) = (svd.u(), svd.singular_values(), svd.v());
        let sigma_max = s[0];
        for (i, &sigma) in s.iter().enumerate() {
            let gain = if lambda == 0.0 {
                if sigma > settings.rank_tolerance * sigma_max && sigma > 0.0 {
                    1.0 / sigma
                } else {
                    0.0
                }
            } else {
                sigma / (sigma * sigma + lambda * lambda)
            };
            let projection = dot(column(u, i), &ws.weighted_dx[..m]);
            let coefficient = gain * projection;
            for (d, x) in report.dq[..n].iter_mut().zip(column(v, i)) {
                *d += coefficient * x;
            }
        }

        report.velocity_scale = self.limits.scale_to_velocity(&mut report.dq[..n], input.dt);
        report.scaled = report.velocity_scale < 1.0;
        report.clipped_joints = self.limits.clip_to_range(input.q, &mut report.dq[..n]);
        report.clipped = report.clipped_joints != 0;

        // J δq column by column: each row still sums over j in order.
        let achieved = &mut report.achieved_dx[..m];
        achieved.fill(0.0);
        for (j, d) in report.dq[..n].iter().enumerate() {
            for (a, x) in achieved.iter_mut().zip(ws.task_jacobian.col_as_slice(j)) {
                *a += x * d;
            }
        }
        for ((error, a), dx) in report.task_error.iter_mut().zip(&*achieved).zip(input.dx) {
            *error = dx - a;
        }
        report.singular_values[..k].copy_from_slice(s);
        let degenerate = column(u, k - 1);
        let largest = degenerate
            .iter()
            .fold(0.0f64, |l, &x| if x.abs() > l.abs() { x } else { l });
        let sign = if largest < 0.0 { -1.0 } else { 1.0 };
        for (d, x) in report.degenerate_direction.iter_mut().zip(degenerate) {
            *d = sign * x;
        }
        report.lambda = lambda;
        report.weights = weights;
        report.sigma_hat = sigma_hat;
        report.in_singular_region = in_region;
        report.condition_number = sigma_max / s[k - 1];
        Ok(report)
    }
}

/// Column `i` of `m`, whose columns are contiguous (a `Mat`, or an [`Svd`]'s kernel view).
fn column(m: faer::MatRef<'_, f64>, i: usize) -> &[f64] {
    m.col(i)
        .try_as_col_major()
        .expect("the solver's matrices have contiguous columns")
        .as_slice()
}

/// x · y, summed in order.
fn dot(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).fold(0.0, |sum, (a, b)| sum + a * b)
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

/// SVD of `diag(weights) · task_jacobian` (formed in `weighted`) into `svd`.
///
/// Refuses weights so large that W·J's squared norm overflows (1e308 on a unit-scale
/// Jacobian), as an [`SolveError::InvalidSetting`] naming the largest weight: then some σ²
/// (in the SVD and in the step's gains) is not finite and the step is meaningless. A finite
/// ‖W·J‖² bounds every σ². If no weight exceeds 1, the Jacobian itself is to blame and the
/// SVD reports it.
fn decompose(
    svd: &mut Svd,
    weighted: &mut Mat<f64>,
    task_jacobian: &Mat<f64>,
    weights: &[f64; MAX_TASK_ROWS],
) -> Result<(), SolveError> {
    let mut squared_norm = 0.0;
    for j in 0..weighted.ncols() {
        let column = weighted.col_as_slice_mut(j);
        for ((out, x), w) in column
            .iter_mut()
            .zip(task_jacobian.col_as_slice(j))
            .zip(weights)
        {
            *out = w * x;
            squared_norm += *out * *out;
        }
    }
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
    }
    svd.compute(weighted.as_ref())
        .map_err(|_| SolveError::SvdFailed)
}
