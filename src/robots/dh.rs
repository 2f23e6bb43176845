//! Denavit–Hartenberg tables in a small line format (documented in `docs/robots.md`):
//!
//! ```text
//! # comment
//! name PUMA 560
//! convention standard            # or: modified
//! gravity 0 0 -9.81              # m/s², base frame (optional; this is the default)
//! joint j1 revolute a=0 alpha=pi/2 d=0 theta=0 mass=1 com=0,0,0 inertia=ixx,ixy,ixz,iyy,iyz,izz effort=97.6
//! tool flange xyz=0,0,0.107 rpy=0,0,0  # optional: the tool frame in DH frame N
//! ```
//!
//! Standard DH (distal): `T_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)`; modified DH (Craig,
//! proximal): `T_i = Rx(α_{i−1}) Tx(a_{i−1}) Rz(θ_i) Tz(d_i)`, with row i holding
//! `a = a_{i−1}`, `alpha = α_{i−1}`. The joint variable adds to `theta` (revolute) or `d`
//! (prismatic). `com` and `inertia` (about the centre of mass, axes parallel to the frame)
//! are given in DH frame i.
//!
//! The tool frame ([`RobotDescription::tool`]) is DH frame N, named `frameN`, unless a `tool`
//! line names it and places it in DH frame N: `xyz` (m) and `rpy` (rad, URDF's fixed-axis
//! roll-pitch-yaw, `R = Rz(y) Ry(p) Rx(r)`), each optional and zero by default. For standard
//! DH, frame N is `Tx(a_N) Rx(α_N)` beyond the last joint frame; for modified DH it is the
//! last joint frame.

use nalgebra::Vector3;

use super::{
    DescriptionError, JointDescription, RobotDescription, ToolFrame, check_finite,
    check_joint_count, check_nonnegative, checked_inertia, joint,
};
use crate::dynamics::rigid_body::{JointKind, Se3};

fn syntax(line: usize, msg: impl AsRef<str>) -> DescriptionError {
    DescriptionError::Syntax(format!("line {line}: {}", msg.as_ref()))
}

/// A number: a decimal, or `[-][k*]pi[/m]` (e.g. `pi/2`, `-pi`, `3*pi/4`).
fn number(line: usize, s: &str) -> Result<f64, DescriptionError> {
    if let Ok(v) = s.parse::<f64>() {
        return Ok(v);
    }
    let bad = || syntax(line, format!("{s:?} is not a number"));
    let (neg, rest) = match s.strip_prefix('-') {
        Some(r) => (true, r),
        None => (false, s),
    };
    let (factor, rest) = match rest.split_once('*') {
        Some((k, r)) => (k.parse::<f64>().map_err(|_| bad())?, r),
        None => (1.0, rest),
    };
    let (pi, div) = match rest.split_once('/') {
        Some((p, m)) => (p, m.parse::<f64>().map_err(|_| bad())?),
        None => (rest, 1.0),
    };
    if pi != "pi" {
        return Err(bad());
    }
    let v = factor * core::f64::consts::PI / div;
    Ok(if neg { -v } else { v })
}

fn numbers<const K: usize>(line: usize, s: &str) -> Result<[f64; K], DescriptionError> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != K {
        return Err(syntax(
            line,
            format!("{s:?}: expected {K} comma-separated numbers"),
        ));
    }
    let mut out = [0.0; K];
    for (o, p) in out.iter_mut().zip(parts) {
        *o = number(line, p.trim())?;
    }
    Ok(out)
}

#[derive(Default)]
struct Row {
    name: String,
    kind: Option<JointKind>,
    a: f64,
    alpha: f64,
    d: f64,
    theta: f64,
    mass: Option<f64>,
    com: [f64; 3],
    inertia: [f64; 6],
    armature: f64,
    gear: f64,
    motor_inertia: f64,
    motor_viscous: f64,
    motor_coulomb: f64,
    viscous: f64,
    coulomb: f64,
    effort: Option<f64>,
    lower: f64,
    upper: f64,
}

