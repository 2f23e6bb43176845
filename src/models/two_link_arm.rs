//! The `TwoLinkArm` FMU: the paper's 2-link arm (eq. 37) with its Section 5.2 disturbance and
//! optional sensor noise, over [`crate::plant`].

use super::plant_exchange::{PlantJacobian, PlantRefs};
use super::plant_state::{read_head, read_noise_state, write_head, write_noise_state};
use nalgebra::Vector2;

use crate::declare_variables;
use crate::dynamics::{TwoLinkForm, TwoLinkParams};
use crate::fmi::codec::{StateReader, StateWriter};
use crate::fmi::model::{Diagnostics, EnumType, FmuModel, ModelResult, Product, VarDecl};
use crate::fmi::values::Values;
use crate::plant::{
    DOPRI_DEFAULT_MAX_STEP, Disturbance, DisturbanceKind, Integrator, IntegratorKind, Plant,
    PlantParams, PlantState, RK4_DEFAULT_MAX_STEP,
};

use super::enumerations::{FmiEnum, enum_type, selected};
use super::{JOINT_STATES, TORQUES};

pub static MODEL_FORM: EnumType =
    enum_type::<TwoLinkForm>("ModelForm", "Equations of motion of the arm");
pub static DISTURBANCE: EnumType =
    enum_type::<DisturbanceKind>("Disturbance", "Built-in disturbance torque");
pub static INTEGRATOR: EnumType = enum_type::<IntegratorKind>("Integrator", "Integration method");

/// The start values, from the pure-Rust plant's defaults.
const DEFAULT: PlantParams = PlantParams::DEFAULT;

/// The dopri54 settings the variables start from.
const DOPRI: Integrator = Integrator::dopri_default();
const fn dopri_tolerances() -> (f64, f64) {
    match DOPRI {
        Integrator::DormandPrince54 { rtol, atol, .. } => (rtol, atol),
        Integrator::Rk4 { .. } => panic!("dopri_default is a Dormand-Prince integrator"),
    }
}

declare_variables! {
    pub struct Var: VARIABLES {
        Tau[2] => input("tau", 0.0, "N.m", "Torque applied at joint {i} (held over the step)").on_bus(&TORQUES),
        TauExt[2] => input("tau_ext", 0.0, "N.m", "Extra external torque at joint {i} (held over the step)"),
        Q[2] => output("q", "rad", "Measured angle of joint {i} (true + noise)").on_bus(&JOINT_STATES),
        Dq[2] => output("dq", "rad/s", "Measured velocity of joint {i} (true + noise)").on_bus(&JOINT_STATES),
        QTrue[2] => output("q_true", "rad", "True angle of joint {i}"),
        DqTrue[2] => output("dq_true", "rad/s", "True velocity of joint {i}"),
        Energy => output("energy", "J", "Total mechanical energy 1/2 dq' M dq + V of the true state (consistent model)"),
        M1 => parameter("m1", DEFAULT.arm.m1, "kg", "Point mass at the end of link 1 (> 0)"),
        M2 => parameter("m2", DEFAULT.arm.m2, "kg", "Point mass at the end of link 2 (> 0)"),
        L1 => parameter("l1", DEFAULT.arm.l1, "m", "Length of link 1 (> 0)"),
        L2 => parameter("l2", DEFAULT.arm.l2, "m", "Length of link 2 (> 0)"),
        J1 => parameter("J1", DEFAULT.arm.j1, "kg.m2", "Rotational inertia at joint 1 (> 0)"),
        J2 => parameter("J2", DEFAULT.arm.j2, "kg.m2", "Rotational inertia at joint 2 (> 0)"),
        G => parameter("g", DEFAULT.arm.g, "m/s2", "Gravitational acceleration (angles from the horizontal)"),
        Q0[2] => parameter("q0", 0.0, "rad", "Initial angle of joint {i}").start_each(&DEFAULT.q0),
        Dq0[2] => parameter("dq0", 0.0, "rad/s", "Initial velocity of joint {i}").start_each(&DEFAULT.dq0),
        ModelForm => enumeration_parameter("model_form", &MODEL_FORM, DEFAULT.form.ordinal(), "Equations of motion: consistent (default) or as printed in the paper"),
        DisturbanceSel => enumeration_parameter("disturbance", &DISTURBANCE, DEFAULT.disturbance.kind.ordinal(), "Built-in disturbance torque tau_d"),
        DisturbanceScale => dimensionless_parameter("disturbance_scale", DEFAULT.disturbance.scale, "Factor applied to the built-in disturbance"),
        NoiseQ => parameter("noise_q", DEFAULT.noise_q, "rad", "Amplitude a of the uniform noise in [-a, a] on each measured angle (>= 0)"),
        NoiseDq => parameter("noise_dq", DEFAULT.noise_dq, "rad/s", "Amplitude of the uniform noise on each measured velocity (>= 0)"),
        Seed => integer_parameter("seed", DEFAULT.seed as i32, "Seed of the noise generator"),
        IntegratorSel => enumeration_parameter("integrator", &INTEGRATOR, DEFAULT.integrator.kind().ordinal(), "Integration method"),
        MaxStep => parameter("max_step", RK4_DEFAULT_MAX_STEP, "s", "Largest rk4 step (> 0)"),
        DopriMaxStep => parameter("dopri_max_step", DOPRI_DEFAULT_MAX_STEP, "s", "Largest dopri54 step (> 0)"),
        RelTol => dimensionless_parameter("rel_tol", dopri_tolerances().0, "Relative tolerance of dopri54 (the stricter of this and the fmi2SetupExperiment tolerance is used)"),
        AbsTol => dimensionless_parameter("abs_tol", dopri_tolerances().1, "Absolute tolerance of dopri54, in the state's units (rad, rad/s)"),
        DerQ[2] => derivative("der(q)", Var::Q.first(), "rad/s", "Time derivative of the angle of joint {i} (Model Exchange: q is the true state)").equal_to(Var::Dq.first()),
        DerDq[2] => derivative("der(dq)", Var::Dq.first(), "rad/s2", "Angular acceleration of joint {i} (Model Exchange)"),
    }
}

