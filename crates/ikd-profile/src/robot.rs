use crate::file::{ProfileFile, RedundancySection, SolverSection};
use crate::ProfileError;
use ikd_model::{load_chain, Chain, ChainSpec, Component, Task};
use ikd_solver::{
    JointLimits, LambdaRule, Mode, Posture, Redundancy, SigmaHat, SolveError, Solver, StepSettings,
    WeightRule, MAX_JOINTS, MAX_TASK_ROWS,
};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The profile file inside a robot's folder.
pub const PROFILE_FILE: &str = "profile.toml";

/// Rate assumed for a bare URDF (no profile): its period is the δt of speed limiting.
const DEFAULT_RATE_HZ: f64 = 100.0;

/// Defaults for every setting a profile leaves out: DLS with region damping, σ̂ exact.
/// ε = λmax = 0.05 suit a metre-scale arm's smallest singular value (m/rad).
fn default_settings() -> StepSettings {
    StepSettings {
        mode: Mode::Dls,
        lambda: LambdaRule::Region { lambda_max: 0.05 },
        weights: WeightRule::Fixed([1.0; MAX_TASK_ROWS]),
        epsilon: 0.05,
        sigma_hat: SigmaHat::Exact,
        rank_tolerance: StepSettings::DEFAULT_RANK_TOLERANCE,
        redundancy: ikd_solver::Redundancy::NONE,
    }
}

/// Where a robot came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RobotSource {
    /// `robots/<name>/profile.toml`.
    Profile(PathBuf),
    /// A bare URDF file: full 6-D base twist task and default settings.
    Urdf(PathBuf),
}

/// A loaded robot: solver (chain, task, limits) and default step settings.
#[derive(Debug, Clone)]
pub struct Robot {
    name: String,
    description: String,
    source: RobotSource,
    urdf: PathBuf,
    solver: Solver,
    defaults: StepSettings,
    rate_hz: f64,
}

/// The robot names (folders with a `profile.toml`) under `robots_dir`, sorted.
pub fn discover(robots_dir: &Path) -> Result<Vec<String>, ProfileError> {
    let entries = std::fs::read_dir(robots_dir).map_err(|source| ProfileError::Io {
        path: robots_dir.to_path_buf(),
        source,
    })?;
    let mut names: Vec<String> = entries
        .filter_map(Result::ok)
        .filter(|e| e.path().join(PROFILE_FILE).is_file())
        .filter_map(|e| e.file_name().into_string().ok())
        .collect();
    names.sort();
    Ok(names)
}

impl Robot {
    /// `name_or_path` is a profile name under `robots_dir`, a profile folder or file, or a URDF
    /// file (then `spec` picks the chain).
    pub fn resolve(
        name_or_path: &str,
        robots_dir: &Path,
        spec: &ChainSpec,
    ) -> Result<Self, ProfileError> {
        let named = robots_dir.join(name_or_path);
        if named.join(PROFILE_FILE).is_file() {
            return Self::from_profile(&named.join(PROFILE_FILE));
        }
        let path = Path::new(name_or_path);
        if path.is_dir() && path.join(PROFILE_FILE).is_file() {
            return Self::from_profile(&path.join(PROFILE_FILE));
        }
        if path.is_file() {
            return if path.extension().is_some_and(|e| e == "toml") {
                Self::from_profile(path)
            } else {
                Self::from_urdf(path, spec)
            };
        }
        // Something that is there but no file (a device, a FIFO), or a path (no profile
        // name has a separator) that is not there: the URDF reader says what is wrong with it.
        let looks_like_path = name_or_path.contains(std::path::MAIN_SEPARATOR);
        if (path.exists() && !path.is_dir()) || (looks_like_path && !path.exists()) {
            return Self::from_urdf(path, spec);
        }
        let known = discover(robots_dir)
            .map(|n| n.join(", "))
            .unwrap_or_default();
        Err(ProfileError::UnknownRobot {
            name: name_or_path.to_string(),
            dir: robots_dir.to_path_buf(),
            known: if known.is_empty() {
                "none".into()
            } else {
                known
            },
        })
    }

