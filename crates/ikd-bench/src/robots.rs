//! Loading the robots the suite measures, through `ikd-profile` exactly as the CLI and the
//! server load them, so a benchmarked step is the step a user gets.

use anyhow::Context;
use ikd_model::ChainSpec;
use ikd_profile::{Robot, PROFILE_FILE};
use std::path::Path;

/// `spec` is a profile name under `robots_dir` (or anything [`Robot::resolve`] takes, a URDF
/// file with the chain between `chain`'s ends among them). A robot folder that has a URDF but
/// no profile yet (`<dir>/<name>/<name>.urdf`) is loaded as a bare URDF with the default
/// settings, so the suite runs before every profile exists.
pub fn load(spec: &str, robots_dir: &Path, chain: &ChainSpec) -> anyhow::Result<Robot> {
    let folder = robots_dir.join(spec);
    let bare_urdf = folder.join(format!("{spec}.urdf"));
    if !folder.join(PROFILE_FILE).is_file() && bare_urdf.is_file() {
        return Robot::from_urdf(&bare_urdf, chain)
            .with_context(|| format!("loading {}", bare_urdf.display()));
    }
    Robot::resolve(spec, robots_dir, chain).with_context(|| format!("loading robot '{spec}'"))
}

/// The examples' arguments (`examples/step_loop.rs`, `examples/pose_loop.rs`): a robot (a
/// profile name under `robots/`, or a URDF file; default irb2000), a count (default
/// `default_count`), and for a URDF the chain's base and tip links.
pub fn example_arguments(default_count: usize) -> anyhow::Result<(Robot, usize)> {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "irb2000".into());
    let count = match args.next() {
        Some(n) => n.parse()?,
        None => default_count,
    };
    let spec = ChainSpec {
        base: args.next(),
        tip: args.next(),
    };
    Ok((Robot::resolve(&name, Path::new("robots"), &spec)?, count))
}

/// The middle of each range: where a solve without a seed starts.
pub fn centre(ranges: &[(f64, f64)]) -> Vec<f64> {
    ranges.iter().map(|(lo, hi)| 0.5 * (lo + hi)).collect()
}

/// `(lower, upper)` of every joint; a continuous joint gets one turn around 0 so that paths
/// through it stay bounded.
pub fn joint_ranges(robot: &Robot) -> Vec<(f64, f64)> {
    robot
        .solver()
        .limits()
        .joints()
        .iter()
        .map(|l| {
            l.position
                .unwrap_or((-std::f64::consts::PI, std::f64::consts::PI))
        })
        .collect()
}
