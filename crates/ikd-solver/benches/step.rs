//! Cost of one control step along a realistic trajectory: FK + task Jacobian, the SVD (faer's
//! cold SVD vs. the warm-started Jacobi SVD), and the whole [`Solver::step`] with either method.
//!
//! Each robot follows a smooth, closed joint path sampled at its control rate (consecutive
//! steps, no jumps; the path is periodic so that wrapping round is smooth too). After the
//! criterion groups, a per-step latency table (median, p99) and the warm start's fallback rate
//! are printed, measured in the same run for both methods, since the targets are about
//! single steps and a noisy shared machine makes only same-run ratios meaningful.

use criterion::{BenchmarkId, Criterion};
use faer::Mat;
use ikd_model::{ChainData, ChainSpec};
use ikd_profile::Robot;
use ikd_solver::{StepInput, StepSettings, Svd, SvdMethod};
use std::f64::consts::{FRAC_PI_2, TAU};
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

/// Steps in one period of each path.
const PATH_STEPS: usize = 2000;

struct Case {
    name: &'static str,
    robot: Robot,
    /// The joint path, one configuration per control step.
    path: Vec<Vec<f64>>,
    /// The task increment of each step: J(q) (q_next − q), the motion the path asks for.
    dx: Vec<Vec<f64>>,
    /// The m×n task Jacobian of each step.
    jacobians: Vec<Mat<f64>>,
    dt: f64,
}

fn repo() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn load(name: &str) -> Robot {
    let robots = repo().join("robots");
    if robots.join(name).join("profile.toml").is_file() {
        Robot::resolve(name, &robots, &ChainSpec::default()).unwrap()
    } else {
        let urdf = robots.join(name).join(format!("{name}.urdf"));
        Robot::from_urdf(&urdf, &ChainSpec::default()).unwrap()
    }
}

/// A closed path `q_j(t) = c_j + a_j sin(2π f_j t / T + φ_j)` with integer f_j, centred in
/// each joint's range; `wrist` pins one joint to oscillate around a given singular value.
fn case(name: &'static str, robot: Robot, wrist: Option<(usize, f64, f64)>) -> Case {
    let solver = robot.solver();
    let (m, n) = (solver.rows(), solver.joints());
    let dt = robot.dt();
    let position = |s: f64| -> Vec<f64> {
        (0..n)
            .map(|j| {
                if let Some((_, centre, amplitude)) = wrist.filter(|w| w.0 == j) {
                    return centre + amplitude * (TAU * s).sin();
                }
                let (lo, hi) = solver.limits().joints()[j]
                    .position
                    .unwrap_or((-std::f64::consts::PI, std::f64::consts::PI));
                let amplitude = (0.3 * (hi - lo) / 2.0).min(0.8);
                let f = (j % 3 + 1) as f64;
                (lo + hi) / 2.0 + amplitude * (TAU * f * s + 0.7 * j as f64).sin()
            })
            .collect()
    };
    let path: Vec<Vec<f64>> = (0..PATH_STEPS)
        .map(|i| position(i as f64 / PATH_STEPS as f64))
        .collect();
    let mut data = ChainData::new(solver.chain());
    let mut geometric = Mat::zeros(6, n);
    let mut jacobians = Vec::new();
    let mut dx = Vec::new();
    for (i, q) in path.iter().enumerate() {
        let mut j = Mat::zeros(m, n);
        solver.chain().jacobian(q, &mut data, geometric.as_mut());
        let rotation = data.tip_pose().rotation;
        solver
            .task()
            .task_jacobian(geometric.as_ref(), &rotation, j.as_mut());
        let next = &path[(i + 1) % PATH_STEPS];
        dx.push(
            (0..m)
                .map(|r| (0..n).map(|c| j[(r, c)] * (next[c] - q[c])).sum())
                .collect(),
        );
        jacobians.push(j);
    }
    Case {
        name,
        robot,
        path,
        dx,
        jacobians,
        dt,
    }
}

fn cases() -> Vec<Case> {
    let arm7 = repo().join("tests/urdf/arm7_continuous.urdf");
    vec![
        case("tr400", load("tr400"), None),
        // The paper's scenario: the wrist swings through cos q5 = 0 and back.
        case("tr400-wrist", load("tr400"), Some((4, FRAC_PI_2, 0.4))),
        case("irb2000", load("irb2000"), None),
        case(
            "arm7",
            Robot::from_urdf(&arm7, &ChainSpec::default()).unwrap(),
            None,
        ),
    ]
}