    /// A robot from a URDF alone: the chain `spec` names, the full base twist task, URDF
    /// limits and default settings.
    pub fn from_urdf(path: &Path, spec: &ChainSpec) -> Result<Self, ProfileError> {
        let chain = load_chain(path, spec).map_err(|source| ProfileError::Model {
            path: path.to_path_buf(),
            source,
        })?;
        let limits = JointLimits::from_chain(&chain);
        let solver = Solver::new(chain, Task::full_base(), limits).map_err(|source| {
            ProfileError::Solver {
                path: path.to_path_buf(),
                source,
            }
        })?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "robot".into());
        Ok(Self {
            name,
            description: format!("URDF {}", path.display()),
            source: RobotSource::Urdf(path.to_path_buf()),
            urdf: path.to_path_buf(),
            solver,
            defaults: default_settings(),
            rate_hz: DEFAULT_RATE_HZ,
        })
    }

    /// A robot from its `profile.toml`; its name is the folder's name.
    pub fn from_profile(profile_path: &Path) -> Result<Self, ProfileError> {
        let text = std::fs::read_to_string(profile_path).map_err(|source| ProfileError::Io {
            path: profile_path.to_path_buf(),
            source,
        })?;
        let file: ProfileFile = toml::from_str(&text).map_err(|e| ProfileError::Parse {
            path: profile_path.to_path_buf(),
            message: toml_message(&text, &e),
        })?;
        let dir = profile_path.parent().unwrap_or(Path::new("."));
        let name = dir
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "robot".into());
        Builder { path: profile_path }.build(name, dir, file)
    }

    pub fn name(&self) -> &str {
        &self.name
    }
    pub fn description(&self) -> &str {
        &self.description
    }
    pub fn source(&self) -> &RobotSource {
        &self.source
    }
    pub fn urdf_path(&self) -> &Path {
        &self.urdf
    }
    pub fn solver(&self) -> &Solver {
        &self.solver
    }
    pub fn chain(&self) -> &Chain {
        self.solver.chain()
    }
    pub fn defaults(&self) -> &StepSettings {
        &self.defaults
    }
    pub fn rate_hz(&self) -> f64 {
        self.rate_hz
    }
    /// The control period 1 / rate, the default δt of a step.
    pub fn dt(&self) -> f64 {
        1.0 / self.rate_hz
    }
}

/// Turns a parsed profile into a [`Robot`], naming the key at fault on any bad value.
struct Builder<'a> {
    path: &'a Path,
}

