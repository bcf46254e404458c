//! λ and W for one configuration, from a robot's step settings and σ̂: the singular-region
//! policy of METHOD.md in the form both the staged ikd pipeline and the peer need. It calls
//! the solver's own region laws (`ikd_solver::region`), so all three compute the same λ and W.

use ikd_solver::{region, LambdaRule, Mode, SigmaHat, StepSettings, WeightRule, MAX_TASK_ROWS};

/// W₀, the weighting outside the singular region (which σ̂ is measured with): the fixed W of
/// a WDLS profile, otherwise I.
pub fn base_weights(settings: &StepSettings) -> [f64; MAX_TASK_ROWS] {
    match (settings.mode, settings.weights) {
        (Mode::Wdls, WeightRule::Fixed(w)) => w,
        _ => [1.0; MAX_TASK_ROWS],
    }
}

/// What the policy chose at one σ̂.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Choice {
    pub lambda: f64,
    pub weights: [f64; MAX_TASK_ROWS],
    /// W differs from W₀, so W J must be decomposed again.
    pub reweighted: bool,
}

/// λ and W at `sigma_hat` for a task of `rows` rows.
pub fn choose(settings: &StepSettings, sigma_hat: f64, rows: usize) -> Choice {
    let lambda = match (settings.mode, settings.lambda) {
        (Mode::Pinv, _) => 0.0,
        (_, LambdaRule::Fixed(l)) => l,
        (_, LambdaRule::Region { lambda_max }) => {
            region::damping(sigma_hat, settings.epsilon, lambda_max)
        }
    };
    let mut weights = base_weights(settings);
    let mut reweighted = false;
    if let (Mode::Wdls, WeightRule::Region { w_min, variable }) = (settings.mode, settings.weights)
    {
        let w = region::weight(sigma_hat, settings.epsilon, w_min);
        if w != 1.0 {
            for (weight, _) in weights[..rows].iter_mut().zip(variable).filter(|(_, v)| *v) {
                *weight = w;
            }
            reweighted = true;
        }
    }
    Choice {
        lambda,
        weights,
        reweighted,
    }
}

/// σ̂ as the settings define it: `|cos q_j|` for the structural estimator, otherwise the
/// smallest singular value of W₀J, which `smallest` computes only when it is needed.
pub fn sigma_hat(settings: &StepSettings, q: &[f64], smallest: impl FnOnce() -> f64) -> f64 {
    match settings.sigma_hat {
        SigmaHat::Exact => smallest(),
        SigmaHat::AbsCosJoint(j) => q[j].cos().abs(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ikd_solver::Mode;

    /// The TR400 profile's settings: WDLS, region damping and weighting on row 3.
    fn tr400_like() -> StepSettings {
        let mut variable = [false; MAX_TASK_ROWS];
        variable[3] = true;
        StepSettings {
            mode: Mode::Wdls,
            lambda: LambdaRule::Region { lambda_max: 0.15 },
            weights: WeightRule::Region {
                w_min: 0.01,
                variable,
            },
            epsilon: 0.2,
            sigma_hat: SigmaHat::AbsCosJoint(4),
            rank_tolerance: StepSettings::DEFAULT_RANK_TOLERANCE,
        }
    }

    #[test]
    fn outside_the_region_nothing_is_damped_or_weighted() {
        let c = choose(&tr400_like(), 0.5, 5);
        assert_eq!((c.lambda, c.reweighted), (0.0, false));
        assert_eq!(c.weights, [1.0; MAX_TASK_ROWS]);
    }

    #[test]
    fn at_the_singularity_damping_and_weight_reach_their_extremes() {
        let c = choose(&tr400_like(), 0.0, 5);
        assert!((c.lambda - 0.15).abs() < 1e-15 && c.reweighted);
        assert!((c.weights[3] - 0.01).abs() < 1e-15);
        assert_eq!(c.weights[..3], [1.0; 3]);
    }

    #[test]
    fn sigma_hat_follows_the_estimator() {
        let s = tr400_like();
        let q = [0.0, 0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_3];
        let structural = sigma_hat(&s, &q, || unreachable!("no SVD for |cos q5|"));
        assert!((structural - 0.5).abs() < 1e-12);
        let exact = StepSettings {
            sigma_hat: SigmaHat::Exact,
            ..s
        };
        assert_eq!(sigma_hat(&exact, &q, || 0.25), 0.25);
    }
}
