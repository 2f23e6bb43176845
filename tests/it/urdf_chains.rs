//! URDFs as users bring them: trees with a `--tip` (and a `--base`), branches merged or
//! dropped, mimic joints, undeclared namespace prefixes, placeholder root inertias, and the
//! exact message (with its line) of each refusal.

use astsmc_fmu::robots::{
    Branches, DescriptionError, MAX_DESCRIPTION_BYTES, UrdfOptions, from_urdf_str,
    from_urdf_str_with,
};

const INERTIAL: &str = r#"<inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#;

fn link(name: &str) -> String {
    format!("  <link name=\"{name}\">{INERTIAL}</link>\n")
}

fn joint(name: &str, kind: &str, parent: &str, child: &str) -> String {
    format!(
        "  <joint name=\"{name}\" type=\"{kind}\"><parent link=\"{parent}\"/><child link=\"{child}\"/><origin xyz=\"0 0 0.2\" rpy=\"0 0 0\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"10\" velocity=\"1\"/></joint>\n"
    )
}

/// An arm (base → l1 → l2 → hand) with two fingers on the hand (f1 moving, f2 mimicking it)
/// and a fixed tool frame `tcp`; one element per line, line 1 is `<robot>`.
fn arm_with_hand() -> String {
    let mut s = String::from("<robot name=\"arm\">\n  <link name=\"base\"/>\n");
    for l in ["l1", "l2", "hand", "f1", "f2"] {
        s += &link(l);
    }
    s += "  <link name=\"tcp\"/>\n";
    s += &joint("j1", "revolute", "base", "l1");
    s += &joint("j2", "revolute", "l1", "l2");
    s += &joint("wrist", "fixed", "l2", "hand");
    s += &joint("fj1", "prismatic", "hand", "f1");
    s += &joint("fj2", "prismatic", "hand", "f2").replace(
        "</joint>",
        "<mimic joint=\"fj1\" multiplier=\"1\" offset=\"0\"/></joint>",
    );
    s += &joint("tcp_joint", "fixed", "hand", "tcp");
    s + "</robot>\n"
}

fn tip(name: &str) -> UrdfOptions {
    UrdfOptions {
        tip: Some(name.into()),
        ..Default::default()
    }
}

fn message(text: &str, options: &UrdfOptions) -> String {
    from_urdf_str_with(text, options)
        .expect_err("must be refused")
        .to_string()
}

#[test]
fn a_tree_without_a_tip_is_refused_with_its_leaves() {
    assert_eq!(
        message(&arm_with_hand(), &UrdfOptions::default()),
        "the links form a tree (link hand carries two moving branches): name the arm's last \
         link with --tip, one of: f1, f2, tcp"
    );
}

#[test]
fn the_tip_picks_the_chain_and_the_branches_become_payload() {
    let merged = from_urdf_str_with(&arm_with_hand(), &tip("tcp")).unwrap();
    assert_eq!(merged.dof(), 2);
    assert_eq!(merged.tool.name, "tcp");
    // hand, f1 and f2 (1 kg each) ride on l2's body, at their zero positions.
    assert_eq!(merged.joints[1].link.inertia.mass, 4.0);
    // The tool frame: wrist (0.2 m) then tcp_joint (0.2 m) above l2's frame.
    assert!((merged.tool.placement.trans.z - 0.4).abs() < 1e-15);

    let dropped = from_urdf_str_with(
        &arm_with_hand(),
        &UrdfOptions {
            branches: Branches::Drop,
            ..tip("tcp")
        },
    )
    .unwrap();
    // Only l2 and the hand (on the path to tcp) remain.
    assert_eq!(dropped.joints[1].link.inertia.mass, 2.0);
    assert_eq!(dropped.joints[0].link.inertia.mass, 1.0);
}

#[test]
fn a_finger_tip_puts_the_finger_on_the_chain() {
    let d = from_urdf_str_with(&arm_with_hand(), &tip("f1")).unwrap();
    assert_eq!(d.dof(), 3);
    assert_eq!(d.joints[2].name, "fj1");
    assert_eq!(d.tool.name, "f1");
    // A mimic joint on the chain is refused, at its line (fj2 is line 13).
    assert_eq!(
        message(&arm_with_hand(), &tip("f2")),
        "line 13: joint fj2 mimics joint fj1 and lies on the arm's chain: mimic joints are \
         supported off the chain only (they are locked there)"
    );
}

