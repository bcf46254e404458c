//! The payloads of an instance's attach service (`ikd/<instance>/attach`): how a client asks
//! the server to serve the steps it will write on its request board (see [`crate::Boards`]).
//!
//! Steps themselves travel on the two blackboards a client creates, not on a request-response
//! service: a blackboard update and read allocate nothing in iceoryx2 0.10, where every
//! request-response exchange allocates twice on each side. Attaching is the one
//! request-response exchange of a connection; it happens once.

use crate::step::DETAIL_LEN;
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;
use std::borrow::Cow;

/// "Serve the steps on the boards of `reply_tag`."
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, Pod, Zeroable)]
#[type_name("ikd_attach_request_v4")]
pub struct AttachRequest {
    /// [`crate::PROTOCOL_VERSION`].
    pub version: u32,
    /// [`crate::codes::wake`]: how to tell the client that this attach was answered.
    pub wake: u32,
    /// Names the client's boards ([`crate::Boards::of`]) and its response-ready listener.
    pub reply_tag: u64,
}

/// The server's answer to an attach request.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("ikd_attach_response_v4")]
pub struct AttachResponse {
    /// The server's [`crate::PROTOCOL_VERSION`].
    pub version: u32,
    /// [`crate::codes::status`]: OK (the server now reads the request board), BAD_VERSION,
    /// TOO_MANY_CLIENTS or NO_BOARDS.
    pub status: u32,
    /// The request's `reply_tag`.
    pub reply_tag: u64,
    /// Why, when `status` is not OK (UTF-8, NUL-padded).
    pub detail: [u8; DETAIL_LEN],
}

impl AttachResponse {
    /// All fields zero.
    pub const fn zeroed() -> Self {
        Self {
            version: 0,
            status: 0,
            reply_tag: 0,
            detail: [0; DETAIL_LEN],
        }
    }

    /// `detail` as text.
    pub fn detail_str(&self) -> Cow<'_, str> {
        crate::text::until_nul(&self.detail)
    }
}

// iceoryx2 default-initialises payloads it loans, hence Default = zeroed.
impl Default for AttachResponse {
    fn default() -> Self {
        Self::zeroed()
    }
}
