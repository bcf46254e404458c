//! Scenario files (`scenarios/*.toml`): which robot, where it starts, what ẋ(t) is commanded,
//! how its drives behave, and which solutions (cases) fly it. Loading resolves and checks
//! everything up front, so that a run never stops half-way on a typo.

use crate::command::{Command, Segment};
use crate::servo::{ServoParams, ServoSection};
use crate::SimError;
use ikd_model::Component;
use ikd_profile::Robot;
use ikd_solver::{
    LambdaRule, Mode, Overrides, Posture, SolveError, StepSettings, WeightRule, MAX_JOINTS,
    MAX_TASK_ROWS,
};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    #[serde(default)]
    description: String,
    /// A robot profile name (or profile/URDF path), resolved like `ikd --robot`.
    robot: String,
    /// The maneuver every case flies unless it has its own.
    #[serde(flatten)]
    maneuver: ManeuverSection,
    #[serde(default)]
    servo: ServoSection,
    /// Solution settings shared by every case; a case's own values win.
    #[serde(default)]
    solution: SolutionSection,
    case: Vec<CaseSection>,
    #[serde(default)]
    figures: FiguresSection,
    /// What the source publishes about this run, compared with it in the report.
    paper: Option<PaperSection>,
    /// The case the others are compared with on joint limits and task error (limit hits,
    /// error ratio), e.g. plain DLS against the null-space objectives.
    baseline: Option<String>,
}

/// `[paper]`: settings of the comparison with the published numbers; each case's own values
/// are in its `paper = { .. }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct PaperSection {
    /// The task component α is measured on (the paper's eq. 14: `lin y base`).
    coupling: String,
}

/// What a case asks of the solver, as [`ikd_solver::Overrides`] of the robot's defaults.
/// Components are named as in the profile's `task` (`"lin y base"`); the redundancy keys are
/// those of the profile's `[redundancy]` section.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SolutionSection {
    mode: Option<String>,
    lambda: Option<f64>,
    lambda_max: Option<f64>,
    epsilon: Option<f64>,
    w_min: Option<f64>,
    weights: Option<Vec<f64>>,
    weighted: Option<Vec<String>>,
    /// How readily each joint moves (joints a table does not name: 1).
    joint_weights: Option<PerJoint>,
    /// Gain (1/s) of joint-limit avoidance in the null space.
    limit_avoidance: Option<f64>,
    /// A posture the null space pulls towards (joints a table does not name: mid-range).
    posture: Option<PerJoint>,
    /// Gain (1/s) of the pull towards `posture` (default 1).
    posture_gain: Option<f64>,
}

/// A value per joint: a list in chain order, or a table keyed by joint name as the profile's
/// `[redundancy]` section has it.
#[derive(Debug, Clone, Deserialize)]
#[serde(
    untagged,
    expecting = "a list with one number per joint, or a table of numbers keyed by joint name"
)]
enum PerJoint {
    List(Vec<f64>),
    Named(BTreeMap<String, f64>),
}

impl SolutionSection {
    /// These values, with `base` filling the gaps.
    fn or(self, base: &Self) -> Self {
        Self {
            mode: self.mode.or_else(|| base.mode.clone()),
            lambda: self.lambda.or(base.lambda),
            lambda_max: self.lambda_max.or(base.lambda_max),
            epsilon: self.epsilon.or(base.epsilon),
            w_min: self.w_min.or(base.w_min),
            weights: self.weights.or_else(|| base.weights.clone()),
            weighted: self.weighted.or_else(|| base.weighted.clone()),
            joint_weights: self.joint_weights.or_else(|| base.joint_weights.clone()),
            limit_avoidance: self.limit_avoidance.or(base.limit_avoidance),
            posture: self.posture.or_else(|| base.posture.clone()),
            posture_gain: self.posture_gain.or(base.posture_gain),
        }
    }
}

