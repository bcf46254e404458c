//! In-process step benchmark: per robot and scenario, the cost of each stage and of the whole
//! `Solver::step` (warm-started SVD, the default, and faer every step), against the peer's
//! Jacobian and step on the same configurations. Every kind of measurement is taken on the same
//! configuration before moving to the next, so noise from the shared cores lands on all of
//! them alike and the ratios compare like with like.

use crate::floor::{self, CholeskyFloor};
use crate::interrupt;
use crate::kdl::{self, KdlPeer};
use crate::peer::{self, Peer};
use crate::progress;
use crate::stages::StagedStep;
use crate::stats::{ratio, Summary};
use crate::trajectory::{self, Scenario, Step, Sweep};
use ikd_profile::Robot;
use ikd_solver::{Posture, StepInput, StepSettings, SvdMethod, Workspace};
use serde::Serialize;
use std::time::Instant;

/// How much to measure.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// Consecutive control steps per scenario.
    pub steps: usize,
    /// Timed passes over them, after the untimed agreement pass (which also warms the caches
    /// and the warm-started SVDs).
    pub passes: usize,
}

/// Stage costs of the staged ikd step (see `stages`).
#[derive(Debug, Clone, Serialize)]
pub struct Stages {
    /// `Solver::evaluate`: forward kinematics + geometric Jacobian + task rows.
    pub jacobian: Summary,
    /// `Solver::decompose` + `Solver::decompose_reweighted`: SVD of W₀J, plus of W(σ̂)J
    /// inside the region when the weights vary.
    pub svd: Summary,
    /// `Solver::policy` + `solve` + `limit` + `report`: σ̂, λ and W, SVD-form δq, speed and
    /// range limits, J δq and the rest of the report.
    pub policy: Summary,
}

/// How closely ikd and the peer agree (computed once over all steps, untimed).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Agreement {
    /// Largest |J_ikd − J_k| entry of the 6×n geometric Jacobians.
    pub jacobian_max_abs: f64,
    /// Largest ‖δq_ikd − δq_k‖∞ / max(‖δq_ikd‖∞, 1e-9) over the steps.
    pub dq_max_rel: f64,
    /// Largest ‖δq_staged − δq_step‖∞: the stages called one by one do what the step does.
    pub staged_dq_max_abs: f64,
    /// Largest ‖δq_ikd − δq_KDL‖∞ / max(‖δq_ikd‖∞, 1e-9) over the configurations outside the
    /// singular region where ikd's step was not limited: both are then the pseudo-inverse
    /// step (KDL damps only singular values below ε, ikd all of them, inside the region).
    pub kdl_dq_max_rel_outside_region: Option<f64>,
}

/// How the warm-started SVD of the default step fared (from `Workspace::svd_stats`).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct WarmStart {
    pub warm: u64,
    pub cold: u64,
    pub fallbacks: u64,
    pub mean_sweeps: f64,
}

/// One robot and scenario.
#[derive(Debug, Clone, Serialize)]
pub struct StepResult {
    pub robot: String,
    /// Whether the robot is an arm of the real-robot corpus (example-robot-data).
    pub corpus: bool,
    pub scenario: Scenario,
    /// Task rows m × joints n.
    pub shape: String,
    pub configurations: usize,
    /// The joint the singular path sweeps, and where σ̂ is smallest on it.
    pub sweep: Option<Sweep>,
    /// Fraction of the configurations with σ̂ < ε (the region policy acting).
    pub in_region_fraction: f64,
    /// The whole `Solver::step`, default (warm-started) SVD: median and p99.
    pub median_ns: u64,
    pub p99_ns: u64,
    /// The peer's whole step, median.
    pub peer_median_ns: u64,
    /// Peer median / ikd median (> 1: ikd is faster).
    pub speedup_vs_peer: Option<f64>,
    /// Peer Jacobian median / ikd stage-1 median.
    pub jacobian_speedup_vs_peer: Option<f64>,
    /// `Solver::step` alone: one more pass over the configurations with nothing timed in
    /// between, as a control loop runs it (the interleaved `step` shares the caches with
    /// every other subject on each configuration).
    pub step_alone: Summary,
    /// The step's p99 over its median, in the pass alone.
    pub p99_over_median: Option<f64>,
    /// The Cholesky floor's step (see `floor`).
    pub floor_step: Summary,
    /// ikd's step median over the floor's (≥ 1: how far above the floor the exact step is).
    pub step_over_floor: Option<f64>,
    /// KDL's `ChainIkSolverVel_wdls` step, where this build and this robot have one.
    pub kdl_step: Option<Summary>,
    /// KDL median / ikd median (> 1: ikd is faster).
    pub speedup_vs_kdl: Option<f64>,
    /// Why there is no KDL column for this robot.
    pub kdl_missing: Option<String>,
    pub step: Summary,
    /// `Solver::step` with faer's SVD every step (`SvdMethod::Faer`).
    pub step_faer_svd: Summary,
    /// `Solver::step` with both null-space objectives on (see [`null_space_settings`]).
    pub step_null_space: Summary,
    /// Its median over the plain step's (the null-space term's cost; 1.25 = 25 % more).
    pub null_space_cost: Option<f64>,
    pub stages: Stages,
    pub peer_step: Summary,
    pub peer_jacobian: Summary,
    pub agreement: Agreement,
    pub warm_start: WarmStart,
}

