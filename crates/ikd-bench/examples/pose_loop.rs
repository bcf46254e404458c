//! `Solver::solve_pose` on random reachable targets (the IK section's protocol, no peer, no
//! check): the subject for studying a pose solve's iterations and restarts, and for counting
//! its instructions with callgrind, which are the same from run to run on a shared VM where
//! times are not:
//!
//! ```sh
//! cargo build --release -p ikd-bench --example pose_loop
//! target/release/examples/pose_loop irb2000 2000
//! target/release/examples/pose_loop "$(bash tests/corpus/example-robot-data.sh)/kinova_description/robots/kinova.urdf" 2000 base j2s6s200_end_effector
//! ```
//!
//! Arguments: a robot (profile name under `robots/`, or a URDF), a target count (default
//! 10,000), and for a URDF the chain's base and tip links. The budget is 5 ms per target
//! (TRAC-IK's protocol), or `POSE_LOOP_TIMEOUT_MS` (under callgrind, which runs ~50× slower,
//! give it 1000 so that no search is cut short). Prints the success rate, the time
//! per target (mean, p50, p90, p99) and how the iterations and restarts are spread.

use ikd_solver::{PoseOptions, PoseRequest};
use std::time::Instant;

fn main() -> anyhow::Result<()> {
    let (robot, count) = ikd_bench::example_arguments(10_000)?;
    let solver = robot.solver();
    let mut ws = solver.pose_workspace();
    let mut options = PoseOptions::DEFAULT;
    if let Ok(ms) = std::env::var("POSE_LOOP_TIMEOUT_MS") {
        options.timeout = std::time::Duration::from_millis(ms.parse()?);
    }
    let (mut times, mut iterations, mut restarts) = (vec![], vec![], vec![]);
    let (mut converged, mut first_attempt_iterations) = (0, vec![]);
    for target in &ikd_bench::ik::targets(&robot, count) {
        let request = PoseRequest {
            target,
            seed: None,
            options,
        };
        let start = Instant::now();
        let report = solver.solve_pose(&mut ws, &request, robot.defaults())?;
        times.push(start.elapsed().as_nanos() as u64);
        converged += usize::from(report.converged());
        iterations.push(u64::from(report.iterations));
        restarts.push(u64::from(report.restarts));
        if report.restarts == 0 && report.converged() {
            first_attempt_iterations.push(u64::from(report.iterations));
        }
    }
    let mean = |v: &[u64]| v.iter().sum::<u64>() as f64 / v.len().max(1) as f64;
    println!(
        "{}: {count} targets, {:.2} % converged, {:.1} % at the first attempt",
        robot.name(),
        100.0 * converged as f64 / count as f64,
        100.0 * first_attempt_iterations.len() as f64 / count as f64
    );
    println!(
        "time (µs): mean {:.2}, {}",
        mean(&times) / 1e3,
        quantiles(&mut times, 1e-3)
    );
    println!(
        "iterations: mean {:.1}, {}",
        mean(&iterations),
        quantiles(&mut iterations, 1.0)
    );
    println!(
        "iterations of first-attempt successes: mean {:.1}, {}",
        mean(&first_attempt_iterations),
        quantiles(&mut first_attempt_iterations, 1.0)
    );
    println!(
        "restarts: mean {:.2}, {}",
        mean(&restarts),
        quantiles(&mut restarts, 1.0)
    );
    let svd = ws.step_workspace().svd_stats();
    println!(
        "svd: {:.2} sweeps per warm decomposition, {} warm, {} total sweeps, {} by faer \
         ({} after a warm start did not converge)",
        svd.sweeps as f64 / svd.warm.max(1) as f64,
        svd.warm,
        svd.sweeps,
        svd.cold + svd.fallbacks,
        svd.fallbacks
    );
    Ok(())
}

/// p50, p90, p99 and the largest value of `values`, each times `scale`.
fn quantiles(values: &mut [u64], scale: f64) -> String {
    if values.is_empty() {
        return "none".into();
    }
    values.sort_unstable();
    let at = |f: f64| values[((values.len() - 1) as f64 * f) as usize] as f64 * scale;
    format!(
        "p50 {:.1}, p90 {:.1}, p99 {:.1}, max {:.1}",
        at(0.5),
        at(0.9),
        at(0.99),
        at(1.0)
    )
}
