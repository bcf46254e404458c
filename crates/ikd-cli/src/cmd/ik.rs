//! `ikd ik`: pose IK in-process, for one target given by flags or for JSON lines of targets.
use super::args::{parse_floats, Floats, RobotArgs};
use super::solve::joint_named;
use crate::Global;
use anyhow::{bail, Context};
use ikd_model::{Motion, Pose};
use ikd_profile::Robot;
use ikd_solver::{
    PoseOptions, PoseReport, PoseRequest, PoseWorkspace, Posture, SolveError, StepSettings,
    MAX_JOINTS,
};
use serde_json::{json, Value};
use std::io::BufRead;
use std::path::PathBuf;
use std::time::Duration;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    robot: RobotArgs,
    /// Target tip position x,y,z in the base frame (m).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_floats,
          required_unless_present = "targets", requires = "rotation")]
    position: Option<Floats>,
    /// Target tip rotation (base ← tip), 9 numbers row-major: r11,r12,r13,r21,...,r33, as
    /// `ikd fk` prints it.
    #[arg(long, allow_hyphen_values = true, value_parser = parse_floats, requires = "position")]
    rotation: Option<Floats>,
    /// Joint positions to start from (default: the middle of each joint's range).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_floats, conflicts_with = "targets")]
    seed: Option<Floats>,
    /// A file of targets, one JSON object per line (`-` for stdin):
    /// {"id": any, "position": [x,y,z], "rotation": [[..],[..],[..]], "seed": [..] (optional)};
    /// prints one JSON line per target.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["position", "rotation"])]
    targets: Option<PathBuf>,
    /// Largest position error (m) and rotation error (rad) of a solution.
    #[arg(long, allow_negative_numbers = true, default_value_t = PoseOptions::DEFAULT.tolerance)]
    tolerance: f64,
    /// Time budget per target in milliseconds, restarts included.
    #[arg(long, allow_negative_numbers = true,
          default_value_t = PoseOptions::DEFAULT.timeout.as_secs_f64() * 1e3)]
    timeout_ms: f64,
    /// Most restarts from the seed table, then random joint positions (default: until the time budget is spent).
    #[arg(long)]
    max_restarts: Option<u32>,
    /// Most iterations of one attempt before it restarts.
    #[arg(long, default_value_t = PoseOptions::DEFAULT.max_iterations)]
    max_iterations: u32,
    /// Of the solutions, prefer one near this posture (one value per joint): the iterations'
    /// null space pulls towards it (redundant arms only).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_floats, conflicts_with = "near_seed")]
    posture: Option<Floats>,
    /// Prefer a solution near the seed (the null space pulls towards it).
    #[arg(long)]
    near_seed: bool,
    /// Prefer a solution away from the joint limits, with this gain of the null space's
    /// limit-avoidance gradient per iteration (e.g. 0.1).
    #[arg(long, allow_negative_numbers = true)]
    limit_avoidance: Option<f64>,
}

/// The null-space pull towards a posture, per iteration: a full step onto the posture's
/// projection (gain 1 over an iteration's unit δt).
const POSTURE_GAIN: f64 = 1.0;

/// Longest line of a targets file: a target with a 16-joint seed printed with every digit is
/// under 1 KiB; a longer line is refused before it is held in memory.
const MAX_LINE_BYTES: u64 = 64 * 1024;
/// Longest time budget (a minute): a bigger one is a typo, not a budget.
const MAX_TIMEOUT_MS: f64 = 60_000.0;

pub fn run(args: Args, global: &Global) -> anyhow::Result<()> {
    let robot = args.robot.load(global)?;
    let options = options(&args)?;
    let mut settings = *robot.defaults();
    if let Some(k) = args.limit_avoidance {
        settings.redundancy.limit_avoidance = k;
    }
    if let Some(Floats(q)) = &args.posture {
        settings.redundancy.posture = Some(posture(q, robot.solver().joints(), "--posture")?);
    }
    let mut solve = Solve {
        workspace: robot.solver().pose_workspace(),
        robot: &robot,
        options,
        settings,
        near_seed: args.near_seed,
    };
    match &args.targets {
        Some(path) => solve.lines(path),
        None => {
            let position = args.position.as_ref().expect("clap requires --position");
            let rotation = args.rotation.as_ref().expect("clap requires --rotation");
            let target = target_from_flags(&position.0, &rotation.0)?;
            let seed = args.seed.as_ref().map(|s| s.0.as_slice());
            solve.one(&target, seed, global.json)
        }
    }
}

