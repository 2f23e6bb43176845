//! The FMUs of any serial robot: controller, reference trajectory and (in [`super::robot_arm`])
//! the simulated arm, built at instantiation from the robot description the FMU carries in
//! `resources/` (a DH table or a URDF). The number of joints N is known only then: the
//! families dispatch on it once, to a model monomorphised for N, so that every call after
//! instantiation has static sizes and allocates nothing.

use crate::cartesian::{CartesianPath, PathKind, PathShape, PathSpec};
use crate::control::config::DEFAULT_TAU_LIMIT;
use crate::dynamics::rigid_body::{Chain, Inertia, Se3, Workspace};
use crate::fmi::codec::fnv1a64;
use crate::fmi::host::Host;
use crate::fmi::model::{Diagnostics, EnumType, FmuModel, ModelResult, VarDecl, value_count};
use crate::fmi::registry::{Described, Family, MANIFEST, ModelInfo, Resources};
use crate::fmi::values::Values;
use crate::robots::{Branches, RobotDescription, UrdfOptions, from_dh_str, from_urdf_str_with};
use crate::trajectory::{ProfileKind, Reference, Trajectory};
use nalgebra::{Matrix3, SVector, Vector3};

use super::REFERENCES;
use super::controller_core::{ControllerFmu, ControllerLayout, Handles};
use super::enumerations::{enum_type, selected};
use super::joint_trajectory::PROFILE;

/// The most joints a robot FMU takes (each joint count is a monomorphised model).
pub const MAX_FMU_JOINTS: usize = 8;

/// The manifest key naming the description file in `resources/`.
pub const ROBOT_KEY: &str = "robot";

/// Calls `$f::<N, D>($args)` with N = `$n` joints and D = 2N (the arm's state size), or
/// returns an error for a joint count no model is built for.
macro_rules! dispatch_joints {
    ($n:expr, $f:ident ( $($arg:expr),* )) => {
        match $n {
            1 => $f::<1, 2>($($arg),*),
            2 => $f::<2, 4>($($arg),*),
            3 => $f::<3, 6>($($arg),*),
            4 => $f::<4, 8>($($arg),*),
            5 => $f::<5, 10>($($arg),*),
            6 => $f::<6, 12>($($arg),*),
            7 => $f::<7, 14>($($arg),*),
            8 => $f::<8, 16>($($arg),*),
            n => Err(format!(
                "the robot has {n} moving joints; these FMUs are built for 1 to {}",
                $crate::models::robot::MAX_FMU_JOINTS
            )),
        }
    };
}
pub(crate) use dispatch_joints;

/// The robot description named by the manifest, parsed and checked, with the text the GUID
/// covers (the file's name and content, and the chain options). For a URDF the manifest may
/// choose the chain: `base = LINK`, `tip = LINK`, `branches = merge | drop`
/// ([`UrdfOptions`]).
pub fn read_description(res: &Resources) -> Result<(RobotDescription, String), String> {
    let (name, text) = res.file(ROBOT_KEY)?;
    let optional = |key: &str| res.manifest.get(key).ok().map(str::to_string);
    let mut options = UrdfOptions {
        base: optional("base"),
        tip: optional("tip"),
        ..Default::default()
    };
    if let Some(b) = optional("branches") {
        options.branches = Branches::from_name(&b).ok_or_else(|| {
            format!("{MANIFEST}: `branches = {b}`: the branches are merge or drop")
        })?;
    }
    let parsed = if name.ends_with(".urdf") {
        from_urdf_str_with(&text, &options)
    } else if name.ends_with(".dh") {
        if options != UrdfOptions::default() {
            return Err(format!(
                "resources/{name}: base, tip and branches choose a URDF's chain; a DH table is one"
            ));
        }
        from_dh_str(&text)
    } else {
        return Err(format!(
            "resources/{name}: a robot description is a .urdf or a .dh file"
        ));
    };
    let desc = parsed.map_err(|e| format!("resources/{name}: {e}"))?;
    // The manifest's list of joints (what build-fmu.sh read) must be the description's.
    if let Some(listed) = optional("joints") {
        let names = joint_names(&desc).join(" ");
        if listed != names {
            return Err(format!(
                "{MANIFEST}: `joints = {listed}`, but resources/{name} has the joints {names}"
            ));
        }
    }
    let fingerprint = format!(
        "{name}|{:016x}|{}|{:?}",
        fnv1a64(text.as_bytes()),
        text.len(),
        (&options.base, &options.tip, options.branches.name())
    );
    Ok((desc, fingerprint))
}

/// The names of the description's joints, in order: the labels of the per-joint variables.
pub(crate) fn joint_names(desc: &RobotDescription) -> Vec<String> {
    desc.joints.iter().map(|j| j.name.clone()).collect()
}

