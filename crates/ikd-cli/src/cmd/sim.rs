//! `ikd sim`: flies a scenario with the hydraulic servo simulator and writes its CSVs,
//! summaries, plots and `report.md`. The steps come from a served instance (this is the client
//! process `ikd demo` starts) or, with `--in-process`, from the solver in this process, which
//! stays available for debugging a scenario without a service.
use super::call::ConnectArgs;
use crate::Global;
use anyhow::Context;
use ikd_hydraulic_sim::{
    limits_text_table, paper_text_table, run_scenario, text_table, InProcess, Ipc, Scenario,
    StepSource, Summary,
};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

/// The scenario `ikd sim` and `ikd demo` fly unless told otherwise: the paper's experiment.
pub const DEFAULT_SCENARIO: &str = "tr400-paper";

#[derive(clap::Args)]
pub struct Args {
    /// A built-in scenario (tr400-paper, irb2000-singularities, panda-teleop) or a scenario TOML
    /// file.
    #[arg(long, default_value = DEFAULT_SCENARIO)]
    scenario: String,
    /// Folder for the outputs (one sub-folder per case, the figures and report.md).
    #[arg(long, value_name = "DIR", default_value = "out/sim")]
    out: PathBuf,
    /// The served instance that computes the steps (see `ikd serve`).
    #[arg(
        long,
        required_unless_present = "in_process",
        conflicts_with = "in_process"
    )]
    instance: Option<String>,
    /// Compute the steps with the solver in this process instead of a service.
    #[arg(long)]
    in_process: bool,
    /// No progress indicator on stderr.
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    connect: ConnectArgs,
}

/// Loads the scenario `name_or_path` names, its robot from the robots folder.
pub fn load_scenario(name_or_path: &str, global: &Global) -> anyhow::Result<Scenario> {
    let scenarios = crate::bundled::scenarios_dir()
        .context("writing the built-in scenarios to the cache folder")?;
    let path = Scenario::locate(name_or_path, &scenarios)?;
    Ok(Scenario::load(&path, &global.robots_dir())?)
}

/// Progress on stderr: one line rewritten in place on a terminal, a line per finished case
/// otherwise (a log or a parent process reading it).
struct Progress<'a> {
    scenario: &'a Scenario,
    terminal: bool,
    last: Option<(usize, u32)>,
}

impl Progress<'_> {
    fn update(&mut self, case: usize, fraction: f64) {
        let percent = (fraction * 100.0).round() as u32;
        if self.last == Some((case, percent)) {
            return;
        }
        self.last = Some((case, percent));
        let n = self.scenario.cases.len();
        let name = &self.scenario.cases[case].name;
        let mut err = std::io::stderr().lock();
        if self.terminal {
            let bar = (percent / 5) as usize;
            let _ = write!(
                err,
                "\r{}: case {}/{n} {name:<14} [{}{}] {percent:>3}%",
                self.scenario.name,
                case + 1,
                "#".repeat(bar),
                " ".repeat(20 - bar)
            );
            if case + 1 == n && percent == 100 {
                let _ = writeln!(err);
            }
        } else if percent == 100 {
            let _ = writeln!(
                err,
                "{}: case {}/{n} {name} done",
                self.scenario.name,
                case + 1
            );
        }
    }
}

/// Prints what a run produced: the case table, the published figures beside the run's (when
/// the scenario has them) and where the files are, or one JSON object.
pub fn print_results(
    scenario: &Scenario,
    summaries: &[Summary],
    out: &Path,
    report: &Path,
    global: &Global,
) -> std::io::Result<()> {
    if global.json {
        let value = serde_json::json!({
            "scenario": scenario.name,
            "out": out,
            "report": report,
            "cases": summaries,
        });
        outln!("{value}")?;
        return Ok(());
    }
    out!("{}", text_table(scenario, summaries))?;
    let paper = paper_text_table(summaries);
    if !paper.is_empty() {
        out!("\npaper vs ikd\n{paper}")?;
    }
    let limits = limits_text_table(scenario, summaries);
    if !limits.is_empty() {
        out!("\njoint limits\n{limits}")?;
    }
    outln!("\nreport   {}", report.display())?;
    outln!(
        "figures  {}/fig*.svg, {}/<case>/*.svg",
        out.display(),
        out.display()
    )?;
    outln!(
        "data     {}/<case>/timeseries.csv, summary.json",
        out.display()
    )?;
    Ok(())
}

pub fn run(args: Args, global: &Global) -> anyhow::Result<()> {
    let scenario = load_scenario(&args.scenario, global)?;
    let (mut source, label): (Box<dyn StepSource>, String) = match &args.instance {
        Some(instance) => {
            let ipc = Ipc::connect(instance, args.connect.options()?, &scenario.robot)?;
            (
                Box::new(ipc),
                format!("the ikd service (instance `{instance}`)"),
            )
        }
        None => (
            Box::new(InProcess::new(&scenario.robot)),
            "the solver in-process".into(),
        ),
    };
    let mut progress = Progress {
        scenario: &scenario,
        terminal: std::io::stderr().is_terminal(),
        last: None,
    };
    let (runs, report) = run_scenario(
        &scenario,
        source.as_mut(),
        &label,
        &args.out,
        &mut |case, f| {
            if !args.quiet {
                progress.update(case, f);
            }
        },
    )
    .with_context(|| format!("scenario {}", scenario.name))?;
    let summaries: Vec<Summary> = runs.into_iter().map(|r| r.summary).collect();
    print_results(&scenario, &summaries, &args.out, &report, global)?;
    Ok(())
}
