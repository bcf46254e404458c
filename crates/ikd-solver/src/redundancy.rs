//! Redundancy resolution: joint-space weights and null-space objectives (both off by
//! default, when a step is exactly the plain weighted DLS step).
//!
//! Joint weights w (per joint, > 0) say how readily each joint moves: with D = diag(√w) the
//! step solves for y = D⁻¹δq, i.e. `δq = D (W J D)#λ W δx`, the DLS solution of least
//! Σ δq_j²/w_j. w = 1 everywhere is the plain step, bit for bit.
//!
//! Null-space objectives move the spare degrees of freedom without disturbing the task: their
//! joint increment z (a gradient step of a cost H over δt) is projected with the step's own
//! SVD of W J D, `δq_null = D (I − Σ σᵢ²/(σᵢ² + λ²) ṽᵢṽᵢᵀ) D z`. Outside the singular region
//! (λ = 0) that is the exact projector onto the null space (J δq_null = 0, singular values the
//! pseudo-inverse drops counted as null); inside it, motion along a direction the damped step
//! only partly follows is let through in the same proportion λ²/(σᵢ² + λ²), so the task
//! receives what the damped step leaves of it and no more.

use crate::settings::{all_finite, domain, finite};
use crate::{JointLimits, SolveError, MAX_JOINTS};

/// A posture the null space pulls towards.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Posture {
    /// q_rest (the first n entries).
    pub q_rest: [f64; MAX_JOINTS],
    /// Gain k (1/s): the null-space velocity is −k (q − q_rest).
    pub gain: f64,
}

/// Joint weights and null-space objectives of a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Redundancy {
    /// How readily each joint moves (the first n entries, > 0); `None` for 1 everywhere.
    pub joint_weights: Option<[f64; MAX_JOINTS]>,
    /// Gain k (1/s, ≥ 0; 0 = off) of joint-limit avoidance: the null-space velocity is −k ∇H
    /// with H = −½ Σ ln(1 − sⱼ²), sⱼ the joint's offset from mid-range in half-ranges. ∇H is
    /// 0 at mid-range and grows without bound towards either limit (sⱼ is held to ±0.999),
    /// so the push away from a limit wins over any task motion the null space can absorb.
    /// Continuous joints have no limit to avoid.
    pub limit_avoidance: f64,
    pub posture: Option<Posture>,
}

/// The largest |s| the limit-avoidance gradient is evaluated at: a joint on its bound gets
/// s/(1 − s²) ≈ 500 half-ranges⁻¹, finite.
const MAX_OFFSET: f64 = 0.999;

impl Redundancy {
    /// Nothing: the plain step.
    pub const NONE: Self = Self {
        joint_weights: None,
        limit_avoidance: 0.0,
        posture: None,
    };

    /// Whether any null-space objective is on.
    pub fn has_objective(&self) -> bool {
        self.limit_avoidance > 0.0 || self.posture.is_some_and(|p| p.gain > 0.0)
    }

    /// The weights, 1 where none are given.
    pub fn weights_or_ones(&self) -> [f64; MAX_JOINTS] {
        self.joint_weights.unwrap_or([1.0; MAX_JOINTS])
    }

    pub(crate) fn check_finite(&self, joints: usize) -> Result<(), SolveError> {
        let n = joints.min(MAX_JOINTS);
        if let Some(w) = &self.joint_weights {
            all_finite("joint_weights", &w[..n])?;
        }
        finite("limit_avoidance", None, self.limit_avoidance)?;
        if let Some(p) = &self.posture {
            all_finite("posture", &p.q_rest[..n])?;
            finite("posture_gain", None, p.gain)?;
        }
        Ok(())
    }

    pub(crate) fn check_domains(&self, joints: usize) -> Result<(), SolveError> {
        if let Some(w) = &self.joint_weights {
            for (i, &x) in w[..joints.min(MAX_JOINTS)].iter().enumerate() {
                domain(x > 0.0, "joint_weights", Some(i), x, "> 0")?;
            }
        }
        let k = self.limit_avoidance;
        domain(k >= 0.0, "limit_avoidance", None, k, ">= 0")?;
        if let Some(p) = &self.posture {
            domain(p.gain >= 0.0, "posture_gain", None, p.gain, ">= 0")?;
        }
        Ok(())
    }

    /// D = diag(√w) (first `joints` entries), or `None` for unit weights.
    pub(crate) fn joint_scale(&self, joints: usize) -> Option<[f64; MAX_JOINTS]> {
        self.joint_weights.map(|w| {
            let mut d = [1.0; MAX_JOINTS];
            for (d, w) in d[..joints].iter_mut().zip(&w) {
                *d = w.sqrt();
            }
            d
        })
    }

    /// z, the objectives' joint increment over `dt` before projection, into `out` (n):
    /// −dt (k_limits ∇H(q) + k_posture (q − q_rest)).
    pub(crate) fn objective_step(&self, q: &[f64], limits: &JointLimits, dt: f64, out: &mut [f64]) {
        out.fill(0.0);
        if self.limit_avoidance > 0.0 {
            for ((z, &q), limit) in out.iter_mut().zip(q).zip(limits.joints()) {
                if let Some((lower, upper)) = limit.position {
                    let half = 0.5 * (upper - lower);
                    if half > 0.0 {
                        let s = ((q - 0.5 * (lower + upper)) / half).clamp(-MAX_OFFSET, MAX_OFFSET);
                        *z -= dt * self.limit_avoidance * s / ((1.0 - s * s) * half);
                    }
                }
            }
        }
        if let Some(p) = self.posture.filter(|p| p.gain > 0.0) {
            for ((z, &q), rest) in out.iter_mut().zip(q).zip(&p.q_rest) {
                *z -= dt * p.gain * (q - rest);
            }
        }
    }
}
