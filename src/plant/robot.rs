//! The simulated n-joint arm, independent of FMI: any serial chain ([`Chain`]) with its
//! friction and armature, a paper-style disturbance on every joint, sensor noise and the
//! integrators of the 2-link [`Plant`](super::Plant), with the same step semantics.
//!
//! One communication step `step(t, h, τ, τ_ext)` holds the applied torques over `[t, t+h]`,
//! evaluates the disturbance at the integrator's own stage times, and integrates
//!
//! ```text
//! M(q) q̈ = τ + τ_ext + τ_d(t) − C(q, q̇) q̇ − G(q) − F(q̇)
//! ```
//!
//! with the articulated-body algorithm ([`Chain::aba`]), state `x = (q, q̇)`, and the joint
//! friction `F_i = b_i q̇_i + f_c,i tanh(q̇_i / v_s)` (viscous and regularised Coulomb;
//! [`RobotPlantParams::coulomb_velocity`]).
//! Measured outputs are the true state plus uniform noise drawn once per communication
//! point (at construction, then after each successful step), so a rolled-back state
//! reproduces exactly the same outputs. A failed step leaves the state as it was.

use nalgebra::{SVector, Vector3};

use super::integrate::{MAX_STEPS_PER_CALL, rk4_substeps};
use super::stepping::{
    ArmState, DOPRI_DEFAULT_MAX_STEP, Integrator, StepError, StepFailure, StepWork, all_finite,
    check_noise, check_request, draw_noise, integrate_step,
};
use crate::dynamics::rigid_body::{
    AbaDerivatives, Chain, DerivativesWorkspace, Inertia, Se3, Workspace,
};
use crate::rng::Xoshiro256;
use crate::robots::RobotDescription;

/// Angular frequency of the disturbance's ripple term, rad/s (100 Hz, as in Section 5.2).
pub const RIPPLE_FREQUENCY: f64 = 200.0 * std::f64::consts::PI;

/// The robot plants' default integrator: adaptive Dormand–Prince 5(4) at `rtol = 3e-9`,
/// `atol = 3e-11` (rad, rad/s), steps of at most 1 ms. Chosen by accuracy and cost on the
/// benchmark motion (`benches/pinocchio/plant_integrators.py`, 1 s against SciPy's DOP853 at
/// 1e-12; docs/robots.md, "Choosing the default integrator"): the Panda 4.2e-9 rad for 11.8
/// right-hand sides per 1 ms step (RK4 at 0.1 ms, the 2-link plant's default, 1.9e-7 rad for
/// 40; dopri54 at 5e-9 is 9.2e-9 rad for 11.0, too close to the 1e-8 bound), the PUMA 560
/// 1.8e-11 rad. The 2-link plant keeps RK4 ([`Integrator::DEFAULT`]).
pub const ROBOT_INTEGRATOR_DEFAULT: Integrator = Integrator::DormandPrince54 {
    rtol: 3e-9,
    atol: 3e-11,
    max_step: DOPRI_DEFAULT_MAX_STEP,
};

/// Share of a joint's effort limit taken as the amplitude `A_i` of the default disturbance.
pub const PAPER_STYLE_AMPLITUDE_SHARE: f64 = 0.05;

/// Default velocity scale of the regularised Coulomb friction, rad/s (m/s): see
/// [`RobotPlantParams::coulomb_velocity`].
pub const COULOMB_VELOCITY_DEFAULT: f64 = 0.1;

crate::choice_enum! {
    /// The built-in disturbance torque of an n-joint arm.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
    pub enum JointDisturbanceKind {
        /// τ_d = 0.
        None => ("none", "no disturbance"),
        /// Section 5.2's form on every joint.
        #[default]
        PaperStyle => (
            "paper_style",
            "tau_d,i = scale (A_i sin(omega_i t + phi_i) + B_i sin 200 pi t), the form of Section 5.2"
        ),
    }
}

/// The paper-style disturbance generalised to N joints:
/// `τ_d,i(t) = scale · (A_i sin(ω_i t + φ_i) + B_i sin(200 π t))`, N·m (N for a prismatic
/// joint). With `A = (8, 6)`, `ω = (1, 2)`, `φ = (0, π/2)`, `B = (0.5, 0.5)` it is Section
/// 5.2's `τ_d1 = 8 sin t + 0.5 sin 200πt`, `τ_d2 = 6 cos 2t + 0.5 sin 200πt`
/// ([`JointDisturbance::section_5_2`]), up to the rounding of `sin(2t + π/2)` against `cos 2t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointDisturbance<const N: usize> {
    pub kind: JointDisturbanceKind,
    /// Factor on the whole disturbance (dimensionless).
    pub scale: f64,
    /// Amplitude `A_i` of the slow term, N·m.
    pub amplitude: [f64; N],
    /// Angular frequency `ω_i` of the slow term, rad/s.
    pub frequency: [f64; N],
    /// Phase `φ_i` of the slow term, rad.
    pub phase: [f64; N],
    /// Amplitude `B_i` of the 100 Hz ripple term, N·m.
    pub ripple: [f64; N],
}

impl<const N: usize> JointDisturbance<N> {
    /// No disturbance (every amplitude zero as well, so switching the kind on gives zero).
    pub const fn none() -> Self {
        Self {
            kind: JointDisturbanceKind::None,
            scale: 1.0,
            amplitude: [0.0; N],
            frequency: [0.0; N],
            phase: [0.0; N],
            ripple: [0.0; N],
        }
    }

    /// The default disturbance of a robot with these effort limits (N·m):
    /// `A_i = 0.05 × limit_i`, `ω_i` = 1, 2, 1, 2, … rad/s, `φ_i` = 0, π/2, 0, π/2, … (sin and
    /// cos alternating, as in Section 5.2), `B_i = A_i / 16` (the paper's 0.5 against 8).
    /// A joint without a finite positive limit gets no disturbance (`A_i = B_i = 0`): there
    /// is nothing to scale it by.
    ///
    /// Why 5 % (a choice, the paper has one arm): a share of the effort limit is the one
    /// scale every joint has (wrist joints carry almost no gravity load). The paper's own
    /// proportions do not transfer: its 8 N·m is a quarter of its arm's largest gravity
    /// torque (31 N·m) and 23 % of the 35 N·m limit of Section 5.4; on the Panda's shoulder,
    /// which needs up to 58 % of its 87 N·m to hold the arm, that leaves a fifth of the range
    /// for tracking, and 8 % of the limit would still be large. At 5 % (peak `A_i + B_i` ≈
    /// 5.3 % of the limit) gravity and disturbance together take at most 64 % of any drive
    /// of the shipped arms, and the disturbance stays of the order of the joints' friction
    /// (the PUMA 560's Coulomb friction is 2.6 % to 27 % of its limits).
    pub fn paper_style(effort_limits: &[f64; N]) -> Self {
        let amplitude: [f64; N] = core::array::from_fn(|i| {
            let l = effort_limits[i];
            if l.is_finite() && l > 0.0 {
                PAPER_STYLE_AMPLITUDE_SHARE * l
            } else {
                0.0
            }
        });
        Self {
            kind: JointDisturbanceKind::PaperStyle,
            scale: 1.0,
            amplitude,
            frequency: core::array::from_fn(|i| if i % 2 == 0 { 1.0 } else { 2.0 }),
            phase: core::array::from_fn(|i| {
                if i % 2 == 0 {
                    0.0
                } else {
                    std::f64::consts::FRAC_PI_2
                }
            }),
            ripple: core::array::from_fn(|i| amplitude[i] / 16.0),
        }
    }

