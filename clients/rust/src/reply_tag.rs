//! Reply tags: what names a client's own services (its response-ready listener, and for a
//! step endpoint its boards). Its own module because the step client, the attach exchange and
//! discovery each take a fresh one.

use std::sync::atomic::{AtomicU32, Ordering};

/// A reply tag unique among live processes: the pid and a per-process counter.
pub(crate) fn new_reply_tag() -> u64 {
    static NEXT: AtomicU32 = AtomicU32::new(1);
    (u64::from(std::process::id()) << 32) | u64::from(NEXT.fetch_add(1, Ordering::Relaxed))
}
