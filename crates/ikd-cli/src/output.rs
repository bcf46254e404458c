//! Printing results: a readable text layout by default, one JSON object with `--json`. The
//! JSON keys are part of the CLI's interface (README, tests).

use ikd_model::Pose;
use ikd_solver::StepReport;
use serde_json::{json, Value};

fn fmt_vec(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:+.6}")).collect();
    format!("[{}]", parts.join(", "))
}

/// The JSON object of a pose.
pub fn pose_json(pose: &Pose) -> Value {
    let r = pose.rotation;
    json!({
        "position": [pose.position.x, pose.position.y, pose.position.z],
        "rotation": (0..3).map(|i| vec![r[(i, 0)], r[(i, 1)], r[(i, 2)]]).collect::<Vec<_>>(),
    })
}

pub fn print_pose(pose: &Pose, json: bool) -> std::io::Result<()> {
    if json {
        outln!("{}", pose_json(pose))?;
    } else {
        out!("{}", pose_text(pose))?;
    }
    Ok(())
}

fn pose_text(pose: &Pose) -> String {
    let r = pose.rotation;
    let mut text = format!(
        "position  {}\nrotation  ",
        fmt_vec(pose.position.as_slice())
    );
    for i in 0..3 {
        if i > 0 {
            text.push_str("\n          ");
        }
        text.push_str(&fmt_vec(&[r[(i, 0)], r[(i, 1)], r[(i, 2)]]));
    }
    text.push('\n');
    text
}

/// Prints the 6×n Jacobian (rows vx vy vz wx wy wz) after the pose.
pub fn print_jacobian(
    pose: &Pose,
    jacobian: faer::MatRef<'_, f64>,
    tip_axes: bool,
    json: bool,
) -> std::io::Result<()> {
    let axes = if tip_axes { "tip" } else { "base" };
    let rows: Vec<Vec<f64>> = (0..6)
        .map(|r| (0..jacobian.ncols()).map(|c| jacobian[(r, c)]).collect())
        .collect();
    if json {
        let mut value = pose_json(pose);
        value["jacobian"] = json!(rows);
        value["axes"] = json!(axes);
        outln!("{value}")?;
    } else {
        out!("{}", pose_text(pose))?;
        outln!("jacobian (rows vx vy vz wx wy wz, {axes} axes, tip origin)")?;
        for (label, row) in ["vx", "vy", "vz", "wx", "wy", "wz"].iter().zip(&rows) {
            outln!("  {label}  {}", fmt_vec(row))?;
        }
    }
    Ok(())
}

/// The JSON object of a step (see the README for the keys).
pub fn step_json(report: &StepReport) -> Value {
    json!({
        "dq": report.dq(),
        "dq_task": report.dq_task(),
        "dq_null": report.dq_null(),
        "joint_weights": report.joint_weights(),
        "singular_values": report.singular_values(),
        "lambda": report.lambda,
        "weights": report.weights(),
        "sigma_hat": report.sigma_hat,
        "in_singular_region": report.in_singular_region,
        "achieved_dx": report.achieved_dx(),
        "task_error": report.task_error(),
        "degenerate_direction": report.degenerate_direction(),
        "condition_number": if report.condition_number.is_finite() { json!(report.condition_number) } else { Value::Null },
        "scaled": report.scaled,
        "velocity_scale": report.velocity_scale,
        "clipped": report.clipped,
        "clipped_joints": (0..report.joints).filter(|j| report.clipped_joints & (1 << j) != 0).collect::<Vec<_>>(),
    })
}

/// Prints a step; `task` labels the task rows (e.g. "lin x base").
pub fn print_step(report: &StepReport, task: &[String], json: bool) -> std::io::Result<()> {
    if json {
        outln!("{}", step_json(report))?;
        return Ok(());
    }
    outln!("dq                    {}", fmt_vec(report.dq()))?;
    if report.dq_null().iter().any(|&x| x != 0.0) {
        outln!("  task part           {}", fmt_vec(report.dq_task()))?;
        outln!("  null-space part     {}", fmt_vec(report.dq_null()))?;
    }
    if report.joint_weights().iter().any(|&w| w != 1.0) {
        outln!("joint weights         {}", fmt_vec(report.joint_weights()))?;
    }
    outln!(
        "singular values       {}",
        fmt_vec(report.singular_values())
    )?;
    outln!("condition number      {:.4e}", report.condition_number)?;
    outln!(
        "sigma_hat             {:.6}  ({})",
        report.sigma_hat,
        if report.in_singular_region {
            "inside the singular region"
        } else {
            "outside the singular region"
        }
    )?;
    outln!("lambda                {:.6}", report.lambda)?;
    outln!("weights               {}", fmt_vec(report.weights()))?;
    outln!(
        "{:<20}  {:>12}  {:>12}  {:>10}",
        "task component",
        "achieved",
        "error",
        "u_m"
    )?;
    for (r, label) in task.iter().enumerate() {
        outln!(
            "  {:<18}  {:>+12.6}  {:>+12.3e}  {:>+10.4}",
            label,
            report.achieved_dx[r],
            report.task_error[r],
            report.degenerate_direction[r]
        )?;
    }
    if report.scaled {
        outln!(
            "scaled by {:.4} to respect joint speed limits",
            report.velocity_scale
        )?;
    }
    if report.clipped {
        let joints: Vec<String> = (0..report.joints)
            .filter(|j| report.clipped_joints & (1 << j) != 0)
            .map(|j| j.to_string())
            .collect();
        outln!(
            "clipped at the position limits of joint(s) {}",
            joints.join(", ")
        )?;
    }
    Ok(())
}
