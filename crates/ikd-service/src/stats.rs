//! Per-instance counters and a latency histogram: fixed-size, so recording a request on the
//! hot path allocates nothing; the server logs and resets a window of them periodically.

use ikd_wire::codes::status;

/// Sub-buckets per power of two: quantiles are within 1/8 (12.5 %) of the true value.
const SUB_BUCKETS: u32 = 8;
const SUB_BITS: u32 = SUB_BUCKETS.trailing_zeros();
/// Buckets for every u64 value: the exact values below `SUB_BUCKETS`, then eight per octave.
const BUCKETS: usize = ((64 - SUB_BITS + 1) * SUB_BUCKETS) as usize;

/// Log-linear histogram of nanosecond durations.
#[derive(Debug, Clone)]
pub struct Histogram {
    counts: [u64; BUCKETS],
    count: u64,
    max: u64,
}

impl Default for Histogram {
    fn default() -> Self {
        Self {
            counts: [0; BUCKETS],
            count: 0,
            max: 0,
        }
    }
}

fn bucket(value: u64) -> usize {
    if value < u64::from(SUB_BUCKETS) {
        return value as usize;
    }
    let octave = 63 - value.leading_zeros();
    let sub = (value >> (octave - SUB_BITS)) & u64::from(SUB_BUCKETS - 1);
    ((octave - SUB_BITS + 1) * SUB_BUCKETS) as usize + sub as usize
}

/// The smallest value of a bucket.
fn bucket_floor(index: usize) -> u64 {
    let index = index as u64;
    let sub_buckets = u64::from(SUB_BUCKETS);
    if index < sub_buckets {
        return index;
    }
    let octave = index / sub_buckets - 1 + u64::from(SUB_BITS);
    let sub = index % sub_buckets;
    (1 << octave) | (sub << (octave - u64::from(SUB_BITS)))
}

impl Histogram {
    pub fn record(&mut self, value: u64) {
        self.counts[bucket(value)] += 1;
        self.count += 1;
        self.max = self.max.max(value);
    }

    pub fn count(&self) -> u64 {
        self.count
    }

    pub fn max(&self) -> u64 {
        self.max
    }

    /// The q-quantile (0 ≤ q ≤ 1), as the lower edge of its bucket; 0 when empty.
    pub fn quantile(&self, q: f64) -> u64 {
        let rank = ((q * self.count as f64).ceil() as u64).max(1);
        let mut seen = 0;
        for (i, &c) in self.counts.iter().enumerate() {
            seen += c;
            if seen >= rank {
                return bucket_floor(i).min(self.max);
            }
        }
        0
    }
}

/// What an instance has handled: requests per status and their solve times.
#[derive(Debug, Clone, Default)]
pub struct Stats {
    by_status: [u64; status::ALL.len() + 1],
    solve_ns: Histogram,
}

impl Stats {
    pub fn record(&mut self, code: u32, solve_ns: u64) {
        let slot = (code as usize).min(status::ALL.len());
        self.by_status[slot] += 1;
        self.solve_ns.record(solve_ns);
    }

    pub fn requests(&self) -> u64 {
        self.solve_ns.count()
    }

    pub fn ok(&self) -> u64 {
        self.by_status[status::OK as usize]
    }

    /// Requests refused with `code` (codes this version does not define share one slot).
    pub fn with_status(&self, code: u32) -> u64 {
        self.by_status[(code as usize).min(status::ALL.len())]
    }

    pub fn solve_ns(&self) -> &Histogram {
        &self.solve_ns
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buckets_are_monotonic_and_tile_the_range() {
        let mut last = 0;
        for v in (0..5000u64).chain([u64::MAX / 3, u64::MAX]) {
            let b = bucket(v);
            assert!(b >= last && b < BUCKETS, "{v}");
            assert!(bucket_floor(b) <= v && v - bucket_floor(b) <= v / 8, "{v}");
            last = b;
        }
    }

    #[test]
    fn quantiles_are_within_an_eighth() {
        let mut h = Histogram::default();
        for v in 1..=1000u64 {
            h.record(v * 1000);
        }
        let p50 = h.quantile(0.5) as f64;
        assert!((p50 - 500_000.0).abs() <= 500_000.0 / 8.0, "{p50}");
        let p99 = h.quantile(0.99) as f64;
        assert!((p99 - 990_000.0).abs() <= 990_000.0 / 8.0, "{p99}");
        assert_eq!(h.max(), 1_000_000);
        assert_eq!(Histogram::default().quantile(0.5), 0);
    }

    #[test]
    fn stats_count_by_status() {
        let mut s = Stats::default();
        s.record(status::OK, 10);
        s.record(status::NON_FINITE, 20);
        s.record(999, 5);
        assert_eq!((s.requests(), s.ok()), (3, 1));
        assert_eq!(s.with_status(status::NON_FINITE), 1);
        assert_eq!(s.with_status(12345), 1);
    }
}
