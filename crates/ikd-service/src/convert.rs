//! Conversions between the wire types and the solver's and profile's types. The wire crate
//! knows nothing of the solver; this is the one place the two meet (the CLI's `ikd call` uses
//! it too, so a served step prints exactly like an in-process one).

use crate::fixed_text::write_text;
use ikd_model::{Axis, Component, Frame, Motion};
use ikd_profile::Robot;
use ikd_solver::{Mode, Overrides, StepReport, MAX_JOINTS, MAX_TASK_ROWS};
use ikd_wire::codes::{flags, mode, overrides as bit, status};
use ikd_wire::{InstanceInfo, StepRequest, StepResponse};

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
    resp.detail = [0; ikd_wire::DETAIL_LEN];
}

/// The step report an OK response carries (counts clamped to the capacities, so a corrupt
/// response cannot make the report's accessors panic).
pub fn report_from_response(resp: &StepResponse) -> StepReport {
    StepReport {
        joints: (resp.n_joints as usize).min(MAX_JOINTS),
        rows: (resp.n_rows as usize).min(MAX_TASK_ROWS),
        dq: resp.dq,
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

/// Sets the mode and override fields of `req` to ask for `o` (the inverse of the server's
/// reading of them).
pub fn encode_overrides(o: &Overrides, req: &mut StepRequest) {
    req.mode = match o.mode {
        None => mode::DEFAULT,
        Some(Mode::Pinv) => mode::PINV,
        Some(Mode::Dls) => mode::DLS,
        Some(Mode::Wdls) => mode::WDLS,
    };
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

/// The discovery entry of an instance `name` running `robot`.
pub fn instance_info(name: &str, robot: &Robot) -> InstanceInfo {
    let solver = robot.solver();
    let mut info = InstanceInfo::zeroed();
    write_text(&mut info.name, name);
    write_text(&mut info.profile, robot.name());
    info.n_joints = solver.joints() as u32;
    info.n_rows = solver.rows() as u32;
    info.rate_hz = robot.rate_hz();
    for (code, c) in info.task.iter_mut().zip(solver.task().components()) {
        *code = task_code(c);
    }
    for (j, limit) in solver.limits().joints().iter().enumerate() {
        let (lower, upper) = limit.position.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
        info.lower[j] = lower;
        info.upper[j] = upper;
        info.velocity[j] = limit.velocity.unwrap_or(f64::INFINITY);
    }
    info
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check::check;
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

    fn tr400() -> Robot {
        let dir = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../robots/tr400/profile.toml"
        );
        Robot::from_profile(std::path::Path::new(dir)).unwrap()
    }

    #[test]
    fn overrides_survive_the_wire() {
        let robot = tr400();
        let mut weights = [1.0; MAX_TASK_ROWS];
        weights[..5].copy_from_slice(&[1.0, 0.5, 1.0, 2.0, 1.0]);
        let cases = [
            Overrides::default(),
            Overrides {
                mode: Some(Mode::Dls),
                lambda: Some(0.1),
                epsilon: Some(0.3),
                ..Default::default()
            },
            Overrides {
                mode: Some(Mode::Wdls),
                weights: Some(weights),
                ..Default::default()
            },
            Overrides {
                lambda_max: Some(0.2),
                w_min: Some(0.1),
                weighted: Some([false, true, false, false, false, false]),
                ..Default::default()
            },
        ];
        for o in cases {
            let mut req = StepRequest::zeroed();
            req.version = ikd_wire::PROTOCOL_VERSION;
            req.n_joints = 5;
            req.n_rows = 5;
            req.q[4] = 1.0;
            encode_overrides(&o, &mut req);
            let checked = check(&req, robot.solver(), robot.dt()).unwrap();
            assert_eq!(checked.overrides, o);
        }
    }

    #[test]
    fn reports_survive_the_wire() {
        let robot = tr400();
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

    #[test]
    fn instance_info_describes_the_robot() {
        let robot = tr400();
        let info = instance_info("left", &robot);
        assert_eq!(info.name_str(), "left");
        assert_eq!(info.profile_str(), "tr400");
        assert_eq!((info.n_joints, info.n_rows), (5, 5));
        assert_eq!(
            ikd_wire::codes::task::label(info.task[3]),
            Some("ang y tool")
        );
        assert_eq!(info.task[5], 0);
    }
}
