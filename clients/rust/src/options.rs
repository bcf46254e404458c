use iceoryx2::config::Config;
use std::time::Duration;

/// How a client waits for its response.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WaitStrategy {
    /// Poll until the response arrives: lowest latency, burns a core while waiting, and asks
    /// the server for no wake-up.
    Spin,
    /// Sleep on the response-ready event at once.
    Event,
    /// Poll for `spin`, then sleep on the event: a fast server is caught without a wake-up,
    /// a slow one costs no CPU.
    Hybrid { spin: Duration },
}

impl WaitStrategy {
    /// The `wake` code a request carries under this strategy.
    pub(crate) fn wake_code(self) -> u32 {
        match self {
            WaitStrategy::Spin => ikd_wire::codes::wake::NONE,
            WaitStrategy::Event | WaitStrategy::Hybrid { .. } => ikd_wire::codes::wake::TAGGED,
        }
    }
}

impl Default for WaitStrategy {
    fn default() -> Self {
        WaitStrategy::Hybrid {
            spin: Duration::from_micros(20),
        }
    }
}

/// Settings of a [`crate::Client`].
#[derive(Debug, Clone)]
pub struct ClientOptions {
    /// Longest wait for a response; a dead server is reported after this.
    pub timeout: Duration,
    pub wait: WaitStrategy,
    /// The iceoryx2 configuration (its root path and prefix must match the server's);
    /// `None` uses iceoryx2's own lookup (`config/iceoryx2.toml`, then the user and system
    /// config folders).
    pub iceoryx: Option<Config>,
}

impl Default for ClientOptions {
    fn default() -> Self {
        Self {
            timeout: Duration::from_millis(500),
            wait: WaitStrategy::default(),
            iceoryx: None,
        }
    }
}
