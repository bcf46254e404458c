//! What real descriptions carry besides kinematics: traces of xacro, non-kinematic elements,
//! deep or large documents. Each is read as the URDF spec says, skipped with a warning, or
//! refused with one clear line; nothing panics or overflows the stack.

use ikd_model::{load_chain_from_str, ChainSpec, ModelError, Urdf, MAX_URDF_BYTES};

const XACRO_NS: &str = r#"xmlns:xacro="http://www.ros.org/wiki/xacro""#;

/// A two-joint arm; `robot_attrs` go on `<robot>`, `extra` among its children, `in_joint`
/// inside joint_2, `in_link` inside link_1.
fn arm(robot_attrs: &str, extra: &str, in_joint: &str, in_link: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<robot name="arm" {robot_attrs}>
  <link name="base_link"/>
  <link name="link_1">{in_link}</link>
  <link name="tool0"/>
  <joint name="joint_1" type="revolute">
    <parent link="base_link"/><child link="link_1"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="2"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/><child link="tool0"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="2"/>{in_joint}
  </joint>
{extra}
</robot>"#
    )
}

fn load(text: &str) -> Result<Urdf, ModelError> {
    Urdf::parse(text)
}

fn two_joints(urdf: &Urdf) {
    let chain = urdf.chain(&ChainSpec::default()).expect("the arm loads");
    assert_eq!(chain.dof(), 2);
}

#[test]
fn xacro_output_with_its_namespace_and_commented_calls_loads_without_warnings() {
    let text = arm(
        XACRO_NS,
        r#"<!-- <xacro:include filename="$(find arm)/sensors.xacro"/> -->
  <!--xacro:unless value="${is_right}"> <joint name="x"/> </xacro:unless-->"#,
        "",
        "",
    );
    let urdf = load(&text).unwrap();
    two_joints(&urdf);
    assert!(urdf.warnings().is_empty(), "{:?}", urdf.warnings());
}

#[test]
fn a_stray_macro_call_outside_the_kinematics_is_skipped_with_a_warning() {
    // An unexpanded sensor-macro call left in an expanded file, and one inside a link.
    let text = arm(
        XACRO_NS,
        r#"  <xacro:head_camera name="hokuyo" parent="link_1"/>"#,
        "",
        r#"<xacro:inertial_cuboid mass="1"/>"#,
    );
    let urdf = load(&text).unwrap();
    two_joints(&urdf);
    let warnings = urdf.warnings().join("\n");
    assert_eq!(urdf.warnings().len(), 2, "{warnings}");
    assert!(
        warnings.contains("<xacro:head_camera>") && warnings.contains("line 16"),
        "{warnings}"
    );
    assert!(
        warnings.contains("<xacro:inertial_cuboid>") && warnings.contains("line 4"),
        "{warnings}"
    );
    // The chain carries them for the CLI and the service to print.
    let chain = urdf.chain(&ChainSpec::default()).unwrap();
    assert_eq!(chain.warnings(), urdf.warnings());
}

#[test]
fn many_stray_elements_are_counted_not_listed() {
    let calls = r#"<xacro:sensor parent="link_1"/>"#.repeat(500);
    let urdf = load(&arm(XACRO_NS, &calls, "", "")).unwrap();
    two_joints(&urdf);
    assert!(urdf.warnings().len() <= 21, "{}", urdf.warnings().len());
    assert!(urdf.warnings().last().unwrap().contains("480 more"));
}

fn xacro_refusal(text: &str) -> String {
    match load_chain_from_str(text, &ChainSpec::default()) {
        Err(e @ ModelError::Xacro { .. }) => e.to_string(),
        other => panic!("expected a xacro refusal, got {other:?}"),
    }
}

#[test]
fn kinematics_inside_xacro_elements_are_refused_with_the_line() {
    let macro_joint = r#"  <xacro:macro name="wrist" params="parent">
    <joint name="joint_3" type="revolute"><parent link="${parent}"/><child link="w"/></joint>
  </xacro:macro>"#;
    let m = xacro_refusal(&arm(XACRO_NS, macro_joint, "", ""));
    assert!(
        m.contains("line 17") && m.contains("<joint> inside <xacro:macro>"),
        "{m}"
    );
    assert!(m.contains("expand it with xacro first"), "{m}");

    let conditional_link = r#"  <xacro:if value="${gripper}"><link name="finger"/></xacro:if>"#;
    let m = xacro_refusal(&arm(XACRO_NS, conditional_link, "", ""));
    assert!(m.contains("<link> inside <xacro:if>"), "{m}");
}

