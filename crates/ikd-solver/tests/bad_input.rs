//! Every bad step input gets its error; none panics.

mod common;

use common::*;
use ikd_solver::{LambdaRule, Overrides, SolveError, StepInput, WeightRule};

const Q: [f64; 5] = [0.0, -0.1, 0.1, -0.1, 1.0];
const DX: [f64; 5] = [0.0, 0.0, 0.0, 0.0007, 0.0017];

fn step(
    q: &[f64],
    dx: &[f64],
    dt: f64,
    settings: &ikd_solver::StepSettings,
) -> Result<(), SolveError> {
    let robot = profile("tr400");
    let mut ws = robot.solver().workspace();
    robot
        .solver()
        .step(&mut ws, &StepInput { q, dx, dt }, settings)
        .map(|_| ())
}

#[test]
fn shape_and_number_errors() {
    let robot = profile("tr400");
    let s = robot.defaults();
    assert_eq!(
        step(&Q[..4], &DX, 0.01, s),
        Err(SolveError::WrongJointCount {
            expected: 5,
            got: 4
        })
    );
    assert_eq!(
        step(&Q, &DX[..3], 0.01, s),
        Err(SolveError::WrongTaskSize {
            expected: 5,
            got: 3
        })
    );
    let mut q = Q;
    q[2] = f64::NAN;
    assert_eq!(
        step(&q, &DX, 0.01, s),
        Err(SolveError::NonFinite { what: "q" })
    );
    let mut dx = DX;
    dx[0] = f64::INFINITY;
    assert_eq!(
        step(&Q, &dx, 0.01, s),
        Err(SolveError::NonFinite { what: "dx" })
    );
    for dt in [0.0, -0.01, f64::NAN] {
        assert!(
            matches!(step(&Q, &DX, dt, s), Err(SolveError::InvalidSetting(m)) if m.contains("dt"))
        );
    }
}

#[test]
fn out_of_range_q_names_the_joint() {
    let robot = profile("tr400");
    let mut q = Q;
    q[1] = 2.0; // joint_2 range is ±1.2
    let err = step(&q, &DX, 0.01, robot.defaults()).unwrap_err();
    assert!(
        matches!(err, SolveError::OutOfRange { joint: 1, .. }),
        "{err:?}"
    );
    assert!(err.to_string().contains("joint_2"));
}

#[test]
fn invalid_settings_are_refused() {
    let robot = profile("tr400");
    let d = *robot.defaults();
    let cases = [
        (
            Overrides {
                lambda: Some(-0.1),
                ..Default::default()
            },
            "lambda",
        ),
        (
            Overrides {
                lambda_max: Some(f64::NAN),
                ..Default::default()
            },
            "lambda_max",
        ),
        (
            Overrides {
                epsilon: Some(0.0),
                ..Default::default()
            },
            "epsilon",
        ),
        (
            Overrides {
                w_min: Some(0.0),
                ..Default::default()
            },
            "w_min",
        ),
        (
            Overrides {
                w_min: Some(1.5),
                ..Default::default()
            },
            "w_min",
        ),
        (
            Overrides {
                weights: Some([1.0, 0.0, 1.0, 1.0, 1.0, 1.0]),
                ..Default::default()
            },
            "weights",
        ),
        (
            Overrides {
                weights: Some([1.0, -1.0, 1.0, 1.0, 1.0, 1.0]),
                ..Default::default()
            },
            "weights",
        ),
    ];
    for (overrides, key) in cases {
        let settings = overrides.apply(&d).unwrap();
        match step(&Q, &DX, 0.01, &settings) {
            Err(SolveError::InvalidSetting(m)) => assert!(m.contains(key), "{m}"),
            other => panic!("{overrides:?}: {other:?}"),
        }
    }
    let both = Overrides {
        lambda: Some(0.1),
        lambda_max: Some(0.1),
        ..Default::default()
    };
    assert!(matches!(both.apply(&d), Err(SolveError::InvalidSetting(_))));
}

#[test]
fn overrides_select_fixed_or_region_rules() {
    let robot = profile("tr400");
    let d = *robot.defaults();
    let fixed = Overrides {
        lambda: Some(0.05),
        weights: Some([1.0, 2.0, 1.0, 1.0, 1.0, 1.0]),
        ..Default::default()
    }
    .apply(&d)
    .unwrap();
    assert_eq!(fixed.lambda, LambdaRule::Fixed(0.05));
    assert!(matches!(fixed.weights, WeightRule::Fixed(w) if w[1] == 2.0));
    let region = Overrides {
        w_min: Some(0.1),
        ..Default::default()
    }
    .apply(&d)
    .unwrap();
    assert!(
        matches!(region.weights, WeightRule::Region { w_min, variable } if w_min == 0.1 && variable[3])
    );
}
