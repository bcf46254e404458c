//! Pose IK under TRAC-IK's published protocol: per robot, random reachable targets (the
//! forward kinematics of uniform random joint positions within the ranges), each solved by
//! ikd's `Solver::solve_pose` and by the peer (k's `JacobianIkSolver`, see `peer`) from the
//! middle of the ranges, tolerance 1e-5, 5 ms budget, and every answer of both checked by
//! `verify` before it counts. A target's time is the whole solve, a failure's included: the
//! mean over targets is TRAC-IK's figure, and the ratio of the two means is the comparison.

pub(crate) mod arms;
mod peer;
mod verify;

use crate::robots::{centre, joint_ranges};
use crate::stats::Summary;
use crate::{interrupt, progress};
use arms::{Arm, ARMS};
use ikd_model::{ChainData, Pose};
use ikd_profile::Robot;
use ikd_solver::{PoseOptions, PoseRequest};
use peer::PosePeer;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use verify::Verifier;

/// How much to measure.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// Targets per robot.
    pub targets: usize,
    /// Only the arms marked for a quick run.
    pub quick: bool,
}

/// The protocol: TRAC-IK's tolerance and budget (ikd's defaults).
const OPTIONS: PoseOptions = PoseOptions::DEFAULT;
/// The random sequences of the targets and of the peer's restarts (fixed: every run draws
/// the same targets).
const TARGET_SEED: u64 = 0x1d6b_7a21;
const RESTART_SEED: u64 = 0x5eed_0f0b;
/// How often a long robot run reports its progress.
const PROGRESS_EVERY: Duration = Duration::from_secs(10);

/// What a run of the section records, beside its rows.
const METHOD: &str = "per robot, targets = FK (ikd's chain) of q drawn uniformly within the \
    joint ranges (continuous joints in [-pi, pi]; ChaCha8, fixed seed); each target solved by \
    ikd Solver::solve_pose (PoseOptions::DEFAULT: tolerance 1e-5 m and rad, 5 ms budget, \
    restarts until it is spent, 100 iterations per attempt; seed None = middle of the ranges; \
    the robot's default step settings) and then by the peer; each solve timed whole with \
    std::time::Instant, failures at their full time; an answer succeeds only if FK of its q \
    through ikd's chain is within the tolerance (position over the task's linear components; \
    rotation: the angle between the rotations, or for a 5-row task free about one axis the \
    angle between that axis of the target and of the answer) and q is within the ranges \
    exactly";

/// What each solver's answers and times contain, recorded with the results.
pub fn methods() -> serde_json::Value {
    serde_json::json!({
        "protocol": METHOD,
        "peer": peer::method(),
    })
}

/// One solver's results on one robot.
#[derive(Debug, Clone, Serialize)]
pub struct SolverRun {
    /// Answers that passed the check.
    pub successes: usize,
    /// Successes / targets.
    pub success_rate: f64,
    /// Answers the solver reported as converged.
    pub claimed: usize,
    /// Of those, the ones that failed the check (a solver's own measure disagreeing).
    pub claimed_unverified: usize,
    /// Time per target (ns), failures included at their full time.
    pub time: Summary,
    /// Mean iterations per target (ikd only: k does not report them).
    pub mean_iterations: Option<f64>,
    /// Mean restarts per target (attempts after the first).
    pub mean_restarts: f64,
    /// Largest position and rotation errors among the successes.
    pub worst_position_error: f64,
    pub worst_rotation_error: f64,
}

/// One robot.
#[derive(Debug, Clone, Serialize)]
pub struct IkResult {
    pub robot: String,
    /// The profile, or the URDF and chain.
    pub source: String,
    pub joints: usize,
    pub task_rows: usize,
    pub targets: usize,
    pub ikd: SolverRun,
    /// `None` when k cannot solve the task (`peer_unavailable` says why).
    pub peer: Option<SolverRun>,
    pub peer_unavailable: Option<String>,
    /// Peer mean time / ikd mean time (> 1: ikd is faster).
    pub peer_vs_ikd_mean: Option<f64>,
}

/// The section's rows, and why rows are missing.
#[derive(Debug, Clone, Default, Serialize)]
pub struct IkSection {
    pub rows: Vec<IkResult>,
    /// The corpus folder the corpus rows were read from.
    pub corpus: Option<PathBuf>,
    /// Why the corpus rows are missing (the corpus could not be had).
    pub corpus_skipped: Option<String>,
}

/// Accumulates one solver's answers.
struct Tally {
    samples: Vec<u64>,
    successes: usize,
    claimed: usize,
    claimed_unverified: usize,
    iterations: u64,
    restarts: u64,
    worst: (f64, f64),
}

impl Tally {
    fn new(targets: usize) -> Self {
        Self {
            samples: Vec::with_capacity(targets),
            successes: 0,
            claimed: 0,
            claimed_unverified: 0,
            iterations: 0,
            restarts: 0,
            worst: (0.0, 0.0),
        }
    }

    /// One answer: its time, whether the solver claimed convergence, the check, and the
    /// solver's restarts and iterations (0 where it does not say).
    fn add(
        &mut self,
        ns: u64,
        claimed: bool,
        check: &verify::Check,
        restarts: u32,
        iterations: u32,
    ) {
        self.samples.push(ns);
        self.restarts += u64::from(restarts);
        self.iterations += u64::from(iterations);
        let passed = check.passes(OPTIONS.tolerance);
        self.claimed += usize::from(claimed);
        self.claimed_unverified += usize::from(claimed && !passed);
        if passed {
            self.successes += 1;
            self.worst.0 = self.worst.0.max(check.position_error);
            self.worst.1 = self.worst.1.max(check.rotation_error);
        }
    }

