//! Conversions between the wire types (`ikd-wire`) and the solver's (`ikd-solver`), both
//! directions: the mode and overrides a step request carries, the report a step response
//! carries, the target and options of a pose request and the report of a pose response, and
//! the wire code of a task component. The wire crate knows nothing of the
//! solver; this is the one place the two meet, shared by the server and every client that
//! speaks Rust, so a served step reads exactly like an in-process one.
//!
//! Nothing here allocates: the server converts on its allocation-free step path.

use ikd_model::{Axis, Component, Frame, Motion, Pose};
use ikd_solver::{
    Mode, Overrides, PoseOptions, PoseReport, PoseStop, Posture, StepReport, MAX_JOINTS,
    MAX_TASK_ROWS,
};
use ikd_wire::codes::{flags, mode, overrides as bit, status, stop};
use ikd_wire::{PoseRequest, PoseResponse, StepRequest, StepResponse};
use std::time::Duration;

// The conversions copy whole arrays between the wire's and the solver's types.
const _: () = assert!(ikd_solver::MAX_JOINTS == ikd_wire::MAX_JOINTS);
const _: () = assert!(ikd_solver::MAX_TASK_ROWS == ikd_wire::MAX_TASK_ROWS);

/// A `mode` code the protocol does not define ([`ikd_wire::codes::mode`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UnknownMode(pub u32);

/// The mode a request's `mode` code asks for (`None`: the instance's default).
pub fn decode_mode(code: u32) -> Result<Option<Mode>, UnknownMode> {
    match code {
        mode::DEFAULT => Ok(None),
        mode::PINV => Ok(Some(Mode::Pinv)),
        mode::DLS => Ok(Some(Mode::Dls)),
        mode::WDLS => Ok(Some(Mode::Wdls)),
        other => Err(UnknownMode(other)),
    }
}

/// The wire code of `m` (`None`: the instance's default); the inverse of [`decode_mode`].
fn mode_code(m: Option<Mode>) -> u32 {
    match m {
        None => mode::DEFAULT,
        Some(Mode::Pinv) => mode::PINV,
        Some(Mode::Dls) => mode::DLS,
        Some(Mode::Wdls) => mode::WDLS,
    }
}

/// Sets the mode and override fields of `req` to ask for `o` (the inverse of
/// [`decode_mode`] and [`decode_overrides`]).
pub fn encode_overrides(o: &Overrides, req: &mut StepRequest) {
    req.mode = mode_code(o.mode);
    req.overrides = 0;
    let scalars = [
        (o.lambda, bit::LAMBDA, &mut req.lambda),
        (o.lambda_max, bit::LAMBDA_MAX, &mut req.lambda_max),
        (o.epsilon, bit::EPSILON, &mut req.epsilon),
        (o.w_min, bit::W_MIN, &mut req.w_min),
    ];
    for (value, b, field) in scalars {
        if let Some(v) = value {
            *field = v;
            req.overrides |= b;
        }
    }
    if let Some(w) = o.weights {
        req.weights = w;
        req.overrides |= bit::WEIGHTS;
    }
    if let Some(rows) = o.weighted {
        req.weighted_mask = rows
            .iter()
            .enumerate()
            .filter(|(_, on)| **on)
            .fold(0, |acc, (r, _)| acc | 1 << r);
        req.overrides |= bit::WEIGHTED;
    }
    if let Some(w) = o.joint_weights {
        req.joint_weights = w;
        req.overrides |= bit::JOINT_WEIGHTS;
    }
    if let Some(k) = o.limit_avoidance {
        req.limit_avoidance = k;
        req.overrides |= bit::LIMIT_AVOIDANCE;
    }
    if let Some(p) = o.posture {
        req.posture = p.q_rest;
        req.posture_gain = p.gain;
        req.overrides |= bit::POSTURE;
    }
}