#[test]
fn the_base_cuts_off_what_is_above_it() {
    let d = from_urdf_str_with(
        &arm_with_hand(),
        &UrdfOptions {
            base: Some("l1".into()),
            ..tip("tcp")
        },
    )
    .unwrap();
    assert_eq!(d.dof(), 1);
    assert_eq!(d.joints[0].name, "j2");
    assert_eq!(
        message(
            &arm_with_hand(),
            &UrdfOptions {
                base: Some("l2".into()),
                ..tip("l1")
            }
        ),
        "--tip l1: link l1 is not below the base link l2"
    );
    assert_eq!(
        message(&arm_with_hand(), &tip("gripper")),
        "--tip gripper: the description has no link gripper"
    );
    assert_eq!(
        message(
            &arm_with_hand(),
            &UrdfOptions {
                base: Some("world".into()),
                ..Default::default()
            }
        ),
        "--base world: the description has no link world"
    );
}

#[test]
fn undeclared_namespace_prefixes_are_ignored() {
    let plain = arm_with_hand();
    let prefixed = plain
        .replace(
            "<robot name=\"arm\">",
            "<robot name=\"arm\" xmlns:drake=\"http://drake.mit.edu\">",
        )
        .replace("<link name=\"l1\">", "<link name=\"l1\" xacro:foo=\"bar\">")
        .replace(
            "<joint name=\"j2\"",
            "<joint drake:accel=\"1\" other:x=\"2\" name=\"j2\"",
        );
    let a = from_urdf_str_with(&plain, &tip("tcp")).unwrap();
    let b = from_urdf_str_with(&prefixed, &tip("tcp")).unwrap();
    assert_eq!(a.joints, b.joints);
    // An undeclared element prefix too (xacro:property inside <robot>).
    let element = plain.replace(
        "  <link name=\"base\"/>",
        "  <xacro:property name=\"x\" value=\"1\"/><link name=\"base\"/>",
    );
    assert_eq!(
        from_urdf_str_with(&element, &tip("tcp")).unwrap().joints,
        a.joints
    );
}

#[test]
fn the_root_inertia_is_not_checked() {
    // A placeholder inertia on the root (rounding of zero): carries no dynamics.
    let text = arm_with_hand().replace(
        "<link name=\"base\"/>",
        "<link name=\"base\"><inertial><mass value=\"1e-9\"/><inertia ixx=\"-2.2e-22\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"3e-6\"/></inertial></link>",
    );
    assert_eq!(from_urdf_str_with(&text, &tip("tcp")).unwrap().dof(), 2);
}

#[test]
fn the_inertia_checks_are_relative_to_the_largest_moment() {
    // A thin disk I_z = I_x + I_y, printed to six digits: broken by 2 parts in 10⁶ of I_z,
    // within the tolerance (1e-6 of the largest moment is 2e-6 kg·m² here... 1e-6·2.00001).
    let disk = |izz: &str| {
        arm_with_hand().replacen(
            "izz=\"0.01\"",
            &format!("izz=\"{izz}\""),
            2, // l1 and l2
        )
    };
    assert!(from_urdf_str_with(&disk("0.020000001"), &tip("tcp")).is_ok());
    // Broken by 1e-4 relative: refused.
    let e = from_urdf_str_with(&disk("0.020002"), &tip("tcp")).unwrap_err();
    assert!(
        matches!(e.cause(), DescriptionError::TriangleInequality { link, .. } if link == "l1"),
        "{e}"
    );
    assert_eq!(e.line(), Some(3));
}

fn serial(n: usize) -> String {
    let mut s = String::from("<robot name=\"s\">\n  <link name=\"l0\"/>\n");
    for i in 1..=n {
        s += &link(&format!("l{i}"));
        s += &joint(
            &format!("j{i}"),
            "revolute",
            &format!("l{}", i - 1),
            &format!("l{i}"),
        );
    }
    s + "</robot>\n"
}