/// A robot FMU's documentation: the model's, then which joint is which.
pub(crate) fn robot_documentation(model: &str, desc: &RobotDescription) -> String {
    let joints: Vec<String> = desc
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| format!("{} = {}", i + 1, j.name))
        .collect();
    format!(
        "{model}\n\nThe joints of {} (index = joint of the description): {}. Tool frame: {}.",
        desc.name,
        joints.join(", "),
        desc.tool.name
    )
}

/// The per-joint start values `(value reference, value)` of array `first..first + N`.
pub(crate) fn each(
    first: usize,
    values: impl IntoIterator<Item = f64>,
) -> impl Iterator<Item = (usize, f64)> {
    values
        .into_iter()
        .enumerate()
        .map(move |(i, x)| (first + i, x))
}

/// The midpoint and a safe amplitude of each joint's range: the default reference moves
/// every joint around the middle of its range by at most a fifth of it (0.5 rad at most),
/// so that it stays inside the limits; an unbounded joint moves ±0.5 rad about 0.
pub fn joint_motion(desc: &RobotDescription) -> (Vec<f64>, Vec<f64>) {
    desc.joints
        .iter()
        .map(|j| {
            if j.lower.is_finite() && j.upper.is_finite() {
                (
                    0.5 * (j.lower + j.upper),
                    (0.2 * (j.upper - j.lower)).min(0.5),
                )
            } else {
                (0.0, 0.5)
            }
        })
        .unzip()
}

// ----- the controller --------------------------------------------------------------------

crate::controller_variables!(
    RobotControllerVar,
    gain_condition_doc: "Whether the gain condition (11) 9 k1^2 k2^2 + 8 k2^2 k3 < 4 k3 k4 holds on every joint",
    nominal: {
        NominalMassScale => dimensionless_parameter("nominal_mass_scale", 1.0, "Factor on every link mass of the description in the nominal model M0, C0, G0 (> 0; 1: the description's masses, centres of mass kept)"),
        NominalInertiaScale => dimensionless_parameter("nominal_inertia_scale", 1.0, "Factor on every link's rotational inertia about its centre of mass in the nominal model (> 0)"),
        NominalPayloadMass => parameter("nominal_payload_mass", 0.0, "kg", "Point-mass payload at the last link that the nominal model assumes (>= 0)"),
        NominalPayloadCom[3] => parameter("nominal_payload_com", 0.0, "m", "Position of the nominal payload in the last joint frame")
            .describe_each(&[
                "Position x of the nominal payload in the last joint frame",
                "Position y of the nominal payload in the last joint frame",
                "Position z of the nominal payload in the last joint frame",
            ]),
    }
);

/// A robot's controller: the nominal model is the description's rigid-body model (its
/// armature included), scaled and with a payload as the parameters say.
#[derive(Clone, Debug, Default)]
pub struct RobotNominal<const N: usize> {
    /// The description's chain; `None` only for a model built without a description.
    rigid: Option<Chain<N>>,
}

/// The nominal chain: masses scaled by `mass_scale` (centres of mass kept), rotational
/// inertias about the centres of mass by `inertia_scale`, and a point mass `payload` at
/// `com` in the last joint frame.
pub fn scaled_chain<const N: usize>(
    base: &Chain<N>,
    mass_scale: f64,
    inertia_scale: f64,
    payload: f64,
    com: [f64; 3],
) -> Result<Chain<N>, String> {
    for (name, x) in [
        ("nominal_mass_scale", mass_scale),
        ("nominal_inertia_scale", inertia_scale),
    ] {
        if !(x > 0.0 && x.is_finite()) {
            return Err(format!(
                "{name} = {x} is invalid: it must be positive and finite"
            ));
        }
    }
    if !(payload >= 0.0 && payload.is_finite()) || com.iter().any(|x| !x.is_finite()) {
        return Err(format!(
            "nominal_payload_mass = {payload} kg at {com:?} m is invalid: the mass must be >= 0 and every number finite"
        ));
    }
    let mut chain = base.clone();
    for l in &mut chain.links {
        let b = l.inertia;
        let c = b.com();
        // Rotational inertia about the centre of mass: I_o minus the point mass at c.
        let i_com = b.i - Inertia::from_com(b.mass, c, Matrix3::zeros()).i;
        l.inertia = Inertia::from_com(b.mass * mass_scale, c, i_com * inertia_scale);
    }
    if payload > 0.0
        && let Some(last) = chain.links.last_mut()
    {
        last.inertia += Inertia::from_com(payload, Vector3::from(com), Matrix3::zeros());
    }
    Ok(chain)
}