impl Builder<'_> {
    fn bad(&self, key: &str, message: impl Into<String>) -> ProfileError {
        ProfileError::BadValue {
            path: self.path.to_path_buf(),
            key: key.to_string(),
            message: message.into(),
        }
    }

    fn build(&self, name: String, dir: &Path, file: ProfileFile) -> Result<Robot, ProfileError> {
        // The period 1/rate_hz is every step's default dt: it must be a finite number too
        // (5e-324 Hz is > 0, but its period is infinite).
        if !(file.rate_hz.is_finite() && file.rate_hz > 0.0 && (1.0 / file.rate_hz).is_finite()) {
            return Err(self.bad(
                "rate_hz",
                format!(
                    "must be > 0 with a finite period 1/rate_hz, not {:?}",
                    file.rate_hz
                ),
            ));
        }
        let urdf = dir.join(&file.urdf);
        let spec = ChainSpec {
            base: file.base.clone(),
            tip: file.tip.clone(),
        };
        let chain = load_chain(&urdf, &spec).map_err(|source| ProfileError::Model {
            path: urdf.clone(),
            source,
        })?;
        let task = match &file.task {
            None => Task::full_base(),
            Some(list) => {
                let components = list
                    .iter()
                    .map(|c| Component::parse(c))
                    .collect::<Result<Vec<_>, _>>()
                    .map_err(|e| self.bad("task", e.to_string()))?;
                Task::new(components).map_err(|e| self.bad("task", e.to_string()))?
            }
        };
        let limits = self.limits(&chain, &file)?;
        let mut defaults = self.settings(&chain, &task, &file.solver)?;
        defaults.redundancy = self.redundancy(&chain, &limits, &file.redundancy)?;
        defaults.validate(task.rows(), chain.dof()).map_err(|e| {
            let what = match &e {
                SolveError::NonFinite { what, .. } => what,
                SolveError::InvalidSetting { setting, .. } => setting,
                _ => &"",
            };
            self.bad(&format!("redundancy.{what}"), e.to_string())
        })?;
        let solver = Solver::new(chain, task, limits).map_err(|source| ProfileError::Solver {
            path: self.path.to_path_buf(),
            source,
        })?;
        Ok(Robot {
            name,
            description: file.description,
            source: RobotSource::Profile(self.path.to_path_buf()),
            urdf,
            solver,
            defaults,
            rate_hz: file.rate_hz,
        })
    }

    fn limits(&self, chain: &Chain, file: &ProfileFile) -> Result<JointLimits, ProfileError> {
        let mut limits = JointLimits::from_chain(chain);
        for (joint, o) in &file.limits {
            let key = format!("limits.{joint}");
            let index = chain
                .variables()
                .iter()
                .position(|v| &v.name == joint)
                .ok_or_else(|| self.bad(&key, "no such joint on the chain"))?;
            let limit = &mut limits.joints_mut()[index];
            if let Some(v) = o.velocity {
                if !(v.is_finite() && v > 0.0) {
                    return Err(
                        self.bad(&format!("{key}.velocity"), format!("must be > 0, not {v}"))
                    );
                }
                limit.velocity = Some(v);
            }
            if o.lower.is_some() || o.upper.is_some() {
                let (l0, u0) = limit.position.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
                let (lower, upper) = (o.lower.unwrap_or(l0), o.upper.unwrap_or(u0));
                if !(lower.is_finite() && upper.is_finite() && lower < upper) {
                    return Err(self.bad(
                        &key,
                        format!("needs finite lower < upper, not [{lower}, {upper}]"),
                    ));
                }
                limit.position = Some((lower, upper));
            }
        }
        Ok(limits)
    }

    fn settings(
        &self,
        chain: &Chain,
        task: &Task,
        section: &SolverSection,
    ) -> Result<StepSettings, ProfileError> {
        let mut s = default_settings();
        let key = |k: &str| format!("solver.{k}");
        if let Some(mode) = &section.mode {
            s.mode = Mode::parse(mode).map_err(|e| self.bad(&key("mode"), e.to_string()))?;
        }
        if let Some(e) = section.epsilon {
            s.epsilon = e;
        }
        match (section.lambda, section.lambda_max) {
            (Some(_), Some(_)) => {
                return Err(self.bad(
                    &key("lambda"),
                    "give lambda (fixed) or lambda_max (region), not both",
                ))
            }
            (Some(l), None) => s.lambda = LambdaRule::Fixed(l),
            (None, Some(lambda_max)) => s.lambda = LambdaRule::Region { lambda_max },
            (None, None) => {}
        }
        if section.weights.is_some() && (section.w_min.is_some() || section.weighted.is_some()) {
            return Err(self.bad(
                &key("weights"),
                "give weights (fixed) or w_min/weighted (region), not both",
            ));
        }
        if let Some(w) = &section.weights {
            if w.len() != task.rows() {
                return Err(self.bad(
                    &key("weights"),
                    format!(
                        "has {} entries, the task has {} components",
                        w.len(),
                        task.rows()
                    ),
                ));
            }
            let mut fixed = [1.0; MAX_TASK_ROWS];
            fixed[..w.len()].copy_from_slice(w);
            s.weights = WeightRule::Fixed(fixed);
        }
        if section.w_min.is_some() || section.weighted.is_some() {
            let mut variable = [false; MAX_TASK_ROWS];
            for text in section.weighted.as_deref().unwrap_or_default() {
                let c = Component::parse(text)
                    .map_err(|e| self.bad(&key("weighted"), e.to_string()))?;
                let row = task
                    .components()
                    .iter()
                    .position(|t| *t == c)
                    .ok_or_else(|| {
                        self.bad(
                            &key("weighted"),
                            format!("'{text}' is not a task component"),
                        )
                    })?;
                variable[row] = true;
            }
            s.weights = WeightRule::Region {
                w_min: section.w_min.unwrap_or(1.0),
                variable,
            };
        }
        if let Some(text) = &section.sigma_hat {
            s.sigma_hat = self.sigma_hat(chain, text)?;
        }
        if let Some(t) = section.rank_tolerance {
            s.rank_tolerance = t;
        }
        s.validate(task.rows(), chain.dof()).map_err(|e| {
            // The solver names the setting as the profile's key does.
            let at = match &e {
                SolveError::NonFinite { what, .. } => key(what),
                SolveError::InvalidSetting { setting, .. } => key(setting),
                _ => "solver".to_string(),
            };
            self.bad(&at, e.to_string())
        })?;
        Ok(s)
    }

    fn redundancy(
        &self,
        chain: &Chain,
        limits: &JointLimits,
        section: &RedundancySection,
    ) -> Result<Redundancy, ProfileError> {
        let per_joint = |key: &str, values: &BTreeMap<String, f64>, vector| {
            by_joint_name(chain, values, vector).map_err(|joint| {
                self.bad(
                    &format!("redundancy.{key}.{joint}"),
                    "no such joint on the chain",
                )
            })
        };
        let joint_weights = section
            .joint_weights
            .as_ref()
            .map(|w| per_joint("joint_weights", w, [1.0; MAX_JOINTS]))
            .transpose()?;
        let posture = match &section.posture {
            None if section.posture_gain.is_some() => {
                return Err(self.bad("redundancy.posture_gain", "needs a posture"))
            }
            None => None,
            Some(values) => Some(Posture {
                q_rest: per_joint("posture", values, limits.middle())?,
                gain: section.posture_gain.unwrap_or(1.0),
            }),
        };
        Ok(Redundancy {
            joint_weights,
            limit_avoidance: section.limit_avoidance.unwrap_or(0.0),
            posture,
        })
    }

    fn sigma_hat(&self, chain: &Chain, text: &str) -> Result<SigmaHat, ProfileError> {
        let words: Vec<&str> = text.split_whitespace().collect();
        match words.as_slice() {
            ["exact"] => Ok(SigmaHat::Exact),
            ["abs_cos", joint] => chain
                .variables()
                .iter()
                .position(|v| v.name == *joint)
                .map(SigmaHat::AbsCosJoint)
                .ok_or_else(|| {
                    self.bad(
                        "solver.sigma_hat",
                        format!("no joint '{joint}' on the chain"),
                    )
                }),
            _ => Err(self.bad(
                "solver.sigma_hat",
                format!("'{text}' is neither 'exact' nor 'abs_cos <joint>'"),
            )),
        }
    }
}

