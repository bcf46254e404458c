//! The ikd step cut into its stages, rebuilt from the crates' public pieces so that each
//! stage can be timed without hooks in the solver: (1) forward kinematics + geometric
//! Jacobian (`Chain::jacobian`) + task rows (`Task::task_jacobian`); (2) the SVD of W J
//! (`ikd_solver::Svd`, the solver's own decomposition, warm-started the same way: one instance
//! for W₀J, one for W(σ̂)J inside the region); (3) the policy and δq (σ̂, the region laws for
//! λ and W, the SVD-form δq, speed and range limits, J δq). The whole step is timed separately
//! through `Solver::step`; the suite checks that both give the same δq.

use crate::policy;
use faer::Mat;
use ikd_model::ChainData;
use ikd_solver::{Solver, StepSettings, Svd, SvdMethod, MAX_JOINTS, MAX_TASK_ROWS};
use std::time::Instant;

/// Nanoseconds of each stage of one step.
#[derive(Debug, Clone, Copy, Default)]
pub struct StageTimes {
    pub jacobian_ns: u64,
    pub svd_ns: u64,
    pub policy_ns: u64,
}

/// Scratch for the staged step of one solver.
pub struct StagedStep<'a> {
    solver: &'a Solver,
    settings: StepSettings,
    data: ChainData,
    geometric: Mat<f64>,
    task: Mat<f64>,
    weighted: Mat<f64>,
    svd: Svd,
    weighted_svd: Svd,
    /// Whether the previous step decomposed W(σ̂)J (then `weighted_svd` is its warm start).
    weighted_recent: bool,
    dq: [f64; MAX_JOINTS],
}

fn nanos(from: Instant, to: Instant) -> u64 {
    u64::try_from(to.duration_since(from).as_nanos()).unwrap_or(u64::MAX)
}

/// `weighted = diag(weights) · task`, then its SVD.
fn decompose(svd: &mut Svd, weighted: &mut Mat<f64>, task: &Mat<f64>, weights: &[f64]) {
    for r in 0..task.nrows() {
        for c in 0..task.ncols() {
            weighted[(r, c)] = weights[r] * task[(r, c)];
        }
    }
    svd.compute(weighted.as_ref())
        .expect("the SVD of a finite Jacobian converges");
}

impl<'a> StagedStep<'a> {
    pub fn new(solver: &'a Solver, settings: StepSettings, method: SvdMethod) -> Self {
        let (m, n) = (solver.rows(), solver.joints());
        Self {
            solver,
            settings,
            data: ChainData::new(solver.chain()),
            geometric: Mat::zeros(6, n),
            task: Mat::zeros(m, n),
            weighted: Mat::zeros(m, n),
            svd: Svd::new(m, n, method),
            weighted_svd: Svd::new(m, n, method),
            weighted_recent: false,
            dq: [0.0; MAX_JOINTS],
        }
    }

    /// δq of the last [`StagedStep::run`].
    pub fn dq(&self) -> &[f64] {
        &self.dq[..self.solver.joints()]
    }

    /// One step at `q` for `dx` over `dt`, timing each stage (each boundary is one clock read).
    pub fn run(&mut self, q: &[f64], dx: &[f64], dt: f64) -> StageTimes {
        let (m, n) = (self.solver.rows(), self.solver.joints());
        let t0 = Instant::now();
        self.solver
            .chain()
            .jacobian(q, &mut self.data, self.geometric.as_mut());
        let rotation = self.data.tip_pose().rotation;
        self.solver
            .task()
            .task_jacobian(self.geometric.as_ref(), &rotation, self.task.as_mut());
        let t1 = Instant::now();
        let base = policy::base_weights(&self.settings);
        decompose(&mut self.svd, &mut self.weighted, &self.task, &base[..m]);
        let t2 = Instant::now();
        let sigma_hat = policy::sigma_hat(&self.settings, q, || self.svd.smallest());
        let choice = policy::choose(&self.settings, sigma_hat, m);
        let mut reweigh_ns = 0;
        if choice.reweighted {
            let t = Instant::now();
            if !self.weighted_recent {
                self.weighted_svd.warm_start_from(&self.svd);
            }
            decompose(
                &mut self.weighted_svd,
                &mut self.weighted,
                &self.task,
                &choice.weights[..m],
            );
            reweigh_ns = nanos(t, Instant::now());
        }
        self.weighted_recent = choice.reweighted;
        let svd = if choice.reweighted {
            &self.weighted_svd
        } else {
            &self.svd
        };
        self.dq = [0.0; MAX_JOINTS];
        let (s, u, v) = (svd.s(), svd.u(), svd.v());
        let lambda2 = choice.lambda * choice.lambda;
        for i in 0..m.min(n) {
            let sigma = s[i];
            let gain = if choice.lambda == 0.0 {
                if sigma > self.settings.rank_tolerance * s[0] && sigma > 0.0 {
                    1.0 / sigma
                } else {
                    0.0
                }
            } else {
                sigma / (sigma * sigma + lambda2)
            };
            let projection: f64 = (0..m).map(|r| u[(r, i)] * choice.weights[r] * dx[r]).sum();
            for j in 0..n {
                self.dq[j] += gain * projection * v[(j, i)];
            }
        }
        let limits = self.solver.limits();
        limits.scale_to_velocity(&mut self.dq[..n], dt);
        limits.clip_to_range(q, &mut self.dq[..n]);
        // J δq, as the solver reports it (black_box: nothing here reads it).
        let mut achieved = [0.0; MAX_TASK_ROWS];
        for (r, a) in achieved[..m].iter_mut().enumerate() {
            *a = (0..n).map(|j| self.task[(r, j)] * self.dq[j]).sum();
        }
        std::hint::black_box(&achieved);
        let t3 = Instant::now();
        StageTimes {
            jacobian_ns: nanos(t0, t1),
            svd_ns: nanos(t1, t2) + reweigh_ns,
            policy_ns: nanos(t2, t3).saturating_sub(reweigh_ns),
        }
    }
}