fn options(args: &Args) -> anyhow::Result<PoseOptions> {
    if !(args.timeout_ms > 0.0 && args.timeout_ms <= MAX_TIMEOUT_MS) {
        bail!(
            "--timeout-ms must be in (0, {MAX_TIMEOUT_MS}], not {}",
            args.timeout_ms
        );
    }
    Ok(PoseOptions {
        tolerance: args.tolerance,
        timeout: Duration::from_secs_f64(args.timeout_ms / 1e3),
        max_restarts: args.max_restarts.unwrap_or(u32::MAX),
        max_iterations: args.max_iterations,
    })
}

fn target_from_flags(position: &[f64], rotation: &[f64]) -> anyhow::Result<Pose> {
    let position: [f64; 3] = position
        .try_into()
        .map_err(|_| anyhow::anyhow!("--position has {} numbers, not 3", position.len()))?;
    let r: [f64; 9] = rotation
        .try_into()
        .map_err(|_| anyhow::anyhow!("--rotation has {} numbers, not 9", rotation.len()))?;
    Ok(Pose::from_rows(
        position,
        [[r[0], r[1], r[2]], [r[3], r[4], r[5]], [r[6], r[7], r[8]]],
    ))
}

/// A posture of `joints` values for the pose iterations' null space.
fn posture(q: &[f64], joints: usize, what: &str) -> anyhow::Result<Posture> {
    if q.len() != joints {
        bail!(
            "{what} has {} entries, the chain has {joints} joints",
            q.len()
        );
    }
    let mut q_rest = [0.0; MAX_JOINTS];
    q_rest[..joints].copy_from_slice(q);
    Ok(Posture {
        q_rest,
        gain: POSTURE_GAIN,
    })
}

/// One robot's solver state across the targets of a run.
struct Solve<'r> {
    robot: &'r Robot,
    workspace: PoseWorkspace,
    options: PoseOptions,
    /// The robot's step settings with the run's null-space objectives.
    settings: StepSettings,
    /// Whether each target's seed is also its posture.
    near_seed: bool,
}

impl Solve<'_> {
    fn solve(&mut self, target: &Pose, seed: Option<&[f64]>) -> anyhow::Result<PoseReport> {
        let solver = self.robot.solver();
        let request = PoseRequest {
            target,
            seed,
            options: self.options,
        };
        let mut settings = self.settings;
        if self.near_seed {
            let n = solver.joints();
            let middle = solver.limits().middle();
            let start = seed.unwrap_or(&middle[..n]);
            settings.redundancy.posture = Some(posture(start, n, "the seed")?);
        }
        match solver.solve_pose(&mut self.workspace, &request, &settings) {
            Ok(report) => Ok(*report),
            Err(e @ SolveError::OutOfRange { .. }) => Err(joint_named(e, solver).context("seed")),
            Err(SolveError::WrongJointCount { expected, got }) => {
                bail!("the seed has {got} entries, the chain has {expected} joints")
            }
            Err(e) => Err(e.into()),
        }
    }

    /// One target from the flags: text or one JSON object; exit status 1 when not reached.
    fn one(&mut self, target: &Pose, seed: Option<&[f64]>, json: bool) -> anyhow::Result<()> {
        let report = self.solve(target, seed)?;
        if json {
            let mut value = report_json(&report);
            value["components"] = json!(self.component_names());
            outln!("{value}")?;
        } else {
            self.print_text(&report)?;
        }
        if !report.converged() {
            bail!(
                "no solution within {:e} ({}); the best q found is printed",
                self.options.tolerance,
                report.stop.as_str().replace('_', " ")
            );
        }
        Ok(())
    }

    fn component_names(&self) -> Vec<String> {
        let components = self.robot.solver().task().components();
        components.iter().map(|c| c.to_string()).collect()
    }

    fn print_text(&self, report: &PoseReport) -> std::io::Result<()> {
        let task = self.robot.solver().task();
        let verdict = if report.converged() {
            "yes"
        } else {
            report.stop.as_str()
        };
        outln!(
            "converged       {verdict} ({} iterations, {} restarts, {:.1} µs)",
            report.iterations,
            report.restarts,
            report.elapsed.as_secs_f64() * 1e6
        )?;
        let q: Vec<String> = report.q().iter().map(|x| format!("{x:+.9}")).collect();
        outln!("q               [{}]", q.join(", "))?;
        outln!("position error  {:.3e} m", report.position_error)?;
        outln!("rotation error  {:.3e} rad", report.rotation_error)?;
        if task.rows() < 6 {
            let (linear, angular) =
                task.components()
                    .iter()
                    .fold((0, 0), |(l, a), c| match c.motion {
                        Motion::Linear => (l + 1, a),
                        Motion::Angular => (l, a + 1),
                    });
            outln!(
                "task            {} of 6 components solved for ({}): {linear} of 3 position and {angular} of 3 rotation components; the rest are free",
                task.rows(),
                self.component_names().join(", ")
            )?;
        }
        Ok(())
    }

    /// Every line of `path` (or stdin): one JSON line out per target; a line that is not a
    /// target gets `{"id", "error"}` and the run goes on, ending with an error status.
    fn lines(&mut self, path: &PathBuf) -> anyhow::Result<()> {
        let mut input: Box<dyn BufRead> = if path.as_os_str() == "-" {
            Box::new(std::io::stdin().lock())
        } else {
            let file = std::fs::File::open(path)
                .with_context(|| format!("cannot read targets file {}", path.display()))?;
            Box::new(std::io::BufReader::new(file))
        };
        let (mut refused, mut count) = (0usize, 0usize);
        let mut line = Vec::new();
        for number in 1.. {
            line.clear();
            let read = std::io::Read::take(&mut input, MAX_LINE_BYTES + 1)
                .read_until(b'\n', &mut line)
                .with_context(|| format!("cannot read targets line {number}"))?;
            if read == 0 {
                break;
            }
            if line.len() as u64 > MAX_LINE_BYTES {
                bail!("targets line {number} is longer than {MAX_LINE_BYTES} bytes");
            }
            let text = String::from_utf8_lossy(&line);
            if text.trim().is_empty() {
                continue;
            }
            count += 1;
            let value = match self.line(&text) {
                Ok(value) => value,
                Err((id, e)) => {
                    refused += 1;
                    json!({"id": id, "error": format!("line {number}: {e:#}")})
                }
            };
            outln!("{value}")?;
        }
        if refused > 0 {
            bail!("{refused} of {count} targets refused (their lines have \"error\")");
        }
        Ok(())
    }

    /// One target line's result, or its id and why it was refused.
    fn line(&mut self, text: &str) -> Result<Value, (Value, anyhow::Error)> {
        let value: Value = serde_json::from_str(text)
            .map_err(|e| (Value::Null, anyhow::anyhow!("not JSON: {e}")))?;
        let id = value.get("id").cloned().unwrap_or(Value::Null);
        let fail = |e: anyhow::Error| (id.clone(), e);
        let (target, seed) = target_from_json(&value).map_err(fail)?;
        let report = self.solve(&target, seed.as_deref()).map_err(fail)?;
        let mut out = json!({"id": id.clone()});
        out.as_object_mut()
            .expect("json! of an object")
            .extend(report_json(&report).as_object().expect("an object").clone());
        Ok(out)
    }
}