    /// τ_d at time `t`, N·m.
    pub fn torque(&self, t: f64) -> SVector<f64, N> {
        match self.kind {
            JointDisturbanceKind::None => SVector::zeros(),
            JointDisturbanceKind::PaperStyle => {
                let r = (RIPPLE_FREQUENCY * t).sin();
                // Joints with the same frequency and phase (bit for bit) share one sine: the
                // default alternates two pairs, so 2 sines serve 7 joints, the same values.
                let mut slow = [0.0; N];
                for i in 0..N {
                    let (w, p) = (self.frequency[i].to_bits(), self.phase[i].to_bits());
                    slow[i] = match (0..i)
                        .find(|&j| self.frequency[j].to_bits() == w && self.phase[j].to_bits() == p)
                    {
                        Some(j) => slow[j],
                        None => (self.frequency[i] * t + self.phase[i]).sin(),
                    };
                }
                SVector::<f64, N>::from_fn(|i, _| {
                    self.scale * (self.amplitude[i] * slow[i] + self.ripple[i] * r)
                })
            }
        }
    }

    /// Rejects a non-finite number, naming it (`disturbance_amplitude[i]` etc., 1-based).
    pub fn validate(&self) -> Result<(), String> {
        if !self.scale.is_finite() {
            return Err(format!(
                "disturbance_scale = {} is invalid: it must be finite",
                self.scale
            ));
        }
        let fields = [
            ("disturbance_amplitude", &self.amplitude, "N.m"),
            ("disturbance_frequency", &self.frequency, "rad/s"),
            ("disturbance_phase", &self.phase, "rad"),
            ("disturbance_ripple", &self.ripple, "N.m"),
        ];
        for (name, values, unit) in fields {
            if let Some(i) = values.iter().position(|v| !v.is_finite()) {
                return Err(format!(
                    "{name}[{}] = {} {unit} is invalid: it must be finite",
                    i + 1,
                    values[i]
                ));
            }
        }
        Ok(())
    }
}

impl JointDisturbance<2> {
    /// Section 5.2's disturbance as a joint disturbance.
    pub const fn section_5_2() -> Self {
        Self {
            kind: JointDisturbanceKind::PaperStyle,
            scale: 1.0,
            amplitude: [8.0, 6.0],
            frequency: [1.0, 2.0],
            phase: [0.0, std::f64::consts::FRAC_PI_2],
            ripple: [0.5, 0.5],
        }
    }
}

/// Everything that defines a run of a [`RobotPlant`] besides its chain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotPlantParams<const N: usize> {
    /// Initial joint positions, rad (m for a prismatic joint).
    pub q0: [f64; N],
    /// Initial joint velocities, rad/s (m/s).
    pub dq0: [f64; N],
    pub disturbance: JointDisturbance<N>,
    /// Amplitude `a` of the uniform noise in [-a, a] added to each measured position, rad.
    pub noise_q: f64,
    /// Amplitude of the uniform noise added to each measured velocity, rad/s.
    pub noise_dq: f64,
    /// Seed of the noise generator.
    pub seed: u64,
    pub integrator: Integrator,
    /// Velocity scale `v_s` of the Coulomb friction, rad/s (m/s): the plant applies
    /// `f_c tanh(q̇ / v_s)` instead of `f_c sign(q̇)`. A discontinuous friction has no
    /// classical solution while a joint sticks (|load| below `f_c` at `q̇ = 0`): the adaptive
    /// integrator then shrinks its step without end and fails, and RK4 chatters. The smooth
    /// law cannot hold a joint at rest: a load of a fraction `r < 1` of the Coulomb level
    /// makes it creep at `v_s atanh(r)`. The default, 0.1 rad/s, is the order of the
    /// Panda's identified friction, `(A/2) tanh(k q̇ / 2)` with `2/k` from 0.12 to 0.39 rad/s
    /// (Gaz et al. 2019, the source of its description, which keeps only `A/2`). The law's
    /// stiffness is `f_c / (J v_s)` for a joint inertia `J`: at most 830 1/s for the shipped
    /// arms at the default, well inside RK4's stability at 1e-4 s; a smaller `v_s` costs
    /// RK4 accuracy (Panda, 1 s of `benches/robot_plant.rs`: 2e-7 rad at 0.1 rad/s, 6e-5 rad
    /// at 0.01 rad/s). `0` applies `sign(q̇)` exactly, as [`Chain::forward_dynamics`] does.
    pub coulomb_velocity: f64,
    /// The joint stops ([`JointStops::none`]: none, today's plant).
    pub stops: JointStops<N>,
    /// The drives and encoders ([`Drives::ideal`]: ideal, today's plant).
    pub drives: Drives<N>,
}

impl<const N: usize> RobotPlantParams<N> {
    /// At rest at `q = 0`, the given disturbance, no noise, seed 0, the robot plants' default
    /// integrator ([`ROBOT_INTEGRATOR_DEFAULT`]), Coulomb friction regularised at
    /// [`COULOMB_VELOCITY_DEFAULT`].
    pub const fn at_rest(disturbance: JointDisturbance<N>) -> Self {
        Self {
            q0: [0.0; N],
            dq0: [0.0; N],
            disturbance,
            noise_q: 0.0,
            noise_dq: 0.0,
            seed: 0,
            integrator: ROBOT_INTEGRATOR_DEFAULT,
            coulomb_velocity: COULOMB_VELOCITY_DEFAULT,
            stops: JointStops::none(),
            drives: Drives::ideal(),
        }
    }

    /// The defaults for a chain: at rest at `q = 0`, its paper-style disturbance
    /// ([`JointDisturbance::paper_style`] of its effort limits), no noise, dopri54
    /// ([`ROBOT_INTEGRATOR_DEFAULT`]), no joint stops and ideal drives (the FMU's defaults
    /// add both: [`JointStops::for_description`], [`Drives::for_chain`]).
    pub fn for_chain(chain: &Chain<N>) -> Self {
        let limits: [f64; N] = core::array::from_fn(|i| chain.links[i].effort_limit);
        Self::at_rest(JointDisturbance::paper_style(&limits))
    }

    /// Rejects parameters the plant cannot run with, naming the parameter and the reason.
    pub fn validate(&self) -> Result<(), String> {
        for (name, values) in [("q0", &self.q0), ("dq0", &self.dq0)] {
            if let Some(i) = values.iter().position(|v| !v.is_finite()) {
                return Err(format!(
                    "{name}[{}] = {} is invalid: it must be finite",
                    i + 1,
                    values[i]
                ));
            }
        }
        self.disturbance.validate()?;
        check_noise("noise_q", self.noise_q)?;
        check_noise("noise_dq", self.noise_dq)?;
        let v = self.coulomb_velocity;
        if !(v.is_finite() && v >= 0.0) {
            return Err(format!(
                "coulomb_velocity = {v} rad/s is invalid: it must be finite and >= 0"
            ));
        }
        self.stops.validate()?;
        self.drives.validate()?;
        self.integrator.validate()
    }
}

/// Penetration at which a default stop balances the drive's full torque, rad (m):
/// [`JointStops::for_description`] sets `k_i = effort_i / LIMIT_PENETRATION`.
pub const LIMIT_PENETRATION: f64 = 2e-3;

/// Stiffness of a default stop on a joint whose description gives no finite positive effort
/// limit, N·m/rad (N/m): the stiffness of a 200 N·m drive's stop.
pub const LIMIT_STIFFNESS_NO_EFFORT: f64 = 1e5;

/// Sub-steps per natural period of the stiffest stop contact while a joint is at or near its
/// stop (see [`RobotPlant::step`]).
pub const CONTACT_STEPS_PER_PERIOD: f64 = 40.0;

/// Hard joint stops: beyond `[lower_i, upper_i]` a unilateral spring-damper acts on joint i,
/// `τ_s,i = −max(0, k_i (q_i − upper_i) + c_i q̇_i)` above the range and
/// `τ_s,i = max(0, k_i (lower_i − q_i) − c_i q̇_i)` below it (zero inside): the stop pushes
/// out and never pulls the joint in. A joint with an infinite limit has no stop on that side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointStops<const N: usize> {
    /// Whether the stops act (false: today's plant, bit for bit).
    pub enabled: bool,
    /// Lower position limit of each joint, rad (m); `−∞` for none.
    pub lower: [f64; N],
    /// Upper position limit of each joint, rad (m); `∞` for none.
    pub upper: [f64; N],
    /// Stiffness `k_i` of each stop, N·m/rad (N/m for a prismatic joint).
    pub stiffness: [f64; N],
    /// Damping `c_i` of each stop, N·m·s/rad (N·s/m).
    pub damping: [f64; N],
}

