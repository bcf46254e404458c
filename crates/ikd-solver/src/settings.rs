use crate::{Posture, Redundancy, SolveError, MAX_JOINTS, MAX_TASK_ROWS};

/// Which solution a step computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Moore–Penrose pseudo-inverse (λ = 0, W = I); singular values at or below
    /// `rank_tolerance · σ₁` are treated as zero.
    Pinv,
    /// Damped least squares with W = I.
    Dls,
    /// Weighted damped least squares.
    Wdls,
}

impl Mode {
    pub fn parse(text: &str) -> Result<Self, SolveError> {
        match text {
            "pinv" => Ok(Mode::Pinv),
            "dls" => Ok(Mode::Dls),
            "wdls" => Ok(Mode::Wdls),
            other => Err(SolveError::UnknownMode(other.to_string())),
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Pinv => "pinv",
            Mode::Dls => "dls",
            Mode::Wdls => "wdls",
        }
    }
}

/// Where λ comes from (DLS and WDLS).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LambdaRule {
    /// λ constant, whatever σ̂.
    Fixed(f64),
    /// λ from the singular-region law with this λmax and the settings' ε.
    Region { lambda_max: f64 },
}

/// Where the diagonal of W comes from (WDLS only).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WeightRule {
    /// W = diag(weights[..m]), constant.
    Fixed([f64; MAX_TASK_ROWS]),
    /// W = I outside the region; the entries marked `variable` follow the weight law with this
    /// w_min inside it.
    Region {
        w_min: f64,
        variable: [bool; MAX_TASK_ROWS],
    },
}

/// The estimator σ̂ of the smallest singular value, which decides whether a step is inside
/// the singular region.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SigmaHat {
    /// The exact smallest singular value of W₀J, W₀ being the weighting outside the region
    /// (the fixed W, or I for a region-weighted task).
    Exact,
    /// `|cos q[joint]|`, the structural estimator of the paper (TR400 wrist: joint 5).
    AbsCosJoint(usize),
}

impl SigmaHat {
    /// σ̂ at `q`: `|cos q[joint]|`, or for [`SigmaHat::Exact`] the value `smallest` computes
    /// (the smallest singular value of W₀J), which is called only then.
    pub fn estimate(self, q: &[f64], smallest: impl FnOnce() -> f64) -> f64 {
        match self {
            SigmaHat::Exact => smallest(),
            SigmaHat::AbsCosJoint(j) => q[j].cos().abs(),
        }
    }
}

/// Everything that chooses a step's λ and W. A profile gives the defaults; a request may
/// override any part.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepSettings {
    pub mode: Mode,
    pub lambda: LambdaRule,
    pub weights: WeightRule,
    /// ε, the size of the singular region (used by the region rules).
    pub epsilon: f64,
    pub sigma_hat: SigmaHat,
    /// Relative threshold below which pinv treats a singular value as zero.
    pub rank_tolerance: f64,
    /// Joint weights and null-space objectives ([`Redundancy::NONE`]: the plain step).
    pub redundancy: Redundancy,
}

impl StepSettings {
    /// Default pseudo-inverse rank threshold, relative to σ₁: far above round-off of a
    /// 6×16 SVD and far below any singular value a real arm controls through.
    pub const DEFAULT_RANK_TOLERANCE: f64 = 1e-9;

    /// Checks every number, so that a step never runs on a setting that would make it
    /// meaningless (negative λ, zero weight, …): first that each is finite
    /// ([`SolveError::NonFinite`]), then that each is in its domain
    /// ([`SolveError::InvalidSetting`]). Checks the values the settings hold, whether or not
    /// the mode uses them.
    pub fn validate(&self, task_rows: usize, joints: usize) -> Result<(), SolveError> {
        self.check_finite(task_rows)?;
        self.check_domains(task_rows, joints)
    }

    /// The first non-finite number these settings hold (weights: the first `task_rows`).
    pub fn check_finite(&self, task_rows: usize) -> Result<(), SolveError> {
        finite("epsilon", None, self.epsilon)?;
        finite("rank_tolerance", None, self.rank_tolerance)?;
        match self.lambda {
            LambdaRule::Fixed(l) => finite("lambda", None, l)?,
            LambdaRule::Region { lambda_max } => finite("lambda_max", None, lambda_max)?,
        }
        match self.weights {
            WeightRule::Fixed(w) => all_finite("weights", &w[..task_rows.min(MAX_TASK_ROWS)])?,
            WeightRule::Region { w_min, .. } => finite("w_min", None, w_min)?,
        }
        self.redundancy.check_finite(MAX_JOINTS)
    }

