//! The analytic Jacobians of `ikd-model` against central finite differences of forward
//! kinematics, for every robot under `robots/*/` and every good fixture under `tests/urdf/`.
//!
//! * `Chain::jacobian` (6×n, base axes): linear rows against d(position)/dq, angular rows against
//!   log(R(q+h e_j) R(q−h e_j)ᵀ) / 2h (the base-axes angular velocity).
//! * `Chain::to_tip_axes`: against Rᵀ applied by hand and against FD of the tool-frame twist
//!   (Rᵀ dp/dq and log(R(q−h e_j)ᵀ R(q+h e_j)) / 2h, the body angular velocity).
//! * `Task::task_jacobian` for tasks with tool-frame components, row by row against the FD of
//!   the matching quantity.

use faer::Mat;
use ikd_model::{load_chain, load_chain_from_str, Chain, ChainData, ChainSpec, Task};
use ikd_model::{Component, Frame, JointKind, Motion, Pose};
use nalgebra::{Isometry3, Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// Configurations per chain.
const SAMPLES: usize = 200;
/// Finite-difference step.
const H: f64 = 1e-6;
/// Allowed |analytic − FD| per entry.
const TOL: f64 = 1e-6;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn spec(base: Option<&str>, tip: Option<&str>) -> ChainSpec {
    ChainSpec {
        base: base.map(str::to_string),
        tip: tip.map(str::to_string),
    }
}

/// log of a rotation matrix as a rotation vector; accurate for small angles (no acos).
fn rotation_log(r: &Matrix3<f64>) -> Vector3<f64> {
    let s = 0.5
        * Vector3::new(
            r[(2, 1)] - r[(1, 2)],
            r[(0, 2)] - r[(2, 0)],
            r[(1, 0)] - r[(0, 1)],
        );
    let c = 0.5 * (r.trace() - 1.0);
    let sn = s.norm();
    if sn == 0.0 {
        return Vector3::zeros();
    }
    s * (sn.atan2(c) / sn)
}

/// A random configuration within the position limits; continuous joints (and any joint
/// without limits) in [−π, π], unlimited prismatic joints in [−1, 1].
fn random_q(chain: &Chain, rng: &mut ChaCha8Rng) -> Vec<f64> {
    chain
        .variables()
        .iter()
        .map(|v| match (v.kind, v.position_limits) {
            (_, Some((lo, hi))) => rng.random_range(lo..=hi),
            (JointKind::Prismatic, None) => rng.random_range(-1.0..=1.0),
            (_, None) => rng.random_range(-PI..=PI),
        })
        .collect()
}

/// FD of the tip motion with respect to variable `j` at `q`:
/// (linear base, angular base, linear tool, angular tool).
struct FdColumn {
    lin_base: Vector3<f64>,
    ang_base: Vector3<f64>,
    lin_tool: Vector3<f64>,
    ang_tool: Vector3<f64>,
}

fn fd_column(chain: &Chain, data: &mut ChainData, q: &[f64], at: &Pose, j: usize) -> FdColumn {
    let mut qp = q.to_vec();
    let mut qm = q.to_vec();
    qp[j] += H;
    qm[j] -= H;
    let plus = chain.forward_kinematics(&qp, data);
    let minus = chain.forward_kinematics(&qm, data);
    let lin_base = (plus.position - minus.position) / (2.0 * H);
    let ang_base = rotation_log(&(plus.rotation * minus.rotation.transpose())) / (2.0 * H);
    let ang_tool = rotation_log(&(minus.rotation.transpose() * plus.rotation)) / (2.0 * H);
    let lin_tool = at.rotation.transpose() * lin_base;
    FdColumn {
        lin_base,
        ang_base,
        lin_tool,
        ang_tool,
    }
}

fn assert_close(analytic: f64, fd: f64, what: impl Fn() -> String) {
    assert!(
        analytic.is_finite() && (analytic - fd).abs() <= TOL,
        "{}: analytic {analytic:.12} vs finite difference {fd:.12} (diff {:.3e})",
        what(),
        (analytic - fd).abs()
    );
}

/// Tasks with tool-frame components (all of them at most 6 rows).
fn tool_tasks() -> Vec<Task> {
    let parse = |list: &[&str]| {
        Task::new(list.iter().map(|c| Component::parse(c).unwrap()).collect()).unwrap()
    };
    vec![
        parse(&[
            "lin x tool",
            "lin y tool",
            "lin z tool",
            "ang x tool",
            "ang y tool",
            "ang z tool",
        ]),
        parse(&[
            "lin x base",
            "lin y tool",
            "ang z base",
            "ang x tool",
            "ang y tool",
        ]),
        // the TR400 task
        parse(&[
            "lin x base",
            "lin y base",
            "lin z base",
            "ang y tool",
            "ang z tool",
        ]),
    ]
}

/// Runs every check on `SAMPLES` random configurations of `chain`.
fn check_chain(label: &str, chain: &Chain, seed: u64) {
    let n = chain.dof();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut data = ChainData::new(chain);
    let mut jac = Mat::<f64>::zeros(6, n);
    let mut jac_tip = Mat::<f64>::zeros(6, n);
    let tasks = tool_tasks();
    for sample in 0..SAMPLES {
        let q = random_q(chain, &mut rng);
        let at = chain.forward_kinematics(&q, &mut data);
        chain.jacobian(&q, &mut data, jac.as_mut());
        // jacobian() also runs FK: the stored pose must be the one at q.
        let stored = data.tip_pose();
        assert!(
            (stored.position - at.position).norm() < 1e-12
                && (stored.rotation - at.rotation).norm() < 1e-12,
            "{label}: tip_pose() after jacobian() is not the pose at q"
        );
        assert!(
            (at.rotation.transpose() * at.rotation - Matrix3::identity()).norm() < 1e-12,
            "{label}: FK rotation is not orthonormal"
        );

        // to_tip_axes: the same matrix with both blocks rotated by Rᵀ.
        jac_tip.copy_from(&jac);
        Chain::to_tip_axes(&at.rotation, jac_tip.as_mut());
        let rt = at.rotation.transpose();

        let fd: Vec<FdColumn> = (0..n)
            .map(|j| fd_column(chain, &mut data, &q, &at, j))
            .collect();

        for (j, col) in fd.iter().enumerate() {
            let name = &chain.variables()[j].name;
            for r in 0..3 {
                let ctx = |block: &str| {
                    format!("{label} sample {sample} q={q:?} column {j} ({name}) {block}[{r}]")
                };
                assert_close(jac[(r, j)], col.lin_base[r], || ctx("J linear"));
                assert_close(jac[(r + 3, j)], col.ang_base[r], || ctx("J angular"));
                assert_close(jac_tip[(r, j)], col.lin_tool[r], || ctx("tip-axes linear"));
                assert_close(jac_tip[(r + 3, j)], col.ang_tool[r], || {
                    ctx("tip-axes angular")
                });
            }
            // to_tip_axes against Rᵀ applied by hand (exact up to rounding).
            let lin = Vector3::new(jac[(0, j)], jac[(1, j)], jac[(2, j)]);
            let ang = Vector3::new(jac[(3, j)], jac[(4, j)], jac[(5, j)]);
            let (lin_t, ang_t) = (rt * lin, rt * ang);
            for r in 0..3 {
                assert!(
                    (jac_tip[(r, j)] - lin_t[r]).abs() < 1e-12
                        && (jac_tip[(r + 3, j)] - ang_t[r]).abs() < 1e-12,
                    "{label}: to_tip_axes differs from Rᵀ applied, column {j} row {r}"
                );
            }
        }

        for task in &tasks {
            let m = task.rows();
            let mut tj = Mat::<f64>::zeros(m, n);
            task.task_jacobian(jac.as_ref(), &at.rotation, tj.as_mut());
            for (row, c) in task.components().iter().enumerate() {
                let axis = match c.axis {
                    ikd_model::Axis::X => 0,
                    ikd_model::Axis::Y => 1,
                    ikd_model::Axis::Z => 2,
                };
                for (j, col) in fd.iter().enumerate() {
                    let expected = match (c.motion, c.frame) {
                        (Motion::Linear, Frame::Base) => col.lin_base[axis],
                        (Motion::Angular, Frame::Base) => col.ang_base[axis],
                        (Motion::Linear, Frame::Tool) => col.lin_tool[axis],
                        (Motion::Angular, Frame::Tool) => col.ang_tool[axis],
                    };
                    assert_close(tj[(row, j)], expected, || {
                        format!("{label} sample {sample} q={q:?} task row {row} ({c}) column {j}")
                    });
                }
            }
        }
    }
}

fn load(file: &Path, base: Option<&str>, tip: Option<&str>) -> Chain {
    load_chain(file, &spec(base, tip)).unwrap_or_else(|e| panic!("{}: {e}", file.display()))
}

fn names(chain: &Chain) -> Vec<&str> {
    chain.variables().iter().map(|v| v.name.as_str()).collect()
}

#[test]
fn robots_jacobian_matches_finite_differences() {
    let mut files: Vec<PathBuf> = std::fs::read_dir(workspace().join("robots"))
        .expect("robots/ directory")
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_dir())
        .flat_map(|dir| {
            std::fs::read_dir(dir.path())
                .unwrap()
                .filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == "urdf"))
                .collect::<Vec<_>>()
        })
        .collect();
    files.sort();
    let found: Vec<String> = files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    for required in ["tr400.urdf", "irb2000.urdf"] {
        assert!(
            found.iter().any(|f| f == required),
            "{required} missing from robots/*/ (found {found:?})"
        );
    }
    for (i, file) in files.iter().enumerate() {
        // The default chain (unique root to unique leaf); base_link..tool0 if that is ambiguous.
        let chain = load_chain(file, &ChainSpec::default())
            .or_else(|_| load_chain(file, &spec(Some("base_link"), Some("tool0"))))
            .unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        check_chain(&file.display().to_string(), &chain, 1000 + i as u64);
    }
}

