//! `ikd instances`: the instances the running servers serve, on this machine or (with
//! `--zenoh`) on every machine the Zenoh network reaches.
use super::call::ConnectArgs;
use crate::Global;
use serde_json::json;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    connect: ConnectArgs,
}

pub fn run(args: Args, global: &Global) -> anyhow::Result<()> {
    let listed = args.connect.list()?;
    if global.json {
        let entries: Vec<_> = listed
            .iter()
            .map(|(address, d)| {
                json!({
                    "address": address,
                    "name": d.name,
                    "profile": d.profile,
                    "joints": d.joint_names,
                    "task": d.task,
                    "rate_hz": d.rate_hz,
                    "server_pid": d.server_pid,
                })
            })
            .collect();
        outln!("{}", json!(entries))?;
        return Ok(());
    }
    if listed.is_empty() {
        outln!("no served instances")?;
    }
    for (address, d) in &listed {
        outln!(
            "{address}: profile {}, {} joints, task [{}], {} Hz, server pid {}",
            d.profile,
            d.joints.len(),
            d.task.join(", "),
            d.rate_hz,
            d.server_pid
        )?;
    }
    Ok(())
}
