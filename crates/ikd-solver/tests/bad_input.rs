//! Every bad step input gets its error; none panics.

mod common;

use common::*;
use ikd_solver::{LambdaRule, Mode, Overrides, SolveError, StepInput, WeightRule};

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
    let err = step(&q, &DX, 0.01, s).unwrap_err();
    assert!(
        matches!(err, SolveError::NonFinite { what: "q", index: Some(2), value } if value.is_nan()),
        "{err:?}"
    );
    assert_eq!(err.to_string(), "q is not finite (q[2] is NaN)");
    let mut dx = DX;
    dx[0] = f64::INFINITY;
    assert_eq!(
        step(&Q, &dx, 0.01, s),
        Err(SolveError::NonFinite {
            what: "dx",
            index: Some(0),
            value: f64::INFINITY
        })
    );
    for dt in [0.0, -0.01] {
        let err = step(&Q, &DX, dt, s).unwrap_err();
        assert_eq!(
            err,
            SolveError::InvalidSetting {
                setting: "dt",
                index: None,
                value: dt,
                rule: "> 0 seconds"
            }
        );
        assert!(err.to_string().starts_with("dt must be > 0"), "{err}");
    }
    let err = step(&Q, &DX, f64::NAN, s).unwrap_err();
    assert!(
        matches!(err, SolveError::NonFinite { what: "dt", index: None, value } if value.is_nan()),
        "{err:?}"
    );
}

#[test]
fn out_of_range_q_names_the_joint() {
    let robot = profile("tr400");
    let mut q = Q;
    q[1] = 2.0; // joint_2 range is ±1.2
    let err = step(&q, &DX, 0.01, robot.defaults()).unwrap_err();
    let SolveError::OutOfRange {
        joint,
        value,
        lower,
        upper,
    } = err
    else {
        panic!("{err:?}");
    };
    assert_eq!((joint, value), (1, 2.0));
    assert_eq!(
        (lower, upper),
        robot.solver().limits().joints()[1].position.unwrap()
    );
    assert!(
        err.to_string().starts_with("q[1]=2 is outside its range"),
        "{err}"
    );
    // The solver reports the index; callers name the joint from the chain (the CLI's message
    // is checked in ikd-cli's tests/cli_core.rs).
    assert_eq!(robot.chain().variables()[joint].name, "joint_2");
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
    let solver = robot.solver();
    let input = StepInput {
        q: &Q,
        dx: &DX,
        dt: 0.01,
    };
    for (overrides, key) in cases {
        let settings = overrides.apply(&d).unwrap();
        let err = step(&Q, &DX, 0.01, &settings).unwrap_err();
        match &err {
            SolveError::InvalidSetting { setting, .. } => assert_eq!(*setting, key, "{err}"),
            other => panic!("{overrides:?}: {other:?}"),
        }
        assert!(
            err.to_string().starts_with(&format!("{key} must be ")),
            "{err}"
        );
        // resolve refuses the same, from the overrides.
        assert_eq!(solver.resolve(&input, &d, &overrides), Err(err));
    }
    let zero_weight = Overrides {
        weights: Some([1.0, 0.0, 1.0, 1.0, 1.0, 1.0]),
        ..Default::default()
    };
    assert_eq!(
        solver.resolve(&input, &d, &zero_weight),
        Err(SolveError::InvalidSetting {
            setting: "weights",
            index: Some(1),
            value: 0.0,
            rule: "> 0"
        })
    );

    let nan = Overrides {
        lambda_max: Some(f64::NAN),
        ..Default::default()
    };
    let err = step(&Q, &DX, 0.01, &nan.apply(&d).unwrap()).unwrap_err();
    assert!(
        matches!(err, SolveError::NonFinite { what: "lambda_max", index: None, value } if value.is_nan()),
        "{err:?}"
    );

    let conflicts = [
        (
            Overrides {
                lambda: Some(0.1),
                lambda_max: Some(0.1),
                ..Default::default()
            },
            ("lambda", "lambda_max"),
        ),
        (
            Overrides {
                weights: Some([1.0; 6]),
                w_min: Some(0.5),
                ..Default::default()
            },
            ("weights", "w_min"),
        ),
        (
            Overrides {
                weights: Some([1.0; 6]),
                weighted: Some([true; 6]),
                ..Default::default()
            },
            ("weights", "weighted"),
        ),
    ];
    for (overrides, (a, b)) in conflicts {
        let expected = SolveError::Conflict { a, b };
        assert_eq!(overrides.apply(&d), Err(expected.clone()));
        assert_eq!(solver.resolve(&input, &d, &overrides), Err(expected));
    }
}