/// A target line's pose and seed.
fn target_from_json(value: &Value) -> anyhow::Result<(Pose, Option<Vec<f64>>)> {
    let position = numbers(value.get("position"), "position")?;
    let position: [f64; 3] = position
        .as_slice()
        .try_into()
        .map_err(|_| anyhow::anyhow!("\"position\" has {} numbers, not 3", position.len()))?;
    let rows = value
        .get("rotation")
        .and_then(Value::as_array)
        .filter(|rows| rows.len() == 3)
        .context("\"rotation\" must be 3 rows of 3 numbers")?;
    let mut rotation = [[0.0; 3]; 3];
    for (out, row) in rotation.iter_mut().zip(rows) {
        let row = numbers(Some(row), "rotation")?;
        *out = row
            .as_slice()
            .try_into()
            .map_err(|_| anyhow::anyhow!("\"rotation\" must be 3 rows of 3 numbers"))?;
    }
    let seed = match value.get("seed") {
        None | Some(Value::Null) => None,
        seed => Some(numbers(seed, "seed")?),
    };
    Ok((Pose::from_rows(position, rotation), seed))
}

/// An array of numbers.
fn numbers(value: Option<&Value>, what: &str) -> anyhow::Result<Vec<f64>> {
    let array = value
        .and_then(Value::as_array)
        .with_context(|| format!("\"{what}\" must be an array of numbers"))?;
    array
        .iter()
        .map(|x| x.as_f64())
        .collect::<Option<Vec<f64>>>()
        .with_context(|| format!("\"{what}\" must be an array of numbers"))
}

/// The JSON object of a pose solve's result (the keys of the targets lines).
fn report_json(report: &PoseReport) -> Value {
    json!({
        "converged": report.converged(),
        "stop": report.stop.as_str(),
        "q": report.q(),
        "position_error": report.position_error,
        "rotation_error": report.rotation_error,
        "iterations": report.iterations,
        "restarts": report.restarts,
        "solve_ns": u64::try_from(report.elapsed.as_nanos()).unwrap_or(u64::MAX),
    })
}
