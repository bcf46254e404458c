//! The bridge's relay threads: each takes the queries of one kind (steps, or pose solves) for
//! every instance of the cell, forwards them to the local server through a client per
//! instance, and replies with the server's answer.

use crate::{describe, BridgeConfig, BridgeError};
use ikd_client::{Client, ClientError};
use ikd_wire::codes::status;
use ikd_wire::{
    payload_bytes, payload_from_bytes, PoseRequest, PoseResponse, RemoteKeys, StepRequest,
    StepResponse, DETAIL_LEN, PROTOCOL_VERSION, REMOTE_ROOT,
};
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;
use zenoh::handlers::FifoChannelHandler;
use zenoh::query::{Query, Queryable};
use zenoh::{Session, Wait};

/// How often a relay thread looks at the stop flag while no query comes.
const STOP_POLL: Duration = Duration::from_millis(100);

/// The bridge's main thread: reads the descriptions, declares everything, relays steps here
/// and pose solves on a second thread, until `stop`.
pub(crate) fn run(
    session: &Session,
    config: &BridgeConfig,
    stop: &AtomicBool,
) -> Result<(), BridgeError> {
    let descriptions = describe::read_local(config, stop)?;
    let _describers = describe::declare(session, &config.cell, &descriptions)?;
    let steps = declare_relay(session, &config.cell, "step")?;
    let poses = declare_relay(session, &config.cell, "ik")?;
    let _tokens = config
        .instances
        .iter()
        .map(|instance| {
            let keys = RemoteKeys::of(&config.cell, instance)?;
            session
                .liveliness()
                .declare_token(keys.liveliness)
                .wait()
                .map_err(|e| BridgeError::zenoh("declaring a liveliness token", e))
        })
        .collect::<Result<Vec<_>, _>>()?;
    tracing::info!(
        cell = %config.cell,
        instances = config.instances.len(),
        "serving remotely as {REMOTE_ROOT}/{}/<instance>/{{step,ik,describe}}",
        config.cell
    );
    std::thread::scope(|scope| {
        let pose_thread = std::thread::Builder::new()
            .name("ikd-bridge-ik".into())
            .spawn_scoped(scope, || Relay::<Poses>::new(config).serve(&poses, stop))
            .map_err(|e| BridgeError::zenoh("starting the pose relay thread", e))?;
        Relay::<Steps>::new(config).serve(&steps, stop);
        let _ = pose_thread.join();
        Ok(())
    })
}

fn declare_relay(
    session: &Session,
    cell: &str,
    kind: &str,
) -> Result<Queryable<FifoChannelHandler<Query>>, BridgeError> {
    session
        .declare_queryable(format!("{REMOTE_ROOT}/{cell}/*/{kind}"))
        .wait()
        .map_err(|e| BridgeError::zenoh("declaring a queryable", e))
}

/// One kind of relayed exchange.
trait Exchange {
    type Request: ikd_wire::Pod;
    type Response: ikd_wire::Pod;
    const WHAT: &'static str;
    fn version(req: &Self::Request) -> u32;
    fn seq(req: &Self::Request) -> u64;
    /// The local server's answer, whatever its status.
    fn forward(client: &mut Client, req: &Self::Request) -> Result<Self::Response, ClientError>;
    /// An answer with `status` and nothing but the request's seq and `detail`.
    fn refusal(seq: u64, status: u32, detail: &str) -> Self::Response;
    /// The remote request's seq put back (the local client numbers its own requests).
    fn set_seq(resp: &mut Self::Response, seq: u64);
}

struct Steps;
struct Poses;

impl Exchange for Steps {
    type Request = StepRequest;
    type Response = StepResponse;
    const WHAT: &'static str = "StepRequest";
    fn version(req: &StepRequest) -> u32 {
        req.version
    }
    fn seq(req: &StepRequest) -> u64 {
        req.seq
    }
    fn forward(client: &mut Client, req: &StepRequest) -> Result<StepResponse, ClientError> {
        client.relay_step(req)
    }
    fn refusal(seq: u64, code: u32, detail: &str) -> StepResponse {
        let mut resp = StepResponse::zeroed();
        (resp.version, resp.status, resp.seq) = (PROTOCOL_VERSION, code, seq);
        write_detail(&mut resp.detail, detail);
        resp
    }
    fn set_seq(resp: &mut StepResponse, seq: u64) {
        resp.seq = seq;
    }
}

