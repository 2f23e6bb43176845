//! URDF (parsed by the `urdf-rs` crate) to a checked serial chain, and back.
//!
//! Fixed joints are merged: a link fixed to a moving body adds its inertia to that body, and
//! links fixed to the root carry no dynamics. What URDF cannot say takes a default: gravity
//! [`super::DEFAULT_GRAVITY`], no armature (set it with
//! [`super::RobotDescription::with_armature`]), and a missing or zero `effort` means no
//! limit (`f64::INFINITY`). `<dynamics damping friction>` are the viscous and Coulomb
//! coefficients.

use std::collections::HashMap;
use std::fmt::Write as _;

use nalgebra::{Matrix3, Vector3};
use urdf_rs::JointType;

use super::{
    DescriptionError, JointDescription, RobotDescription, ToolFrame, check_finite,
    check_joint_count, check_nonnegative, checked_inertia, joint,
};
use crate::dynamics::rigid_body::{Inertia, JointKind, Se3};

fn pose(element: &str, p: &urdf_rs::Pose) -> Result<Se3, DescriptionError> {
    check_finite(element, "origin", &p.xyz.0)?;
    check_finite(element, "origin", &p.rpy.0)?;
    Ok(Se3::from_xyz_rpy(p.xyz.0, p.rpy.0))
}

/// A link's inertia in the link frame; `None` for a link without mass and inertia (a frame).
fn link_inertia(l: &urdf_rs::Link) -> Result<Option<Inertia>, DescriptionError> {
    let ine = &l.inertial;
    let t = &ine.inertia;
    let i = [
        [t.ixx, t.ixy, t.ixz],
        [t.ixy, t.iyy, t.iyz],
        [t.ixz, t.iyz, t.izz],
    ];
    check_finite(&l.name, "mass", &[ine.mass.value])?;
    check_finite(&l.name, "inertia", i.as_flattened())?;
    // urdf-rs reads a missing <inertial> as all zeros: a massless frame.
    if ine.mass.value == 0.0 && i.as_flattened().iter().all(|&v| v == 0.0) {
        return Ok(None);
    }
    let origin = pose(&l.name, &ine.origin)?;
    // Rotate the tensor into the link frame first, then check it (eigenvalues are invariant).
    let r = origin.rot;
    let m = Matrix3::from_fn(|a, b| i[a][b]);
    let rm = r * m * r.transpose();
    let rotated = [
        [rm[(0, 0)], rm[(0, 1)], rm[(0, 2)]],
        [rm[(1, 0)], rm[(1, 1)], rm[(1, 2)]],
        [rm[(2, 0)], rm[(2, 1)], rm[(2, 2)]],
    ];
    checked_inertia(&l.name, ine.mass.value, origin.trans.into(), rotated).map(Some)
}

/// The XML library under urdf-rs panics (instead of failing) when it writes back an element
/// whose namespace prefix was never declared, which some malformed texts lead to: the panic
/// is turned into the syntax error it is, so that a bad file in an FMU's resources or on
/// `build-fmu.sh --robot` gets a message, not a crash.
pub(crate) const XML_PANIC: &str = "the XML reader under urdf-rs gave up on this text";

fn read_urdf(text: &str) -> Result<urdf_rs::Robot, DescriptionError> {
    match std::panic::catch_unwind(|| urdf_rs::read_from_string(text)) {
        Ok(r) => r.map_err(|e| DescriptionError::Syntax(e.to_string())),
        Err(payload) => {
            let why = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            Err(DescriptionError::Syntax(format!(
                "{XML_PANIC} ({why}; an undeclared namespace prefix?)"
            )))
        }
    }
}