impl<const N: usize> ControllerLayout<N> for RobotNominal<N> {
    const IDENTIFIER: &'static str = "SlidingModeController";
    const DESCRIPTION: &'static str = "Adaptive super-twisting sliding-mode control (ASTSMC, ASTSMCSC) of a serial robot arm, with the paper's comparison controllers";
    const DOCUMENTATION: &'static str = ROBOT_CONTROLLER_DOC;
    const VARIABLES: &'static [VarDecl] = RobotControllerVar::<N>::VARIABLES;
    const HANDLES: Handles<N> = RobotControllerVar::<N>::HANDLES;
    type Nominal = Chain<N>;

    fn nominal(&self, v: &Values) -> Result<Chain<N>, String> {
        let base = self
            .rigid
            .as_ref()
            .ok_or("this controller was built without a robot description")?;
        type V<const N: usize> = RobotControllerVar<N>;
        scaled_chain(
            base,
            v.get(V::<N>::NominalMassScale),
            v.get(V::<N>::NominalInertiaScale),
            v.get(V::<N>::NominalPayloadMass),
            v.get_array(V::<N>::NominalPayloadCom),
        )
    }
}

const ROBOT_CONTROLLER_DOC: &str = "\
The controllers of the SlidingModeController FMU of the 2-link arm (the same laws, sampling, \
outputs, gain condition, checks and tunable parameters; see its documentation and \
docs/controller.md), for the N joints of the robot described in resources/. Every per-joint \
parameter is an array of N (k1[1] ... k1[N]). The nominal model M0, C0, G0 is the \
description's rigid-body model (recursive Newton-Euler, composite-rigid-body and Christoffel \
Coriolis matrix, with the description's armature), scaled by nominal_mass_scale and \
nominal_inertia_scale and with nominal_payload_mass at nominal_payload_com: the uncertainty \
between plant and controller is what these parameters leave out. Defaults: Table 1's gains on \
every joint except k4 = 5, so that the gain condition (11) holds (the laws act on joint accelerations through M0, so the gains carry no robot \
units; see docs/robots.md on choosing them for a new robot), torque limits tau_max = -tau_min \
= the description's effort limits (1e6 N.m where it gives none), sample_period = 1 ms.";

/// Default k4 of a robot's controller: Table 1's gains with k4 raised from 1 to 5, so that the
/// gain condition (11) holds (9 + 8 = 17 < 4 k3 k4 = 20), which Table 1's gains violate.
pub const ROBOT_DEFAULT_K4: f64 = 5.0;

fn load_controller<const N: usize, const D: usize>(
    res: &Resources,
    desc: RobotDescription,
    fingerprint: String,
) -> Result<Described, String> {
    type Fmu<const N: usize> = ControllerFmu<N, RobotNominal<N>>;
    let chain = desc.chain::<N>().map_err(|e| e.to_string())?;
    let h = &RobotControllerVar::<N>::HANDLES;
    let limit = |l: f64| if l.is_finite() { l } else { DEFAULT_TAU_LIMIT };
    let starts: Vec<(usize, f64)> = each(
        h.TauMax.first(),
        chain.links.iter().map(|l| limit(l.effort_limit)),
    )
    .chain(each(
        h.TauMin.first(),
        chain.links.iter().map(|l| -limit(l.effort_limit)),
    ))
    .chain(each(h.K4.first(), [ROBOT_DEFAULT_K4; N]))
    .collect();
    let info = ModelInfo {
        identifier: res.manifest.get("identifier")?.to_string(),
        description: format!(
            "Adaptive super-twisting sliding-mode control (ASTSMC, ASTSMCSC) of the {} ({N} joints), with the paper's comparison controllers",
            desc.name
        ),
        documentation: robot_documentation(<Fmu<N> as FmuModel>::DOCUMENTATION, &desc),
        declarations: <Fmu<N> as FmuModel>::VARIABLES,
        start_overrides: starts,
        enums: <Fmu<N> as FmuModel>::ENUMS,
        fingerprint,
        element_labels: joint_names(&desc),
    };
    let model = Fmu::<N>::with_layout(RobotNominal { rigid: Some(chain) });
    let values = info.start_values();
    Ok(Described {
        info,
        host: Box::new(Host::from_parts(model, values)),
    })
}

fn controller_family(res: &Resources) -> Result<Described, String> {
    let (desc, fingerprint) = read_description(res)?;
    dispatch_joints!(desc.dof(), load_controller(res, desc, fingerprint))
}

/// The controller of a robot described in the FMU's resources.
pub const CONTROLLER_FAMILY: Family = Family {
    name: "robot-controller",
    load: controller_family,
};

// ----- the reference trajectory ----------------------------------------------------------