fn fk_jacobian(c: &mut Criterion, cases: &[Case]) {
    let mut group = c.benchmark_group("fk_jacobian");
    for case in cases {
        let solver = case.robot.solver();
        let mut data = ChainData::new(solver.chain());
        let mut geometric = Mat::zeros(6, solver.joints());
        let mut task = Mat::zeros(solver.rows(), solver.joints());
        let mut i = 0;
        group.bench_function(case.name, |b| {
            b.iter(|| {
                let q = &case.path[i];
                i = (i + 1) % PATH_STEPS;
                solver.chain().jacobian(q, &mut data, geometric.as_mut());
                let rotation = data.tip_pose().rotation;
                solver
                    .task()
                    .task_jacobian(geometric.as_ref(), &rotation, task.as_mut());
                black_box(task[(0, 0)])
            })
        });
    }
    group.finish();
}

fn svd(c: &mut Criterion, cases: &[Case]) {
    let mut group = c.benchmark_group("svd");
    for case in cases {
        let (m, n) = (case.robot.solver().rows(), case.robot.solver().joints());
        for method in [SvdMethod::Faer, SvdMethod::Warm] {
            let mut svd = Svd::new(m, n, method);
            let mut i = 0;
            group.bench_function(BenchmarkId::new(format!("{method:?}"), case.name), |b| {
                b.iter(|| {
                    svd.compute(case.jacobians[i].as_ref()).unwrap();
                    i = (i + 1) % PATH_STEPS;
                    black_box(svd.smallest())
                })
            });
        }
    }
    group.finish();
}

fn step(c: &mut Criterion, cases: &[Case]) {
    let mut group = c.benchmark_group("step");
    for case in cases {
        let solver = case.robot.solver();
        let settings: StepSettings = *case.robot.defaults();
        for method in [SvdMethod::Faer, SvdMethod::Warm] {
            let mut ws = solver.workspace();
            ws.set_svd_method(method);
            let mut i = 0;
            group.bench_function(BenchmarkId::new(format!("{method:?}"), case.name), |b| {
                b.iter(|| {
                    let input = StepInput {
                        q: &case.path[i],
                        dx: &case.dx[i],
                        dt: case.dt,
                    };
                    i = (i + 1) % PATH_STEPS;
                    black_box(solver.step(&mut ws, &input, &settings).unwrap().dq[0])
                })
            });
        }
    }
    group.finish();
}

/// Per-step latency of the whole step over several periods of the path: median and p99 in ns.
fn step_latency(case: &Case, method: SvdMethod) -> (f64, f64, ikd_solver::SvdStats) {
    let solver = case.robot.solver();
    let settings = *case.robot.defaults();
    let mut ws = solver.workspace();
    ws.set_svd_method(method);
    let mut times = Vec::with_capacity(5 * PATH_STEPS);
    for round in 0..6 {
        for i in 0..PATH_STEPS {
            let input = StepInput {
                q: &case.path[i],
                dx: &case.dx[i],
                dt: case.dt,
            };
            let start = Instant::now();
            black_box(solver.step(&mut ws, &input, &settings).unwrap().dq[0]);
            let elapsed = start.elapsed().as_nanos() as f64;
            if round > 0 {
                times.push(elapsed); // the first round warms caches and the predictor
            }
        }
    }
    times.sort_by(f64::total_cmp);
    let at = |p: f64| times[((times.len() - 1) as f64 * p) as usize];
    (at(0.5), at(0.99), ws.svd_stats())
}

fn main() {
    let cases = cases();
    let mut c = Criterion::default().configure_from_args();
    fk_jacobian(&mut c, &cases);
    svd(&mut c, &cases);
    step(&mut c, &cases);
    c.final_summary();

    println!("\nper-step latency of Solver::step (ns, timer overhead included), same run:");
    println!(
        "{:<12} {:>10} {:>10} {:>10} {:>10} {:>7} {:>7}  warm-start stats",
        "robot", "faer p50", "faer p99", "warm p50", "warm p99", "p50 ×", "p99 ×"
    );
    for case in &cases {
        let (f50, f99, _) = step_latency(case, SvdMethod::Faer);
        let (w50, w99, stats) = step_latency(case, SvdMethod::Warm);
        let decompositions = stats.cold + stats.warm + stats.fallbacks;
        println!(
            "{:<12} {f50:>10.0} {f99:>10.0} {w50:>10.0} {w99:>10.0} {:>7.2} {:>7.2}  \
             {decompositions} SVDs: {} warm ({:.2} sweeps each), {} cold, {} fallbacks",
            case.name,
            f50 / w50,
            f99 / w99,
            stats.warm,
            stats.sweeps as f64 / stats.warm.max(1) as f64,
            stats.cold,
            stats.fallbacks,
        );
    }
}