fn parse_row(line: usize, words: &[&str]) -> Result<Row, DescriptionError> {
    let [name, kind, rest @ ..] = words else {
        return Err(syntax(line, "joint needs a name and a type"));
    };
    let mut r = Row {
        name: name.to_string(),
        gear: 1.0,
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        ..Row::default()
    };
    r.kind = Some(match *kind {
        "revolute" => JointKind::Revolute,
        "prismatic" => JointKind::Prismatic,
        other => {
            return Err(DescriptionError::UnsupportedJoint {
                joint: name.to_string(),
                kind: other.to_string(),
            });
        }
    });
    let mut seen: Vec<&str> = Vec::new();
    for w in rest {
        let Some((k, v)) = w.split_once('=') else {
            return Err(syntax(line, format!("{w:?}: expected key=value")));
        };
        if seen.contains(&k) {
            return Err(syntax(line, format!("{k} given twice")));
        }
        seen.push(k);
        match k {
            "a" => r.a = number(line, v)?,
            "alpha" => r.alpha = number(line, v)?,
            "d" => r.d = number(line, v)?,
            "theta" => r.theta = number(line, v)?,
            "mass" => r.mass = Some(number(line, v)?),
            "com" => r.com = numbers::<3>(line, v)?,
            "inertia" => r.inertia = numbers::<6>(line, v)?,
            "armature" => r.armature = number(line, v)?,
            "gear" => r.gear = number(line, v)?,
            "motor_inertia" => r.motor_inertia = number(line, v)?,
            "motor_viscous" => r.motor_viscous = number(line, v)?,
            "motor_coulomb" => r.motor_coulomb = number(line, v)?,
            "viscous" => r.viscous = number(line, v)?,
            "coulomb" => r.coulomb = number(line, v)?,
            "effort" => r.effort = Some(number(line, v)?),
            "lower" => r.lower = number(line, v)?,
            "upper" => r.upper = number(line, v)?,
            _ => return Err(syntax(line, format!("unknown key {k:?}"))),
        }
    }
    Ok(r)
}