/// The plant FMU. The plant exists from initialization on; before that it is `None`.
#[derive(Clone, Debug)]
pub struct TwoLinkArm {
    plant: Option<Plant>,
    /// Tolerance given by `fmi2SetupExperiment`, if any.
    tolerance: Option<f64>,
    /// Whether an importer integrates the state (Model Exchange): the outputs q, dq are then
    /// the true state, without noise.
    exchange: bool,
}

/// The value references of the Model Exchange Jacobian.
const REFS: PlantRefs<2> = PlantRefs {
    tau: Var::Tau,
    tau_ext: Var::TauExt,
    q: Var::Q,
    dq: Var::Dq,
    q_true: Var::QTrue,
    dq_true: Var::DqTrue,
    der_q: Var::DerQ,
    der_dq: Var::DerDq,
};

/// Version of this model's part of the serialized state.
const STATE_VERSION: u32 = 1;

/// The plant parameters the variables describe. The dopri54 relative tolerance is the
/// smaller of `rel_tol` and the experiment's tolerance, so a tool's loose default tolerance
/// never degrades the plant and a tighter request is honoured.
pub fn params_from(v: &Values, tolerance: Option<f64>) -> PlantParams {
    let rel_tol = v.get(Var::RelTol);
    let rtol = tolerance.map_or(rel_tol, |t| t.min(rel_tol));
    PlantParams {
        arm: TwoLinkParams {
            m1: v.get(Var::M1),
            m2: v.get(Var::M2),
            l1: v.get(Var::L1),
            l2: v.get(Var::L2),
            j1: v.get(Var::J1),
            j2: v.get(Var::J2),
            g: v.get(Var::G),
        },
        form: selected(v, Var::ModelForm, TwoLinkForm::Consistent),
        q0: v.get_array(Var::Q0),
        dq0: v.get_array(Var::Dq0),
        disturbance: Disturbance {
            kind: selected(v, Var::DisturbanceSel, DisturbanceKind::Paper52),
            scale: v.get(Var::DisturbanceScale),
        },
        noise_q: v.get(Var::NoiseQ),
        noise_dq: v.get(Var::NoiseDq),
        // Any Integer names a sequence; negative seeds are as good as positive ones.
        seed: i64::from(v.get_int(Var::Seed)) as u64,
        integrator: match selected(v, Var::IntegratorSel, IntegratorKind::Rk4) {
            IntegratorKind::DormandPrince54 => Integrator::DormandPrince54 {
                rtol,
                atol: v.get(Var::AbsTol),
                max_step: v.get(Var::DopriMaxStep),
            },
            IntegratorKind::Rk4 => Integrator::Rk4 {
                max_step: v.get(Var::MaxStep),
            },
        },
    }
}

