//! Where the server and its clients run. Left to the scheduler on two cores, a waking client
//! is put on the CPU of the server that woke it (wake-affine), and a client that then spins
//! keeps that server off its own CPU until it gives up and sleeps: a hybrid round trip of
//! ~4 µs becomes ~30 µs (2-vCPU Intel Xeon VM, 2026-12-14). Pinning the server to one core and the clients to another is what a
//! deployment that spins does. The suite measures both, so neither hides the other.
//!
//! Either way every process is a normal task, which any other task on its CPU may delay by a
//! time slice (milliseconds: a 1 kHz step's whole budget). A real-time deployment also runs
//! the server and its clients under SCHED_FIFO, which preempts every normal task at once; the
//! many-robot section measures that too, when the OS allows it.

use serde::Serialize;
use std::path::Path;
use std::process::{Command, Stdio};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Placement {
    /// The scheduler places every process.
    Shared,
    /// The server on `server_cpu`, every client on `client_cpu` (through `taskset`).
    Pinned {
        server_cpu: usize,
        client_cpu: usize,
    },
    /// As `Pinned`, every process under SCHED_FIFO: the server at [`SERVER_PRIORITY`] through
    /// its own `--rt-priority` and `--cpu`, the clients at [`CLIENT_PRIORITY`] through `chrt`.
    Realtime {
        server_cpu: usize,
        client_cpu: usize,
    },
}

/// SCHED_FIFO priority of the server in [`Placement::Realtime`]: above its clients, so that a
/// client sharing the server's CPU never keeps the server from answering it.
pub const SERVER_PRIORITY: u8 = 50;
/// SCHED_FIFO priority of the clients in [`Placement::Realtime`].
pub const CLIENT_PRIORITY: u8 = 40;

/// Whether `program args` runs and exits successfully; its stderr otherwise.
fn runs(program: &str, args: &[&str]) -> Result<(), String> {
    let out = Command::new(program)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("{program} does not run: {e}"))?;
    if out.status.success() {
        return Ok(());
    }
    Err(String::from_utf8_lossy(&out.stderr).trim().to_string())
}

/// The first two CPUs this process may use, when there are two and `taskset` runs.
fn two_cpus() -> Option<(usize, usize)> {
    runs("taskset", &["--version"]).ok()?;
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let cpus = status
        .lines()
        .find_map(|l| l.strip_prefix("Cpus_allowed_list:"))
        .map(allowed_cpus)
        .unwrap_or_default();
    match cpus.as_slice() {
        [server_cpu, client_cpu, ..] => Some((*server_cpu, *client_cpu)),
        _ => None,
    }
}

impl Placement {
    /// `Shared`, and `Pinned` on the first two CPUs this process may use when there are two
    /// and `taskset` runs.
    pub fn available() -> Vec<Placement> {
        let mut all = vec![Placement::Shared];
        if let Some((server_cpu, client_cpu)) = two_cpus() {
            all.push(Placement::Pinned {
                server_cpu,
                client_cpu,
            });
        }
        all
    }

    /// `Realtime` on the CPUs of `Pinned`, or why not: it needs those, and a process allowed
    /// to take SCHED_FIFO priorities (root, CAP_SYS_NICE or an rtprio limit), which `chrt`
    /// tries.
    pub fn realtime() -> Result<Placement, String> {
        let (server_cpu, client_cpu) =
            two_cpus().ok_or("needs two CPUs this process may use and taskset")?;
        let priority = SERVER_PRIORITY.max(CLIENT_PRIORITY).to_string();
        runs("chrt", &["-f", &priority, "true"]).map_err(|e| {
            format!("chrt -f {priority} failed ({e}): needs root, CAP_SYS_NICE or an rtprio limit")
        })?;
        Ok(Placement::Realtime {
            server_cpu,
            client_cpu,
        })
    }