/// Reads a DH description. Missing `effort` means no limit (`f64::INFINITY`).
pub fn from_dh_str(text: &str) -> Result<RobotDescription, DescriptionError> {
    let mut name = String::new();
    let mut modified: Option<bool> = None;
    let mut gravity = Vector3::from(super::DEFAULT_GRAVITY);
    let mut rows: Vec<Row> = Vec::new();
    let mut tool: Option<(String, Se3)> = None;
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let content = raw.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        let words: Vec<&str> = content.split_whitespace().collect();
        match words[0] {
            "name" => name = words[1..].join(" "),
            "convention" => {
                modified = Some(match words.get(1).copied() {
                    Some("standard") if words.len() == 2 => false,
                    Some("modified") if words.len() == 2 => true,
                    _ => return Err(syntax(line, "convention is standard or modified")),
                })
            }
            "gravity" => {
                if words.len() != 4 {
                    return Err(syntax(line, "gravity needs three numbers"));
                }
                for k in 0..3 {
                    gravity[k] = number(line, words[k + 1])?;
                }
                check_finite("gravity", "gravity", gravity.as_slice())?;
            }
            "joint" => {
                if rows.len() >= super::MAX_JOINTS {
                    return Err(DescriptionError::TooManyJoints {
                        found: rows.len() + 1,
                        max: super::MAX_JOINTS,
                    });
                }
                rows.push(parse_row(line, &words[1..])?);
            }
            "tool" => {
                if tool.is_some() {
                    return Err(syntax(line, "tool given twice"));
                }
                tool = Some(parse_tool(line, &words[1..])?);
            }
            other => return Err(syntax(line, format!("unknown keyword {other:?}"))),
        }
    }
    let Some(modified) = modified else {
        return Err(DescriptionError::Syntax(
            "no `convention standard|modified` line".into(),
        ));
    };
    check_joint_count(rows.len())?;
    let mut joints: Vec<JointDescription> = Vec::with_capacity(rows.len());
    for (i, r) in rows.iter().enumerate() {
        if joints.iter().any(|j| j.name == r.name) {
            return Err(DescriptionError::Duplicate {
                what: "joint",
                name: r.name.clone(),
            });
        }
        let n = r.name.as_str();
        check_finite(n, "DH parameter", &[r.a, r.alpha, r.d, r.theta])?;
        let kind = r.kind.unwrap_or(JointKind::Revolute);
        let offset = Se3::rot_z(r.theta).compose(&Se3::translation(Vector3::new(0.0, 0.0, r.d)));
        let (placement, to_joint) = if modified {
            let p = Se3::rot_x(r.alpha)
                .compose(&Se3::translation(Vector3::new(r.a, 0.0, 0.0)))
                .compose(&offset);
            (p, Se3::IDENTITY)
        } else {
            // The previous row's Tx(a) Rx(α) ends the previous body; this row's starts the
            // next one, and puts DH frame i at Tx(a_i) Rx(α_i) in the joint frame.
            let prev = if i == 0 {
                Se3::IDENTITY
            } else {
                let p = &rows[i - 1];
                Se3::translation(Vector3::new(p.a, 0.0, 0.0)).compose(&Se3::rot_x(p.alpha))
            };
            let own = Se3::translation(Vector3::new(r.a, 0.0, 0.0)).compose(&Se3::rot_x(r.alpha));
            (prev.compose(&offset), own)
        };
        let [ixx, ixy, ixz, iyy, iyz, izz] = r.inertia;
        let inertia = checked_inertia(
            n,
            r.mass.unwrap_or(0.0),
            r.com,
            [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]],
        )?
        .transformed(&to_joint);
        let mut j = joint(n, kind, placement, Vector3::z(), inertia);
        for (field, v) in [
            ("armature", r.armature),
            ("motor_inertia", r.motor_inertia),
            ("motor_viscous", r.motor_viscous),
            ("motor_coulomb", r.motor_coulomb),
            ("viscous", r.viscous),
            ("coulomb", r.coulomb),
        ] {
            check_nonnegative(n, field, v)?;
        }
        check_finite(n, "gear", &[r.gear])?;
        let g2 = r.gear * r.gear;
        j.link.armature = r.armature + g2 * r.motor_inertia;
        j.link.viscous = r.viscous + g2 * r.motor_viscous;
        j.link.coulomb = r.coulomb + r.gear.abs() * r.motor_coulomb;
        if let Some(e) = r.effort {
            check_nonnegative(n, "effort", e)?;
            j.link.effort_limit = e;
        }
        if r.lower.is_nan() || r.upper.is_nan() {
            return Err(DescriptionError::NonFinite {
                element: n.to_string(),
                field: "limit",
            });
        }
        if r.lower >= r.upper {
            return Err(DescriptionError::LimitsReversed {
                joint: n.to_string(),
                lower: r.lower,
                upper: r.upper,
            });
        }
        j.lower = r.lower;
        j.upper = r.upper;
        joints.push(j);
    }
    // DH frame N in the last joint frame: standard DH ends the last row with Tx(a) Rx(α).
    let frame_n = match (modified, rows.last()) {
        (false, Some(r)) => {
            Se3::translation(Vector3::new(r.a, 0.0, 0.0)).compose(&Se3::rot_x(r.alpha))
        }
        _ => Se3::IDENTITY,
    };
    let (tool_name, in_frame_n) =
        tool.unwrap_or_else(|| (format!("frame{}", rows.len()), Se3::IDENTITY));
    Ok(RobotDescription {
        name,
        joints,
        gravity,
        tool: ToolFrame {
            name: tool_name,
            placement: frame_n.compose(&in_frame_n),
        },
    })
}

/// `tool NAME [xyz=x,y,z] [rpy=r,p,y]`: the tool frame's name and its placement in DH frame N.
fn parse_tool(line: usize, words: &[&str]) -> Result<(String, Se3), DescriptionError> {
    let [name, rest @ ..] = words else {
        return Err(syntax(line, "tool needs a name"));
    };
    if name.contains('=') {
        return Err(syntax(line, "tool needs a name before its xyz= and rpy="));
    }
    let (mut xyz, mut rpy) = (None, None);
    for w in rest {
        let (k, v) = w
            .split_once('=')
            .ok_or_else(|| syntax(line, format!("{w:?}: expected key=value")))?;
        let slot = match k {
            "xyz" => &mut xyz,
            "rpy" => &mut rpy,
            _ => return Err(syntax(line, format!("unknown tool key {k:?} (xyz, rpy)"))),
        };
        if slot.is_some() {
            return Err(syntax(line, format!("{k} given twice")));
        }
        let vals = numbers::<3>(line, v)?;
        check_finite(name, k_field(k), &vals)?;
        *slot = Some(vals);
    }
    Ok((
        name.to_string(),
        Se3::from_xyz_rpy(xyz.unwrap_or([0.0; 3]), rpy.unwrap_or([0.0; 3])),
    ))
}

fn k_field(k: &str) -> &'static str {
    if k == "xyz" { "tool xyz" } else { "tool rpy" }
}
