//! Child processes of the suite (the server and the client roles). Each is owned by a guard
//! that kills and reaps it when dropped, so an error or a panic anywhere in the suite leaves
//! no process behind; every wait on a child is bounded.

use crate::interrupt;
use anyhow::{bail, Context};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// How often a bounded wait looks at the child.
const POLL: Duration = Duration::from_millis(5);
/// Lines of a child's log quoted in an error about it.
const LOG_TAIL_LINES: usize = 15;

/// A running child, killed on drop. Its stderr goes to a log file (quoted on failure).
pub struct Guarded {
    name: String,
    child: Child,
    log: PathBuf,
}

impl Guarded {
    /// Starts `command` with stdin closed, stdout discarded and stderr into `log`.
    pub fn spawn(
        name: impl Into<String>,
        mut command: Command,
        log: &Path,
    ) -> anyhow::Result<Self> {
        let name = name.into();
        let file =
            std::fs::File::create(log).with_context(|| format!("creating {}", log.display()))?;
        let child = command
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(file)
            .spawn()
            .with_context(|| format!("starting {name} ({command:?})"))?;
        Ok(Self {
            name,
            child,
            log: log.to_path_buf(),
        })
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    /// The end of the child's log, for error messages.
    pub fn log_tail(&self) -> String {
        let text = std::fs::read_to_string(&self.log).unwrap_or_default();
        let lines: Vec<&str> = text.lines().collect();
        lines[lines.len().saturating_sub(LOG_TAIL_LINES)..].join(" | ")
    }

    /// Fails if the child has already exited (e.g. a server that could not start).
    pub fn check_running(&mut self) -> anyhow::Result<()> {
        if let Some(status) = self.child.try_wait()? {
            bail!("{} exited early ({status}): {}", self.name, self.log_tail());
        }
        Ok(())
    }

    /// Waits up to `timeout` for the child to exit by itself, then kills it and fails.
    pub fn wait_timeout(&mut self, timeout: Duration) -> anyhow::Result<ExitStatus> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(status) = self.child.try_wait()? {
                return Ok(status);
            }
            if Instant::now() >= deadline {
                self.kill();
                bail!(
                    "{} did not finish within {timeout:?}: {}",
                    self.name,
                    self.log_tail()
                );
            }
            interrupt::sleep(POLL)?;
        }
    }

    /// Waits for a successful exit within `timeout`.
    pub fn finish(mut self, timeout: Duration) -> anyhow::Result<()> {
        let status = self.wait_timeout(timeout)?;
        if !status.success() {
            bail!("{} failed ({status}): {}", self.name, self.log_tail());
        }
        Ok(())
    }

    fn kill(&mut self) {
        // Already exited is the only failure, and then there is nothing to kill.
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for Guarded {
    fn drop(&mut self) {
        self.kill();
    }
}