#[test]
fn substitutions_in_what_ikd_reads_are_refused() {
    for (what, text) in [
        (
            "origin",
            arm(XACRO_NS, "", "", "").replace(r#"xyz="0 0 0.4""#, r#"xyz="0 0 ${upper_arm}""#),
        ),
        (
            "limit",
            arm(XACRO_NS, "", "", "").replace(r#"upper="2""#, r#"upper="${pi/2}""#),
        ),
        (
            "joint",
            arm(XACRO_NS, "", "", "")
                .replace(r#"name="joint_2""#, r#"name="$(arg prefix)joint_2""#),
        ),
        (
            "parent",
            arm(XACRO_NS, "", "", "").replace(
                r#"<parent link="link_1"/>"#,
                r#"<parent link="${parent}"/>"#,
            ),
        ),
    ] {
        let m = xacro_refusal(&text);
        assert!(m.contains(what) && m.contains("line "), "{what}: {m}");
    }
    // A substitution where kinematics does not look (a mesh path) does not matter.
    let mesh =
        r#"<visual><geometry><mesh filename="$(find arm)/meshes/l1.stl"/></geometry></visual>"#;
    two_joints(&load(&arm(XACRO_NS, "", "", mesh)).unwrap());
}

#[test]
fn a_xacro_element_inside_a_joint_is_refused() {
    let m = xacro_refusal(&arm(
        XACRO_NS,
        "",
        r#"<xacro:insert_block name="origin"/>"#,
        "",
    ));
    assert!(
        m.contains("<xacro:insert_block> inside joint 'joint_2'"),
        "{m}"
    );
}

#[test]
fn a_file_of_includes_and_calls_is_refused_as_xacro() {
    let text = format!(
        r#"<robot name="r" {XACRO_NS}>
  <xacro:include filename="$(find r)/arm.xacro"/>
  <xacro:arm prefix="left_"/>
</robot>"#
    );
    let m = xacro_refusal(&text);
    assert!(m.contains("no <link> outside xacro elements"), "{m}");
    // Undeclared, the prefix is still xacro's.
    let undeclared = arm("", r#"<xacro:property name="l" value="1"/>"#, "", "");
    let m = xacro_refusal(&undeclared);
    assert!(m.contains("xacro"), "{m}");
}

#[test]
fn a_robot_without_links_is_refused_without_naming_xacro() {
    // xacro's output for a file whose macros were never called: the namespace, no links.
    let text = format!(r#"<robot {XACRO_NS}><!-- Author: someone --></robot>"#);
    let e = load(&text).unwrap_err();
    assert!(matches!(e, ModelError::NoLinks), "{e:?}");
    assert!(!e.to_string().contains("xacro"), "{e}");
}

#[test]
fn non_kinematic_elements_are_ignored() {
    let extra = r#"
  <transmission name="t1"><type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_1"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
  </transmission>
  <gazebo reference="link_1"><material>Gazebo/Orange</material></gazebo>
  <gazebo><plugin name="ros_control" filename="libgazebo_ros_control.so"/></gazebo>
  <ros2_control name="arm" type="system">
    <hardware><plugin>mock_components/GenericSystem</plugin></hardware>
    <joint name="joint_1"><command_interface name="position"/></joint>
  </ros2_control>
  <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>"#;
    let in_joint = r#"<dynamics damping="0.1" friction="0"/><calibration rising="0.0"/>
    <safety_controller k_velocity="10" soft_lower_limit="-1.9" soft_upper_limit="1.9"/>"#;
    let in_link = r#"<visual><geometry><mesh filename="package://arm/meshes/l1.dae" scale="1 1 1"/></geometry></visual>
    <collision><geometry><mesh/></geometry></collision>
    <inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>"#;
    let urdf = load(&arm("", extra, in_joint, in_link)).unwrap();
    two_joints(&urdf);
    assert!(urdf.warnings().is_empty());
}

#[test]
fn duplicate_names_are_refused() {
    let text = arm("", r#"<link name="tool0"/>"#, "", "");
    let e = load(&text).unwrap_err();
    assert!(
        matches!(&e, ModelError::Duplicate { element: "link", name } if name == "tool0"),
        "{e:?}"
    );
}

#[test]
fn deep_nesting_is_refused_or_read_without_overflowing_the_stack() {
    for depth in [30_000, 100_000] {
        let nested = format!("{}{}", "<a>".repeat(depth), "</a>".repeat(depth));
        for text in [
            arm("", &nested, "", ""),
            arm("", "", &nested, ""),
            arm("", "", "", &nested),
        ] {
            // Reading must return (either way) instead of aborting the process.
            if let Ok(urdf) = load(&text) {
                two_joints(&urdf);
            }
        }
    }
}

#[test]
fn text_beyond_the_size_cap_is_refused() {
    let padding = " ".repeat(MAX_URDF_BYTES as usize + 1);
    let e = load(&arm("", &padding, "", "")).unwrap_err();
    assert!(matches!(e, ModelError::TooLarge { .. }), "{e:?}");
}

#[test]
fn a_device_is_not_read() {
    let e = Urdf::read(std::path::Path::new("/dev/zero")).unwrap_err();
    assert!(matches!(e, ModelError::NotAFile(_)), "{e:?}");
}

#[test]
fn roots_and_leaves_list_every_chain_end() {
    let text = arm(
        "",
        r#"<link name="camera"/><joint name="cam" type="fixed"><parent link="link_1"/><child link="camera"/></joint>"#,
        "",
        "",
    );
    let urdf = load(&text).unwrap();
    assert_eq!(urdf.roots(), ["base_link"]);
    assert_eq!(urdf.leaves_below("base_link").unwrap(), ["tool0", "camera"]);
    assert_eq!(urdf.leaves_below("tool0").unwrap(), ["tool0"]);
    assert!(matches!(
        urdf.leaves_below("nowhere"),
        Err(ModelError::UnknownLink(_))
    ));
}
