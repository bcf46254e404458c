//! `ikd fk` and `ikd jacobian`.
use super::args::{JointArgs, RobotArgs};
use crate::{output, Global};
use ikd_model::{Chain, ChainData};
use ikd_profile::Robot;
use ikd_solver::SolveError;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    robot: RobotArgs,
    #[command(flatten)]
    joints: JointArgs,
}

#[derive(clap::Args)]
pub struct JacobianArgs {
    #[command(flatten)]
    at: Args,
    /// Express both blocks in tip axes instead of base axes (reference point unchanged).
    #[arg(long)]
    tip_axes: bool,
}

pub fn run_fk(args: Args, global: &Global) -> anyhow::Result<()> {
    let (robot, q) = load(&args, global)?;
    let chain = robot.chain();
    let mut data = ChainData::new(chain);
    let pose = chain.forward_kinematics(&q, &mut data);
    finite("the tip pose", pose_values(&pose))?;
    output::print_pose(&pose, global.json)?;
    Ok(())
}

pub fn run_jacobian(args: JacobianArgs, global: &Global) -> anyhow::Result<()> {
    let (robot, q) = load(&args.at, global)?;
    let chain = robot.chain();
    let mut data = ChainData::new(chain);
    let mut jacobian = faer::Mat::zeros(6, chain.dof());
    chain.jacobian(&q, &mut data, jacobian.as_mut());
    let pose = data.tip_pose();
    if args.tip_axes {
        Chain::to_tip_axes(&pose.rotation, jacobian.as_mut());
    }
    finite("the tip pose", pose_values(&pose))?;
    let columns = (0..jacobian.ncols()).flat_map(|c| jacobian.col_as_slice(c).iter().copied());
    finite("the Jacobian", columns)?;
    output::print_jacobian(&pose, jacobian.as_ref(), args.tip_axes, global.json)?;
    Ok(())
}

fn pose_values(pose: &ikd_model::Pose) -> impl Iterator<Item = f64> + '_ {
    pose.position.iter().chain(pose.rotation.iter()).copied()
}

/// Refuses a result that overflowed (finite q, but a mimic joint's multiplier · q beyond f64):
/// a non-finite number is never printed as a result.
fn finite(what: &'static str, mut values: impl Iterator<Item = f64>) -> anyhow::Result<()> {
    if values.all(f64::is_finite) {
        Ok(())
    } else {
        Err(SolveError::Overflow { what }.into())
    }
}

/// The robot and a q checked against it.
fn load(args: &Args, global: &Global) -> anyhow::Result<(Robot, Vec<f64>)> {
    let robot = args.robot.load(global)?;
    let chain = robot.chain();
    let q = args.joints.q.0.clone();
    if q.len() != chain.dof() {
        return Err(SolveError::WrongJointCount {
            expected: chain.dof(),
            got: q.len(),
        }
        .into());
    }
    if let Some((index, &value)) = q.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(SolveError::NonFinite {
            what: "q",
            index: Some(index),
            value,
        }
        .into());
    }
    Ok((robot, q))
}
