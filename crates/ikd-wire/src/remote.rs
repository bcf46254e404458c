//! The key expressions of the remote endpoints, which `ikd serve --zenoh` declares on Zenoh
//! beside the local iceoryx2 services (`docs/remote.md`). A served instance is addressed as
//! `<cell>/<instance>`: the cell names the server's machine or robot cell (by default its
//! host name), so that two machines may serve instances of the same name.
//!
//! Payloads are the `#[repr(C)]` types of this crate as their bytes (little-endian, the
//! layout of `docs/protocol.md`), the version field checked as over iceoryx2.

use crate::names::{validate_segment, NameError};
use crate::InstanceInfo;
use bytemuck::{Pod, Zeroable};

/// The answer of a `describe` queryable: the instance as discovery lists it, and its server.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct RemoteDescription {
    /// The server's [`crate::PROTOCOL_VERSION`].
    pub version: u32,
    /// Process id of the server, on its own machine.
    pub server_pid: u32,
    pub info: InstanceInfo,
}

/// The bytes of a payload as they travel over Zenoh: its in-memory layout, which the `Pod`
/// derive proves free of padding (every byte is initialised, every bit pattern valid).
pub fn payload_bytes<T: Pod>(payload: &T) -> &[u8] {
    bytemuck::bytes_of(payload)
}

/// A payload read back from received bytes (any alignment); `None` unless there are exactly
/// as many bytes as the type has.
pub fn payload_from_bytes<T: Pod>(bytes: &[u8]) -> Option<T> {
    bytemuck::try_pod_read_unaligned(bytes).ok()
}

/// The first segment of every ikd key expression.
pub const REMOTE_ROOT: &str = "ikd";
/// The liveliness selector that matches every served instance of every cell.
pub const REMOTE_DISCOVERY_SELECTOR: &str = "ikd/*/*";

/// The Zenoh keys of one instance served remotely.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RemoteKeys {
    /// Liveliness token `ikd/<cell>/<instance>`, alive while the instance is served.
    pub liveliness: String,
    /// Queryable `ikd/<cell>/<instance>/step`: a [`crate::StepRequest`] in, a
    /// [`crate::StepResponse`] out.
    pub step: String,
    /// Queryable `ikd/<cell>/<instance>/ik`: a [`crate::PoseRequest`] in, a
    /// [`crate::PoseResponse`] out.
    pub pose: String,
    /// Queryable `ikd/<cell>/<instance>/describe`: no payload in, the instance's
    /// [`crate::InstanceInfo`] out.
    pub describe: String,
}

impl RemoteKeys {
    /// The keys of `instance` served by `cell` (both valid names: see [`check_cell_name`]).
    pub fn of(cell: &str, instance: &str) -> Result<Self, NameError> {
        check_cell_name(cell)?;
        validate_segment(instance, "instance")?;
        Ok(Self::under(format!("{REMOTE_ROOT}/{cell}/{instance}")))
    }

    /// The selector of every cell's keys of `instance` (`ikd/*/<instance>/…`), for a client
    /// that names an instance without its cell.
    pub fn any_cell(instance: &str) -> Result<Self, NameError> {
        validate_segment(instance, "instance")?;
        Ok(Self::under(format!("{REMOTE_ROOT}/*/{instance}")))
    }

    /// The keys below `base` (`ikd/<cell>/<instance>`), which is the liveliness key itself.
    fn under(base: String) -> Self {
        Self {
            step: format!("{base}/step"),
            pose: format!("{base}/ik"),
            describe: format!("{base}/describe"),
            liveliness: base,
        }
    }
}

/// A cell name has the rules of an instance name: 1 to 32 ASCII letters, digits, `_`, `-`
/// or `.`, so it is one key segment without Zenoh's wildcards (`*`, `$`) or separators.
pub fn check_cell_name(cell: &str) -> Result<(), NameError> {
    validate_segment(cell, "cell")
}

/// `(cell, instance)` of a liveliness key `ikd/<cell>/<instance>`; `None` for any other key.
pub fn parse_liveliness_key(key: &str) -> Option<(&str, &str)> {
    let rest = key.strip_prefix(REMOTE_ROOT)?.strip_prefix('/')?;
    let (cell, instance) = rest.split_once('/')?;
    (validate_segment(cell, "cell").is_ok() && validate_segment(instance, "instance").is_ok())
        .then_some((cell, instance))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_derive_from_cell_and_instance() {
        let keys = RemoteKeys::of("cell-a", "left").unwrap();
        assert_eq!(keys.liveliness, "ikd/cell-a/left");
        assert_eq!(keys.step, "ikd/cell-a/left/step");
        assert_eq!(keys.pose, "ikd/cell-a/left/ik");
        assert_eq!(keys.describe, "ikd/cell-a/left/describe");
        assert_eq!(
            RemoteKeys::any_cell("left").unwrap().step,
            "ikd/*/left/step"
        );
    }

    #[test]
    fn wildcards_and_separators_are_refused_in_names() {
        for bad in ["", "*", "**", "a/b", "$*", "a?b", "a#b", &"c".repeat(33)] {
            assert!(RemoteKeys::of(bad, "left").is_err(), "cell {bad:?}");
            assert!(RemoteKeys::of("cell", bad).is_err(), "instance {bad:?}");
        }
    }

    #[test]
    fn payloads_round_trip_through_their_bytes_and_refuse_other_lengths() {
        let mut request = crate::StepRequest::zeroed();
        request.version = crate::PROTOCOL_VERSION;
        request.q[3] = -1.25;
        let bytes = payload_bytes(&request);
        assert_eq!(bytes.len(), std::mem::size_of::<crate::StepRequest>());
        assert_eq!(
            payload_from_bytes::<crate::StepRequest>(bytes),
            Some(request)
        );
        // Unaligned input is read as well.
        let shifted = [&[0u8][..], bytes].concat();
        assert_eq!(payload_from_bytes(&shifted[1..]), Some(request));
        assert_eq!(payload_from_bytes::<crate::StepRequest>(&bytes[1..]), None);
        assert_eq!(payload_from_bytes::<crate::StepRequest>(&[]), None);
    }

    #[test]
    fn liveliness_keys_parse_back() {
        assert_eq!(
            parse_liveliness_key("ikd/cell-a/left"),
            Some(("cell-a", "left"))
        );
        for other in [
            "ikd/cell-a/left/step",
            "ikd/cell-a",
            "other/a/b",
            "ikd/*/left",
        ] {
            assert_eq!(parse_liveliness_key(other), None, "{other}");
        }
    }
}
