//! The joint drives: independent proportional position servos of valve-controlled hydraulic
//! actuators, the usual controller for hydraulic arms and the one of the paper's TR400.
//!
//! Each joint follows its reference with `q̇ = K (q_ref − q)`, K being the closed-loop
//! bandwidth (18 rad/s on the TR400). The valve's flow limit caps the speed at the joint's
//! `max_speed`; an optional first-order valve lag and a dead band (spool overlap) can be added.
//! The servos are integrated at a finer step than the control period, as the analogue loop
//! of a real drive runs continuously between two set-points. End stops are mechanical: a joint
//! that reaches one stops there with zero speed, and each new contact is counted.

use serde::Deserialize;

/// The drive parameters shared by all joints, except the per-joint speed limit.
#[derive(Debug, Clone, PartialEq)]
pub struct ServoParams {
    /// Closed-loop bandwidth K in rad/s: the proportional gain from position error to speed.
    pub bandwidth: f64,
    /// Flow-limited speed of each joint (rad/s or m/s).
    pub max_speed: Vec<f64>,
    /// Valve time constant τ in seconds (first-order lag of the flow); 0 for none.
    pub valve_time_constant: f64,
    /// Position error (rad) below which the valve gives no flow; 0 for none.
    pub dead_band: f64,
    /// Rate of the internal integration, in Hz (well above the control rate).
    pub internal_rate_hz: f64,
}

/// The `[servo]` table of a scenario. Speed limits default to the robot profile's velocity
/// limits: the drive and the solver then agree on what a joint can do.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoSection {
    #[serde(default = "ServoSection::default_bandwidth")]
    pub bandwidth: f64,
    pub max_speed: Option<Vec<f64>>,
    #[serde(default)]
    pub valve_time_constant: f64,
    #[serde(default)]
    pub dead_band: f64,
    #[serde(default = "ServoSection::default_internal_rate")]
    pub internal_rate_hz: f64,
}

impl ServoSection {
    /// The TR400's bandwidth (the paper's 18 rad/s).
    fn default_bandwidth() -> f64 {
        18.0
    }
    fn default_internal_rate() -> f64 {
        1000.0
    }
}

impl Default for ServoSection {
    fn default() -> Self {
        Self {
            bandwidth: Self::default_bandwidth(),
            max_speed: None,
            valve_time_constant: 0.0,
            dead_band: 0.0,
            internal_rate_hz: Self::default_internal_rate(),
        }
    }
}

/// The state of all joint drives.
#[derive(Debug, Clone)]
pub struct Servos {
    params: ServoParams,
    /// Mechanical end stops per joint; `None` for a joint without any.
    stops: Vec<Option<(f64, f64)>>,
    q: Vec<f64>,
    speed: Vec<f64>,
    on_stop: Vec<bool>,
    limit_hits: usize,
}

impl Servos {
    /// Drives at rest at `q`. `stops` and `params.max_speed` have one entry per joint.
    pub fn new(params: ServoParams, stops: Vec<Option<(f64, f64)>>, q: &[f64]) -> Self {
        assert_eq!(params.max_speed.len(), q.len());
        assert_eq!(stops.len(), q.len());
        let n = q.len();
        Self {
            params,
            stops,
            q: q.to_vec(),
            speed: vec![0.0; n],
            on_stop: vec![false; n],
            limit_hits: 0,
        }
    }

    /// Joint positions, as the robot's encoders read them.
    pub fn q(&self) -> &[f64] {
        &self.q
    }
    /// Joint speeds (the actual flow), rad/s.
    pub fn speed(&self) -> &[f64] {
        &self.speed
    }
    /// Number of times a joint ran into an end stop so far.
    pub fn limit_hits(&self) -> usize {
        self.limit_hits
    }

    /// Moves `q_ref` into the end stops: a reference beyond a stop cannot be reached, and the
    /// servo would keep pushing against the stop.
    pub fn clamp_reference(&self, q_ref: &mut [f64]) {
        for (r, stop) in q_ref.iter_mut().zip(&self.stops) {
            if let Some((lower, upper)) = stop {
                *r = r.clamp(*lower, *upper);
            }
        }
    }

