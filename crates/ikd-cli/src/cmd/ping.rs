//! `ikd ping`: round-trip times of steps through a running `ikd serve`.
use super::call::ConnectArgs;
use crate::Global;
use anyhow::bail;
use ikd_client::step_request;
use std::time::{Duration, Instant};

#[derive(clap::Args)]
pub struct Args {
    /// The served instance (see `ikd serve`).
    instance: String,
    /// Timed round trips.
    #[arg(long, default_value_t = 1000)]
    count: usize,
    /// Untimed round trips first (page faults, caches, the server's first wake-up).
    #[arg(long, default_value_t = 100)]
    warmup: usize,
    #[command(flatten)]
    connect: ConnectArgs,
}

/// The value at quantile `q` of sorted `samples`.
fn quantile(sorted: &[Duration], q: f64) -> Duration {
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[rank - 1]
}

fn micros(d: Duration) -> f64 {
    d.as_secs_f64() * 1e6
}

pub fn run(args: Args, global: &Global) -> anyhow::Result<()> {
    if args.count == 0 {
        bail!("--count must be at least 1");
    }
    let mut client = args.connect.connect(&args.instance)?;
    let served = client.describe()?;
    // A valid configuration: every joint at 0, moved into its range.
    let q: Vec<f64> = served
        .joints
        .iter()
        .map(|j| 0.0f64.clamp(j.lower, j.upper))
        .collect();
    let request = step_request(&q, &vec![0.0; served.task.len()])?;
    for _ in 0..args.warmup {
        client.step(&request)?;
    }
    let mut samples = Vec::with_capacity(args.count);
    let mut solve_ns = Vec::with_capacity(args.count);
    for _ in 0..args.count {
        let start = Instant::now();
        let response = client.step(&request)?;
        samples.push(start.elapsed());
        solve_ns.push(Duration::from_nanos(response.solve_ns));
    }
    samples.sort();
    solve_ns.sort();
    let (min, median, p99, max) = (
        samples[0],
        quantile(&samples, 0.5),
        quantile(&samples, 0.99),
        samples[samples.len() - 1],
    );
    let server_median = quantile(&solve_ns, 0.5);
    if global.json {
        outln!(
            "{}",
            serde_json::json!({
                "instance": client.instance(),
                "count": args.count,
                "min_us": micros(min),
                "median_us": micros(median),
                "p99_us": micros(p99),
                "max_us": micros(max),
                "server_median_us": micros(server_median),
            })
        )?;
    } else {
        outln!(
            "{} round trips to '{}': min {:.1} µs, median {:.1} µs, p99 {:.1} µs, max {:.1} µs (server solve median {:.1} µs)",
            args.count,
            client.instance(),
            micros(min),
            micros(median),
            micros(p99),
            micros(max),
            micros(server_median)
        )?;
    }
    Ok(())
}
