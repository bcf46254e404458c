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