#[test]
fn robot_chains_have_the_documented_joints() {
    let robots = workspace().join("robots");
    let tr400 = load(&robots.join("tr400/tr400.urdf"), None, None);
    assert_eq!(tr400.base(), "base_link");
    assert_eq!(tr400.tip(), "tool0");
    assert_eq!(
        names(&tr400),
        ["joint_1", "joint_2", "joint_3", "joint_4", "joint_5"]
    );
    let irb = load(&robots.join("irb2000/irb2000.urdf"), None, None);
    assert_eq!(irb.base(), "base_link");
    assert_eq!(irb.tip(), "tool0");
    assert_eq!(
        names(&irb),
        ["joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6"]
    );
    let deg = PI / 180.0;
    let ranges = [180.0, 100.0, 60.0, 200.0, 120.0, 200.0];
    for (v, r) in irb.variables().iter().zip(ranges) {
        let (lo, hi) = v.position_limits.expect("limited");
        assert!(
            (lo + r * deg).abs() < 1e-12 && (hi - r * deg).abs() < 1e-12,
            "{}",
            v.name
        );
        assert!(v.velocity_limit.is_some());
    }
    // IRB 2000 at q = 0: wrist centre at (d4, 0, d1 + a2 + a3), flange 0.15 further along x.
    let mut data = ChainData::new(&irb);
    let pose = irb.forward_kinematics(&[0.0; 6], &mut data);
    let expected = Vector3::new(0.85 + 0.15, 0.0, 0.78 + 0.71 + 0.125);
    assert!(
        (pose.position - expected).norm() < 1e-12,
        "{}",
        pose.position
    );
}

