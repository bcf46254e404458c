//! The Zenoh transport of [`crate::Client`]: an instance served by `ikd serve --zenoh` on any
//! machine the Zenoh network reaches. Requests and answers are the wire structs as bytes, on
//! the keys of [`ikd_wire::RemoteKeys`]; served instances announce themselves with liveliness
//! tokens `ikd/<cell>/<instance>` (`docs/remote.md`).

use crate::discovery::InstanceDescription;
use crate::ClientError;
use ikd_wire::{
    parse_liveliness_key, payload_bytes, payload_from_bytes, PoseRequest, PoseResponse,
    RemoteDescription, RemoteKeys, StepRequest, StepResponse, PROTOCOL_VERSION,
    REMOTE_DISCOVERY_SELECTOR,
};
use std::path::Path;
use std::time::{Duration, Instant};
use zenoh::query::{ConsolidationMode, Querier, QueryTarget};
use zenoh::{Session, Wait};

/// The environment variable naming a Zenoh configuration file when none is given.
pub const ZENOH_CONFIG_ENV: &str = "ZENOH_CONFIG";

/// Settings of a remote [`crate::Client`].
#[derive(Debug, Clone)]
pub struct RemoteOptions {
    /// Longest wait for an answer (a pose solve waits this beyond its time budget); a dead
    /// server is reported after it.
    pub timeout: Duration,
    /// The Zenoh session's configuration: mode, endpoints to connect to or listen on,
    /// scouting, TLS and access control.
    pub zenoh: zenoh::Config,
}

impl RemoteOptions {
    /// Options with the Zenoh configuration read from `file`, else from the file that
    /// `$ZENOH_CONFIG` names, else Zenoh's default (peer mode, multicast scouting).
    pub fn new(timeout: Duration, file: Option<&Path>) -> Result<Self, ClientError> {
        let env_file = std::env::var_os(ZENOH_CONFIG_ENV);
        let file = file.or(env_file.as_deref().map(Path::new));
        let zenoh = match file {
            Some(path) => zenoh::Config::from_file(path).map_err(|e| ClientError::Unusable {
                service: path.display().to_string(),
                why: format!("not a readable Zenoh configuration: {e}"),
            })?,
            None => zenoh::Config::default(),
        };
        Ok(Self { timeout, zenoh })
    }
}

/// One instance served over Zenoh.
#[derive(Debug, Clone, PartialEq)]
pub struct RemoteInstance {
    /// The cell (machine or robot cell) whose server serves it.
    pub cell: String,
    pub description: InstanceDescription,
}

impl RemoteInstance {
    /// `CELL/INSTANCE`, the address [`crate::Client::connect_remote`] takes.
    pub fn address(&self) -> String {
        format!("{}/{}", self.cell, self.description.name)
    }
}

/// Opens a Zenoh session (a failed open is a one-line error, not Zenoh's panic).
pub(crate) fn open_session(config: &zenoh::Config) -> Result<Session, ClientError> {
    zenoh::open(config.clone())
        .wait()
        .map_err(|e| ClientError::ipc("opening the Zenoh session", e))
}

/// Every instance served over the Zenoh network within `options.timeout`, by cell and name.
pub fn list_remote_instances(options: &RemoteOptions) -> Result<Vec<RemoteInstance>, ClientError> {
    let session = open_session(&options.zenoh)?;
    let deadline = Instant::now() + options.timeout;
    let mut found = Vec::new();
    for (cell, instance) in live_instances(&session, REMOTE_DISCOVERY_SELECTOR, deadline)? {
        let keys =
            RemoteKeys::of(&cell, &instance).map_err(|e| ClientError::Protocol(e.to_string()))?;
        let left = deadline.saturating_duration_since(Instant::now());
        // An instance whose server vanished between the two queries is left out.
        if let Ok(description) = describe(&session, &keys, left.max(Duration::from_millis(1))) {
            found.push(RemoteInstance { cell, description });
        }
    }
    found.sort_by(|a, b| (&a.cell, &a.description.name).cmp(&(&b.cell, &b.description.name)));
    Ok(found)
}

