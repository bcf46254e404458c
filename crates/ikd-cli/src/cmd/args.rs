//! Arguments shared by several subcommands: the robot to load, joint/task vectors, and the
//! step-setting flags (used alike by `solve` in-process and `call` over the service).

use crate::Global;
use anyhow::{bail, Context};
use ikd_model::ChainSpec;
use ikd_profile::Robot;
use ikd_solver::{Mode, Overrides, Posture, MAX_JOINTS, MAX_TASK_ROWS};

/// A comma-separated list of numbers, e.g. `0,-0.1,0.1`.
#[derive(Debug, Clone, PartialEq)]
pub struct Floats(pub Vec<f64>);

pub fn parse_floats(text: &str) -> Result<Floats, String> {
    text.split(',')
        .map(|s| {
            let s = s.trim();
            s.parse::<f64>()
                .map_err(|_| format!("'{s}' is not a number"))
        })
        .collect::<Result<Vec<_>, _>>()
        .map(Floats)
}

/// The robot a subcommand works on.
#[derive(clap::Args, Debug, Clone)]
pub struct RobotArgs {
    /// A profile name (see `ikd robots`), a profile folder, or a URDF file.
    pub robot: String,
    /// Base link of the chain (URDF input only; default: the root link).
    #[arg(long)]
    pub base: Option<String>,
    /// Tip link of the chain (URDF input only; default: the single leaf below the base).
    #[arg(long)]
    pub tip: Option<String>,
}

impl RobotArgs {
    pub fn load(&self, global: &Global) -> anyhow::Result<Robot> {
        let spec = ChainSpec {
            base: self.base.clone(),
            tip: self.tip.clone(),
        };
        let robot = Robot::resolve(&self.robot, &global.robots_dir(), &spec)?;
        if matches!(robot.source(), ikd_profile::RobotSource::Profile(_))
            && (self.base.is_some() || self.tip.is_some())
        {
            bail!(
                "--base/--tip apply to a URDF file; profile '{}' names its own chain",
                robot.name()
            );
        }
        for warning in robot.chain().warnings() {
            eprintln!("ikd: warning: {}: {warning}", robot.urdf_path().display());
        }
        Ok(robot)
    }
}

/// Joint positions, required.
#[derive(clap::Args, Debug, Clone)]
pub struct JointArgs {
    /// Joint positions, comma-separated (rad or m), e.g. `--q 0,-0.1,0.1,-0.1,1.17`.
    #[arg(long, allow_hyphen_values = true, value_parser = parse_floats)]
    pub q: Floats,
}

/// The step to compute and the settings that override the robot's defaults.
#[derive(clap::Args, Debug, Clone)]
pub struct StepArgs {
    #[command(flatten)]
    pub joints: JointArgs,
    /// Task increment δx, one value per task component (see `ikd describe`).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_floats)]
    pub dx: Floats,
    /// Control period δt in seconds for joint speed limits (default: 1 / the profile's rate).
    #[arg(long, allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// pinv, dls or wdls (default: the profile's).
    #[arg(long)]
    pub mode: Option<String>,
    /// Fixed damping λ (no singular-region law for λ).
    #[arg(long, allow_negative_numbers = true, conflicts_with = "lambda_max")]
    pub lambda: Option<f64>,
    /// Fixed task weights W = diag(w), one per task component (implies wdls).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_floats, conflicts_with = "w_min")]
    pub weights: Option<Floats>,
    /// Size ε of the singular region.
    #[arg(long, allow_negative_numbers = true)]
    pub epsilon: Option<f64>,
    /// λmax of the variable damping inside the singular region.
    #[arg(long, allow_negative_numbers = true)]
    pub lambda_max: Option<f64>,
    /// w_min of the variable weighting inside the singular region (implies wdls).
    #[arg(long, allow_negative_numbers = true)]
    pub w_min: Option<f64>,
    /// Task components whose weight follows the region law, comma-separated labels or row
    /// numbers, e.g. `--weighted "ang y tool"` or `--weighted 1` (implies wdls).
    #[arg(long, value_delimiter = ',', conflicts_with = "weights")]
    pub weighted: Option<Vec<String>>,
    /// Joint weights, one per joint (> 0): how readily each joint moves (default 1 each).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_floats)]
    pub joint_weights: Option<Floats>,
    /// Gain (1/s) of joint-limit avoidance in the null space (0: off).
    #[arg(long, allow_negative_numbers = true)]
    pub limit_avoidance: Option<f64>,
    /// A posture q_rest, one value per joint, that the null space pulls towards.
    #[arg(long, allow_hyphen_values = true, value_parser = parse_floats)]
    pub posture: Option<Floats>,
    /// Gain (1/s) of the pull towards --posture.
    #[arg(
        long,
        allow_negative_numbers = true,
        requires = "posture",
        default_value_t = 1.0
    )]
    pub posture_gain: f64,
}