/// Every good fixture in tests/urdf/, with the chains checked on it and the expected variables.
#[allow(clippy::type_complexity)]
fn fixture_cases() -> Vec<(
    &'static str,
    Option<&'static str>,
    Option<&'static str>,
    Vec<&'static str>,
)> {
    vec![
        (
            "arm7_continuous.urdf",
            None,
            None,
            vec![
                "arm_joint1",
                "arm_joint2",
                "arm_joint3",
                "arm_joint4",
                "arm_joint5",
                "arm_joint6",
                "arm_joint7",
            ],
        ),
        (
            "fixed_tool.urdf",
            None,
            None,
            vec![
                "shoulder_pan_joint",
                "shoulder_lift_joint",
                "elbow_joint",
                "wrist_1_joint",
                "wrist_2_joint",
                "wrist_3_joint",
            ],
        ),
        (
            "fixed_tool.urdf",
            Some("base_link"),
            Some("tool0"),
            vec![
                "shoulder_pan_joint",
                "shoulder_lift_joint",
                "elbow_joint",
                "wrist_1_joint",
                "wrist_2_joint",
                "wrist_3_joint",
            ],
        ),
        (
            "tree_branches.urdf",
            Some("base_link"),
            Some("l_tool"),
            vec![
                "torso_lift_joint",
                "l_shoulder_pan_joint",
                "l_shoulder_lift_joint",
                "l_elbow_joint",
                "l_wrist_roll_joint",
            ],
        ),
        (
            "tree_branches.urdf",
            Some("torso_link"),
            Some("r_tool"),
            vec![
                "r_shoulder_pan_joint",
                "r_shoulder_lift_joint",
                "r_elbow_joint",
                "r_wrist_flex_joint",
            ],
        ),
        (
            "tree_branches.urdf",
            Some("base_link"),
            Some("l_finger_a_link"),
            vec![
                "torso_lift_joint",
                "l_shoulder_pan_joint",
                "l_shoulder_lift_joint",
                "l_elbow_joint",
                "l_wrist_roll_joint",
                "l_finger_a_joint",
            ],
        ),
        (
            "tree_branches.urdf",
            Some("l_upper_arm_link"),
            Some("l_finger_b_link"),
            vec!["l_elbow_joint", "l_wrist_roll_joint", "l_finger_b_joint"],
        ),
        (
            "tree_branches.urdf",
            Some("torso_link"),
            Some("head_camera_link"),
            vec!["head_pan_joint", "head_tilt_joint"],
        ),
        (
            "mimic_gripper.urdf",
            Some("base_link"),
            Some("left_fingertip"),
            vec!["joint_1", "joint_2", "joint_3", "left_knuckle_joint"],
        ),
    ]
}

