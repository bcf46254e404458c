//! Profiles: the shipped ones load; every bad key or value is an error that names the key.

use ikd_model::ChainSpec;
use ikd_profile::{discover, ProfileError, Robot, PROFILE_FILE};
use ikd_solver::{LambdaRule, Mode, SigmaHat, WeightRule};
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

const GOOD: &str = r#"
urdf = "URDF"
base = "base_link"
tip = "tool0"
rate_hz = 100.0
task = ["lin x base", "lin y base", "lin z base", "ang y tool", "ang z tool"]
[solver]
mode = "wdls"
sigma_hat = "abs_cos joint_5"
epsilon = 0.2
lambda_max = 0.15
weighted = ["ang y tool"]
w_min = 0.01
"#;

/// Writes a profile (with `URDF` replaced by the TR400's URDF path) into a temp robot folder.
fn write_profile(text: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let robot_dir = dir.path().join("bot");
    std::fs::create_dir(&robot_dir).unwrap();
    let urdf = repo().join("robots/tr400/tr400.urdf");
    let text = text.replace("URDF", urdf.to_str().unwrap());
    let path = robot_dir.join(PROFILE_FILE);
    std::fs::write(&path, text).unwrap();
    (dir, path)
}

fn load(text: &str) -> Result<Robot, ProfileError> {
    let (_dir, path) = write_profile(text);
    Robot::from_profile(&path)
}

