//! The singular-region policy of METHOD.md: inside the region σ̂ < ε, damping and weighting
//! rise smoothly from their outside values (λ = 0, w = 1) so that δq is continuous at σ̂ = ε.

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
