//! Reading the fixed-capacity, NUL-terminated UTF-8 fields (names, error details).

use std::borrow::Cow;

/// The bytes of `field` before its first NUL (all of it if none), as text; invalid UTF-8 is
/// replaced rather than refused, since the field comes from another process.
pub(crate) fn until_nul(field: &[u8]) -> Cow<'_, str> {
    let end = field.iter().position(|&b| b == 0).unwrap_or(field.len());
    String::from_utf8_lossy(&field[..end])
}
