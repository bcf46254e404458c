//! `Solver::step` in a loop along a smooth path, nothing else timed: the subject for counting
//! a step's instructions with callgrind, which are the same from run to run on a shared VM
//! where times are not (docs/performance.md, "The step at the floor"):
//!
//! ```sh
//! cargo build --release -p ikd-bench --example step_loop
//! valgrind --tool=callgrind target/release/examples/step_loop irb2000 20000
//! ```
//!
//! Arguments: a robot (profile name under `robots/`, or a URDF; default irb2000), a step
//! count (default 1,000,000), and for a URDF the chain's base and tip links. Prints the step's median and p99 and the warm SVD's sweeps per step.

use ikd_solver::StepInput;
use std::time::Instant;

fn main() -> anyhow::Result<()> {
    let (robot, steps) = ikd_bench::example_arguments(1_000_000)?;
    let name = robot.name().to_string();
    let solver = robot.solver();
    let mut ws = solver.workspace();
    let middle = solver.limits().middle();
    let n = solver.joints();
    let dx = vec![1e-3; solver.rows()];
    let mut q = middle[..n].to_vec();
    let mut samples = Vec::with_capacity(steps);
    for i in 0..steps {
        // Each joint a sinusoid about mid-range, 0.3 rad, at 1 kHz: 0.08–0.3 Hz.
        let t = (i % 10_000) as f64 * 1e-3;
        for (j, (q, mid)) in q.iter_mut().zip(&middle).enumerate() {
            *q = mid + 0.3 * (t * (0.5 + 0.1 * j as f64) + j as f64).sin();
        }
        let input = StepInput {
            q: &q,
            dx: &dx,
            dt: robot.dt(),
        };
        let start = Instant::now();
        std::hint::black_box(solver.step(&mut ws, &input, robot.defaults())?.dq[0]);
        samples.push(start.elapsed().as_nanos() as u64);
    }
    samples.sort_unstable();
    let svd = ws.svd_stats();
    println!(
        "{name}: {steps} steps, p50 {} ns, p99 {} ns, {:.3} sweeps per warm decomposition",
        samples[steps / 2],
        samples[steps * 99 / 100],
        svd.sweeps as f64 / svd.warm.max(1) as f64
    );
    Ok(())
}