/// Where the arm starts and what it is commanded: `start_q`, `[[segment]]`s and `duration`
/// (default: until the command ends), at the top level or in a case.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ManeuverSection {
    start_q: Option<Vec<f64>>,
    duration: Option<f64>,
    segment: Option<Vec<Segment>>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct CaseSection {
    /// Folder name of the case's outputs: letters, digits, `-` and `_`.
    name: String,
    label: Option<String>,
    #[serde(default)]
    solution: SolutionSection,
    /// A maneuver of the case's own (e.g. one per singularity); default: the scenario's.
    #[serde(flatten)]
    maneuver: ManeuverSection,
    /// What the source publishes about this case.
    paper: Option<Published>,
}

/// A published figure: a number, or words where the source gives none (“a significant
/// deviation”), so that the comparison says what was published instead of leaving a gap.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum PublishedValue {
    Number(f64),
    Words(String),
}

impl PublishedValue {
    pub fn number(&self) -> Option<f64> {
        match self {
            Self::Number(v) => Some(*v),
            Self::Words(_) => None,
        }
    }
}

/// What the source publishes about one case (any subset).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Published {
    /// α: |ũₘ| on the scenario's `[paper] coupling` component where the arm is closest to
    /// the singularity.
    pub alpha: Option<PublishedValue>,
    /// Largest deviation of the tool's base-frame y (m).
    pub max_y0_error: Option<PublishedValue>,
    /// When it occurred (s from the start).
    pub max_y0_error_time: Option<PublishedValue>,
    /// Whether and when the arm broke down (a number: the time in s).
    pub breakdown: Option<PublishedValue>,
}

impl Published {
    fn values(&self) -> impl Iterator<Item = (&'static str, &PublishedValue)> {
        [
            ("alpha", &self.alpha),
            ("max_y0_error", &self.max_y0_error),
            ("max_y0_error_time", &self.max_y0_error_time),
            ("breakdown", &self.breakdown),
        ]
        .into_iter()
        .filter_map(|(key, v)| Some((key, v.as_ref()?)))
    }
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct FiguresSection {
    /// Figure 2: this base-frame coordinate of the tool point (`x`, `y` or `z`) against time.
    position_axis: Option<String>,
    /// The cases drawn in figure 2; default: the weighted (wdls) ones, as in the paper.
    position_cases: Option<Vec<String>>,
    /// Figure 3: this joint against time for every case; default: the last joint.
    joint: Option<String>,
    /// A dashed horizontal line in figure 3 (the singular value of the joint).
    joint_marker: Option<f64>,
}

/// What one case flies: start, commanded ẋ(t) and simulated time.
#[derive(Debug, Clone)]
pub struct Maneuver {
    pub start_q: Vec<f64>,
    pub command: Command,
    pub duration: f64,
}

/// One solution flown through a maneuver.
#[derive(Debug, Clone)]
pub struct Case {
    pub name: String,
    pub label: String,
    pub maneuver: Maneuver,
    /// What the step requests carry.
    pub overrides: Overrides,
    /// The robot's defaults with the overrides applied: what the solver will use.
    pub settings: StepSettings,
    /// What the source publishes about this case, if anything.
    pub paper: Option<Published>,
}

/// What the scenario-level figures show.
#[derive(Debug, Clone, PartialEq)]
pub struct Figures {
    /// 0, 1, 2 for x, y, z.
    pub position_axis: usize,
    pub position_cases: Vec<String>,
    pub joint: usize,
    pub joint_marker: Option<f64>,
}

/// A loaded, checked scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The file's stem (`tr400-paper`).
    pub name: String,
    pub path: PathBuf,
    pub description: String,
    /// The robot as the scenario names it (what a service must serve).
    pub robot_name: String,
    pub robot: Robot,
    /// Control period δt: the robot's rate.
    pub dt: f64,
    pub servo: ServoParams,
    pub cases: Vec<Case>,
    pub figures: Figures,
    /// The task row α is measured on (`[paper] coupling`), when the scenario compares with a
    /// publication.
    pub coupling_row: Option<usize>,
    /// The case the others' limit hits and task errors are set against (`baseline`).
    pub baseline: Option<String>,
}