#[test]
fn fixtures_jacobian_matches_finite_differences() {
    let dir = workspace().join("tests/urdf");
    let cases = fixture_cases();
    // No good fixture may be left out.
    for entry in std::fs::read_dir(&dir).expect("tests/urdf/") {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        if name.starts_with("bad_") {
            continue;
        }
        assert!(
            cases.iter().any(|(file, ..)| *file == name),
            "fixture {name} is not covered by jacobian_fd"
        );
    }
    for (i, (file, base, tip, expected)) in cases.iter().enumerate() {
        let chain = load(&dir.join(file), *base, *tip);
        let label = format!("{file} {base:?}..{tip:?}");
        assert_eq!(names(&chain), *expected, "{label}: chain variables");
        check_chain(&label, &chain, 2000 + i as u64);
    }
}

#[test]
fn fixture_kinds_and_limits() {
    let dir = workspace().join("tests/urdf");
    let arm7 = load(&dir.join("arm7_continuous.urdf"), None, None);
    let continuous: Vec<&str> = arm7
        .variables()
        .iter()
        .filter(|v| v.kind == JointKind::Continuous)
        .map(|v| v.name.as_str())
        .collect();
    assert_eq!(continuous, ["arm_joint3", "arm_joint7"]);
    for v in arm7.variables() {
        assert_eq!(v.position_limits.is_none(), v.kind == JointKind::Continuous);
    }
    // The tilted axis stays unit and tilted.
    let j6 = &arm7.joints()[5];
    assert!((j6.axis.into_inner() - Vector3::new(0.0, 0.28, 0.96)).norm() < 1e-12);
    // An unnormalised axis ("0 0 2") is normalised.
    let ur = load(&dir.join("fixed_tool.urdf"), None, None);
    assert!((ur.joints()[4].axis.into_inner() - Vector3::z()).norm() < 1e-12);

    let tree = load(
        &dir.join("tree_branches.urdf"),
        Some("base_link"),
        Some("l_tool"),
    );
    assert_eq!(tree.variables()[0].kind, JointKind::Prismatic);
    assert_eq!(tree.variables()[0].position_limits, Some((0.0, 0.4)));
    assert_eq!(tree.variables()[4].kind, JointKind::Continuous);
}

