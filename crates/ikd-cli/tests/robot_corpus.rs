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
