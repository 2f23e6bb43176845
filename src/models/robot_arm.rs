//! The plant FMU of any serial robot (`<Robot>Arm`): the description's rigid-body model with
//! armature, friction and a payload as parameters, a paper-style disturbance on every joint
//! and sensor noise (both off by default: a first run is the clean model), over
//! [`crate::plant::robot`]. Built at instantiation from the robot description in the FMU's
//! resources (see [`super::robot`]).

use std::fmt::Write;

use nalgebra::SVector;

use crate::control::config::DEFAULT_TAU_LIMIT;
use crate::dynamics::rigid_body::{Chain, DerivativesWorkspace, Se3, Workspace};
use crate::fmi::codec::{StateReader, StateWriter};
use crate::fmi::host::Host;
use crate::fmi::model::{
    Diagnostics, EnumType, FmuModel, MessageBuffer, ModelResult, Product, VarDecl,
};
use crate::fmi::registry::{Described, Family, ModelInfo, Resources};
use crate::fmi::values::Values;
use crate::plant::robot::{
    COULOMB_VELOCITY_DEFAULT, DriveState, Drives, JointDisturbance, JointDisturbanceKind,
    JointStops, ROBOT_INTEGRATOR_DEFAULT, RobotPlant, RobotPlantParams, RobotPlantState,
    plant_chain, plant_defaults,
};
use crate::plant::{DOPRI_DEFAULT_MAX_STEP, Integrator, IntegratorKind, RK4_DEFAULT_MAX_STEP};
use crate::robots::RobotDescription;

use super::enumerations::{enum_type, selected};
use super::plant_exchange::{PlantJacobian, PlantRefs};
use super::plant_state::{read_head, read_noise_state, write_head, write_noise_state};
use super::robot::{
    dispatch_joints, each, joint_motion, joint_names, read_description, robot_documentation,
};
use super::two_link_arm::{INTEGRATOR, check_step_bounds, note_tolerance};
use super::{JOINT_STATES, TORQUES};

pub static JOINT_DISTURBANCE: EnumType =
    enum_type::<JointDisturbanceKind>("Disturbance", "Built-in disturbance torque on every joint");

/// The dopri54 settings the variables start from: the robot plants' default integrator.
const fn dopri_tolerances() -> (f64, f64) {
    match ROBOT_INTEGRATOR_DEFAULT {
        Integrator::DormandPrince54 { rtol, atol, .. } => (rtol, atol),
        Integrator::Rk4 { .. } => panic!("the robot default is a Dormand-Prince integrator"),
    }
}

/// The method the `integrator` variable starts from.
const DEFAULT_KIND: IntegratorKind = ROBOT_INTEGRATOR_DEFAULT.kind();