/// The `(cell, instance)` pairs whose liveliness tokens match `selector`. Tokens of peers
/// that have just connected arrive a little later, so an empty answer is asked again until
/// `deadline`.
fn live_instances(
    session: &Session,
    selector: &str,
    deadline: Instant,
) -> Result<Vec<(String, String)>, ClientError> {
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        let replies = session
            .liveliness()
            .get(selector)
            .timeout(left.clamp(Duration::from_millis(1), Duration::from_millis(100)))
            .wait()
            .map_err(|e| ClientError::ipc("querying liveliness", e))?;
        let mut found: Vec<(String, String)> = replies
            .iter()
            .filter_map(|reply| {
                let sample = reply.into_result().ok()?;
                let (cell, instance) = parse_liveliness_key(sample.key_expr().as_str())?;
                Some((cell.to_string(), instance.to_string()))
            })
            .collect();
        found.sort();
        found.dedup();
        if !found.is_empty() || Instant::now() >= deadline {
            return Ok(found);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The description `keys`' server gives of its instance.
fn describe(
    session: &Session,
    keys: &RemoteKeys,
    timeout: Duration,
) -> Result<InstanceDescription, ClientError> {
    let replies = session
        .get(&keys.describe)
        .target(QueryTarget::BestMatching)
        .timeout(timeout)
        .wait()
        .map_err(|e| ClientError::ipc("querying the description", e))?;
    let bytes = first_answer(&keys.describe, &replies, Instant::now(), timeout)?;
    let answer: RemoteDescription = decode(&keys.describe, &bytes)?;
    if answer.version != PROTOCOL_VERSION {
        return Err(version_mismatch(answer.version));
    }
    Ok(InstanceDescription::from_wire(
        &answer.info,
        answer.server_pid,
    ))
}

/// A connection to one remote instance: queriers declared once on its step and pose keys.
pub(crate) struct RemoteClient {
    cell: String,
    instance: String,
    session: Session,
    keys: RemoteKeys,
    step: Querier<'static>,
    pose: Querier<'static>,
    timeout: Duration,
    seq: u64,
    pose_seq: u64,
}

impl RemoteClient {
    /// Connects to `CELL/INSTANCE`, or to `INSTANCE` on the one cell that serves it.
    pub fn connect(address: &str, options: &RemoteOptions) -> Result<Self, ClientError> {
        let bad_name = |e: ikd_wire::NameError| ClientError::NoServer {
            service: address.to_string(),
            why: e.to_string(),
        };
        let session = open_session(&options.zenoh)?;
        let deadline = Instant::now() + options.timeout;
        let (cell, instance) = match address.split_once('/') {
            Some((cell, instance)) => {
                let keys = RemoteKeys::of(cell, instance).map_err(bad_name)?;
                if live_instances(&session, &keys.liveliness, deadline)?.is_empty() {
                    return Err(not_served(address, options.timeout));
                }
                (cell.to_string(), instance.to_string())
            }
            None => {
                let keys = RemoteKeys::any_cell(address).map_err(bad_name)?;
                let mut live = live_instances(&session, &keys.liveliness, deadline)?;
                match live.len() {
                    0 => return Err(not_served(address, options.timeout)),
                    1 => live.remove(0),
                    _ => {
                        let cells: Vec<String> = live.into_iter().map(|(c, _)| c).collect();
                        return Err(ClientError::Unusable {
                            service: address.to_string(),
                            why: format!(
                                "served by the cells {}: name one as CELL/{address}",
                                cells.join(", ")
                            ),
                        });
                    }
                }
            }
        };
        let keys = RemoteKeys::of(&cell, &instance).map_err(bad_name)?;
        let querier = |key: &str, timeout| {
            session
                .declare_querier(key.to_string())
                .target(QueryTarget::BestMatching)
                .consolidation(ConsolidationMode::None)
                .timeout(timeout)
                .wait()
                .map_err(|e| ClientError::ipc("declaring a Zenoh querier", e))
        };
        let step = querier(&keys.step, options.timeout)?;
        // A pose solve's budget is at most the server's longest (60 s): the querier allows it,
        // and each solve waits only its own budget plus the timeout.
        let pose = querier(&keys.pose, options.timeout + Duration::from_secs(60))?;
        Ok(Self {
            cell,
            instance,
            session,
            keys,
            step,
            pose,
            timeout: options.timeout,
            seq: 0,
            pose_seq: 0,
        })
    }

    /// `CELL/INSTANCE`.
    pub fn address(&self) -> String {
        format!("{}/{}", self.cell, self.instance)
    }

    /// One step; the server's answer whatever its status.
    pub fn step(&mut self, req: &StepRequest) -> Result<StepResponse, ClientError> {
        self.seq += 1;
        let mut req = *req;
        req.version = PROTOCOL_VERSION;
        req.seq = self.seq;
        req.reply_tag = 0;
        req.wake = ikd_wire::codes::wake::NONE;
        let response: StepResponse = ask(&self.step, &self.keys.step, &req, self.timeout)?;
        check_echo(response.version, response.seq, self.seq)?;
        Ok(response)
    }

    /// One pose solve; the server's answer whatever its status. Waits the request's time
    /// budget plus the timeout.
    pub fn ik(&mut self, req: &PoseRequest) -> Result<PoseResponse, ClientError> {
        self.pose_seq += 1;
        let mut req = *req;
        req.version = PROTOCOL_VERSION;
        req.seq = self.pose_seq;
        req.reply_tag = 0;
        req.wake = ikd_wire::codes::wake::NONE;
        let budget = Duration::try_from_secs_f64(req.timeout_ms / 1e3).unwrap_or(Duration::ZERO);
        let timeout = self.timeout + budget;
        let response: PoseResponse = ask(&self.pose, &self.keys.pose, &req, timeout)?;
        check_echo(response.version, response.seq, self.pose_seq)?;
        Ok(response)
    }

    pub fn describe(&self) -> Result<InstanceDescription, ClientError> {
        describe(&self.session, &self.keys, self.timeout)
    }
}

/// Sends `request` through `querier` (on `key`) and reads its first answer as a `T`.
fn ask<T: ikd_wire::Pod>(
    querier: &Querier<'static>,
    key: &str,
    request: &impl ikd_wire::Pod,
    timeout: Duration,
) -> Result<T, ClientError> {
    let start = Instant::now();
    let replies = querier
        .get()
        .payload(payload_bytes(request))
        .wait()
        .map_err(|e| ClientError::ipc("sending the query", e))?;
    decode(key, &first_answer(key, &replies, start, timeout)?)
}

/// The payload of the first answer to a query sent at `start`. No answer at all is a
/// `Timeout` once `timeout` has passed (the server died or is overloaded), `NoServer` before
/// (nothing serves the key any more); an error reply is the bridge's own failure.
fn first_answer(
    key: &str,
    replies: &zenoh::handlers::FifoChannelHandler<zenoh::query::Reply>,
    start: Instant,
    timeout: Duration,
) -> Result<Vec<u8>, ClientError> {
    let left = (start + timeout).saturating_duration_since(Instant::now());
    let timed_out = || ClientError::Timeout {
        service: key.to_string(),
        after: timeout,
    };
    let reply = match replies.recv_timeout(left) {
        Ok(Some(reply)) => reply,
        Ok(None) => return Err(timed_out()),
        // The query ended without an answer: at its timeout, or at once without a queryable.
        Err(_) if start.elapsed() >= timeout => return Err(timed_out()),
        Err(_) => {
            return Err(ClientError::NoServer {
                service: key.to_string(),
                why: "no remote server answers this key".into(),
            })
        }
    };
    match reply.result() {
        Ok(sample) => Ok(sample.payload().to_bytes().into_owned()),
        // Zenoh ends a query at its timeout with an error reply of its own.
        Err(_) if start.elapsed() >= timeout => Err(timed_out()),
        Err(error) => Err(ClientError::Ipc {
            what: "the remote call",
            error: String::from_utf8_lossy(&error.payload().to_bytes()).into_owned(),
        }),
    }
}

/// A payload read from an answer's bytes.
fn decode<T: ikd_wire::Pod>(key: &str, bytes: &[u8]) -> Result<T, ClientError> {
    payload_from_bytes(bytes).ok_or_else(|| {
        ClientError::Protocol(format!(
            "'{key}' answered {} bytes, not the {} of this protocol version's payload",
            bytes.len(),
            std::mem::size_of::<T>()
        ))
    })
}

fn check_echo(version: u32, seq: u64, sent: u64) -> Result<(), ClientError> {
    if version != PROTOCOL_VERSION {
        return Err(version_mismatch(version));
    }
    if seq != sent {
        return Err(ClientError::Protocol(format!(
            "sent request {sent}, got the answer to {seq}"
        )));
    }
    Ok(())
}

fn version_mismatch(got: u32) -> ClientError {
    ClientError::Protocol(format!(
        "this client speaks protocol version {PROTOCOL_VERSION}, the remote server {got}"
    ))
}

fn not_served(address: &str, after: Duration) -> ClientError {
    ClientError::NoServer {
        service: address.to_string(),
        why: format!("no Zenoh liveliness token of it within {after:?}"),
    }
}
