//! The commanded task velocity ẋ(t), as an operator's joystick or a sensor would give it:
//! a sequence of segments, compiled into a piecewise-linear function of time plus the
//! periodic segments' sums of sinusoids. Before the first segment and after the last one the
//! command is zero (the stick is released).

use serde::Deserialize;

/// One `[[segment]]` of a scenario. Velocities are in the task's components and frames
/// (m/s, rad/s).
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Segment {
    /// ẋ jumps to `xdot` and holds it: the paper's step command.
    Constant { duration: f64, xdot: Vec<f64> },
    /// ẋ goes linearly from `from` (default: where the previous segment ended) to `to`.
    Ramp {
        duration: f64,
        from: Option<Vec<f64>>,
        to: Vec<f64>,
    },
    /// A joystick-like sequence: the stick moves to each deflection in `rise` seconds
    /// (linearly, as a hand does) and holds it for that move's `hold` seconds.
    Joystick { rise: f64, moves: Vec<StickMove> },
    /// A periodic twist, as a teleoperator tracing circles gives it: ẋ(τ) = Σₖ (cosₖ cos ωₖτ
    /// + sinₖ sin ωₖτ), τ from the segment's start. A ramp after it starts where it ended.
    Harmonic {
        duration: f64,
        terms: Vec<HarmonicTerm>,
    },
}

/// One frequency of a [`Segment::Harmonic`]: ω (rad/s) and the amplitudes of its cosine and
/// sine (each defaults to zero).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HarmonicTerm {
    pub omega: f64,
    pub cos: Option<Vec<f64>>,
    pub sin: Option<Vec<f64>>,
}

/// A harmonic segment compiled: on over [start, end), with each term's (ω, cos, sin)
/// amplitudes filled out to the task's rows.
#[derive(Debug, Clone, PartialEq)]
struct Wave {
    start: f64,
    end: f64,
    terms: Vec<(f64, Vec<f64>, Vec<f64>)>,
}

impl Wave {
    /// Adds ẋ of this wave at time `t` to `out` (nothing outside [start, end)).
    fn add_at(&self, t: f64, out: &mut [f64]) {
        if (self.start..self.end).contains(&t) {
            self.add(t - self.start, out);
        }
    }