crate::declare_variables! {
    pub struct ArmVar<const N: usize>: VARIABLES {
        Tau[N] => input("tau", 0.0, "N.m", "Torque applied at joint {i} (held over the step)").on_bus(&TORQUES),
        TauExt[N] => input("tau_ext", 0.0, "N.m", "Extra external torque at joint {i} (held over the step)"),
        Q[N] => output("q", "rad", "Measured angle of joint {i} (true + noise)").on_bus(&JOINT_STATES),
        Dq[N] => output("dq", "rad/s", "Measured velocity of joint {i} (true + noise)").on_bus(&JOINT_STATES),
        QTrue[N] => output("q_true", "rad", "True angle of joint {i}"),
        DqTrue[N] => output("dq_true", "rad/s", "True velocity of joint {i}"),
        Energy => output("energy", "J", "Kinetic plus potential energy of the true state (armature included)"),
        Q0[N] => parameter("q0", 0.0, "rad", "Initial angle of joint {i}"),
        Dq0[N] => parameter("dq0", 0.0, "rad/s", "Initial velocity of joint {i}"),
        Armature[N] => parameter("armature", 0.0, "kg.m2", "Armature (reflected rotor inertia) of joint {i}, added to M_ii (>= 0)"),
        Viscous[N] => parameter("viscous", 0.0, "N.m.s", "Viscous friction coefficient of joint {i} (>= 0)"),
        Coulomb[N] => parameter("coulomb", 0.0, "N.m", "Coulomb friction level of joint {i} (>= 0)"),
        CoulombVelocity => parameter("coulomb_velocity", COULOMB_VELOCITY_DEFAULT, "rad/s", "Velocity scale v_s of the regularised Coulomb friction coulomb tanh(dq / v_s) (>= 0; 0: sign(dq))"),
        PayloadMass => parameter("payload_mass", 0.0, "kg", "Point-mass payload at the last link (>= 0)"),
        PayloadCom[3] => parameter("payload_com", 0.0, "m", "Position of the payload in the last joint frame")
            .describe_each(&[
                "Position x of the payload in the last joint frame",
                "Position y of the payload in the last joint frame",
                "Position z of the payload in the last joint frame",
            ]),
        DisturbanceSel => enumeration_parameter("disturbance", &JOINT_DISTURBANCE, JointDisturbanceKind::PaperStyle.ordinal(), "Built-in disturbance torque tau_d"),
        DisturbanceScale => dimensionless_parameter("disturbance_scale", 0.0, "Factor applied to the built-in disturbance (default 0: off, a first run is the clean model; 1: Section 5.2's level)"),
        DisturbanceAmplitude[N] => parameter("disturbance_amplitude", 0.0, "N.m", "Amplitude A of the slow disturbance term of joint {i}"),
        DisturbanceFrequency[N] => parameter("disturbance_frequency", 0.0, "rad/s", "Angular frequency omega of the slow disturbance term of joint {i}"),
        DisturbancePhase[N] => parameter("disturbance_phase", 0.0, "rad", "Phase phi of the slow disturbance term of joint {i}"),
        DisturbanceRipple[N] => parameter("disturbance_ripple", 0.0, "N.m", "Amplitude B of the 100 Hz disturbance term of joint {i}"),
        NoiseQ => parameter("noise_q", 0.0, "rad", "Amplitude a of the uniform noise in [-a, a] on each measured angle (>= 0)"),
        NoiseDq => parameter("noise_dq", 0.0, "rad/s", "Amplitude of the uniform noise on each measured velocity (>= 0)"),
        Seed => integer_parameter("seed", 0, "Seed of the noise generator"),
        IntegratorSel => enumeration_parameter("integrator", &INTEGRATOR, DEFAULT_KIND.ordinal(), "Integration method (default dopri54)"),
        MaxStep => parameter("max_step", RK4_DEFAULT_MAX_STEP, "s", "Largest rk4 step (> 0)"),
        DopriMaxStep => parameter("dopri_max_step", DOPRI_DEFAULT_MAX_STEP, "s", "Largest dopri54 step (> 0)"),
        RelTol => dimensionless_parameter("rel_tol", dopri_tolerances().0, "Relative tolerance of dopri54 (the stricter of this and the fmi2SetupExperiment tolerance is used)"),
        AbsTol => dimensionless_parameter("abs_tol", dopri_tolerances().1, "Absolute tolerance of dopri54, in the state's units (rad, rad/s)"),
        EePosition[3] => output("ee_position", "m", "Position of the tool frame in the base frame (true state)")
            .describe_each(&[
                "Position x of the tool frame in the base frame (true state)",
                "Position y of the tool frame in the base frame (true state)",
                "Position z of the tool frame in the base frame (true state)",
            ]),
        EeRotation[9] => dimensionless_output("ee_rotation", "Rotation matrix of the tool frame in the base frame (true state), row-major element {i}: R[1..3] is the first row"),
        AtLimit[N] => integer_output("at_limit", "Joint {i} beyond its position limit: -1 below the lower, +1 above the upper, 0 inside (true state)"),
        LimitContacts => integer_output("limit_contacts", "Number of joint-stop contacts so far (a joint entering its stop counts once)"),
        TauDrive[N] => output("tau_drive", "N.m", "Torque the drive of joint {i} applies at this time: tau clamped to drive_torque_limit and lagged by actuator_time_constant"),
        JointStopsOn => boolean_parameter("joint_stops", true, "Whether the joint stops act (false: no stops, the plant without them bit for bit)"),
        LimitStiffness[N] => parameter("limit_stiffness", 0.0, "N.m", "Stiffness k of the stops of joint {i}, N.m/rad (N/m prismatic; >= 0; default: effort limit / 2 mrad)"),
        LimitDamping[N] => parameter("limit_damping", 0.0, "N.m.s", "Damping c of the stops of joint {i}, N.m.s/rad (>= 0; default: 2 sqrt(k M_ii) at the middle of the ranges, critical)"),
        DriveTorqueLimit[N] => parameter("drive_torque_limit", 0.0, "N.m", "Largest torque the drive of joint {i} applies: tau is clamped to +-this (>= 0; default: the description's effort limit)"),
        ActuatorTimeConstant[N] => parameter("actuator_time_constant", 0.0, "s", "Time constant T of the drive's first-order torque lag, joint {i} (>= 0; 0: ideal)"),
        EncoderResolution[N] => parameter("encoder_resolution", 0.0, "rad", "Resolution r of the encoder of joint {i}: q = r round((q_true + noise) / r) (>= 0; 0: not quantised)"),
        DerQ[N] => derivative("der(q)", Self::Q.first(), "rad/s", "Time derivative of the position of joint {i} (Model Exchange: q is the true state)").equal_to(Self::Dq.first()),
        DerDq[N] => derivative("der(dq)", Self::Dq.first(), "rad/s2", "Acceleration of joint {i} (Model Exchange)"),
    }
}