    /// Runs the drives for `duration` seconds towards the constant reference `q_ref`.
    pub fn advance(&mut self, q_ref: &[f64], duration: f64) {
        let substeps = (duration * self.params.internal_rate_hz).ceil().max(1.0) as usize;
        let h = duration / substeps as f64;
        // Exact discretisation of the first-order lag, stable for any τ ≥ 0.
        let lag = if self.params.valve_time_constant > 0.0 {
            1.0 - (-h / self.params.valve_time_constant).exp()
        } else {
            1.0
        };
        for _ in 0..substeps {
            for (j, target) in q_ref.iter().enumerate() {
                let demand = self.flow_demand(j, target - self.q[j]);
                self.speed[j] += lag * (demand - self.speed[j]);
                self.q[j] += self.speed[j] * h;
                self.apply_stop(j);
            }
        }
    }

    /// The speed the valve opens for a position error: proportional outside the dead band,
    /// saturated at the flow limit.
    fn flow_demand(&self, joint: usize, error: f64) -> f64 {
        let effective = (error.abs() - self.params.dead_band).max(0.0) * error.signum();
        let limit = self.params.max_speed[joint];
        (self.params.bandwidth * effective).clamp(-limit, limit)
    }

    fn apply_stop(&mut self, joint: usize) {
        let Some((lower, upper)) = self.stops[joint] else {
            return;
        };
        let q = self.q[joint];
        if q <= lower || q >= upper {
            self.q[joint] = q.clamp(lower, upper);
            self.speed[joint] = 0.0;
            if !self.on_stop[joint] {
                self.limit_hits += 1;
            }
            self.on_stop[joint] = true;
        } else {
            self.on_stop[joint] = false;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(max_speed: f64) -> ServoParams {
        ServoParams {
            bandwidth: 18.0,
            max_speed: vec![max_speed],
            valve_time_constant: 0.0,
            dead_band: 0.0,
            internal_rate_hz: 1000.0,
        }
    }

    #[test]
    fn small_step_decays_with_the_bandwidth() {
        let mut s = Servos::new(params(10.0), vec![None], &[0.0]);
        // After one time constant 1/K the error has fallen to e⁻¹ (Euler at 1 kHz: within 1 %).
        s.advance(&[0.01], 1.0 / 18.0);
        let remaining = (0.01 - s.q()[0]) / 0.01;
        assert!((remaining - (-1.0f64).exp()).abs() < 0.01, "{remaining}");
    }

    #[test]
    fn large_step_is_flow_limited() {
        let mut s = Servos::new(params(0.5), vec![None], &[0.0]);
        s.advance(&[1.0], 0.1);
        assert!((s.q()[0] - 0.05).abs() < 1e-12);
        assert_eq!(s.speed()[0], 0.5);
    }

    #[test]
    fn end_stop_holds_and_counts_each_contact_once() {
        let mut s = Servos::new(params(1.0), vec![Some((-0.1, 0.1))], &[0.0]);
        s.advance(&[1.0], 0.5);
        assert_eq!(s.q()[0], 0.1);
        assert_eq!(s.speed()[0], 0.0);
        assert_eq!(s.limit_hits(), 1);
        s.advance(&[1.0], 0.5);
        assert_eq!(s.limit_hits(), 1);
        s.advance(&[-1.0], 0.5);
        assert_eq!(s.limit_hits(), 2);
    }

    #[test]
    fn dead_band_leaves_a_small_error_alone() {
        let mut p = params(1.0);
        p.dead_band = 0.01;
        let mut s = Servos::new(p, vec![None], &[0.0]);
        s.advance(&[0.005], 1.0);
        assert_eq!(s.q()[0], 0.0);
        s.advance(&[0.05], 2.0);
        assert!((s.q()[0] - 0.04).abs() < 1e-6);
    }

    #[test]
    fn valve_lag_delays_the_flow() {
        let mut p = params(10.0);
        p.valve_time_constant = 0.05;
        let mut s = Servos::new(p, vec![None], &[0.0]);
        s.advance(&[0.1], 0.01);
        // Without lag the speed would be K·e = 1.8 rad/s at once; after τ/5 the valve is
        // still opening (≈ 1 − e^(−1/5) of the way).
        assert!(s.speed()[0] < 0.5 * 1.8, "{}", s.speed()[0]);
        assert!(s.speed()[0] > 0.0);
    }

    #[test]
    fn reference_is_clamped_into_the_stops() {
        let s = Servos::new(params(1.0), vec![Some((-0.1, 0.1))], &[0.0]);
        let mut r = [0.3];
        s.clamp_reference(&mut r);
        assert_eq!(r, [0.1]);
    }
}
