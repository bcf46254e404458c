//! `ikd call`: one step through a running `ikd serve`, printed exactly like `ikd solve`.
use super::args::StepArgs;
use crate::{output, Global};
use anyhow::Context;
use ikd_client::{step_request, Client, ClientOptions, InstanceDescription, WaitStrategy};
use ikd_codec::{encode_overrides, report_from_response};
use std::path::PathBuf;
use std::time::Duration;

#[derive(clap::Args)]
pub struct Args {
    /// The served instance (see `ikd serve`).
    instance: String,
    #[command(flatten)]
    step: StepArgs,
    #[command(flatten)]
    connect: ConnectArgs,
}

#[derive(clap::ValueEnum, Clone, Copy)]
enum Wait {
    /// Poll: lowest latency, one core busy while waiting.
    Spin,
    /// Sleep until the server's wake-up.
    Event,
    /// Poll for --spin-us, then sleep.
    Hybrid,
}

/// What `--zenoh` says in a build without the feature.
#[cfg(not(feature = "zenoh"))]
pub const WITHOUT_ZENOH: &str =
    "--zenoh: this ikd was built without Zenoh (build it with `--features zenoh`)";

/// How a client reaches the service (shared by `call`, `ping` and `instances`).
#[derive(clap::Args)]
pub struct ConnectArgs {
    /// Longest wait (ms) for a response.
    #[arg(long, default_value_t = 1000)]
    timeout_ms: u64,
    /// How to wait for the response.
    #[arg(long, value_enum, default_value_t = Wait::Hybrid)]
    wait: Wait,
    /// Polling time (µs) of the hybrid strategy.
    #[arg(long, default_value_t = 20)]
    spin_us: u64,
    /// iceoryx2 config file of the server's namespace (default: $IKD_ICEORYX_CONFIG, else
    /// iceoryx2's own lookup).
    #[arg(long, value_name = "FILE")]
    iceoryx_config: Option<PathBuf>,
    /// Reach the instance over Zenoh, wherever `ikd serve --zenoh` serves it: INSTANCE is then
    /// CELL/INSTANCE, or INSTANCE alone when one cell serves it (docs/remote.md).
    #[arg(long)]
    zenoh: bool,
    /// Zenoh configuration file (default: $ZENOH_CONFIG, else Zenoh's default: peer mode with
    /// multicast scouting).
    #[arg(long, value_name = "FILE", requires = "zenoh")]
    zenoh_config: Option<PathBuf>,
}

impl ConnectArgs {
    /// A client of `instance`, local or (with `--zenoh`) remote.
    pub fn connect(&self, instance: &str) -> anyhow::Result<Client> {
        if !self.zenoh {
            return Ok(Client::connect(instance, self.options()?)?);
        }
        #[cfg(feature = "zenoh")]
        {
            let timeout = Duration::from_millis(self.timeout_ms);
            let options = ikd_client::RemoteOptions::new(timeout, self.zenoh_config.as_deref())?;
            Ok(Client::connect_remote(instance, &options)?)
        }
        #[cfg(not(feature = "zenoh"))]
        anyhow::bail!(WITHOUT_ZENOH)
    }

    /// Every served instance with the address that reaches it (`CELL/INSTANCE` remotely).
    pub fn list(&self) -> anyhow::Result<Vec<(String, InstanceDescription)>> {
        if !self.zenoh {
            let local = ikd_client::list_instances(&self.options()?)?;
            return Ok(local.into_iter().map(|d| (d.name.clone(), d)).collect());
        }
        #[cfg(feature = "zenoh")]
        {
            let timeout = Duration::from_millis(self.timeout_ms);
            let options = ikd_client::RemoteOptions::new(timeout, self.zenoh_config.as_deref())?;
            let remote = ikd_client::list_remote_instances(&options)?;
            Ok(remote
                .into_iter()
                .map(|r| (r.address(), r.description))
                .collect())
        }
        #[cfg(not(feature = "zenoh"))]
        anyhow::bail!(WITHOUT_ZENOH)
    }

    /// The options of a local client (`--zenoh` is refused: the command steps locally).
    pub fn options(&self) -> anyhow::Result<ClientOptions> {
        if self.zenoh {
            anyhow::bail!("--zenoh: this command reaches local instances only");
        }
        let wait = match self.wait {
            Wait::Spin => WaitStrategy::Spin,
            Wait::Event => WaitStrategy::Event,
            Wait::Hybrid => WaitStrategy::Hybrid {
                spin: Duration::from_micros(self.spin_us),
            },
        };
        Ok(ClientOptions {
            timeout: Duration::from_millis(self.timeout_ms),
            wait,
            iceoryx: ikd_client::iceoryx_config(self.iceoryx_config.as_deref())?,
        })
    }
}

pub fn run(args: Args, global: &Global) -> anyhow::Result<()> {
    let mut client = args.connect.connect(&args.instance)?;
    let served = client.describe()?;
    let mut request = step_request(&args.step.joints.q.0, &args.step.dx.0)?;
    request.dt = args.step.dt.unwrap_or(0.0);
    let joints = args.step.joints.q.0.len();
    encode_overrides(&args.step.overrides(&served.task, joints)?, &mut request);
    let response = client
        .step(&request)
        .with_context(|| format!("instance '{}'", args.instance))?;
    output::print_step(&report_from_response(&response), &served.task, global.json)?;
    Ok(())
}
