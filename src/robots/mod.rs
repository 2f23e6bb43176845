//! Robot descriptions: a serial chain read from URDF ([`from_urdf_str`]) or from a
//! Denavit–Hartenberg table ([`from_dh_str`], the format of `docs/robots.md`), checked, and
//! turned into a [`Chain`] of static size N for the dynamics.
//!
//! The robots shipped with the crate (`robots/<name>/`) are compiled in: [`Builtin`].

use core::fmt;

use nalgebra::{Matrix3, Vector3};

use crate::dynamics::rigid_body::{Chain, Inertia, JointKind, Link, Se3};

pub mod dh;
pub mod urdf;
mod urdf_text;

pub use dh::from_dh_str;
pub use urdf::{Branches, UrdfOptions, from_urdf_str, from_urdf_str_with, to_urdf_string};

/// The most moving joints a description may have (the robot FMUs are built for 1 to 8).
pub const MAX_JOINTS: usize = 8;

/// The largest description text read, in bytes (4 MiB): the URDFs of the example-robot-data
/// wheel are at most 206 KiB (a dual-arm mobile robot; its arms 12-43 KiB); a longer text is
/// refused before it is parsed.
pub const MAX_DESCRIPTION_BYTES: usize = 4 << 20;

/// The tolerance of the inertia checks, relative to a body's largest principal moment:
/// URDF files print inertias to about six significant digits, so a thin disk's
/// `I_z = I_x + I_y` can come out broken by a few parts in 10⁶.
pub const INERTIA_TOLERANCE: f64 = 1e-6;

/// Gravity of a URDF description (URDF has none): `(0, 0, −9.81)` m/s².
pub const DEFAULT_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// One moving joint and the body it carries (fixed joints already merged).
#[derive(Clone, Debug, PartialEq)]
pub struct JointDescription {
    pub name: String,
    pub link: Link,
    /// Position limits (rad or m); `(−∞, ∞)` when not given.
    pub lower: f64,
    pub upper: f64,
}

/// A checked serial-chain description.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotDescription {
    pub name: String,
    pub joints: Vec<JointDescription>,
    /// Gravitational acceleration in the base frame, m/s².
    pub gravity: Vector3<f64>,
    /// The tool frame, fixed to the last moving body.
    pub tool: ToolFrame,
}

/// A frame fixed to the last moving body (the end effector's tool frame).
#[derive(Clone, Debug, PartialEq)]
pub struct ToolFrame {
    /// The link (URDF) or frame (DH) it is named after.
    pub name: String,
    /// Its placement in the last moving body's frame.
    pub placement: Se3,
}

impl RobotDescription {
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The chain for the dynamics; N must be the number of joints.
    pub fn chain<const N: usize>(&self) -> Result<Chain<N>, DescriptionError> {
        if self.joints.len() != N {
            return Err(DescriptionError::JointCount {
                expected: N,
                found: self.joints.len(),
            });
        }
        Ok(Chain::new(
            core::array::from_fn(|i| self.joints[i].link),
            self.gravity,
        ))
    }

    /// Sets the armature (reflected rotor inertia) of each joint, kg·m² (URDF has none).
    pub fn with_armature(mut self, armature: &[f64]) -> Result<Self, DescriptionError> {
        if armature.len() != self.joints.len() {
            return Err(DescriptionError::JointCount {
                expected: self.joints.len(),
                found: armature.len(),
            });
        }
        for (j, &a) in self.joints.iter_mut().zip(armature) {
            check_nonnegative(&j.name, "armature", a)?;
            j.link.armature = a;
        }
        Ok(self)
    }

    /// Adds a payload (e.g. a hand) rigidly to the last body: mass (kg), centre of mass and
    /// rotational inertia about it (kg·m²), both in the last joint frame.
    pub fn with_payload(
        mut self,
        mass: f64,
        com: [f64; 3],
        inertia: [[f64; 3]; 3],
    ) -> Result<Self, DescriptionError> {
        let p = checked_inertia("payload", mass, com, inertia)?;
        if let Some(last) = self.joints.last_mut() {
            last.link.inertia += p;
        }
        Ok(self)
    }
}