    /// `shared`, `pinned` or `rt-pinned` (the CPUs are in [`Placement::describe`]).
    pub fn label(self) -> &'static str {
        match self {
            Placement::Shared => "shared",
            Placement::Pinned { .. } => "pinned",
            Placement::Realtime { .. } => "rt-pinned",
        }
    }

    /// What the label stands for, recorded with the results.
    pub fn describe(self) -> String {
        match self {
            Placement::Shared => "the scheduler places the server and every client".into(),
            Placement::Pinned {
                server_cpu,
                client_cpu,
            } => format!("server on cpu {server_cpu}, every client on cpu {client_cpu} (taskset)"),
            Placement::Realtime {
                server_cpu,
                client_cpu,
            } => format!(
                "server on cpu {server_cpu} under SCHED_FIFO {SERVER_PRIORITY} (`ikd serve \
                 --rt-priority {SERVER_PRIORITY} --cpu {server_cpu}`), every client on cpu \
                 {client_cpu} under SCHED_FIFO {CLIENT_PRIORITY} (taskset, chrt)"
            ),
        }
    }

    /// `exe`, run on `cpu` (taskset) and under SCHED_FIFO `priority` (chrt) when given.
    fn command(exe: &Path, cpu: Option<usize>, priority: Option<u8>) -> Command {
        let mut line: Vec<String> = Vec::new();
        if let Some(cpu) = cpu {
            line.extend(["taskset".into(), "-c".into(), cpu.to_string()]);
        }
        if let Some(priority) = priority {
            line.extend(["chrt".into(), "-f".into(), priority.to_string()]);
        }
        let Some((program, args)) = line.split_first() else {
            return Command::new(exe);
        };
        let mut command = Command::new(program);
        command.args(args).arg(exe);
        command
    }

    /// A command running the server executable `exe` where this placement puts the server;
    /// [`Placement::server_options`] go after its subcommand.
    pub fn server(self, exe: &Path) -> Command {
        match self {
            Placement::Shared | Placement::Realtime { .. } => Self::command(exe, None, None),
            Placement::Pinned { server_cpu, .. } => Self::command(exe, Some(server_cpu), None),
        }
    }

    /// The `ikd serve` options of this placement: the server's own real-time settings.
    pub fn server_options(self) -> Vec<String> {
        match self {
            Placement::Shared | Placement::Pinned { .. } => Vec::new(),
            Placement::Realtime { server_cpu, .. } => vec![
                "--rt-priority".into(),
                SERVER_PRIORITY.to_string(),
                "--cpu".into(),
                server_cpu.to_string(),
            ],
        }
    }

    /// A command running `exe` where this placement puts the clients.
    pub fn client(self, exe: &Path) -> Command {
        match self {
            Placement::Shared => Self::command(exe, None, None),
            Placement::Pinned { client_cpu, .. } => Self::command(exe, Some(client_cpu), None),
            Placement::Realtime { client_cpu, .. } => {
                Self::command(exe, Some(client_cpu), Some(CLIENT_PRIORITY))
            }
        }
    }
}

/// The CPUs of a `Cpus_allowed_list` such as `0-3,6`, in order (malformed parts skipped).
fn allowed_cpus(list: &str) -> Vec<usize> {
    list.trim()
        .split(',')
        .flat_map(|part| {
            let (lo, hi) = part.split_once('-').unwrap_or((part, part));
            match (lo.trim().parse::<usize>(), hi.trim().parse::<usize>()) {
                (Ok(lo), Ok(hi)) => lo..hi + 1,
                _ => 0..0,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::allowed_cpus;

    #[test]
    fn cpu_lists_expand() {
        assert_eq!(allowed_cpus("\t0-1\n"), [0, 1]);
        assert_eq!(allowed_cpus("2-3,6"), [2, 3, 6]);
        assert_eq!(allowed_cpus("5"), [5]);
        assert!(allowed_cpus("x").is_empty());
    }
}