crate::declare_variables! {
    pub struct TrajectoryVar<const N: usize>: VARIABLES {
        QRef[N] => output("q_ref", "rad", "Reference position of joint {i}").on_bus(&REFERENCES),
        DqRef[N] => output("dq_ref", "rad/s", "Reference velocity of joint {i}").on_bus(&REFERENCES),
        DdqRef[N] => output("ddq_ref", "rad/s2", "Reference acceleration of joint {i}").on_bus(&REFERENCES),
        Profile => enumeration_parameter("profile", &PROFILE, ProfileKind::Sinusoid.ordinal(), "Which reference profile"),
        Amplitude[N] => parameter("amplitude", 0.0, "rad", "Sinusoid amplitude, joint {i}"),
        Frequency[N] => parameter("frequency", ROBOT_FREQUENCY, "Hz", "Sinusoid frequency, joint {i}"),
        Phase[N] => parameter("phase", 0.0, "rad", "Sinusoid phase, joint {i}"),
        Offset[N] => parameter("offset", 0.0, "rad", "Sinusoid offset, joint {i}"),
        ExpC0[N] => parameter("exp_c0", 0.0, "rad", "Exponential profile: constant term, joint {i}"),
        ExpC1[N] => parameter("exp_c1", 0.0, "rad", "Exponential profile: coefficient of exp(-exp_rate1 t), joint {i}"),
        ExpC2[N] => parameter("exp_c2", 0.0, "rad", "Exponential profile: coefficient of exp(-exp_rate2 t), joint {i}"),
        ExpRate1 => parameter("exp_rate1", 1.0, "1/s", "Exponential profile: first decay rate"),
        ExpRate2 => parameter("exp_rate2", 4.0, "1/s", "Exponential profile: second decay rate"),
        QConst[N] => parameter("q_const", 0.0, "rad", "Constant profile: set point of joint {i}").tunable(),
        QStart[N] => parameter("q_start", 0.0, "rad", "Start posture, joint {i}: the quintic profile's start position and the Cartesian path's start posture"),
        QEnd[N] => parameter("q_end", 0.0, "rad", "Quintic profile: end position of joint {i}"),
        TStart => parameter("t_start", 0.0, "s", "Start time of the quintic move or of the Cartesian path"),
        Duration => parameter("duration", 5.0, "s", "Quintic profile: duration of the move").min(0.0),
        EePositionRef[3] => output("ee_position_ref", "m", "Position of the tool frame in the base frame at q_ref")
            .describe_each(&[
                "Position x of the tool frame in the base frame at q_ref",
                "Position y of the tool frame in the base frame at q_ref",
                "Position z of the tool frame in the base frame at q_ref",
            ]),
        EeRotationRef[9] => dimensionless_output("ee_rotation_ref", "Rotation matrix of the tool frame in the base frame at q_ref, row-major element {i}: R[1..3] is the first row"),
        CartesianPath => enumeration_parameter("cartesian_path", &CARTESIAN_PATH, PathKind::None.ordinal(), "Whether the tool follows a Cartesian path (q_ref its inverse kinematics from q_start; profile then unused)"),
        PathSpeed => parameter("path_speed", DEFAULT_PATH.speed, "m/s", "Cartesian path: cruising speed of the tool along the path (> 0)"),
        PathRampTime => parameter("path_ramp_time", DEFAULT_PATH.ramp_time, "s", "Cartesian path: duration of the smooth start and of the smooth stop (> 0)"),
        LineOffset[3] => parameter("line_offset", 0.0, "m", "Cartesian line: end minus start of the tool position, base frame")
            .start_each(&DEFAULT_LINE_OFFSET)
            .describe_each(&[
                "Cartesian line: end minus start of the tool position, base frame x",
                "Cartesian line: end minus start of the tool position, base frame y",
                "Cartesian line: end minus start of the tool position, base frame z",
            ]),
        CircleRadius => parameter("circle_radius", DEFAULT_CIRCLE_RADIUS, "m", "Cartesian circle: radius (> 0)"),
        CircleNormal[3] => dimensionless_parameter("circle_normal", 0.0, "Cartesian circle: normal of its plane, base frame (the tool goes round counter-clockwise about it)")
            .start_each(&DEFAULT_CIRCLE_NORMAL)
            .describe_each(&[
                "Cartesian circle: normal of its plane, base frame x (the tool goes round counter-clockwise about it)",
                "Cartesian circle: normal of its plane, base frame y",
                "Cartesian circle: normal of its plane, base frame z",
            ]),
        CircleCenterDirection[3] => dimensionless_parameter("circle_center_direction", 0.0, "Cartesian circle: direction from the start position to the centre, base frame (its part in the plane is used)")
            .start_each(&DEFAULT_CIRCLE_TOWARD)
            .describe_each(&[
                "Cartesian circle: direction from the start position to the centre, base frame x (its part in the plane is used)",
                "Cartesian circle: direction from the start position to the centre, base frame y",
                "Cartesian circle: direction from the start position to the centre, base frame z",
            ]),
        CircleTurns => dimensionless_parameter("circle_turns", DEFAULT_CIRCLE_TURNS, "Cartesian circle: how many times round (> 0; 0.25 is a quarter circle)"),
        IkTolerance => dimensionless_parameter("ik_tolerance", DEFAULT_PATH.tolerance, "Cartesian path: Newton stops when the tool's position error (m) and orientation error (rad) are both at most this (> 0)"),
        MinManipulability => dimensionless_parameter("min_manipulability", DEFAULT_PATH.min_manipulability, "Cartesian path: smallest |det J_e| (m^3) allowed along the path; below it the path is refused as meeting a singularity (>= 0)"),
    }
}

