//! C ABI of the ikd client: `libikd_client.so` / `libikd_client.a` with the header
//! `include/ikd_client.h` (generated from this crate by cbindgen, committed, and checked
//! against a fresh generation by `clients/c/check-header.sh`). It wraps the Rust client
//! (`clients/rust`) one to one; the API, its error codes and the thread-safety of each function
//! are documented in `clients/c/README.md`.
//!
//! The step, pose and discovery payloads are the wire's own `#[repr(C)]` structs
//! (`ikd_step_request` is `ikd_wire::StepRequest`, and so on): a step copies the caller's
//! request onto the request board and the reply board's response into the caller's struct,
//! nothing more, and allocates nothing.
//!
//! Every function catches panics (a panic must not unwind into C) and checks its pointers, so
//! no input crashes the caller: each failure is an [`ikd_error`] code with a message.

#![allow(non_camel_case_types)]
// Debian's cbindgen 0.24, which generates the header, cannot parse C string literals
// (`c"…"`): NUL-terminated strings are written as "…\0" instead.
#![allow(clippy::manual_c_str_literals)]

mod codes;
mod error;
mod ffi;
mod message;
#[cfg(test)]
mod tests;

pub use codes::*;
pub use error::ikd_error;
pub use ffi::*;
pub use message::IKD_MESSAGE_CAPACITY;
