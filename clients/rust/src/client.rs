//! [`Client`]: steps one served instance, locally over iceoryx2 or (feature `zenoh`) remotely
//! over Zenoh, through the same calls.

use crate::discovery::InstanceDescription;
use crate::local::LocalClient;
#[cfg(feature = "zenoh")]
use crate::remote::{RemoteClient, RemoteOptions};
use crate::{ClientError, ClientOptions};
use ikd_wire::codes::status;
use ikd_wire::{
    PoseRequest, PoseResponse, StepRequest, StepResponse, MAX_JOINTS, MAX_TASK_ROWS,
    PROTOCOL_VERSION,
};

/// A step request for `q` and `dx` with every setting left at the instance's defaults.
pub fn step_request(q: &[f64], dx: &[f64]) -> Result<StepRequest, ClientError> {
    let too_large = |what, got, max| ClientError::TooLarge { what, got, max };
    if q.len() > MAX_JOINTS {
        return Err(too_large("q", q.len(), MAX_JOINTS));
    }
    if dx.len() > MAX_TASK_ROWS {
        return Err(too_large("dx", dx.len(), MAX_TASK_ROWS));
    }
    let mut req = StepRequest::zeroed();
    req.version = PROTOCOL_VERSION;
    req.n_joints = q.len() as u32;
    req.n_rows = dx.len() as u32;
    req.q[..q.len()].copy_from_slice(q);
    req.dx[..dx.len()].copy_from_slice(dx);
    Ok(req)
}

/// A connection to one served instance. [`Client::connect`] reaches it over iceoryx2 on this
/// machine (a step allocates nothing and takes microseconds); `Client::connect_remote`
/// (feature `zenoh`) reaches it on any machine through `ikd serve --zenoh`. Both survive
/// their server: after a timeout or a lost server the next call connects afresh.
pub struct Client {
    instance: String,
    transport: Transport,
}

enum Transport {
    Local(Box<LocalClient>),
    #[cfg(feature = "zenoh")]
    Remote(Box<RemoteClient>),
}

impl Client {
    /// Connects to `instance` on this machine (attaching to its server); fails at once if no
    /// server serves it, or if the server does not answer within its timeout or
    /// [`crate::ATTACH_PATIENCE`], whichever is longer.
    pub fn connect(instance: &str, options: ClientOptions) -> Result<Self, ClientError> {
        Ok(Self {
            instance: instance.to_string(),
            transport: Transport::Local(Box::new(LocalClient::connect(instance, options)?)),
        })
    }

    /// Connects over Zenoh to `instance`, named `CELL/INSTANCE` or just `INSTANCE` when one
    /// cell serves it; fails if no cell serves it within the timeout, or if several do.
    #[cfg(feature = "zenoh")]
    pub fn connect_remote(instance: &str, options: &RemoteOptions) -> Result<Self, ClientError> {
        let remote = RemoteClient::connect(instance, options)?;
        Ok(Self {
            instance: remote.address(),
            transport: Transport::Remote(Box::new(remote)),
        })
    }

    /// The instance's name (`CELL/INSTANCE` for a remote one).
    pub fn instance(&self) -> &str {
        &self.instance
    }

    /// One step. `req.seq`, `version`, `wake` and `reply_tag` are set by the client; the
    /// rest is sent as given. A refusal is `Err(Rejected)`; an `Ok` response has status OK.
    pub fn step(&mut self, req: &StepRequest) -> Result<StepResponse, ClientError> {
        let response = self.relay_step(req)?;
        if response.status != status::OK {
            return Err(refusal(response.status, &response.detail_str()));
        }
        Ok(response)
    }

    /// One step, answered whatever its status: for relays, which hand a refusal on as the
    /// server wrote it. [`Client::step`] is this plus the status check.
    pub fn relay_step(&mut self, req: &StepRequest) -> Result<StepResponse, ClientError> {
        match &mut self.transport {
            Transport::Local(local) => local.step(req),
            #[cfg(feature = "zenoh")]
            Transport::Remote(remote) => remote.step(req),
        }
    }

    /// Solves for joint positions that bring the tip to the pose `req` asks for (see
    /// [`crate::pose_request`]), on the server's pose workers. `seq`, `version`, `wake` and
    /// `reply_tag` are set by the client. An answer is `Ok` whether or not it converged (its
    /// `stop` and `converged` say); a refusal, or `busy` when the server's pose queue is full,
    /// is `Err(Rejected)`. The client waits its timeout beyond the request's time budget.
    pub fn ik(&mut self, req: &PoseRequest) -> Result<PoseResponse, ClientError> {
        let response = self.relay_ik(req)?;
        if response.status != status::OK {
            return Err(refusal(response.status, &response.detail_str()));
        }
        Ok(response)
    }

    /// One pose solve, answered whatever its status (see [`Client::relay_step`]).
    pub fn relay_ik(&mut self, req: &PoseRequest) -> Result<PoseResponse, ClientError> {
        match &mut self.transport {
            Transport::Local(local) => local.ik(req),
            #[cfg(feature = "zenoh")]
            Transport::Remote(remote) => remote.ik(req),
        }
    }

    /// The served description of this client's instance.
    pub fn describe(&self) -> Result<InstanceDescription, ClientError> {
        match &self.transport {
            Transport::Local(local) => local.describe(),
            #[cfg(feature = "zenoh")]
            Transport::Remote(remote) => remote.describe(),
        }
    }
}

fn refusal(status: u32, detail: &str) -> ClientError {
    ClientError::Rejected {
        status,
        detail: detail.to_string(),
    }
}
