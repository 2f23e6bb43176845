//! The `JointTrajectory` FMU: reference position, velocity and acceleration for two joints,
//! over [`crate::trajectory`].

use crate::declare_variables;
use crate::fmi::codec::{StateReader, StateWriter};
use crate::fmi::model::{Diagnostics, EnumType, FmuModel, ModelResult, VarDecl};
use crate::fmi::values::Values;
use crate::trajectory::{ProfileKind, Trajectory};

pub static PROFILE: EnumType = EnumType {
    name: "Profile",
    description: "Family of reference signals",
    items: &[
        (
            "sinusoid",
            "offset + amplitude sin(2 pi frequency t + phase) (paper, Section 5.2)",
        ),
        (
            "exponential",
            "exp_c0 + exp_c1 exp(-exp_rate1 t) + exp_c2 exp(-exp_rate2 t) (paper, Section 5.4)",
        ),
        ("constant", "q_const, zero velocity and acceleration"),
        (
            "quintic",
            "rest-to-rest minimum-jerk move from q_start to q_end over [t_start, t_start + duration]",
        ),
    ],
};

declare_variables! {
    pub enum Var: VARIABLES {
        QRef1 => VarDecl::output("q_ref[1]", "rad", "Reference position of joint 1"),
        QRef2 => VarDecl::output("q_ref[2]", "rad", "Reference position of joint 2"),
        DqRef1 => VarDecl::output("dq_ref[1]", "rad/s", "Reference velocity of joint 1"),
        DqRef2 => VarDecl::output("dq_ref[2]", "rad/s", "Reference velocity of joint 2"),
        DdqRef1 => VarDecl::output("ddq_ref[1]", "rad/s2", "Reference acceleration of joint 1"),
        DdqRef2 => VarDecl::output("ddq_ref[2]", "rad/s2", "Reference acceleration of joint 2"),
        Profile => VarDecl::enumeration_parameter("profile", &PROFILE, 1, "Which reference profile"),
        Amplitude1 => VarDecl::parameter("amplitude[1]", 0.5, "rad", "Sinusoid amplitude, joint 1"),
        Amplitude2 => VarDecl::parameter("amplitude[2]", 0.4, "rad", "Sinusoid amplitude, joint 2"),
        Frequency1 => VarDecl::parameter("frequency[1]", 0.1, "Hz", "Sinusoid frequency, joint 1"),
        Frequency2 => VarDecl::parameter("frequency[2]", 0.1, "Hz", "Sinusoid frequency, joint 2"),
        Phase1 => VarDecl::parameter("phase[1]", std::f64::consts::FRAC_PI_2, "rad", "Sinusoid phase, joint 1 (pi/2: a cosine)"),
        Phase2 => VarDecl::parameter("phase[2]", 0.0, "rad", "Sinusoid phase, joint 2"),
        Offset1 => VarDecl::parameter("offset[1]", 0.0, "rad", "Sinusoid offset, joint 1"),
        Offset2 => VarDecl::parameter("offset[2]", 0.0, "rad", "Sinusoid offset, joint 2"),
        ExpC0_1 => VarDecl::parameter("exp_c0[1]", 1.25, "rad", "Exponential profile: constant term, joint 1"),
        ExpC0_2 => VarDecl::parameter("exp_c0[2]", 1.25, "rad", "Exponential profile: constant term, joint 2"),
        ExpC1_1 => VarDecl::parameter("exp_c1[1]", -1.4, "rad", "Exponential profile: coefficient of exp(-exp_rate1 t), joint 1"),
        ExpC1_2 => VarDecl::parameter("exp_c1[2]", 1.0, "rad", "Exponential profile: coefficient of exp(-exp_rate1 t), joint 2"),
        ExpC2_1 => VarDecl::parameter("exp_c2[1]", 0.35, "rad", "Exponential profile: coefficient of exp(-exp_rate2 t), joint 1"),
        ExpC2_2 => VarDecl::parameter("exp_c2[2]", -0.25, "rad", "Exponential profile: coefficient of exp(-exp_rate2 t), joint 2"),
        ExpRate1 => VarDecl::parameter("exp_rate1", 1.0, "1/s", "Exponential profile: first decay rate"),
        ExpRate2 => VarDecl::parameter("exp_rate2", 4.0, "1/s", "Exponential profile: second decay rate"),
        QConst1 => VarDecl::parameter("q_const[1]", 0.0, "rad", "Constant profile: set point of joint 1").tunable(),
        QConst2 => VarDecl::parameter("q_const[2]", 0.0, "rad", "Constant profile: set point of joint 2").tunable(),
        QStart1 => VarDecl::parameter("q_start[1]", 0.0, "rad", "Quintic profile: start position of joint 1"),
        QStart2 => VarDecl::parameter("q_start[2]", 0.0, "rad", "Quintic profile: start position of joint 2"),
        QEnd1 => VarDecl::parameter("q_end[1]", 1.0, "rad", "Quintic profile: end position of joint 1"),
        QEnd2 => VarDecl::parameter("q_end[2]", 1.0, "rad", "Quintic profile: end position of joint 2"),
        TStart => VarDecl::parameter("t_start", 0.0, "s", "Quintic profile: start time of the move"),
        Duration => VarDecl::parameter("duration", 5.0, "s", "Quintic profile: duration of the move").min(0.0),
    }
}

/// The reference FMU. It has no internal state: outputs are the profile at the current time.
#[derive(Clone, Debug)]
pub struct JointTrajectory;

/// The trajectory the parameters describe.
pub fn trajectory_from(v: &Values) -> Trajectory<2> {
    let kind = match v.get_int(Var::Profile) {
        2 => ProfileKind::Exponential,
        3 => ProfileKind::Constant,
        4 => ProfileKind::Quintic,
        _ => ProfileKind::Sinusoid,
    };
    Trajectory {
        kind,
        amplitude: v.get_array(Var::Amplitude1),
        frequency: v.get_array(Var::Frequency1),
        phase: v.get_array(Var::Phase1),
        offset: v.get_array(Var::Offset1),
        exp_c0: v.get_array(Var::ExpC0_1),
        exp_c1: v.get_array(Var::ExpC1_1),
        exp_c2: v.get_array(Var::ExpC2_1),
        exp_rate1: v.get(Var::ExpRate1),
        exp_rate2: v.get(Var::ExpRate2),
        q_const: v.get_array(Var::QConst1),
        q_start: v.get_array(Var::QStart1),
        q_end: v.get_array(Var::QEnd1),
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
        values.set_array(Var::QRef1, &r.q);
        values.set_array(Var::DqRef1, &r.dq);
        values.set_array(Var::DdqRef1, &r.ddq);
    }

    fn do_step(&mut self, _time: f64, _h: f64, _values: &mut Values) -> ModelResult {
        Ok(())
    }

    fn save_state(&self, _w: &mut StateWriter) {}

    fn load_state(&mut self, _r: &mut StateReader) -> ModelResult {
        Ok(())
    }
}