/// A saved state read by `load_state`, applied once the restored values are available (the
/// plant is rebuilt from them).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Restored<const N: usize, const D: usize> {
    state: RobotPlantState<N, D>,
    drive: DriveState<N>,
}

/// The plant FMU of a robot; `D = 2 N`.
#[derive(Clone, Debug)]
pub struct RobotArm<const N: usize, const D: usize> {
    description: Option<RobotDescription>,
    /// The description's tool frame in the last joint frame (identity without one).
    tool: Se3,
    plant: Option<RobotPlant<N, D>>,
    /// Tolerance given by `fmi2SetupExperiment`, if any.
    tolerance: Option<f64>,
    restored: Option<Restored<N, D>>,
    /// Why applying a restored state failed; fails the next step.
    pending: Option<String>,
    /// Whether the run's first stop contact has been reported (by a step's warning, or at
    /// initialization for a run that starts in a stop).
    contact_reported: bool,
    /// Whether an importer integrates the state (Model Exchange): the outputs q, dq are then
    /// the true state, without noise or quantisation, and `tau_drive` the clamped command.
    exchange: bool,
    /// Under Model Exchange, [`RobotPlant::at_limit`] at the last accepted step.
    sides: [i32; N],
    /// Scratch of the dynamics and their derivatives (no allocation per call).
    ws: Workspace<N>,
    dws: DerivativesWorkspace<N>,
}

impl<const N: usize, const D: usize> RobotArm<N, D> {
    /// The value references of the Model Exchange Jacobian.
    const REFS: PlantRefs<N> = PlantRefs {
        tau: ArmVar::<N>::Tau,
        tau_ext: ArmVar::<N>::TauExt,
        q: ArmVar::<N>::Q,
        dq: ArmVar::<N>::Dq,
        q_true: ArmVar::<N>::QTrue,
        dq_true: ArmVar::<N>::DqTrue,
        der_q: ArmVar::<N>::DerQ,
        der_dq: ArmVar::<N>::DerDq,
    };
}

/// The inputs `tau`, `tau_ext`.
fn inputs<const N: usize>(values: &Values) -> (SVector<f64, N>, SVector<f64, N>) {
    (
        SVector::from(values.get_array(ArmVar::<N>::Tau)),
        SVector::from(values.get_array(ArmVar::<N>::TauExt)),
    )
}

/// Version of this model's part of the serialized state.
const STATE_VERSION: u32 = 2;

impl<const N: usize, const D: usize> RobotArm<N, D> {
    fn with_description(description: Option<RobotDescription>) -> Self {
        Self {
            tool: description
                .as_ref()
                .map_or(Se3::IDENTITY, |d| d.tool.placement),
            description,
            plant: None,
            tolerance: None,
            restored: None,
            pending: None,
            contact_reported: false,
            exchange: false,
            sides: [0; N],
            ws: Workspace::default(),
            dws: DerivativesWorkspace::default(),
        }
    }

