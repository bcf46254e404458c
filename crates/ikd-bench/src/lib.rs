//! The ikd benchmark suite (`ikd bench`): the in-process step by stage against peers (openrr's
//! `k`, Orocos KDL with the `kdl` feature) and a Cholesky floor, round trips over iceoryx2 from separate client processes, many robots served by
//! one server, and pose IK on random reachable targets against k's IK solver. Results go to
//! a JSON file, a markdown table and SVG plots; `docs/performance.md` explains every number.
//!
//! Speed is only ever measured here, never asserted: the tests check the shape and sanity of
//! the results, and the reader compares against the targets.

pub mod churn;
pub mod client_role;
pub mod cpp_client;
mod floor;
pub mod ik;
pub mod inproc;
mod interrupt;
pub mod ipc;
mod kdl;
pub mod machine;
pub mod multi;
mod peer;
mod placement;
mod plots;
mod process;
mod procfs;
pub mod python;
pub mod remote;
mod report;
pub mod results;
mod robots;
pub use robots::example_arguments;
mod served;
mod stages;
pub mod stats;
pub mod suite;
pub mod targets;
mod trajectory;

pub use trajectory::Scenario;

/// One progress line on stderr (stdout is reserved for `--json`).
pub(crate) fn progress(message: impl std::fmt::Display) {
    eprintln!("ikd bench: {message}");
}
