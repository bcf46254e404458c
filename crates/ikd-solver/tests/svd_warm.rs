mod common;
use common::*;
use ikd_solver::{StepInput, Svd, SvdMethod, SvdStats};
use rand::Rng;

fn irb() -> ikd_profile::Robot {
    let dir = repo().join("robots/irb2000");
    if dir.join("profile.toml").is_file() {
        profile("irb2000")
    } else {
        ikd_profile::Robot::from_urdf(&dir.join("irb2000.urdf"), &Default::default()).unwrap()
    }
}

#[test]
#[ignore]
fn explore() {
    let mut robots = all_robots();
    robots.push(irb());
    for robot in robots {
        let solver = unlimited(robot.solver());
        let (m, n) = (solver.rows(), solver.joints());
        let mut ws = solver.workspace();
        ws.set_svd_method(SvdMethod::Faer);
        let mut warm = Svd::new(m, n, SvdMethod::Warm);
        let mut cold = Svd::new(m, n, SvdMethod::Faer);
        let mut rng = rng(5);
        for dt in [0.01, 0.001] {
            let q0 = random_q(&solver, &mut rng);
            let amp: Vec<f64> = (0..n).map(|_| rng.random_range(0.2..0.8)).collect();
            let om: Vec<f64> = (0..n).map(|_| rng.random_range(0.3..2.0)).collect();
            let mut hist = [0u64; 10];
            let before = warm.stats();
            let mut worst = 0.0f64;
            for step in 0..5000 {
                let t = step as f64 * dt;
                let q: Vec<f64> = (0..n).map(|j| q0[j] + amp[j] * (om[j] * t).sin()).collect();
                let dx = vec![0.0; m];
                solver
                    .step(&mut ws, &StepInput { q: &q, dx: &dx, dt }, robot.defaults())
                    .unwrap();
                let j = ws.task_jacobian();
                let s0 = warm.stats();
                warm.compute(j).unwrap();
                cold.compute(j).unwrap();
                let s1 = warm.stats();
                if s1.warm > s0.warm {
                    hist[(s1.sweeps - s0.sweeps) as usize] += 1;
                }
                for i in 0..m.min(n) {
                    let e = (warm.s()[i] - cold.s()[i]).abs() / cold.s()[0];
                    worst = worst.max(e);
                }
            }
            let st: SvdStats = warm.stats();
            println!(
                "{} {m}x{n} dt={dt}: sweeps hist {:?} fallbacks {} cold {} worst |ds|/s1 {worst:e}",
                robot.name(),
                hist,
                st.fallbacks - before.fallbacks,
                st.cold - before.cold
            );
        }
        // jumps
        let mut hist = [0u64; 10];
        let before = warm.stats();
        for _ in 0..500 {
            let q = random_q(&solver, &mut rng);
            let dx = vec![0.0; m];
            solver
                .step(
                    &mut ws,
                    &StepInput {
                        q: &q,
                        dx: &dx,
                        dt: 0.01,
                    },
                    robot.defaults(),
                )
                .unwrap();
            let s0 = warm.stats();
            warm.compute(ws.task_jacobian()).unwrap();
            let s1 = warm.stats();
            if s1.warm > s0.warm {
                hist[(s1.sweeps - s0.sweeps) as usize] += 1;
            }
        }
        println!(
            "{} jumps: hist {:?} fallbacks {}",
            robot.name(),
            hist,
            warm.stats().fallbacks - before.fallbacks
        );
    }
}
