//! The ikd server: robot instances loaded from profiles, each served over iceoryx2 shared
//! memory (clients attach on `ikd/<instance>/attach`, then step on two blackboards of their
//! own), plus a discovery endpoint listing them. Wire layout and names: `ikd-wire` and
//! `docs/protocol.md`.
//!
//! The request → response computation ([`Instance::handle`]) is pure and allocation-free;
//! the loop around it ([`Server`]) owns all IPC. Logging setup is the caller's job: this
//! crate only emits `tracing` events.

mod attached;
mod cadence;
mod check;
pub mod convert;
mod endpoint;
mod error;
mod fixed_text;
mod housekeeping;
mod instance;
mod realtime;
mod server;
mod stats;
mod step_endpoint;
mod wakeup;

pub use check::Refusal;
pub use error::ServeError;
pub use instance::Instance;
pub use realtime::{Realtime, RealtimeError, Setting};
pub use server::{serve, InstanceReport, InstanceSpec, Limits, ServeConfig, Server};
pub use stats::{Histogram, Stats};
