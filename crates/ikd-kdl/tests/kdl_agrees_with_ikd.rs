//! KDL's chain, as this crate builds it from a URDF, has ikd's kinematics: the same tip frame
//! and the same 6×n Jacobian at random configurations, on robots with fixed joints, rpy
//! origins, tilted axes and a continuous joint; and KDL's wdls step solves J q̇ = twist where
//! J is well conditioned. A machine without KDL skips with a note, except under CI, which
//! installs it (tests/run-all.sh).

use ikd_kdl::{chain_segments, Kdl, KdlError};
use ikd_model::ChainSpec;
use ikd_profile::Robot;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn robots() -> Vec<Robot> {
    let dir = root().join("robots");
    let mut robots: Vec<Robot> = ["irb2000", "panda", "tr400"]
        .iter()
        .map(|name| Robot::resolve(name, &dir, &ChainSpec::default()).unwrap())
        .collect();
    for urdf in ["fixed_tool.urdf", "arm7_continuous.urdf"] {
        let path = root().join("tests/urdf").join(urdf);
        robots.push(Robot::from_urdf(&path, &ChainSpec::default()).unwrap());
    }
    robots
}

/// KDL's peer of `robot`, or `None` (with a note) where this build has no KDL.
fn peer(robot: &Robot) -> Option<Kdl> {
    let chain = robot.chain();
    let segments = chain_segments(robot.urdf_path(), chain.base(), chain.tip()).unwrap();
    match Kdl::new(&segments, 1e-5, 0.0) {
        Ok(kdl) => Some(kdl),
        Err(KdlError::Absent) => {
            assert!(
                std::env::var_os("CI").is_none(),
                "CI installs Orocos KDL (tests/run-all.sh), but this build has none"
            );
            eprintln!("SKIPPED: Orocos KDL is not installed (apt-get install liborocos-kdl-dev)");
            None
        }
        Err(e) => panic!("{}: {e}", robot.name()),
    }
}

/// Deterministic configurations spread over the ranges (a continuous joint over ±π).
fn configurations(robot: &Robot, count: usize) -> Vec<Vec<f64>> {
    let limits = robot.solver().limits().joints();
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut uniform = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..count)
        .map(|_| {
            limits
                .iter()
                .map(|l| {
                    let pi = std::f64::consts::PI;
                    let (lo, hi) = l.position.unwrap_or((-pi, pi));
                    lo + (hi - lo) * uniform()
                })
                .collect()
        })
        .collect()
}

#[test]
fn tip_frames_and_jacobians_equal_ikds() {
    for robot in robots() {
        let Some(mut kdl) = peer(&robot) else { return };
        let chain = robot.chain();
        let n = chain.dof();
        assert_eq!(kdl.joints(), n, "{}", robot.name());
        let mut data = ikd_model::ChainData::new(chain);
        let mut ikd_jacobian = faer::Mat::<f64>::zeros(6, n);
        let mut kdl_jacobian = vec![0.0; 6 * n];
        for q in configurations(&robot, 200) {
            chain.jacobian(&q, &mut data, ikd_jacobian.as_mut());
            let pose = data.tip_pose();
            let frame = kdl.tip(&q).unwrap();
            for i in 0..3 {
                assert!(
                    (frame[i] - pose.position[i]).abs() < 1e-12,
                    "{} p",
                    robot.name()
                );
                for j in 0..3 {
                    let d = frame[3 + 3 * i + j] - pose.rotation[(i, j)];
                    assert!(d.abs() < 1e-12, "{} R[{i}][{j}] at {q:?}", robot.name());
                }
            }
            kdl.jacobian(&q, &mut kdl_jacobian).unwrap();
            for c in 0..n {
                for r in 0..6 {
                    let d = kdl_jacobian[6 * c + r] - ikd_jacobian[(r, c)];
                    assert!(d.abs() < 1e-12, "{} J[{r}][{c}] at {q:?}", robot.name());
                }
            }
        }
    }
}

#[test]
fn wdls_steps_solve_the_twist_where_the_jacobian_is_well_conditioned() {
    for robot in robots().into_iter().filter(|r| r.chain().dof() >= 6) {
        let Some(mut kdl) = peer(&robot) else { return };
        let n = kdl.joints();
        let mut jacobian = vec![0.0; 6 * n];
        let mut qdot = vec![0.0; n];
        let twist = [0.01, -0.02, 0.015, 0.03, -0.01, 0.02];
        let mut checked = 0;
        for q in configurations(&robot, 200) {
            kdl.jacobian(&q, &mut jacobian).unwrap();
            let j = faer::MatRef::from_column_major_slice(&jacobian, 6, n);
            let singular = j.singular_values().unwrap();
            if singular[5] < 0.05 {
                continue;
            }
            kdl.cart_to_jnt(&q, &twist, &mut qdot).unwrap();
            for (r, t) in twist.iter().enumerate() {
                let achieved: f64 = (0..n).map(|c| j[(r, c)] * qdot[c]).sum();
                assert!((achieved - t).abs() < 1e-10, "{} row {r}", robot.name());
            }
            checked += 1;
        }
        assert!(
            checked > 50,
            "{}: only {checked} well-conditioned",
            robot.name()
        );
    }
}

#[test]
fn wrong_lengths_are_refused_before_kdl_is_called() {
    let robot = &robots()[0];
    let Some(mut kdl) = peer(robot) else { return };
    let mut qdot = [0.0; 6];
    let err = kdl
        .cart_to_jnt(&[0.0; 5], &[0.0; 6], &mut qdot)
        .unwrap_err();
    assert!(err.to_string().contains("6 joints"), "{err}");
    assert!(kdl.jacobian(&[0.0; 6], &mut [0.0; 35]).is_err());
}
