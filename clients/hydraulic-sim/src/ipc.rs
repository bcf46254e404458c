//! The ikd service as a [`StepSource`]: each step is one request to a served instance over
//! iceoryx2 shared memory. The only module that knows the wire; the conversions are the ones
//! the server uses (`ikd-codec`), so a served step equals an in-process one.

use crate::source::{SourceError, StepCall, StepOutcome, StepSource};
use ikd_client::wire::codes::status;
use ikd_client::{step_request, Client, ClientError, ClientOptions};
use ikd_codec::{encode_overrides, report_from_response};
use ikd_profile::Robot;

/// A connected client of one served instance.
pub struct Ipc {
    client: Client,
}

impl Ipc {
    /// Connects to `instance` and checks that it serves `robot` with the same task: steps
    /// for another arm would fly the simulated one into nonsense.
    pub fn connect(
        instance: &str,
        options: ClientOptions,
        robot: &Robot,
    ) -> Result<Self, SourceError> {
        let fail = |e: ClientError| SourceError(format!("instance '{instance}': {e}"));
        let client = Client::connect(instance, options).map_err(fail)?;
        let served = client.describe().map_err(fail)?;
        let task: Vec<String> = robot
            .solver()
            .task()
            .components()
            .iter()
            .map(|c| c.to_string())
            .collect();
        if served.profile != robot.name() || served.task != task {
            return Err(SourceError(format!(
                "instance '{instance}' serves '{}' with task [{}]; the scenario flies '{}' with task [{}]",
                served.profile,
                served.task.join(", "),
                robot.name(),
                task.join(", ")
            )));
        }
        Ok(Self { client })
    }
}

impl StepSource for Ipc {
    fn step(&mut self, call: &StepCall<'_>) -> Result<StepOutcome, SourceError> {
        let mut request = step_request(call.q, call.dx).map_err(|e| SourceError(e.to_string()))?;
        request.dt = call.dt;
        encode_overrides(call.overrides, &mut request);
        match self.client.step(&request) {
            Ok(response) => Ok(StepOutcome::Solved(report_from_response(&response))),
            Err(ClientError::Rejected {
                status: code,
                detail,
            }) => Ok(StepOutcome::Refused(format!(
                "{}: {detail}",
                status::name(code)
            ))),
            Err(e) => Err(SourceError(e.to_string())),
        }
    }
}