/// Reads a URDF serial chain (see the module documentation for the defaults).
pub fn from_urdf_str(text: &str) -> Result<RobotDescription, DescriptionError> {
    let robot = read_urdf(text)?;
    if robot.links.is_empty() {
        return Err(DescriptionError::Syntax("no <link> element".into()));
    }
    let mut links: HashMap<&str, usize> = HashMap::new();
    for (i, l) in robot.links.iter().enumerate() {
        if links.insert(l.name.as_str(), i).is_some() {
            return Err(DescriptionError::Duplicate {
                what: "link",
                name: l.name.clone(),
            });
        }
    }
    let mut joint_names: HashMap<&str, ()> = HashMap::new();
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    for (ji, j) in robot.joints.iter().enumerate() {
        if joint_names.insert(j.name.as_str(), ()).is_some() {
            return Err(DescriptionError::Duplicate {
                what: "joint",
                name: j.name.clone(),
            });
        }
        match j.joint_type {
            JointType::Revolute | JointType::Continuous | JointType::Prismatic => {}
            JointType::Fixed => {}
            ref other => {
                return Err(DescriptionError::UnsupportedJoint {
                    joint: j.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                });
            }
        }
        if j.mimic.is_some() {
            return Err(DescriptionError::UnsupportedJoint {
                joint: j.name.clone(),
                kind: "mimic".into(),
            });
        }
        let find = |name: &str| {
            links
                .get(name)
                .copied()
                .ok_or_else(|| DescriptionError::UnknownLink {
                    joint: j.name.clone(),
                    link: name.to_string(),
                })
        };
        let p = find(&j.parent.link)?;
        let c = find(&j.child.link)?;
        if parent_joint[c].is_some() {
            return Err(DescriptionError::TwoParents {
                link: j.child.link.clone(),
            });
        }
        parent_joint[c] = Some(ji);
        children[p].push(ji);
    }
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&i| parent_joint[i].is_none())
        .collect();
    let root = match roots.as_slice() {
        [] => return Err(DescriptionError::ClosedLoop),
        [r] => *r,
        _ => {
            return Err(DescriptionError::SeveralRoots {
                roots: roots.iter().map(|&i| robot.links[i].name.clone()).collect(),
            });
        }
    };

    // Walk from the root. Each visited link knows its body (None: fixed to the base) and its
    // pose in that body's frame.
    let mut joints: Vec<JointDescription> = Vec::new();
    let mut moving_children: Vec<usize> = Vec::new(); // per body: count of moving joints
    let mut base_moving = 0usize;
    let mut stack: Vec<(usize, Option<usize>, Se3)> = vec![(root, None, Se3::IDENTITY)];
    let mut visited = 0usize;
    let mut last_body_link = String::new();
    while let Some((li, body, in_body)) = stack.pop() {
        visited += 1;
        let link = &robot.links[li];
        if let (Some(b), Some(inertia)) = (body, link_inertia(link)?) {
            joints[b].link.inertia += inertia.transformed(&in_body);
        } else if body.is_none() {
            // Fixed to the base: no dynamics, but a malformed inertia is still an error.
            link_inertia(link)?;
        }
        for &ji in &children[li] {
            let j = &robot.joints[ji];
            let origin = pose(&j.name, &j.origin)?;
            let child = links[j.child.link.as_str()];
            let kind = match j.joint_type {
                JointType::Fixed => {
                    stack.push((child, body, in_body.compose(&origin)));
                    continue;
                }
                JointType::Prismatic => JointKind::Prismatic,
                _ => JointKind::Revolute,
            };
            let count = match body {
                Some(b) => &mut moving_children[b],
                None => &mut base_moving,
            };
            *count += 1;
            if *count > 1 {
                return Err(DescriptionError::NotSerial {
                    link: link.name.clone(),
                });
            }
            check_joint_count(joints.len() + 1)?;
            let axis = super::unit_axis(&j.name, j.axis.xyz.0)?;
            // The placement is relative to the parent body's frame.
            let placement = in_body.compose(&origin);
            let mut jd = joint(&j.name, kind, placement, axis, Inertia::ZERO);
            let lim = &j.limit;
            check_finite(&j.name, "limit", &[lim.effort])?;
            check_nonnegative(&j.name, "effort", lim.effort)?;
            if lim.effort > 0.0 {
                jd.link.effort_limit = lim.effort;
            }
            if j.joint_type != JointType::Continuous && lim.lower < lim.upper {
                jd.lower = lim.lower;
                jd.upper = lim.upper;
            }
            if let Some(d) = &j.dynamics {
                check_nonnegative(&j.name, "damping", d.damping)?;
                check_nonnegative(&j.name, "friction", d.friction)?;
                jd.link.viscous = d.damping;
                jd.link.coulomb = d.friction;
            }
            joints.push(jd);
            last_body_link = j.child.link.clone();
            moving_children.push(0);
            stack.push((child, Some(joints.len() - 1), Se3::IDENTITY));
        }
    }
    if visited != robot.links.len() {
        return Err(DescriptionError::ClosedLoop);
    }
    check_joint_count(joints.len())?;
    for j in &joints {
        if j.link.inertia.mass.is_nan() || j.link.inertia.mass <= 0.0 {
            return Err(DescriptionError::NonPositiveMass {
                link: j.name.clone(),
                mass: j.link.inertia.mass,
            });
        }
    }
    Ok(RobotDescription {
        name: robot.name,
        joints,
        gravity: Vector3::from(super::DEFAULT_GRAVITY),
        tool: ToolFrame {
            name: last_body_link,
            placement: Se3::IDENTITY,
        },
    })
}

