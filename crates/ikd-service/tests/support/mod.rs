//! What the service's integration tests share: the TR400 robot and a server running on a
//! thread of the test process, stopped when dropped.

use ikd_profile::Robot;
use ikd_service::{InstanceReport, ServeConfig, ServeError, Server};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

pub fn tr400() -> Arc<Robot> {
    profile("tr400")
}

/// The shipped profile `name` (robots/<name>).
pub fn profile(name: &str) -> Arc<Robot> {
    let robots = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots");
    let path = robots.join(name).join("profile.toml");
    Arc::new(Robot::from_profile(&path).unwrap())
}

/// A server serving on a thread of its own (named `serving`, which tests that tell threads
/// apart look for).
pub struct Running {
    shutdown: Arc<AtomicBool>,
    thread: Option<JoinHandle<Result<Vec<InstanceReport>, ServeError>>>,
}

/// The name of a [`Running`] server's serving thread.
pub const SERVING_THREAD: &str = "test-serving";

impl Running {
    /// Starts the server and waits until it serves (or fails the test).
    pub fn start(config: ServeConfig) -> Self {
        let shutdown = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&shutdown);
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let thread = std::thread::Builder::new()
            .name(SERVING_THREAD.into())
            .spawn(move || {
                let server = Server::start(config);
                let _ = ready_tx.send(server.as_ref().err().map(|e| e.to_string()));
                server?.run(&flag)
            })
            .unwrap();
        let started = ready_rx
            .recv_timeout(Duration::from_secs(20))
            .expect("server start");
        assert_eq!(started, None, "server failed to start");
        Self {
            shutdown,
            thread: Some(thread),
        }
    }

    /// Stops the server and returns its per-instance totals.
    #[allow(dead_code)] // Not every test binary reads the totals.
    pub fn stop(mut self) -> Vec<InstanceReport> {
        self.shutdown.store(true, Ordering::Relaxed);
        self.thread.take().unwrap().join().unwrap().unwrap()
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        self.shutdown.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