/// Fixed joints before the first moving joint and after the last one are folded in: the chain
/// from `world` equals the world_joint transform times the chain from `base_link`, and the
/// tcp differs from tool0 by tcp_joint's origin.
#[test]
fn fixed_joints_are_folded_in() {
    let dir = workspace().join("tests/urdf");
    let from_world = load(&dir.join("fixed_tool.urdf"), Some("world"), Some("tcp"));
    let from_base = load(
        &dir.join("fixed_tool.urdf"),
        Some("base_link"),
        Some("tool0"),
    );
    let (mut dw, mut db) = (ChainData::new(&from_world), ChainData::new(&from_base));
    let world_joint = nalgebra::Isometry3::from_parts(
        nalgebra::Translation3::new(0.2, -0.1, 0.8),
        nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.0, 0.3),
    );
    let tcp_joint = nalgebra::Isometry3::from_parts(
        nalgebra::Translation3::new(0.01, -0.02, 0.16),
        nalgebra::UnitQuaternion::from_euler_angles(0.3, -0.4, 0.7),
    );
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..50 {
        let q = random_q(&from_base, &mut rng);
        from_world.forward_kinematics(&q, &mut dw);
        from_base.forward_kinematics(&q, &mut db);
        let expected = world_joint * db.tip_isometry() * tcp_joint;
        let got = dw.tip_isometry();
        assert!(
            (got.translation.vector - expected.translation.vector).norm() < 1e-12
                && got.rotation.angle_to(&expected.rotation) < 1e-9,
            "world..tcp != world_joint * (base_link..tool0) * tcp_joint at {q:?}"
        );
    }
}

/// URDF rpy is fixed-axis roll about x, then pitch about y, then yaw about z:
/// R = Rz(yaw) Ry(pitch) Rx(roll). Checked on a one-joint URDF against matrices built by hand.
#[test]
fn origin_rpy_follows_the_urdf_convention() {
    let (roll, pitch, yaw): (f64, f64, f64) = (0.3, -0.5, 1.1);
    let urdf = format!(
        r#"<robot name="rpy">
  <link name="a"/><link name="b"/><link name="c"/>
  <joint name="j" type="revolute">
    <parent link="a"/><child link="b"/>
    <origin xyz="0.1 0.2 0.3" rpy="{roll} {pitch} {yaw}"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="t" type="fixed">
    <parent link="b"/><child link="c"/>
    <origin xyz="0 0 0.5"/>
  </joint>
</robot>"#
    );
    let chain = load_chain_from_str(&urdf, &ChainSpec::default()).unwrap();
    let mut data = ChainData::new(&chain);
    let pose = chain.forward_kinematics(&[0.0], &mut data);
    let (cr, sr) = (roll.cos(), roll.sin());
    let (cp, sp) = (pitch.cos(), pitch.sin());
    let (cy, sy) = (yaw.cos(), yaw.sin());
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr);
    let ry = Matrix3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
    let rz = Matrix3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0);
    let r = rz * ry * rx;
    assert!((pose.rotation - r).norm() < 1e-12, "{}", pose.rotation);
    let p = Vector3::new(0.1, 0.2, 0.3) + r * Vector3::new(0.0, 0.0, 0.5);
    assert!((pose.position - p).norm() < 1e-12);
}

