//! Attach churn: a client that connects to an instance, steps once and disconnects, over and
//! over, while the measured clients step every instance (the churned one too, of which it is
//! a second client). Connecting is the
//! control plane's work (opening the newcomer's boards, then releasing them); the measured
//! rows with and without churn, from the same run, show whether it reaches the data plane.

use ikd_client::wire::StepRequest;
use ikd_client::{Client, ClientOptions};
use serde::Serialize;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How often the churning client attaches and detaches.
pub const PERIOD: Duration = Duration::from_millis(100);

/// What the churning client did.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct ChurnCount {
    /// Connect–step–disconnect cycles completed.
    pub cycles: u64,
    /// Cycles whose connect or step failed.
    pub failures: u64,
}

/// The churning client's thread.
pub struct Churn {
    stop: Arc<AtomicBool>,
    thread: JoinHandle<ChurnCount>,
}

impl Churn {
    /// Starts connecting to `instance`, stepping `request` once and disconnecting every
    /// [`PERIOD`], until [`Churn::stop`].
    pub fn start(instance: String, options: ClientOptions, request: StepRequest) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let stopping = Arc::clone(&stop);
        let thread = std::thread::spawn(move || {
            // Nice 19: the churning client's own work (creating its node, boards and ports, a
            // millisecond or more of CPU per connection) runs only when the measured clients
            // and the server leave a CPU idle, so that the rows measure what attaching costs
            // the server, not the CPU the newcomer takes on a 2-core machine. Lowering
            // one's own priority is never refused on Linux.
            let _ = ikd_service::set_thread_nice(19);
            let mut count = ChurnCount::default();
            let mut next = Instant::now();
            while !stopping.load(Ordering::Relaxed) {
                let cycle = Client::connect(&instance, options.clone())
                    .and_then(|mut client| client.step(&request).map(|_| ()));
                count.cycles += 1;
                count.failures += u64::from(cycle.is_err());
                next += PERIOD;
                std::thread::sleep(next.saturating_duration_since(Instant::now()));
            }
            count
        });
        Self { stop, thread }
    }

    /// Stops the churn and says what it did.
    pub fn stop(self) -> ChurnCount {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.join().unwrap_or_default()
    }
}