    fn finish(mut self, iterations_reported: bool) -> SolverRun {
        let n = self.samples.len().max(1) as f64;
        SolverRun {
            successes: self.successes,
            success_rate: self.successes as f64 / n,
            claimed: self.claimed,
            claimed_unverified: self.claimed_unverified,
            time: Summary::of(&mut self.samples),
            mean_iterations: iterations_reported.then(|| self.iterations as f64 / n),
            mean_restarts: self.restarts as f64 / n,
            worst_position_error: self.worst.0,
            worst_rotation_error: self.worst.1,
        }
    }
}

fn since(start: Instant) -> u64 {
    u64::try_from(start.elapsed().as_nanos()).unwrap_or(u64::MAX)
}

/// The section's random reachable targets: FK of uniform random q within the joint ranges
/// (continuous joints in [-pi, pi]), from a fixed seed, so every run draws the same ones.
pub fn targets(robot: &Robot, count: usize) -> Vec<Pose> {
    let ranges = joint_ranges(robot);
    let mut random = ChaCha8Rng::seed_from_u64(TARGET_SEED);
    let mut data = ChainData::new(robot.chain());
    let mut q = vec![0.0; ranges.len()];
    (0..count)
        .map(|_| {
            for (q, &(lower, upper)) in q.iter_mut().zip(&ranges) {
                *q = random.random_range(lower..=upper);
            }
            robot.chain().forward_kinematics(&q, &mut data)
        })
        .collect()
}

/// Runs one robot: every target by ikd, then by the peer, before the next target (so that
/// noise on the shared cores hits both alike).
fn run_robot(arm: &Arm, robot: &Robot, count: usize) -> anyhow::Result<IkResult> {
    let solver = robot.solver();
    let ranges = joint_ranges(robot);
    let seed = centre(&ranges);
    let targets = targets(robot, count);
    let mut verifier = Verifier::new(robot)?;
    let peer = PosePeer::new(robot, OPTIONS.tolerance)?;
    let mut restarts = ChaCha8Rng::seed_from_u64(RESTART_SEED);
    let mut ws = solver.pose_workspace();
    let (mut ikd, mut k) = (Tally::new(count), Tally::new(count));
    let mut last_progress = Instant::now();
    for (i, target) in targets.iter().enumerate() {
        if last_progress.elapsed() >= PROGRESS_EVERY {
            interrupt::check()?;
            progress(format!(
                "ik: {} {i}/{count} targets, ikd {} and k {} verified",
                arm.label, ikd.successes, k.successes
            ));
            last_progress = Instant::now();
        }
        let request = PoseRequest {
            target,
            seed: None,
            options: OPTIONS,
        };
        let start = Instant::now();
        let report = solver.solve_pose(&mut ws, &request, robot.defaults())?;
        let ns = since(start);
        let check = verifier.check(report.q(), target);
        ikd.add(
            ns,
            report.converged(),
            &check,
            report.restarts,
            report.iterations,
        );
        if let Ok(peer) = &peer {
            let start = Instant::now();
            let answer = peer.solve(target, &seed, &ranges, OPTIONS.timeout, &mut restarts)?;
            let ns = since(start);
            let check = verifier.check(&answer.q, target);
            k.add(ns, answer.converged, &check, answer.attempts - 1, 0);
        }
    }
    let ikd = ikd.finish(true);
    let peer_run = peer.as_ref().ok().map(|_| k.finish(false));
    Ok(IkResult {
        robot: arm.label.into(),
        source: arm.describe(),
        joints: solver.joints(),
        task_rows: solver.rows(),
        targets: count,
        peer_vs_ikd_mean: peer_run
            .as_ref()
            .filter(|_| ikd.time.mean_ns > 0.0)
            .map(|p| p.time.mean_ns / ikd.time.mean_ns),
        ikd,
        peer: peer_run,
        peer_unavailable: peer.err(),
    })
}

/// Runs the section: every arm (a quick run: those marked quick), the corpus arms only when
/// the corpus can be had (else the section says why they are missing).
pub fn run(
    options: Options,
    robots_dir: &Path,
    corpus: Option<&Path>,
) -> anyhow::Result<IkSection> {
    let selected: Vec<&Arm> = ARMS.iter().filter(|a| a.quick || !options.quick).collect();
    let mut section = IkSection::default();
    if selected.iter().any(|a| a.in_corpus()) {
        match arms::locate_corpus(robots_dir, corpus) {
            Ok(dir) => section.corpus = Some(dir),
            Err(why) => {
                progress(format!("ik: the corpus robots are skipped: {why}"));
                section.corpus_skipped = Some(why);
            }
        }
    }
    for arm in selected {
        if arm.in_corpus() && section.corpus.is_none() {
            continue;
        }
        interrupt::check()?;
        let robot = arm.load(robots_dir, section.corpus.as_deref())?;
        progress(format!(
            "ik: {} ({} joints, {}-row task), {} targets",
            arm.label,
            robot.solver().joints(),
            robot.solver().rows(),
            options.targets
        ));
        section.rows.push(run_robot(arm, &robot, options.targets)?);
    }
    Ok(section)
}