#[test]
fn mimic_joint_moves_with_its_primary() {
    let path = workspace().join("tests/urdf/mimic_gripper.urdf");
    let chain = load(&path, Some("base_link"), Some("left_fingertip"));
    // 5 moving joints on the chain, 4 variables: the mimic is not a variable.
    assert_eq!(chain.joints().len(), 5);
    assert_eq!(chain.dof(), 4);
    assert!(names(&chain)
        .iter()
        .all(|n| *n != "left_inner_finger_joint"));
    let mimic = &chain.joints()[4];
    assert_eq!(mimic.name, "left_inner_finger_joint");
    assert_eq!(
        mimic.variable, 3,
        "the mimic is driven by left_knuckle_joint's variable"
    );
    assert_eq!((mimic.multiplier, mimic.offset), (-0.8, 0.1));

    // The same arm with the mimic tag removed has 5 variables. With q_inner = −0.8 q_k + 0.1 it
    // must reach the same pose, and the mimic chain's knuckle column must be
    // J5[:, knuckle] − 0.8 · J5[:, inner].
    let text = std::fs::read_to_string(&path).unwrap();
    let tag = r#"<mimic joint="left_knuckle_joint" multiplier="-0.8" offset="0.1"/>"#;
    assert!(text.contains(tag));
    let free_text = text.replacen(tag, "", 1);
    let free =
        load_chain_from_str(&free_text, &spec(Some("base_link"), Some("left_fingertip"))).unwrap();
    assert_eq!(free.dof(), 5);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut dm, mut df) = (ChainData::new(&chain), ChainData::new(&free));
    let (mut jm, mut jf) = (Mat::<f64>::zeros(6, 4), Mat::<f64>::zeros(6, 5));
    for _ in 0..SAMPLES {
        let q = random_q(&chain, &mut rng);
        let mut q5 = q.clone();
        q5.push(-0.8 * q[3] + 0.1);
        let pm = chain.forward_kinematics(&q, &mut dm);
        let pf = free.forward_kinematics(&q5, &mut df);
        assert!((pm.position - pf.position).norm() < 1e-12);
        assert!((pm.rotation - pf.rotation).norm() < 1e-12);
        chain.jacobian(&q, &mut dm, jm.as_mut());
        free.jacobian(&q5, &mut df, jf.as_mut());
        for r in 0..6 {
            for j in 0..3 {
                assert!((jm[(r, j)] - jf[(r, j)]).abs() < 1e-12);
            }
            let expected = jf[(r, 3)] - 0.8 * jf[(r, 4)];
            assert!((jm[(r, 3)] - expected).abs() < 1e-12, "row {r}");
        }
    }
}

