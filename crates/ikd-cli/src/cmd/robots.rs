//! `ikd robots`: the profiles found under the robots folder.
use crate::Global;
use ikd_profile::{discover, Robot, PROFILE_FILE};
use serde_json::json;

#[derive(clap::Args)]
pub struct Args {}

pub fn run(_args: Args, global: &Global) -> anyhow::Result<()> {
    let dir = global.robots_dir();
    let mut rows = Vec::new();
    for name in discover(&dir)? {
        let robot = Robot::from_profile(&dir.join(&name).join(PROFILE_FILE))?;
        rows.push(robot);
    }
    if global.json {
        let list: Vec<_> = rows
            .iter()
            .map(|r| {
                json!({
                    "name": r.name(),
                    "joints": r.solver().joints(),
                    "task_rows": r.solver().rows(),
                    "rate_hz": r.rate_hz(),
                    "description": r.description(),
                })
            })
            .collect();
        outln!("{}", json!({ "robots_dir": dir, "robots": list }))?;
    } else {
        outln!("robots in {}:", dir.display())?;
        let width = rows
            .iter()
            .map(|r| r.name().chars().count())
            .max()
            .unwrap_or(0);
        for r in &rows {
            outln!(
                "  {:<width$} {} joints, {}-row task, {} Hz  {}",
                r.name(),
                r.solver().joints(),
                r.solver().rows(),
                r.rate_hz(),
                r.description()
            )?;
        }
    }
    Ok(())
}
