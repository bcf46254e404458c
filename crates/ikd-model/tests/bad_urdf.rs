//! Every broken URDF or chain request gives its own `ModelError` variant, with a message that
//! names the element at fault, and nothing panics.

use ikd_model::{load_chain, load_chain_from_str, ChainSpec, ModelError};
use std::path::{Path, PathBuf};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn fixture(name: &str) -> PathBuf {
    workspace().join("tests/urdf").join(name)
}

fn spec(base: Option<&str>, tip: Option<&str>) -> ChainSpec {
    ChainSpec {
        base: base.map(str::to_string),
        tip: tip.map(str::to_string),
    }
}

/// Loads and expects an error; returns it with its message.
fn fail(path: &Path, spec: &ChainSpec) -> (ModelError, String) {
    match load_chain(path, spec) {
        Ok(chain) => panic!(
            "{} {spec:?} loaded ({} dof) but should fail",
            path.display(),
            chain.dof()
        ),
        Err(e) => {
            let message = e.to_string();
            (e, message)
        }
    }
}

fn fail_str(text: &str, spec: &ChainSpec) -> (ModelError, String) {
    match load_chain_from_str(text, spec) {
        Ok(chain) => panic!("URDF text loaded ({} dof) but should fail", chain.dof()),
        Err(e) => {
            let message = e.to_string();
            (e, message)
        }
    }
}

fn assert_names(message: &str, names: &[&str]) {
    for name in names {
        assert!(
            message.contains(name),
            "error message {message:?} does not name {name:?}"
        );
    }
}

#[test]
fn floating_joint_on_the_chain() {
    let (e, m) = fail(&fixture("bad_floating.urdf"), &ChainSpec::default());
    assert!(
        matches!(&e, ModelError::UnsupportedJoint { joint, kind: "floating" } if joint == "joint_2"),
        "{e:?}"
    );
    assert_names(&m, &["joint_2", "floating"]);
}

#[test]
fn planar_joint_on_the_chain() {
    let (e, m) = fail(&fixture("bad_planar.urdf"), &ChainSpec::default());
    assert!(
        matches!(&e, ModelError::UnsupportedJoint { joint, kind: "planar" } if joint == "joint_2"),
        "{e:?}"
    );
    assert_names(&m, &["joint_2", "planar"]);
}

#[test]
fn joint_names_a_missing_link() {
    let (e, m) = fail(&fixture("bad_missing_link.urdf"), &ChainSpec::default());
    assert!(
        matches!(&e, ModelError::DanglingJoint { joint, link } if joint == "joint_2" && link == "link_2b"),
        "{e:?}"
    );
    assert_names(&m, &["joint_2", "link_2b"]);
}

#[test]
fn cycle() {
    let (e, m) = fail(&fixture("bad_cycle.urdf"), &ChainSpec::default());
    let ModelError::Cycle(link) = &e else {
        panic!("expected Cycle, got {e:?}");
    };
    assert!(
        ["base_link", "link_1", "link_2"].contains(&link.as_str()),
        "Cycle names {link}, which is not on the cycle"
    );
    assert_names(&m, &[link]);
}

#[test]
fn xacro_file() {
    let path = fixture("bad_xacro.urdf.xacro");
    let (e, m) = fail(&path, &ChainSpec::default());
    assert!(matches!(&e, ModelError::Xacro { .. }), "{e:?}");
    assert_names(
        &m,
        &[
            "bad_xacro.urdf.xacro",
            "xacro",
            "expand it with xacro first",
        ],
    );
    // The same text passed as a string is recognised too (by its xacro namespace / tags).
    let text = std::fs::read_to_string(&path).unwrap();
    let (e, _) = fail_str(&text, &ChainSpec::default());
    assert!(matches!(&e, ModelError::Xacro { .. }), "{e:?}");
}

#[test]
fn nan_in_a_joint_origin() {
    let (e, m) = fail(&fixture("bad_nan.urdf"), &ChainSpec::default());
    assert!(
        matches!(&e, ModelError::NonFinite { element, field: "origin xyz" } if element.contains("joint_2")),
        "{e:?}"
    );
    assert_names(&m, &["joint_2", "origin xyz"]);
}