/// The names of the scenarios in `dir` (`*.toml`), sorted.
pub fn scenario_names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .filter_map(Result::ok)
        .filter_map(|e| {
            let path = e.path();
            (path.extension()? == "toml").then(|| path.file_stem()?.to_str().map(String::from))?
        })
        .collect();
    names.sort();
    names
}

impl Scenario {
    /// The longest case's simulated time (the time axis of the scenario's figures).
    pub fn duration(&self) -> f64 {
        self.cases
            .iter()
            .map(|c| c.maneuver.duration)
            .fold(0.0, f64::max)
    }

    /// The file `name_or_path` names: an existing file, else the name of a scenario in
    /// `scenarios_dir` (the simulator's `scenarios/`, shipped inside the `ikd` binary).
    pub fn locate(name_or_path: &str, scenarios_dir: &Path) -> Result<PathBuf, SimError> {
        let path = Path::new(name_or_path);
        if path.is_file() {
            return Ok(path.to_path_buf());
        }
        let named = scenarios_dir.join(format!("{name_or_path}.toml"));
        if named.is_file() {
            return Ok(named);
        }
        Err(SimError::UnknownScenario {
            name: name_or_path.to_string(),
            known: scenario_names(scenarios_dir).join(", "),
        })
    }

    /// Loads the scenario file at `path`; its robot is resolved under `robots_dir`.
    pub fn load(path: &Path, robots_dir: &Path) -> Result<Self, SimError> {
        let text = std::fs::read_to_string(path).map_err(|source| SimError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let file: ScenarioFile = toml::from_str(&text).map_err(|e| SimError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let robot = Robot::resolve(&file.robot, robots_dir, &Default::default())?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scenario".into());
        Checker {
            path,
            robot: &robot,
        }
        .build(name, file, robot.clone())
    }
}

/// Turns a parsed file into a [`Scenario`], naming the key at fault on any bad value.
struct Checker<'a> {
    path: &'a Path,
    robot: &'a Robot,
}

impl Checker<'_> {
    fn bad(&self, key: &str, message: impl Into<String>) -> SimError {
        SimError::BadValue {
            path: self.path.to_path_buf(),
            key: key.to_string(),
            message: message.into(),
        }
    }

    fn build(&self, name: String, file: ScenarioFile, robot: Robot) -> Result<Scenario, SimError> {
        let n = robot.chain().dof();
        let servo = self.servo(&file.servo, n)?;
        let cases = file
            .case
            .into_iter()
            .enumerate()
            .map(|(i, c)| self.case(i, c, &file.solution, &file.maneuver))
            .collect::<Result<Vec<_>, _>>()?;
        if cases.is_empty() {
            return Err(self.bad("case", "a scenario needs at least one [[case]]"));
        }
        for (i, c) in cases.iter().enumerate() {
            if cases[..i].iter().any(|d| d.name == c.name) {
                return Err(self.bad("case.name", format!("'{}' is used twice", c.name)));
            }
        }
        let figures = self.figures(file.figures, &cases)?;
        let coupling_row = file
            .paper
            .map(|p| self.task_row(&p.coupling, "paper.coupling"))
            .transpose()?;
        if let Some(unknown) = file
            .baseline
            .as_ref()
            .filter(|b| !cases.iter().any(|c| &c.name == *b))
        {
            return Err(self.bad("baseline", format!("no case '{unknown}'")));
        }
        for (i, c) in cases.iter().enumerate() {
            let Some(paper) = &c.paper else { continue };
            if paper.alpha.is_some() && coupling_row.is_none() {
                return Err(self.bad(
                    &format!("case[{i}].paper.alpha"),
                    "needs `[paper] coupling`, the task component α is measured on",
                ));
            }
        }
        Ok(Scenario {
            name,
            path: self.path.to_path_buf(),
            description: file.description,
            robot_name: file.robot,
            dt: robot.dt(),
            robot,
            servo,
            cases,
            figures,
            coupling_row,
            baseline: file.baseline,
        })
    }

    /// The row of the task component `text` names.
    fn task_row(&self, text: &str, key: &str) -> Result<usize, SimError> {
        let task = self.robot.solver().task();
        Component::parse(text)
            .ok()
            .and_then(|c| task.components().iter().position(|t| *t == c))
            .ok_or_else(|| self.bad(key, format!("'{text}' is not a task component")))
    }

