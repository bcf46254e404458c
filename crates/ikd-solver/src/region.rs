//! The singular-region policy of docs/method.md: inside the region σ̂ < ε, damping and weighting
//! rise smoothly from their outside values (λ = 0, w = 1) so that δq is continuous at σ̂ = ε.
//! [`Policy::choose`] applies these laws (or the fixed λ and W) to a step's settings.

use crate::{LambdaRule, Mode, StepSettings, WeightRule, MAX_TASK_ROWS};

/// What the policy stage chose for one step from its settings and σ̂: the damping and the
/// task weighting the step's δq is solved with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Policy {
    /// The estimate σ̂ of the smallest singular value it was chosen at.
    pub sigma_hat: f64,
    /// Whether σ̂ < ε and the settings use the region.
    pub in_region: bool,
    /// The damping λ (0 for the pseudo-inverse).
    pub lambda: f64,
    /// The diagonal of W: the first m entries; the others are 1.
    pub weights: [f64; MAX_TASK_ROWS],
    /// Whether W differs from W₀ ([`StepSettings::base_weights`]), so that W(σ̂)J has to be
    /// decomposed again.
    pub reweighted: bool,
}

impl Policy {
    /// λ and W at `sigma_hat` for a task of `rows` rows: the fixed values of the settings, or
    /// [`damping`] and [`weight`] (on the rows marked variable) for their region rules.
    pub fn choose(settings: &StepSettings, sigma_hat: f64, rows: usize) -> Self {
        let lambda = match (settings.mode, settings.lambda) {
            (Mode::Pinv, _) => 0.0,
            (_, LambdaRule::Fixed(l)) => l,
            (_, LambdaRule::Region { lambda_max }) => {
                damping(sigma_hat, settings.epsilon, lambda_max)
            }
        };
        let mut weights = settings.base_weights(rows);
        let mut reweighted = false;
        if let (Mode::Wdls, WeightRule::Region { w_min, variable }) =
            (settings.mode, settings.weights)
        {
            let w = weight(sigma_hat, settings.epsilon, w_min);
            if w != 1.0 {
                for (weight, _) in weights[..rows].iter_mut().zip(variable).filter(|(_, v)| *v) {
                    *weight = w;
                }
                reweighted = true;
            }
        }
        Self {
            sigma_hat,
            in_region: settings.uses_region() && sigma_hat < settings.epsilon,
            lambda,
            weights,
            reweighted,
        }
    }

    /// The same policy with λ and W's departure from W₀ scaled by `factor` (in [0, 1]): pose
    /// IK fades both as its error falls, so that its last iterations converge quadratically
    /// in every task component, a row weighted down in the region too.
    pub fn faded(mut self, settings: &StepSettings, rows: usize, factor: f64) -> Self {
        self.lambda *= factor;
        if self.reweighted {
            let base = settings.base_weights(rows);
            for (w, b) in self.weights[..rows].iter_mut().zip(&base[..rows]) {
                *w = b + (*w - b) * factor;
            }
        }
        self
    }
}

/// How deep inside the region σ̂ is: 0 at and beyond the boundary, 1 at σ̂ = 0.
/// `1 − (σ̂/ε)²`, the common factor of both laws.
pub fn depth(sigma_hat: f64, epsilon: f64) -> f64 {
    if sigma_hat >= epsilon {
        0.0
    } else {
        1.0 - (sigma_hat / epsilon).powi(2)
    }
}

/// Variable damping: `λ² = (1 − (σ̂/ε)²) λ²max` inside the region, 0 outside.
pub fn damping(sigma_hat: f64, epsilon: f64, lambda_max: f64) -> f64 {
    lambda_max * depth(sigma_hat, epsilon).sqrt()
}

/// Variable weight: `(w − 1)² = (1 − (σ̂/ε)²)(w_min − 1)²` with w between w_min and 1.
/// Written as `w_min + (1 − w_min)(1 − √depth)` so that it lands exactly on w_min at the
/// singularity and exactly on 1 outside.
pub fn weight(sigma_hat: f64, epsilon: f64, w_min: f64) -> f64 {
    let d = depth(sigma_hat, epsilon);
    if d == 0.0 {
        1.0
    } else {
        w_min + (1.0 - w_min) * (1.0 - d.sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::tr400_settings;
    use crate::SigmaHat;

    #[test]
    fn outside_the_region_nothing_is_damped_or_weighted() {
        let p = Policy::choose(&tr400_settings(), 0.5, 5);
        assert_eq!((p.lambda, p.reweighted, p.in_region), (0.0, false, false));
        assert_eq!(p.weights, [1.0; MAX_TASK_ROWS]);
    }

    #[test]
    fn at_the_singularity_damping_and_weight_reach_their_extremes() {
        let p = Policy::choose(&tr400_settings(), 0.0, 5);
        assert!((p.lambda - 0.15).abs() < 1e-15 && p.reweighted && p.in_region);
        assert!((p.weights[3] - 0.01).abs() < 1e-15);
        assert_eq!(p.weights[..3], [1.0; 3]);
    }

    #[test]
    fn sigma_hat_follows_the_estimator() {
        let s = tr400_settings();
        let q = [0.0, 0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_3];
        let structural = s
            .sigma_hat
            .estimate(&q, || unreachable!("no SVD for |cos q5|"));
        assert!((structural - 0.5).abs() < 1e-12);
        assert_eq!(SigmaHat::Exact.estimate(&q, || 0.25), 0.25);
    }

    #[test]
    fn laws_meet_their_outside_values_at_the_boundary() {
        assert_eq!(damping(0.2, 0.2, 0.15), 0.0);
        assert_eq!(weight(0.2, 0.2, 0.01), 1.0);
        assert_eq!(damping(0.5, 0.2, 0.15), 0.0);
        assert_eq!(weight(0.5, 0.2, 0.01), 1.0);
    }

    #[test]
    fn laws_reach_their_extremes_at_the_singularity() {
        assert!((damping(0.0, 0.2, 0.15) - 0.15).abs() < 1e-15);
        assert!((weight(0.0, 0.2, 0.01) - 0.01).abs() < 1e-15);
    }

    #[test]
    fn laws_satisfy_the_squared_forms() {
        for i in 0..200 {
            let s = 0.2 * f64::from(i) / 200.0;
            let lam = damping(s, 0.2, 0.15);
            assert!((lam * lam - (1.0 - (s / 0.2).powi(2)) * 0.15f64.powi(2)).abs() < 1e-15);
            let w = weight(s, 0.2, 0.1);
            assert!(((w - 1.0).powi(2) - (1.0 - (s / 0.2).powi(2)) * 0.81).abs() < 1e-14);
            assert!((0.1..=1.0).contains(&w));
        }
    }
}