/// Why a description was rejected.
#[derive(Clone, Debug, PartialEq)]
pub enum DescriptionError {
    /// The text is not a well-formed description (XML or DH syntax); the parser's message.
    Syntax(String),
    /// A number is NaN or infinite where a finite one is needed.
    NonFinite {
        element: String,
        field: &'static str,
    },
    /// A moving body's mass is zero or negative.
    NonPositiveMass { link: String, mass: f64 },
    /// A parameter that must be non-negative (friction, armature, effort) is not.
    Negative {
        element: String,
        field: &'static str,
        value: f64,
    },
    /// The rotational inertia about the centre of mass has a negative principal moment.
    InertiaNotPositive { link: String, moments: [f64; 3] },
    /// The principal moments break the triangle inequality `I_a + I_b ≥ I_c`.
    TriangleInequality { link: String, moments: [f64; 3] },
    /// A joint type other than revolute, continuous, prismatic or fixed.
    UnsupportedJoint { joint: String, kind: String },
    /// A joint axis of zero length.
    ZeroAxis { joint: String },
    /// A joint names a link that does not exist.
    UnknownLink { joint: String, link: String },
    /// Two links or two joints of one name.
    Duplicate { what: &'static str, name: String },
    /// A link is the child of two joints.
    TwoParents { link: String },
    /// The links form a closed loop (no root, or links not reachable from the root).
    ClosedLoop,
    /// More than one link without a parent.
    SeveralRoots { roots: Vec<String> },
    /// More than [`MAX_JOINTS`] moving joints.
    TooManyJoints { found: usize, max: usize },
    /// No moving joint at all.
    NoJoints,
    /// The number of joints differs from the static size asked for.
    JointCount { expected: usize, found: usize },
    /// The error, at a line of the description's text.
    At {
        line: usize,
        error: Box<DescriptionError>,
    },
    /// The text is longer than [`MAX_DESCRIPTION_BYTES`].
    TooLarge { bytes: usize },
    /// The links form a tree and no tip link says which chain is the arm.
    NeedTip { at: String, leaves: Vec<String> },
    /// A base or tip link (`option`: `--base`, `--tip`) that the description does not have.
    UnknownFrame { option: &'static str, link: String },
    /// The tip link is not below the base link.
    NotBelow { tip: String, base: String },
    /// A mimic joint on the chain (its motion is another joint's, which the chain cannot say).
    MimicOnChain { joint: String, mimics: String },
    /// Position limits with the lower one not below the upper one.
    LimitsReversed {
        joint: String,
        lower: f64,
        upper: f64,
    },
}

impl fmt::Display for DescriptionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use DescriptionError::*;
        match self {
            Syntax(m) => write!(f, "malformed description: {m}"),
            NonFinite { element, field } => {
                write!(f, "{element}: {field} is not a finite number")
            }
            NonPositiveMass { link, mass } => write!(
                f,
                "link {link}: mass {mass} kg is not positive (a moving body needs an \
                 <inertial> with mass > 0)"
            ),
            Negative {
                element,
                field,
                value,
            } => write!(f, "{element}: {field} = {value} is negative"),
            InertiaNotPositive { link, moments } => write!(
                f,
                "link {link}: inertia about the centre of mass is not positive semidefinite \
                 (principal moments {moments:?} kg·m²)"
            ),
            TriangleInequality { link, moments } => write!(
                f,
                "link {link}: principal moments {moments:?} kg·m² break the triangle \
                 inequality (each must be at most the sum of the other two)"
            ),
            UnsupportedJoint { joint, kind } => write!(
                f,
                "joint {joint}: type {kind} is not supported on the arm's chain (revolute, \
                 continuous, prismatic and fixed are; off the chain every joint is locked)"
            ),
            ZeroAxis { joint } => write!(f, "joint {joint}: axis has zero length"),
            UnknownLink { joint, link } => write!(f, "joint {joint}: no link named {link}"),
            Duplicate { what, name } => write!(f, "two {what}s named {name}"),
            TwoParents { link } => write!(f, "link {link} is the child of two joints"),
            ClosedLoop => write!(f, "the links form a closed loop (not a tree)"),
            SeveralRoots { roots } => {
                write!(f, "several links have no parent: {}", roots.join(", "))
            }
            TooManyJoints { found, max } => {
                write!(f, "{found} moving joints: at most {max} are supported")
            }
            NoJoints => write!(f, "no moving joint"),
            JointCount { expected, found } => {
                write!(f, "{found} joints where {expected} are expected")
            }
            At { line, error } => write!(f, "line {line}: {error}"),
            TooLarge { bytes } => write!(
                f,
                "the description is {bytes} bytes long; at most {MAX_DESCRIPTION_BYTES} are read"
            ),
            NeedTip { at, leaves } => write!(
                f,
                "the links form a tree (link {at} carries two moving branches): name the arm's \
                 last link with --tip, one of: {}",
                leaves.join(", ")
            ),
            UnknownFrame { option, link } => {
                write!(f, "{option} {link}: the description has no link {link}")
            }
            NotBelow { tip, base } => {
                write!(
                    f,
                    "--tip {tip}: link {tip} is not below the base link {base}"
                )
            }
            LimitsReversed {
                joint,
                lower,
                upper,
            } => write!(
                f,
                "joint {joint}: lower limit {lower} is not below upper limit {upper}"
            ),
            MimicOnChain { joint, mimics } => write!(
                f,
                "joint {joint} mimics joint {mimics} and lies on the arm's chain: mimic joints \
                 are supported off the chain only (they are locked there)"
            ),
        }
    }
}