    fn published(&self, p: &Published, key: &str) -> Result<(), SimError> {
        for (name, v) in p.values() {
            let bad = |message: &str| self.bad(&format!("{key}.{name}"), message);
            match v {
                PublishedValue::Number(x) if !x.is_finite() || *x < 0.0 => {
                    return Err(bad("must be a finite number ≥ 0"))
                }
                PublishedValue::Number(x) if name == "alpha" && *x > 1.0 => {
                    return Err(bad("α is a component of a unit vector: at most 1"))
                }
                PublishedValue::Words(w) if w.trim().is_empty() => {
                    return Err(bad("is empty: give a number or what the source says"))
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// The case's maneuver, its own values before the scenario's. `key` names the case.
    fn maneuver(
        &self,
        own: ManeuverSection,
        shared: &ManeuverSection,
        key: &str,
    ) -> Result<Maneuver, SimError> {
        let start_q = own
            .start_q
            .or_else(|| shared.start_q.clone())
            .ok_or_else(|| {
                self.bad(
                    &format!("{key}.start_q"),
                    "missing (neither the case nor the scenario gives it)",
                )
            })?;
        self.start(&start_q, &format!("{key}.start_q"))?;
        let segments = own
            .segment
            .or_else(|| shared.segment.clone())
            .ok_or_else(|| {
                self.bad(
                    &format!("{key}.segment"),
                    "missing (neither the case nor the scenario gives it)",
                )
            })?;
        let command = Command::new(self.robot.solver().task().rows(), &segments)
            .map_err(|message| self.bad(&format!("{key}.segment"), message))?;
        let duration = own
            .duration
            .or(shared.duration)
            .unwrap_or(command.duration());
        if !(duration.is_finite() && duration > 0.0) {
            return Err(self.bad(
                &format!("{key}.duration"),
                format!("must be > 0 seconds, not {duration}"),
            ));
        }
        Ok(Maneuver {
            start_q,
            command,
            duration,
        })
    }

    fn start(&self, q: &[f64], key: &str) -> Result<(), SimError> {
        let chain = self.robot.chain();
        if q.len() != chain.dof() {
            return Err(self.bad(
                key,
                format!(
                    "has {} entries, {} has {} joints",
                    q.len(),
                    self.robot.name(),
                    chain.dof()
                ),
            ));
        }
        let limits = self.robot.solver().limits();
        limits.check_position(q).map_err(|e| {
            let message = match &e {
                SolveError::OutOfRange { joint, .. } => {
                    format!("joint '{}': {e}", chain.variables()[*joint].name)
                }
                _ => e.to_string(),
            };
            self.bad(key, message)
        })
    }

    fn servo(&self, section: &ServoSection, n: usize) -> Result<ServoParams, SimError> {
        let positive = |key: &str, v: f64, allow_zero: bool| {
            if v.is_finite() && (v > 0.0 || (allow_zero && v == 0.0)) {
                Ok(())
            } else {
                Err(self.bad(&format!("servo.{key}"), format!("must be > 0, not {v}")))
            }
        };
        positive("bandwidth", section.bandwidth, false)?;
        positive("internal_rate_hz", section.internal_rate_hz, false)?;
        positive("valve_time_constant", section.valve_time_constant, true)?;
        positive("dead_band", section.dead_band, true)?;
        let max_speed = match &section.max_speed {
            Some(v) if v.len() != n => {
                return Err(self.bad(
                    "servo.max_speed",
                    format!("has {} entries, the robot has {n} joints", v.len()),
                ))
            }
            Some(v) => v.clone(),
            None => self
                .robot
                .solver()
                .limits()
                .joints()
                .iter()
                .enumerate()
                .map(|(j, l)| {
                    l.velocity.ok_or_else(|| {
                        self.bad(
                            "servo.max_speed",
                            format!(
                                "joint '{}' has no velocity limit in the profile: give the drives' speeds",
                                self.robot.chain().variables()[j].name
                            ),
                        )
                    })
                })
                .collect::<Result<_, _>>()?,
        };
        for v in &max_speed {
            positive("max_speed", *v, false)?;
        }
        Ok(ServoParams {
            bandwidth: section.bandwidth,
            max_speed,
            valve_time_constant: section.valve_time_constant,
            dead_band: section.dead_band,
            internal_rate_hz: section.internal_rate_hz,
        })
    }

    fn case(
        &self,
        index: usize,
        c: CaseSection,
        shared: &SolutionSection,
        shared_maneuver: &ManeuverSection,
    ) -> Result<Case, SimError> {
        let key = |k: &str| format!("case[{index}].{k}");
        if c.name.is_empty()
            || !c
                .name
                .chars()
                .all(|ch| ch.is_ascii_alphanumeric() || ch == '-' || ch == '_')
        {
            return Err(self.bad(
                &key("name"),
                format!("'{}' must be letters, digits, '-' or '_'", c.name),
            ));
        }
        let solution = c.solution.or(shared);
        let overrides = self.overrides(&solution, &key("solution"))?;
        let settings = overrides
            .apply(self.robot.defaults())
            .and_then(|s| {
                let task = self.robot.solver().task();
                s.validate(task.rows(), self.robot.chain().dof())
                    .map(|()| s)
            })
            .map_err(|e| {
                // The solver names the setting as the scenario's key does.
                let at = match &e {
                    SolveError::NonFinite { what, .. } => key(&format!("solution.{what}")),
                    SolveError::InvalidSetting { setting, .. } => {
                        key(&format!("solution.{setting}"))
                    }
                    _ => key("solution"),
                };
                self.bad(&at, e.to_string())
            })?;
        let maneuver = self.maneuver(c.maneuver, shared_maneuver, &format!("case[{index}]"))?;
        if let Some(p) = &c.paper {
            self.published(p, &key("paper"))?;
        }
        Ok(Case {
            label: c.label.unwrap_or_else(|| c.name.clone()),
            name: c.name,
            maneuver,
            overrides,
            settings,
            paper: c.paper,
        })
    }

    fn overrides(&self, s: &SolutionSection, key: &str) -> Result<Overrides, SimError> {
        let task = self.robot.solver().task();
        let mode = s
            .mode
            .as_deref()
            .map(Mode::parse)
            .transpose()
            .map_err(|e| self.bad(&format!("{key}.mode"), e.to_string()))?;
        let weights = match &s.weights {
            None => None,
            Some(w) if w.len() != task.rows() => {
                return Err(self.bad(
                    &format!("{key}.weights"),
                    format!(
                        "has {} entries, the task has {} components",
                        w.len(),
                        task.rows()
                    ),
                ))
            }
            Some(w) => {
                let mut fixed = [1.0; MAX_TASK_ROWS];
                fixed[..w.len()].copy_from_slice(w);
                Some(fixed)
            }
        };
        let weighted = match &s.weighted {
            None => None,
            Some(names) => {
                let mut mask = [false; MAX_TASK_ROWS];
                for text in names {
                    mask[self.task_row(text, &format!("{key}.weighted"))?] = true;
                }
                Some(mask)
            }
        };
        let joint_weights = s
            .joint_weights
            .as_ref()
            .map(|w| self.per_joint(w, [1.0; MAX_JOINTS], &format!("{key}.joint_weights")))
            .transpose()?;
        let posture = match &s.posture {
            None if s.posture_gain.is_some() => {
                return Err(self.bad(&format!("{key}.posture_gain"), "needs a posture"))
            }
            None => None,
            Some(p) => Some(Posture {
                q_rest: self.per_joint(
                    p,
                    self.robot.solver().limits().middle(),
                    &format!("{key}.posture"),
                )?,
                gain: s.posture_gain.unwrap_or(1.0),
            }),
        };
        Ok(Overrides {
            mode,
            lambda: s.lambda,
            lambda_max: s.lambda_max,
            epsilon: s.epsilon,
            w_min: s.w_min,
            weights,
            weighted,
            joint_weights,
            limit_avoidance: s.limit_avoidance,
            posture,
        })
    }

    /// A per-joint value as the solver takes it: `fill` where a table names no joint.
    fn per_joint(
        &self,
        value: &PerJoint,
        fill: [f64; MAX_JOINTS],
        key: &str,
    ) -> Result<[f64; MAX_JOINTS], SimError> {
        let chain = self.robot.chain();
        match value {
            PerJoint::List(list) if list.len() != chain.dof() => Err(self.bad(
                key,
                format!(
                    "has {} entries, {} has {} joints",
                    list.len(),
                    self.robot.name(),
                    chain.dof()
                ),
            )),
            PerJoint::List(list) => {
                let mut vector = fill;
                vector[..list.len()].copy_from_slice(list);
                Ok(vector)
            }
            PerJoint::Named(table) => ikd_profile::by_joint_name(chain, table, fill)
                .map_err(|joint| self.bad(key, format!("no joint '{joint}' on the chain"))),
        }
    }

    fn figures(&self, f: FiguresSection, cases: &[Case]) -> Result<Figures, SimError> {
        let position_axis = match f.position_axis.as_deref().unwrap_or("y") {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            other => {
                return Err(self.bad(
                    "figures.position_axis",
                    format!("'{other}' is not x, y or z"),
                ))
            }
        };
        let position_cases = match f.position_cases {
            Some(names) => {
                if let Some(unknown) = names.iter().find(|n| !cases.iter().any(|c| &c.name == *n)) {
                    return Err(self.bad("figures.position_cases", format!("no case '{unknown}'")));
                }
                names
            }
            None => cases
                .iter()
                .filter(|c| c.settings.mode == Mode::Wdls)
                .map(|c| c.name.clone())
                .collect(),
        };
        let variables = self.robot.chain().variables();
        let joint = match f.joint {
            None => variables.len() - 1,
            Some(name) => variables
                .iter()
                .position(|v| v.name == name)
                .ok_or_else(|| {
                    self.bad("figures.joint", format!("no joint '{name}' on the chain"))
                })?,
        };
        Ok(Figures {
            position_axis,
            position_cases,
            joint,
            joint_marker: f.joint_marker,
        })
    }
}

impl Case {
    /// The solution in one line, e.g. `wdls: W = diag(w on lin y base), w_min 0.1; λmax 0.15, ε 0.2`,
    /// with the joint weights and null-space objectives when there are any.
    pub fn solution_text(&self, task: &ikd_model::Task) -> String {
        let s = &self.settings;
        let damping = match s.lambda {
            LambdaRule::Fixed(l) => format!("λ {l}"),
            LambdaRule::Region { lambda_max } => format!("λmax {lambda_max}, ε {}", s.epsilon),
        };
        let step = match s.mode {
            Mode::Pinv => "pinv (resolved rate, λ = 0)".into(),
            Mode::Dls => format!("dls, W = I; {damping}"),
            Mode::Wdls => {
                let weighting = match s.weights {
                    WeightRule::Fixed(w) => format!("W = diag{:?}", &w[..task.rows()]),
                    WeightRule::Region { w_min, variable } => {
                        let names: Vec<String> = task
                            .components()
                            .iter()
                            .zip(variable)
                            .filter(|(_, v)| *v)
                            .map(|(c, _)| c.to_string())
                            .collect();
                        format!("w on {}, w_min {w_min}", names.join(" + "))
                    }
                };
                format!("wdls, {weighting}; {damping}")
            }
        };
        let r = &s.redundancy;
        let n = self.maneuver.start_q.len();
        let mut parts = vec![step];
        if let Some(w) = r.joint_weights {
            parts.push(format!("joint weights {:?}", &w[..n]));
        }
        if r.limit_avoidance > 0.0 {
            parts.push(format!("limit avoidance {} 1/s", r.limit_avoidance));
        }
        if let Some(p) = r.posture {
            parts.push(format!("posture {:?} at {} 1/s", &p.q_rest[..n], p.gain));
        }
        parts.join("; ")
    }
}
