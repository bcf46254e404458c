//! Joint speed and range limits: uniform scaling keeps the direction, clipping keeps q + δq in
//! range, and both say so in the report.

mod common;

use common::*;
use ikd_solver::{Mode, Overrides, StepInput};

#[test]
fn fast_steps_are_scaled_uniformly() {
    let robot = profile("tr400");
    let solver = robot.solver();
    let free = unlimited(solver);
    let settings = Overrides {
        mode: Some(Mode::Pinv),
        ..Default::default()
    }
    .apply(robot.defaults())
    .unwrap();
    let q = [0.0, -0.1, 0.1, -0.1, 1.569]; // 0.1° from the wrist singularity
    let dx = [0.0, 0.0, 0.0, 0.0007, 0.0017];
    let input = StepInput {
        q: &q,
        dx: &dx,
        dt: 0.01,
    };
    let raw = *free.step(&mut free.workspace(), &input, &settings).unwrap();
    let limited = *solver
        .step(&mut solver.workspace(), &input, &settings)
        .unwrap();
    assert!(limited.scaled && limited.velocity_scale < 1.0);
    for (j, (r, l)) in raw.dq().iter().zip(limited.dq()).enumerate() {
        assert!((r * limited.velocity_scale - l).abs() < 1e-15, "joint {j}");
        let vmax = solver.limits().joints()[j].velocity.unwrap();
        assert!(l.abs() <= vmax * 0.01 * (1.0 + 1e-12));
    }
    assert!(!raw.scaled);
}

#[test]
fn steps_past_the_range_are_clipped() {
    let robot = profile("tr400");
    let solver = robot.solver();
    let mut ws = solver.workspace();
    let q = [0.0, -0.1, 0.1, -0.1, 2.999]; // joint_5 at its upper limit 3.0
    let dx = [0.0, 0.0, 0.0, 0.0, 0.01];
    let report = step(solver, &mut ws, &q, &dx, robot.defaults());
    assert!(report.clipped);
    assert_eq!(report.clipped_joints, 1 << 4);
    assert!((q[4] + report.dq()[4] - 3.0).abs() < 1e-15);
}
