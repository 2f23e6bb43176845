//! The `JointTrajectory` FMU: reference position, velocity and acceleration for two joints,
//! over [`crate::trajectory`].

use crate::declare_variables;
use crate::fmi::codec::{StateReader, StateWriter};
use crate::fmi::model::{Diagnostics, EnumType, FmuModel, ModelResult, VarDecl};
use crate::fmi::values::Values;
use crate::trajectory::{ProfileKind, Trajectory};

use super::REFERENCES;
use super::enumerations::{enum_type, selected};

pub static PROFILE: EnumType = enum_type::<ProfileKind>("Profile", "Family of reference signals");

/// The start values: the reference of Section 5.2, with the exponential profile of
/// Section 5.4, from the pure-Rust trajectory.
const DEFAULT: Trajectory<2> = Trajectory::paper_5_2();

declare_variables! {
    pub struct Var: VARIABLES {
        QRef[2] => output("q_ref", "rad", "Reference position of joint {i}").on_bus(&REFERENCES),
        DqRef[2] => output("dq_ref", "rad/s", "Reference velocity of joint {i}").on_bus(&REFERENCES),
        DdqRef[2] => output("ddq_ref", "rad/s2", "Reference acceleration of joint {i}").on_bus(&REFERENCES),
        Profile => enumeration_parameter("profile", &PROFILE, DEFAULT.kind.ordinal(), "Which reference profile"),
        Amplitude[2] => parameter("amplitude", 0.0, "rad", "Sinusoid amplitude, joint {i}").start_each(&DEFAULT.amplitude),
        Frequency[2] => parameter("frequency", 0.0, "Hz", "Sinusoid frequency, joint {i}").start_each(&DEFAULT.frequency),
        Phase[2] => parameter("phase", 0.0, "rad", "Sinusoid phase, joint {i}")
            .start_each(&DEFAULT.phase)
            .describe_each(&["Sinusoid phase, joint 1 (pi/2: a cosine)", "Sinusoid phase, joint 2"]),
        Offset[2] => parameter("offset", 0.0, "rad", "Sinusoid offset, joint {i}").start_each(&DEFAULT.offset),
        ExpC0[2] => parameter("exp_c0", 0.0, "rad", "Exponential profile: constant term, joint {i}").start_each(&DEFAULT.exp_c0),
        ExpC1[2] => parameter("exp_c1", 0.0, "rad", "Exponential profile: coefficient of exp(-exp_rate1 t), joint {i}").start_each(&DEFAULT.exp_c1),
        ExpC2[2] => parameter("exp_c2", 0.0, "rad", "Exponential profile: coefficient of exp(-exp_rate2 t), joint {i}").start_each(&DEFAULT.exp_c2),
        ExpRate1 => parameter("exp_rate1", DEFAULT.exp_rate1, "1/s", "Exponential profile: first decay rate"),
        ExpRate2 => parameter("exp_rate2", DEFAULT.exp_rate2, "1/s", "Exponential profile: second decay rate"),
        QConst[2] => parameter("q_const", 0.0, "rad", "Constant profile: set point of joint {i}").tunable().start_each(&DEFAULT.q_const),
        QStart[2] => parameter("q_start", 0.0, "rad", "Quintic profile: start position of joint {i}").start_each(&DEFAULT.q_start),
        QEnd[2] => parameter("q_end", 0.0, "rad", "Quintic profile: end position of joint {i}").start_each(&DEFAULT.q_end),
        TStart => parameter("t_start", DEFAULT.t_start, "s", "Quintic profile: start time of the move"),
        Duration => parameter("duration", DEFAULT.duration, "s", "Quintic profile: duration of the move").min(0.0),
    }
}

/// The reference FMU. It has no internal state: outputs are the profile at the current time.
#[derive(Clone, Debug)]
pub struct JointTrajectory;

/// The trajectory the parameters describe.
pub fn trajectory_from(v: &Values) -> Trajectory<2> {
    let kind = selected(v, Var::Profile, ProfileKind::Sinusoid);
    Trajectory {
        kind,
        amplitude: v.get_array(Var::Amplitude),
        frequency: v.get_array(Var::Frequency),
        phase: v.get_array(Var::Phase),
        offset: v.get_array(Var::Offset),
        exp_c0: v.get_array(Var::ExpC0),
        exp_c1: v.get_array(Var::ExpC1),
        exp_c2: v.get_array(Var::ExpC2),
        exp_rate1: v.get(Var::ExpRate1),
        exp_rate2: v.get(Var::ExpRate2),
        q_const: v.get_array(Var::QConst),
        q_start: v.get_array(Var::QStart),
        q_end: v.get_array(Var::QEnd),
        t_start: v.get(Var::TStart),
        duration: v.get(Var::Duration),
    }
}

impl FmuModel for JointTrajectory {
    const IDENTIFIER: &'static str = "JointTrajectory";
    const DESCRIPTION: &'static str = "Reference position, velocity and acceleration for a 2-joint arm (paper Sections 5.2 and 5.4)";
    const DOCUMENTATION: &'static str = "\
Outputs q_ref, dq_ref and ddq_ref are evaluated analytically at every communication point: \
they are exact at the time reached, whatever the step size, and need no integration.

Profiles (parameter profile): sinusoid q = offset + amplitude sin(2 pi frequency t + phase), \
defaults giving the paper's Section 5.2 reference qd1 = 0.5 cos(0.2 pi t), qd2 = 0.4 sin(0.2 pi t); \
exponential q = exp_c0 + exp_c1 exp(-exp_rate1 t) + exp_c2 exp(-exp_rate2 t), defaults giving \
Section 5.4's qd1 = 1.25 - 1.4 exp(-t) + 0.35 exp(-4t), qd2 = 1.25 + exp(-t) - 0.25 exp(-4t); \
constant q = q_const (tunable during a run: the outputs follow at the next communication point); \
quintic: a rest-to-rest minimum-jerk move q_start + (q_end - q_start)(10u^3 - 15u^4 + 6u^5), \
u = (t - t_start)/duration clamped to [0, 1].";
    const VARIABLES: &'static [VarDecl] = VARIABLES;
    const ENUMS: &'static [&'static EnumType] = &[&PROFILE];

    fn new(_values: &Values) -> Self {
        JointTrajectory
    }

    fn initialize(
        &mut self,
        _time: f64,
        values: &mut Values,
        _diag: &mut dyn Diagnostics,
    ) -> ModelResult {
        trajectory_from(values).validate()
    }

    fn update_outputs(&mut self, time: f64, values: &mut Values) {
        let r = trajectory_from(values).eval(time);
        values.set_array(Var::QRef, &r.q);
        values.set_array(Var::DqRef, &r.dq);
        values.set_array(Var::DdqRef, &r.ddq);
    }

    fn do_step(&mut self, _time: f64, _h: f64, _values: &mut Values) -> ModelResult {
        Ok(())
    }

    fn save_state(&self, _w: &mut StateWriter) {}

    fn load_state(&mut self, _r: &mut StateReader) -> ModelResult {
        Ok(())
    }
}
