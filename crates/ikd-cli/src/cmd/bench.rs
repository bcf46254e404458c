//! `ikd bench` (owned by the benchmark work; placeholder until it lands).
use crate::Global;

#[derive(clap::Args)]
pub struct Args {}

pub fn run(_args: Args, _global: &Global) -> anyhow::Result<()> {
    anyhow::bail!("`ikd bench` is not built yet")
}