/// The overrides `req` asks for of an instance whose task has `rows` rows, with `mode` its
/// decoded [`decode_mode`]. The mode comes in decoded because the protocol refuses an unknown
/// mode before a wrong joint count or task size (`docs/protocol.md`), so a server decodes it
/// first. Weights beyond `rows` read as 1; the override bits and the weighted mask are read
/// as they are, so a server refuses undefined bits and rows beyond the task before this.
/// Joint weights beyond `joints` read as 1 and posture entries as 0.
pub fn decode_overrides(
    req: &StepRequest,
    mode: Option<Mode>,
    rows: usize,
    joints: usize,
) -> Overrides {
    let has = |b: u32| req.overrides & b != 0;
    let value = |b: u32, v: f64| has(b).then_some(v);
    let mut weights = [1.0; MAX_TASK_ROWS];
    weights[..rows].copy_from_slice(&req.weights[..rows]);
    let mut joint_weights = [1.0; MAX_JOINTS];
    joint_weights[..joints].copy_from_slice(&req.joint_weights[..joints]);
    let mut q_rest = [0.0; MAX_JOINTS];
    q_rest[..joints].copy_from_slice(&req.posture[..joints]);
    let mut weighted = [false; MAX_TASK_ROWS];
    for (r, w) in weighted.iter_mut().enumerate() {
        *w = req.weighted_mask & (1 << r) != 0;
    }
    Overrides {
        mode,
        lambda: value(bit::LAMBDA, req.lambda),
        lambda_max: value(bit::LAMBDA_MAX, req.lambda_max),
        epsilon: value(bit::EPSILON, req.epsilon),
        w_min: value(bit::W_MIN, req.w_min),
        weights: has(bit::WEIGHTS).then_some(weights),
        weighted: has(bit::WEIGHTED).then_some(weighted),
        joint_weights: has(bit::JOINT_WEIGHTS).then_some(joint_weights),
        limit_avoidance: value(bit::LIMIT_AVOIDANCE, req.limit_avoidance),
        posture: has(bit::POSTURE).then_some(Posture {
            q_rest,
            gain: req.posture_gain,
        }),
    }
}

/// Writes every result field of `report` into `resp` (status OK, no detail).
pub fn fill_response(report: &StepReport, resp: &mut StepResponse) {
    resp.status = status::OK;
    resp.n_joints = report.joints as u32;
    resp.n_rows = report.rows as u32;
    resp.flags = [
        (report.in_singular_region, flags::IN_REGION),
        (report.scaled, flags::SCALED),
        (report.clipped, flags::CLIPPED),
    ]
    .iter()
    .filter(|(set, _)| *set)
    .fold(0, |acc, (_, bit)| acc | bit);
    resp.clipped_joints = report.clipped_joints;
    resp.lambda = report.lambda;
    resp.sigma_hat = report.sigma_hat;
    resp.condition_number = report.condition_number;
    resp.velocity_scale = report.velocity_scale;
    resp.dq = report.dq;
    resp.singular_values = report.singular_values;
    resp.weights = report.weights;
    resp.achieved_dx = report.achieved_dx;
    resp.task_error = report.task_error;
    resp.degenerate_direction = report.degenerate_direction;
    resp.dq_task = report.dq_task;
    resp.dq_null = report.dq_null;
    resp.joint_weights = report.joint_weights;
    resp.detail = [0; ikd_wire::DETAIL_LEN];
}

/// The step report an OK response carries (the inverse of [`fill_response`]; counts clamped
/// to the capacities, so a corrupt response cannot make the report's accessors panic).
pub fn report_from_response(resp: &StepResponse) -> StepReport {
    StepReport {
        joints: (resp.n_joints as usize).min(MAX_JOINTS),
        rows: (resp.n_rows as usize).min(MAX_TASK_ROWS),
        dq: resp.dq,
        dq_task: resp.dq_task,
        dq_null: resp.dq_null,
        joint_weights: resp.joint_weights,
        singular_values: resp.singular_values,
        lambda: resp.lambda,
        weights: resp.weights,
        sigma_hat: resp.sigma_hat,
        in_singular_region: resp.flags & flags::IN_REGION != 0,
        achieved_dx: resp.achieved_dx,
        task_error: resp.task_error,
        degenerate_direction: resp.degenerate_direction,
        condition_number: resp.condition_number,
        scaled: resp.flags & flags::SCALED != 0,
        velocity_scale: resp.velocity_scale,
        clipped: resp.flags & flags::CLIPPED != 0,
        clipped_joints: resp.clipped_joints,
    }
}