impl<const N: usize> JointStops<N> {
    /// No stops.
    pub const fn none() -> Self {
        Self {
            enabled: false,
            lower: [f64::NEG_INFINITY; N],
            upper: [f64::INFINITY; N],
            stiffness: [0.0; N],
            damping: [0.0; N],
        }
    }

    /// The default stops of a description: its limits, `k_i = effort_i / LIMIT_PENETRATION`
    /// (the full drive torque holds a joint 2 mrad into its stop;
    /// [`LIMIT_STIFFNESS_NO_EFFORT`] without an effort limit) and the critical damping
    /// `c_i = 2 sqrt(k_i M_ii(q_mid))` of the joint's inertia (armature included) with the
    /// other joints locked at `q_mid` (the FMU's default `q0`, the middle of every range).
    pub fn for_description(
        desc: &RobotDescription,
        chain: &Chain<N>,
        q_mid: &[f64; N],
    ) -> Result<Self, String> {
        if desc.joints.len() != N {
            return Err(format!(
                "robot {}: {} joints where {N} are expected",
                desc.name,
                desc.joints.len()
            ));
        }
        let m = chain.crba_world(&mut Workspace::default(), &SVector::from(*q_mid));
        let stiffness: [f64; N] = core::array::from_fn(|i| {
            let e = chain.links[i].effort_limit;
            if e.is_finite() && e > 0.0 {
                e / LIMIT_PENETRATION
            } else {
                LIMIT_STIFFNESS_NO_EFFORT
            }
        });
        Ok(Self {
            enabled: true,
            lower: core::array::from_fn(|i| desc.joints[i].lower),
            upper: core::array::from_fn(|i| desc.joints[i].upper),
            damping: core::array::from_fn(|i| 2.0 * (stiffness[i] * m[(i, i)].max(0.0)).sqrt()),
            stiffness,
        })
    }

    /// Rejects limits with `lower ≥ upper` (or NaN) and a negative or non-finite stiffness
    /// or damping, naming the joint (1-based).
    pub fn validate(&self) -> Result<(), String> {
        for i in 0..N {
            let (lo, up) = (self.lower[i], self.upper[i]);
            if lo.is_nan() || up.is_nan() || lo >= up {
                return Err(format!(
                    "joint {}: lower limit {lo} is not below upper limit {up}",
                    i + 1
                ));
            }
            for (name, v, unit) in [
                ("limit_stiffness", self.stiffness[i], "N.m/rad"),
                ("limit_damping", self.damping[i], "N.m.s/rad"),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(format!(
                        "{name}[{}] = {v} {unit} is invalid: it must be finite and >= 0",
                        i + 1
                    ));
                }
            }
        }
        Ok(())
    }

    /// Which side of its range joint `i` is on: −1 below `lower`, +1 above `upper`, 0 inside
    /// (whether or not the stops act).
    pub fn side(&self, i: usize, q: f64) -> i32 {
        if q > self.upper[i] {
            1
        } else if q < self.lower[i] {
            -1
        } else {
            0
        }
    }

    /// The stop torque on joint `i` at `(q, q̇)`, N·m (N).
    #[inline]
    pub fn torque(&self, i: usize, q: f64, dq: f64) -> f64 {
        let (k, c) = (self.stiffness[i], self.damping[i]);
        if q > self.upper[i] {
            -(k * (q - self.upper[i]) + c * dq).max(0.0)
        } else if q < self.lower[i] {
            (k * (self.lower[i] - q) - c * dq).max(0.0)
        } else {
            0.0
        }
    }

    /// Elastic energy stored in the stops at `q`, J: `½ k_i δ_i²`.
    pub fn energy(&self, q: &SVector<f64, N>) -> f64 {
        (0..N)
            .map(|i| {
                let d = if q[i] > self.upper[i] {
                    q[i] - self.upper[i]
                } else if q[i] < self.lower[i] {
                    self.lower[i] - q[i]
                } else {
                    0.0
                };
                0.5 * self.stiffness[i] * d * d
            })
            .sum()
    }

    /// Whether joint `i` has a stop that acts.
    fn acts(&self, i: usize) -> bool {
        self.enabled && (self.lower[i].is_finite() || self.upper[i].is_finite())
    }
}

/// The drives and sensors of each joint: the drive's torque limit, its first-order torque lag
/// and the encoder's resolution.
///
/// The command `τ_i` of a communication step is clamped to `±L_i`, `τ_c,i = clamp(τ_i, −L_i,
/// L_i)`, and the drive's torque follows it with the lag `T_i τ̇_a = τ_c − τ_a`, held over the
/// step in closed form: `τ_a(t + s) = τ_c + (τ_a(t) − τ_c) e^{−s/T_i}` (`T_i = 0`: `τ_a = τ_c`).
/// Being a convex combination of values within `±L_i`, `τ_a` never exceeds the limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drives<const N: usize> {
    /// Largest torque `L_i` the drive of joint i applies, N·m (N); `∞` for none.
    pub torque_limit: [f64; N],
    /// Time constant `T_i` of the drive's torque lag, s (0: ideal).
    pub time_constant: [f64; N],
    /// Encoder resolution `r_i`, rad (m): the measured position is `r_i round(x / r_i)` of
    /// the true position plus noise `x` (0: not quantised).
    pub encoder_resolution: [f64; N],
}

impl<const N: usize> Drives<N> {
    /// Ideal drives and encoders: no torque limit, no lag, no quantisation.
    pub const fn ideal() -> Self {
        Self {
            torque_limit: [f64::INFINITY; N],
            time_constant: [0.0; N],
            encoder_resolution: [0.0; N],
        }
    }

    /// The FMU's defaults: the chain's effort limits (none where it gives none), no lag, no
    /// quantisation.
    pub fn for_chain(chain: &Chain<N>) -> Self {
        Self {
            torque_limit: core::array::from_fn(|i| chain.links[i].effort_limit),
            ..Self::ideal()
        }
    }

    /// Rejects a negative or NaN limit, and a negative or non-finite time constant or
    /// resolution, naming it (1-based).
    pub fn validate(&self) -> Result<(), String> {
        for i in 0..N {
            let l = self.torque_limit[i];
            if l.is_nan() || l < 0.0 {
                return Err(format!(
                    "drive_torque_limit[{}] = {l} N.m is invalid: it must be >= 0",
                    i + 1
                ));
            }
            for (name, v, unit) in [
                ("actuator_time_constant", self.time_constant[i], "s"),
                ("encoder_resolution", self.encoder_resolution[i], "rad"),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(format!(
                        "{name}[{}] = {v} {unit} is invalid: it must be finite and >= 0",
                        i + 1
                    ));
                }
            }
        }
        Ok(())
    }

    /// The drive torque `s` seconds into a step that started at `start` with the clamped
    /// command `command` held.
    #[inline]
    fn torque(&self, i: usize, start: f64, command: f64, s: f64) -> f64 {
        let t = self.time_constant[i];
        if t > 0.0 {
            command + (start - command) * (-s / t).exp()
        } else {
            command
        }
    }

    /// The clamped command of joint `i`.
    #[inline]
    fn clamp(&self, i: usize, tau: f64) -> f64 {
        let l = self.torque_limit[i];
        tau.clamp(-l, l)
    }
}

/// The plant's state beyond the arm's ([`RobotPlantState`]): what a saved FMU state holds as
/// well.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveState<const N: usize> {
    /// The drives' torques `τ_a` at the state's time, N·m (N).
    pub torque: [f64; N],
    /// Number of stop contacts so far: a joint entering its stop counts once.
    pub contacts: u64,
    /// The first contact of the run: time (s), joint (0-based), side (−1, +1).
    pub first_contact: Option<(f64, usize, i32)>,
}