impl Exchange for Poses {
    type Request = PoseRequest;
    type Response = PoseResponse;
    const WHAT: &'static str = "PoseRequest";
    fn version(req: &PoseRequest) -> u32 {
        req.version
    }
    fn seq(req: &PoseRequest) -> u64 {
        req.seq
    }
    fn forward(client: &mut Client, req: &PoseRequest) -> Result<PoseResponse, ClientError> {
        client.relay_ik(req)
    }
    fn refusal(seq: u64, code: u32, detail: &str) -> PoseResponse {
        let mut resp = PoseResponse::zeroed();
        (resp.version, resp.status, resp.seq) = (PROTOCOL_VERSION, code, seq);
        write_detail(&mut resp.detail, detail);
        resp
    }
    fn set_seq(resp: &mut PoseResponse, seq: u64) {
        resp.seq = seq;
    }
}

/// `text` into a NUL-terminated detail field, cut at a character boundary if too long.
fn write_detail(field: &mut [u8; DETAIL_LEN], text: &str) {
    let mut end = text.len().min(DETAIL_LEN - 1);
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    field[..end].copy_from_slice(&text.as_bytes()[..end]);
}

/// The clients of one relay thread, one per instance, connected on first use.
struct Relay<'a, E> {
    config: &'a BridgeConfig,
    clients: HashMap<String, Client>,
    kind: std::marker::PhantomData<E>,
}

impl<'a, E: Exchange> Relay<'a, E> {
    fn new(config: &'a BridgeConfig) -> Self {
        Self {
            config,
            clients: HashMap::new(),
            kind: std::marker::PhantomData,
        }
    }

    fn serve(mut self, queries: &Queryable<FifoChannelHandler<Query>>, stop: &AtomicBool) {
        while !stop.load(Ordering::Relaxed) {
            match queries.recv_timeout(STOP_POLL) {
                Ok(Some(query)) => self.answer(&query),
                Ok(None) => {}
                Err(_) => return,
            }
        }
    }

    fn answer(&mut self, query: &Query) {
        let sent = match self.relayed(query) {
            Ok(response) => query
                .reply(query.key_expr().clone(), payload_bytes(&response))
                .wait(),
            Err(why) => {
                tracing::debug!(key = %query.key_expr(), "remote {} refused: {why}", E::WHAT);
                query.reply_err(why).wait()
            }
        };
        if let Err(e) = sent {
            tracing::debug!(key = %query.key_expr(), "reply not sent: {e}");
        }
    }

    /// The answer to `query`, or why there is none (the text of an error reply).
    fn relayed(&mut self, query: &Query) -> Result<E::Response, String> {
        let instance = instance_of(query.key_expr().as_str())
            .filter(|name| self.config.instances.iter().any(|i| i == name))
            .ok_or_else(|| {
                format!(
                    "no instance of cell '{}' has the key '{}'",
                    self.config.cell,
                    query.key_expr()
                )
            })?;
        let bytes = query.payload().map(|p| p.to_bytes()).unwrap_or_default();
        let req: E::Request = payload_from_bytes(&bytes).ok_or_else(|| {
            format!(
                "a {} of protocol version {PROTOCOL_VERSION} has {} bytes, this query {}",
                E::WHAT,
                std::mem::size_of::<E::Request>(),
                bytes.len()
            )
        })?;
        if E::version(&req) != PROTOCOL_VERSION {
            return Ok(E::refusal(
                E::seq(&req),
                status::BAD_VERSION,
                &format!(
                    "protocol version {} requested; this server speaks {PROTOCOL_VERSION}",
                    E::version(&req)
                ),
            ));
        }
        let client = match self.clients.entry(instance.to_string()) {
            std::collections::hash_map::Entry::Occupied(slot) => slot.into_mut(),
            std::collections::hash_map::Entry::Vacant(slot) => slot.insert(
                Client::connect(instance, self.config.local.clone())
                    .map_err(|e| format!("the local server: {e}"))?,
            ),
        };
        let mut response =
            E::forward(client, &req).map_err(|e| format!("the local server: {e}"))?;
        E::set_seq(&mut response, E::seq(&req));
        Ok(response)
    }
}

/// The instance segment of a key `ikd/<cell>/<instance>/<kind>`.
fn instance_of(key: &str) -> Option<&str> {
    key.split('/').nth(2)
}
