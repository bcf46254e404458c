//! Where the server and its clients run. Left to the scheduler on two cores, a waking client
//! is put on the CPU of the server that woke it (wake-affine), and a client that then spins
//! keeps that server off its own CPU until it gives up and sleeps: a hybrid round trip of
//! ~4 µs becomes ~30 µs. Pinning the server to one core and the clients to another is what a
//! deployment that spins does. The suite measures both, so neither hides the other.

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
}

impl Placement {
    /// `Shared`, and `Pinned` on the first two CPUs this process may use when there are two
    /// and `taskset` runs.
    pub fn available() -> Vec<Placement> {
        let taskset = Command::new("taskset")
            .arg("--version")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
        let cpus = status
            .lines()
            .find_map(|l| l.strip_prefix("Cpus_allowed_list:"))
            .map(allowed_cpus)
            .unwrap_or_default();
        let mut all = vec![Placement::Shared];
        if let (true, [server_cpu, client_cpu, ..]) = (taskset, cpus.as_slice()) {
            all.push(Placement::Pinned {
                server_cpu: *server_cpu,
                client_cpu: *client_cpu,
            });
        }
        all
    }

    /// `shared`, or `pinned` (the CPUs are in [`Placement::describe`]).
    pub fn label(self) -> &'static str {
        match self {
            Placement::Shared => "shared",
            Placement::Pinned { .. } => "pinned",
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
        }
    }

    fn command(exe: &Path, cpu: Option<usize>) -> Command {
        match cpu {
            None => Command::new(exe),
            Some(cpu) => {
                let mut command = Command::new("taskset");
                command.arg("-c").arg(cpu.to_string()).arg(exe);
                command
            }
        }
    }

    /// A command running the server executable `exe` where this placement puts the server.
    pub fn server(self, exe: &Path) -> Command {
        Self::command(
            exe,
            match self {
                Placement::Shared => None,
                Placement::Pinned { server_cpu, .. } => Some(server_cpu),
            },
        )
    }

    /// A command running `exe` where this placement puts the clients.
    pub fn client(self, exe: &Path) -> Command {
        Self::command(
            exe,
            match self {
                Placement::Shared => None,
                Placement::Pinned { client_cpu, .. } => Some(client_cpu),
            },
        )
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
