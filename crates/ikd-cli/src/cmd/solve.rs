//! `ikd solve`: one weighted DLS step in-process.
use super::args::{RobotArgs, StepArgs};
use crate::{output, Global};
use ikd_solver::StepInput;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    robot: RobotArgs,
    #[command(flatten)]
    step: StepArgs,
}

pub fn run(args: Args, global: &Global) -> anyhow::Result<()> {
    let robot = args.robot.load(global)?;
    let solver = robot.solver();
    let labels: Vec<String> = solver
        .task()
        .components()
        .iter()
        .map(|c| c.to_string())
        .collect();
    let settings = args.step.overrides(&labels)?.apply(robot.defaults())?;
    let mut workspace = solver.workspace();
    let input = StepInput {
        q: &args.step.joints.q.0,
        dx: &args.step.dx.0,
        dt: args.step.dt.unwrap_or(robot.dt()),
    };
    let report = solver.step(&mut workspace, &input, &settings)?;
    output::print_step(report, &labels, global.json);
    Ok(())
}