/// Writes a description as URDF: links `base` and `link1..linkN`, joints `joint1..jointN`
/// (or the description's joint names), every number in shortest round-trip form. Gravity
/// and armature are not expressible in URDF and are left out. The tool frame is a massless
/// link of its name (`NAME_tool` if that is taken) on a fixed joint `NAME_joint` to the last
/// link, unless it is the last link itself.
pub fn to_urdf_string(d: &RobotDescription) -> String {
    let mut s = String::new();
    let name = if d.name.is_empty() { "robot" } else { &d.name };
    let _ = writeln!(
        s,
        "<?xml version=\"1.0\"?>\n<robot name=\"{}\">",
        xml_escape(name)
    );
    let _ = writeln!(s, "  <link name=\"base\"/>");
    let mut parent = "base".to_string();
    for (i, j) in d.joints.iter().enumerate() {
        let l = &j.link;
        let child = format!("link{}", i + 1);
        let ine = &l.inertia;
        let c = ine.com();
        let ic = ine.inertia_about_com();
        let _ = writeln!(s, "  <link name=\"{child}\">\n    <inertial>");
        let _ = writeln!(
            s,
            "      <origin xyz=\"{} {} {}\" rpy=\"0 0 0\"/>\n      <mass value=\"{}\"/>",
            c[0], c[1], c[2], ine.mass
        );
        let _ = writeln!(
            s,
            "      <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>",
            ic[(0, 0)],
            ic[(0, 1)],
            ic[(0, 2)],
            ic[(1, 1)],
            ic[(1, 2)],
            ic[(2, 2)]
        );
        let _ = writeln!(s, "    </inertial>\n  </link>");
        let kind = match l.kind {
            JointKind::Revolute => "revolute",
            JointKind::Prismatic => "prismatic",
        };
        let p = &l.placement;
        let rpy = p.rpy();
        let _ = writeln!(
            s,
            "  <joint name=\"{}\" type=\"{kind}\">",
            xml_escape(&j.name)
        );
        let _ = writeln!(
            s,
            "    <parent link=\"{parent}\"/>\n    <child link=\"{child}\"/>\n    <origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>\n    <axis xyz=\"{} {} {}\"/>",
            p.trans[0],
            p.trans[1],
            p.trans[2],
            rpy[0],
            rpy[1],
            rpy[2],
            l.axis[0],
            l.axis[1],
            l.axis[2]
        );
        let (lo, up) = if j.lower.is_finite() && j.upper.is_finite() {
            (j.lower, j.upper)
        } else {
            (-1e3, 1e3)
        };
        let effort = if l.effort_limit.is_finite() {
            l.effort_limit
        } else {
            0.0
        };
        let _ = writeln!(
            s,
            "    <limit lower=\"{lo}\" upper=\"{up}\" effort=\"{effort}\" velocity=\"10\"/>\n    <dynamics damping=\"{}\" friction=\"{}\"/>\n  </joint>",
            l.viscous, l.coulomb
        );
        parent = child;
    }
    // The tool frame: a massless link on a fixed joint, unless it is the last link itself.
    let tool = &d.tool;
    if !(tool.name == parent && tool.placement == Se3::IDENTITY) {
        let taken = tool.name == "base"
            || (1..=d.joints.len()).any(|i| tool.name == format!("link{i}"))
            || tool.name.is_empty();
        let name = if taken {
            format!("{}_tool", tool.name)
        } else {
            tool.name.clone()
        };
        let p = &tool.placement;
        let rpy = p.rpy();
        let _ = writeln!(
            s,
            "  <link name=\"{n}\"/>\n  <joint name=\"{n}_joint\" type=\"fixed\">\n    <parent link=\"{parent}\"/>\n    <child link=\"{n}\"/>\n    <origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>\n  </joint>",
            p.trans[0],
            p.trans[1],
            p.trans[2],
            rpy[0],
            rpy[1],
            rpy[2],
            n = xml_escape(&name),
        );
    }
    s.push_str("</robot>\n");
    s
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}
