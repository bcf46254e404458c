//! `ikd fk` and `ikd jacobian`.
use super::args::{JointArgs, RobotArgs};
use crate::{output, Global};
use ikd_model::ChainData;
use ikd_solver::SolveError;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    robot: RobotArgs,
    #[command(flatten)]
    joints: JointArgs,
}

pub fn run(args: Args, global: &Global, with_jacobian: bool) -> anyhow::Result<()> {
    let robot = args.robot.load(global)?;
    let chain = robot.chain();
    let q = &args.joints.q.0;
    if q.len() != chain.dof() {
        return Err(SolveError::WrongJointCount {
            expected: chain.dof(),
            got: q.len(),
        }
        .into());
    }
    if q.iter().any(|v| !v.is_finite()) {
        return Err(SolveError::NonFinite { what: "q" }.into());
    }
    let mut data = ChainData::new(chain);
    if with_jacobian {
        let mut jacobian = faer::Mat::zeros(6, chain.dof());
        chain.jacobian(q, &mut data, jacobian.as_mut());
        output::print_jacobian(&data.tip_pose(), jacobian.as_ref(), global.json);
    } else {
        output::print_pose(&chain.forward_kinematics(q, &mut data), global.json);
    }
    Ok(())
}