/// One `Solver::step` with the robot's default settings.
fn step(robot: &Robot, ws: &mut Workspace, s: &Step) -> anyhow::Result<()> {
    step_with(robot, ws, s, robot.defaults())
}

fn step_with(
    robot: &Robot,
    ws: &mut Workspace,
    s: &Step,
    settings: &StepSettings,
) -> anyhow::Result<()> {
    let input = StepInput {
        q: &s.q,
        dx: &s.dx,
        dt: robot.dt(),
    };
    robot.solver().step(ws, &input, settings)?;
    Ok(())
}

/// The robot's defaults with both null-space objectives on: limit avoidance and a pull
/// towards the middle of the ranges, gain 1 each (their cost does not depend on the gains).
fn null_space_settings(robot: &Robot) -> StepSettings {
    let solver = robot.solver();
    let q_rest = solver.limits().middle();
    let mut settings = *robot.defaults();
    settings.redundancy.limit_avoidance = 1.0;
    settings.redundancy.posture = Some(Posture { q_rest, gain: 1.0 });
    settings
}

fn since(start: Instant) -> u64 {
    u64::try_from(start.elapsed().as_nanos()).unwrap_or(u64::MAX)
}

fn max_abs_diff(a: impl Iterator<Item = f64>, b: impl Iterator<Item = f64>) -> f64 {
    a.zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// What the measurement loop needs for one robot.
struct Subjects<'r> {
    robot: &'r Robot,
    staged: StagedStep<'r>,
    warm: Workspace,
    faer: Workspace,
    null_space: Workspace,
    null_space_settings: StepSettings,
    peer: &'r Peer,
    floor: CholeskyFloor<'r>,
    kdl: Option<KdlPeer>,
}

impl<'r> Subjects<'r> {
    fn new(robot: &'r Robot, peer: &'r Peer, kdl: Option<KdlPeer>) -> Self {
        let solver = robot.solver();
        let mut faer = solver.workspace();
        faer.set_svd_method(SvdMethod::Faer);
        Self {
            robot,
            staged: StagedStep::new(solver, *robot.defaults(), SvdMethod::default()),
            warm: solver.workspace(),
            faer,
            null_space: solver.workspace(),
            null_space_settings: null_space_settings(robot),
            peer,
            floor: CholeskyFloor::new(robot),
            kdl,
        }
    }

