//! `ikd describe`: what a robot is and how it is solved.
use super::args::RobotArgs;
use crate::Global;
use ikd_solver::{LambdaRule, SigmaHat, StepSettings, WeightRule};
use serde_json::{json, Value};

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    robot: RobotArgs,
}

/// Names σ̂ the way a profile writes it.
fn sigma_hat_text(s: &StepSettings, joint_names: &[&str]) -> String {
    match s.sigma_hat {
        SigmaHat::Exact => "exact (smallest singular value)".into(),
        SigmaHat::AbsCosJoint(j) => format!("abs_cos {}", joint_names[j]),
    }
}

fn policy_json(s: &StepSettings, rows: usize, joint_names: &[&str]) -> Value {
    let lambda = match s.lambda {
        LambdaRule::Fixed(l) => json!({ "fixed": l }),
        LambdaRule::Region { lambda_max } => json!({ "lambda_max": lambda_max }),
    };
    let weights = match s.weights {
        WeightRule::Fixed(w) => json!({ "fixed": &w[..rows] }),
        WeightRule::Region { w_min, variable } => {
            json!({ "w_min": w_min, "variable": &variable[..rows] })
        }
    };
    json!({
        "mode": s.mode.as_str(),
        "epsilon": s.epsilon,
        "lambda": lambda,
        "weights": weights,
        "sigma_hat": sigma_hat_text(s, joint_names),
        "rank_tolerance": s.rank_tolerance,
    })
}

pub fn run(args: Args, global: &Global) -> anyhow::Result<()> {
    let robot = args.robot.load(global)?;
    let solver = robot.solver();
    let chain = robot.chain();
    let names: Vec<&str> = chain.variables().iter().map(|v| v.name.as_str()).collect();
    let task: Vec<String> = solver
        .task()
        .components()
        .iter()
        .map(|c| c.to_string())
        .collect();
    let joints: Vec<Value> = chain
        .variables()
        .iter()
        .zip(solver.limits().joints())
        .map(|(v, l)| {
            json!({
                "name": v.name,
                "type": v.kind.as_str(),
                "lower": l.position.map(|p| p.0),
                "upper": l.position.map(|p| p.1),
                "velocity": l.velocity,
            })
        })
        .collect();
    let mimics: Vec<Value> = chain
        .mimics()
        .map(|(joint, primary)| {
            json!({
                "name": joint.name,
                "primary": primary.name,
                "multiplier": joint.multiplier,
                "offset": joint.offset,
            })
        })
        .collect();
    let policy = policy_json(robot.defaults(), solver.rows(), &names);
    let redundancy = redundancy_json(robot.defaults(), solver.rows(), solver.joints());
    if global.json {
        outln!(
            "{}",
            json!({
                "name": robot.name(),
                "description": robot.description(),
                "urdf": robot.urdf_path(),
                "robot_name": chain.robot_name(),
                "base": chain.base(),
                "tip": chain.tip(),
                "rate_hz": robot.rate_hz(),
                "joints": joints,
                "mimics": mimics,
                "task": task,
                "policy": policy,
                "redundancy": redundancy,
            })
        )?;
        return Ok(());
    }
    outln!("{} — {}", robot.name(), robot.description())?;
    outln!("urdf      {}", robot.urdf_path().display())?;
    outln!(
        "chain     {} → {} ({} joints)",
        chain.base(),
        chain.tip(),
        chain.dof()
    )?;
    outln!("rate      {} Hz", robot.rate_hz())?;
    // Public descriptions have joint names of 30 characters and more: the column fits them.
    let width = names
        .iter()
        .map(|n| n.chars().count())
        .max()
        .unwrap_or(0)
        .max(12);
    outln!(
        "joints    {:<width$} {:<11} {:>9} {:>9} {:>9}",
        "name",
        "type",
        "lower",
        "upper",
        "vmax"
    )?;
    for (v, l) in chain.variables().iter().zip(solver.limits().joints()) {
        let (lo, hi) = l
            .position
            .map(|(a, b)| (format!("{a:.3}"), format!("{b:.3}")))
            .unwrap_or(("-".into(), "-".into()));
        let vmax = l.velocity.map(|x| format!("{x:.3}")).unwrap_or("-".into());
        outln!(
            "          {:<width$} {:<11} {lo:>9} {hi:>9} {vmax:>9}",
            v.name,
            v.kind.as_str()
        )?;
    }
    for (joint, primary) in chain.mimics() {
        let off_chain = !chain.joints().iter().any(|j| j.name == primary.name);
        outln!(
            "mimic     {} = {} × {} {:+}{}",
            joint.name,
            joint.multiplier,
            primary.name,
            joint.offset,
            if off_chain {
                "  (primary off the chain)"
            } else {
                ""
            }
        )?;
    }
    outln!("task      {}", task.join(", "))?;
    let s = robot.defaults();
    outln!("mode      {}", s.mode.as_str())?;
    outln!("sigma_hat {}", sigma_hat_text(s, &names))?;
    outln!("epsilon   {}", s.epsilon)?;
    match s.lambda {
        LambdaRule::Fixed(l) => outln!("lambda    {l} (fixed)")?,
        LambdaRule::Region { lambda_max } => {
            outln!("lambda    region law, lambda_max {lambda_max}")?
        }
    }
    match s.weights {
        WeightRule::Fixed(w) => outln!("weights   {:?} (fixed)", &w[..solver.rows()])?,
        WeightRule::Region { w_min, variable } => {
            let varied: Vec<&str> = task
                .iter()
                .zip(variable)
                .filter(|(_, v)| *v)
                .map(|(t, _)| t.as_str())
                .collect();
            outln!(
                "weights   region law on [{}], w_min {w_min}",
                varied.join(", ")
            )?;
        }
    }
    outln!("{}", redundancy_text(s, solver.rows(), solver.joints()))?;
    Ok(())
}

/// The spare degrees of freedom n − m, which a null-space objective can use.
fn spare(rows: usize, joints: usize) -> usize {
    joints.saturating_sub(rows)
}

fn redundancy_text(s: &StepSettings, rows: usize, joints: usize) -> String {
    let r = &s.redundancy;
    let mut parts = Vec::new();
    if let Some(w) = &r.joint_weights {
        parts.push(format!("joint weights {:?}", &w[..joints]));
    }
    if r.limit_avoidance > 0.0 {
        parts.push(format!("limit avoidance gain {}", r.limit_avoidance));
    }
    if let Some(p) = &r.posture {
        parts.push(format!("posture {:?} gain {}", &p.q_rest[..joints], p.gain));
    }
    let objectives = if parts.is_empty() {
        "no objectives".to_string()
    } else {
        parts.join("; ")
    };
    match spare(rows, joints) {
        0 => format!("redundant none ({joints} joints, {rows}-row task: no null space); {objectives}"),
        k => format!("redundant {k} spare degree(s) of freedom ({joints} joints, {rows}-row task); {objectives}"),
    }
}

fn redundancy_json(s: &StepSettings, rows: usize, joints: usize) -> Value {
    let r = &s.redundancy;
    json!({
        "spare_degrees_of_freedom": spare(rows, joints),
        "joint_weights": r.weights_or_ones()[..joints],
        "limit_avoidance": r.limit_avoidance,
        "posture": r.posture.map(|p| json!({"q_rest": &p.q_rest[..joints], "gain": p.gain})),
    })
}
