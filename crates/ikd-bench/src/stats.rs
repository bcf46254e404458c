//! Order statistics of latency samples. The suite reports medians and tails, never means
//! alone: on a shared two-core machine a mean is dominated by the few samples a preemption
//! hit, while the median shows the typical cost and p99/p99.9 show how bad the bad ones get.

use serde::Serialize;

/// Summary of a set of nanosecond samples (nearest-rank quantiles).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Summary {
    pub count: usize,
    pub min_ns: u64,
    pub p50_ns: u64,
    pub p90_ns: u64,
    pub p99_ns: u64,
    pub p999_ns: u64,
    pub max_ns: u64,
    pub mean_ns: f64,
}

/// The q-quantile (0 < q ≤ 1) of sorted samples by nearest rank: the smallest sample with at
/// least q of all samples at or below it, so it is always a measured value.
pub fn quantile(sorted: &[u64], q: f64) -> u64 {
    if sorted.is_empty() {
        return 0;
    }
    let rank = (q * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

impl Summary {
    /// Summarises `samples` (sorted in place). An empty set gives all zeros.
    pub fn of(samples: &mut [u64]) -> Self {
        if samples.is_empty() {
            return Self::default();
        }
        samples.sort_unstable();
        let total: u128 = samples.iter().map(|&s| u128::from(s)).sum();
        Self {
            count: samples.len(),
            min_ns: samples[0],
            p50_ns: quantile(samples, 0.5),
            p90_ns: quantile(samples, 0.9),
            p99_ns: quantile(samples, 0.99),
            p999_ns: quantile(samples, 0.999),
            max_ns: samples[samples.len() - 1],
            mean_ns: total as f64 / samples.len() as f64,
        }
    }
}

/// Percentiles of the distribution curves (plots): the body, then ever finer into the tail.
const CURVE_PERCENTILES: [f64; 14] = [
    1.0, 10.0, 25.0, 50.0, 75.0, 90.0, 95.0, 99.0, 99.5, 99.9, 99.95, 99.99, 99.999, 100.0,
];

/// `[percentile, value]` points of sorted samples (empty for no samples).
pub fn curve(sorted: &[u64]) -> Vec<[f64; 2]> {
    if sorted.is_empty() {
        return Vec::new();
    }
    CURVE_PERCENTILES
        .iter()
        .map(|&p| [p, quantile(sorted, p / 100.0) as f64])
        .collect()
}

/// `a / b` for reporting ratios; `None` when the baseline is zero (nothing was measured).
pub fn ratio(a: u64, b: u64) -> Option<f64> {
    (b > 0).then(|| a as f64 / b as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_quantiles() {
        let mut v: Vec<u64> = (1..=1000).rev().collect();
        let s = Summary::of(&mut v);
        assert_eq!(
            (s.min_ns, s.p50_ns, s.p99_ns, s.p999_ns, s.max_ns),
            (1, 500, 990, 999, 1000)
        );
        assert_eq!(s.count, 1000);
        assert!((s.mean_ns - 500.5).abs() < 1e-12);
        assert_eq!(quantile(&[7], 0.999), 7);
        assert_eq!(Summary::of(&mut []), Summary::default());
    }

    #[test]
    fn ratio_of_zero_baseline_is_none() {
        assert_eq!(ratio(3, 0), None);
        assert_eq!(ratio(3, 2), Some(1.5));
    }
}