impl<const N: usize> DriveState<N> {
    /// At rest: no torque, no contact.
    pub const fn initial() -> Self {
        Self {
            torque: [0.0; N],
            contacts: 0,
            first_contact: None,
        }
    }
}

/// The n-joint plant's complete internal state (what a saved FMU state must hold), `D = 2N`.
pub type RobotPlantState<const N: usize, const D: usize> = ArmState<N, D>;

/// The simulated n-joint arm; `D` must be `2 N` (checked when the code is compiled).
///
/// ```
/// use astsmc_fmu::plant::robot::{RobotPlant, RobotPlantParams, plant_chain, plant_defaults};
/// use astsmc_fmu::robots::Builtin;
///
/// let desc = Builtin::Puma560.description().unwrap();
/// let (armature, viscous, coulomb) = plant_defaults::<6>(&desc).unwrap();
/// let chain = plant_chain(&desc, &armature, &viscous, &coulomb, 0.0, [0.0; 3]).unwrap();
/// let params = RobotPlantParams::for_chain(&chain);
/// let mut plant = RobotPlant::<6, 12>::new(chain, params, 0.0).unwrap();
/// let hold = plant.chain().gravity_torque(&mut Default::default(), &plant.q_true());
/// plant.step(0.0, 1e-3, hold, nalgebra::SVector::zeros()).unwrap();
/// ```
///
/// A state size other than `2 N` does not build:
///
/// ```compile_fail
/// use astsmc_fmu::plant::robot::{RobotPlant, RobotPlantParams};
/// use astsmc_fmu::robots::Builtin;
///
/// let chain = Builtin::TwoLink.description().unwrap().chain::<2>().unwrap();
/// let params = RobotPlantParams::for_chain(&chain);
/// let _ = RobotPlant::<2, 3>::new(chain, params, 0.0);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct RobotPlant<const N: usize, const D: usize> {
    chain: Chain<N>,
    params: RobotPlantParams<N>,
    state: RobotPlantState<N, D>,
    drive: DriveState<N>,
    /// Longest RK4 sub-step (and dopri54 step) while a joint is at or near an acting stop,
    /// s (`∞`: no stop acts); see [`RobotPlant::step`].
    contact_step: f64,
}

impl<const N: usize, const D: usize> RobotPlant<N, D> {
    /// A plant of `chain` at time `t0` in its initial state, after validating `params` and
    /// the chain's friction, armature and mass matrix at `q0`. The first noise sample (for
    /// the outputs at `t0`) is drawn here.
    pub fn new(chain: Chain<N>, params: RobotPlantParams<N>, t0: f64) -> Result<Self, String> {
        const { assert!(D == 2 * N, "RobotPlant<N, D> needs D = 2 N") };
        params.validate()?;
        check_chain(&chain)?;
        if !t0.is_finite() {
            return Err(format!("start time {t0} s is not finite"));
        }
        let q0 = SVector::<f64, N>::from(params.q0);
        let mut ws = Workspace::<N>::default();
        let m = chain.crba_world(&mut ws, &q0);
        if m.cholesky().is_none() {
            return Err(format!(
                "the mass matrix at q0 = {:?} is not positive definite (diagonal {:?})",
                params.q0,
                m.diagonal().as_slice()
            ));
        }
        let contact_step = contact_step_bound(&params.stops, &m);
        let mut rng = Xoshiro256::from_seed(params.seed);
        let noise = draw_noise(&mut rng, params.noise_q, params.noise_dq);
        Ok(Self {
            drive: DriveState::initial(),
            contact_step,
            chain,
            state: RobotPlantState {
                t: t0,
                q: q0,
                dq: SVector::from(params.dq0),
                rng,
                noise,
                h_next: 0.0,
            },
            params,
        })
    }

    pub fn chain(&self) -> &Chain<N> {
        &self.chain
    }

    pub fn params(&self) -> &RobotPlantParams<N> {
        &self.params
    }

    pub fn state(&self) -> &RobotPlantState<N, D> {
        &self.state
    }

    /// Replaces the internal state (e.g. from a saved FMU state). Rejects a non-finite
    /// value, a negative step and the all-zero generator state (which outputs only zeros).
    pub fn set_state(&mut self, state: RobotPlantState<N, D>) -> Result<(), String> {
        let finite = state.t.is_finite()
            && all_finite(&state.q)
            && all_finite(&state.dq)
            && state.noise.iter().all(|v| v.is_finite())
            && state.h_next.is_finite();
        if !finite || state.h_next < 0.0 {
            return Err("the plant state holds a non-finite value or a negative step".into());
        }
        if Xoshiro256::from_state(state.rng.s).is_none() {
            return Err("the plant state's noise generator is all zero".into());
        }
        self.state = state;
        Ok(())
    }

    /// The drives' torques and the stop contacts so far.
    pub fn drive_state(&self) -> &DriveState<N> {
        &self.drive
    }

    /// Replaces the drives' state (e.g. from a saved FMU state). Rejects a non-finite torque
    /// or a torque beyond its drive's limit, and a non-finite first-contact time.
    pub fn set_drive_state(&mut self, d: DriveState<N>) -> Result<(), String> {
        let limits = &self.params.drives.torque_limit;
        if let Some(i) =
            (0..N).find(|&i| !(d.torque[i].is_finite() && d.torque[i].abs() <= limits[i]))
        {
            return Err(format!(
                "the drive state's torque {} N.m of joint {} is not finite or beyond the drive's limit",
                d.torque[i],
                i + 1
            ));
        }
        if let Some((t, i, side)) = d.first_contact
            && !(t.is_finite() && i < N && (side == 1 || side == -1))
        {
            return Err("the drive state's first contact is invalid".into());
        }
        self.drive = d;
        Ok(())
    }

    /// Which side of its range each joint's true position is on: −1 below the lower limit,
    /// +1 above the upper one, 0 inside.
    pub fn at_limit(&self) -> [i32; N] {
        core::array::from_fn(|i| self.params.stops.side(i, self.state.q[i]))
    }

    /// The pose of the tool frame `tool` (its placement in the last joint frame) at the true
    /// state, in the base frame.
    pub fn tool_pose(&self, tool: &Se3) -> Se3 {
        self.chain
            .tool_pose(&mut Workspace::default(), &self.state.q, tool)
    }

    /// True joint positions, rad (m).
    pub fn q_true(&self) -> SVector<f64, N> {
        self.state.q
    }

    /// True joint velocities, rad/s (m/s).
    pub fn dq_true(&self) -> SVector<f64, N> {
        self.state.dq
    }

    /// Measured positions: true positions plus this communication point's noise, then
    /// quantised to the encoder's resolution `r` where it is positive (`r round(x / r)`).
    pub fn q_measured(&self) -> SVector<f64, N> {
        let res = &self.params.drives.encoder_resolution;
        SVector::<f64, N>::from_fn(|i, _| {
            let x = self.state.q[i] + self.state.noise[i];
            if res[i] > 0.0 {
                res[i] * (x / res[i]).round()
            } else {
                x
            }
        })
    }

    /// Measured velocities: true velocities plus this communication point's noise.
    pub fn dq_measured(&self) -> SVector<f64, N> {
        self.state.dq + SVector::<f64, N>::from_fn(|i, _| self.state.noise[N + i])
    }

    /// Kinetic plus potential energy of the true state, J (armature included in the kinetic
    /// energy; the potential is zero with every centre of mass at the base origin's height),
    /// plus the elastic energy of the acting stops.
    pub fn energy(&self) -> f64 {
        let mut ws = Workspace::<N>::default();
        let e = self
            .chain
            .kinetic_energy(&mut ws, &self.state.q, &self.state.dq)
            + self.chain.potential_energy(&mut ws, &self.state.q);
        if self.params.stops.enabled {
            e + self.params.stops.energy(&self.state.q)
        } else {
            e
        }
    }