    /// Adds the sum of sinusoids at `tau` from the start to `out`.
    fn add(&self, tau: f64, out: &mut [f64]) {
        for (omega, cos, sin) in &self.terms {
            let (s, c) = (omega * tau).sin_cos();
            for (o, (a, b)) in out.iter_mut().zip(cos.iter().zip(sin)) {
                *o += a * c + b * s;
            }
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StickMove {
    pub hold: f64,
    pub xdot: Vec<f64>,
}

/// A corner of the piecewise-linear command. Two knots at the same time make a jump.
#[derive(Debug, Clone, PartialEq)]
struct Knot {
    t: f64,
    xdot: Vec<f64>,
}

/// ẋ(t) for a whole scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Command {
    rows: usize,
    knots: Vec<Knot>,
    /// The harmonic segments, added to the knots' interpolation (which is zero over them).
    waves: Vec<Wave>,
}

impl Command {
    /// Compiles `segments` for a task of `rows` components. The error names the segment at
    /// fault (1-based, as a reader counts `[[segment]]` tables).
    pub fn new(rows: usize, segments: &[Segment]) -> Result<Self, String> {
        let mut knots = vec![Knot {
            t: 0.0,
            xdot: vec![0.0; rows],
        }];
        let mut waves = Vec::new();
        let mut t = 0.0;
        for (i, segment) in segments.iter().enumerate() {
            let at = |what: &str| format!("segment {}: {what}", i + 1);
            let check = |v: &Vec<f64>| -> Result<(), String> {
                if v.len() != rows {
                    return Err(at(&format!(
                        "a velocity has {} entries, the task has {rows} components",
                        v.len()
                    )));
                }
                if v.iter().any(|x| !x.is_finite()) {
                    return Err(at("a velocity is not finite"));
                }
                Ok(())
            };
            let positive = |d: f64, what: &str| -> Result<(), String> {
                if d.is_finite() && d >= 0.0 {
                    Ok(())
                } else {
                    Err(at(&format!("{what} must be >= 0 seconds, not {d}")))
                }
            };
            let mut push = |t: f64, xdot: &Vec<f64>| {
                knots.push(Knot {
                    t,
                    xdot: xdot.clone(),
                })
            };
            match segment {
                Segment::Constant { duration, xdot } => {
                    positive(*duration, "duration")?;
                    check(xdot)?;
                    push(t, xdot);
                    t += duration;
                    push(t, xdot);
                }
                Segment::Ramp { duration, from, to } => {
                    positive(*duration, "duration")?;
                    check(to)?;
                    if let Some(from) = from {
                        check(from)?;
                        push(t, from);
                    }
                    t += duration;
                    push(t, to);
                }
                Segment::Joystick { rise, moves } => {
                    positive(*rise, "rise")?;
                    for m in moves {
                        positive(m.hold, "hold")?;
                        check(&m.xdot)?;
                        t += rise;
                        push(t, &m.xdot);
                        t += m.hold;
                        push(t, &m.xdot);
                    }
                }
                Segment::Harmonic { duration, terms } => {
                    positive(*duration, "duration")?;
                    let zero = vec![0.0; rows];
                    let mut compiled = Vec::new();
                    for term in terms {
                        if !term.omega.is_finite() {
                            return Err(at(&format!("omega must be finite, not {}", term.omega)));
                        }
                        let amplitude = |v: &Option<Vec<f64>>| -> Result<Vec<f64>, String> {
                            v.as_ref()
                                .map_or(Ok(zero.clone()), |v| check(v).map(|()| v.clone()))
                        };
                        compiled.push((term.omega, amplitude(&term.cos)?, amplitude(&term.sin)?));
                    }
                    let wave = Wave {
                        start: t,
                        end: t + duration,
                        terms: compiled,
                    };
                    // The knots are zero over the wave, then jump to where it ended, so that
                    // a following ramp starts there.
                    let mut end = zero.clone();
                    wave.add(*duration, &mut end);
                    push(t, &zero);
                    t += duration;
                    push(t, &zero);
                    push(t, &end);
                    waves.push(wave);
                }
            }
        }
        // Release the stick at the end.
        knots.push(Knot {
            t,
            xdot: vec![0.0; rows],
        });
        Ok(Self { rows, knots, waves })
    }

    /// When the last segment ends.
    pub fn duration(&self) -> f64 {
        self.knots.last().map_or(0.0, |k| k.t)
    }

    /// ẋ(t) into `out` (right-continuous at a jump: a step at t₀ is already on at t₀).
    pub fn xdot_at(&self, t: f64, out: &mut [f64]) {
        assert_eq!(out.len(), self.rows);
        out.fill(0.0);
        let after = self.knots.partition_point(|k| k.t <= t);
        if after > 0 && after < self.knots.len() {
            let (a, b) = (&self.knots[after - 1], &self.knots[after]);
            let s = (t - a.t) / (b.t - a.t);
            for (o, (x0, x1)) in out.iter_mut().zip(a.xdot.iter().zip(&b.xdot)) {
                *o = x0 + s * (x1 - x0);
            }
        }
        for wave in &self.waves {
            wave.add_at(t, out);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(c: &Command, t: f64) -> Vec<f64> {
        let mut v = vec![0.0; c.rows];
        c.xdot_at(t, &mut v);
        v
    }

    #[test]
    fn step_is_on_from_its_start_and_off_after_its_end() {
        let c = Command::new(
            2,
            &[Segment::Constant {
                duration: 1.0,
                xdot: vec![0.07, 0.17],
            }],
        )
        .unwrap();
        assert_eq!(at(&c, 0.0), [0.07, 0.17]);
        assert_eq!(at(&c, 0.999), [0.07, 0.17]);
        assert_eq!(at(&c, 1.0), [0.0, 0.0]);
        assert_eq!(at(&c, -0.1), [0.0, 0.0]);
        assert_eq!(c.duration(), 1.0);
    }

    #[test]
    fn ramp_continues_from_the_previous_segment() {
        let c = Command::new(
            1,
            &[
                Segment::Constant {
                    duration: 1.0,
                    xdot: vec![1.0],
                },
                Segment::Ramp {
                    duration: 2.0,
                    from: None,
                    to: vec![3.0],
                },
            ],
        )
        .unwrap();
        assert_eq!(at(&c, 2.0), [2.0]);
        assert_eq!(c.duration(), 3.0);
    }

    #[test]
    fn joystick_rises_then_holds() {
        let c = Command::new(
            1,
            &[Segment::Joystick {
                rise: 0.5,
                moves: vec![
                    StickMove {
                        hold: 1.0,
                        xdot: vec![1.0],
                    },
                    StickMove {
                        hold: 1.0,
                        xdot: vec![-1.0],
                    },
                ],
            }],
        )
        .unwrap();
        assert_eq!(at(&c, 0.25), [0.5]);
        assert_eq!(at(&c, 1.0), [1.0]);
        assert_eq!(at(&c, 1.75), [0.0]);
        assert_eq!(at(&c, 2.5), [-1.0]);
        assert_eq!(c.duration(), 3.0);
    }

    #[test]
    fn harmonic_traces_a_circle_and_a_ramp_continues_from_its_end() {
        let omega = std::f64::consts::PI;
        let c = Command::new(
            2,
            &[
                Segment::Harmonic {
                    duration: 0.5,
                    terms: vec![HarmonicTerm {
                        omega,
                        cos: Some(vec![0.0, 2.0]),
                        sin: Some(vec![-2.0, 0.0]),
                    }],
                },
                Segment::Ramp {
                    duration: 1.0,
                    from: None,
                    to: vec![0.0, 0.0],
                },
            ],
        )
        .unwrap();
        assert_eq!(at(&c, 0.0), [0.0, 2.0]);
        let v = at(&c, 0.25);
        assert!((v[0] + 2f64.sqrt()).abs() < 1e-12 && (v[1] - 2f64.sqrt()).abs() < 1e-12);
        // The wave ends at (−2, 0); the ramp goes from there to zero.
        let v = at(&c, 0.5);
        assert!((v[0] + 2.0).abs() < 1e-12 && v[1].abs() < 1e-12, "{v:?}");
        let v = at(&c, 1.0);
        assert!((v[0] + 1.0).abs() < 1e-12 && v[1].abs() < 1e-12, "{v:?}");
        assert_eq!(c.duration(), 1.5);
    }

    #[test]
    fn wrong_length_names_the_segment() {
        let e = Command::new(
            5,
            &[Segment::Constant {
                duration: 1.0,
                xdot: vec![0.0; 4],
            }],
        )
        .unwrap_err();
        assert!(e.starts_with("segment 1:"), "{e}");
    }
}