/// The Cartesian enumeration type.
pub static CARTESIAN_PATH: EnumType =
    enum_type::<PathKind>("CartesianPath", "Which Cartesian path of the tool, if any");

/// Defaults of a Cartesian path (its shape and start posture are set apart).
pub const DEFAULT_PATH: PathSpec<0> = PathSpec {
    shape: PathShape::Line {
        offset: DEFAULT_LINE_OFFSET,
    },
    q_start: [],
    speed: 0.1,
    ramp_time: 0.2,
    t_start: 0.0,
    tolerance: 1e-12,
    max_iterations: IK_MAX_ITERATIONS,
    min_manipulability: 1e-4,
};
/// Newton iterations allowed per solve.
pub const IK_MAX_ITERATIONS: u32 = 50;
pub const DEFAULT_LINE_OFFSET: [f64; 3] = [0.1, 0.0, 0.0];
pub const DEFAULT_CIRCLE_RADIUS: f64 = 0.05;
pub const DEFAULT_CIRCLE_NORMAL: [f64; 3] = [0.0, 0.0, 1.0];
pub const DEFAULT_CIRCLE_TOWARD: [f64; 3] = [0.0, 1.0, 0.0];
pub const DEFAULT_CIRCLE_TURNS: f64 = 1.0;

/// The Cartesian path the parameters describe, if one is selected.
pub fn path_spec_from<const N: usize>(v: &Values) -> Option<PathSpec<N>> {
    type V<const N: usize> = TrajectoryVar<N>;
    let shape = match selected(v, V::<N>::CartesianPath, PathKind::None) {
        PathKind::None => return None,
        PathKind::Line => PathShape::Line {
            offset: v.get_array(V::<N>::LineOffset),
        },
        PathKind::Circle => PathShape::Circle {
            radius: v.get(V::<N>::CircleRadius),
            normal: v.get_array(V::<N>::CircleNormal),
            toward: v.get_array(V::<N>::CircleCenterDirection),
            turns: v.get(V::<N>::CircleTurns),
        },
    };
    Some(PathSpec {
        shape,
        q_start: v.get_array(V::<N>::QStart),
        speed: v.get(V::<N>::PathSpeed),
        ramp_time: v.get(V::<N>::PathRampTime),
        t_start: v.get(V::<N>::TStart),
        tolerance: v.get(V::<N>::IkTolerance),
        max_iterations: IK_MAX_ITERATIONS,
        min_manipulability: v.get(V::<N>::MinManipulability),
    })
}

/// Default sinusoid frequency of a robot's reference, Hz (a 10 s period, as Section 5.2's).
pub const ROBOT_FREQUENCY: f64 = 0.1;

/// A robot's reference FMU. It has no internal state: outputs are the profile at the time,
/// and the tool frame's pose at `q_ref` (forward kinematics of the description's chain).
#[derive(Clone, Debug)]
pub struct RobotTrajectory<const N: usize> {
    /// The description's chain and tool frame; `None` for a model built without one.
    kinematics: Option<(Chain<N>, Se3)>,
    /// The description's joint limits (lower, upper), rad or m.
    limits: ([f64; N], [f64; N]),
    /// The Cartesian path, checked at initialization, when one is selected.
    path: Option<CartesianPath<N>>,
    /// A serialized state was loaded: its parameters may select another path than this
    /// instance's (a state deserialized into another instance), rebuilt at the next update.
    reload: bool,
}

/// The trajectory the parameters describe.
pub fn robot_trajectory_from<const N: usize>(v: &Values) -> Trajectory<N> {
    type V<const N: usize> = TrajectoryVar<N>;
    Trajectory {
        kind: selected(v, V::<N>::Profile, ProfileKind::Sinusoid),
        amplitude: v.get_array(V::<N>::Amplitude),
        frequency: v.get_array(V::<N>::Frequency),
        phase: v.get_array(V::<N>::Phase),
        offset: v.get_array(V::<N>::Offset),
        exp_c0: v.get_array(V::<N>::ExpC0),
        exp_c1: v.get_array(V::<N>::ExpC1),
        exp_c2: v.get_array(V::<N>::ExpC2),
        exp_rate1: v.get(V::<N>::ExpRate1),
        exp_rate2: v.get(V::<N>::ExpRate2),
        q_const: v.get_array(V::<N>::QConst),
        q_start: v.get_array(V::<N>::QStart),
        q_end: v.get_array(V::<N>::QEnd),
        t_start: v.get(V::<N>::TStart),
        duration: v.get(V::<N>::Duration),
    }
}