#[test]
fn zero_axis() {
    let (e, m) = fail(&fixture("bad_zero_axis.urdf"), &ChainSpec::default());
    assert!(
        matches!(&e, ModelError::ZeroAxis(joint) if joint == "joint_2"),
        "{e:?}"
    );
    assert_names(&m, &["joint_2"]);
}

#[test]
fn malformed_xml() {
    let (e, m) = fail(&fixture("bad_malformed.urdf"), &ChainSpec::default());
    assert!(matches!(&e, ModelError::Malformed(_)), "{e:?}");
    // The XML parser names the element left open, the end tag that does not match it, and
    // where (line 22, column 3).
    assert_names(
        &m,
        &[
            "malformed URDF",
            "bad_malformed.urdf",
            "'joint'",
            "'link'",
            "22:3",
        ],
    );
}

#[test]
fn link_with_two_parents() {
    let (e, m) = fail(&fixture("bad_two_parents.urdf"), &ChainSpec::default());
    assert!(
        matches!(&e, ModelError::MultipleParents(link) if link == "link_2"),
        "{e:?}"
    );
    assert_names(&m, &["link_2"]);
}

#[test]
fn unknown_base_or_tip() {
    let tree = fixture("tree_branches.urdf");
    let (e, m) = fail(&tree, &spec(Some("no_such_base"), Some("l_tool")));
    assert!(
        matches!(&e, ModelError::UnknownLink(l) if l == "no_such_base"),
        "{e:?}"
    );
    assert_names(&m, &["no_such_base"]);
    let (e, m) = fail(&tree, &spec(Some("base_link"), Some("no_such_tip")));
    assert!(
        matches!(&e, ModelError::UnknownLink(l) if l == "no_such_tip"),
        "{e:?}"
    );
    assert_names(&m, &["no_such_tip"]);
    // A joint name is not a link name.
    let (e, _) = fail(&tree, &spec(Some("base_link"), Some("l_tool_joint")));
    assert!(matches!(&e, ModelError::UnknownLink(_)), "{e:?}");
}

#[test]
fn tip_not_below_base() {
    let tree = fixture("tree_branches.urdf");
    // Different branches.
    let (e, m) = fail(&tree, &spec(Some("l_shoulder_link"), Some("r_tool")));
    assert!(
        matches!(&e, ModelError::NotAChain { base, tip } if base == "l_shoulder_link" && tip == "r_tool"),
        "{e:?}"
    );
    assert_names(&m, &["l_shoulder_link", "r_tool"]);
    // Base and tip swapped (tip above base).
    let (e, m) = fail(&tree, &spec(Some("l_tool"), Some("base_link")));
    assert!(
        matches!(&e, ModelError::NotAChain { base, tip } if base == "l_tool" && tip == "base_link"),
        "{e:?}"
    );
    assert_names(&m, &["l_tool", "base_link"]);
}

const TWO_ROOTS: &str = r#"<robot name="two_roots">
  <link name="left_base"/><link name="left_tip"/>
  <link name="right_base"/><link name="right_tip"/>
  <joint name="left_joint" type="revolute">
    <parent link="left_base"/><child link="left_tip"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="right_joint" type="revolute">
    <parent link="right_base"/><child link="right_tip"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>"#;

#[test]
fn two_roots_and_no_base() {
    let (e, m) = fail_str(TWO_ROOTS, &ChainSpec::default());
    assert!(
        matches!(&e, ModelError::AmbiguousRoot(2, roots) if roots.contains("left_base") && roots.contains("right_base")),
        "{e:?}"
    );
    assert_names(&m, &["left_base", "right_base"]);
    // Naming the base resolves it.
    let chain = load_chain_from_str(TWO_ROOTS, &spec(Some("right_base"), None)).unwrap();
    assert_eq!(chain.tip(), "right_tip");
}