    /// The first number outside its domain (NaN counts as outside: call
    /// [`StepSettings::check_finite`] first for the finiteness error).
    pub fn check_domains(&self, task_rows: usize, joints: usize) -> Result<(), SolveError> {
        domain(self.epsilon > 0.0, "epsilon", None, self.epsilon, "> 0")?;
        domain(
            self.rank_tolerance >= 0.0,
            "rank_tolerance",
            None,
            self.rank_tolerance,
            ">= 0",
        )?;
        match self.lambda {
            LambdaRule::Fixed(l) => domain(l >= 0.0, "lambda", None, l, ">= 0")?,
            LambdaRule::Region { lambda_max } => {
                domain(lambda_max >= 0.0, "lambda_max", None, lambda_max, ">= 0")?
            }
        }
        match self.weights {
            WeightRule::Fixed(w) => {
                for (i, &x) in w[..task_rows.min(MAX_TASK_ROWS)].iter().enumerate() {
                    domain(x > 0.0, "weights", Some(i), x, "> 0")?;
                }
            }
            WeightRule::Region { w_min, .. } => {
                domain(
                    w_min > 0.0 && w_min <= 1.0,
                    "w_min",
                    None,
                    w_min,
                    "in (0, 1]",
                )?;
            }
        }
        if let SigmaHat::AbsCosJoint(j) = self.sigma_hat {
            let ok = j < joints.min(MAX_JOINTS);
            domain(
                ok,
                "sigma_hat",
                None,
                j as f64,
                "the index of a joint of the chain",
            )?;
        }
        self.redundancy.check_domains(joints)
    }

    /// W₀, the weighting outside the singular region, which σ̂ is measured with: the first
    /// `rows` entries of the fixed W of a WDLS step, otherwise 1 (every entry past `rows` is 1).
    pub fn base_weights(&self, rows: usize) -> [f64; MAX_TASK_ROWS] {
        let mut weights = [1.0; MAX_TASK_ROWS];
        if let (Mode::Wdls, WeightRule::Fixed(w)) = (self.mode, self.weights) {
            weights[..rows].copy_from_slice(&w[..rows]);
        }
        weights
    }

    /// Whether any part of the step depends on the singular region.
    pub fn uses_region(&self) -> bool {
        match self.mode {
            Mode::Pinv => false,
            Mode::Dls => matches!(self.lambda, LambdaRule::Region { .. }),
            Mode::Wdls => {
                matches!(self.lambda, LambdaRule::Region { .. })
                    || matches!(self.weights, WeightRule::Region { .. })
            }
        }
    }
}

/// Per-call changes to a robot's default [`StepSettings`] (from a CLI flag or a wire
/// request). `None` keeps the default.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Overrides {
    pub mode: Option<Mode>,
    /// Fixed damping λ (no region law for λ).
    pub lambda: Option<f64>,
    /// Region damping with this λmax.
    pub lambda_max: Option<f64>,
    pub epsilon: Option<f64>,
    /// Region weighting with this w_min (on `weighted`, or the default's variable entries).
    pub w_min: Option<f64>,
    /// Fixed W = diag(weights) (no region law for W).
    pub weights: Option<[f64; MAX_TASK_ROWS]>,
    /// Which task rows the region weighting varies.
    pub weighted: Option<[bool; MAX_TASK_ROWS]>,
    /// Joint weights (how readily each joint moves).
    pub joint_weights: Option<[f64; MAX_JOINTS]>,
    /// Gain of joint-limit avoidance in the null space (0 turns it off).
    pub limit_avoidance: Option<f64>,
    /// A posture target and its gain for the null space.
    pub posture: Option<Posture>,
}

impl Overrides {
    /// The first non-finite value these overrides give (every given value, used by the mode
    /// or not; weights: the first `task_rows`).
    pub fn check_finite(&self, task_rows: usize) -> Result<(), SolveError> {
        let scalars = [
            ("lambda", self.lambda),
            ("lambda_max", self.lambda_max),
            ("epsilon", self.epsilon),
            ("w_min", self.w_min),
        ];
        for (what, value) in scalars {
            if let Some(v) = value {
                finite(what, None, v)?;
            }
        }
        if let Some(w) = &self.weights {
            all_finite("weights", &w[..task_rows.min(MAX_TASK_ROWS)])?;
        }
        let redundancy = Redundancy {
            joint_weights: self.joint_weights,
            limit_avoidance: self.limit_avoidance.unwrap_or(0.0),
            posture: self.posture,
        };
        redundancy.check_finite(MAX_JOINTS)
    }

