//! `ikd`: the command-line front end. Thin: every subcommand parses its arguments, calls the
//! libraries and prints (human-readable by default, one JSON object with `--json`).

/// `print!` that returns the write's error instead of panicking: stdout may be a pipe its
/// reader has closed (`ikd describe tr400 | head -1`), which ends the program quietly in
/// [`main`].
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout().lock(), $($arg)*)
    }};
}

/// `println!` that returns the write's error instead of panicking (see [`out!`]).
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)
    }};
}

mod bundled;
mod cmd;
mod output;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "ikd",
    version,
    about = "Singularity-robust inverse kinematics (weighted DLS) for robot arms"
)]
struct Cli {
    #[command(flatten)]
    global: Global,
    #[command(subcommand)]
    command: Command,
}

/// Options every subcommand understands.
#[derive(clap::Args, Clone, Debug)]
pub struct Global {
    /// Folder of robot profiles (default: $IKD_ROBOTS, else ./robots if it holds profiles,
    /// else the profiles built into ikd).
    #[arg(long, global = true, value_name = "DIR")]
    pub robots: Option<PathBuf>,
    /// Print one JSON object instead of text.
    #[arg(long, global = true)]
    pub json: bool,
}

impl Global {
    pub fn robots_dir(&self) -> PathBuf {
        if let Some(dir) = &self.robots {
            return dir.clone();
        }
        if let Some(dir) = std::env::var_os("IKD_ROBOTS") {
            return dir.into();
        }
        let local = PathBuf::from("robots");
        if ikd_profile::discover(&local).is_ok_and(|names| !names.is_empty()) {
            return local;
        }
        bundled::robots_dir().unwrap_or_else(|e| {
            eprintln!(
                "ikd: warning: cannot write the built-in robot profiles to the cache folder: {e}"
            );
            local
        })
    }
}

#[derive(Subcommand)]
enum Command {
    /// List the robot profiles.
    Robots(cmd::robots::Args),
    /// Show a robot's chain, joints, limits, task and singular-region policy.
    Describe(cmd::describe::Args),
    /// Forward kinematics: the tip pose at q.
    Fk(cmd::fk::Args),
    /// The 6×n geometric Jacobian at q (and the tip pose).
    Jacobian(cmd::fk::JacobianArgs),
    /// Pose IK: joint positions within limits that bring the tip to a target pose.
    ///
    /// Iterates the robot's weighted DLS step on the pose error (the task's components only,
    /// for a task of fewer than 6), restarting from stored joint positions whose tips are near
    /// the target, then from random ones, until the time budget is spent. The stored positions
    /// are drawn by a fixed generator and the random sequence is seeded from the request, so
    /// the same request gives the same answer; only a search the budget cuts short depends on the
    /// machine's speed.
    Ik(cmd::ik::Args),
    /// Every chain of URDF files from each root to each leaf: loaded and checked, or refused
    /// with the reason.
    Chains(cmd::chains::Args),
    /// One weighted DLS step in-process.
    Solve(cmd::solve::Args),
    /// Serve weighted DLS steps over iceoryx2 shared memory.
    Serve(cmd::serve::Args),
    /// One step through a running `ikd serve`.
    Call(cmd::call::Args),
    /// Round-trip time to a served instance.
    Ping(cmd::ping::Args),
    /// The served instances, on this machine or (`--zenoh`) on every reachable one.
    Instances(cmd::instances::Args),
    /// The main job: start the service, fly a scenario with the hydraulic servo simulator,
    /// write CSVs, summaries, plots and a report.
    Demo(cmd::demo::Args),
    /// Run the hydraulic servo simulator against a running service (the demo's client process).
    Sim(cmd::sim::Args),
    /// The benchmark suite: in-process stages against a peer, IPC round trips, many robots,
    /// pose IK against a peer.
    Bench(cmd::bench::Args),
}

/// Parses the command line; a usage error becomes one line on stderr (help and version
/// requests print as clap formats them).
fn parse() -> Result<Cli, ExitCode> {
    use clap::error::ErrorKind;
    Cli::try_parse().map_err(|e| match e.kind() {
        ErrorKind::DisplayHelp
        | ErrorKind::DisplayVersion
        | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => e.exit(),
        _ => {
            // clap's first paragraph is the message (it may list missing arguments on
            // lines of their own); the usage and hint paragraphs after it are dropped.
            let text = e.render().to_string();
            let message: Vec<&str> = text
                .lines()
                .take_while(|l| !l.trim().is_empty())
                .map(str::trim)
                .collect();
            eprintln!("ikd: {}", message.join(" ").trim_start_matches("error: "));
            ExitCode::from(2)
        }
    })
}

fn main() -> ExitCode {
    let cli = match parse() {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    let result = match cli.command {
        Command::Robots(a) => cmd::robots::run(a, &cli.global),
        Command::Describe(a) => cmd::describe::run(a, &cli.global),
        Command::Fk(a) => cmd::fk::run_fk(a, &cli.global),
        Command::Jacobian(a) => cmd::fk::run_jacobian(a, &cli.global),
        Command::Ik(a) => cmd::ik::run(a, &cli.global),
        Command::Chains(a) => cmd::chains::run(a, &cli.global),
        Command::Solve(a) => cmd::solve::run(a, &cli.global),
        Command::Serve(a) => cmd::serve::run(a, &cli.global),
        Command::Call(a) => cmd::call::run(a, &cli.global),
        Command::Ping(a) => cmd::ping::run(a, &cli.global),
        Command::Instances(a) => cmd::instances::run(a, &cli.global),
        Command::Demo(a) => cmd::demo::run(a, &cli.global),
        Command::Sim(a) => cmd::sim::run(a, &cli.global),
        Command::Bench(a) => cmd::bench::run(a, &cli.global),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // The reader of stdout has gone (`| head`): what it wanted it has, as for any tool
        // writing to a pipe; nothing to report.
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("ikd: {}", one_line(&e));
            ExitCode::FAILURE
        }
    }
}

fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// The error and its causes on one line, each said once: an error whose message already
/// includes its cause's (as thiserror's `{source}` does) does not repeat it.
fn one_line(e: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in e.chain().map(|c| c.to_string()) {
        if line.contains(&cause) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&cause);
    }
    // Causes may quote the input (names, values, a file's text): its line breaks become
    // spaces, and any other control byte is shown escaped rather than sent to the terminal.
    let mut shown = String::with_capacity(line.len());
    for c in line.chars() {
        match c {
            '\n' => shown.push(' '),
            c if c.is_control() => shown.extend(c.escape_default()),
            c => shown.push(c),
        }
    }
    shown
}