    // ----- Model Exchange: the right-hand side as a function of (t, q, q̇, τ, τ_ext) ------
    //
    // Under Model Exchange the importer integrates `(q, q̇)` and the drives are ideal (no
    // lag: [`RobotPlant::exchange_check`]); the command is clamped to the drive's limit, the
    // disturbance is a function of time, the friction is [`Chain::plant_friction`] and the
    // stops act as under Co-Simulation. Noise and encoder quantisation are measurement
    // effects of the communication points and do not exist here.

    /// Why this plant cannot be integrated by an importer, if it cannot: a drive lag (its
    /// state is integrated in closed form over each communication step, Co-Simulation only).
    pub fn exchange_check(&self) -> Result<(), String> {
        match (0..N).find(|&i| self.params.drives.time_constant[i] > 0.0) {
            Some(i) => Err(format!(
                "actuator_time_constant[{}] = {} s: the drive lag acts under Co-Simulation only; set it to 0 for Model Exchange",
                i + 1,
                self.params.drives.time_constant[i]
            )),
            None => Ok(()),
        }
    }

    /// Sets the true state `(q, q̇)` an importer's integrator proposes (finite values,
    /// checked by the caller); time, noise, drives and generator are left alone.
    pub fn set_arm_state(&mut self, q: SVector<f64, N>, dq: SVector<f64, N>) {
        self.state.q = q;
        self.state.dq = dq;
    }

    /// The command `tau` clamped to the drives' limits (the drives' torque without lag).
    pub fn commanded_torque(&self, tau: &SVector<f64, N>) -> [f64; N] {
        core::array::from_fn(|i| self.params.drives.clamp(i, tau[i]))
    }

    /// The whole torque on the joints at time `t` and the true state, before friction:
    /// `clamp(τ) + τ_ext + τ_d(t) + τ_stops(q, q̇)`, N·m (N).
    pub fn applied_torque(
        &self,
        t: f64,
        tau: &SVector<f64, N>,
        tau_ext: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        let stops = &self.params.stops;
        let command = self.commanded_torque(tau);
        let dist = self.params.disturbance.torque(t);
        let (q, dq) = (&self.state.q, &self.state.dq);
        SVector::<f64, N>::from_fn(|i, _| {
            let mut b = command[i] + tau_ext[i] + dist[i];
            if stops.acts(i) && stops.side(i, q[i]) != 0 {
                b += stops.torque(i, q[i], dq[i]);
            }
            b
        })
    }

    /// `q̈` at time `t` and the true state (the Model Exchange right-hand side); `None` for a
    /// vanishing articulated inertia or a non-finite result.
    pub fn acceleration(
        &self,
        ws: &mut Workspace<N>,
        t: f64,
        tau: &SVector<f64, N>,
        tau_ext: &SVector<f64, N>,
    ) -> Option<SVector<f64, N>> {
        let applied = self.applied_torque(t, tau, tau_ext);
        let (q, dq) = (&self.state.q, &self.state.dq);
        self.chain
            .plant_forward_dynamics(ws, q, dq, &applied, self.params.coulomb_velocity)
            .filter(|a| a.iter().all(|x| x.is_finite()))
    }

    /// [`RobotPlant::acceleration`] and its analytical derivatives
    /// ([`Chain::aba_derivatives`]), the stops' spring and damper included
    /// (`∂q̈/∂q += M⁻¹ ∂τ_s/∂q`, `∂q̈/∂q̇ += M⁻¹ ∂τ_s/∂q̇`, diagonal), and the gain of each
    /// command through its drive (1 inside the limit, 0 where it is clamped): `∂q̈/∂τ =
    /// M⁻¹ diag(gain)`, `∂q̈/∂τ_ext = M⁻¹`.
    pub fn acceleration_derivatives(
        &self,
        ws: &mut DerivativesWorkspace<N>,
        t: f64,
        tau: &SVector<f64, N>,
        tau_ext: &SVector<f64, N>,
    ) -> (AbaDerivatives<N>, [f64; N]) {
        let applied = self.applied_torque(t, tau, tau_ext);
        let (q, dq) = (&self.state.q, &self.state.dq);
        let mut d = self
            .chain
            .aba_derivatives(ws, q, dq, &applied, self.params.coulomb_velocity);
        let stops = &self.params.stops;
        for j in 0..N {
            if stops.acts(j) && stops.torque(j, q[j], dq[j]) != 0.0 {
                // τ_s = −(k δ + c q̇) above, k δ' − c q̇ below: slope −k in q, −c in q̇.
                let (k, c) = (stops.stiffness[j], stops.damping[j]);
                for i in 0..N {
                    d.ddq_dq[(i, j)] -= d.minv[(i, j)] * k;
                    d.ddq_ddq[(i, j)] -= d.minv[(i, j)] * c;
                }
            }
        }
        let gain = core::array::from_fn(|i| {
            let l = self.params.drives.torque_limit[i];
            if tau[i].abs() < l { 1.0 } else { 0.0 }
        });
        (d, gain)
    }

    /// An importer's accepted step at time `t`: the state's time, and a contact for each
    /// joint inside its range at the last accepted step (`previous`, [`RobotPlant::at_limit`]
    /// then) and beyond it now.
    pub fn accept_exchange_step(&mut self, t: f64, previous: &[i32; N]) {
        self.state.t = t;
        let now = self.at_limit();
        for i in 0..N {
            if self.params.stops.acts(i) && previous[i] == 0 && now[i] != 0 {
                self.drive.contacts += 1;
                if self.drive.first_contact.is_none() {
                    self.drive.first_contact = Some((t, i, now[i]));
                }
            }
        }
    }