    /// Refuses overrides that exclude each other: a fixed and a singular-region value of the
    /// same quantity.
    pub fn check_conflicts(&self) -> Result<(), SolveError> {
        let conflict = |a, b| Err(SolveError::Conflict { a, b });
        if self.lambda.is_some() && self.lambda_max.is_some() {
            return conflict("lambda", "lambda_max");
        }
        if self.weights.is_some() && self.w_min.is_some() {
            return conflict("weights", "w_min");
        }
        if self.weights.is_some() && self.weighted.is_some() {
            return conflict("weights", "weighted");
        }
        Ok(())
    }

    /// The settings `defaults` with these overrides applied. Asking for weights (fixed or
    /// variable) without naming a mode selects WDLS, since only WDLS uses them; fixed and
    /// region variants of the same quantity exclude each other ([`SolveError::Conflict`]).
    /// Numbers are not checked here: [`crate::Solver::step`] (or
    /// [`crate::Solver::resolve`], which checks everything in order) does that.
    pub fn apply(&self, defaults: &StepSettings) -> Result<StepSettings, SolveError> {
        self.check_conflicts()?;
        Ok(self.merge(defaults))
    }

    /// [`Overrides::apply`] without the conflict check (a later override wins).
    pub(crate) fn merge(&self, defaults: &StepSettings) -> StepSettings {
        let mut s = *defaults;
        let wants_weights =
            self.weights.is_some() || self.w_min.is_some() || self.weighted.is_some();
        s.mode = match self.mode {
            Some(mode) => mode,
            None if wants_weights => Mode::Wdls,
            None => s.mode,
        };
        if let Some(l) = self.lambda {
            s.lambda = LambdaRule::Fixed(l);
        }
        if let Some(lambda_max) = self.lambda_max {
            s.lambda = LambdaRule::Region { lambda_max };
        }
        if let Some(e) = self.epsilon {
            s.epsilon = e;
        }
        if let Some(w) = self.weights {
            s.weights = WeightRule::Fixed(w);
        }
        if self.w_min.is_some() || self.weighted.is_some() {
            let (default_w_min, default_mask) = match defaults.weights {
                WeightRule::Region { w_min, variable } => (w_min, variable),
                WeightRule::Fixed(_) => (1.0, [false; MAX_TASK_ROWS]),
            };
            s.weights = WeightRule::Region {
                w_min: self.w_min.unwrap_or(default_w_min),
                variable: self.weighted.unwrap_or(default_mask),
            };
        }
        if let Some(w) = self.joint_weights {
            s.redundancy.joint_weights = Some(w);
        }
        if let Some(k) = self.limit_avoidance {
            s.redundancy.limit_avoidance = k;
        }
        if let Some(p) = self.posture {
            s.redundancy.posture = Some(p);
        }
        s
    }
}

pub(crate) fn finite(
    what: &'static str,
    index: Option<usize>,
    value: f64,
) -> Result<(), SolveError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(SolveError::NonFinite { what, index, value })
    }
}

/// Whether every value is finite: a multiply and an add per value, no branch, so that the
/// common case costs a few instructions and only a failure searches for the first offender.
pub(crate) fn every_finite(values: &[f64]) -> bool {
    finite_probe(values) == 0.0
}

/// Σ x·0 over `values`: ±0 when every value is finite, NaN otherwise (∞·0 and NaN·0 are
/// NaN, and NaN stays NaN through every addition). One multiply, its load folded in, and one
/// add per value: the exponent test it replaces (and, compare, or on the bits) took four scalar
/// instructions per value, as the compiler vectorises neither at lengths of six.
#[inline]
fn finite_probe(values: &[f64]) -> f64 {
    values.iter().fold(0.0, |sum, x| sum + x * 0.0)
}

/// `lanes[i] += values[i]·0`: [`finite_probe`] kept lane by lane, for a caller that probes
/// several arrays and adds the lanes at the end, so that no addition waits on more than a few
/// others.
#[inline]
pub(crate) fn add_finite_probes(lanes: &mut [f64], values: &[f64]) {
    lanes
        .iter_mut()
        .zip(values)
        .for_each(|(lane, x)| *lane += x * 0.0);
}

/// The first non-finite entry of `values`, named `what[i]`.
pub(crate) fn all_finite(what: &'static str, values: &[f64]) -> Result<(), SolveError> {
    if every_finite(values) {
        return Ok(());
    }
    values
        .iter()
        .enumerate()
        .try_for_each(|(i, &v)| finite(what, Some(i), v))
}

pub(crate) fn domain(
    ok: bool,
    setting: &'static str,
    index: Option<usize>,
    value: f64,
    rule: &'static str,
) -> Result<(), SolveError> {
    if ok {
        Ok(())
    } else {
        Err(SolveError::InvalidSetting {
            setting,
            index,
            value,
            rule,
        })
    }
}