#[test]
fn resolve_checks_in_order_and_returns_the_applied_settings() {
    let robot = profile("tr400");
    let (solver, d) = (robot.solver(), *robot.defaults());
    let conflict = Overrides {
        lambda: Some(-0.1),
        lambda_max: Some(0.1),
        ..Default::default()
    };
    let bad_domain = Overrides {
        epsilon: Some(-0.2),
        ..Default::default()
    };
    let mut out_of_range = Q;
    out_of_range[1] = 2.0;
    let mut nan_q = out_of_range;
    nan_q[4] = f64::NAN;
    fn at(q: &[f64], dt: f64) -> StepInput<'_> {
        StepInput { q, dx: &DX, dt }
    }
    let resolve = |input: StepInput<'_>, o: &Overrides| solver.resolve(&input, &d, o);

    // Counts before everything.
    assert!(matches!(
        resolve(at(&nan_q[..4], f64::NAN), &conflict),
        Err(SolveError::WrongJointCount { .. })
    ));
    // Finiteness (of q, of dt, of an override value) before conflicts.
    assert!(matches!(
        resolve(at(&nan_q, 0.01), &conflict),
        Err(SolveError::NonFinite { what: "q", .. })
    ));
    assert!(matches!(
        resolve(at(&out_of_range, f64::INFINITY), &conflict),
        Err(SolveError::NonFinite { what: "dt", .. })
    ));
    let nan_lambda = Overrides {
        lambda: Some(f64::NAN),
        ..conflict
    };
    assert!(matches!(
        resolve(at(&out_of_range, 0.01), &nan_lambda),
        Err(SolveError::NonFinite { what: "lambda", .. })
    ));
    // Conflicts before domains (the conflicting λ is negative too), domains before ranges.
    assert!(matches!(
        resolve(at(&out_of_range, -1.0), &conflict),
        Err(SolveError::Conflict { .. })
    ));
    assert!(matches!(
        resolve(at(&out_of_range, -1.0), &bad_domain),
        Err(SolveError::InvalidSetting { setting: "dt", .. })
    ));
    assert!(matches!(
        resolve(at(&out_of_range, 0.01), &bad_domain),
        Err(SolveError::InvalidSetting {
            setting: "epsilon",
            ..
        })
    ));
    assert!(matches!(
        resolve(at(&out_of_range, 0.01), &Overrides::default()),
        Err(SolveError::OutOfRange { joint: 1, .. })
    ));

    let o = Overrides {
        mode: Some(Mode::Dls),
        lambda: Some(0.05),
        epsilon: Some(0.3),
        ..Default::default()
    };
    assert_eq!(resolve(at(&Q, 0.01), &o), Ok(o.apply(&d).unwrap()));
}

#[test]
fn weights_that_overflow_w_j_are_an_invalid_setting() {
    let robot = profile("tr400");
    let huge = Overrides {
        mode: Some(Mode::Wdls),
        weights: Some([1e308; 6]),
        ..Default::default()
    };
    let settings = robot
        .solver()
        .resolve(
            &StepInput {
                q: &Q,
                dx: &DX,
                dt: 0.01,
            },
            robot.defaults(),
            &huge,
        )
        .expect("every weight is finite and > 0");
    let err = step(&Q, &DX, 0.01, &settings).unwrap_err();
    assert!(
        matches!(
            err,
            SolveError::InvalidSetting {
                setting: "weights",
                index: Some(_),
                value: 1e308,
                ..
            }
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("is 1e308"), "{err}");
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
