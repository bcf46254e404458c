//! Ctrl-C while the suite runs. iceoryx2 takes SIGINT and SIGTERM over in every process that
//! has a node (this one too, once it checks that a server is up), so the default "die" never
//! comes: the suite asks iceoryx2's handler wherever it waits and fails when a termination
//! was requested. The error unwinds through the process guards (which kill every child) and
//! the namespaces (which remove their files).

use anyhow::bail;
use iceoryx2_bb_posix::signal::SignalHandler;
use std::time::{Duration, Instant};

/// How long a sleep goes between looks at the handler.
const SLICE: Duration = Duration::from_millis(10);

/// Fails if SIGINT or SIGTERM arrived.
pub fn check() -> anyhow::Result<()> {
    if SignalHandler::termination_requested() {
        bail!("interrupted");
    }
    Ok(())
}

/// Sleeps for `duration`, failing early on SIGINT or SIGTERM.
pub fn sleep(duration: Duration) -> anyhow::Result<()> {
    let end = Instant::now() + duration;
    loop {
        check()?;
        let now = Instant::now();
        if now >= end {
            return Ok(());
        }
        std::thread::sleep((end - now).min(SLICE));
    }
}