/// Checks both step bounds whichever integrator is chosen: a bad value is a bad value even
/// when unused. Shared by the plant FMUs.
pub(crate) fn check_step_bounds(max_step: f64, dopri_max_step: f64) -> ModelResult {
    for (name, v) in [("max_step", max_step), ("dopri_max_step", dopri_max_step)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!(
                "{name} = {v} s is invalid: the internal step must be positive and finite"
            ));
        }
    }
    Ok(())
}

/// Says so when the experiment's tolerance is looser than the plant's own (which is used).
pub(crate) fn note_tolerance(
    diag: &mut dyn Diagnostics,
    tolerance: Option<f64>,
    integrator: &Integrator,
) {
    if let (Some(tol), Integrator::DormandPrince54 { rtol, .. }) = (tolerance, integrator)
        && tol > *rtol
    {
        diag.info(&format!(
            "the experiment tolerance {tol} is looser than rel_tol; dopri54 uses rel_tol = {rtol}"
        ));
    }
}

fn write_params(w: &mut StateWriter, p: &PlantParams) {
    let a = &p.arm;
    for x in [a.m1, a.m2, a.l1, a.l2, a.j1, a.j2, a.g] {
        w.f64(x);
    }
    w.u32(p.form.state_tag());
    for x in [p.q0[0], p.q0[1], p.dq0[0], p.dq0[1]] {
        w.f64(x);
    }
    w.u32(p.disturbance.kind.state_tag());
    w.f64(p.disturbance.scale);
    w.f64(p.noise_q);
    w.f64(p.noise_dq);
    w.u64(p.seed);
    w.u32(p.integrator.kind().state_tag());
    let settings = match p.integrator {
        Integrator::Rk4 { max_step } => [max_step, 0.0, 0.0],
        Integrator::DormandPrince54 {
            rtol,
            atol,
            max_step,
        } => [max_step, rtol, atol],
    };
    for x in settings {
        w.f64(x);
    }
}

fn read_params(r: &mut StateReader) -> Result<PlantParams, String> {
    let mut a = [0.0; 7];
    for x in &mut a {
        *x = r.f64()?;
    }
    let tag = r.u32()?;
    let form = TwoLinkForm::from_state_tag(tag)
        .ok_or_else(|| format!("serialized state holds unknown model form {tag}"))?;
    let mut init = [0.0; 4];
    for x in &mut init {
        *x = r.f64()?;
    }
    let tag = r.u32()?;
    let kind = DisturbanceKind::from_state_tag(tag)
        .ok_or_else(|| format!("serialized state holds unknown disturbance {tag}"))?;
    let scale = r.f64()?;
    let noise_q = r.f64()?;
    let noise_dq = r.f64()?;
    let seed = r.u64()?;
    let tag = r.u32()?;
    let (max_step, rtol, atol) = (r.f64()?, r.f64()?, r.f64()?);
    let integrator = match IntegratorKind::from_state_tag(tag) {
        Some(IntegratorKind::Rk4) => Integrator::Rk4 { max_step },
        Some(IntegratorKind::DormandPrince54) => Integrator::DormandPrince54 {
            rtol,
            atol,
            max_step,
        },
        None => return Err(format!("serialized state holds unknown integrator {tag}")),
    };
    Ok(PlantParams {
        arm: TwoLinkParams {
            m1: a[0],
            m2: a[1],
            l1: a[2],
            l2: a[3],
            j1: a[4],
            j2: a[5],
            g: a[6],
        },
        form,
        q0: [init[0], init[1]],
        dq0: [init[2], init[3]],
        disturbance: Disturbance { kind, scale },
        noise_q,
        noise_dq,
        seed,
        integrator,
    })
}

