//! Bad robot descriptions are rejected with a `DescriptionError` (never a panic), each with
//! the variant and message that name the problem; good ones parse with the documented
//! defaults.

use astsmc_fmu::robots::{DescriptionError, MAX_JOINTS, from_dh_str, from_urdf_str};

const LINK: &str = r#"<inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="1"/>
  <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#;

fn joint(name: &str, kind: &str, parent: &str, child: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>
           <origin xyz="0 0 0.2" rpy="0 0 0"/><axis xyz="0 0 1"/>
           <limit lower="-1" upper="1" effort="10" velocity="1"/></joint>"#
    )
}

fn link(name: &str, inertial: &str) -> String {
    format!(r#"<link name="{name}">{inertial}</link>"#)
}

/// base → l1 → l2 (two revolute joints), with `extra` appended inside <robot>.
fn two_joint_urdf(inertial2: &str, extra: &str) -> String {
    format!(
        r#"<robot name="t">{}{}{}{}{}{extra}</robot>"#,
        link("base", ""),
        link("l1", LINK),
        link("l2", inertial2),
        joint("j1", "revolute", "base", "l1"),
        joint("j2", "revolute", "l1", "l2"),
    )
}

/// What is wrong with `text` (without the line, which [`err_at`] checks).
fn err(text: &str) -> DescriptionError {
    let e = from_urdf_str(text).expect_err("must be rejected");
    // Every error has a message.
    assert!(!e.to_string().is_empty());
    e.cause().clone()
}

#[test]
fn a_good_urdf_parses_with_its_limits() {
    let d = from_urdf_str(&two_joint_urdf(LINK, "")).unwrap();
    assert_eq!(d.dof(), 2);
    assert_eq!(d.joints[0].link.effort_limit, 10.0);
    assert_eq!(d.gravity.as_slice(), [0.0, 0.0, -9.81]);
    assert_eq!(d.joints[0].name, "j1");
}

#[test]
fn malformed_xml_is_a_syntax_error() {
    for text in [
        "",
        "<robot",
        "<robot name=\"x\"><link></robot>",
        "not xml at all",
        "<a/>",
    ] {
        assert!(
            matches!(err(text), DescriptionError::Syntax(_)),
            "{text:?}: {:?}",
            from_urdf_str(text)
        );
    }
    let bad_number = two_joint_urdf(LINK, "").replace("effort=\"10\"", "effort=\"ten\"");
    assert!(matches!(err(&bad_number), DescriptionError::Syntax(_)));
}

#[test]
fn zero_or_negative_mass_is_rejected() {
    for mass in ["0", "-1"] {
        let inertial = LINK.replace("value=\"1\"", &format!("value=\"{mass}\""));
        let e = err(&two_joint_urdf(&inertial, ""));
        assert!(
            matches!(&e, DescriptionError::NonPositiveMass { link, .. } if link == "l2"),
            "{e}"
        );
        assert!(e.to_string().contains("l2") && e.to_string().contains("mass"));
    }
    // A link without <inertial> on a moving joint leaves the body with no mass.
    let e = err(&two_joint_urdf("", ""));
    assert!(matches!(e, DescriptionError::NonPositiveMass { .. }), "{e}");
}

#[test]
fn inertia_not_positive_or_breaking_the_triangle_inequality_is_rejected() {
    let neg = LINK.replace("izz=\"0.01\"", "izz=\"-0.01\"");
    let e = err(&two_joint_urdf(&neg, ""));
    assert!(
        matches!(e, DescriptionError::InertiaNotPositive { .. }),
        "{e}"
    );
    // Indefinite through an off-diagonal term.
    let indef = LINK.replace("ixy=\"0\"", "ixy=\"0.02\"");
    let e = err(&two_joint_urdf(&indef, ""));
    assert!(
        matches!(e, DescriptionError::InertiaNotPositive { .. }),
        "{e}"
    );
    // 0.01 + 0.01 < 0.03.
    let tri = LINK.replace("izz=\"0.01\"", "izz=\"0.03\"");
    let e = err(&two_joint_urdf(&tri, ""));
    assert!(
        matches!(e, DescriptionError::TriangleInequality { .. }),
        "{e}"
    );
    assert!(e.to_string().contains("triangle"));
    // On the limit (a thin disc: 0.01 + 0.01 = 0.02) it is accepted.
    let disc = LINK.replace("izz=\"0.01\"", "izz=\"0.02\"");
    assert!(from_urdf_str(&two_joint_urdf(&disc, "")).is_ok());
    let nan = LINK.replace("iyy=\"0.01\"", "iyy=\"nan\"");
    let e = err(&two_joint_urdf(&nan, ""));
    assert!(matches!(e, DescriptionError::NonFinite { .. }), "{e}");
}

#[test]
fn a_closed_loop_or_a_link_with_two_parents_is_rejected() {
    // l2 → l1 closes base → l1 → l2 → l1: l1 has two parents.
    let e = err(&two_joint_urdf(LINK, &joint("j3", "revolute", "l2", "l1")));
    assert!(
        matches!(&e, DescriptionError::TwoParents { link } if link == "l1"),
        "{e}"
    );
    // A loop with no root at all.
    let ring = format!(
        r#"<robot name="r">{}{}{}{}</robot>"#,
        link("a", LINK),
        link("b", LINK),
        joint("ab", "revolute", "a", "b"),
        joint("ba", "revolute", "b", "a"),
    );
    assert!(matches!(err(&ring), DescriptionError::ClosedLoop));
    // A loop detached from the root.
    let detached = format!(
        r#"<robot name="r">{}{}{}{}{}{}</robot>"#,
        link("base", ""),
        link("l1", LINK),
        link("a", LINK),
        link("b", LINK),
        joint("j1", "revolute", "base", "l1") + &joint("ab", "revolute", "a", "b"),
        joint("ba", "revolute", "b", "a"),
    );
    assert!(matches!(err(&detached), DescriptionError::ClosedLoop));
}

#[test]
fn branches_several_roots_and_unknown_links_are_rejected() {
    let branch = two_joint_urdf(
        LINK,
        &(link("l3", LINK) + &joint("j3", "revolute", "l1", "l3")),
    );
    assert!(
        matches!(err(&branch), DescriptionError::NeedTip { at, leaves } if at == "l1" && leaves == ["l2", "l3"])
    );
    let two_roots = two_joint_urdf(LINK, &link("island", LINK));
    assert!(matches!(
        err(&two_roots),
        DescriptionError::SeveralRoots { .. }
    ));
    let unknown = two_joint_urdf(LINK, &joint("j3", "revolute", "l2", "nowhere"));
    assert!(matches!(
        err(&unknown),
        DescriptionError::UnknownLink { .. }
    ));
    let dup = two_joint_urdf(LINK, &link("l2", LINK));
    assert!(matches!(
        err(&dup),
        DescriptionError::Duplicate { what: "link", .. }
    ));
}

#[test]
fn floating_planar_and_spherical_joints_are_rejected() {
    for kind in ["floating", "planar", "spherical"] {
        let text = two_joint_urdf(LINK, "").replace(
            r#"name="j2" type="revolute""#,
            &format!(r#"name="j2" type="{kind}""#),
        );
        let e = err(&text);
        assert!(
            matches!(&e, DescriptionError::UnsupportedJoint { joint, kind: k } if joint == "j2" && k == kind),
            "{kind}: {e}"
        );
    }
    let zero_axis =
        two_joint_urdf(LINK, "").replacen(r#"<axis xyz="0 0 1"/>"#, r#"<axis xyz="0 0 0"/>"#, 1);
    assert!(matches!(err(&zero_axis), DescriptionError::ZeroAxis { .. }));
}

#[test]
fn more_joints_than_supported_are_rejected() {
    fn chain(n: usize) -> String {
        let mut s = String::from(r#"<robot name="long"><link name="l0"/>"#);
        for i in 1..=n {
            s += &link(&format!("l{i}"), LINK);
            s += &joint(
                &format!("j{i}"),
                "revolute",
                &format!("l{}", i - 1),
                &format!("l{i}"),
            );
        }
        s + "</robot>"
    }
    assert_eq!(from_urdf_str(&chain(MAX_JOINTS)).unwrap().dof(), MAX_JOINTS);
    let e = err(&chain(MAX_JOINTS + 1));
    assert!(
        matches!(e, DescriptionError::TooManyJoints { max, .. } if max == MAX_JOINTS),
        "{e}"
    );
    assert!(e.to_string().contains(&MAX_JOINTS.to_string()));
    let none = format!(r#"<robot name="x">{}</robot>"#, link("base", LINK));
    assert!(matches!(err(&none), DescriptionError::NoJoints));
}

#[test]
fn a_missing_effort_limit_means_no_limit() {
    let text = two_joint_urdf(LINK, "").replacen(" effort=\"10\"", "", 1);
    let d = from_urdf_str(&text).unwrap();
    assert_eq!(d.joints[0].link.effort_limit, f64::INFINITY);
    assert_eq!(d.joints[1].link.effort_limit, 10.0);
    let negative = two_joint_urdf(LINK, "").replacen("effort=\"10\"", "effort=\"-3\"", 1);
    assert!(matches!(
        err(&negative),
        DescriptionError::Negative {
            field: "effort",
            ..
        }
    ));
    // The DH format: no effort key, no limit.
    let d =
        from_dh_str("convention standard\njoint a revolute mass=1 inertia=1,0,0,1,0,1\n").unwrap();
    assert_eq!(d.joints[0].link.effort_limit, f64::INFINITY);
}

#[test]
fn fixed_links_merge_into_their_moving_body() {
    let fixed = link("tool", LINK)
        + r#"<joint name="flange" type="fixed"><parent link="l2"/><child link="tool"/>
             <origin xyz="0 0 0.1" rpy="0 0 0"/></joint>"#;
    let d = from_urdf_str(&two_joint_urdf(LINK, &fixed)).unwrap();
    assert_eq!(d.dof(), 2);
    assert!((d.joints[1].link.inertia.mass - 2.0).abs() < 1e-15);
    // The tool's centre of mass 0.1 above its origin, which is 0.1 above l2's: at 0.2.
    assert!((d.joints[1].link.inertia.h[2] - (0.1 + 0.2)).abs() < 1e-15);
}

#[test]
fn bad_dh_tables_are_rejected() {
    let ok = "convention modified\njoint a revolute a=0 alpha=pi/2 d=0.1 mass=1 com=0,0,0 inertia=1,0,0,1,0,1 effort=3\n";
    let d = from_dh_str(ok).unwrap();
    assert_eq!(d.dof(), 1);
    assert_eq!(d.joints[0].link.effort_limit, 3.0);
    type Is = fn(&DescriptionError) -> bool;
    let cases: &[(&str, Is)] = &[
        ("joint a revolute mass=1 inertia=1,0,0,1,0,1\n", |e| {
            matches!(e, DescriptionError::Syntax(_))
        }),
        ("convention sideways\n", |e| {
            matches!(e, DescriptionError::Syntax(_))
        }),
        ("convention standard\n", |e| {
            matches!(e, DescriptionError::NoJoints)
        }),
        (
            "convention standard\njoint a revolute mass=0 inertia=1,0,0,1,0,1\n",
            |e| matches!(e, DescriptionError::NonPositiveMass { .. }),
        ),
        (
            "convention standard\njoint a revolute inertia=1,0,0,1,0,1\n",
            |e| matches!(e, DescriptionError::NonPositiveMass { .. }),
        ),
        (
            "convention standard\njoint a revolute mass=1 inertia=1,0,0,1,0,3\n",
            |e| matches!(e, DescriptionError::TriangleInequality { .. }),
        ),
        (
            "convention standard\njoint a revolute mass=1 inertia=1,0,0,1,0,-1\n",
            |e| matches!(e, DescriptionError::InertiaNotPositive { .. }),
        ),
        ("convention standard\njoint a spherical mass=1\n", |e| {
            matches!(e, DescriptionError::UnsupportedJoint { .. })
        }),
        (
            "convention standard\njoint a revolute mass=1 color=red\n",
            |e| matches!(e, DescriptionError::Syntax(_)),
        ),
        (
            "convention standard\njoint a revolute mass=1 mass=2\n",
            |e| matches!(e, DescriptionError::Syntax(_)),
        ),
        ("convention standard\njoint a revolute mass=x\n", |e| {
            matches!(e, DescriptionError::Syntax(_))
        }),
        (
            "convention standard\njoint a revolute mass=1 com=1,2\n",
            |e| matches!(e, DescriptionError::Syntax(_)),
        ),
        (
            "convention standard\njoint a revolute mass=1 d=inf\n",
            |e| matches!(e, DescriptionError::NonFinite { .. }),
        ),
        (
            "convention standard\njoint a revolute mass=1 viscous=-1\n",
            |e| matches!(e, DescriptionError::Negative { .. }),
        ),
        (
            "convention standard\njoint a revolute mass=1\njoint a revolute mass=1\n",
            |e| matches!(e, DescriptionError::Duplicate { .. }),
        ),
        (
            "convention standard\ngravity 0 0\njoint a revolute mass=1\n",
            |e| matches!(e, DescriptionError::Syntax(_)),
        ),
        ("convention standard\njoint\n", |e| {
            matches!(e, DescriptionError::Syntax(_))
        }),
        ("convention standard\nlink a\n", |e| {
            matches!(e, DescriptionError::Syntax(_))
        }),
    ];
    for (text, is) in cases {
        let e = from_dh_str(text).expect_err(text);
        assert!(is(&e), "{text:?}: {e:?}");
        assert!(!e.to_string().is_empty());
    }
    let long: String =
        "convention standard\n".to_string() + &"joint a revolute mass=1\n".repeat(MAX_JOINTS + 1);
    assert!(matches!(
        from_dh_str(&long),
        Err(DescriptionError::TooManyJoints { .. })
    ));
}

#[test]
fn dh_numbers_accept_multiples_of_pi() {
    let d = from_dh_str(
        "convention standard\njoint a revolute mass=1 lower=-3*pi/4 upper=pi/2 theta=-pi alpha=2*pi\n",
    )
    .unwrap();
    let pi = std::f64::consts::PI;
    assert_eq!(d.joints[0].lower, -3.0 * pi / 4.0);
    assert_eq!(d.joints[0].upper, pi / 2.0);
}

#[test]
fn a_payload_adds_to_the_last_body_and_is_checked() {
    use astsmc_fmu::robots::Builtin;
    let d = Builtin::Panda.description().unwrap();
    let m7 = d.joints[6].link.inertia.mass;
    let i = [[1e-3, 0.0, 0.0], [0.0, 1e-3, 0.0], [0.0, 0.0, 1e-3]];
    let with = d.clone().with_payload(0.73, [0.0, 0.0, 0.17], i).unwrap();
    assert!((with.joints[6].link.inertia.mass - (m7 + 0.73)).abs() < 1e-15);
    assert_eq!(with.joints[..6], d.joints[..6]);
    let bad = d.clone().with_payload(-1.0, [0.0; 3], i);
    assert!(matches!(bad, Err(DescriptionError::NonPositiveMass { .. })));
    let arm = d.with_armature(&[0.1; 3]);
    assert!(matches!(
        arm,
        Err(DescriptionError::JointCount {
            expected: 7,
            found: 3
        })
    ));
}

/// Found by the `robot_description` fuzz target: the XML library under urdf-rs panics while
/// writing back an element whose namespace prefix was never declared. The text check before
/// urdf-rs now refuses it with its position (and the reader still turns such a panic into a
/// syntax error: an FMU whose resources hold such a file refuses to instantiate with a message).
#[test]
fn a_urdf_that_panics_the_xml_library_is_a_syntax_error() {
    let text = r#"<" xmlns=" ":=""/>"#;
    let e = from_urdf_str(text).expect_err(text);
    assert!(
        matches!(e.cause(), DescriptionError::Syntax(_)),
        "{text}: {e}"
    );
    assert_eq!(e.line(), Some(1), "{e}");
}
