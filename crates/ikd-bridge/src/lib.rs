//! Serves the instances of a local ikd server to remote clients over Zenoh (`ikd serve
//! --zenoh`, `docs/remote.md`).
//!
//! The bridge is a client of the local server like any other: it steps the instances over
//! iceoryx2 through [`ikd_client::Client`], on threads of its own. The server's real-time
//! serving thread never sees Zenoh; it sees one more attached client per instance. Each
//! instance becomes three queryables, `ikd/<cell>/<instance>/{step,ik,describe}`, and a
//! liveliness token `ikd/<cell>/<instance>`, declared once its description has been read from
//! the local server and dropped when the bridge stops (or its process dies: Zenoh's lease then
//! removes it).
//!
//! Steps and pose solves have a thread each, so a pose solve of milliseconds never holds up a
//! remote step; the descriptions are answered from memory on Zenoh's own threads.

mod describe;
mod relay;

use ikd_client::{ClientError, ClientOptions};
use ikd_wire::RemoteKeys;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;
use zenoh::Wait;

/// What a bridge serves, and how it reaches the local server.
#[derive(Debug, Clone)]
pub struct BridgeConfig {
    /// The cell name remote clients address this server's instances by (a valid name:
    /// [`ikd_wire::check_cell_name`]).
    pub cell: String,
    /// The local instances to serve remotely.
    pub instances: Vec<String>,
    /// The Zenoh session's configuration (mode, listen and connect endpoints, TLS, access
    /// control).
    pub zenoh: zenoh::Config,
    /// How the bridge's clients reach the local server (its iceoryx2 namespace; the timeout
    /// of a local step, after which the remote caller is told so).
    pub local: ClientOptions,
    /// How long the bridge waits for the local server to list every instance at start.
    pub startup: Duration,
}

#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    #[error("{0}")]
    Name(#[from] ikd_wire::NameError),
    #[error("Zenoh: {what}: {error}")]
    Zenoh { what: &'static str, error: String },
    #[error("the local server does not list {missing:?} within {after:?}")]
    NotServed {
        missing: Vec<String>,
        after: Duration,
    },
    #[error("the local server: {0}")]
    Local(#[from] ClientError),
}

impl BridgeError {
    fn zenoh(what: &'static str, error: impl std::fmt::Display) -> Self {
        BridgeError::Zenoh {
            what,
            error: error.to_string(),
        }
    }
}

/// The default cell name: the host name, with every character a cell name does not allow
/// replaced by `-`, cut to 32 bytes.
pub fn default_cell() -> Result<String, BridgeError> {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_default();
    let cell: String = host
        .trim()
        .chars()
        .map(|c| match c {
            'a'..='z' | 'A'..='Z' | '0'..='9' | '_' | '-' | '.' => c,
            _ => '-',
        })
        .take(ikd_wire::MAX_INSTANCE_NAME)
        .collect();
    ikd_wire::check_cell_name(&cell)?;
    Ok(cell)
}

/// A running bridge; [`Bridge::stop`] (or dropping it) undeclares everything and joins its
/// threads.
pub struct Bridge {
    stop: Arc<AtomicBool>,
    threads: Vec<JoinHandle<()>>,
    session: zenoh::Session,
}

impl Bridge {
    /// Opens the Zenoh session (so that a bad configuration or a listen endpoint in use fails
    /// here) and starts the bridge's threads, which wait for the local server to list the
    /// instances and then declare them. Returns at once: the server's loop may start after.
    pub fn start(config: BridgeConfig) -> Result<Self, BridgeError> {
        ikd_wire::check_cell_name(&config.cell)?;
        for instance in &config.instances {
            RemoteKeys::of(&config.cell, instance)?;
        }
        let session = zenoh::open(config.zenoh.clone())
            .wait()
            .map_err(|e| BridgeError::zenoh("opening the session", e))?;
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let (session, stop) = (session.clone(), Arc::clone(&stop));
            std::thread::Builder::new()
                .name("ikd-bridge".into())
                .spawn(move || {
                    if let Err(e) = relay::run(&session, &config, &stop) {
                        tracing::error!("remote bridge stopped: {e}");
                    }
                })
                .map_err(|e| BridgeError::zenoh("starting the bridge thread", e))?
        };
        Ok(Self {
            stop,
            threads: vec![thread],
            session,
        })
    }

    /// Undeclares the queryables and tokens, closes the session and joins the threads.
    pub fn stop(mut self) {
        self.shut_down();
    }

    fn shut_down(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        for thread in self.threads.drain(..) {
            let _ = thread.join();
        }
        if let Err(e) = self.session.close().wait() {
            tracing::warn!("closing the Zenoh session: {e}");
        }
    }
}

impl Drop for Bridge {
    fn drop(&mut self) {
        self.shut_down();
    }
}