impl StepArgs {
    /// The overrides these flags ask for, checked against the task (its component labels)
    /// and the joint count.
    pub fn overrides(&self, task: &[String], joints: usize) -> anyhow::Result<Overrides> {
        let task_rows = task.len();
        let mode = self
            .mode
            .as_deref()
            .map(Mode::parse)
            .transpose()
            .context("--mode")?;
        let weights = match &self.weights {
            None => None,
            Some(Floats(w)) if w.len() != task_rows => {
                bail!(
                    "--weights has {} values, the task has {task_rows} components",
                    w.len()
                )
            }
            Some(Floats(w)) => {
                let mut fixed = [1.0; MAX_TASK_ROWS];
                fixed[..w.len()].copy_from_slice(w);
                Some(fixed)
            }
        };
        let per_joint = |flag: &str, values: &Option<Floats>, rest: f64| {
            values
                .as_ref()
                .map(|Floats(v)| joint_vector(flag, v, joints, rest))
                .transpose()
        };
        let posture = per_joint("--posture", &self.posture, 0.0)?.map(|q_rest| Posture {
            q_rest,
            gain: self.posture_gain,
        });
        Ok(Overrides {
            mode,
            lambda: self.lambda,
            lambda_max: self.lambda_max,
            epsilon: self.epsilon,
            w_min: self.w_min,
            weights,
            weighted: self
                .weighted
                .as_deref()
                .map(|w| weighted_rows(w, task))
                .transpose()?,
            joint_weights: per_joint("--joint-weights", &self.joint_weights, 1.0)?,
            limit_avoidance: self.limit_avoidance,
            posture,
        })
    }
}

/// One value per joint, as a fixed-size vector padded with `rest`.
fn joint_vector(
    flag: &str,
    values: &[f64],
    joints: usize,
    rest: f64,
) -> anyhow::Result<[f64; MAX_JOINTS]> {
    if values.len() != joints {
        bail!(
            "{flag} has {} values, the chain has {joints} joints",
            values.len()
        );
    }
    let mut vector = [rest; MAX_JOINTS];
    vector[..joints].copy_from_slice(values);
    Ok(vector)
}

/// The task rows `labels` name (a component label such as `ang y tool`, or a row number).
fn weighted_rows(labels: &[String], task: &[String]) -> anyhow::Result<[bool; MAX_TASK_ROWS]> {
    let mut rows = [false; MAX_TASK_ROWS];
    for label in labels {
        let label = label.trim();
        let row = match label.parse::<usize>() {
            Ok(row) if row < task.len() => row,
            Ok(row) => bail!(
                "--weighted row {row} is beyond the task's {} rows",
                task.len()
            ),
            Err(_) => task.iter().position(|t| t == label).with_context(|| {
                format!(
                    "--weighted '{label}' is not a task component ({})",
                    task.join(", ")
                )
            })?,
        };
        rows[row] = true;
    }
    Ok(rows)
}
