//! Shared set-up for the solver tests: robots loaded from the real files in the repository.
#![allow(dead_code)]

use ikd_model::{ChainSpec, Task};
use ikd_profile::Robot;
use ikd_solver::{
    JointLimit, JointLimits, SolveError, Solver, StepInput, StepReport, StepSettings, Workspace,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;

pub fn repo() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

pub fn profile(name: &str) -> Robot {
    Robot::resolve(name, &repo().join("robots"), &ChainSpec::default()).expect("profile loads")
}

pub fn fixture(file: &str) -> Robot {
    Robot::from_urdf(&repo().join("tests/urdf").join(file), &ChainSpec::default())
        .expect("fixture loads")
}

/// The same chain and task without any joint limit, so that a step's δq is the bare formula.
pub fn unlimited(solver: &Solver) -> Solver {
    let free = JointLimit {
        position: None,
        velocity: None,
    };
    Solver::new(
        solver.chain().clone(),
        Task::clone(solver.task()),
        JointLimits::new(vec![free; solver.joints()]),
    )
    .unwrap()
}

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A configuration well inside the joint ranges (middle 80 %), continuous joints in ±π.
pub fn random_q(solver: &Solver, rng: &mut ChaCha8Rng) -> Vec<f64> {
    solver
        .limits()
        .joints()
        .iter()
        .map(|l| match l.position {
            Some((lo, hi)) => {
                let pad = 0.1 * (hi - lo);
                rng.random_range(lo + pad..hi - pad)
            }
            None => rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
        })
        .collect()
}

pub fn random_vec(len: usize, scale: f64, rng: &mut ChaCha8Rng) -> Vec<f64> {
    (0..len).map(|_| rng.random_range(-scale..scale)).collect()
}

/// The control period of the tests' steps (the TR400's 100 Hz).
pub const DT: f64 = 0.01;

/// The input of the random-stepping tests: `random_q` and a task increment with entries in
/// ±`scale` (0.01: a step of a few mm or mrad).
pub fn random_input(solver: &Solver, scale: f64, rng: &mut ChaCha8Rng) -> (Vec<f64>, Vec<f64>) {
    let q = random_q(solver, rng);
    let dx = random_vec(solver.rows(), scale, rng);
    (q, dx)
}

/// One step at `q` for `dx` over [`DT`], which must succeed; the report, copied out.
pub fn step(
    solver: &Solver,
    ws: &mut Workspace,
    q: &[f64],
    dx: &[f64],
    settings: &StepSettings,
) -> StepReport {
    *solver
        .step(ws, &StepInput { q, dx, dt: DT }, settings)
        .unwrap_or_else(|e| panic!("step at q {q:?}, dx {dx:?}: {e}"))
}

/// The same step as [`step`], run as the solver's public stages, one call each in the order
/// `Solver::step` documents.
pub fn staged_step(
    solver: &Solver,
    ws: &mut Workspace,
    q: &[f64],
    dx: &[f64],
    settings: &StepSettings,
) -> StepReport {
    let input = StepInput { q, dx, dt: DT };
    let mut stages = || -> Result<StepReport, SolveError> {
        solver.check(&input, settings)?;
        solver.evaluate(ws, &input);
        solver.decompose(ws, settings)?;
        let policy = solver.policy(ws, &input, settings);
        solver.decompose_reweighted(ws, &policy)?;
        solver.solve(ws, &input, &policy, settings);
        solver.limit(ws, &input);
        Ok(*solver.report(ws, &input, &policy))
    };
    stages().unwrap_or_else(|e| panic!("stages at q {q:?}, dx {dx:?}: {e}"))
}

/// Largest |aᵢ − bᵢ|.
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Robots whose chains the solver tests run on: every profile plus the fixtures.
pub fn all_robots() -> Vec<Robot> {
    let mut robots: Vec<Robot> = ikd_profile::discover(&repo().join("robots"))
        .unwrap()
        .iter()
        .map(|n| profile(n))
        .collect();
    for f in ["arm7_continuous.urdf", "fixed_tool.urdf"] {
        robots.push(fixture(f));
    }
    robots
}