impl std::error::Error for DescriptionError {}

impl DescriptionError {
    /// What is wrong, without the line it is at.
    pub fn cause(&self) -> &DescriptionError {
        match self {
            Self::At { error, .. } => error.cause(),
            e => e,
        }
    }

    /// The line of the description's text the error is at, when known.
    pub fn line(&self) -> Option<usize> {
        match self {
            Self::At { line, .. } => Some(*line),
            _ => None,
        }
    }
}

pub(crate) fn check_finite(
    element: &str,
    field: &'static str,
    values: &[f64],
) -> Result<(), DescriptionError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(DescriptionError::NonFinite {
            element: element.to_string(),
            field,
        })
    }
}

pub(crate) fn check_nonnegative(
    element: &str,
    field: &'static str,
    value: f64,
) -> Result<(), DescriptionError> {
    if value.is_nan() {
        return Err(DescriptionError::NonFinite {
            element: element.to_string(),
            field,
        });
    }
    if value < 0.0 {
        return Err(DescriptionError::Negative {
            element: element.to_string(),
            field,
            value,
        });
    }
    Ok(())
}

/// Checks a body's mass and inertia about its centre of mass and returns it as a spatial
/// inertia about the frame origin. The mass must be positive; the rotational inertia
/// symmetric (its upper triangle is used) with principal moments `≥ 0` that satisfy the
/// triangle inequality `I_a + I_b ≥ I_c`, both to [`INERTIA_TOLERANCE`] of the largest
/// principal moment (plus rounding). Zero moments (a point mass, a thin rod) are the physical
/// limits and are accepted.
pub fn checked_inertia(
    link: &str,
    mass: f64,
    com: [f64; 3],
    i: [[f64; 3]; 3],
) -> Result<Inertia, DescriptionError> {
    check_finite(link, "mass", &[mass])?;
    check_finite(link, "centre of mass", &com)?;
    check_finite(link, "inertia", i.as_flattened())?;
    if mass <= 0.0 {
        return Err(DescriptionError::NonPositiveMass {
            link: link.to_string(),
            mass,
        });
    }
    let m = Matrix3::new(
        i[0][0], i[0][1], i[0][2], i[0][1], i[1][1], i[1][2], i[0][2], i[1][2], i[2][2],
    );
    let e = m.symmetric_eigenvalues();
    let mut moments = [e[0], e[1], e[2]];
    moments.sort_by(f64::total_cmp);
    // Relative to the largest moment, with a floor at the rounding of a parallel-axis shift
    // (a point mass written back from its inertia about another origin comes back as ±1e-16).
    let c2 = com.iter().map(|c| c * c).sum::<f64>();
    let largest = moments.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let tol = INERTIA_TOLERANCE * largest + 64.0 * f64::EPSILON * mass * (1.0 + c2);
    if moments[0] < -tol {
        return Err(DescriptionError::InertiaNotPositive {
            link: link.to_string(),
            moments,
        });
    }
    if moments[0] + moments[1] < moments[2] - tol {
        return Err(DescriptionError::TriangleInequality {
            link: link.to_string(),
            moments,
        });
    }
    Ok(Inertia::from_com(mass, Vector3::from(com), m))
}

