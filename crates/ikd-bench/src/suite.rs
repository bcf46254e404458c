//! The whole suite: which sections run, how big each is (full or `--quick`), and where the
//! results go.

use crate::machine::{self, Machine};
use crate::placement::Placement;
use crate::results::Results;
use crate::served::{self, Launcher};
use crate::{
    cpp_client, ik, inproc, ipc, multi, plots, progress, python, remote, report, robots, targets,
};
use anyhow::{bail, Context};
use ikd_model::ChainSpec;
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

/// Which parts of the suite run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sections {
    pub inproc: bool,
    pub ipc: bool,
    pub multi: bool,
    pub python: bool,
    pub ik: bool,
    pub remote: bool,
}

impl Sections {
    pub const NAMES: [&'static str; 6] = ["inproc", "ipc", "multi", "python", "ik", "remote"];

    /// From `--only` names; an empty list selects every section.
    pub fn parse(names: &[String]) -> anyhow::Result<Self> {
        if let Some(bad) = names.iter().find(|n| !Self::NAMES.contains(&n.as_str())) {
            bail!(
                "unknown section '{bad}' (one of {})",
                Self::NAMES.join(", ")
            );
        }
        let has = |n: &str| names.is_empty() || names.iter().any(|x| x == n);
        Ok(Self {
            inproc: has("inproc"),
            ipc: has("ipc"),
            multi: has("multi"),
            python: has("python"),
            ik: has("ik"),
            remote: has("remote"),
        })
    }
}

#[derive(Debug, Clone)]
pub struct Options {
    pub quick: bool,
    pub robots_dir: PathBuf,
    /// Robots for the in-process section (profile names or URDF paths).
    pub robots: Vec<String>,
    /// The chain ends of the robots given as URDF files (default: the URDF's root and its
    /// one leaf).
    pub chain: ChainSpec,
    /// Whether the in-process section also steps the corpus arms of
    /// [`ik::arms::STEP_ARMS`] (found as the IK section finds the corpus).
    pub corpus_arms: bool,
    /// The robot the IPC and many-robot sections serve.
    pub served_robot: String,
    pub out_dir: PathBuf,
    pub sections: Sections,
    /// The `ikd` executable, started as the server and the client processes.
    pub exe: PathBuf,
    /// Overrides the length of each paced IPC run and of each many-robot level.
    pub duration: Option<Duration>,
    /// The Python interpreter of the Python section (`None`: the section is skipped).
    pub python: Option<PathBuf>,
    /// The robot corpus of the IK section (`None`: found by its install script).
    pub corpus: Option<PathBuf>,
}

/// tr400 and irb2000 from the robots folder, and the 7-DOF test arm of the source tree next
/// to it.
pub fn default_robots(robots_dir: &Path) -> Vec<String> {
    let arm7 = robots_dir.join("../tests/urdf/arm7_continuous.urdf");
    vec!["tr400".into(), "irb2000".into(), arm7.display().to_string()]
}

/// Sizes of a full and of a quick run.
struct Plan {
    inproc: inproc::Options,
    ipc: ipc::Options,
    cpp: cpp_client::Options,
    multi: multi::Options,
    python: python::Options,
    ik: ik::Options,
    remote: remote::Options,
}

const LEVELS: [(usize, usize); 4] = [(1, 1), (4, 2), (16, 4), (64, 8)];
const RATE_HZ: f64 = 1_000.0;

impl Plan {
    fn new(quick: bool, duration: Option<Duration>) -> Self {
        let (steps, passes, rtts, paced, level, flat, start_in) = if quick {
            (1_000, 1, 3_000, 0.25, 0.25, 0.1, 0.15)
        } else {
            (20_000, 3, 100_000, 10.0, 10.0, 3.0, 2.0)
        };
        let secs = Duration::from_secs_f64;
        Self {
            inproc: inproc::Options { steps, passes },
            ipc: ipc::Options {
                steps: rtts,
                paced: duration.unwrap_or(secs(paced)),
                rate_hz: RATE_HZ,
                warmup_steps: rtts / 50,
                start_in: secs(start_in),
            },
            cpp: cpp_client::Options {
                steps: rtts,
                warmup_steps: rtts / 50,
                start_in: secs(start_in),
                // Alternating rounds even out the machine's moods; a quick run only checks
                // that both clients run.
                rounds: if quick { 1 } else { 3 },
            },
            multi: multi::Options {
                levels: LEVELS.to_vec(),
                rate_hz: RATE_HZ,
                duration: duration.unwrap_or(secs(level)),
                flat_out: duration.map_or(secs(flat), |d| d / 2),
                warmup_steps: 50,
                start_in: secs(start_in),
                extras_in_every_placement: !quick,
            },
            python: python::Options {
                steps: if quick { 2_000 } else { 10_000 },
                warmup_steps: if quick { 200 } else { 500 },
            },
            // TRAC-IK's count; a quick run's robots, one of each kind, 100 each.
            ik: ik::Options {
                targets: if quick { 100 } else { 10_000 },
                quick,
            },
            remote: remote::Options {
                steps: if quick { 300 } else { 10_000 },
                clients: if quick { vec![2] } else { vec![1, 2, 4] },
                duration: secs(if quick { 0.3 } else { 3.0 }),
                rate_hz: RATE_HZ,
            },
        }
    }
}

/// Runs the selected sections and writes the results into `options.out_dir`.
pub fn run(options: &Options) -> anyhow::Result<Results> {
    let machine = Machine::detect();
    progress(format!(
        "{} cores, {}, {} build{}",
        machine.cores,
        machine.cpu_model,
        machine.build,
        if options.quick { ", quick" } else { "" }
    ));
    let started_unix_s = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    // Before minutes of measuring: an unwritable output folder fails now.
    std::fs::create_dir_all(&options.out_dir)
        .with_context(|| format!("creating {}", options.out_dir.display()))?;
    let plan = Plan::new(options.quick, options.duration);
    let (mut step, mut step_corpus_skipped) = (Vec::new(), None);
    if options.sections.inproc {
        for spec in &options.robots {
            let robot = robots::load(spec, &options.robots_dir, &options.chain)?;
            step.extend(inproc::run_robot(&robot, robot.name(), false, plan.inproc)?);
        }
        if options.corpus_arms {
            match ik::arms::locate_corpus(&options.robots_dir, options.corpus.as_deref()) {
                Ok(dir) => {
                    for label in ik::arms::STEP_ARMS {
                        let arm = ik::arms::by_label(label).context("a corpus arm of ARMS")?;
                        let robot = arm.load(&options.robots_dir, Some(&dir))?;
                        step.extend(inproc::run_robot(&robot, label, true, plan.inproc)?);
                    }
                }
                Err(why) => {
                    progress(format!("in-process: the corpus arms are skipped: {why}"));
                    step_corpus_skipped = Some(why);
                }
            }
        }
    }
    let ik = match options.sections.ik {
        true => ik::run(plan.ik, &options.robots_dir, options.corpus.as_deref())?,
        false => ik::IkSection::default(),
    };
    let (mut ipc, mut multi, mut multi_aligned) = (Vec::new(), Vec::new(), Vec::new());
    let (mut cpp, mut cpp_skipped) = (Vec::new(), None);
    let (mut multi_echo, mut multi_churn, mut multi_pose) = (Vec::new(), Vec::new(), Vec::new());
    let (mut python, mut python_skipped) = (Vec::new(), None);
    let placements = Placement::available();
    // Real-time scheduling only for the many-robot section, whose target it is for.
    let (realtime, multi_realtime_skipped) = match options.sections.multi {
        false => (None, None),
        true => match Placement::realtime() {
            Ok(placement) => (Some(placement), None),
            Err(why) => {
                progress(format!("multi: real-time rows skipped: {why}"));
                (None, Some(why))
            }
        },
    };
    let multi_placements: Vec<Placement> = placements.iter().copied().chain(realtime).collect();
    let mut remote = remote::RemoteSection::default();
    let wanted = options.sections;
    if wanted.ipc || wanted.multi || wanted.python || wanted.remote {
        let robot = robots::load(
            &options.served_robot,
            &options.robots_dir,
            &ChainSpec::default(),
        )?;
        let launcher = Launcher {
            exe: options.exe.clone(),
            robots_dir: options.robots_dir.clone(),
            work_dir: served::work_dir(&options.out_dir)?,
        };
        if options.sections.ipc {
            ipc = ipc::run(&launcher, &robot, plan.ipc, &placements)?;
            match cpp_client::run(&launcher, &robot, plan.cpp)? {
                Ok(rows) => cpp = rows,
                Err(why) => {
                    progress(format!("cpp: skipped: {why}"));
                    cpp_skipped = Some(why);
                }
            }
        }
        if options.sections.multi {
            let rows = multi::run(&launcher, &robot, &plan.multi, &multi_placements)?;
            (multi, multi_aligned) = (rows.staggered, rows.aligned);
            (multi_echo, multi_churn, multi_pose) = (rows.echo, rows.churn, rows.pose);
        }
        if options.sections.remote {
            remote = remote::run(&launcher, &robot, &plan.remote)?;
        }
        if options.sections.python {
            let python_exe = options.python.as_deref();
            match python::run(&launcher, &robot, python_exe, plan.python)? {
                Ok(results) => python = results,
                Err(why) => {
                    progress(format!("python: skipped: {why}"));
                    python_skipped = Some(why);
                }
            }
        }
    }
    let mut results = Results {
        machine,
        started_unix_s,
        quick: options.quick,
        load_average_end: machine::load_average(),
        methods: serde_json::json!({
            "step": inproc::methods(),
            "ipc": ipc::METHOD,
            "cpp": cpp_client::METHOD,
            "multi": multi::METHOD,
            "python": python::METHOD,
            "ik": ik::methods(),
            "remote": remote::METHOD,
            "placement": multi_placements
                .iter()
                .map(|p| (p.label(), p.describe()))
                .collect::<std::collections::BTreeMap<_, _>>(),
        }),
        targets: targets::evaluate(&step, &ipc, &multi, &ik.rows, &remote),
        step,
        step_corpus_skipped,
        ipc,
        cpp,
        cpp_skipped,
        multi,
        multi_aligned,
        multi_echo,
        multi_churn,
        multi_pose,
        multi_realtime_skipped,
        python,
        python_skipped,
        ik,
        remote,
        files: Vec::new(),
    };
    results.files = plots::write(&options.out_dir, &results.ipc, &results.multi)?;
    results.files.extend(report::paths(&options.out_dir));
    report::write(&results, &options.out_dir)?;
    progress(format!("results in {}", options.out_dir.display()));
    Ok(results)
}

#[cfg(test)]
mod tests {
    use super::Sections;

    #[test]
    fn sections_default_to_all_and_refuse_unknown_names() {
        let all = Sections {
            inproc: true,
            ipc: true,
            multi: true,
            python: true,
            ik: true,
            remote: true,
        };
        assert_eq!(Sections::parse(&[]).unwrap(), all);
        let only = Sections::parse(&["ipc".into()]).unwrap();
        assert_eq!(
            only,
            Sections {
                inproc: false,
                ipc: true,
                multi: false,
                python: false,
                ik: false,
                remote: false,
            }
        );
        assert!(Sections::parse(&["gpu".into()]).is_err());
    }
}
