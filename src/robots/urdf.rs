//! URDF (parsed by the `urdf-rs` crate) to a checked serial chain, and back.
//!
//! The chain is the path from the root (or [`UrdfOptions::base`]) down to
//! [`UrdfOptions::tip`]; without a tip the moving joints below the base must form one chain.
//! Links off the chain (fingers, other limbs, sensors) are merged into the chain body they
//! hang from, every joint on the way locked at its zero position, or left out
//! ([`Branches`]); a mimic joint is accepted off the chain only. Fixed joints are merged: a
//! link fixed to a moving body adds its inertia to that body, and links fixed to the base
//! carry no dynamics (their inertias are not checked: a root's placeholder inertia does not
//! matter). What URDF cannot say takes a default: gravity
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
    check_joint_count, check_nonnegative, checked_inertia, joint, urdf_text,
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

/// Which serial chain of a URDF is the arm, and what becomes of the links off it.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct UrdfOptions {
    /// The link the arm is mounted on (fixed to the world); default the URDF's root. Links
    /// not below it are left out.
    pub base: Option<String>,
    /// The arm's last link, whose frame is the tool frame; default: none, and the links
    /// below the base must then form one chain (the tool frame is the link the last moving
    /// joint carries).
    pub tip: Option<String>,
    /// What becomes of the links below the base that are not on the chain.
    pub branches: Branches,
}

/// What becomes of the links off the chain (fingers, other limbs, sensors, tool frames).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Branches {
    /// Merged rigidly into the chain body they hang from, every joint on the way locked at
    /// its zero position: a payload.
    #[default]
    Merge,
    /// Left out: their masses are not in the model.
    Drop,
}

impl Branches {
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "merge" => Some(Self::Merge),
            "drop" => Some(Self::Drop),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Merge => "merge",
            Self::Drop => "drop",
        }
    }
}

/// Reads a URDF serial chain with the default options (see the module documentation).
pub fn from_urdf_str(text: &str) -> Result<RobotDescription, DescriptionError> {
    from_urdf_str_with(text, &UrdfOptions::default())
}

/// Reads the chain of a URDF that `options` choose. An error that names a link or a joint
/// says the line of its element.
pub fn from_urdf_str_with(
    text: &str,
    options: &UrdfOptions,
) -> Result<RobotDescription, DescriptionError> {
    let checked = urdf_text::check(text)?;
    let robot = read_urdf(&checked.text)?;
    chain_of(&robot, options).map_err(|e| locate(e, &checked.lines))
}

/// The error with the line of the element it names, when the text has one.
fn locate(e: DescriptionError, lines: &urdf_text::Lines) -> DescriptionError {
    use DescriptionError::*;
    let named = match &e {
        NonFinite { element, .. } | Negative { element, .. } => lines
            .of("joint", element)
            .or_else(|| lines.of("link", element)),
        NonPositiveMass { link, .. }
        | InertiaNotPositive { link, .. }
        | TriangleInequality { link, .. }
        | TwoParents { link } => lines.of("link", link),
        UnsupportedJoint { joint, .. }
        | ZeroAxis { joint }
        | UnknownLink { joint, .. }
        | MimicOnChain { joint, .. }
        | LimitsReversed { joint, .. } => lines.of("joint", joint),
        Duplicate { what, name } => match *what {
            "link" => lines.of("link", name),
            _ => lines.of("joint", name),
        },
        _ => None,
    };
    match named {
        Some(line) => At {
            line,
            error: Box::new(e),
        },
        None => e,
    }
}

/// The links and joints of a URDF as a tree.
struct Tree<'a> {
    robot: &'a urdf_rs::Robot,
    link_index: HashMap<&'a str, usize>,
    /// Per link: the joint that carries it.
    parent_joint: Vec<Option<usize>>,
    /// Per link: the joints it carries.
    children: Vec<Vec<usize>>,
}

