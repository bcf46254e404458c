//! Rust client of the ikd service: steps a served robot instance over iceoryx2 shared memory,
//! solves poses on it, and lists the served instances. Only the wire crate and iceoryx2 are needed; the layout and
//! waiting rules are those of `docs/protocol.md`.
//!
//! ```no_run
//! let mut client = ikd_client::Client::connect("left", Default::default())?;
//! let q = [0.0, -0.1, 0.1, -0.1, 1.17];
//! let dx = [0.0, 0.0, 0.0, 0.0007, 0.0017];
//! let response = client.step(&ikd_client::step_request(&q, &dx)?)?;
//! println!("dq = {:?}", &response.dq[..5]);
//! # Ok::<(), ikd_client::ClientError>(())
//! ```

mod attach;
mod boards;
mod client;
mod connection;
mod discovery;
mod error;
mod local;
mod namespace;
mod options;
mod pose;
#[cfg(feature = "zenoh")]
mod remote;
mod reply_tag;

pub use attach::ATTACH_PATIENCE;
pub use client::{step_request, Client};
pub use discovery::{list_instances, InstanceDescription, JointRange};
pub use error::ClientError;
pub use ikd_wire as wire;
pub use namespace::{iceoryx_config, Namespace, ICEORYX_CONFIG_ENV};
pub use options::{ClientOptions, WaitStrategy};
pub use pose::{
    pose_request, DEFAULT_POSE_ITERATIONS, DEFAULT_POSE_RESTARTS, DEFAULT_POSE_TIMEOUT,
    DEFAULT_POSE_TOLERANCE,
};
#[cfg(feature = "zenoh")]
pub use remote::{list_remote_instances, RemoteInstance, RemoteOptions, ZENOH_CONFIG_ENV};
/// The Zenoh crate this client is built with (its `Config` fills [`RemoteOptions::zenoh`]).
#[cfg(feature = "zenoh")]
pub use zenoh;
