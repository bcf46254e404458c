//! The robots of the IK section: the arms TRAC-IK's published table and the issue name, from
//! the public corpus of `example-robot-data` (`tests/corpus/example-robot-data.sh` installs
//! it), and the two profiles of `robots/`.

use crate::robots;
use anyhow::Context;
use ikd_model::ChainSpec;
use ikd_profile::Robot;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Where a robot of the section comes from.
#[derive(Debug, Clone, Copy)]
pub enum Source {
    /// A URDF of the corpus (path inside it) and the chain between two of its links.
    Corpus {
        urdf: &'static str,
        base: &'static str,
        tip: &'static str,
    },
    /// A profile of the robots folder.
    Profile(&'static str),
}

/// One robot of the section.
#[derive(Debug, Clone, Copy)]
pub struct Arm {
    /// The row's name.
    pub label: &'static str,
    pub source: Source,
    /// Whether a quick run measures it too: one arm of each kind (6-joint and 7-joint from
    /// the corpus, 6-row and 5-row profiles).
    pub quick: bool,
}

const fn corpus(
    label: &'static str,
    urdf: &'static str,
    base: &'static str,
    tip: &'static str,
    quick: bool,
) -> Arm {
    Arm {
        label,
        source: Source::Corpus { urdf, base, tip },
        quick,
    }
}

pub const ARMS: [Arm; 9] = [
    corpus(
        "UR5",
        "ur_description/urdf/ur5_robot.urdf",
        "base_link",
        "ee_link",
        true,
    ),
    corpus(
        "UR10",
        "ur_description/urdf/ur10_robot.urdf",
        "base_link",
        "ee_link",
        false,
    ),
    corpus(
        "Panda",
        "panda_description/urdf/panda.urdf",
        "panda_link0",
        "panda_hand_tcp",
        true,
    ),
    corpus(
        "xArm7",
        "xarm_description/urdf/xarm7.urdf",
        "world",
        "link_eef",
        false,
    ),
    corpus(
        "Kinova Gen2",
        "kinova_description/robots/kinova.urdf",
        "base",
        "j2s6s200_end_effector",
        false,
    ),
    corpus(
        "TIAGo arm",
        "tiago_description/robots/tiago.urdf",
        "torso_lift_link",
        "arm_tool_link",
        false,
    ),
    corpus(
        "Baxter left arm",
        "baxter_description/urdf/baxter.urdf",
        "base",
        "left_gripper",
        false,
    ),
    Arm {
        label: "IRB 2000",
        source: Source::Profile("irb2000"),
        quick: true,
    },
    Arm {
        label: "TR400",
        source: Source::Profile("tr400"),
        quick: true,
    },
];

/// The corpus arms the in-process section steps beside the profiles: a real 6-joint and a
/// real 7-joint arm.
pub const STEP_ARMS: [&str; 2] = ["UR5", "Panda"];

/// The arm of [`ARMS`] with this label.
pub fn by_label(label: &str) -> Option<&'static Arm> {
    ARMS.iter().find(|a| a.label == label)
}

impl Arm {
    pub fn in_corpus(&self) -> bool {
        matches!(self.source, Source::Corpus { .. })
    }

    /// What the row measures: the profile, or the URDF and its chain.
    pub fn describe(&self) -> String {
        match self.source {
            Source::Corpus { urdf, base, tip } => format!("{urdf} {base} → {tip}"),
            Source::Profile(name) => format!("profile {name}"),
        }
    }

    /// The robot as the CLI loads it: a corpus URDF as a bare URDF (full 6-D task, default
    /// settings), a profile with its task and settings.
    pub fn load(&self, robots_dir: &Path, corpus: Option<&Path>) -> anyhow::Result<Robot> {
        match self.source {
            Source::Profile(name) => robots::load(name, robots_dir, &ChainSpec::default()),
            Source::Corpus { urdf, base, tip } => {
                let dir = corpus.context("the corpus is not at hand")?;
                let spec = ChainSpec {
                    base: Some(base.into()),
                    tip: Some(tip.into()),
                };
                let path = dir.join(urdf);
                Robot::from_urdf(&path, &spec)
                    .with_context(|| format!("loading {} ({})", self.label, path.display()))
            }
        }
    }
}

/// The corpus folder: `explicit` (`--corpus` or `IKD_ROBOT_CORPUS`) if given, else what
/// `tests/corpus/example-robot-data.sh` next to the robots folder prints (it installs the
/// corpus into the cache on first use). `Err` says why there is none.
pub fn locate_corpus(robots_dir: &Path, explicit: Option<&Path>) -> Result<PathBuf, String> {
    if let Some(dir) = explicit {
        return match dir.is_dir() {
            true => Ok(dir.to_path_buf()),
            false => Err(format!(
                "the corpus folder {} does not exist",
                dir.display()
            )),
        };
    }
    let script = robots_dir.join("../tests/corpus/example-robot-data.sh");
    if !script.is_file() {
        return Err(format!(
            "no corpus given (--corpus or IKD_ROBOT_CORPUS) and no {} to install it",
            script.display()
        ));
    }
    let out = Command::new("bash")
        .arg(&script)
        .output()
        .map_err(|e| format!("cannot run {}: {e}", script.display()))?;
    if !out.status.success() {
        let stderr = String::from_utf8_lossy(&out.stderr);
        let last = stderr.lines().last().unwrap_or("no message");
        return Err(format!("{} failed: {last}", script.display()));
    }
    let dir = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    match dir.is_dir() {
        true => Ok(dir),
        false => Err(format!(
            "{} printed {}, which is no folder",
            script.display(),
            dir.display()
        )),
    }
}