/// The target pose of a pose request (its rotation as sent: the solver checks it).
pub fn pose_target(req: &PoseRequest) -> Pose {
    let r = &req.rotation;
    Pose::from_rows(
        req.position,
        [[r[0], r[1], r[2]], [r[3], r[4], r[5]], [r[6], r[7], r[8]]],
    )
}

/// The options of a pose request, its time budget capped at `max_timeout`. `timeout_ms` must
/// be finite and > 0 (a server refuses anything else before this).
pub fn pose_options(req: &PoseRequest, max_timeout: Duration) -> PoseOptions {
    let asked = Duration::try_from_secs_f64(req.timeout_ms / 1e3).unwrap_or(max_timeout);
    PoseOptions {
        tolerance: req.tolerance,
        timeout: asked.min(max_timeout),
        max_restarts: req.max_restarts,
        max_iterations: req.max_iterations,
    }
}

/// Sets the target, seed and option fields of `req` (the inverse of [`pose_target`] and
/// [`pose_options`]; no seed is `n_joints` = 0). The seed must fit the wire's capacity.
pub fn encode_pose_request(
    target: &Pose,
    seed: Option<&[f64]>,
    options: &PoseOptions,
    req: &mut PoseRequest,
) {
    req.position = [target.position.x, target.position.y, target.position.z];
    for (i, row) in target.rotation_rows().iter().enumerate() {
        req.rotation[3 * i..3 * i + 3].copy_from_slice(row);
    }
    let seed = seed.unwrap_or(&[]);
    req.n_joints = seed.len() as u32;
    req.seed = [0.0; MAX_JOINTS];
    req.seed[..seed.len()].copy_from_slice(seed);
    req.tolerance = options.tolerance;
    req.timeout_ms = options.timeout.as_secs_f64() * 1e3;
    req.max_restarts = options.max_restarts;
    req.max_iterations = options.max_iterations;
}

/// The wire code of a stop reason ([`ikd_wire::codes::stop`]).
pub fn stop_code(s: PoseStop) -> u32 {
    match s {
        PoseStop::Converged => stop::CONVERGED,
        PoseStop::TimedOut => stop::TIMED_OUT,
        PoseStop::OutOfRestarts => stop::OUT_OF_RESTARTS,
    }
}

/// The stop reason of a wire code (`None` for 0, a refusal's, or an unknown code).
pub fn decode_stop(code: u32) -> Option<PoseStop> {
    match code {
        stop::CONVERGED => Some(PoseStop::Converged),
        stop::TIMED_OUT => Some(PoseStop::TimedOut),
        stop::OUT_OF_RESTARTS => Some(PoseStop::OutOfRestarts),
        _ => None,
    }
}

/// Writes every result field of `report` into `resp` (status OK, no detail; `solve_ns` is the
/// server's to set: it counts the checks too).
pub fn fill_pose_response(report: &PoseReport, resp: &mut PoseResponse) {
    resp.status = status::OK;
    resp.n_joints = report.joints as u32;
    resp.stop = stop_code(report.stop);
    resp.converged = u32::from(report.converged());
    resp.iterations = report.iterations;
    resp.restarts = report.restarts;
    resp.position_error = report.position_error;
    resp.rotation_error = report.rotation_error;
    resp.q = report.q;
    resp.detail = [0; ikd_wire::DETAIL_LEN];
}

/// The pose report an OK response carries (the inverse of [`fill_pose_response`], `elapsed`
/// from `solve_ns`); `None` if `stop` is no stop reason. The joint count is clamped to the
/// capacity, so a corrupt response cannot make the report's accessors panic.
pub fn pose_report_from_response(resp: &PoseResponse) -> Option<PoseReport> {
    Some(PoseReport {
        joints: (resp.n_joints as usize).min(MAX_JOINTS),
        q: resp.q,
        stop: decode_stop(resp.stop)?,
        position_error: resp.position_error,
        rotation_error: resp.rotation_error,
        iterations: resp.iterations,
        restarts: resp.restarts,
        elapsed: Duration::from_nanos(resp.solve_ns),
    })
}

