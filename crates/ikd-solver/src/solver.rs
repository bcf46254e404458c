use crate::svd::Svd;
use crate::{
    region, JointLimits, LambdaRule, Mode, SigmaHat, SolveError, StepReport, StepSettings,
    WeightRule, MAX_JOINTS, MAX_TASK_ROWS,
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
    svd: Svd,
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
}

fn require_finite(values: &[f64], what: &'static str) -> Result<(), SolveError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(SolveError::NonFinite { what })
    }
}

impl Solver {
    pub fn new(chain: Chain, task: Task, limits: JointLimits) -> Result<Self, SolveError> {
        if chain.dof() > MAX_JOINTS {
            return Err(SolveError::TooManyJoints(chain.dof()));
        }
        if limits.joints().len() != chain.dof() {
            return Err(SolveError::InvalidSetting(format!(
                "{} joint limits for a {}-joint chain",
                limits.joints().len(),
                chain.dof()
            )));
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
            svd: Svd::new(m, n),
            weighted_dx: [0.0; MAX_TASK_ROWS],
            report: StepReport::empty(n, m),
        }
    }

    fn check_input(
        &self,
        input: &StepInput<'_>,
        settings: &StepSettings,
    ) -> Result<(), SolveError> {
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
        require_finite(input.q, "q")?;
        require_finite(input.dx, "dx")?;
        if !(input.dt.is_finite() && input.dt > 0.0) {
            return Err(SolveError::InvalidSetting(format!(
                "dt must be > 0 seconds, not {}",
                input.dt
            )));
        }
        settings.validate(self.rows(), self.joints())?;
        self.limits.check_position(input.q, &self.chain)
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
        self.decompose(ws, &weights)?;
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
        if let (Mode::Wdls, WeightRule::Region { w_min, variable }) =
            (settings.mode, settings.weights)
        {
            let w = region::weight(sigma_hat, settings.epsilon, w_min);
            if w != 1.0 {
                for (weight, _) in weights[..m].iter_mut().zip(variable).filter(|(_, v)| *v) {
                    *weight = w;
                }
                self.decompose(ws, &weights)?;
            }
        }

        for i in 0..m {
            ws.weighted_dx[i] = weights[i] * input.dx[i];
        }
        let report = &mut ws.report;
        report.dq = [0.0; MAX_JOINTS];
        let sigma_max = ws.svd.s[0];
        for i in 0..k {
            let sigma = ws.svd.s[i];
            let gain = if lambda == 0.0 {
                if sigma > settings.rank_tolerance * sigma_max && sigma > 0.0 {
                    1.0 / sigma
                } else {
                    0.0
                }
            } else {
                sigma / (sigma * sigma + lambda * lambda)
            };
            let mut projection = 0.0;
            for r in 0..m {
                projection += ws.svd.u[(r, i)] * ws.weighted_dx[r];
            }
            let coefficient = gain * projection;
            for j in 0..n {
                report.dq[j] += coefficient * ws.svd.v[(j, i)];
            }
        }

        report.velocity_scale = self.limits.scale_to_velocity(&mut report.dq[..n], input.dt);
        report.scaled = report.velocity_scale < 1.0;
        report.clipped_joints = self.limits.clip_to_range(input.q, &mut report.dq[..n]);
        report.clipped = report.clipped_joints != 0;

        for r in 0..m {
            let mut achieved = 0.0;
            for j in 0..n {
                achieved += ws.task_jacobian[(r, j)] * report.dq[j];
            }
            report.achieved_dx[r] = achieved;
            report.task_error[r] = input.dx[r] - achieved;
        }
        for i in 0..k {
            report.singular_values[i] = ws.svd.s[i];
        }
        let mut largest = 0.0f64;
        for r in 0..m {
            let x = ws.svd.u[(r, k - 1)];
            if x.abs() > largest.abs() {
                largest = x;
            }
        }
        let sign = if largest < 0.0 { -1.0 } else { 1.0 };
        for r in 0..m {
            report.degenerate_direction[r] = sign * ws.svd.u[(r, k - 1)];
        }
        report.lambda = lambda;
        report.weights = weights;
        report.sigma_hat = sigma_hat;
        report.in_singular_region = in_region;
        report.condition_number = sigma_max / ws.svd.s[k - 1];
        Ok(report)
    }

    /// SVD of `diag(weights) · J_task` into the workspace.
    fn decompose(
        &self,
        ws: &mut Workspace,
        weights: &[f64; MAX_TASK_ROWS],
    ) -> Result<(), SolveError> {
        for r in 0..self.rows() {
            for j in 0..self.joints() {
                ws.weighted[(r, j)] = weights[r] * ws.task_jacobian[(r, j)];
            }
        }
        ws.svd
            .compute(ws.weighted.as_ref())
            .map_err(|_| SolveError::SvdFailed)
    }
}