#[test]
fn several_leaves_and_no_tip() {
    let (e, m) = fail(&fixture("tree_branches.urdf"), &ChainSpec::default());
    let ModelError::AmbiguousTip { base, leaves } = &e else {
        panic!("expected AmbiguousTip, got {e:?}");
    };
    assert_eq!(base, "base_link");
    for leaf in [
        "l_tool",
        "r_tool",
        "head_camera_link",
        "l_finger_a_link",
        "l_finger_b_link",
    ] {
        assert!(leaves.contains(leaf), "leaves {leaves:?} lack {leaf}");
    }
    assert_names(&m, &["base_link", "l_tool", "r_tool"]);
    // Also with a base below the root.
    let (e, _) = fail(
        &fixture("tree_branches.urdf"),
        &spec(Some("torso_link"), None),
    );
    assert!(
        matches!(&e, ModelError::AmbiguousTip { base, .. } if base == "torso_link"),
        "{e:?}"
    );
}

#[test]
fn mimic_of_a_joint_that_cannot_drive_it() {
    let text = std::fs::read_to_string(fixture("mimic_gripper.urdf")).unwrap();
    let to_right = spec(Some("base_link"), Some("right_inner_finger"));
    let tag = r#"<mimic joint="left_knuckle_joint"/>"#;
    assert!(text.contains(tag));
    // A primary that is not in the URDF at all.
    let (e, m) = fail_str(
        &text.replacen(tag, r#"<mimic joint="knuckle_joint"/>"#, 1),
        &to_right,
    );
    assert!(
        matches!(&e, ModelError::BadMimic { joint, primary, .. }
            if joint == "right_knuckle_joint" && primary == "knuckle_joint"),
        "{e:?}"
    );
    assert_names(
        &m,
        &["right_knuckle_joint", "knuckle_joint", "not in the URDF"],
    );
    // A fixed joint moves nothing.
    let (e, m) = fail_str(
        &text.replacen(tag, r#"<mimic joint="gripper_mount_joint"/>"#, 1),
        &to_right,
    );
    assert!(matches!(&e, ModelError::BadMimic { .. }), "{e:?}");
    assert_names(&m, &["gripper_mount_joint", "fixed"]);
}

/// j1 → j2 → j3 in chain order; `mimic2`/`mimic3` are the primaries of j2/j3 (if any).
fn three_joints(mimic2: Option<&str>, mimic3: Option<&str>) -> String {
    let tag = |m: Option<&str>| {
        m.map(|p| format!(r#"<mimic joint="{p}"/>"#))
            .unwrap_or_default()
    };
    format!(
        r#"<robot name="mm">
  <link name="a"/><link name="b"/><link name="c"/><link name="d"/>
  <joint name="j1" type="revolute">
    <parent link="a"/><child link="b"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="b"/><child link="c"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
    {}
  </joint>
  <joint name="j3" type="revolute">
    <parent link="c"/><child link="d"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
    {}
  </joint>
</robot>"#,
        tag(mimic2),
        tag(mimic3)
    )
}

#[test]
fn mimic_of_a_mimic() {
    // The mimic of a mimic comes after its primary (j3 → j2 → j1) ...
    let (e, m) = fail_str(&three_joints(Some("j1"), Some("j2")), &ChainSpec::default());
    assert!(
        matches!(&e, ModelError::MimicOfMimic { joint, primary } if joint == "j3" && primary == "j2"),
        "{e:?}"
    );
    assert_names(&m, &["j3", "j2"]);
    // ... or before it (j2 → j3 → j1).
    let (e, m) = fail_str(&three_joints(Some("j3"), Some("j1")), &ChainSpec::default());
    assert!(
        matches!(&e, ModelError::MimicOfMimic { joint, primary } if joint == "j2" && primary == "j3"),
        "{e:?}"
    );
    assert_names(&m, &["j2", "j3"]);
    // Two mimics of the same primary are fine.
    let chain =
        load_chain_from_str(&three_joints(Some("j1"), Some("j1")), &ChainSpec::default()).unwrap();
    assert_eq!(chain.dof(), 1);
}

fn one_joint(kind: &str, limit: &str) -> String {
    format!(
        r#"<robot name="one">
  <link name="a"/><link name="b"/>
  <joint name="the_joint" type="{kind}">
    <parent link="a"/><child link="b"/>
    <origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/>
    {limit}
  </joint>
</robot>"#
    )
}

#[test]
fn empty_position_range() {
    for (kind, lower, upper) in [
        ("revolute", 1.0, 1.0),
        ("revolute", 2.0, -2.0),
        ("prismatic", 0.5, 0.1),
    ] {
        let text = one_joint(
            kind,
            &format!(r#"<limit lower="{lower}" upper="{upper}" effort="1" velocity="1"/>"#),
        );
        let (e, m) = fail_str(&text, &ChainSpec::default());
        assert!(
            matches!(&e, ModelError::EmptyRange { joint, lower: l, upper: u }
                if joint == "the_joint" && *l == lower && *u == upper),
            "{kind} {lower}..{upper}: {e:?}"
        );
        assert_names(&m, &["the_joint"]);
    }
    // A continuous joint ignores position limits.
    let text = one_joint(
        "continuous",
        r#"<limit lower="1" upper="1" effort="1" velocity="1"/>"#,
    );
    assert!(load_chain_from_str(&text, &ChainSpec::default()).is_ok());
}

#[test]
fn no_moving_joint() {
    let text = one_joint("fixed", "");
    let (e, m) = fail_str(&text, &ChainSpec::default());
    assert!(
        matches!(&e, ModelError::NoMovingJoint { base, tip } if base == "a" && tip == "b"),
        "{e:?}"
    );
    assert_names(&m, &["'a'", "'b'"]);
}

#[test]
fn missing_file() {
    let path = fixture("does_not_exist.urdf");
    let (e, m) = fail(&path, &ChainSpec::default());
    assert!(
        matches!(&e, ModelError::Io { path: p, .. } if p == &path),
        "{e:?}"
    );
    assert_names(&m, &["does_not_exist.urdf"]);
}

/// Names between `<link name="` and `"` (good enough for the fixtures).
fn link_names(text: &str) -> Vec<String> {
    text.split("<link name=\"")
        .skip(1)
        .filter_map(|rest| rest.split('"').next())
        .map(str::to_string)
        .collect()
}

/// No file and no (base, tip) request panics: every combination returns Ok or Err.
#[test]
fn nothing_panics() {
    let mut files: Vec<PathBuf> = std::fs::read_dir(workspace().join("tests/urdf"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    for dir in std::fs::read_dir(workspace().join("robots")).unwrap() {
        let dir = dir.unwrap().path();
        if dir.is_dir() {
            files.extend(std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()));
        }
    }
    files.sort();
    for file in files {
        let text = std::fs::read_to_string(&file).unwrap();
        let mut names: Vec<Option<String>> = link_names(&text).into_iter().map(Some).collect();
        names.push(None);
        names.push(Some(String::new()));
        for base in &names {
            for tip in &names {
                let request = ChainSpec {
                    base: base.clone(),
                    tip: tip.clone(),
                };
                let outcome = std::panic::catch_unwind(|| {
                    let _ = load_chain(&file, &request);
                    let _ = load_chain_from_str(&text, &request);
                });
                assert!(outcome.is_ok(), "{} {request:?} panicked", file.display());
            }
        }
    }
}

#[test]
fn revolute_or_prismatic_without_limit() {
    for kind in ["revolute", "prismatic"] {
        let (e, m) = fail_str(&one_joint(kind, ""), &ChainSpec::default());
        assert!(
            matches!(&e, ModelError::MissingLimit(j) if j == "the_joint"),
            "{kind}: {e:?}"
        );
        assert_names(&m, &["the_joint", "<limit>"]);
    }
    // A continuous joint needs none.
    assert!(load_chain_from_str(&one_joint("continuous", ""), &ChainSpec::default()).is_ok());
}