    /// Advances from `t` to `t + h` with the command `tau` and `tau_ext` held constant over
    /// the step. The drives clamp `tau` to their limits and lag it ([`Drives`]); `tau_ext`
    /// acts directly. On failure the state is unchanged and the error says when and why.
    ///
    /// With acting stops ([`JointStops`]), RK4 takes its `ceil(h / max_step)` sub-steps one
    /// at a time, and a sub-step that starts with a joint at its stop or near enough to reach
    /// it (within twice the distance its velocity and acceleration cover in the sub-step) is
    /// split into pieces of at most `contact_step`: the contact's natural period
    /// `2π sqrt(J_i / k_i)` over [`CONTACT_STEPS_PER_PERIOD`] and `J_i / c_i`, for the
    /// joint's articulated inertia `J_i` at `q0`, the smallest over the acting stops. A
    /// sub-step that enters or leaves a stop is redone in two, split where the joint meets
    /// its limit (linear interpolation), so that no RK4 step straddles the stop force's
    /// kink. So the integrator cannot step over a stop, and sub-steps away from the stops
    /// are exactly today's. dopri54 takes such RK4 sub-steps of at most `contact_step` for a
    /// communication step that starts near a stop (the damper's force jumps as a joint
    /// enters, which an error-controlled step cannot pass), its own steps elsewhere. A contact is counted when a joint
    /// inside its range at a sub-step's start (RK4; a communication step's, dopri54) is
    /// beyond its limit at any stage of it.
    pub fn step(
        &mut self,
        t: f64,
        h: f64,
        tau: SVector<f64, N>,
        tau_ext: SVector<f64, N>,
    ) -> Result<StepWork, StepError> {
        check_request(t, h, &(tau + tau_ext))?;
        let chain = &self.chain;
        let p = &self.params;
        let dist = &p.disturbance;
        let stops = &p.stops;
        let drives = &p.drives;
        let v_s = p.coulomb_velocity;
        let command: [f64; N] = core::array::from_fn(|i| drives.clamp(i, tau[i]));
        let start = self.drive.torque;
        let stops_act = (0..N).any(|i| stops.acts(i));
        // Bit i: joint i was beyond a limit at some stage since the flag was cleared.
        let touched = core::cell::Cell::new(0u64);
        let mut ws = Workspace::<N>::default();
        // RK4's second and third stages are at the same time: the disturbance is evaluated
        // once for both, the same value as twice (same time, same function).
        let mut last_dist = (f64::NAN, SVector::<f64, N>::zeros());
        let mut rhs = |tt: f64, x: &SVector<f64, D>| -> Result<SVector<f64, D>, StepFailure> {
            let q = SVector::<f64, N>::from_fn(|i, _| x[i]);
            let dq = SVector::<f64, N>::from_fn(|i, _| x[N + i]);
            if tt.to_bits() != last_dist.0.to_bits() {
                last_dist = (tt, dist.torque(tt));
            }
            let b = SVector::<f64, N>::from_fn(|i, _| {
                drives.torque(i, start[i], command[i], tt - t) + tau_ext[i]
            }) + last_dist.1;
            let friction = if v_s > 0.0 {
                SVector::<f64, N>::from_fn(|i, _| {
                    let l = &chain.links[i];
                    l.viscous * dq[i] + l.coulomb * (dq[i] / v_s).tanh()
                })
            } else {
                chain.friction_torque(&dq)
            };
            let mut net = b - friction;
            if stops_act {
                for i in 0..N {
                    if stops.acts(i) && stops.side(i, q[i]) != 0 {
                        touched.set(touched.get() | 1 << i);
                        net[i] += stops.torque(i, q[i], dq[i]);
                    }
                }
            }
            match chain.aba(&mut ws, &q, &dq, &net) {
                Some(ddq) => Ok(SVector::<f64, D>::from_fn(|i, _| {
                    if i < N { dq[i] } else { ddq[i - N] }
                })),
                // ABA fails on a vanishing articulated inertia or a non-finite result; only
                // the first, from finite inputs, is a mass matrix that is not definite.
                None if all_finite(x)
                    && all_finite(&b)
                    && chain.crba_world(&mut ws, &q).cholesky().is_none() =>
                {
                    Err(StepFailure::MassNotPositiveDefinite)
                }
                None => Err(StepFailure::NonFiniteState),
            }
        };
        let end_torque: [f64; N] =
            core::array::from_fn(|i| drives.torque(i, start[i], command[i], h));
        if !stops_act {
            let work =
                self.state
                    .integrate(&p.integrator, &mut rhs, (t, h), (p.noise_q, p.noise_dq))?;
            self.drive.torque = end_torque;
            return Ok(work);
        }
        let x0 = SVector::<f64, D>::from_fn(|i, _| {
            if i < N {
                self.state.q[i]
            } else {
                self.state.dq[i - N]
            }
        });
        // The acceleration at the start, for the first nearness test.
        let k0 = rhs(t, &x0).map_err(|failure| StepError { time: t, failure })?;
        let mut acc: [f64; N] = core::array::from_fn(|i| k0[N + i].abs());
        // Both integrators' first stage is this evaluation (at `t`, of `x0`): it is handed
        // to them once instead of made twice, with the stops it touched. The same numbers,
        // one right-hand side fewer per communication step.
        let k0_touched = touched.get();
        let mut first_stage = Some(k0);
        let mut rhs = |tt: f64, x: &SVector<f64, D>| -> Result<SVector<f64, D>, StepFailure> {
            if tt.to_bits() == t.to_bits()
                && x.iter()
                    .zip(x0.iter())
                    .all(|(a, b)| a.to_bits() == b.to_bits())
                && let Some(k) = first_stage.take()
            {
                touched.set(touched.get() | k0_touched);
                return Ok(k);
            }
            rhs(tt, x)
        };
        let contact_step = self.contact_step;
        let near = |x: &SVector<f64, D>, acc: &[f64; N], dt: f64| {
            (0..N).any(|i| {
                if !stops.acts(i) {
                    return false;
                }
                let reach = 2.0 * (x[N + i].abs() * dt + 0.5 * acc[i] * dt * dt);
                x[i] + reach >= stops.upper[i] || x[i] - reach <= stops.lower[i]
            })
        };
        let mut contacts = self.drive.contacts;
        let mut first = self.drive.first_contact;
        let mut count =
            |x_start: &SVector<f64, D>, x_end: &SVector<f64, D>, t_end: f64, hit: u64| {
                for i in 0..N {
                    if stops.acts(i) && stops.side(i, x_start[i]) == 0 {
                        let side = stops.side(i, x_end[i]);
                        if hit & (1 << i) != 0 || side != 0 {
                            contacts += 1;
                            if first.is_none() {
                                let s = if side != 0 {
                                    side
                                } else if x_end[i] > 0.5 * (stops.lower[i] + stops.upper[i]) {
                                    1
                                } else {
                                    -1
                                };
                                first = Some((t_end, i, s));
                            }
                        }
                    }
                }
            };
        let mut h_next = self.state.h_next;
        // RK4's sub-steps; dopri54 near a stop takes RK4 sub-steps of at most the contact
        // step too: the damper's force jumps when a joint enters its stop, a discontinuity in
        // q̈ that an error-controlled step can only pass by shrinking without end.
        let rk4_steps = match p.integrator {
            Integrator::Rk4 { max_step } => Some(rk4_substeps(h, max_step)),
            Integrator::DormandPrince54 { max_step, .. } if near(&x0, &acc, h) => {
                Some(rk4_substeps(h, contact_step.min(max_step)))
            }
            Integrator::DormandPrince54 { .. } => None,
        };
        let (x, work) = if let Some(n) = rk4_steps {
            if n > MAX_STEPS_PER_CALL {
                return Err(StepError {
                    time: t,
                    failure: StepFailure::TooManySteps,
                });
            }
            let dt = h / n as f64;
            let mut x = x0;
            let mut work = StepWork::default();
            let mut unused = 0.0;
            for k in 0..n {
                // The same sub-step times and arithmetic as one RK4 call of n sub-steps.
                let ti = t + k as f64 * dt;
                let piece = if contact_step < dt && near(&x, &acc, dt) {
                    contact_step
                } else {
                    dt
                };
                touched.set(0);
                let sub = Integrator::Rk4 { max_step: piece };
                let (mut xn, w) = integrate_step(&sub, &mut rhs, ti, dt, &x, &mut unused)?;
                add(&mut work, w);
                // A sub-step that enters or leaves a stop is redone in two, split where the
                // joint's position, interpolated linearly, meets the limit: the stop force
                // has a kink there, which RK4 would otherwise step across.
                if let Some(f) = crossing(stops, &x, &xn) {
                    touched.set(0);
                    let (xm, w1) = integrate_step(&sub, &mut rhs, ti, f * dt, &x, &mut unused)?;
                    let (xe, w2) =
                        integrate_step(&sub, &mut rhs, ti + f * dt, dt - f * dt, &xm, &mut unused)?;
                    add(&mut work, w1);
                    add(&mut work, w2);
                    xn = xe;
                }
                count(&x, &xn, ti + dt, touched.get());
                acc = core::array::from_fn(|i| (xn[N + i] - x[N + i]).abs() / dt);
                x = xn;
            }
            (x, work)
        } else {
            touched.set(0);
            let r = integrate_step(&p.integrator, &mut rhs, t, h, &x0, &mut h_next)?;
            count(&x0, &r.0, t + h, touched.get());
            r
        };
        let s = &mut self.state;
        s.t = t + h;
        s.q = SVector::from_fn(|i, _| x[i]);
        s.dq = SVector::from_fn(|i, _| x[N + i]);
        s.h_next = h_next;
        s.noise = draw_noise(&mut s.rng, p.noise_q, p.noise_dq);
        self.drive = DriveState {
            torque: end_torque,
            contacts,
            first_contact: first,
        };
        Ok(work)
    }
}

fn add(work: &mut StepWork, w: StepWork) {
    work.rhs_evals += w.rhs_evals;
    work.accepted += w.accepted;
    work.rejected += w.rejected;
}

