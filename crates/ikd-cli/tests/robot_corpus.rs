//! The public corpus of real robot descriptions (PyPI `example-robot-data` 6.0.0, installed
//! into a cache folder by `tests/corpus/example-robot-data.sh`): every chain from a root to a
//! leaf of every file loads and passes its checks, or is refused with one line that names a
//! real unsupported feature; the arms users bring print a Jacobian; and the committed
//! `docs/robots-corpus.md` is exactly what `ikd chains --markdown` prints for it.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::Duration;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The corpus folder: `IKD_ROBOT_CORPUS` if set, else what the install script prints (it
/// installs on first use). A corpus that cannot be had fails the tests: they do not skip.
fn corpus() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        if let Some(dir) = std::env::var_os("IKD_ROBOT_CORPUS") {
            return dir.into();
        }
        let script = workspace().join("tests/corpus/example-robot-data.sh");
        let out = Command::new("bash")
            .arg(&script)
            .stderr(Stdio::inherit())
            .output()
            .expect("running tests/corpus/example-robot-data.sh");
        assert!(
            out.status.success(),
            "installing example-robot-data failed (see above); the corpus tests need it"
        );
        PathBuf::from(String::from_utf8(out.stdout).unwrap().trim())
    })
}

/// Runs ikd and waits at most `limit`: a hang is a failure, not a stuck suite.
fn ikd(args: &[&str], limit: Duration) -> Output {
    let child = Command::new(env!("CARGO_BIN_EXE_ikd"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id().to_string();
    // Collected on a thread of its own, so that a full pipe cannot stall the child.
    let (done, output) = std::sync::mpsc::channel();
    std::thread::spawn(move || done.send(child.wait_with_output()));
    match output.recv_timeout(limit) {
        Ok(out) => out.unwrap(),
        Err(_) => {
            let _ = Command::new("kill").args(["-9", &pid]).status();
            panic!("ikd {args:?} did not finish within {limit:?}");
        }
    }
}

fn survey() -> &'static Value {
    static SURVEY: OnceLock<Value> = OnceLock::new();
    SURVEY.get_or_init(|| {
        let dir = corpus().to_str().unwrap();
        let out = ikd(&["chains", dir, "--json"], Duration::from_secs(120));
        assert!(
            out.status.success(),
            "ikd chains failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).unwrap()
    })
}

fn files() -> &'static [Value] {
    survey()["files"].as_array().unwrap()
}

#[test]
fn every_file_is_read_and_every_chain_loads_or_names_what_is_unsupported() {
    assert_eq!(
        files().len(),
        69,
        "example-robot-data 6.0.0 ships 69 .urdf files"
    );
    let mut loaded = 0;
    for file in files() {
        let name = file["file"].as_str().unwrap();
        if let Some(why) = file["refused"].as_str() {
            // The one file refused as a whole is xacro output without any link in it.
            assert_eq!(name, "ur_description/urdf/ur3.urdf", "{name}: {why}");
            assert_eq!(why, "the URDF has no <link>");
            continue;
        }
        for chain in file["chains"].as_array().unwrap() {
            if let Some(why) = chain["refused"].as_str() {
                let kind = chain["kind"].as_str().unwrap();
                assert!(!why.contains('\n'), "{name}: a refusal is one line: {why}");
                assert_ne!(
                    kind, "needs xacro",
                    "{name}: no file of the corpus holds xacro elements"
                );
                assert!(
                    [
                        "no moving joint (fixed joints only)",
                        "joint without <limit>",
                        "joint range [0, 0]",
                        "unusable mimic",
                    ]
                    .contains(&kind),
                    "{name} {} → {}: refused for an unexpected reason: {why}",
                    chain["base"],
                    chain["tip"]
                );
            } else {
                // `ikd chains` fails when a discrepancy exceeds the tolerance; check anyway.
                assert_eq!(chain["ok"], true, "{name}: {chain}");
                assert!(
                    chain["discrepancy"].as_f64().unwrap() < 1e-6,
                    "{name}: {chain}"
                );
                loaded += 1;
            }
        }
    }
    assert!(loaded >= 500, "only {loaded} chains loaded");
}

/// The arms of the corpus, with a chain users solve for: (file, base, tip, joints).
const ARMS: [(&str, &str, &str, usize); 12] = [
    (
        "ur_description/urdf/ur5_robot.urdf",
        "base_link",
        "ee_link",
        6,
    ),
    (
        "ur_description/urdf/ur10_robot.urdf",
        "base_link",
        "ee_link",
        6,
    ),
    (
        "ur_description/urdf/ur3_robot.urdf",
        "base_link",
        "tool0",
        6,
    ),
    (
        "panda_description/urdf/panda.urdf",
        "panda_link0",
        "panda_hand_tcp",
        7,
    ),
    (
        "tiago_description/robots/tiago.urdf",
        "torso_lift_link",
        "arm_tool_link",
        7,
    ),
    (
        "talos_data/robots/talos_full_v2.urdf",
        "torso_2_link",
        "gripper_left_base_link",
        7,
    ),
    (
        "kinova_description/robots/kinova.urdf",
        "base",
        "j2s6s200_end_effector",
        6,
    ),
    (
        "baxter_description/urdf/baxter.urdf",
        "base",
        "left_gripper",
        7,
    ),
    ("xarm_description/urdf/xarm7.urdf", "world", "link_eef", 7),
    ("z1_description/urdf/z1.urdf", "world", "gripperMover", 7),
    (
        "so_arm_description/urdf/so101.urdf",
        "base_link",
        "gripper_frame_link",
        5,
    ),
    (
        "pr2_description/urdf/pr2.urdf",
        "torso_lift_link",
        "l_gripper_tool_frame",
        7,
    ),
];

#[test]
fn the_arms_print_a_jacobian() {
    for (file, base, tip, joints) in ARMS {
        let urdf = corpus().join(file);
        let q = vec!["0.1"; joints].join(",");
        let out = ikd(
            &[
                "jacobian",
                urdf.to_str().unwrap(),
                "--base",
                base,
                "--tip",
                tip,
                "--q",
                &q,
                "--json",
            ],
            Duration::from_secs(30),
        );
        assert!(
            out.status.success(),
            "{file} {base} → {tip}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let report: Value = serde_json::from_slice(&out.stdout).unwrap();
        let rows = report["jacobian"].as_array().expect("a jacobian");
        assert_eq!(rows.len(), 6, "{file}");
        for row in rows {
            let row = row.as_array().unwrap();
            assert_eq!(row.len(), joints, "{file}");
            assert!(row.iter().all(|v| v.as_f64().is_some_and(f64::is_finite)));
        }
        // These files are clean: nothing was skipped, so nothing is said on stderr.
        assert!(
            out.stderr.is_empty(),
            "{file}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn the_committed_corpus_table_is_what_ikd_chains_prints() {
    let out = ikd(
        &["chains", corpus().to_str().unwrap(), "--markdown"],
        Duration::from_secs(120),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let printed = String::from_utf8(out.stdout).unwrap();
    let committed = std::fs::read_to_string(workspace().join("docs/robots-corpus.md")).unwrap();
    assert!(
        printed == committed,
        "docs/robots-corpus.md is stale: regenerate it with\n  \
         ikd chains \"$(bash tests/corpus/example-robot-data.sh)\" --markdown > docs/robots-corpus.md"
    );
}

/// `ikd ik --targets -` on the arms: targets made by `ikd fk` at joint positions spread over
/// each joint's range (from `ikd describe`) are all reached, and `ikd fk` of each returned q
/// is within the tolerance of its target.
#[test]
fn the_arms_reach_poses_made_by_ikd_fk() {
    for (file, base, tip, _) in ARMS {
        let urdf = corpus().join(file);
        let chain = [urdf.to_str().unwrap(), "--base", base, "--tip", tip];
        let run = |args: &[&str], input: Option<&str>| {
            let out = ikd_with_input(&[&args[..1], &chain[..], &args[1..]].concat(), input);
            assert!(
                out.status.success(),
                "{file} {args:?}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            String::from_utf8(out.stdout).unwrap()
        };
        let described: Value = serde_json::from_str(&run(&["describe", "--json"], None)).unwrap();
        let ranges: Vec<(f64, f64)> = described["joints"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| {
                let bound = |key: &str, default: f64| j[key].as_f64().unwrap_or(default);
                (bound("lower", -3.0), bound("upper", 3.0))
            })
            .collect();
        let mut lines = String::new();
        let mut targets = Vec::new();
        for k in 0..8 {
            let q: Vec<String> = ranges
                .iter()
                .enumerate()
                .map(|(j, (lo, hi))| {
                    let u = ((3 * k + 5 * j + 1) % 11) as f64 / 10.0;
                    (lo + u * (hi - lo)).to_string()
                })
                .collect();
            let pose: Value =
                serde_json::from_str(&run(&["fk", "--json", "--q", &q.join(",")], None)).unwrap();
            lines.push_str(&format!(
                "{{\"id\": {k}, \"position\": {}, \"rotation\": {}}}\n",
                pose["position"], pose["rotation"]
            ));
            targets.push(pose);
        }
        // A budget no debug build on a busy machine runs into: answers, not speed, are tested.
        let solved = run(
            &["ik", "--targets", "-", "--timeout-ms", "5000"],
            Some(&lines),
        );
        let results: Vec<Value> = solved
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(results.len(), targets.len(), "{file}");
        for (k, (result, target)) in results.iter().zip(&targets).enumerate() {
            assert_eq!(result["id"], k, "{file}");
            assert_eq!(result["converged"], true, "{file} target {k}: {result}");
            let q: Vec<String> = result["q"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.to_string())
                .collect();
            let reached: Value =
                serde_json::from_str(&run(&["fk", "--json", "--q", &q.join(",")], None)).unwrap();
            let distance = |key: &str| {
                let flat = |v: &Value| -> Vec<f64> {
                    let mut out = Vec::new();
                    let mut stack = vec![v.clone()];
                    while let Some(v) = stack.pop() {
                        match v {
                            Value::Array(items) => stack.extend(items.into_iter().rev()),
                            v => out.push(v.as_f64().unwrap()),
                        }
                    }
                    out
                };
                let (a, b) = (flat(&reached[key]), flat(&target[key]));
                a.iter()
                    .zip(&b)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max)
            };
            // 1e-5 m on the position; a rotation 1e-5 rad away moves no entry by more.
            assert!(
                distance("position") <= 1e-5,
                "{file} target {k}: {reached} vs {target}"
            );
            assert!(
                distance("rotation") <= 1e-5,
                "{file} target {k}: {reached} vs {target}"
            );
        }
    }
}

/// Runs ikd to completion with `input` on its stdin (none: stdin closed).
fn ikd_with_input(args: &[&str], input: Option<&str>) -> Output {
    use std::io::Write;
    let mut child = Command::new(env!("CARGO_BIN_EXE_ikd"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    if let Some(input) = input {
        stdin.write_all(input.as_bytes()).unwrap();
    }
    drop(stdin);
    child.wait_with_output().unwrap()
}

/// Regression: a solve that converged after restarts reported the q of least error norm
/// instead of the converged one, when an earlier attempt had come nearer by the norm with
/// one of its two errors above the tolerance (this Baxter target, 33 restarts: "converged"
/// with a position error of 1.18e-5 m).
#[test]
fn a_converged_answer_is_the_converged_q_not_an_earlier_nearer_one() {
    let urdf = corpus().join("baxter_description/urdf/baxter.urdf");
    let out = ikd(
        &[
            "ik",
            urdf.to_str().unwrap(),
            "--base",
            "base",
            "--tip",
            "left_gripper",
            "--position=-0.32529323559249096,1.2287220392732587,0.4676161470924357",
            "--rotation=0.4867918979580335,-0.8396320125655194,0.2409392694385674,\
             0.32611005066231447,0.4305676469785362,0.8415840636753936,\
             -0.8103615754337308,-0.3311035862846271,0.48340928022744883",
            "--timeout-ms",
            "5000",
            "--json",
        ],
        Duration::from_secs(60),
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let result: Value = serde_json::from_str(&stdout).unwrap();
    if result["converged"] == true {
        for key in ["position_error", "rotation_error"] {
            let error = result[key].as_f64().unwrap();
            assert!(
                error <= 1e-5,
                "{key} {error:e} in a converged answer: {result}"
            );
        }
    }
    assert_eq!(result["converged"], true, "{result}");
}