impl<const N: usize> FmuModel for RobotTrajectory<N> {
    const IDENTIFIER: &'static str = "JointTrajectory";
    const DESCRIPTION: &'static str =
        "Reference position, velocity and acceleration for the joints of a serial robot arm";
    const DOCUMENTATION: &'static str = "\
Outputs q_ref, dq_ref and ddq_ref for N joints, evaluated analytically at every communication \
point (exact whatever the step size). The profiles are those of the 2-link JointTrajectory \
FMU: sinusoid q = offset + amplitude sin(2 pi frequency t + phase); exponential q = exp_c0 + \
exp_c1 exp(-exp_rate1 t) + exp_c2 exp(-exp_rate2 t); constant q = q_const (tunable); quintic \
rest-to-rest move from q_start to q_end. Defaults from the robot description: every joint \
moves about the middle of its range (offset, q_const, q_start, exp_c0) by a fifth of the range \
or 0.5 rad, whichever is smaller (amplitude; q_end = offset + amplitude), at 0.1 Hz, the odd \
joints as cosines (phase pi/2) and the even ones as sines, so that the reference stays inside \
the joint limits. ee_position_ref (m) and ee_rotation_ref (row-major) are the pose of the \
description's tool frame in the base frame at q_ref.

Cartesian paths (cartesian_path = line or circle; profile is then unused): the tool leaves its \
pose at the start posture q_start at t_start and follows a straight line (by line_offset) or \
a circle (circle_radius, circle_normal, circle_center_direction, circle_turns) in the base \
frame, orientation held, at path_speed with a smooth start and stop of path_ramp_time each \
(speed v (10u^3 - 15u^4 + 6u^5), u = time / path_ramp_time), and rests at the end. q_ref \
solves the pose by Newton's method on the extended Jacobian J_e = [J; C^T] (for more than 6 \
joints C spans the self-motion at q_start, which stays frozen), dq_ref = J_e^-1 [xdot; 0], \
ddq_ref = J_e^-1 ([xddot; 0] - [Jdot qdot; 0]): at 6 joints J^-1 xdot and J^-1 (xddot - Jdot \
qdot). The whole path is checked at exitInitializationMode on a grid of at most 1 ms and 1 mm \
and refused (fmi2Error, the time and the tool position logged) where Newton does not reach \
the pose (out of reach), |det J_e| < min_manipulability (a singularity) or a joint leaves \
its limits.";
    const VARIABLES: &'static [VarDecl] = TrajectoryVar::<N>::VARIABLES;
    const ENUMS: &'static [&'static EnumType] = &[&PROFILE, &CARTESIAN_PATH];

    fn new(_values: &Values) -> Self {
        Self {
            kinematics: None,
            limits: ([f64::NEG_INFINITY; N], [f64::INFINITY; N]),
            path: None,
            reload: false,
        }
    }

    fn initialize(
        &mut self,
        _time: f64,
        values: &mut Values,
        _diag: &mut dyn Diagnostics,
    ) -> ModelResult {
        robot_trajectory_from::<N>(values).validate()?;
        self.path = None;
        self.reload = false;
        if let Some(spec) = path_spec_from::<N>(values) {
            let (chain, tool) = self
                .kinematics
                .as_ref()
                .ok_or("a Cartesian path needs the robot description's kinematics")?;
            let (lower, upper) = &self.limits;
            self.path = Some(CartesianPath::new(spec, chain, tool, lower, upper)?);
        }
        Ok(())
    }

    fn update_outputs(&mut self, time: f64, values: &mut Values) {
        if self.reload {
            self.reload = false;
            self.reload_path(path_spec_from::<N>(values));
        }
        let r = match (&self.path, path_spec_from::<N>(values)) {
            (_, None) => robot_trajectory_from::<N>(values).eval(time),
            (Some(path), Some(_)) => {
                let s = path.eval(time);
                Reference {
                    q: s.q.into(),
                    dq: s.dq.into(),
                    ddq: s.ddq.into(),
                }
            }
            // Before initialization: the start posture, at rest.
            (None, Some(spec)) => Reference {
                q: spec.q_start,
                dq: [0.0; N],
                ddq: [0.0; N],
            },
        };
        values.set_array(TrajectoryVar::<N>::QRef, &r.q);
        values.set_array(TrajectoryVar::<N>::DqRef, &r.dq);
        values.set_array(TrajectoryVar::<N>::DdqRef, &r.ddq);
        if let Some((chain, tool)) = &self.kinematics {
            let pose = chain.tool_pose(&mut Workspace::default(), &SVector::from(r.q), tool);
            values.set_array(TrajectoryVar::<N>::EePositionRef, &pose.trans.into());
            let rows: [f64; 9] = core::array::from_fn(|k| pose.rot[(k / 3, k % 3)]);
            values.set_array(TrajectoryVar::<N>::EeRotationRef, &rows);
        }
    }

    fn do_step(&mut self, _time: f64, _h: f64, _values: &mut Values) -> ModelResult {
        Ok(())
    }

    fn save_state(&self, _w: &mut crate::fmi::codec::StateWriter) {}

    fn load_state(&mut self, _r: &mut crate::fmi::codec::StateReader) -> ModelResult {
        self.reload = true;
        Ok(())
    }
}

