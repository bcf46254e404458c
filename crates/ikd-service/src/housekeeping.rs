//! Dead-node cleanup on a thread of its own, at the lowest priority (SCHED_IDLE).
//!
//! iceoryx2's `try_cleanup_dead_nodes` walks every node of the namespace and removes the
//! resources of dead ones; it takes up to ~12 ms with 64 instances' clients (2-vCPU AMD EPYC VM, 2026-12-16). On
//! the serving thread that froze every instance once per cleanup period: at 64 instances ×
//! 1 kHz it caused about 95 % of the deadline misses (3,335 of 192,000 ticks in a pinned run
//! against 113 without it). Here it runs only when no serving work wants the CPU, and the
//! control thread merely lets go of the clients the cleanup found dead (`crate::control`, an
//! atomic load per client).

use crate::endpoint::ipc_error;
use crate::ServeError;
use iceoryx2::config::Config;
use iceoryx2::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Longest sleep between checks of the shutdown flag.
const TICK: Duration = Duration::from_millis(100);

/// Runs dead-node cleanup every `interval` on a node of its own until `shutdown` is set.
/// Meant to run on its own thread; lowers that thread to SCHED_IDLE first (a refusal is
/// logged: cleanup then runs at normal priority).
pub fn clean_dead_nodes(
    iceoryx: &Config,
    interval: Duration,
    shutdown: &AtomicBool,
) -> Result<(), ServeError> {
    lower_to_idle_priority();
    let node = NodeBuilder::new()
        .name(&"ikd-serve-cleanup".try_into().expect("a valid node name"))
        .config(iceoryx)
        .create::<ipc::Service>()
        .map_err(|e| ipc_error("creating the cleanup node", "ikd-serve", e))?;
    let mut next = Instant::now() + interval;
    while !shutdown.load(Ordering::Relaxed) {
        let now = Instant::now();
        if now >= next {
            let started = Instant::now();
            let cleaned = node.try_cleanup_dead_nodes();
            tracing::debug!(
                cleaned = cleaned.cleanups,
                failed = cleaned.failed_cleanups,
                took_us = started.elapsed().as_micros() as u64,
                "dead-node cleanup"
            );
            next = Instant::now() + interval;
        }
        std::thread::sleep(TICK.min(next.saturating_duration_since(Instant::now())));
    }
    Ok(())
}

/// SCHED_IDLE for the calling thread: it runs only on a CPU nothing else wants, and never
/// preempts the serving thread (which it would otherwise, being freshly woken, under CFS).
fn lower_to_idle_priority() {
    let param = libc::sched_param { sched_priority: 0 };
    // SAFETY: a valid sched_param; pid 0 is the calling thread on Linux.
    let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_IDLE, &param) };
    if rc < 0 {
        tracing::warn!(
            error = %std::io::Error::last_os_error(),
            "could not lower the cleanup thread to SCHED_IDLE; it runs at normal priority"
        );
    }
}