impl<'a> Tree<'a> {
    fn new(robot: &'a urdf_rs::Robot) -> Result<Self, DescriptionError> {
        if robot.links.is_empty() {
            return Err(DescriptionError::Syntax("no <link> element".into()));
        }
        let mut link_index: HashMap<&str, usize> = HashMap::new();
        for (i, l) in robot.links.iter().enumerate() {
            if link_index.insert(l.name.as_str(), i).is_some() {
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
            let find = |name: &str| {
                link_index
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
        Ok(Self {
            robot,
            link_index,
            parent_joint,
            children,
        })
    }

    fn root(&self) -> Result<usize, DescriptionError> {
        let roots: Vec<usize> = (0..self.robot.links.len())
            .filter(|&i| self.parent_joint[i].is_none())
            .collect();
        let root = match roots.as_slice() {
            [] => return Err(DescriptionError::ClosedLoop),
            [r] => *r,
            _ => {
                return Err(DescriptionError::SeveralRoots {
                    roots: roots
                        .iter()
                        .map(|&i| self.robot.links[i].name.clone())
                        .collect(),
                });
            }
        };
        if self.below(root).len() != self.robot.links.len() {
            return Err(DescriptionError::ClosedLoop);
        }
        Ok(root)
    }

    fn link(&self, option: &'static str, name: &str) -> Result<usize, DescriptionError> {
        self.link_index
            .get(name)
            .copied()
            .ok_or_else(|| DescriptionError::UnknownFrame {
                option,
                link: name.to_string(),
            })
    }

    fn child(&self, joint: usize) -> usize {
        self.link_index[self.robot.joints[joint].child.link.as_str()]
    }

    fn moving(&self, joint: usize) -> bool {
        self.robot.joints[joint].joint_type != JointType::Fixed
    }

    /// `link` and every link below it, parents before children.
    fn below(&self, link: usize) -> Vec<usize> {
        let mut out = vec![link];
        let mut k = 0;
        while k < out.len() {
            for &j in &self.children[out[k]] {
                out.push(self.child(j));
            }
            k += 1;
        }
        out
    }

    /// Whether a moving joint lies below `link`.
    fn moves_below(&self, link: usize) -> bool {
        self.below(link)
            .into_iter()
            .any(|l| self.children[l].iter().any(|&j| self.moving(j)))
    }

    /// The joints from `base` down to `tip`, or `None` when `tip` is not below `base`.
    fn path(&self, base: usize, tip: usize) -> Option<Vec<usize>> {
        let mut joints = Vec::new();
        let mut l = tip;
        while l != base {
            let j = self.parent_joint[l]?;
            joints.push(j);
            l = self.link_index[self.robot.joints[j].parent.link.as_str()];
        }
        joints.reverse();
        Some(joints)
    }

    /// Without a tip: the one chain from `base` down through every moving joint.
    fn only_chain(&self, base: usize) -> Result<Vec<usize>, DescriptionError> {
        let mut joints = Vec::new();
        let mut l = base;
        loop {
            let branches: Vec<usize> = self.children[l]
                .iter()
                .copied()
                .filter(|&j| self.moving(j) || self.moves_below(self.child(j)))
                .collect();
            match branches.as_slice() {
                [] => return Ok(joints),
                [j] => {
                    joints.push(*j);
                    l = self.child(*j);
                }
                _ => {
                    let leaves = self
                        .below(base)
                        .into_iter()
                        .filter(|&x| self.children[x].is_empty())
                        .map(|x| self.robot.links[x].name.clone())
                        .collect();
                    return Err(DescriptionError::NeedTip {
                        at: self.robot.links[l].name.clone(),
                        leaves,
                    });
                }
            }
        }
    }
}

/// The chain of `robot` that `options` choose, as a checked description.
fn chain_of(
    robot: &urdf_rs::Robot,
    options: &UrdfOptions,
) -> Result<RobotDescription, DescriptionError> {
    let tree = Tree::new(robot)?;
    let root = tree.root()?;
    let base = match &options.base {
        Some(b) => tree.link("--base", b)?,
        None => root,
    };
    let path = match &options.tip {
        Some(t) => {
            let tip = tree.link("--tip", t)?;
            tree.path(base, tip)
                .ok_or_else(|| DescriptionError::NotBelow {
                    tip: t.clone(),
                    base: robot.links[base].name.clone(),
                })?
        }
        None => tree.only_chain(base)?,
    };
    let moving = path.iter().filter(|&&j| tree.moving(j)).count();
    check_joint_count(moving)?;

    // Walk from the base. Each visited link knows its body (None: fixed to the base) and
    // its pose in that body's frame; off the path every joint is locked at zero.
    let on_path: Vec<bool> = (0..robot.joints.len()).map(|j| path.contains(&j)).collect();
    let mut joints: Vec<JointDescription> = Vec::new();
    let mut carried: Vec<&str> = Vec::new(); // per body: the link its joint carries
    let mut tool: Option<(usize, Se3)> = None;
    let tip = options.tip.as_deref();
    // (link, body, pose in the body, whether the link is on the path)
    let mut stack: Vec<(usize, Option<usize>, Se3, bool)> = vec![(base, None, Se3::IDENTITY, true)];
    while let Some((li, body, in_body, chain)) = stack.pop() {
        let link = &robot.links[li];
        let keep = chain || options.branches == Branches::Merge;
        if let (Some(b), true) = (body, keep)
            && let Some(inertia) = link_inertia(link)?
        {
            joints[b].link.inertia += inertia.transformed(&in_body);
        }
        if tip == Some(link.name.as_str()) {
            tool = body.map(|b| (b, in_body));
        }
        for &ji in &tree.children[li] {
            let j = &robot.joints[ji];
            let origin = pose(&j.name, &j.origin)?;
            let child = tree.child(ji);
            let placement = in_body.compose(&origin);
            if !on_path[ji] || j.joint_type == JointType::Fixed {
                stack.push((child, body, placement, on_path[ji]));
                continue;
            }
            let kind = match j.joint_type {
                JointType::Prismatic => JointKind::Prismatic,
                JointType::Revolute | JointType::Continuous => JointKind::Revolute,
                ref other => {
                    return Err(DescriptionError::UnsupportedJoint {
                        joint: j.name.clone(),
                        kind: format!("{other:?}").to_lowercase(),
                    });
                }
            };
            if let Some(m) = &j.mimic {
                return Err(DescriptionError::MimicOnChain {
                    joint: j.name.clone(),
                    mimics: m.joint.clone(),
                });
            }
            joints.push(moving_joint(j, kind, placement)?);
            carried.push(j.child.link.as_str());
            stack.push((child, Some(joints.len() - 1), Se3::IDENTITY, true));
        }
    }
    for (j, link) in joints.iter().zip(&carried) {
        if j.link.inertia.mass.is_nan() || j.link.inertia.mass <= 0.0 {
            return Err(DescriptionError::NonPositiveMass {
                link: link.to_string(),
                mass: j.link.inertia.mass,
            });
        }
    }
    let last = joints.len() - 1;
    let tool = match (tip, tool) {
        (Some(name), Some((b, placement))) if b == last => ToolFrame {
            name: name.to_string(),
            placement,
        },
        _ => ToolFrame {
            name: carried[last].to_string(),
            placement: Se3::IDENTITY,
        },
    };
    Ok(RobotDescription {
        name: robot.name.clone(),
        joints,
        gravity: Vector3::from(super::DEFAULT_GRAVITY),
        tool,
    })
}

/// A moving joint of the chain, its limits, effort and friction checked.
fn moving_joint(
    j: &urdf_rs::Joint,
    kind: JointKind,
    placement: Se3,
) -> Result<JointDescription, DescriptionError> {
    let axis = super::unit_axis(&j.name, j.axis.xyz.0)?;
    let mut jd = joint(&j.name, kind, placement, axis, Inertia::ZERO);
    let lim = &j.limit;
    check_finite(&j.name, "limit", &[lim.effort])?;
    check_nonnegative(&j.name, "effort", lim.effort)?;
    if lim.effort > 0.0 {
        jd.link.effort_limit = lim.effort;
    }
    // urdf-rs reads absent limits as lower = upper = 0: no limits, as URDF readers take it.
    if j.joint_type != JointType::Continuous && lim.lower > lim.upper {
        return Err(DescriptionError::LimitsReversed {
            joint: j.name.clone(),
            lower: lim.lower,
            upper: lim.upper,
        });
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
    Ok(jd)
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