#[test]
fn shipped_profiles_load() {
    let names = discover(&repo().join("robots")).unwrap();
    assert!(names.contains(&"tr400".to_string()), "{names:?}");
    for name in names {
        Robot::resolve(&name, &repo().join("robots"), &ChainSpec::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

#[test]
fn tr400_profile_carries_the_papers_settings() {
    let robot = Robot::resolve("tr400", &repo().join("robots"), &ChainSpec::default()).unwrap();
    let s = robot.defaults();
    assert_eq!(s.mode, Mode::Wdls);
    assert_eq!(s.epsilon, 0.2);
    assert_eq!(s.lambda, LambdaRule::Region { lambda_max: 0.15 });
    assert_eq!(
        s.weights,
        WeightRule::Region {
            w_min: 0.01,
            variable: [false, false, false, true, false, false]
        }
    );
    assert_eq!(s.sigma_hat, SigmaHat::AbsCosJoint(4));
    assert_eq!(robot.solver().rows(), 5);
    assert_eq!(robot.rate_hz(), 100.0);
}

#[test]
fn a_good_profile_loads_under_its_folder_name() {
    let robot = load(GOOD).unwrap();
    assert_eq!(robot.name(), "bot");
}

fn assert_bad(text: &str, key: &str) {
    match load(text) {
        Err(e) => {
            let message = e.to_string();
            assert!(
                message.contains(key),
                "error for `{key}` does not name it: {message}"
            );
        }
        Ok(_) => panic!("profile with a bad `{key}` loaded"),
    }
}

#[test]
fn unknown_keys_are_errors_naming_the_key() {
    assert_bad(&format!("{GOOD}\nspeed = 3\n"), "speed");
    assert_bad(&GOOD.replace("epsilon", "epsilom"), "epsilom");
    assert_bad(
        &format!("{GOOD}\n[limits.joint_1]\nvelosity = 1\n"),
        "velosity",
    );
}

#[test]
fn bad_values_are_errors_naming_the_key() {
    // (text in the good profile, its bad replacement, the key the error must name)
    let replaced = [
        ("rate_hz = 100.0", "rate_hz = -1", "rate_hz"),
        ("rate_hz = 100.0", "rate_hz = \"fast\"", "rate_hz"),
        ("mode = \"wdls\"", "mode = \"magic\"", "solver.mode"),
        ("epsilon = 0.2", "epsilon = -0.2", "epsilon"),
        ("w_min = 0.01", "w_min = 2.0", "w_min"),
        ("lambda_max = 0.15", "lambda_max = -1", "lambda_max"),
        (
            "lambda_max = 0.15",
            "lambda_max = 0.15\nlambda = 0.1",
            "solver.lambda",
        ),
        (
            "\"ang y tool\"]\nw_min",
            "\"ang x tool\"]\nw_min",
            "solver.weighted",
        ),
        ("abs_cos joint_5", "abs_cos joint_9", "solver.sigma_hat"),
        ("abs_cos joint_5", "guess", "solver.sigma_hat"),
        ("\"lin x base\",", "\"lin w base\",", "task"),
        ("\"lin y base\",", "\"lin x base\",", "task"),
        (
            "weighted = [\"ang y tool\"]\nw_min = 0.01",
            "weights = [1, 1, 1]",
            "solver.weights",
        ),
    ];
    for (good, bad, key) in replaced {
        assert!(GOOD.contains(good), "the test's profile lacks {good:?}");
        assert_bad(&GOOD.replace(good, bad), key);
    }
    // (a limits table appended to the good profile, the key the error must name)
    let appended = [
        ("[limits.joint_9]\nvelocity = 1", "limits.joint_9"),
        ("[limits.joint_1]\nvelocity = 0", "limits.joint_1.velocity"),
        ("[limits.joint_1]\nlower = 1\nupper = -1", "limits.joint_1"),
    ];
    for (table, key) in appended {
        assert_bad(&format!("{GOOD}\n{table}\n"), key);
    }
}

#[test]
fn limit_overrides_replace_the_urdf_values() {
    let robot = load(&format!(
        "{GOOD}\n[limits.joint_2]\nvelocity = 0.5\nlower = -0.3\n"
    ))
    .unwrap();
    let limit = robot.solver().limits().joints()[1];
    assert_eq!(limit.velocity, Some(0.5));
    assert_eq!(limit.position, Some((-0.3, 1.2)));
}

#[test]
fn missing_files_and_unknown_robots_are_clear() {
    let err = load(&GOOD.replace("URDF", "/nonexistent/x")).unwrap_err();
    assert!(matches!(err, ProfileError::Model { .. }), "{err}");
    let err = Robot::resolve("nobot", &repo().join("robots"), &ChainSpec::default()).unwrap_err();
    assert!(matches!(err, ProfileError::UnknownRobot { .. }));
    assert!(
        err.to_string().contains("tr400"),
        "lists the known robots: {err}"
    );
    let err = Robot::from_profile(Path::new("/nonexistent/profile.toml")).unwrap_err();
    assert!(matches!(err, ProfileError::Io { .. }));
}

#[test]
fn a_bare_urdf_gets_the_full_twist_task() {
    let robot = Robot::resolve(
        repo()
            .join("tests/urdf/arm7_continuous.urdf")
            .to_str()
            .unwrap(),
        &repo().join("robots"),
        &ChainSpec::default(),
    )
    .unwrap();
    assert_eq!(robot.solver().rows(), 6);
    assert_eq!(robot.solver().joints(), 7);
}

#[test]
fn the_redundancy_section_sets_weights_and_objectives_by_joint_name() {
    let text = format!(
        "{GOOD}[redundancy]\njoint_weights = {{ joint_1 = 0.5 }}\nlimit_avoidance = 2.0\n\
         posture = {{ joint_2 = 0.3 }}\nposture_gain = 4.0\n"
    );
    let robot = load(&text).unwrap();
    let r = robot.defaults().redundancy;
    assert_eq!(r.joint_weights.unwrap()[..5], [0.5, 1.0, 1.0, 1.0, 1.0]);
    assert_eq!(r.limit_avoidance, 2.0);
    let posture = r.posture.unwrap();
    // Joints not named rest at the middle of their range (all of the TR400's are symmetric).
    assert_eq!(posture.q_rest[..5], [0.0, 0.3, 0.0, 0.0, 0.0]);
    assert_eq!(posture.gain, 4.0);
    assert!(load(GOOD).unwrap().defaults().redundancy == ikd_solver::Redundancy::NONE);
    for (section, key) in [
        (
            "joint_weights = { joint_9 = 1.0 }",
            "redundancy.joint_weights.joint_9",
        ),
        (
            "joint_weights = { joint_1 = 0.0 }",
            "redundancy.joint_weights",
        ),
        ("limit_avoidance = -1.0", "redundancy.limit_avoidance"),
        ("posture_gain = 2.0", "redundancy.posture_gain"),
        ("posture = { joint_1 = nan }", "redundancy.posture"),
        ("nullspace = 1", "nullspace"),
    ] {
        assert_bad(&format!("{GOOD}[redundancy]\n{section}\n"), key);
    }
}
