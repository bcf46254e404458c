//! The `describe` queryables: each instance's description, read once from the local server's
//! discovery and answered from memory (on Zenoh's threads: an answer is a copy of bytes).

use crate::{BridgeConfig, BridgeError};
use ikd_wire::{payload_bytes, RemoteDescription, RemoteKeys, PROTOCOL_VERSION};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use zenoh::query::Queryable;
use zenoh::{Session, Wait};

/// The descriptions of `config.instances`, in that order, asked of the local server until it
/// lists them all (it may start serving after the bridge), for at most `config.startup`.
pub(crate) fn read_local(
    config: &BridgeConfig,
    stop: &AtomicBool,
) -> Result<Vec<RemoteDescription>, BridgeError> {
    let deadline = Instant::now() + config.startup;
    loop {
        let listed = ikd_client::list_instances(&config.local);
        let missing: Vec<String> = match &listed {
            Ok(listed) => config
                .instances
                .iter()
                .filter(|name| !listed.iter().any(|d| &d.name == *name))
                .cloned()
                .collect(),
            Err(_) => config.instances.clone(),
        };
        if let (Ok(listed), true) = (&listed, missing.is_empty()) {
            return Ok(config
                .instances
                .iter()
                .map(|name| {
                    let served = listed.iter().find(|d| &d.name == name).expect("checked");
                    RemoteDescription {
                        version: PROTOCOL_VERSION,
                        server_pid: served.server_pid,
                        info: served.info,
                    }
                })
                .collect());
        }
        if stop.load(Ordering::Relaxed) || Instant::now() >= deadline {
            return Err(match listed {
                Err(e) => BridgeError::Local(e),
                Ok(_) => BridgeError::NotServed {
                    missing,
                    after: config.startup,
                },
            });
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// One callback queryable per instance, answering its description.
pub(crate) fn declare(
    session: &Session,
    cell: &str,
    descriptions: &[RemoteDescription],
) -> Result<Vec<Queryable<()>>, BridgeError> {
    descriptions
        .iter()
        .map(|description| {
            let keys = RemoteKeys::of(cell, &description.info.name_str())?;
            let bytes = payload_bytes(description).to_vec();
            session
                .declare_queryable(keys.describe)
                .callback(move |query| {
                    let key = query.key_expr().clone();
                    if let Err(e) = query.reply(key, bytes.as_slice()).wait() {
                        tracing::debug!("describe reply not sent: {e}");
                    }
                })
                .wait()
                .map_err(|e| BridgeError::zenoh("declaring a queryable", e))
        })
        .collect()
}
