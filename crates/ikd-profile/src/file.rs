//! The TOML schema of `profile.toml`. Unknown keys are errors (serde's `deny_unknown_fields`),
//! so a misspelt setting never silently falls back to a default.

use serde::Deserialize;
use std::collections::BTreeMap;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProfileFile {
    /// Human-readable description (shown by `ikd describe`).
    #[serde(default)]
    pub description: String,
    /// URDF file, relative to the profile's folder.
    pub urdf: String,
    pub base: Option<String>,
    pub tip: Option<String>,
    /// Task components, e.g. `["lin x base", "ang z tool"]`; default: the full base twist.
    pub task: Option<Vec<String>>,
    /// The robot's control rate; its period is the default δt of a step.
    pub rate_hz: f64,
    #[serde(default)]
    pub solver: SolverSection,
    /// Per-joint overrides of the URDF limits, keyed by joint name.
    #[serde(default)]
    pub limits: BTreeMap<String, LimitOverride>,
    #[serde(default)]
    pub redundancy: RedundancySection,
}

/// Joint weights and null-space objectives (all off when absent).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RedundancySection {
    /// How readily each joint moves, keyed by joint name (joints not named: 1).
    pub joint_weights: Option<BTreeMap<String, f64>>,
    /// Gain (1/s) of joint-limit avoidance in the null space.
    pub limit_avoidance: Option<f64>,
    /// A posture the null space pulls towards, keyed by joint name (joints not named: the
    /// middle of their range, 0 for a continuous joint).
    pub posture: Option<BTreeMap<String, f64>>,
    /// Gain (1/s) of the pull towards `posture` (default 1).
    pub posture_gain: Option<f64>,
}

/// Default step settings. Damping: `lambda` (fixed) or `lambda_max` (region law). Weighting:
/// `weights` (fixed W) or `w_min` with `weighted` components (region law).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSection {
    /// `pinv`, `dls` or `wdls`.
    pub mode: Option<String>,
    pub epsilon: Option<f64>,
    pub lambda: Option<f64>,
    pub lambda_max: Option<f64>,
    pub weights: Option<Vec<f64>>,
    pub w_min: Option<f64>,
    /// Task components (as written in `task`) whose weight follows the region law.
    pub weighted: Option<Vec<String>>,
    /// `exact` (smallest singular value) or `abs_cos <joint name>`.
    pub sigma_hat: Option<String>,
    pub rank_tolerance: Option<f64>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitOverride {
    pub lower: Option<f64>,
    pub upper: Option<f64>,
    pub velocity: Option<f64>,
}