#[test]
fn the_messages_name_the_file_line_and_the_right_element() {
    let d = UrdfOptions::default();
    // A moving link without <inertial>: the link is named, not its joint.
    let massless = serial(2).replacen(
        &format!("<link name=\"l2\">{INERTIAL}</link>"),
        "<link name=\"l2\"/>",
        1,
    );
    assert_eq!(
        message(&massless, &d),
        "line 5: link l2: mass 0 kg is not positive (a moving body needs an <inertial> with mass > 0)"
    );
    // A word where a number goes: the element and the attribute, at their line.
    let heavy = serial(2).replacen("<mass value=\"1\"/>", "<mass value=\"heavy\"/>", 1);
    assert_eq!(
        message(&heavy, &d),
        "line 3: malformed description: link l1: <mass value=\"heavy\">: \"heavy\" is not a number"
    );
    let short = serial(2).replacen("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 1\"/>", 1);
    assert_eq!(
        message(&short, &d),
        "line 4: malformed description: joint j1: <axis xyz=\"0 1\">: expected 3 numbers"
    );
    // A joint type URDF does not have, and one it has but a chain cannot move.
    let ball = serial(2).replacen("type=\"revolute\"", "type=\"ball\"", 1);
    assert_eq!(
        message(&ball, &d),
        "line 4: malformed description: joint j1: type \"ball\" is not a URDF joint type \
         (revolute, continuous, prismatic, fixed, floating, planar, spherical)"
    );
    let planar = serial(2).replacen("type=\"revolute\"", "type=\"planar\"", 1);
    assert_eq!(
        message(&planar, &d),
        "line 4: joint j1: type planar is not supported on the arm's chain (revolute, \
         continuous, prismatic and fixed are; off the chain every joint is locked)"
    );
}

#[test]
fn empty_truncated_and_non_xml_texts_have_their_own_messages() {
    let d = UrdfOptions::default();
    assert_eq!(message("", &d), "malformed description: the file is empty");
    assert_eq!(
        message("  \n\t\n", &d),
        "malformed description: the file is empty"
    );
    let text = serial(2);
    let cut = &text[..text.find("<joint name=\"j2\"").unwrap() + 30];
    assert_eq!(
        message(cut, &d),
        "malformed description: the file ends at line 6 inside <robot> (opened at line 1): is it \
         truncated?"
    );
    assert_eq!(
        message("\nname PUMA 560\njoint j1 revolute", &d),
        "line 2: malformed description: this is not XML: the text begins with \"name PUMA 560\\njoint j1 r\", not with <"
    );
    assert_eq!(
        message("<?xml version=\"1.0\"?>\n<sdf version=\"1.6\"/>", &d),
        "line 2: malformed description: the root element is <sdf>; a URDF's is <robot>"
    );
}

#[test]
fn one_joint_count_limit_and_a_size_limit() {
    assert_eq!(from_urdf_str(&serial(8)).unwrap().dof(), 8);
    for n in [9, 17] {
        assert_eq!(
            from_urdf_str(&serial(n)).unwrap_err().to_string(),
            format!("{n} moving joints: at most 8 are supported")
        );
    }
    let huge = format!(
        "<robot name=\"x\">{}</robot>",
        " ".repeat(MAX_DESCRIPTION_BYTES)
    );
    assert_eq!(
        from_urdf_str(&huge).unwrap_err().to_string(),
        format!(
            "the description is {} bytes long; at most 4194304 are read",
            huge.len()
        )
    );
}

#[test]
fn reversed_limits_are_refused_and_absent_ones_are_none() {
    let reversed = serial(2).replacen("lower=\"-1\" upper=\"1\"", "lower=\"1\" upper=\"-1\"", 1);
    assert_eq!(
        message(&reversed, &UrdfOptions::default()),
        "line 4: joint j1: lower limit 1 is not below upper limit -1"
    );
    let absent = serial(2).replacen("lower=\"-1\" upper=\"1\" ", "", 1);
    let d = from_urdf_str(&absent).unwrap();
    assert_eq!(
        (d.joints[0].lower, d.joints[0].upper),
        (f64::NEG_INFINITY, f64::INFINITY)
    );
}