impl<const N: usize> RobotTrajectory<N> {
    /// After a state was loaded: the path its parameters select, built as at initialization
    /// if this instance's is another (once; a path the source instance accepted is accepted
    /// again, the check being deterministic; one refused, from a forged state, leaves none:
    /// the outputs hold the start posture).
    fn reload_path(&mut self, spec: Option<PathSpec<N>>) {
        if self.path.as_ref().map(|p| *p.spec()) == spec {
            return;
        }
        self.path = match (spec, &self.kinematics) {
            (Some(spec), Some((chain, tool))) => {
                let (lower, upper) = &self.limits;
                CartesianPath::new(spec, chain, tool, lower, upper).ok()
            }
            _ => None,
        };
    }
}

fn load_trajectory<const N: usize, const D: usize>(
    res: &Resources,
    desc: RobotDescription,
    fingerprint: String,
) -> Result<Described, String> {
    type V<const N: usize> = TrajectoryVar<N>;
    let (mid, amp) = joint_motion(&desc);
    let phase = (0..N).map(|i| {
        if i % 2 == 0 {
            std::f64::consts::FRAC_PI_2
        } else {
            0.0
        }
    });
    let end: Vec<f64> = mid.iter().zip(&amp).map(|(m, a)| m + a).collect();
    let starts: Vec<(usize, f64)> = each(V::<N>::Amplitude.first(), amp.iter().copied())
        .chain(each(V::<N>::Phase.first(), phase))
        .chain(each(V::<N>::Offset.first(), mid.iter().copied()))
        .chain(each(V::<N>::ExpC0.first(), mid.iter().copied()))
        .chain(each(V::<N>::QConst.first(), mid.iter().copied()))
        .chain(each(V::<N>::QStart.first(), mid.iter().copied()))
        .chain(each(V::<N>::QEnd.first(), end))
        .collect();
    debug_assert!(
        starts
            .iter()
            .all(|(vr, _)| *vr < value_count(V::<N>::VARIABLES))
    );
    let info = ModelInfo {
        identifier: res.manifest.get("identifier")?.to_string(),
        description: format!(
            "Reference position, velocity and acceleration for the {} joints of the {}",
            N, desc.name
        ),
        documentation: robot_documentation(RobotTrajectory::<N>::DOCUMENTATION, &desc),
        declarations: RobotTrajectory::<N>::VARIABLES,
        start_overrides: starts,
        enums: RobotTrajectory::<N>::ENUMS,
        fingerprint,
        element_labels: joint_names(&desc),
    };
    let values = info.start_values();
    let model = RobotTrajectory::<N> {
        kinematics: Some((
            desc.chain::<N>().map_err(|e| e.to_string())?,
            desc.tool.placement,
        )),
        limits: (
            core::array::from_fn(|i| desc.joints[i].lower),
            core::array::from_fn(|i| desc.joints[i].upper),
        ),
        path: None,
        reload: false,
    };
    Ok(Described {
        info,
        host: Box::new(Host::from_parts(model, values)),
    })
}

fn trajectory_family(res: &Resources) -> Result<Described, String> {
    let (desc, fingerprint) = read_description(res)?;
    dispatch_joints!(desc.dof(), load_trajectory(res, desc, fingerprint))
}

