//! `ikd solve`: one weighted DLS step in-process.
use super::args::{RobotArgs, StepArgs};
use crate::{output, Global};
use ikd_solver::{SolveError, Solver, StepInput};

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
    let overrides = args.step.overrides(&labels, solver.joints())?;
    let mut workspace = solver.workspace();
    let input = StepInput {
        q: &args.step.joints.q.0,
        dx: &args.step.dx.0,
        dt: args.step.dt.unwrap_or(robot.dt()),
    };
    let named = |e| joint_named(e, solver);
    let settings = solver
        .resolve(&input, robot.defaults(), &overrides)
        .map_err(named)?;
    let report = solver
        .step(&mut workspace, &input, &settings)
        .map_err(named)?;
    output::print_step(report, &labels, global.json)?;
    Ok(())
}

/// `e`, naming the joint (the solver gives only its index) when it is about one.
pub(crate) fn joint_named(e: SolveError, solver: &Solver) -> anyhow::Error {
    match e {
        SolveError::OutOfRange { joint, .. } => {
            let name = &solver.chain().variables()[joint].name;
            anyhow::Error::new(e).context(format!("joint '{name}'"))
        }
        e => e.into(),
    }
}