/// A unit axis from a non-zero finite vector.
pub(crate) fn unit_axis(joint: &str, a: [f64; 3]) -> Result<Vector3<f64>, DescriptionError> {
    check_finite(joint, "axis", &a)?;
    let v = Vector3::from(a);
    let n = v.norm();
    if !(n > 1e-12 && n.is_finite()) {
        return Err(DescriptionError::ZeroAxis {
            joint: joint.to_string(),
        });
    }
    Ok(v / n)
}

pub(crate) fn check_joint_count(n: usize) -> Result<(), DescriptionError> {
    if n == 0 {
        Err(DescriptionError::NoJoints)
    } else if n > MAX_JOINTS {
        Err(DescriptionError::TooManyJoints {
            found: n,
            max: MAX_JOINTS,
        })
    } else {
        Ok(())
    }
}

/// A joint (and its body) from checked parts; no friction, no armature, no effort limit.
pub(crate) fn joint(
    name: &str,
    kind: JointKind,
    placement: Se3,
    axis: Vector3<f64>,
    inertia: Inertia,
) -> JointDescription {
    JointDescription {
        name: name.to_string(),
        link: Link {
            placement,
            kind,
            axis,
            inertia,
            armature: 0.0,
            viscous: 0.0,
            coulomb: 0.0,
            effort_limit: f64::INFINITY,
        },
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
    }
}

/// The robots shipped in `robots/`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Builtin {
    /// Unimation PUMA 560 (6 joints), standard DH.
    Puma560,
    /// Franka Emika Panda arm without hand (7 joints), modified DH.
    Panda,
    /// Universal Robots UR5 (6 joints), standard DH.
    Ur5,
    /// The paper's planar 2-link arm, standard DH.
    TwoLink,
}

impl Builtin {
    pub const ALL: [Builtin; 4] = [Self::Puma560, Self::Panda, Self::Ur5, Self::TwoLink];

    pub fn name(self) -> &'static str {
        match self {
            Self::Puma560 => "puma560",
            Self::Panda => "panda",
            Self::Ur5 => "ur5",
            Self::TwoLink => "two_link",
        }
    }

    /// The DH description text (the file in `robots/<name>/`).
    pub fn source(self) -> &'static str {
        match self {
            Self::Puma560 => include_str!("../../robots/puma560/puma560.dh"),
            Self::Panda => include_str!("../../robots/panda/panda.dh"),
            Self::Ur5 => include_str!("../../robots/ur5/ur5.dh"),
            Self::TwoLink => include_str!("../../robots/two_link/two_link.dh"),
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|b| b.name() == name)
    }

    /// The parsed description (the tests check that every shipped file parses).
    pub fn description(self) -> Result<RobotDescription, DescriptionError> {
        from_dh_str(self.source())
    }
}