    /// The chain and plant parameters the variables describe.
    fn plant_from(&self, v: &Values) -> Result<(Chain<N>, RobotPlantParams<N>), String> {
        type V<const N: usize> = ArmVar<N>;
        let desc = self
            .description
            .as_ref()
            .ok_or("this plant was built without a robot description")?;
        let chain = plant_chain(
            desc,
            &v.get_array(V::<N>::Armature),
            &v.get_array(V::<N>::Viscous),
            &v.get_array(V::<N>::Coulomb),
            v.get(V::<N>::PayloadMass),
            v.get_array(V::<N>::PayloadCom),
        )?;
        check_step_bounds(v.get(V::<N>::MaxStep), v.get(V::<N>::DopriMaxStep))?;
        let rel_tol = v.get(V::<N>::RelTol);
        let rtol = self.tolerance.map_or(rel_tol, |t| t.min(rel_tol));
        let params = RobotPlantParams {
            q0: v.get_array(V::<N>::Q0),
            dq0: v.get_array(V::<N>::Dq0),
            disturbance: JointDisturbance {
                kind: selected(v, V::<N>::DisturbanceSel, JointDisturbanceKind::PaperStyle),
                scale: v.get(V::<N>::DisturbanceScale),
                amplitude: v.get_array(V::<N>::DisturbanceAmplitude),
                frequency: v.get_array(V::<N>::DisturbanceFrequency),
                phase: v.get_array(V::<N>::DisturbancePhase),
                ripple: v.get_array(V::<N>::DisturbanceRipple),
            },
            noise_q: v.get(V::<N>::NoiseQ),
            noise_dq: v.get(V::<N>::NoiseDq),
            // Any Integer names a sequence; negative seeds are as good as positive ones.
            seed: i64::from(v.get_int(V::<N>::Seed)) as u64,
            integrator: match selected(v, V::<N>::IntegratorSel, DEFAULT_KIND) {
                IntegratorKind::DormandPrince54 => Integrator::DormandPrince54 {
                    rtol,
                    atol: v.get(V::<N>::AbsTol),
                    max_step: v.get(V::<N>::DopriMaxStep),
                },
                IntegratorKind::Rk4 => Integrator::Rk4 {
                    max_step: v.get(V::<N>::MaxStep),
                },
            },
            coulomb_velocity: v.get(V::<N>::CoulombVelocity),
            stops: JointStops {
                enabled: v.get_bool(V::<N>::JointStopsOn),
                lower: core::array::from_fn(|i| desc.joints[i].lower),
                upper: core::array::from_fn(|i| desc.joints[i].upper),
                stiffness: v.get_array(V::<N>::LimitStiffness),
                damping: v.get_array(V::<N>::LimitDamping),
            },
            drives: Drives {
                torque_limit: v.get_array(V::<N>::DriveTorqueLimit),
                time_constant: v.get_array(V::<N>::ActuatorTimeConstant),
                encoder_resolution: v.get_array(V::<N>::EncoderResolution),
            },
        };
        Ok((chain, params))
    }

    /// Rebuilds the plant after `load_state`, from the values restored with it.
    fn apply_restored(&mut self, v: &Values) {
        let Some(r) = self.restored.take() else {
            return;
        };
        let rebuilt = self.plant_from(v).and_then(|(chain, params)| {
            let mut p = RobotPlant::new(chain, params, r.state.t)?;
            p.set_state(r.state)?;
            p.set_drive_state(r.drive)?;
            Ok(p)
        });
        match rebuilt {
            Ok(p) => {
                self.sides = p.at_limit();
                self.plant = Some(p);
                self.pending = None;
            }
            Err(e) => self.pending = Some(format!("restoring the plant failed: {e}")),
        }
    }
}

const ROBOT_ARM_DOC: &str = "\
The simulated arm of the robot described in resources/ (N joints): \
M(q) q'' = tau + tau_ext + tau_d(t) - C(q, q') q' - G(q) - F(q'), with M, C, G the \
description's rigid-body model (articulated-body algorithm for q''), the armature added to \
M_ii and the friction F_i = viscous_i q'_i + coulomb_i tanh(q'_i / coulomb_velocity) \
(coulomb_velocity = 0: sign(q'_i)). armature, viscous and coulomb replace the description's \
values and start from them; payload_mass is a point mass at payload_com in the last joint \
frame (default 0: no payload). With all of them zero the plant is the description's \
rigid-body model. Gravity is the description's.