/// Where in a sub-step from `x0` to `x1` the first joint that enters or leaves its stop
/// meets its limit, as a fraction of the sub-step (linear interpolation of its position),
/// if any does; fractions within 1e-6 of either end are not worth a split.
fn crossing<const N: usize, const D: usize>(
    stops: &JointStops<N>,
    x0: &SVector<f64, D>,
    x1: &SVector<f64, D>,
) -> Option<f64> {
    let mut first: Option<f64> = None;
    for i in 0..N {
        let (s0, s1) = (stops.side(i, x0[i]), stops.side(i, x1[i]));
        if !stops.acts(i) || s0 == s1 {
            continue;
        }
        // Entering or leaving: the limit on the side that is not inside.
        let limit = if s0.max(s1) > 0 {
            stops.upper[i]
        } else {
            stops.lower[i]
        };
        let f = (limit - x0[i]) / (x1[i] - x0[i]);
        if f.is_finite() && f > 1e-6 && f < 1.0 - 1e-6 {
            first = Some(first.map_or(f, |g: f64| g.min(f)));
        }
    }
    first
}

/// The longest step while a joint is at or near a stop, s: over the acting stops, the
/// contact's natural period `2π sqrt(J_i / k_i)` over [`CONTACT_STEPS_PER_PERIOD`] and the
/// damping's time `J_i / c_i`, with `J_i = 1 / (M⁻¹)_ii` the joint's articulated inertia in
/// the mass matrix `m` at `q0` (the inertia the stop meets with the other joints free, at
/// most `M_ii`). `∞` when no stop acts.
fn contact_step_bound<const N: usize>(
    stops: &JointStops<N>,
    m: &nalgebra::SMatrix<f64, N, N>,
) -> f64 {
    let Some(inv) = m.cholesky().map(|c| c.inverse()) else {
        return f64::INFINITY;
    };
    let mut bound = f64::INFINITY;
    for i in 0..N {
        if !stops.acts(i) {
            continue;
        }
        let j = 1.0 / inv[(i, i)];
        let (k, c) = (stops.stiffness[i], stops.damping[i]);
        if k > 0.0 {
            bound =
                bound.min(2.0 * std::f64::consts::PI * (j / k).sqrt() / CONTACT_STEPS_PER_PERIOD);
        }
        if c > 0.0 {
            bound = bound.min(j / c);
        }
    }
    bound
}

/// Rejects a chain the plant cannot run: non-finite gravity, or a negative or non-finite
/// armature or friction coefficient.
fn check_chain<const N: usize>(chain: &Chain<N>) -> Result<(), String> {
    if !all_finite(&chain.gravity) {
        return Err(format!(
            "gravity {:?} m/s2 is invalid: it must be finite",
            chain.gravity.as_slice()
        ));
    }
    for (i, l) in chain.links.iter().enumerate() {
        for (name, v) in [
            ("armature", l.armature),
            ("viscous", l.viscous),
            ("coulomb", l.coulomb),
        ] {
            check_nonnegative(name, i, v)?;
        }
    }
    Ok(())
}

fn check_nonnegative(name: &str, i: usize, v: f64) -> Result<(), String> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(format!(
            "{name}[{}] = {v} is invalid: it must be finite and >= 0",
            i + 1
        ))
    }
}

/// The description's armature (kg·m², kg for a prismatic joint), viscous friction
/// (N·m·s/rad, N·s/m) and Coulomb friction (N·m, N) per joint: the start values of the
/// plant parameters that [`plant_chain`] takes. Fails if the description does not have N
/// joints.
#[allow(clippy::type_complexity)]
pub fn plant_defaults<const N: usize>(
    description: &RobotDescription,
) -> Result<([f64; N], [f64; N], [f64; N]), String> {
    let chain = description
        .chain::<N>()
        .map_err(|e| format!("robot {}: {e}", description.name))?;
    Ok((
        core::array::from_fn(|i| chain.links[i].armature),
        core::array::from_fn(|i| chain.links[i].viscous),
        core::array::from_fn(|i| chain.links[i].coulomb),
    ))
}

