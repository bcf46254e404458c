//! What Linux says about a process: CPU time from `/proc/<pid>/stat` and resident memory from
//! `/proc/<pid>/status`. Read around a measurement window, they give the server's CPU share
//! and footprint without instrumenting it.

use anyhow::Context;
use std::time::Instant;

/// USER_HZ, the unit of the CPU times in /proc/<pid>/stat (100 on every Linux architecture
/// in use; the kernel exposes it only through sysconf).
const TICKS_PER_SECOND: f64 = 100.0;

/// User + system CPU seconds of `pid` so far.
pub fn cpu_seconds(pid: u32) -> anyhow::Result<f64> {
    let path = format!("/proc/{pid}/stat");
    let text = std::fs::read_to_string(&path).with_context(|| format!("reading {path}"))?;
    // The command name (field 2) is in parentheses and may hold spaces: count after it.
    let after = text.rsplit_once(')').context("malformed /proc stat")?.1;
    let fields: Vec<&str> = after.split_whitespace().collect();
    // Fields 14 and 15 (utime, stime) are at 11 and 12 after the command name.
    let tick = |i: usize| -> anyhow::Result<f64> {
        Ok(fields.get(i).context("short /proc stat")?.parse::<f64>()?)
    };
    Ok((tick(11)? + tick(12)?) / TICKS_PER_SECOND)
}

/// A `/proc/<pid>/status` field in kB (e.g. `VmRSS`, `VmHWM`).
fn status_kib(pid: u32, field: &str) -> anyhow::Result<u64> {
    let path = format!("/proc/{pid}/status");
    let text = std::fs::read_to_string(&path).with_context(|| format!("reading {path}"))?;
    text.lines()
        .find_map(|l| l.strip_prefix(field)?.strip_prefix(':'))
        .and_then(|v| v.split_whitespace().next()?.parse().ok())
        .with_context(|| format!("no {field} in {path}"))
}

/// Resident set size and its peak, in bytes.
pub fn rss_bytes(pid: u32) -> anyhow::Result<(u64, u64)> {
    Ok((
        status_kib(pid, "VmRSS")? * 1024,
        status_kib(pid, "VmHWM")? * 1024,
    ))
}

/// CPU use of a process over a window: started by [`CpuWindow::start`], read by
/// [`CpuWindow::share`].
pub struct CpuWindow {
    pid: u32,
    cpu: f64,
    wall: Instant,
}

impl CpuWindow {
    pub fn start(pid: u32) -> anyhow::Result<Self> {
        Ok(Self {
            pid,
            cpu: cpu_seconds(pid)?,
            wall: Instant::now(),
        })
    }

    /// CPU seconds per wall second since the start (1.0 = one core busy).
    pub fn share(&self) -> anyhow::Result<f64> {
        let cpu = cpu_seconds(self.pid)? - self.cpu;
        Ok(cpu / self.wall.elapsed().as_secs_f64().max(1e-9))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_this_process() {
        let pid = std::process::id();
        assert!(cpu_seconds(pid).unwrap() >= 0.0);
        let (rss, peak) = rss_bytes(pid).unwrap();
        assert!(rss > 0 && peak >= rss);
        let window = CpuWindow::start(pid).unwrap();
        assert!(window.share().unwrap() >= 0.0);
    }
}
