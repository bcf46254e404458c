//! What the server knows of when each endpoint's next request comes. A controller steps its
//! robot at a fixed rate (1 kHz, say), far longer than the server's poll window after a
//! request, so without this every step would find the server asleep and pay a wake-up (tens
//! of µs on a VM) plus cold caches. An endpoint whose requests keep arriving a steady period
//! apart is *anticipated*: the server sleeps until shortly before its next request is due and
//! polls it directly until shortly after (its window), so a periodic controller gets close to
//! back-to-back latency for a bounded CPU share (about one lead of polling per period).
//!
//! Anticipation is only an optimisation: a request outside its window is found as any other
//! (notification, sweep), and an expected request that does not come ends the anticipation
//! until the endpoint is periodic again, so an irregular or departed client costs no spinning.
//! All state is fixed-size, kept per endpoint: nothing here allocates.

use std::time::{Duration, Instant};

/// Consecutive intervals that must agree before an endpoint is anticipated: one agreeing
/// interval could be chance, three in a row are a schedule.
const REGULAR: u32 = 3;

/// An interval agrees with the estimated period when it is within this share of it (or within
/// the lead, if that is larger): a controller's own wake-up jitter, plus the server's when it
/// found the request after a wake-up, must not break the pattern.
const TOLERANCE_DIVISOR: u32 = 16;

/// Periods shorter than this many leads are not anticipated: the window would cover most of
/// the period, and the poll window after each request already covers such clients.
const MIN_PERIOD_LEADS: u32 = 4;

/// One endpoint's request timing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Cadence {
    /// When its last request arrived, as far as the loop can tell (the phase of the period).
    last: Option<Instant>,
    /// When its last request was found (the start of its poll window).
    found: Option<Instant>,
    /// The estimated period between its requests (zero: none yet).
    period: Duration,
    /// Consecutive intervals that agreed with `period`.
    regular: u32,
}

impl Cadence {
    /// Records requests found at `found` that arrived at about `now` (one batch counts once:
    /// several requests answered together are one arrival).
    pub fn arrived(&mut self, now: Instant, found: Instant, lead: Duration) {
        self.found = Some(found);
        if let Some(last) = self.last {
            let interval = now.saturating_duration_since(last);
            let tolerance = lead.max(self.period / TOLERANCE_DIVISOR);
            if self.period.abs_diff(interval) <= tolerance && !self.period.is_zero() {
                self.regular = self.regular.saturating_add(1);
                // Follows a slowly drifting clock; one outlier moves it by an eighth.
                self.period = (self.period * 7 + interval) / 8;
            } else {
                self.period = interval;
                self.regular = 0;
            }
        }
        self.last = Some(now);
    }

    /// When the next request is expected, if this endpoint is anticipated with `lead`.
    pub fn due(&self, lead: Duration) -> Option<Instant> {
        let periodic = self.regular >= REGULAR && self.period >= lead * MIN_PERIOD_LEADS;
        match self.last {
            Some(last) if periodic && !lead.is_zero() => Some(last + self.period),
            _ => None,
        }
    }

    /// Whether a request was found within `window` before `now`.
    pub fn recent(&self, now: Instant, window: Duration) -> bool {
        self.found
            .is_some_and(|found| now.saturating_duration_since(found) < window)
    }

    /// The expected request did not come in its window: no anticipation until the requests
    /// are periodic again.
    pub fn missed(&mut self) {
        self.regular = 0;
    }
}

/// Where an endpoint stands at one moment of the serving loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Watch {
    /// Poll it directly now: inside its anticipation window, or (not anticipated) asked
    /// within the poll window.
    Poll,
    /// Anticipated: its window opens at this time.
    Opens(Instant),
    /// Nothing expected: its requests are found through notifications and sweeps.
    Idle,
}

impl Cadence {
    /// What the loop should do about this endpoint at `now` (and records a missed window).
    pub fn watch(&mut self, now: Instant, lead: Duration, spin: Duration) -> Watch {
        match self.due(lead) {
            Some(due) if now + lead < due => Watch::Opens(due - lead),
            Some(due) if now <= due + lead => Watch::Poll,
            Some(_) => {
                self.missed();
                Watch::Idle
            }
            None if self.recent(now, spin) => Watch::Poll,
            None => Watch::Idle,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LEAD: Duration = Duration::from_micros(50);
    const SPIN: Duration = Duration::from_micros(50);
    const MS: Duration = Duration::from_millis(1);

    fn fed(start: Instant, intervals: &[Duration]) -> (Cadence, Instant) {
        let mut c = Cadence::default();
        let mut t = start;
        c.arrived(t, t, LEAD);
        for &i in intervals {
            t += i;
            c.arrived(t, t, LEAD);
        }
        (c, t)
    }

    #[test]
    fn a_steady_period_is_anticipated_once_three_intervals_confirm_it() {
        let start = Instant::now();
        // The first interval proposes the period, the next three confirm it.
        assert_eq!(fed(start, &[MS; 3]).0.due(LEAD), None, "two are not enough");
        let (mut c, t) = fed(start, &[MS; 4]);
        assert_eq!(c.due(LEAD), Some(t + MS));
        assert_eq!(c.watch(t + SPIN, LEAD, SPIN), Watch::Opens(t + MS - LEAD));
        assert_eq!(c.watch(t + MS - LEAD / 2, LEAD, SPIN), Watch::Poll);
        assert_eq!(c.watch(t + MS + LEAD / 2, LEAD, SPIN), Watch::Poll);
    }

    #[test]
    fn jitter_within_tolerance_keeps_it_and_a_missed_window_ends_it() {
        let start = Instant::now();
        let j = Duration::from_micros(30);
        let (mut c, t) = fed(start, &[MS + j, MS - j, MS + j, MS - j, MS]);
        let due = c.due(LEAD).expect("jittered but periodic");
        assert!(due.duration_since(t).abs_diff(MS) < j);
        // Nothing came: the window closes and no more spinning is spent on it.
        assert_eq!(c.watch(due + LEAD * 2, LEAD, SPIN), Watch::Idle);
        assert_eq!(c.due(LEAD), None);
    }

    #[test]
    fn irregular_fast_or_disabled_requests_are_never_anticipated() {
        let start = Instant::now();
        let irregular = [MS, MS * 2, MS / 3, MS, MS * 3, MS / 2, MS];
        assert_eq!(fed(start, &irregular).0.due(LEAD), None);
        // Back to back: the poll window after each request covers it.
        let fast = [Duration::from_micros(4); 10];
        let (mut c, t) = fed(start, &fast);
        assert_eq!(c.due(LEAD), None);
        assert_eq!(c.watch(t + SPIN / 2, LEAD, SPIN), Watch::Poll);
        assert_eq!(c.watch(t + SPIN * 2, LEAD, SPIN), Watch::Idle);
        assert_eq!(fed(start, &[MS; 6]).0.due(Duration::ZERO), None);
    }
}