    /// One untimed pass: agreement of every measured path, and the region fraction.
    fn check(&mut self, steps: &[Step]) -> anyhow::Result<(Agreement, f64)> {
        let mut a = Agreement {
            jacobian_max_abs: 0.0,
            dq_max_rel: 0.0,
            staged_dq_max_abs: 0.0,
            kdl_dq_max_rel_outside_region: None,
        };
        let mut in_region = 0usize;
        let dt = self.robot.dt();
        for s in steps {
            self.staged.run(&s.q, &s.dx, dt)?;
            step(self.robot, &mut self.warm, s)?;
            step_with(
                self.robot,
                &mut self.null_space,
                s,
                &self.null_space_settings,
            )?;
            let report = self.warm.report();
            in_region += usize::from(report.in_singular_region);
            let dq = report.dq();
            a.staged_dq_max_abs = a.staged_dq_max_abs.max(max_abs_diff(
                dq.iter().copied(),
                self.staged.dq().iter().copied(),
            ));
            let peer_dq = self.peer.step(&s.q, &s.dx, dt)?;
            let scale = dq.iter().fold(1e-9f64, |m, x| m.max(x.abs()));
            a.dq_max_rel = a
                .dq_max_rel
                .max(max_abs_diff(dq.iter().copied(), peer_dq.into_iter()) / scale);
            let plain = !(report.in_singular_region || report.scaled || report.clipped);
            if let (true, Some(kdl)) = (plain, self.kdl.as_mut()) {
                let difference =
                    max_abs_diff(dq.iter().copied(), kdl.step(&s.q, &s.dx)?.iter().copied());
                let worst = a.kdl_dq_max_rel_outside_region.get_or_insert(0.0);
                *worst = worst.max(difference / scale);
            }
            let peer_j = self.peer.jacobian(&s.q)?;
            let ikd_j = self.warm.geometric_jacobian();
            let ikd_entries = (0..ikd_j.ncols()).flat_map(|c| (0..6).map(move |r| ikd_j[(r, c)]));
            a.jacobian_max_abs = a
                .jacobian_max_abs
                .max(max_abs_diff(ikd_entries, peer_j.iter().copied()));
        }
        Ok((a, in_region as f64 / steps.len().max(1) as f64))
    }
}

/// Samples of every measured path, one per configuration per pass (allocated up front, so
/// no timed interval includes a reallocation).
struct Samples {
    jacobian: Vec<u64>,
    svd: Vec<u64>,
    policy: Vec<u64>,
    step: Vec<u64>,
    step_faer: Vec<u64>,
    step_null_space: Vec<u64>,
    peer_step: Vec<u64>,
    peer_jacobian: Vec<u64>,
    floor: Vec<u64>,
    kdl: Vec<u64>,
    step_alone: Vec<u64>,
}

impl Samples {
    fn with_capacity(n: usize) -> Self {
        let v = || Vec::with_capacity(n);
        Self {
            jacobian: v(),
            svd: v(),
            policy: v(),
            step: v(),
            step_faer: v(),
            step_null_space: v(),
            peer_step: v(),
            peer_jacobian: v(),
            floor: v(),
            kdl: v(),
            step_alone: v(),
        }
    }
}

fn measure(subjects: &mut Subjects<'_>, steps: &[Step], passes: usize) -> anyhow::Result<Samples> {
    let mut out = Samples::with_capacity(passes * steps.len());
    let dt = subjects.robot.dt();
    for _ in 0..passes {
        for s in steps {
            let t = subjects.staged.run(&s.q, &s.dx, dt)?;
            out.jacobian.push(t.jacobian_ns);
            out.svd.push(t.svd_ns);
            out.policy.push(t.policy_ns);
            let start = Instant::now();
            step(subjects.robot, &mut subjects.warm, s)?;
            out.step.push(since(start));
            let start = Instant::now();
            step(subjects.robot, &mut subjects.faer, s)?;
            out.step_faer.push(since(start));
            let start = Instant::now();
            let settings = &subjects.null_space_settings;
            step_with(subjects.robot, &mut subjects.null_space, s, settings)?;
            out.step_null_space.push(since(start));
            let start = Instant::now();
            std::hint::black_box(subjects.peer.step(&s.q, &s.dx, dt)?);
            out.peer_step.push(since(start));
            let start = Instant::now();
            std::hint::black_box(subjects.peer.jacobian(&s.q)?);
            out.peer_jacobian.push(since(start));
            let start = Instant::now();
            std::hint::black_box(subjects.floor.step(&s.q, &s.dx, dt));
            out.floor.push(since(start));
            if let Some(kdl) = subjects.kdl.as_mut() {
                let start = Instant::now();
                std::hint::black_box(kdl.step(&s.q, &s.dx)?);
                out.kdl.push(since(start));
            }
        }
    }
    for s in steps {
        let start = Instant::now();
        step(subjects.robot, &mut subjects.warm, s)?;
        out.step_alone.push(since(start));
    }
    Ok(out)
}

