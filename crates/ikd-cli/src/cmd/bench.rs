//! `ikd bench`: the benchmark suite (see `docs/performance.md`). The measuring is in the
//! `ikd-bench` library; this module maps flags to its options and prints the results. The
//! same subcommand is also the suite's client process (`--client-role`), so the suite needs
//! no binary but `ikd` itself.
use crate::Global;
use anyhow::{bail, Context};
use ikd_bench::suite::{self, Options, Sections};
use std::path::PathBuf;
use std::time::Duration;

#[derive(clap::Args)]
pub struct Args {
    /// CI-sized run: few configurations and short IPC runs (well under 30 s in release).
    #[arg(long)]
    quick: bool,
    /// Folder for the JSON, markdown and SVG results.
    #[arg(long, value_name = "DIR", default_value = "out/bench")]
    out: PathBuf,
    /// Robots to step in-process (profile names or URDF files; repeatable); default: tr400,
    /// irb2000, the 7-DOF test arm and, from the real-robot corpus, UR5 and Panda.
    #[arg(long, value_name = "ROBOT")]
    robot: Vec<String>,
    /// The base link of the chain of each --robot given as a URDF file.
    #[arg(long, value_name = "LINK")]
    base: Option<String>,
    /// The tip link of the chain of each --robot given as a URDF file.
    #[arg(long, value_name = "LINK")]
    tip: Option<String>,
    /// The robot the IPC and many-robot runs serve.
    #[arg(long, value_name = "ROBOT", default_value = "irb2000")]
    served_robot: String,
    /// Only these sections (comma-separated: inproc, ipc, multi, python, ik); default: all.
    #[arg(long = "only", value_name = "SECTION", value_delimiter = ',')]
    only: Vec<String>,
    /// The pose-IK section (with --only: in addition to those; alone: only it).
    #[arg(long)]
    ik: bool,
    /// The example-robot-data corpus folder for the IK section (default: $IKD_ROBOT_CORPUS,
    /// else what tests/corpus/example-robot-data.sh prints, which installs it).
    #[arg(long, value_name = "DIR")]
    corpus: Option<PathBuf>,
    /// Length (s) of each paced IPC run and each many-robot level (default: 10, quick 0.5).
    #[arg(long, value_name = "SECONDS")]
    duration: Option<f64>,
    /// Python interpreter with the `iceoryx2` package for the Python section (default:
    /// target/python-venv/bin/python, which clients/python/setup-venv.sh creates, if present).
    #[arg(long, value_name = "PATH")]
    python: Option<PathBuf>,
    /// Internal: run as one of the suite's client processes, with this job (JSON).
    #[arg(long, value_name = "JOB", hide = true)]
    client_role: Option<String>,
}

pub fn run(args: Args, global: &Global) -> anyhow::Result<()> {
    if let Some(job) = &args.client_role {
        return ikd_bench::client_role::main(job);
    }
    let duration = match args.duration {
        Some(s) if !(s.is_finite() && s > 0.0) => bail!("--duration must be > 0 seconds, not {s}"),
        other => other.map(Duration::from_secs_f64),
    };
    let robots_dir = global.robots_dir();
    let python = ikd_bench::python::interpreter(args.python.as_deref(), &robots_dir);
    let mut only = args.only;
    if args.ik {
        only.push("ik".into());
    }
    let corpus = args
        .corpus
        .or_else(|| std::env::var_os("IKD_ROBOT_CORPUS").map(PathBuf::from));
    let corpus_arms = args.robot.is_empty();
    let robots = if args.robot.is_empty() {
        suite::default_robots(&robots_dir)
    } else {
        args.robot
    };
    let options = Options {
        quick: args.quick,
        robots_dir,
        robots,
        chain: ikd_model::ChainSpec {
            base: args.base,
            tip: args.tip,
        },
        corpus_arms,
        served_robot: args.served_robot,
        out_dir: args.out,
        sections: Sections::parse(&only)?,
        exe: std::env::current_exe().context("locating the ikd executable")?,
        duration,
        python,
        corpus,
    };
    let results = suite::run(&options)?;
    if global.json {
        outln!("{}", results.to_json())?;
    } else {
        out!("{}", results.markdown())?;
    }
    Ok(())
}