/// The reference trajectory of a robot described in the FMU's resources.
pub const TRAJECTORY_FAMILY: Family = Family {
    name: "robot-trajectory",
    load: trajectory_family,
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::REGISTRY;
    use crate::robots::Builtin;
    use std::path::PathBuf;

    /// A resources folder holding `file` with `text` and a manifest for `family`.
    fn resources(tag: &str, family: &str, id: &str, file: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!(
            "astsmc-robot-{tag}-{}-{family}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(file), text).unwrap();
        std::fs::write(
            dir.join(crate::fmi::registry::MANIFEST),
            format!("family = {family}\nidentifier = {id}\nrobot = {file}\n"),
        )
        .unwrap();
        dir
    }

    fn uri(dir: &std::path::Path) -> String {
        format!("file://{}", dir.display())
    }

    #[test]
    fn every_shipped_robot_gives_a_controller_and_a_trajectory_of_its_joint_count() {
        for b in [Builtin::Puma560, Builtin::Panda, Builtin::Ur5] {
            let n = b.description().unwrap().dof();
            for (family, id, per_joint) in [
                ("robot-controller", "SlidingModeController", "tau_max"),
                ("robot-trajectory", "JointTrajectory", "q_ref"),
            ] {
                let dir = resources(b.name(), family, id, "r.dh", b.source());
                let d = REGISTRY.load_described(&dir).unwrap();
                let vars = d.info.variables();
                let count = vars
                    .iter()
                    .filter(|v| v.name.starts_with(&format!("{per_joint}[")))
                    .count();
                assert_eq!(count, n, "{} {family}", b.name());
                // Both faces' modelDescription.xml can be written (every unit defined, ...).
                for xml in [
                    crate::fmi::v2::xml::model_description(&d.info),
                    crate::fmi::v3::xml::model_description(&d.info),
                ] {
                    let xml = xml.unwrap_or_else(|e| panic!("{} {family}: {e}", b.name()));
                    assert!(xml.contains(per_joint));
                }
                // The GUID the XML declares is the one instantiation accepts.
                let guid = d.info.guid();
                assert!(REGISTRY.resolve(&guid, Some(&uri(&dir))).is_ok());
                std::fs::remove_dir_all(&dir).unwrap();
            }
        }
    }

    #[test]
    fn torque_limits_start_at_the_effort_limits_and_the_gains_satisfy_condition_11() {
        let dir = resources(
            "limits",
            "robot-controller",
            "SlidingModeController",
            "p.dh",
            Builtin::Panda.source(),
        );
        let d = REGISTRY.load_described(&dir).unwrap();
        let vars = d.info.variables();
        let start = |name: &str| vars.iter().find(|v| v.name == name).unwrap().start.unwrap();
        assert_eq!(start("tau_max[1]"), 87.0);
        assert_eq!(start("tau_min[7]"), -12.0);
        let (k1, k2, k3, k4) = (
            start("k1[3]"),
            start("k2[3]"),
            start("k3[3]"),
            start("k4[3]"),
        );
        assert!(9.0 * k1 * k1 * k2 * k2 + 8.0 * k2 * k2 * k3 < 4.0 * k3 * k4);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_edited_description_or_a_wrong_guid_is_refused_with_the_reason() {
        let dir = resources(
            "edit",
            "robot-trajectory",
            "JointTrajectory",
            "u.dh",
            Builtin::Ur5.source(),
        );
        let guid = REGISTRY.load_described(&dir).unwrap().info.guid();
        std::fs::write(
            dir.join("u.dh"),
            Builtin::Ur5.source().replace("effort=150", "effort=151"),
        )
        .unwrap();
        let e = REGISTRY.resolve(&guid, Some(&uri(&dir))).err().unwrap();
        assert!(e.contains("changed after the FMU was built"), "{e}");
        std::fs::write(
            dir.join("u.dh"),
            "joint j1 revolute a=0 alpha=0 d=0 theta=0 mass=-1",
        )
        .unwrap();
        let e = REGISTRY.resolve(&guid, Some(&uri(&dir))).err().unwrap();
        assert!(e.contains("resources/u.dh"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_nominal_scaling_scales_the_mass_matrix_and_a_payload_adds_to_it() {
        let chain = Builtin::Panda.description().unwrap().chain::<7>().unwrap();
        let q = nalgebra::SVector::<f64, 7>::from_fn(|i, _| 0.1 * i as f64 - 0.3);
        use crate::dynamics::Manipulator;
        let m = chain.mass_matrix(&q);
        let armature =
            nalgebra::SMatrix::<f64, 7, 7>::from_diagonal(&nalgebra::SVector::from_fn(|i, _| {
                chain.links[i].armature
            }));
        // Mass and inertia by the same factor: the rigid-body part of M scales by it.
        let s = scaled_chain(&chain, 1.3, 1.3, 0.0, [0.0; 3]).unwrap();
        let ms = s.mass_matrix(&q);
        assert!(((ms - armature) - (m - armature) * 1.3).abs().max() < 1e-12);
        let p = scaled_chain(&chain, 1.0, 1.0, 2.0, [0.0, 0.0, 0.1]).unwrap();
        assert!(p.mass_matrix(&q)[(0, 0)] > m[(0, 0)]);
        assert!(
            scaled_chain(&chain, 0.0, 1.0, 0.0, [0.0; 3])
                .unwrap_err()
                .contains("nominal_mass_scale")
        );
        assert!(
            scaled_chain(&chain, 1.0, 1.0, -1.0, [0.0; 3])
                .unwrap_err()
                .contains("nominal_payload_mass")
        );
    }
}
