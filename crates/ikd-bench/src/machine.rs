//! The machine a result was measured on, recorded with every result: a latency means
//! nothing without the cores it ran on and what else was competing for them.

use serde::Serialize;

#[derive(Debug, Clone, Serialize)]
pub struct Machine {
    /// Logical CPUs this process may run on.
    pub cores: usize,
    /// `model name` of the first processor in /proc/cpuinfo.
    pub cpu_model: String,
    /// Kernel release (/proc/sys/kernel/osrelease).
    pub kernel: String,
    /// 1-minute load average when the run started (/proc/loadavg): other work on the cores.
    pub load_average: f64,
    /// `release` or `debug`: a debug build's numbers are not the product's.
    pub build: &'static str,
    /// Median cost of one `Instant::now()` (ns): every timed interval includes about one.
    pub clock_read_ns: u64,
}

/// The 1-minute load average now (0 if unreadable): recorded at the start and the end of a
/// run, since other work on the cores moves every tail.
pub fn load_average() -> f64 {
    std::fs::read_to_string("/proc/loadavg")
        .unwrap_or_default()
        .split_whitespace()
        .next()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0.0)
}

/// Median of back-to-back clock reads.
fn clock_read_ns() -> u64 {
    let mut samples: Vec<u64> = (0..10_000)
        .map(|_| {
            let a = std::time::Instant::now();
            let b = std::time::Instant::now();
            u64::try_from((b - a).as_nanos()).unwrap_or(u64::MAX)
        })
        .collect();
    crate::stats::Summary::of(&mut samples).p50_ns
}

impl Machine {
    /// Reads what Linux exposes; fields it cannot read are "unknown" / 0, never an error.
    pub fn detect() -> Self {
        let read = |path| std::fs::read_to_string(path).unwrap_or_default();
        let cpu_model = read("/proc/cpuinfo")
            .lines()
            .find_map(|l| {
                l.strip_prefix("model name")?
                    .split_once(':')
                    .map(|(_, v)| v.trim().to_string())
            })
            .unwrap_or_else(|| "unknown".into());
        let kernel = read("/proc/sys/kernel/osrelease").trim().to_string();
        Self {
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            cpu_model,
            kernel: if kernel.is_empty() {
                "unknown".into()
            } else {
                kernel
            },
            load_average: load_average(),
            build: if cfg!(debug_assertions) {
                "debug"
            } else {
                "release"
            },
            clock_read_ns: clock_read_ns(),
        }
    }
}