/// A TOML error on one line: where (line, column and the line itself, which names the key)
/// and what, instead of the excerpt and caret that toml's own message draws over several
/// lines.
fn toml_message(text: &str, error: &toml::de::Error) -> String {
    const MOST_QUOTED: usize = 80;
    let message = error.message().trim();
    let Some(span) = error.span() else {
        return message.to_string();
    };
    let mut start = span.start.min(text.len());
    while !text.is_char_boundary(start) {
        start -= 1;
    }
    let before = &text[..start];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    let source: String = text[line_start..]
        .lines()
        .next()
        .unwrap_or("")
        .trim()
        .chars()
        .take(MOST_QUOTED)
        .collect();
    format!("line {line}, column {column} (`{source}`): {message}")
}

/// `values` keyed by joint name written into `vector` at the joints' indices on `chain`; the
/// error is the first name that is no joint of the chain. Profiles and scenarios both key
/// per-joint settings by name, so that they read without counting joints.
pub fn by_joint_name<'a>(
    chain: &Chain,
    values: &'a BTreeMap<String, f64>,
    mut vector: [f64; MAX_JOINTS],
) -> Result<[f64; MAX_JOINTS], &'a str> {
    for (joint, &value) in values {
        let index = chain
            .variables()
            .iter()
            .position(|v| &v.name == joint)
            .ok_or(joint.as_str())?;
        vector[index] = value;
    }
    Ok(vector)
}