Disturbance (disturbance = paper_style, the default): tau_d,i = disturbance_scale \
(A_i sin(omega_i t + phi_i) + B_i sin 200 pi t), the form of the paper's Section 5.2 on every \
joint, with defaults A_i = 5 % of the joint's effort limit, omega_i = 1, 2, 1, ... rad/s, \
phi_i = 0, pi/2, 0, ... rad, B_i = A_i / 16; evaluated at every stage of the integrator.

Initial state: q0 defaults to the middle of each joint's range (0 for an unbounded joint), \
the reference trajectory's offset; dq0 = 0. Inputs, outputs, noise, integrators, tolerances \
and failures are as in the TwoLinkArm FMU: inputs held over each communication step (no \
direct feedthrough); adaptive dopri54 (the default: rel_tol 3e-9, abs_tol 3e-11, \
dopri_max_step 1e-3 s) or rk4 with ceil(h / max_step) sub-steps (max_step 1e-4 s); q, dq = true state + uniform noise drawn once per communication point from \
seed; a step that fails leaves the state as it was and returns fmi2Error with the reason.

Joint stops (joint_stops = true, the default): beyond the description's limits [lower, upper] a unilateral spring-damper acts on the joint, tau_s = -max(0, k (q - upper) + c q') above and max(0, k (lower - q) - c q') below (limit_stiffness k, default effort limit / 2 mrad; limit_damping c, default 2 sqrt(k M_ii) at the middle of the ranges); a joint without finite limits has none. RK4 sub-steps that start at or near a stop are split to a fortieth of the contact's natural period. at_limit and limit_contacts report them. joint_stops = false is the plant without stops, bit for bit.

Drives: tau is clamped to +-drive_torque_limit (default the effort limit) and lagged, tau_drive(t0 + s) = tau_c + (tau_drive(t0) - tau_c) exp(-s / actuator_time_constant) over the step (0: ideal; tau_drive starts at 0); tau_ext acts directly. encoder_resolution r > 0 quantises the measured angle: q = r round((q_true + noise) / r).

End effector: ee_position (m) and ee_rotation (row-major) are the pose of the description's tool frame in the base frame at the true state.";

impl<const N: usize, const D: usize> FmuModel for RobotArm<N, D> {
    const IDENTIFIER: &'static str = "RobotArm";
    const DESCRIPTION: &'static str = "A serial robot arm: rigid-body dynamics with armature, friction, payload, a paper-style disturbance and sensor noise";
    const DOCUMENTATION: &'static str = ROBOT_ARM_DOC;
    const VARIABLES: &'static [VarDecl] = ArmVar::<N>::VARIABLES;
    const ENUMS: &'static [&'static EnumType] = &[&JOINT_DISTURBANCE, &INTEGRATOR];

    fn new(_values: &Values) -> Self {
        Self::with_description(None)
    }

    fn setup_experiment(&mut self, tolerance: Option<f64>, _start_time: f64) {
        self.tolerance = tolerance;
    }

    fn initialize(
        &mut self,
        time: f64,
        values: &mut Values,
        diag: &mut dyn Diagnostics,
    ) -> ModelResult {
        let (chain, params) = self.plant_from(values)?;
        note_tolerance(diag, self.tolerance, &params.integrator);
        let plant = RobotPlant::new(chain, params, time)?;
        // A run that starts in a stop contact is worth a warning: the stop acts at once.
        self.contact_reported = false;
        if params.stops.enabled {
            for (i, side) in plant.at_limit().into_iter().enumerate() {
                if side != 0 {
                    self.contact_reported = true;
                    let limit = if side > 0 {
                        params.stops.upper[i]
                    } else {
                        params.stops.lower[i]
                    };
                    diag.warning(&format!(
                        "q0[{}] = {} rad is beyond the joint's limit {limit} rad: its stop acts from the start",
                        i + 1,
                        params.q0[i]
                    ));
                }
            }
        }
        self.plant = Some(plant);
        self.restored = None;
        self.pending = None;
        Ok(())
    }

    fn update_outputs(&mut self, _time: f64, values: &mut Values) {
        self.apply_restored(values);
        let Some(p) = &self.plant else { return };
        type V<const N: usize> = ArmVar<N>;
        if self.exchange {
            values.set_array(V::<N>::Q, &p.q_true().into());
            values.set_array(V::<N>::Dq, &p.dq_true().into());
        } else {
            values.set_array(V::<N>::Q, &p.q_measured().into());
            values.set_array(V::<N>::Dq, &p.dq_measured().into());
        }
        values.set_array(V::<N>::QTrue, &p.q_true().into());
        values.set_array(V::<N>::DqTrue, &p.dq_true().into());
        values.set(V::<N>::Energy, p.energy());
        let pose = p.tool_pose(&self.tool);
        values.set_array(V::<N>::EePosition, &pose.trans.into());
        // Row-major: nalgebra stores by columns, so read the transpose's storage.
        let rows: [f64; 9] = core::array::from_fn(|k| pose.rot[(k / 3, k % 3)]);
        values.set_array(V::<N>::EeRotation, &rows);
        values.set_array(V::<N>::AtLimit, &p.at_limit().map(f64::from));
        let d = p.drive_state();
        // An Integer output: the count saturates at i32::MAX.
        values.set(
            V::<N>::LimitContacts,
            d.contacts.min(i32::MAX as u64) as f64,
        );
        if self.exchange {
            let (tau, _) = inputs::<N>(values);
            values.set_array(V::<N>::TauDrive, &p.commanded_torque(&tau));
        } else {
            values.set_array(V::<N>::TauDrive, &d.torque);
        }
    }

    fn do_step(&mut self, time: f64, h: f64, values: &mut Values) -> ModelResult {
        self.apply_restored(values);
        if let Some(e) = &self.pending {
            return Err(e.clone());
        }
        let plant = self.plant.as_mut().ok_or("the plant is not initialized")?;
        let tau = SVector::from(values.get_array(ArmVar::<N>::Tau));
        let tau_ext = SVector::from(values.get_array(ArmVar::<N>::TauExt));
        plant
            .step(time, h, tau, tau_ext)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }

    fn step_warning(&mut self, out: &mut MessageBuffer) -> bool {
        if self.contact_reported {
            return false;
        }
        let Some((t, i, side)) = self
            .plant
            .as_ref()
            .and_then(|p| p.drive_state().first_contact)
        else {
            return false;
        };
        self.contact_reported = true;
        let (which, limit) = match (&self.plant, side > 0) {
            (Some(p), true) => ("upper", p.params().stops.upper[i]),
            (Some(p), false) => ("lower", p.params().stops.lower[i]),
            (None, _) => return false,
        };
        // Formatting into the preallocated buffer allocates nothing.
        let _ = write!(
            out,
            "first joint-stop contact of the run: joint {} reached its {which} limit {limit} rad at t = {t:.6} s (at_limit and limit_contacts count the contacts; later ones are not logged)",
            i + 1
        );
        true
    }

    fn save_state(&self, w: &mut StateWriter) {
        write_head(w, STATE_VERSION, self.tolerance);
        // A state restored but not yet applied is still the state of this instance.
        let state = self
            .restored
            .map(|r| (r.state, r.drive))
            .or_else(|| self.plant.as_ref().map(|p| (*p.state(), *p.drive_state())));
        let Some((s, d)) = state else {
            w.bool(false);
            return;
        };
        w.bool(true);
        w.f64(s.t);
        for x in s.q.iter().chain(s.dq.iter()) {
            w.f64(*x);
        }
        write_noise_state(w, &s.rng, &s.noise, s.h_next);
        for x in d.torque {
            w.f64(x);
        }
        w.u64(d.contacts);
        w.bool(d.first_contact.is_some());
        let (t1, joint, side) = d.first_contact.unwrap_or((0.0, 0, 1));
        w.f64(t1);
        w.u32(joint as u32);
        w.bool(side > 0);
    }

    fn load_state(&mut self, r: &mut StateReader) -> ModelResult {
        let tolerance = read_head(r, STATE_VERSION, "robot arm")?;
        let mut fresh = Self::with_description(self.description.clone());
        fresh.tolerance = tolerance;
        fresh.exchange = self.exchange;
        if !r.bool()? {
            *self = fresh;
            return Ok(());
        }
        let t = r.f64()?;
        let mut q = SVector::<f64, N>::zeros();
        let mut dq = SVector::<f64, N>::zeros();
        for x in q.iter_mut().chain(dq.iter_mut()) {
            *x = r.f64()?;
        }
        let mut noise = [0.0; D];
        let (rng, h_next) = read_noise_state(r, &mut noise)?;
        let state = RobotPlantState {
            t,
            q,
            dq,
            rng,
            noise,
            h_next,
        };
        let finite = t.is_finite()
            && q.iter()
                .chain(dq.iter())
                .chain(noise.iter())
                .all(|x| x.is_finite())
            && h_next.is_finite()
            && h_next >= 0.0;
        if !finite {
            return Err(
                "serialized plant state holds a non-finite value or a negative step".into(),
            );
        }
        let mut torque = [0.0; N];
        for x in torque.iter_mut() {
            *x = r.f64()?;
        }
        let contacts = r.u64()?;
        let has_first = r.bool()?;
        let (t1, joint, upper) = (r.f64()?, r.u32()? as usize, r.bool()?);
        if !(torque.iter().all(|x| x.is_finite()) && t1.is_finite() && joint < N) {
            return Err("serialized drive state holds a non-finite value or a bad joint".into());
        }
        let drive = DriveState {
            torque,
            contacts,
            first_contact: has_first.then_some((t1, joint, if upper { 1 } else { -1 })),
        };
        // A state past its first contact has had it reported.
        fresh.contact_reported = drive.first_contact.is_some();
        fresh.restored = Some(Restored { state, drive });
        *self = fresh;
        Ok(())
    }

    fn enter_model_exchange(
        &mut self,
        _time: f64,
        values: &mut Values,
        diag: &mut dyn Diagnostics,
    ) -> ModelResult {
        type V<const N: usize> = ArmVar<N>;
        let plant = self.plant.as_ref().ok_or("the plant is not initialized")?;
        plant.exchange_check()?;
        for (name, v) in [
            ("noise_q", values.get(V::<N>::NoiseQ)),
            ("noise_dq", values.get(V::<N>::NoiseDq)),
        ] {
            if v > 0.0 {
                diag.warning(&format!(
                    "{name} = {v}: sensor noise acts under Co-Simulation only; under Model Exchange q and dq are the true state"
                ));
            }
        }
        if let Some(i) = (0..N).find(|&i| plant.params().drives.encoder_resolution[i] > 0.0) {
            diag.warning(&format!(
                "encoder_resolution[{}] > 0: the encoders quantise under Co-Simulation only; under Model Exchange q is the true state",
                i + 1
            ));
        }
        self.sides = plant.at_limit();
        self.exchange = true;
        Ok(())
    }

    fn continuous_states(&self, x: &mut [f64]) {
        // A state restored but not yet applied is the state of this instance.
        let state = self.restored.map(|r| r.state);
        if let Some(s) = state.as_ref().or(self.plant.as_ref().map(|p| p.state())) {
            for (o, v) in x.iter_mut().zip(s.q.iter().chain(s.dq.iter())) {
                *o = *v;
            }
        }
    }

    fn set_continuous_states(&mut self, x: &[f64]) -> ModelResult {
        if let Some(r) = self.restored.as_mut() {
            r.state.q = SVector::from_fn(|i, _| x[i]);
            r.state.dq = SVector::from_fn(|i, _| x[N + i]);
            return Ok(());
        }
        let plant = self.plant.as_mut().ok_or("the plant is not initialized")?;
        plant.set_arm_state(
            SVector::from_fn(|i, _| x[i]),
            SVector::from_fn(|i, _| x[N + i]),
        );
        Ok(())
    }

    fn derivatives(&mut self, time: f64, values: &Values, dx: &mut [f64]) -> ModelResult {
        self.apply_restored(values);
        if let Some(e) = &self.pending {
            return Err(e.clone());
        }
        let plant = self.plant.as_ref().ok_or("the plant is not initialized")?;
        let (tau, tau_ext) = inputs::<N>(values);
        let ddq = plant
            .acceleration(&mut self.ws, time, &tau, &tau_ext)
            .ok_or_else(|| {
                format!("at t = {time}, the accelerations are not finite (or the mass matrix is not positive definite)")
            })?;
        let dq = plant.dq_true();
        for i in 0..N {
            dx[i] = dq[i];
            dx[N + i] = ddq[i];
        }
        Ok(())
    }

    fn completed_integrator_step(&mut self, time: f64, _values: &mut Values) {
        if let Some(p) = self.plant.as_mut() {
            p.accept_exchange_step(time, &self.sides);
            self.sides = p.at_limit();
        }
    }

    fn jacobian_product(
        &mut self,
        time: f64,
        values: &Values,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        out: &mut [f64],
        product: Product,
    ) -> ModelResult {
        Self::REFS.check(unknowns, knowns)?;
        self.apply_restored(values);
        if let Some(e) = &self.pending {
            return Err(e.clone());
        }
        let plant = self.plant.as_ref().ok_or("the plant is not initialized")?;
        let (tau, tau_ext) = inputs::<N>(values);
        let (d, gain) = plant.acceleration_derivatives(&mut self.dws, time, &tau, &tau_ext);
        if !d.is_finite() {
            return Err(format!(
                "at t = {time}, the derivatives are not finite (the mass matrix is not positive definite)"
            ));
        }
        PlantJacobian {
            ddq_dq: &d.ddq_dq,
            ddq_ddq: &d.ddq_ddq,
            minv: &d.minv,
            command_gain: &gain,
        }
        .product(&Self::REFS, unknowns, knowns, seed, out, product)
    }
}