/// Runs one robot through both scenarios; its rows are named `label`, and `corpus` says
/// whether it is an arm of the real-robot corpus.
pub fn run_robot(
    robot: &Robot,
    label: &str,
    corpus: bool,
    options: Options,
) -> anyhow::Result<Vec<StepResult>> {
    let peer = Peer::new(robot)?;
    let shape = format!("{}x{}", robot.solver().rows(), robot.solver().joints());
    let mut results = Vec::new();
    for scenario in Scenario::ALL {
        interrupt::check()?;
        progress(format!(
            "in-process: {label} {} ({shape}), {} steps x {} passes",
            scenario.as_str(),
            options.steps,
            options.passes
        ));
        let trajectory = trajectory::build(robot, scenario, options.steps)?;
        let steps = trajectory.steps;
        let (kdl, kdl_missing) = match KdlPeer::new(robot) {
            Ok(kdl) => (Some(kdl), None),
            Err(why) => (None, Some(why)),
        };
        let mut subjects = Subjects::new(robot, &peer, kdl);
        let (agreement, in_region_fraction) = subjects.check(&steps)?;
        let before = subjects.warm.svd_stats();
        let mut samples = measure(&mut subjects, &steps, options.passes)?;
        let svd = subjects.warm.svd_stats();
        let warm = svd.warm - before.warm;
        let step = Summary::of(&mut samples.step);
        let peer_step = Summary::of(&mut samples.peer_step);
        let jacobian = Summary::of(&mut samples.jacobian);
        let peer_jacobian = Summary::of(&mut samples.peer_jacobian);
        let step_null_space = Summary::of(&mut samples.step_null_space);
        let floor_step = Summary::of(&mut samples.floor);
        let step_alone = Summary::of(&mut samples.step_alone);
        let kdl_step = subjects
            .kdl
            .is_some()
            .then(|| Summary::of(&mut samples.kdl));
        results.push(StepResult {
            robot: label.to_string(),
            corpus,
            scenario,
            shape: shape.clone(),
            configurations: steps.len(),
            sweep: trajectory.sweep,
            in_region_fraction,
            median_ns: step.p50_ns,
            p99_ns: step.p99_ns,
            peer_median_ns: peer_step.p50_ns,
            speedup_vs_peer: ratio(peer_step.p50_ns, step.p50_ns),
            jacobian_speedup_vs_peer: ratio(peer_jacobian.p50_ns, jacobian.p50_ns),
            p99_over_median: ratio(step_alone.p99_ns, step_alone.p50_ns),
            step_alone,
            step_over_floor: ratio(step.p50_ns, floor_step.p50_ns),
            floor_step,
            speedup_vs_kdl: kdl_step.as_ref().and_then(|k| ratio(k.p50_ns, step.p50_ns)),
            kdl_step,
            kdl_missing,
            step,
            step_faer_svd: Summary::of(&mut samples.step_faer),
            null_space_cost: ratio(step_null_space.p50_ns, step.p50_ns),
            step_null_space,
            stages: Stages {
                jacobian,
                svd: Summary::of(&mut samples.svd),
                policy: Summary::of(&mut samples.policy),
            },
            peer_step,
            peer_jacobian,
            agreement,
            warm_start: WarmStart {
                warm,
                cold: svd.cold - before.cold,
                fallbacks: svd.fallbacks - before.fallbacks,
                mean_sweeps: (svd.sweeps - before.sweeps) as f64 / warm.max(1) as f64,
            },
        });
    }
    Ok(results)
}

/// Method notes recorded with the in-process results.
pub fn methods() -> serde_json::Value {
    serde_json::json!({
        "ikd_step": "Solver::step with the robot's default settings (warm-started SVD), one call per configuration, timed with std::time::Instant",
        "ikd_step_faer_svd": "the same with Workspace::set_svd_method(SvdMethod::Faer)",
        "ikd_step_null_space": "the same with limit avoidance and a posture at mid-range (gain 1 each) in the null space; null_space_cost = its median / the plain step's",
        "ikd_stages": "the solver's stages that Solver::step runs, called in its order on a workspace of their own, input check untimed: Solver::evaluate | Solver::decompose + Solver::decompose_reweighted | Solver::policy + solve + limit + report",
        "peer_step": peer::STEP_METHOD,
        "peer_jacobian": peer::JACOBIAN_METHOD,
        "cholesky_floor": floor::METHOD,
        "kdl_step": kdl::METHOD,
    })
}