/// The right finger's joints both mimic left_knuckle_joint, which is on the other finger: the
/// knuckle's position is then a variable of the right finger's chain (the URDF spec's
/// position = multiplier · primary + offset), with the knuckle's limits, and the chain must
/// move exactly as the same arm with the two mimics written out as functions of it.
#[test]
fn mimic_of_a_joint_off_the_chain_follows_its_primary() {
    let path = workspace().join("tests/urdf/mimic_gripper.urdf");
    let right = load(&path, Some("base_link"), Some("right_inner_finger"));
    assert_eq!(
        names(&right),
        ["joint_1", "joint_2", "joint_3", "left_knuckle_joint"]
    );
    assert_eq!(right.joints().len(), 5);
    let mimics: Vec<(&str, &str)> = right
        .mimics()
        .map(|(j, v)| (j.name.as_str(), v.name.as_str()))
        .collect();
    assert_eq!(
        mimics,
        [
            ("right_knuckle_joint", "left_knuckle_joint"),
            ("right_inner_finger_joint", "left_knuckle_joint")
        ]
    );
    let left = load(&path, Some("base_link"), Some("left_fingertip"));
    assert_eq!(
        right.variables()[3].position_limits,
        left.variables()[3].position_limits,
        "the variable keeps its primary's range"
    );
    check_chain("mimic_gripper right finger", &right, 12);

    // Written out: the same two joints without <mimic>, driven by q_k and −0.8 q_k + 0.1.
    let text = std::fs::read_to_string(&path).unwrap();
    let free_text = text
        .replacen(r#"<mimic joint="left_knuckle_joint"/>"#, "", 1)
        .replacen(
            r#"<mimic joint="left_knuckle_joint" multiplier="-0.8" offset="0.1"/>"#,
            "",
            2,
        );
    let free = load_chain_from_str(
        &free_text,
        &spec(Some("base_link"), Some("right_inner_finger")),
    )
    .unwrap();
    assert_eq!(free.dof(), 5);
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let (mut dr, mut df) = (ChainData::new(&right), ChainData::new(&free));
    for _ in 0..SAMPLES {
        let q = random_q(&right, &mut rng);
        let q5 = [q[0], q[1], q[2], q[3], -0.8 * q[3] + 0.1];
        let pr = right.forward_kinematics(&q, &mut dr);
        let pf = free.forward_kinematics(&q5, &mut df);
        assert!((pr.position - pf.position).norm() < 1e-12);
        assert!((pr.rotation - pf.rotation).norm() < 1e-12);
    }
}

/// One chain with every kind of joint axis the evaluation treats differently: ±x, ±y, ±z
/// (one unnormalised), tilted axes (one pointing mostly along −z), prismatic joints along −y
/// and a tilted axis, a continuous joint, origins with and without rotation, consecutive fixed
/// joints, a rotated tool offset, and mimic joints before and after their primaries (one on a
/// negative axis with a negative multiplier). Joint i links `l{i}` to `l{i+1}`:
/// (name, type, origin xyz, origin rpy, axis, limit "lower upper", mimic "primary multiplier offset").
const EVERY_AXIS: [(&str, &str, &str, &str, &str, &str, &str); 14] = [
    (
        "neg_z", "revolute", "0 0 0.3", "0 0 0", "0 0 -1", "-3 3", "",
    ),
    (
        "y_rotated_origin",
        "revolute",
        "0.05 -0.02 0.2",
        "0.3 -0.2 0.1",
        "0 1 0",
        "-2 2",
        "",
    ),
    ("fixed_a", "fixed", "0.1 0 0.05", "0 0.4 0", "", "", ""),
    ("fixed_b", "fixed", "0 0.03 0.1", "-0.2 0 0.5", "", "", ""),
    (
        "slide_neg_y",
        "prismatic",
        "0 0 0.1",
        "0 0 0",
        "0 -1 0",
        "-0.2 0.3",
        "",
    ),
    (
        "neg_x", "revolute", "0.2 0 0", "0 0 0", "-1 0 0", "-2 2", "",
    ),
    (
        "tilted",
        "revolute",
        "0.1 0.1 0",
        "0 0 0",
        "0.3 -0.5 0.81",
        "-2 2",
        "",
    ),
    (
        "slide_tilted",
        "prismatic",
        "0 0 0.05",
        "0.1 0.2 0.3",
        "1 1 0",
        "-0.1 0.1",
        "",
    ),
    (
        "mimic_early",
        "continuous",
        "0 0.05 0.05",
        "0 0 0",
        "0 0 1",
        "",
        "tilted_down -0.5 0.2",
    ),
    (
        "z_unnormalised",
        "continuous",
        "0.1 0 0",
        "0 0 0",
        "0 0 3",
        "",
        "",
    ),
    (
        "tilted_down",
        "revolute",
        "0 0 0.1",
        "0 0 0",
        "0.01 -0.6 -0.8",
        "-2 2",
        "",
    ),
    (
        "mimic_late",
        "revolute",
        "0.05 0 0.05",
        "0 0 0",
        "0 -1 0",
        "-2 2",
        "y_rotated_origin -1.5 -0.1",
    ),
    ("x", "revolute", "0 0 0", "0 0 0", "1 0 0", "-2 2", ""),
    (
        "tool_joint",
        "fixed",
        "0.02 -0.01 0.12",
        "0.3 -0.4 0.7",
        "",
        "",
        "",
    ),
];

fn every_axis_urdf() -> String {
    let links: String = (0..=EVERY_AXIS.len())
        .map(|i| format!(r#"<link name="l{i}"/>"#))
        .collect();
    let joints: String = EVERY_AXIS
        .iter()
        .enumerate()
        .map(|(i, (name, kind, xyz, rpy, axis, limit, mimic))| {
            let mut tags = format!(
                r#"<parent link="l{i}"/><child link="l{}"/><origin xyz="{xyz}" rpy="{rpy}"/>"#,
                i + 1
            );
            if !axis.is_empty() {
                tags += &format!(r#"<axis xyz="{axis}"/>"#);
            }
            if let Some((lower, upper)) = limit.split_once(' ') {
                tags +=
                    &format!(r#"<limit lower="{lower}" upper="{upper}" effort="1" velocity="1"/>"#);
            }
            if let [primary, multiplier, offset] = mimic.split(' ').collect::<Vec<_>>()[..] {
                tags += &format!(
                    r#"<mimic joint="{primary}" multiplier="{multiplier}" offset="{offset}"/>"#
                );
            }
            format!(r#"<joint name="{name}" type="{kind}">{tags}</joint>"#)
        })
        .collect();
    format!(r#"<robot name="every_axis">{links}{joints}</robot>"#)
}

/// The tip pose and 6×n Jacobian straight from the chain's public description (each joint's
/// origin isometry, unit URDF axis, multiplier and offset), with quaternion isometries and the
/// textbook columns zᵢ × (p − pᵢ), zᵢ (revolute) and zᵢ, 0 (prismatic): the general formula,
/// against which the model's axis-specialised evaluation is checked.
fn reference_kinematics(chain: &Chain, q: &[f64]) -> (Isometry3<f64>, Mat<f64>) {
    let mut frame = Isometry3::identity();
    let mut joints = Vec::new();
    for joint in chain.joints() {
        frame *= joint.origin;
        let z = frame.rotation * joint.axis.into_inner();
        joints.push((joint, z, frame.translation.vector));
        let motion =
            (joint.multiplier * q[joint.variable] + joint.offset) * joint.axis.into_inner();
        frame *= match joint.kind {
            JointKind::Prismatic => Isometry3::translation(motion.x, motion.y, motion.z),
            JointKind::Revolute | JointKind::Continuous => Isometry3::rotation(motion),
        };
    }
    frame *= chain.tip_offset();
    let mut jacobian = Mat::<f64>::zeros(6, chain.dof());
    for (joint, z, origin) in joints {
        let (linear, angular) = match joint.kind {
            JointKind::Prismatic => (z, Vector3::zeros()),
            _ => (z.cross(&(frame.translation.vector - origin)), z),
        };
        for r in 0..3 {
            jacobian[(r, joint.variable)] += joint.multiplier * linear[r];
            jacobian[(r + 3, joint.variable)] += joint.multiplier * angular[r];
        }
    }
    (frame, jacobian)
}

#[test]
fn every_axis_kind_matches_the_general_formula_and_finite_differences() {
    let chain = load_chain_from_str(&every_axis_urdf(), &ChainSpec::default()).unwrap();
    assert_eq!(chain.joints().len(), 11);
    assert_eq!(chain.dof(), 9, "two of the moving joints are mimics");
    check_chain("every_axis", &chain, 3000);

    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let mut data = ChainData::new(&chain);
    let mut jacobian = Mat::<f64>::zeros(6, chain.dof());
    for _ in 0..SAMPLES {
        let q = random_q(&chain, &mut rng);
        let (pose, expected) = reference_kinematics(&chain, &q);
        chain.jacobian(&q, &mut data, jacobian.as_mut());
        let got = data.tip_pose();
        let rotation = pose.rotation.to_rotation_matrix().into_inner();
        assert!(
            (got.position - pose.translation.vector).norm() < 1e-12
                && (got.rotation - rotation).norm() < 1e-12,
            "tip pose differs from the general formula at {q:?}"
        );
        let isometry = data.tip_isometry();
        assert!(
            (isometry.translation.vector - pose.translation.vector).norm() < 1e-12
                && isometry.rotation.angle_to(&pose.rotation) < 1e-12,
            "tip_isometry() differs from the general formula at {q:?}"
        );
        for j in 0..chain.dof() {
            for r in 0..6 {
                assert!(
                    (jacobian[(r, j)] - expected[(r, j)]).abs() < 1e-12,
                    "J[({r}, {j})] = {} but the general formula gives {} at {q:?}",
                    jacobian[(r, j)],
                    expected[(r, j)]
                );
            }
        }
    }
}