fn load_arm<const N: usize, const D: usize>(
    res: &Resources,
    desc: RobotDescription,
    fingerprint: String,
) -> Result<Described, String> {
    type V<const N: usize> = ArmVar<N>;
    let (armature, viscous, coulomb) = plant_defaults::<N>(&desc)?;
    let limits: [f64; N] = {
        let chain = desc.chain::<N>().map_err(|e| e.to_string())?;
        core::array::from_fn(|i| chain.links[i].effort_limit)
    };
    let d = JointDisturbance::paper_style(&limits);
    let (mid, _) = joint_motion(&desc);
    let q_mid: [f64; N] = core::array::from_fn(|i| mid[i]);
    let stops = JointStops::for_description(
        &desc,
        &desc.chain::<N>().map_err(|e| e.to_string())?,
        &q_mid,
    )?;
    let drive_limit = limits.map(|l| if l.is_finite() { l } else { DEFAULT_TAU_LIMIT });
    let starts: Vec<(usize, f64)> = each(V::<N>::Q0.first(), mid)
        .chain(each(V::<N>::Armature.first(), armature))
        .chain(each(V::<N>::Viscous.first(), viscous))
        .chain(each(V::<N>::Coulomb.first(), coulomb))
        .chain(each(V::<N>::DisturbanceAmplitude.first(), d.amplitude))
        .chain(each(V::<N>::DisturbanceFrequency.first(), d.frequency))
        .chain(each(V::<N>::DisturbancePhase.first(), d.phase))
        .chain(each(V::<N>::DisturbanceRipple.first(), d.ripple))
        .chain(each(V::<N>::LimitStiffness.first(), stops.stiffness))
        .chain(each(V::<N>::LimitDamping.first(), stops.damping))
        .chain(each(V::<N>::DriveTorqueLimit.first(), drive_limit))
        .collect();
    type Arm<const N: usize, const D: usize> = RobotArm<N, D>;
    let info = ModelInfo {
        identifier: res.manifest.get("identifier")?.to_string(),
        description: format!(
            "The {} ({N} joints): rigid-body dynamics with armature, friction, payload, a paper-style disturbance and sensor noise",
            desc.name
        ),
        documentation: robot_documentation(ROBOT_ARM_DOC, &desc),
        declarations: <Arm<N, D> as FmuModel>::VARIABLES,
        start_overrides: starts,
        enums: <Arm<N, D> as FmuModel>::ENUMS,
        fingerprint,
        element_labels: joint_names(&desc),
    };
    let values = info.start_values();
    Ok(Described {
        info,
        host: Box::new(Host::from_parts(
            Arm::<N, D>::with_description(Some(desc)),
            values,
        )),
    })
}

fn arm_family(res: &Resources) -> Result<Described, String> {
    let (desc, fingerprint) = read_description(res)?;
    dispatch_joints!(desc.dof(), load_arm(res, desc, fingerprint))
}

/// The simulated arm of a robot described in the FMU's resources.
pub const ARM_FAMILY: Family = Family {
    name: "robot-arm",
    load: arm_family,
};