/// The wire code of a task component ([`ikd_wire::codes::task`]).
pub fn task_code(c: &Component) -> u8 {
    let axis = match c.axis {
        Axis::X => 0,
        Axis::Y => 1,
        Axis::Z => 2,
    };
    let motion = match c.motion {
        Motion::Linear => 0,
        Motion::Angular => 1,
    };
    let frame = match c.frame {
        Frame::Base => 0,
        Frame::Tool => 1,
    };
    1 + axis + 3 * motion + 6 * frame
}

#[cfg(test)]
mod tests {
    use super::*;
    use ikd_profile::Robot;
    use ikd_wire::codes::task::LABELS;

    #[test]
    fn task_codes_match_the_wire_labels() {
        use {Axis::*, Frame::*, Motion::*};
        for frame in [Base, Tool] {
            for motion in [Linear, Angular] {
                for axis in [X, Y, Z] {
                    let c = Component::new(motion, axis, frame);
                    assert_eq!(LABELS[task_code(&c) as usize], c.to_string());
                }
            }
        }
    }

    #[test]
    fn every_mode_code_decodes_to_its_mode() {
        for m in [None, Some(Mode::Pinv), Some(Mode::Dls), Some(Mode::Wdls)] {
            assert_eq!(decode_mode(mode_code(m)), Ok(m));
        }
        assert_eq!(decode_mode(4), Err(UnknownMode(4)));
    }

    #[test]
    fn pose_requests_and_reports_survive_the_wire() {
        let target = Pose::from_rows(
            [0.5, -0.25, 1.0],
            [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
        );
        let options = PoseOptions {
            tolerance: 1e-6,
            timeout: Duration::from_micros(2500),
            max_restarts: 7,
            max_iterations: 50,
        };
        let seed = [0.1, 0.2, 0.3, 0.4, 0.5];
        let mut req = PoseRequest::zeroed();
        encode_pose_request(&target, Some(&seed), &options, &mut req);
        assert_eq!(req.n_joints, 5);
        assert_eq!(pose_target(&req), target);
        assert_eq!(pose_options(&req, Duration::from_secs(1)), options);
        assert_eq!(
            pose_options(&req, Duration::from_millis(1)).timeout,
            Duration::from_millis(1)
        );
        for stop in [
            PoseStop::Converged,
            PoseStop::TimedOut,
            PoseStop::OutOfRestarts,
        ] {
            assert_eq!(decode_stop(stop_code(stop)), Some(stop));
            let report = PoseReport {
                joints: 5,
                q: [0.25; MAX_JOINTS],
                stop,
                position_error: 1e-7,
                rotation_error: 2e-7,
                iterations: 12,
                restarts: 1,
                elapsed: Duration::from_nanos(123_456),
            };
            let mut resp = PoseResponse::zeroed();
            fill_pose_response(&report, &mut resp);
            resp.solve_ns = 123_456;
            assert_eq!(pose_report_from_response(&resp), Some(report));
        }
        assert_eq!(decode_stop(0), None);
    }

    #[test]
    fn reports_survive_the_wire() {
        let profile = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../robots/tr400/profile.toml"
        );
        let robot = Robot::from_profile(std::path::Path::new(profile)).unwrap();
        let mut ws = robot.solver().workspace();
        let q = [0.0, -0.1, 0.1, -0.1, std::f64::consts::FRAC_PI_2 - 0.05];
        let dx = [0.0, 0.0, 0.0, 0.0007, 0.0017];
        let input = ikd_solver::StepInput {
            q: &q,
            dx: &dx,
            dt: robot.dt(),
        };
        let report = *robot
            .solver()
            .step(&mut ws, &input, robot.defaults())
            .unwrap();
        let mut resp = StepResponse::zeroed();
        fill_response(&report, &mut resp);
        assert_eq!(report_from_response(&resp), report);
    }
}
