//! The ikd server: robot instances loaded from profiles, each served over iceoryx2 shared
//! memory (clients attach on `ikd/<instance>/attach`, then step on two blackboards of their
//! own; pose solves on `ikd/<instance>/pose`, served by worker threads), plus a discovery
//! endpoint listing them. Wire layout and names: `ikd-wire` and
//! `docs/protocol.md`; the conversions between wire and solver types: `ikd-codec`.
//!
//! The request → response computation ([`Instance::handle`]) is pure and allocation-free;
//! the loop around it ([`Server`]) owns all IPC. Logging setup is the caller's job: this
//! crate only emits `tracing` events.

mod attached;
mod cadence;
mod check;
mod control;
mod endpoint;
mod error;
mod fixed_text;
mod housekeeping;
mod instance;
mod pose;
mod realtime;
mod server;
mod stats;
mod step_endpoint;
mod wakeup;

pub use check::Refusal;
pub use error::ServeError;
pub use instance::Instance;
pub use pose::{answer_pose, PoseConfig};
pub use realtime::{set_thread_nice, Realtime, RealtimeError, Setting};
pub use server::{serve, InstanceReport, InstanceSpec, Limits, ServeConfig, Server};
pub use stats::{Histogram, Stats};

/// The TR400 of the source tree, for the unit tests.
#[cfg(test)]
fn tr400() -> ikd_profile::Robot {
    let profile = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/tr400/profile.toml"
    );
    ikd_profile::Robot::from_profile(std::path::Path::new(profile)).unwrap()
}