impl FmuModel for TwoLinkArm {
    const IDENTIFIER: &'static str = "TwoLinkArm";
    const DESCRIPTION: &'static str = "The 2-link manipulator of the paper (eq. 37) with its Section 5.2 disturbance and optional sensor noise";
    const DOCUMENTATION: &'static str = "\
Equations of motion (model_form = consistent, the default): M(q) q'' + C(q, q') q' + G(q) = \
tau + tau_ext + tau_d(t), with angles from the horizontal, point masses m1, m2 at the link ends \
plus inertias J1, J2 at the joints: \
M11 = (m1+m2) l1^2 + m2 l2^2 + 2 m2 l1 l2 cos q2 + J1, M12 = M21 = m2 l2^2 + m2 l1 l2 cos q2, \
M22 = m2 l2^2 + J2; C = h [[-q2', -(q1'+q2')], [q1', 0]] with h = m2 l1 l2 sin q2; \
G = g [(m1+m2) l1 cos q1 + m2 l2 cos(q1+q2), m2 l2 cos(q1+q2)]. \
q'' is obtained by a Cholesky solve of M q'' = tau + tau_ext + tau_d - C q' - G (no inverse).

model_form = paper_printed integrates eq. (37) exactly as printed, typos included: M22 replaced by \
M11, C = h [[-q1', -2 q1'], [0, q2']] and cos q2 instead of cos q1 in G1. It is not a mechanical \
system (its energy is not conserved); use it only to reproduce the printed equations.

Defaults are the paper's true arm: m1 = 0.5 kg, m2 = 1.5 kg, l1 = 1 m, l2 = 0.8 m, \
J1 = J2 = 5 kg.m2, g = 9.8 m/s2, and the Section 5.2 initial state q0 = (0.7, -0.1) rad, dq0 = 0. \
Non-positive or non-finite masses, lengths or inertias, a non-positive max_step or \
dopri_max_step, non-positive tolerances and negative noise amplitudes are rejected at \
fmi2ExitInitializationMode with the parameter's name.

Disturbance (disturbance = paper_5_2, the default): tau_d1 = s (8 sin t + 0.5 sin 200 pi t), \
tau_d2 = s (6 cos 2t + 0.5 sin 200 pi t) N.m, s = disturbance_scale (default 1), t the simulation \
time; evaluated at every stage of the integrator. disturbance = none sets tau_d = 0.

Inputs tau and tau_ext (N.m) are held constant over each communication step: the outputs have \
no direct feedthrough, a torque set at time t acts on [t, t + h].

Integration (integrator): rk4 (default) splits each communication step h into ceil(h / max_step) \
equal classical Runge-Kutta steps, max_step default 1e-4 s (100 steps per period of the 100 Hz \
disturbance term). dopri54 is the adaptive Dormand-Prince 5(4) pair with error test \
|err_i| <= abs_tol + rtol max(|x_i|, |x_i,new|) (RMS over q1, q2, q1', q2'), steps at most \
dopri_max_step (default 1e-3 s, 10 steps per period of the 100 Hz term, so the error estimate \
cannot step over it), the step size carried across communication steps and saved in the FMU \
state. rtol is the smaller of rel_tol (default 1e-8) and the tolerance passed to \
fmi2SetupExperiment, if one is given; abs_tol default 1e-10.

Outputs: q_true, dq_true are the integrated state; q, dq are the measurements q_true + n_q, \
dq_true + n_dq with n uniform in [-noise_q, noise_q] (rad) and [-noise_dq, noise_dq] (rad/s), \
independent per joint (defaults 0; the paper's Section 5.3 uses noise_q = 1e-3 rad). The noise \
is drawn once per communication point (at initialization, then after each successful step, \
four draws each time whatever the amplitudes) from a xoshiro256** generator seeded by seed \
through splitmix64; its state is part of the FMU state, so same seed gives identical outputs \
and a rollback with fmi2SetFMUstate reproduces them exactly. energy = 1/2 q'^T M q' + V with \
V = g [(m1+m2) l1 sin q1 + m2 l2 sin(q1+q2)] (so G = dV/dq), always with the consistent M.

A state that becomes non-finite (or a mass matrix that loses positive definiteness, possible \
only in the printed form) makes fmi2DoStep return fmi2Error with the time and the reason; the \
state is left as it was before the step.";
    const VARIABLES: &'static [VarDecl] = VARIABLES;
    const ENUMS: &'static [&'static EnumType] = &[&MODEL_FORM, &DISTURBANCE, &INTEGRATOR];

    fn new(_values: &Values) -> Self {
        Self {
            plant: None,
            tolerance: None,
            exchange: false,
        }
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
        check_step_bounds(values.get(Var::MaxStep), values.get(Var::DopriMaxStep))?;
        let params = params_from(values, self.tolerance);
        note_tolerance(diag, self.tolerance, &params.integrator);
        self.plant = Some(Plant::new(params, time)?);
        Ok(())
    }

    fn update_outputs(&mut self, _time: f64, values: &mut Values) {
        let Some(p) = &self.plant else { return };
        if self.exchange {
            values.set_array(Var::Q, &p.q_true().into());
            values.set_array(Var::Dq, &p.dq_true().into());
        } else {
            values.set_array(Var::Q, &p.q_measured().into());
            values.set_array(Var::Dq, &p.dq_measured().into());
        }
        values.set_array(Var::QTrue, &p.q_true().into());
        values.set_array(Var::DqTrue, &p.dq_true().into());
        values.set(Var::Energy, p.energy());
    }

    fn do_step(&mut self, time: f64, h: f64, values: &mut Values) -> ModelResult {
        let plant = self.plant.as_mut().ok_or("the plant is not initialized")?;
        let tau = Vector2::from(values.get_array(Var::Tau));
        let tau_ext = Vector2::from(values.get_array(Var::TauExt));
        plant
            .step(time, h, tau, tau_ext)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }

    fn save_state(&self, w: &mut StateWriter) {
        write_head(w, STATE_VERSION, self.tolerance);
        let Some(p) = &self.plant else {
            w.bool(false);
            return;
        };
        w.bool(true);
        write_params(w, p.params());
        let s = p.state();
        for x in [s.t, s.q[0], s.q[1], s.dq[0], s.dq[1]] {
            w.f64(x);
        }
        write_noise_state(w, &s.rng, &s.noise, s.h_next);
    }

    fn load_state(&mut self, r: &mut StateReader) -> ModelResult {
        let tolerance = read_head(r, STATE_VERSION, "TwoLinkArm")?;
        if !r.bool()? {
            *self = Self {
                plant: None,
                tolerance,
                exchange: self.exchange,
            };
            return Ok(());
        }
        let params = read_params(r)?;
        let mut x = [0.0; 5];
        for v in &mut x {
            *v = r.f64()?;
        }
        let mut noise = [0.0; 4];
        let (rng, h_next) = read_noise_state(r, &mut noise)?;
        // Plant::new validates the parameters; set_state checks the state is finite.
        let mut plant = Plant::new(params, x[0])?;
        plant.set_state(PlantState {
            t: x[0],
            q: Vector2::new(x[1], x[2]),
            dq: Vector2::new(x[3], x[4]),
            rng,
            noise,
            h_next,
        })?;
        *self = Self {
            plant: Some(plant),
            tolerance,
            exchange: self.exchange,
        };
        Ok(())
    }

    fn enter_model_exchange(
        &mut self,
        _time: f64,
        values: &mut Values,
        diag: &mut dyn Diagnostics,
    ) -> ModelResult {
        for (name, v) in [
            ("noise_q", values.get(Var::NoiseQ)),
            ("noise_dq", values.get(Var::NoiseDq)),
        ] {
            if v > 0.0 {
                diag.warning(&format!(
                    "{name} = {v}: sensor noise acts under Co-Simulation only; under Model Exchange q and dq are the true state"
                ));
            }
        }
        self.exchange = true;
        Ok(())
    }

    fn continuous_states(&self, x: &mut [f64]) {
        if let Some(p) = &self.plant {
            let (q, dq) = (p.q_true(), p.dq_true());
            x.copy_from_slice(&[q[0], q[1], dq[0], dq[1]]);
        }
    }

    fn set_continuous_states(&mut self, x: &[f64]) -> ModelResult {
        let plant = self.plant.as_mut().ok_or("the plant is not initialized")?;
        plant.set_arm_state(Vector2::new(x[0], x[1]), Vector2::new(x[2], x[3]));
        Ok(())
    }

    fn derivatives(&mut self, time: f64, values: &Values, dx: &mut [f64]) -> ModelResult {
        let plant = self.plant.as_ref().ok_or("the plant is not initialized")?;
        let applied = applied(values);
        let ddq = plant.acceleration(time, &applied).ok_or_else(|| {
            format!("at t = {time}, the accelerations are not finite (or the mass matrix is not positive definite)")
        })?;
        let dq = plant.dq_true();
        dx.copy_from_slice(&[dq[0], dq[1], ddq[0], ddq[1]]);
        Ok(())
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
        REFS.check(unknowns, knowns)?;
        let plant = self.plant.as_ref().ok_or("the plant is not initialized")?;
        let tau = plant.applied_torque(time, &applied(values));
        let d = plant
            .arm()
            .acceleration_derivatives(&plant.q_true(), &plant.dq_true(), &tau)
            .ok_or_else(|| format!("at t = {time}, the mass matrix is not positive definite"))?;
        PlantJacobian {
            ddq_dq: &d.ddq_dq,
            ddq_ddq: &d.ddq_ddq,
            minv: &d.minv,
            command_gain: &[1.0; 2],
        }
        .product(&REFS, unknowns, knowns, seed, out, product)
    }
}

/// `tau + tau_ext` of the inputs.
fn applied(values: &Values) -> Vector2<f64> {
    Vector2::from(values.get_array(Var::Tau)) + Vector2::from(values.get_array(Var::TauExt))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi::model::scalar_variables;
    use crate::fmi::values::Scalar;

    struct NoDiag;
    impl Diagnostics for NoDiag {
        fn warning(&mut self, _: &str) {}
        fn info(&mut self, _: &str) {}
    }

    fn started(set: &[(Scalar, f64)]) -> (TwoLinkArm, Values) {
        let mut v = Values::from_start(VARIABLES);
        for &(var, x) in set {
            v.set(var, x);
        }
        let mut m = TwoLinkArm::new(&v);
        m.initialize(0.0, &mut v, &mut NoDiag).unwrap();
        m.update_outputs(0.0, &mut v);
        (m, v)
    }

    #[test]
    fn defaults_are_the_papers() {
        let v = Values::from_start(VARIABLES);
        let p = params_from(&v, None);
        assert_eq!(p.arm, TwoLinkParams::paper_true());
        assert_eq!(p.form, TwoLinkForm::Consistent);
        assert_eq!(p.q0, [0.7, -0.1]);
        assert_eq!(p.dq0, [0.0, 0.0]);
        assert_eq!(p.disturbance, Disturbance::default());
        assert_eq!((p.noise_q, p.noise_dq), (0.0, 0.0));
        assert_eq!(p.integrator, Integrator::Rk4 { max_step: 1e-4 });
        // Names the other parts of the project code against.
        let variables = scalar_variables(VARIABLES);
        let names: Vec<&str> = variables.iter().map(|d| d.name.as_str()).collect();
        for n in [
            "tau[1]",
            "tau[2]",
            "tau_ext[1]",
            "tau_ext[2]",
            "q[1]",
            "q[2]",
            "dq[1]",
            "dq[2]",
            "q_true[1]",
            "q_true[2]",
            "dq_true[1]",
            "dq_true[2]",
            "energy",
            "m1",
            "m2",
            "l1",
            "l2",
            "J1",
            "J2",
            "g",
            "q0[1]",
            "q0[2]",
            "dq0[1]",
            "dq0[2]",
            "model_form",
            "disturbance",
            "disturbance_scale",
            "noise_q",
            "noise_dq",
            "seed",
            "integrator",
            "max_step",
            "rel_tol",
            "abs_tol",
        ] {
            assert!(names.contains(&n), "missing {n}");
        }
        // No output depends directly on the inputs.
        assert!(variables.iter().all(|d| !d.depends_on_inputs));
    }

    #[test]
    fn tolerance_precedence_is_the_stricter() {
        let mut v = Values::from_start(VARIABLES);
        v.set(Var::IntegratorSel, 2.0);
        let rtol = |t| match params_from(&v, t).integrator {
            Integrator::DormandPrince54 { rtol, .. } => rtol,
            _ => unreachable!(),
        };
        assert_eq!(rtol(None), 1e-8);
        assert_eq!(rtol(Some(1e-4)), 1e-8);
        assert_eq!(rtol(Some(1e-11)), 1e-11);
    }

    #[test]
    fn outputs_at_start_and_after_a_step() {
        let (mut m, mut v) = started(&[]);
        assert_eq!(v.get_array(Var::Q), [0.7, -0.1]);
        assert_eq!(v.get_array(Var::QTrue), [0.7, -0.1]);
        let e0 = v.get(Var::Energy);
        let arm =
            crate::dynamics::TwoLinkArm::new(TwoLinkParams::paper_true(), TwoLinkForm::Consistent);
        assert_eq!(e0, arm.energy(&Vector2::new(0.7, -0.1), &Vector2::zeros()));
        v.set(Var::Tau.element(1), 30.0);
        m.do_step(0.0, 1e-3, &mut v).unwrap();
        m.update_outputs(1e-3, &mut v);
        // Positive torque on joint 1 accelerates it positively (gravity is 19.3 N.m there).
        assert!(v.get(Var::DqTrue.element(1)) > 0.0);
        assert_eq!(v.get(Var::Q.element(1)), v.get(Var::QTrue.element(1)));
    }

    #[test]
    fn bad_parameters_fail_initialization_with_the_name() {
        for (var, x, name) in [
            (Var::M1, 0.0, "m1"),
            (Var::L2, -0.8, "l2"),
            (Var::J1, 0.0, "J1"),
            (Var::MaxStep, 0.0, "max_step"),
            (Var::DopriMaxStep, -1.0, "dopri_max_step"),
            (Var::NoiseQ, -1e-3, "noise_q"),
        ] {
            let mut v = Values::from_start(VARIABLES);
            v.set(var, x);
            let mut m = TwoLinkArm::new(&v);
            let e = m.initialize(0.0, &mut v, &mut NoDiag).unwrap_err();
            assert!(e.contains(name), "{name}: {e}");
        }
    }

    #[test]
    fn non_finite_state_fails_the_step_with_time_and_reason() {
        let (mut m, mut v) = started(&[]);
        v.set_array(Var::Tau, &[1e300, 1e300]);
        let e = m.do_step(0.0, 1.0, &mut v).unwrap_err();
        assert!(e.contains("at t = ") && e.contains("non-finite"), "{e}");
    }

    #[test]
    fn every_selection_survives_the_serialized_state() {
        for form in TwoLinkForm::ALL {
            for kind in DisturbanceKind::ALL {
                for integrator in IntegratorKind::ALL {
                    let (m, _) = started(&[
                        (Var::ModelForm, f64::from(form.to_fmi())),
                        (Var::DisturbanceSel, f64::from(kind.to_fmi())),
                        (Var::IntegratorSel, f64::from(integrator.to_fmi())),
                    ]);
                    let mut w = StateWriter::new();
                    m.save_state(&mut w);
                    let bytes = w.into_bytes();
                    let mut other = TwoLinkArm::new(&Values::from_start(VARIABLES));
                    other.load_state(&mut StateReader::new(&bytes)).unwrap();
                    let p = other.plant.as_ref().unwrap().params();
                    assert_eq!(p, m.plant.as_ref().unwrap().params());
                    assert_eq!(
                        (p.form, p.disturbance.kind, p.integrator.kind()),
                        (form, kind, integrator)
                    );
                }
            }
        }
    }

    #[test]
    fn save_and_load_roll_back_exactly() {
        for integ in [1.0, 2.0] {
            let (mut m, mut v) = started(&[
                (Var::NoiseQ, 1e-3),
                (Var::NoiseDq, 1e-2),
                (Var::Seed, -7.0),
                (Var::IntegratorSel, integ),
            ]);
            v.set(Var::Tau.element(1), 5.0);
            for i in 0..20 {
                m.do_step(i as f64 * 1e-3, 1e-3, &mut v).unwrap();
            }
            let mut w = StateWriter::new();
            m.save_state(&mut w);
            let bytes = w.into_bytes();
            let mut outs = vec![];
            for i in 20..40 {
                m.do_step(i as f64 * 1e-3, 1e-3, &mut v).unwrap();
                m.update_outputs((i + 1) as f64 * 1e-3, &mut v);
                outs.push(v.as_slice()[..13].to_vec());
            }
            // Into a fresh instance, as fmi2SetFMUstate on another instance would.
            let mut other = TwoLinkArm::new(&v);
            let mut r = StateReader::new(&bytes);
            other.load_state(&mut r).unwrap();
            r.finish().unwrap();
            for (k, i) in (20..40).enumerate() {
                other.do_step(i as f64 * 1e-3, 1e-3, &mut v).unwrap();
                other.update_outputs((i + 1) as f64 * 1e-3, &mut v);
                assert_eq!(v.as_slice()[..13], outs[k][..]);
            }
            // Truncated bytes are rejected.
            let mut r = StateReader::new(&bytes[..bytes.len() - 3]);
            assert!(TwoLinkArm::new(&v).load_state(&mut r).is_err());
        }
    }
}