/// The plant's chain: the description's rigid bodies, kinematics, gravity and effort limits,
/// with the armature (kg·m²), viscous (N·m·s/rad) and Coulomb (N·m) coefficients of each
/// joint **replaced** by the given ones (start from [`plant_defaults`] to keep the
/// description's), and a payload: a point mass `payload_mass` (kg) at `payload_com` (m, in
/// the last joint frame) added to the last body (`payload_mass = 0`: no payload). Negative
/// or non-finite values are refused with their name. With every value zero the chain is the
/// description's rigid-body model alone (no armature, no friction).
pub fn plant_chain<const N: usize>(
    description: &RobotDescription,
    armature: &[f64; N],
    viscous: &[f64; N],
    coulomb: &[f64; N],
    payload_mass: f64,
    payload_com: [f64; 3],
) -> Result<Chain<N>, String> {
    let mut chain = description
        .chain::<N>()
        .map_err(|e| format!("robot {}: {e}", description.name))?;
    for (name, values) in [
        ("armature", armature),
        ("viscous", viscous),
        ("coulomb", coulomb),
    ] {
        for (i, &v) in values.iter().enumerate() {
            check_nonnegative(name, i, v)?;
        }
    }
    if !(payload_mass.is_finite() && payload_mass >= 0.0) {
        return Err(format!(
            "payload_mass = {payload_mass} kg is invalid: it must be finite and >= 0"
        ));
    }
    if let Some(i) = payload_com.iter().position(|v| !v.is_finite()) {
        return Err(format!(
            "payload_com[{}] = {} m is invalid: it must be finite",
            i + 1,
            payload_com[i]
        ));
    }
    for (i, l) in chain.links.iter_mut().enumerate() {
        l.armature = armature[i];
        l.viscous = viscous[i];
        l.coulomb = coulomb[i];
    }
    if payload_mass > 0.0
        && let Some(last) = chain.links.last_mut()
    {
        last.inertia += Inertia::from_com(
            payload_mass,
            Vector3::from(payload_com),
            nalgebra::Matrix3::zeros(),
        );
    }
    Ok(chain)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robots::Builtin;

    fn zero<const N: usize>() -> SVector<f64, N> {
        SVector::zeros()
    }

    fn puma() -> (RobotDescription, Chain<6>) {
        let d = Builtin::Puma560.description().unwrap();
        let (a, v, c) = plant_defaults::<6>(&d).unwrap();
        let chain = plant_chain(&d, &a, &v, &c, 0.0, [0.0; 3]).unwrap();
        (d, chain)
    }

    #[test]
    fn the_shared_sines_are_the_per_joint_formula_bit_for_bit() {
        let mut d = JointDisturbance::<7>::paper_style(&[87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]);
        let direct = |d: &JointDisturbance<7>, t: f64| {
            let r = (RIPPLE_FREQUENCY * t).sin();
            SVector::<f64, 7>::from_fn(|i, _| {
                d.scale
                    * (d.amplitude[i] * (d.frequency[i] * t + d.phase[i]).sin() + d.ripple[i] * r)
            })
        };
        for k in 0..200 {
            let t = 0.0137 * k as f64;
            assert_eq!(d.torque(t), direct(&d, t), "t = {t}");
        }
        // Every joint its own term, and one joint sharing a frequency but not the phase.
        d.frequency = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 1.0];
        d.phase = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6];
        for k in 0..200 {
            let t = 0.0137 * k as f64;
            assert_eq!(d.torque(t), direct(&d, t), "t = {t}");
        }
    }

    #[test]
    fn paper_style_follows_the_effort_limits() {
        let d = JointDisturbance::paper_style(&[100.0, 40.0, f64::INFINITY, 8.0]);
        assert_eq!(d.kind, JointDisturbanceKind::PaperStyle);
        assert_eq!(d.amplitude, [5.0, 2.0, 0.0, 0.4]);
        assert_eq!(d.ripple, [5.0 / 16.0, 2.0 / 16.0, 0.0, 0.4 / 16.0]);
        assert_eq!(d.frequency, [1.0, 2.0, 1.0, 2.0]);
        assert_eq!(d.phase[0], 0.0);
        assert_eq!(d.phase[1], std::f64::consts::FRAC_PI_2);
        assert!(d.validate().is_ok());
        // Joint 3 has no limit and so no disturbance.
        for t in [0.1, 0.37, 2.0] {
            assert_eq!(d.torque(t)[2], 0.0);
        }
    }

    #[test]
    fn section_5_2_is_the_paper_disturbance() {
        let d = JointDisturbance::section_5_2();
        for k in 0..1000 {
            let t = k as f64 * 0.0137;
            let hf = 0.5 * (200.0 * std::f64::consts::PI * t).sin();
            let v = d.torque(t);
            assert_eq!(v[0], 8.0 * t.sin() + hf, "t = {t}");
            // sin(2t + π/2) against cos 2t: the phase sum rounds by half an ulp of 2t + π/2.
            let bound = 6.0 * (2.0 * t + 2.0) * f64::EPSILON + 4.0 * f64::EPSILON;
            let diff = (v[1] - (6.0 * (2.0 * t).cos() + hf)).abs();
            assert!(diff <= bound, "t = {t}: {diff:e} > {bound:e}");
        }
        let half = JointDisturbance { scale: 0.5, ..d };
        assert!((half.torque(0.3) - 0.5 * d.torque(0.3)).abs().max() < 1e-15);
        let none = JointDisturbance {
            kind: JointDisturbanceKind::None,
            ..d
        };
        assert_eq!(none.torque(0.3), zero::<2>());
        assert_eq!(JointDisturbance::<3>::none().torque(0.3), zero::<3>());
    }

    #[test]
    fn plant_chain_replaces_and_defaults_keep_the_description() {
        let (d, chain) = puma();
        assert_eq!(chain, d.chain::<6>().unwrap());
        let (a, v, c) = plant_defaults::<6>(&d).unwrap();
        // The PUMA file carries all three: the defaults are not trivially zero.
        assert!(a.iter().all(|&x| x > 0.0) && v.iter().all(|&x| x > 0.0));
        assert!(c.iter().all(|&x| x > 0.0));
        // All zero: the rigid-body model alone.
        let rigid = plant_chain(&d, &[0.0; 6], &[0.0; 6], &[0.0; 6], 0.0, [0.0; 3]).unwrap();
        let mut expect = d.chain::<6>().unwrap();
        for l in expect.links.iter_mut() {
            (l.armature, l.viscous, l.coulomb) = (0.0, 0.0, 0.0);
        }
        assert_eq!(rigid, expect);
        // Replaced, not added.
        let b = plant_chain(&d, &[0.5; 6], &[0.25; 6], &[2.0; 6], 0.0, [0.0; 3]).unwrap();
        assert!(
            b.links
                .iter()
                .all(|l| l.armature == 0.5 && l.viscous == 0.25 && l.coulomb == 2.0)
        );
        assert_eq!(b.links[5].inertia, expect.links[5].inertia);
        assert_eq!(b.links[2].effort_limit, 89.4);
    }

    #[test]
    fn payload_is_a_point_mass_on_the_last_body() {
        let d = Builtin::Panda.description().unwrap();
        let (a, v, c) = plant_defaults::<7>(&d).unwrap();
        let com = [0.01, -0.02, 0.1];
        let with = plant_chain(&d, &a, &v, &c, 0.73, com).unwrap();
        let expect = d
            .clone()
            .with_payload(0.73, com, [[0.0; 3]; 3])
            .unwrap()
            .chain::<7>()
            .unwrap();
        assert_eq!(with, expect);
        assert_ne!(with, d.chain::<7>().unwrap());
    }

    #[test]
    fn plant_chain_rejects_bad_values_with_their_name() {
        let d = Builtin::Puma560.description().unwrap();
        let (a, v, c) = plant_defaults::<6>(&d).unwrap();
        let mut neg = a;
        neg[3] = -0.1;
        let e = plant_chain(&d, &neg, &v, &c, 0.0, [0.0; 3]).unwrap_err();
        assert!(e.starts_with("armature[4] = -0.1"), "{e}");
        let mut nan = v;
        nan[0] = f64::NAN;
        let e = plant_chain(&d, &a, &nan, &c, 0.0, [0.0; 3]).unwrap_err();
        assert!(e.starts_with("viscous[1]"), "{e}");
        let e = plant_chain(&d, &a, &v, &[-1.0; 6], 0.0, [0.0; 3]).unwrap_err();
        assert!(e.starts_with("coulomb[1]"), "{e}");
        let e = plant_chain(&d, &a, &v, &c, -2.0, [0.0; 3]).unwrap_err();
        assert!(e.starts_with("payload_mass"), "{e}");
        let e = plant_chain(&d, &a, &v, &c, 1.0, [0.0, f64::INFINITY, 0.0]).unwrap_err();
        assert!(e.starts_with("payload_com[2]"), "{e}");
        let e = plant_chain::<7>(&d, &[0.0; 7], &[0.0; 7], &[0.0; 7], 0.0, [0.0; 3]).unwrap_err();
        assert!(e.contains("PUMA") && e.contains("6 joints where 7"), "{e}");
        assert!(plant_defaults::<2>(&d).is_err());
    }

    #[test]
    fn the_state_round_trips_and_bad_states_are_refused() {
        let (_, chain) = puma();
        let p = RobotPlantParams {
            noise_q: 1e-3,
            noise_dq: 1e-2,
            seed: 4,
            ..RobotPlantParams::for_chain(&chain)
        };
        let mut plant = RobotPlant::<6, 12>::new(chain, p, 0.0).unwrap();
        let s0 = *plant.state();
        assert_eq!(
            plant.q_measured() - plant.q_true(),
            SVector::<f64, 6>::from_fn(|i, _| s0.noise[i])
        );
        assert_eq!(
            plant.dq_measured() - plant.dq_true(),
            SVector::<f64, 6>::from_fn(|i, _| s0.noise[6 + i])
        );
        plant.step(0.0, 1e-3, zero(), zero()).unwrap();
        let s1 = *plant.state();
        assert_ne!(s1, s0);
        assert_eq!(s1.t, 1e-3);
        plant.set_state(s0).unwrap();
        assert_eq!(*plant.state(), s0);
        for bad in [
            RobotPlantState { t: f64::NAN, ..s0 },
            RobotPlantState { h_next: -1.0, ..s0 },
            RobotPlantState {
                q: SVector::from_fn(|i, _| if i == 2 { f64::INFINITY } else { 0.0 }),
                ..s0
            },
            RobotPlantState {
                dq: SVector::from_element(f64::NAN),
                ..s0
            },
            RobotPlantState {
                noise: [f64::NAN; 12],
                ..s0
            },
            RobotPlantState {
                rng: Xoshiro256 { s: [0; 4] },
                ..s0
            },
        ] {
            assert!(plant.set_state(bad).is_err(), "{bad:?}");
            assert_eq!(*plant.state(), s0);
        }
    }

    #[test]
    fn a_singular_mass_matrix_is_refused() {
        // One joint carrying a point mass on its own axis: no inertia about the axis.
        let d = crate::robots::from_dh_str(
            "name point\nconvention standard\n\
             joint j1 revolute a=0 alpha=0 d=0.2 mass=1 com=0,0,0 inertia=0,0,0,0,0,0\n",
        )
        .unwrap();
        let chain = d.chain::<1>().unwrap();
        let p = RobotPlantParams::at_rest(JointDisturbance::none());
        let e = RobotPlant::<1, 2>::new(chain.clone(), p, 0.0).unwrap_err();
        assert!(e.contains("not positive definite"), "{e}");
        // Armature (a rotor) makes it definite.
        let mut c = chain;
        c.links[0].armature = 0.1;
        let mut plant = RobotPlant::<1, 2>::new(c, p, 0.0).unwrap();
        plant.step(0.0, 1e-3, zero(), zero()).unwrap();
    }
}
