//! The in-process subcommands, run as a user runs them: the real binary on the real robot
//! files. Good calls print the documented JSON; bad arguments exit non-zero with one line.

use serde_json::Value;
use std::process::{Command, Output};

const TR400_Q: &str = "0,-0.1,0.1,-0.1,1.1708";
const TR400_DX: &str = "0,0,0,0.0007,0.0017";

fn repo() -> std::path::PathBuf {
    std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn ikd(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ikd"))
        .args(args)
        .arg("--robots")
        .arg(repo().join("robots"))
        .output()
        .expect("ikd runs")
}

fn json(args: &[&str]) -> Value {
    let out = ikd(&[args, &["--json"]].concat());
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

/// A failing call: non-zero exit, nothing on stdout, one line on stderr containing `needle`.
fn fails_with(args: &[&str], needle: &str) {
    let out = ikd(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} succeeded");
    assert!(
        out.stdout.is_empty(),
        "{args:?} printed {:?}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(
        stderr.contains(needle),
        "{args:?}: stderr {stderr:?} lacks {needle:?}"
    );
    assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr:?}");
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn fk_json_has_position_and_rotation() {
    let v = json(&["fk", "tr400", "--q", "0,0,0,0,0"]);
    let p = floats(&v["position"]);
    // q = 0: shoulder 0.45+0.30 up, 0.30 out; upper arm 0.9 up; forearm 1.0 out; the wrist
    // pitched by its zero (−0.25 about y): 0.12 along its x to axis 5, the tool 0.15 down axis 5.
    let (s, c) = (-0.25f64).sin_cos();
    let expected = [
        0.30 + 1.0 + 0.12 * c - 0.15 * s,
        0.0,
        0.45 + 0.30 + 0.90 - 0.12 * s - 0.15 * c,
    ];
    for (a, b) in p.iter().zip(expected) {
        assert!((a - b).abs() < 1e-12, "{p:?}");
    }
    let r = v["rotation"].as_array().unwrap();
    assert_eq!(r.len(), 3);
    let row = floats(&r[0]);
    for (a, b) in row.iter().zip([c, 0.0, s]) {
        assert!((a - b).abs() < 1e-12, "{row:?}");
    }
}

#[test]
fn jacobian_json_has_six_rows_of_n() {
    let v = json(&["jacobian", "tr400", "--q", TR400_Q]);
    let j = v["jacobian"].as_array().unwrap();
    assert_eq!(j.len(), 6);
    assert!(j.iter().all(|row| row.as_array().unwrap().len() == 5));
    assert!(v["position"].is_array() && v["rotation"].is_array());
}

#[test]
fn solve_json_has_every_documented_key() {
    let v = json(&["solve", "tr400", "--q", TR400_Q, "--dx", TR400_DX]);
    for key in [
        "dq",
        "singular_values",
        "lambda",
        "weights",
        "sigma_hat",
        "in_singular_region",
        "achieved_dx",
        "task_error",
        "degenerate_direction",
        "scaled",
        "clipped",
    ] {
        assert!(v.get(key).is_some(), "missing {key}: {v}");
    }
    assert_eq!(floats(&v["dq"]).len(), 5);
    assert_eq!(v["in_singular_region"], Value::Bool(false));
    // Outside the region the step is exact.
    assert!(floats(&v["task_error"]).iter().all(|e| e.abs() < 1e-12));
}

#[test]
fn solve_flags_select_the_solution() {
    let q = "0,-0.1,0.1,-0.1,1.5608";
    let base = ["solve", "tr400", "--q", q, "--dx", TR400_DX];
    let fixed = json(&[&base[..], &["--mode", "dls", "--lambda", "0.05"]].concat());
    assert_eq!(fixed["lambda"].as_f64(), Some(0.05));
    assert_eq!(floats(&fixed["weights"]), vec![1.0; 5]);
    let weighted = json(&[&base[..], &["--weights", "1,0.5,1,1,1", "--lambda", "0.05"]].concat());
    assert_eq!(floats(&weighted["weights"]), vec![1.0, 0.5, 1.0, 1.0, 1.0]);
    let region = json(
        &[
            &base[..],
            &["--epsilon", "0.3", "--lambda-max", "0.2", "--w-min", "0.1"],
        ]
        .concat(),
    );
    assert_eq!(region["in_singular_region"], Value::Bool(true));
    let lambda = region["lambda"].as_f64().unwrap();
    assert!(lambda > 0.0 && lambda < 0.2);
    let pinv = json(&[&base[..], &["--mode", "pinv"]].concat());
    assert_eq!(pinv["lambda"].as_f64(), Some(0.0));
}

#[test]
fn a_urdf_path_with_base_and_tip_works() {
    let urdf = repo().join("tests/urdf/tree_branches.urdf");
    let describe = json(&["describe", urdf.to_str().unwrap(), "--tip", "l_tool"]);
    let task = describe["task"].as_array().unwrap();
    assert_eq!(task.len(), 6, "full twist task");
    let joints = describe["joints"].as_array().unwrap();
    let n = joints.len();
    let middle = |j: &Value| match (j["lower"].as_f64(), j["upper"].as_f64()) {
        (Some(lo), Some(hi)) => (lo + hi) / 2.0,
        _ => 0.3,
    };
    let q = joints
        .iter()
        .map(|j| middle(j).to_string())
        .collect::<Vec<_>>()
        .join(",");
    let v = json(&[
        "solve",
        urdf.to_str().unwrap(),
        "--tip",
        "l_tool",
        "--q",
        &q,
        "--dx",
        "0.001,0,0,0,0,0",
    ]);
    assert_eq!(floats(&v["dq"]).len(), n);
}

#[test]
fn robots_and_describe_list_the_profiles() {
    let v = json(&["robots"]);
    let names: Vec<&str> = v["robots"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["name"].as_str().unwrap())
        .collect();
    assert!(names.contains(&"tr400"), "{names:?}");
    let d = json(&["describe", "tr400"]);
    assert_eq!(d["policy"]["epsilon"].as_f64(), Some(0.2));
    assert_eq!(d["joints"].as_array().unwrap().len(), 5);
    assert_eq!(d["task"][3], "ang y tool");
    assert_eq!(d["redundancy"]["spare_degrees_of_freedom"], 0);
    let panda = json(&["describe", "panda"]);
    assert_eq!(panda["redundancy"]["spare_degrees_of_freedom"], 1);
    assert_eq!(panda["redundancy"]["limit_avoidance"], 0.0);
    let text = String::from_utf8(ikd(&["describe", "tr400"]).stdout).unwrap();
    assert!(
        text.contains("redundant none (5 joints, 5-row task: no null space)"),
        "{text}"
    );
}

#[test]
fn text_output_is_readable() {
    let out = ikd(&["solve", "tr400", "--q", TR400_Q, "--dx", TR400_DX]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("singular values") && text.contains("ang z tool"),
        "{text}"
    );
}

#[test]
fn bad_arguments_exit_non_zero_with_one_line() {
    fails_with(
        &["solve", "nobot", "--q", "0", "--dx", "0"],
        "no robot 'nobot'",
    );
    fails_with(
        &["fk", "tr400", "--q", "0,0,0"],
        "q has 3 entries, the chain has 5 joints",
    );
    fails_with(&["fk", "tr400", "--q", "0,x,0,0,0"], "'x' is not a number");
    fails_with(
        &["solve", "tr400", "--q", "0,nan,0,0,0", "--dx", TR400_DX],
        "q is not finite",
    );
    // The solver gives the joint's index; the CLI adds its name.
    fails_with(
        &["solve", "tr400", "--q", "0,2,0,0,1", "--dx", TR400_DX],
        "joint 'joint_2': q[1]=2 is outside its range [-1.2, 1.2]",
    );
    fails_with(&["solve", "tr400", "--q", TR400_Q], "--dx");
    fails_with(
        &["describe", "tr400", "--tip", "link_3"],
        "--base/--tip apply to a URDF file",
    );
    let bad = repo().join("tests/urdf/bad_floating.urdf");
    fails_with(&["describe", bad.to_str().unwrap()], "is floating");
    let tree = repo().join("tests/urdf/tree_branches.urdf");
    fails_with(
        &["describe", tree.to_str().unwrap(), "--tip", "nolink"],
        "link 'nolink' is not in the URDF",
    );
    // A good TR400 step with one bad flag.
    let solve = ["solve", "tr400", "--q", TR400_Q];
    let cases: [(&[&str], &str); 11] = [
        (&["--dx", "0,0,inf,0,0"], "dx is not finite"),
        (&["--dx", "0,0"], "dx has 2 entries, the task has 5"),
        (
            &["--dx", TR400_DX, "--mode", "magic"],
            "unknown mode 'magic'",
        ),
        (&["--dx", TR400_DX, "--lambda", "-1"], "lambda must be >= 0"),
        (&["--dx", TR400_DX, "--epsilon", "0"], "epsilon must be > 0"),
        (
            &["--dx", TR400_DX, "--epsilon", "-0.2"],
            "epsilon must be > 0",
        ),
        (
            &["--dx", TR400_DX, "--weights", "1,1"],
            "--weights has 2 values",
        ),
        (
            &["--dx", TR400_DX, "--weights", "1,0,1,1,1"],
            "weights must be > 0",
        ),
        (
            &["--dx", TR400_DX, "--w-min", "0"],
            "w_min must be in (0, 1]",
        ),
        (&["--dx", TR400_DX, "--dt", "0"], "dt must be > 0"),
        (
            &["--dx", TR400_DX, "--lambda", "0.1", "--lambda-max", "0.1"],
            "cannot be used with",
        ),
    ];
    for (flags, needle) in cases {
        fails_with(&[&solve[..], flags].concat(), needle);
    }
    // The server's timing flags are refused before anything is served.
    // (A negative number reads as an unknown flag to clap, which then names the value.)
    for (value, needle) in [
        ("-5", "unexpected argument '-5'"),
        ("abc", "--anticipate-us"),
        ("1.5", "--anticipate-us"),
    ] {
        fails_with(
            &["serve", "--instance", "a=tr400", "--anticipate-us", value],
            needle,
        );
    }
}

#[test]
fn jacobian_in_tip_axes_is_the_rotated_base_jacobian() {
    let base = json(&["jacobian", "tr400", "--q", TR400_Q]);
    let tip = json(&["jacobian", "tr400", "--q", TR400_Q, "--tip-axes"]);
    assert_eq!(tip["axes"], "tip");
    let r: Vec<Vec<f64>> = base["rotation"]
        .as_array()
        .unwrap()
        .iter()
        .map(floats)
        .collect();
    let jb: Vec<Vec<f64>> = base["jacobian"]
        .as_array()
        .unwrap()
        .iter()
        .map(floats)
        .collect();
    let jt: Vec<Vec<f64>> = tip["jacobian"]
        .as_array()
        .unwrap()
        .iter()
        .map(floats)
        .collect();
    for block in [0, 3] {
        for i in 0..3 {
            for c in 0..5 {
                // (Rᵀ v)_i = Σ_k R[k][i] v_k
                let expected: f64 = (0..3).map(|k| r[k][i] * jb[block + k][c]).sum();
                assert!((jt[block + i][c] - expected).abs() < 1e-12);
            }
        }
    }
}

#[test]
fn weighted_components_follow_the_region_law() {
    let q = "0,-0.1,0.1,-0.1,1.5608";
    let base = ["solve", "tr400", "--q", q, "--dx", TR400_DX];
    let by_label = json(&[&base[..], &["--weighted", "lin y base", "--w-min", "0.1"]].concat());
    let by_row = json(&[&base[..], &["--weighted", "1", "--w-min", "0.1"]].concat());
    assert_eq!(by_label["weights"], by_row["weights"]);
    let w = floats(&by_label["weights"]);
    assert!(w[1] < 0.2 && w[1] >= 0.1, "{w:?}");
    assert!(
        w.iter().enumerate().all(|(i, x)| i == 1 || *x == 1.0),
        "{w:?}"
    );
    fails_with(
        &[&base[..], &["--weighted", "ang x tool"]].concat(),
        "not a task component",
    );
    fails_with(
        &[&base[..], &["--weighted", "7"]].concat(),
        "beyond the task's 5 rows",
    );
}

#[test]
fn describe_lists_mimic_joints_with_their_primary() {
    let urdf = repo().join("tests/urdf/mimic_gripper.urdf");
    let args = [
        "describe",
        urdf.to_str().unwrap(),
        "--base",
        "base_link",
        "--tip",
        "right_inner_finger",
    ];
    let d = json(&args);
    let mimics = d["mimics"].as_array().unwrap();
    assert_eq!(mimics.len(), 2);
    assert_eq!(mimics[1]["name"], "right_inner_finger_joint");
    assert_eq!(mimics[1]["primary"], "left_knuckle_joint");
    assert_eq!(mimics[1]["multiplier"].as_f64(), Some(-0.8));
    assert_eq!(mimics[1]["offset"].as_f64(), Some(0.1));
    let text = String::from_utf8(ikd(&args).stdout).unwrap();
    assert!(
        text.contains("mimic     right_inner_finger_joint = -0.8 × left_knuckle_joint +0.1  (primary off the chain)"),
        "{text}"
    );
}

#[test]
fn describe_keeps_its_columns_for_long_joint_names() {
    let long = "left_arm_shoulder_flexion_extension_joint"; // 41 characters
    let text = std::fs::read_to_string(repo().join("tests/urdf/fixed_tool.urdf")).unwrap();
    let first = "shoulder_pan_joint";
    assert!(text.contains(&format!("\"{first}\"")));
    let urdf = std::env::temp_dir().join(format!("ikd-long-names-{}.urdf", std::process::id()));
    std::fs::write(
        &urdf,
        text.replace(&format!("\"{first}\""), &format!("\"{long}\"")),
    )
    .unwrap();
    let out = ikd(&["describe", urdf.to_str().unwrap()]);
    std::fs::remove_file(&urdf).unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    let rows: Vec<&str> = text
        .lines()
        .skip_while(|l| !l.starts_with("joints"))
        .take_while(|l| l.starts_with("joints") || l.starts_with("          "))
        .collect();
    assert!(
        rows.len() >= 3 && rows.iter().any(|r| r.contains(long)),
        "{text}"
    );
    // Every row's "type" column starts at the same place, right after the longest name.
    let type_column = rows[0].find("type").unwrap();
    assert!(type_column > 10 + long.len(), "{text}");
    for row in &rows[1..] {
        let kind = &row[type_column..];
        assert!(
            ["revolute", "continuous", "prismatic"]
                .iter()
                .any(|k| kind.starts_with(k)),
            "misaligned row {row:?} in\n{text}"
        );
    }
}

#[test]
fn chains_refuses_bad_arguments_with_one_line_and_surveys_broken_files() {
    let empty = std::env::temp_dir().join(format!("ikd-chains-empty-{}", std::process::id()));
    std::fs::create_dir_all(&empty).unwrap();
    fails_with(&["chains", empty.to_str().unwrap()], "no .urdf file there");
    std::fs::remove_dir_all(&empty).unwrap();
    let tr400 = repo().join("robots/tr400/tr400.urdf");
    for bad in ["0", "-1", "NaN"] {
        fails_with(
            &["chains", tr400.to_str().unwrap(), "--tolerance", bad],
            "--tolerance must be > 0",
        );
    }
    // A broken file is reported as refused, with the reason, beside the good ones.
    let urdf = repo().join("tests/urdf");
    let v = json(&["chains", urdf.to_str().unwrap()]);
    let files = v["files"].as_array().unwrap();
    let file = |name: &str| files.iter().find(|f| f["file"] == name).unwrap();
    let malformed = file("bad_malformed.urdf")["refused"].as_str().unwrap();
    assert!(malformed.contains("malformed URDF"), "{malformed}");
    let floating = &file("bad_floating.urdf")["chains"][0];
    assert_eq!(
        floating["kind"], "floating joint on the chain",
        "{floating}"
    );
    assert_eq!(file("fixed_tool.urdf")["chains"][0]["ok"], true);
}

/// `ikd fk --json`'s pose fed back to `ikd ik`: the answer's keys, a q whose pose is the
/// target, and for the TR400's 5-component task the note that the rest is free.
#[test]
fn ik_reaches_the_pose_fk_printed() {
    for (robot, q) in [("irb2000", "0.3,-0.4,0.5,0.2,-0.6,0.1"), ("tr400", TR400_Q)] {
        let pose = json(&["fk", robot, "--q", q]);
        let flat = |v: &Value| -> Vec<String> {
            let mut out = Vec::new();
            for x in v.as_array().unwrap() {
                match x.as_array() {
                    Some(row) => out.extend(row.iter().map(|x| x.to_string())),
                    None => out.push(x.to_string()),
                }
            }
            out
        };
        let (position, rotation) = (flat(&pose["position"]), flat(&pose["rotation"]));
        let target = [
            "ik",
            robot,
            "--position",
            &position.join(","),
            "--rotation",
            &rotation.join(","),
        ];
        let answer = json(&target);
        for key in [
            "converged",
            "stop",
            "q",
            "position_error",
            "rotation_error",
            "iterations",
            "restarts",
            "solve_ns",
            "components",
        ] {
            assert!(answer.get(key).is_some(), "{robot}: no {key:?} in {answer}");
        }
        assert_eq!(answer["converged"], true, "{answer}");
        assert!(answer["position_error"].as_f64().unwrap() <= 1e-5);
        assert!(answer["rotation_error"].as_f64().unwrap() <= 1e-5);
        let q: Vec<String> = floats(&answer["q"]).iter().map(f64::to_string).collect();
        let reached = json(&["fk", robot, "--q", &q.join(",")]);
        let offset = floats(&reached["position"])
            .iter()
            .zip(floats(&pose["position"]))
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(offset <= 1e-5, "{robot}: {reached} vs {pose}");
        let text = String::from_utf8(ikd(&target).stdout).unwrap();
        assert!(text.contains("converged       yes"), "{text}");
        assert_eq!(
            text.contains("5 of 6 components solved for"),
            robot == "tr400",
            "{text}"
        );
    }
}

#[test]
fn ik_refuses_bad_targets_with_one_line_and_says_when_it_found_nothing() {
    fn ik<'a>(position: &'a str, rotation: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
        let mut args = vec![
            "ik",
            "irb2000",
            "--position",
            position,
            "--rotation",
            rotation,
        ];
        args.extend_from_slice(extra);
        args
    }
    let identity = "1,0,0,0,1,0,0,0,1";
    fails_with(
        &ik("1,0,1", "1,0,0,0,1,0,0,0,2", &[]),
        "not a rotation matrix",
    );
    fails_with(&ik("1,0,1", "-1,0,0,0,1,0,0,0,1", &[]), "determinant");
    fails_with(&ik("1,0,nan", identity, &[]), "position is not finite");
    fails_with(&ik("1,0", identity, &[]), "--position has 2 numbers");
    fails_with(&ik("1,0,1", "1,0,0", &[]), "--rotation has 3 numbers");
    fails_with(
        &ik("1,0,1", identity, &["--seed", "0,0"]),
        "the seed has 2 entries",
    );
    fails_with(
        &ik("1,0,1", identity, &["--seed", "0,0,9,0,0,0"]),
        "joint_3",
    );
    fails_with(
        &ik("1,0,1", identity, &["--tolerance", "-1"]),
        "tolerance must be > 0",
    );
    fails_with(
        &ik("1,0,1", identity, &["--timeout-ms", "0"]),
        "--timeout-ms must be in",
    );
    fails_with(&["ik", "irb2000", "--position", "1,0,1"], "--rotation");
    // Out of reach: the best q is printed, and the exit status says it is no solution.
    let out = ikd(&ik("10,0,1", identity, &["--timeout-ms", "20", "--json"]));
    assert_eq!(out.status.code(), Some(1));
    let answer: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        (answer["converged"].as_bool(), answer["stop"].as_str()),
        (Some(false), Some("timed_out"))
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("no solution within 1e-5") || stderr.contains("no solution within 0.00001"),
        "{stderr}"
    );
}

/// `--targets`: one line out per target in order, ids echoed; a line that is not a target
/// gets an `error` and the run goes on, with an error status at the end.
#[test]
fn ik_targets_answer_every_line() {
    use std::io::Write;
    let pose = json(&["fk", "irb2000", "--q", "0.1,0.2,0.3,0.4,0.5,0.6"]);
    let good = format!(
        "{{\"id\": \"a\", \"position\": {}, \"rotation\": {}}}",
        pose["position"], pose["rotation"]
    );
    let input = format!(
        "{good}\n\n{{\"id\": 2, \"position\": [1, 2]}}\nnot json\n{}\n",
        good.replace("\"a\"", "[3]")
    );
    let mut child = Command::new(env!("CARGO_BIN_EXE_ikd"))
        .args(["ik", "irb2000", "--targets", "-", "--robots"])
        .arg(repo().join("robots"))
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let lines: Vec<Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 4);
    assert_eq!(
        (&lines[0]["id"], &lines[0]["converged"]),
        (&Value::from("a"), &Value::from(true))
    );
    assert_eq!(lines[1]["id"], 2);
    assert!(lines[1]["error"]
        .as_str()
        .unwrap()
        .starts_with("line 3: \"position\" has 2 numbers"));
    assert!(lines[2]["error"]
        .as_str()
        .unwrap()
        .starts_with("line 4: not JSON"));
    assert_eq!(
        (&lines[3]["id"], &lines[3]["converged"]),
        (&serde_json::json!([3]), &Value::from(true))
    );
    assert_eq!(
        lines[0]["q"], lines[3]["q"],
        "the same target, the same answer"
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("2 of 4 targets refused"), "{stderr}");
}
