//! What every controller FMU shares, whatever its robot: the variables (declared once, for
//! N joints), the configuration they describe, and the FMU model over
//! [`SampledController`]. A controller FMU is a [`ControllerLayout`]: its identifier, its
//! nominal-model parameters and how it builds the nominal model from them.

use std::fmt::Debug;

use nalgebra::SVector;

use crate::control::{
    AdaptiveLaw, AnftsmcParams, AnsmcParams, ChiForm, CompensationParams, Controller,
    ControllerConfig, CtcParams, Inputs, Law, Output, Sample, SampledController, State,
    SuperTwistingParams, SurfaceParams, TorqueLimits,
};
use crate::dynamics::Manipulator;
use crate::fmi::codec::{StateReader, StateWriter};
use crate::fmi::model::{Diagnostics, EnumType, FmuModel, ModelResult, VarDecl};
use crate::fmi::values::{Array, Values};

use super::enumerations::{enum_type, selected};

pub static CONTROLLER: EnumType = enum_type::<Law>("Controller", "Control law");
pub static ADAPTIVE_LAW: EnumType =
    enum_type::<AdaptiveLaw>("AdaptiveLaw", "Adaptive law of L for ASTSMC and ASTSMCSC");
pub static CHI_FORM: EnumType =
    enum_type::<ChiForm>("ChiForm", "Auxiliary system (26) of ASTSMCSC");

/// The start values: Table 1 (with the defaults where the paper gives none), the same for
/// every joint, from the pure-Rust configuration.
pub const TABLE1: ControllerConfig<1> = ControllerConfig::table1(Law::Astsmc);

/// Default sample period, s: a 1 kHz torque loop, the DefaultExperiment's step.
pub const DEFAULT_SAMPLE_PERIOD: f64 = 1e-3;

/// Every controller FMU's variables for N joints, one line each in value-reference order:
/// the inputs, outputs and gains every controller has. A layout's nominal-model parameters go
/// between the two lists (after the torque limits, before the comparison laws' gains, where
/// the 2-link FMU has always had them). Written once, read twice: by
/// [`controller_variables!`](crate::controller_variables) for a layout's table and handles,
/// and below for the [`Handles`] struct. Names in the lines resolve where a layout is
/// declared (see [`declaration_scope`]).
#[doc(hidden)]
#[macro_export]
macro_rules! __controller_variable_list {
    ($then:ident { $($args:tt)* }) => {
        $crate::$then! { $($args)*
            [
                Q[N] => input("q", 0.0, "rad", "Measured angle of joint {i}").on_bus(&JOINT_STATES),
                Dq[N] => input("dq", 0.0, "rad/s", "Measured velocity of joint {i}").on_bus(&JOINT_STATES),
                QRef[N] => input("q_ref", 0.0, "rad", "Reference angle of joint {i}").on_bus(&REFERENCES),
                DqRef[N] => input("dq_ref", 0.0, "rad/s", "Reference velocity of joint {i}").on_bus(&REFERENCES),
                DdqRef[N] => input("ddq_ref", 0.0, "rad/s2", "Reference acceleration of joint {i}").on_bus(&REFERENCES),

                Tau[N] => output("tau", "N.m", "Saturated torque of joint {i} (what the plant gets), eq. (25)").feedthrough().on_bus(&TORQUES).clocked(),
                TauCmd[N] => output("tau_cmd", "N.m", "Commanded torque of joint {i} before saturation").feedthrough().clocked(),
                E[N] => output("e", "rad", "Tracking error q - q_ref of joint {i}").feedthrough().clocked(),
                S[N] => output("s", "rad/s", "Sliding variable of joint {i} (s_bar = s - chi for ASTSMCSC; the law's own surface for ANFTSMC/ANSMC)").feedthrough().clocked(),
                L => dimensionless_output("L", "Adaptive coefficient L at this communication point (ASTSMC/ASTSMCSC; L0 otherwise)").clocked(),
                Delta[N] => output("delta", "rad/s2", "delta of eq. (7) (ASTSMC/ASTSMCSC) or delta_hat of eq. (39) (ANSMC), joint {i}").clocked(),
                Chi[N] => output("chi", "rad/s", "Auxiliary state chi of eq. (26), joint {i} (ASTSMCSC; 0 otherwise)").clocked(),
                BHat[3] => dimensionless_output("b_hat", "Adaptive gains b0_hat, b1_hat, b2_hat of eq. (38) (ANFTSMC; 0 otherwise)")
                    .describe_each(&[
                        "Adaptive gain b0_hat of eq. (38) (ANFTSMC; 0 otherwise)",
                        "Adaptive gain b1_hat of eq. (38) (ANFTSMC; 0 otherwise)",
                        "Adaptive gain b2_hat of eq. (38) (ANFTSMC; 0 otherwise)",
                    ])
                    .clocked(),
                GainConditionOk => boolean_output("gain_condition_ok", GAIN_CONDITION_DOC),

                Controller => enumeration_parameter("controller", &CONTROLLER, TABLE1.law.ordinal(), "Control law"),
                AdaptiveLaw => enumeration_parameter("adaptive_law", &ADAPTIVE_LAW, TABLE1.st.adaptive_law.ordinal(), "Adaptive law of L (ASTSMC, ASTSMCSC)"),
                ChiForm => enumeration_parameter("chi_form", &CHI_FORM, TABLE1.comp.form.ordinal(), "Form of the auxiliary system (26) (ASTSMCSC)"),
                Alpha => dimensionless_parameter("alpha", TABLE1.surface.alpha, "Exponent alpha of the surface (2), 0 < alpha < 1"),
                Theta[N] => dimensionless_parameter("theta", 0.0, "Switching threshold theta of mu (3) on |e|^(1-alpha), joint {i} (> 0)")
                    .start_each(&[TABLE1.surface.theta.data.0[0][0]; N]),
                Hbar1[N] => parameter("hbar1", 0.0, "1/s", "Linear gain hbar1 of the surface (2), joint {i}").tunable()
                    .start_each(&[TABLE1.surface.hbar1.data.0[0][0]; N]),
                Hbar2[N] => dimensionless_parameter("hbar2", 0.0, "Gain hbar2 of the terminal term of the surface (2), joint {i}").tunable()
                    .start_each(&[TABLE1.surface.hbar2.data.0[0][0]; N]),
                K1[N] => dimensionless_parameter("k1", 0.0, "Gain k1 of eq. (7), joint {i}").tunable()
                    .start_each(&[TABLE1.st.k1.data.0[0][0]; N]),
                K2[N] => dimensionless_parameter("k2", 0.0, "Gain k2 of eq. (7), joint {i}").tunable()
                    .start_each(&[TABLE1.st.k2.data.0[0][0]; N]),
                K3[N] => dimensionless_parameter("k3", 0.0, "Gain k3 of eq. (7), joint {i}").tunable()
                    .start_each(&[TABLE1.st.k3.data.0[0][0]; N]),
                K4[N] => dimensionless_parameter("k4", 0.0, "Gain k4 of eq. (7), joint {i}").tunable()
                    .start_each(&[TABLE1.st.k4.data.0[0][0]; N]),
                L0 => dimensionless_parameter("L0", TABLE1.st.l0, "Initial adaptive coefficient L (> 0)"),
                LMin => dimensionless_parameter("L_min", TABLE1.st.l_min, "Floor L_min of law (8) (> 0)"),
                R => parameter("r", TABLE1.st.r, "1/s", "Rate r of laws (8) and (40) (> 0); with (8), sample_period must be shorter than L_min/r"),
                Kappa => parameter("kappa", TABLE1.st.kappa, "1/s", "Recovery rate kappa of law (8) below L_min (> 0)").tunable(),
                Sigma => parameter("sigma", TABLE1.st.sigma, "rad/s", "Dead zone sigma of law (8) on ||s|| (>= 0; not given by the paper)").tunable(),
                A[N] => parameter("a", 0.0, "1/s", "Decay rate a of the auxiliary system (26), joint {i}").tunable()
                    .start_each(&[TABLE1.comp.a.data.0[0][0]; N]),
                TauMax[N] => parameter("tau_max", 0.0, "N.m", "Upper torque limit tau_u of joint {i}, eq. (25)")
                    .start_each(&[TABLE1.limits.tau_max.data.0[0][0]; N]),
                TauMin[N] => parameter("tau_min", 0.0, "N.m", "Lower torque limit tau_l of joint {i}, eq. (25) (<= tau_max[{i}])")
                    .start_each(&[TABLE1.limits.tau_min.data.0[0][0]; N]),

            ]
            [
                AnftsmcL1[N] => dimensionless_parameter("anftsmc_l1", 0.0, "ANFTSMC surface gain l1, joint {i}").tunable()
                    .start_each(&[TABLE1.anftsmc.l1.data.0[0][0]; N]),
                AnftsmcL2[N] => dimensionless_parameter("anftsmc_l2", 0.0, "ANFTSMC surface gain l2, joint {i} (> 0)").tunable()
                    .start_each(&[TABLE1.anftsmc.l2.data.0[0][0]; N]),
                AnftsmcBeta1 => dimensionless_parameter("anftsmc_beta1", TABLE1.anftsmc.beta1, "ANFTSMC exponent beta1 (>= 1)"),
                AnftsmcBeta2 => dimensionless_parameter("anftsmc_beta2", TABLE1.anftsmc.beta2, "ANFTSMC exponent beta2 (1 < beta2 < 2)"),
                AnftsmcH[N] => parameter("anftsmc_h", 0.0, "1/s", "ANFTSMC linear reaching gain h, joint {i}").tunable()
                    .start_each(&[TABLE1.anftsmc.h.data.0[0][0]; N]),
                AnftsmcLambda0 => dimensionless_parameter("anftsmc_lambda0", TABLE1.anftsmc.lambda0, "ANFTSMC adaptation rate of b0_hat").tunable(),
                AnftsmcLambda1 => dimensionless_parameter("anftsmc_lambda1", TABLE1.anftsmc.lambda1, "ANFTSMC adaptation rate of b1_hat").tunable(),
                AnftsmcLambda2 => dimensionless_parameter("anftsmc_lambda2", TABLE1.anftsmc.lambda2, "ANFTSMC adaptation rate of b2_hat").tunable(),
                AnsmcRho[N] => parameter("ansmc_rho", 0.0, "1/s", "ANSMC surface gain rho, joint {i}").tunable()
                    .start_each(&[TABLE1.ansmc.rho.data.0[0][0]; N]),
                AnsmcG[N] => dimensionless_parameter("ansmc_G", 0.0, "ANSMC surface matrix G (diagonal), joint {i}").tunable()
                    .start_each(&[TABLE1.ansmc.g.data.0[0][0]; N]),
                AnsmcVarsigma1[N] => parameter("ansmc_varsigma1", 0.0, "1/s", "ANSMC reaching gain varsigma1, joint {i}").tunable()
                    .start_each(&[TABLE1.ansmc.varsigma1.data.0[0][0]; N]),
                AnsmcVarsigma2[N] => dimensionless_parameter("ansmc_varsigma2", 0.0, "ANSMC adaptation rate varsigma2 of delta_hat, joint {i}").tunable()
                    .start_each(&[TABLE1.ansmc.varsigma2.data.0[0][0]; N]),
                CtcKp[N] => parameter("ctc_kp", 0.0, "1/s2", "CTC_PD proportional gain Kp, joint {i} (not in the paper)").tunable()
                    .start_each(&[TABLE1.ctc.kp.data.0[0][0]; N]),
                CtcKd[N] => parameter("ctc_kd", 0.0, "1/s", "CTC_PD derivative gain Kd, joint {i} (not in the paper)").tunable()
                    .start_each(&[TABLE1.ctc.kd.data.0[0][0]; N]),
                SamplePeriod => parameter("sample_period", DEFAULT_SAMPLE_PERIOD, "s", "Sample period Ts of the controller (> 0; < L_min/r for ASTSMC/ASTSMCSC with paper_eq8); a communication step takes every sample instant it spans").sample_period(),
            ]
        }
    };
}

/// Declares a controller FMU's variables for N joints: [`__controller_variable_list!`]'s, with
/// the layout's nominal-model parameters (`nominal`, one line each as in
/// [`declare_variables!`](crate::declare_variables)) between the two lists. Also gives the
/// table's [`Handles`] as `HANDLES`.
#[macro_export]
macro_rules! controller_variables {
    ($name:ident, gain_condition_doc: $gain_condition_doc:expr, nominal: { $($nominal:tt)* }) => {
        #[allow(unused_imports)]
        use $crate::models::controller_core::declaration_scope::*;
        /// Description of `gain_condition_ok` for this layout.
        const GAIN_CONDITION_DOC: &str = $gain_condition_doc;
        $crate::__controller_variable_list!(__controller_layout { $name, { $($nominal)* } });
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __controller_layout {
    ($name:ident, { $($nominal:tt)* }
     [$($b:ident $([$bl:expr])? => $bd:ident ($($ba:tt)*) $(. $bm:ident ($($bma:tt)*))*),* $(,)?]
     [$($a:ident $([$al:expr])? => $ad:ident ($($aa:tt)*) $(. $am:ident ($($ama:tt)*))*),* $(,)?]
    ) => {
        $crate::declare_variables! {
            pub struct $name<const N: usize>: VARIABLES {
                $($b $([$bl])? => $bd($($ba)*) $(.$bm($($bma)*))*,)*
                $($nominal)*
                $($a $([$al])? => $ad($($aa)*) $(.$am($($ama)*))*,)*
            }
        }

        impl<const N: usize> $name<N> {
            /// The handles the shared controller model reads and writes.
            pub const HANDLES: $crate::models::controller_core::Handles<N> =
                $crate::models::controller_core::Handles { $($b: Self::$b,)* $($a: Self::$a,)* };
        }
    };
}

/// The names the lines of [`__controller_variable_list!`] use, imported where a layout is
/// declared.
pub mod declaration_scope {
    pub use super::{ADAPTIVE_LAW, CHI_FORM, CONTROLLER, DEFAULT_SAMPLE_PERIOD, TABLE1};
    pub use crate::models::{JOINT_STATES, REFERENCES, TORQUES};
}

#[doc(hidden)]
#[macro_export]
macro_rules! __controller_handles {
    ([$($b:ident $([$bl:expr])? => $bd:ident ($($ba:tt)*) $(. $bm:ident ($($bma:tt)*))*),* $(,)?]
     [$($a:ident $([$al:expr])? => $ad:ident ($($aa:tt)*) $(. $am:ident ($($ama:tt)*))*),* $(,)?]
    ) => {
        /// The value references of every variable a controller FMU has, whatever its nominal
        /// model: one field per line of [`__controller_variable_list!`], named as the
        /// variable's handle (`h.TauMax` is `Var::TauMax` of every layout).
        #[allow(non_snake_case)]
        #[derive(Clone, Copy, Debug)]
        pub struct Handles<const N: usize> {
            $(pub $b: $crate::__handle_type!($($bl)?),)*
            $(pub $a: $crate::__handle_type!($($al)?),)*
        }
    };
}

crate::__controller_variable_list!(__controller_handles {});

/// The handle type of a declaration: [`Scalar`](crate::fmi::values::Scalar) for a scalar,
/// [`Array`](crate::fmi::values::Array) for `Name[len]`.
#[doc(hidden)]
#[macro_export]
macro_rules! __handle_type {
    () => {
        $crate::fmi::values::Scalar
    };
    ($len:expr) => {
        $crate::fmi::values::Array<{ $len }>
    };
}

/// One controller FMU: its names, its variables (declared with
/// [`controller_variables!`](crate::controller_variables)) and its nominal model.
pub trait ControllerLayout<const N: usize>: Clone + Debug + Default + Send + 'static {
    const IDENTIFIER: &'static str;
    const DESCRIPTION: &'static str;
    const DOCUMENTATION: &'static str;
    const VARIABLES: &'static [VarDecl];
    const HANDLES: Handles<N>;
    type Nominal: Manipulator<N> + Clone + Debug + Send + 'static;

    /// The nominal model the parameters describe, after checking them.
    fn nominal(&self, v: &Values) -> Result<Self::Nominal, String>;
}

fn vector<const N: usize>(v: &Values, var: Array<N>) -> SVector<f64, N> {
    SVector::from(v.get_array(var))
}

/// The controller configuration the variables describe.
pub fn config_from<const N: usize>(h: &Handles<N>, v: &Values) -> ControllerConfig<N> {
    ControllerConfig {
        law: selected(v, h.Controller, Law::Astsmc),
        surface: SurfaceParams {
            alpha: v.get(h.Alpha),
            theta: vector(v, h.Theta),
            hbar1: vector(v, h.Hbar1),
            hbar2: vector(v, h.Hbar2),
        },
        st: SuperTwistingParams {
            k1: vector(v, h.K1),
            k2: vector(v, h.K2),
            k3: vector(v, h.K3),
            k4: vector(v, h.K4),
            l0: v.get(h.L0),
            l_min: v.get(h.LMin),
            r: v.get(h.R),
            kappa: v.get(h.Kappa),
            sigma: v.get(h.Sigma),
            adaptive_law: selected(v, h.AdaptiveLaw, AdaptiveLaw::PaperEq8),
        },
        comp: CompensationParams {
            a: vector(v, h.A),
            form: selected(v, h.ChiForm, ChiForm::Printed),
        },
        anftsmc: AnftsmcParams {
            l1: vector(v, h.AnftsmcL1),
            l2: vector(v, h.AnftsmcL2),
            beta1: v.get(h.AnftsmcBeta1),
            beta2: v.get(h.AnftsmcBeta2),
            h: vector(v, h.AnftsmcH),
            lambda0: v.get(h.AnftsmcLambda0),
            lambda1: v.get(h.AnftsmcLambda1),
            lambda2: v.get(h.AnftsmcLambda2),
        },
        ansmc: AnsmcParams {
            rho: vector(v, h.AnsmcRho),
            g: vector(v, h.AnsmcG),
            varsigma1: vector(v, h.AnsmcVarsigma1),
            varsigma2: vector(v, h.AnsmcVarsigma2),
        },
        ctc: CtcParams {
            kp: vector(v, h.CtcKp),
            kd: vector(v, h.CtcKd),
        },
        limits: TorqueLimits {
            tau_min: vector(v, h.TauMin),
            tau_max: vector(v, h.TauMax),
        },
    }
}

fn inputs_from<const N: usize>(h: &Handles<N>, v: &Values) -> Inputs<N> {
    Inputs::from_arrays(
        v.get_array(h.Q),
        v.get_array(h.Dq),
        v.get_array(h.QRef),
        v.get_array(h.DqRef),
        v.get_array(h.DdqRef),
    )
}

fn same_inputs<const N: usize>(a: &Inputs<N>, b: &Inputs<N>) -> bool {
    // Bitwise, so that -0.0 vs 0.0 or a changed NaN payload forces a fresh evaluation.
    let same = |x: &SVector<f64, N>, y: &SVector<f64, N>| {
        x.iter()
            .zip(y.iter())
            .all(|(p, q)| p.to_bits() == q.to_bits())
    };
    same(&a.q, &b.q)
        && same(&a.dq, &b.dq)
        && same(&a.q_ref, &b.q_ref)
        && same(&a.dq_ref, &b.dq_ref)
        && same(&a.ddq_ref, &b.ddq_ref)
}

/// What `load_state` read, applied once the restored values are available.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Restored<const N: usize> {
    state: State<N>,
    t0: f64,
    next: u64,
    held: Option<Sample<N>>,
}

/// Version of a controller model's part of the serialized state.
const STATE_VERSION: u32 = 2;

/// A controller FMU over [`SampledController`]; its variables and nominal model are the
/// layout's. The controller exists from initialization on.
#[derive(Clone, Debug)]
pub struct ControllerFmu<const N: usize, L: ControllerLayout<N>> {
    layout: L,
    ctrl: Option<SampledController<N, L::Nominal>>,
    /// The last evaluation and the inputs it was made for: `do_step` integrates with it when
    /// the inputs have not changed since (the usual case), so a step costs no second
    /// evaluation and uses exactly the derivatives behind the outputs read at t.
    last: Option<(Inputs<N>, Output<N>)>,
    /// (11) for the current gains (recomputed only when they change).
    gain_ok: bool,
    /// A state read by `load_state`, applied when the restored values are next available.
    restored: Option<Restored<N>>,
    /// Why the last change of tunable gains was refused; fails the next step.
    pending: Option<String>,
    /// The parameter values `follow_gains` last compared with the configuration in use
    /// (invalid after the controller is rebuilt). While they are unchanged so is the outcome,
    /// so a step need not rebuild and compare the whole configuration (which cost about a
    /// tenth of a step through the C API, three times per step). Its buffer is kept, so that
    /// following a change of gains does not allocate.
    params_seen: Vec<u64>,
    params_seen_valid: bool,
}

impl<const N: usize, L: ControllerLayout<N>> ControllerFmu<N, L> {
    /// A controller FMU for the nominal model of `layout` (before initialization).
    pub fn with_layout(layout: L) -> Self {
        Self {
            layout,
            ctrl: None,
            last: None,
            gain_ok: false,
            restored: None,
            pending: None,
            params_seen: Vec::new(),
            params_seen_valid: false,
        }
    }

    pub fn layout(&self) -> &L {
        &self.layout
    }

    /// The sampled controller, once initialized.
    pub fn sampled(&self) -> Option<&SampledController<N, L::Nominal>> {
        self.ctrl.as_ref()
    }

    /// Value reference of the first parameter: every variable from here on is a parameter,
    /// and none before (checked by a test), so `follow_gains` reads only `values[first..]`.
    pub const fn first_parameter() -> usize {
        L::HANDLES.Controller.index()
    }

    fn build(&self, v: &Values, t0: f64) -> Result<SampledController<N, L::Nominal>, String> {
        let nominal = self.layout.nominal(v)?;
        let c = Controller::new(config_from(&L::HANDLES, v), nominal).map_err(|e| e.0)?;
        SampledController::new(c, v.get(L::HANDLES.SamplePeriod), t0).map_err(|e| e.0)
    }

    /// Rebuilds the controller after `load_state`, from the values restored with it.
    fn apply_restored(&mut self, v: &Values) {
        let Some(r) = self.restored.take() else {
            return;
        };
        let restored = self.build(v, r.t0).and_then(|mut c| {
            c.restore(r.state, r.next, r.held)
                .map(|_| c)
                .map_err(|e| e.0)
        });
        match restored {
            Ok(c) => {
                self.gain_ok = c.controller().gain_condition().all_hold();
                self.ctrl = Some(c);
                self.pending = None;
            }
            Err(e) => self.pending = Some(format!("restoring the controller failed: {e}")),
        }
        self.last = None;
        self.params_seen_valid = false;
    }

    /// Takes over tunable gains changed between steps.
    fn follow_gains(&mut self, v: &Values) {
        let Some(c) = self.ctrl.as_mut().map(SampledController::controller_mut) else {
            return;
        };
        let params = &v.as_slice()[Self::first_parameter()..];
        // Bitwise, without an early exit, so that it vectorizes (a few ns); bitwise equal
        // values give the same configuration, and a -0.0 for 0.0 only costs a comparison.
        if self.params_seen_valid
            && params
                .iter()
                .zip(&self.params_seen)
                .fold(0, |acc, (x, s)| acc | (x.to_bits() ^ s))
                == 0
        {
            return;
        }
        self.params_seen.clear();
        self.params_seen.extend(params.iter().map(|x| x.to_bits()));
        self.params_seen_valid = true;
        let cfg = config_from(&L::HANDLES, v);
        if cfg == *c.config() {
            return;
        }
        match c.set_gains(cfg) {
            Ok(()) => {
                self.gain_ok = c.gain_condition().all_hold();
                self.pending = None;
            }
            Err(e) => self.pending = Some(format!("new gains refused: {e}")),
        }
    }
}

impl<const N: usize, L: ControllerLayout<N>> FmuModel for ControllerFmu<N, L> {
    const IDENTIFIER: &'static str = L::IDENTIFIER;
    const DESCRIPTION: &'static str = L::DESCRIPTION;
    const DOCUMENTATION: &'static str = L::DOCUMENTATION;
    const VARIABLES: &'static [VarDecl] = L::VARIABLES;
    const ENUMS: &'static [&'static EnumType] = &[&CONTROLLER, &ADAPTIVE_LAW, &CHI_FORM];

    fn new(_values: &Values) -> Self {
        Self::with_layout(L::default())
    }

    fn initialize(
        &mut self,
        time: f64,
        values: &mut Values,
        diag: &mut dyn Diagnostics,
    ) -> ModelResult {
        let c = self.build(values, time)?;
        inputs_from(&L::HANDLES, values)
            .check_finite()
            .map_err(|e| e.0)?;
        let g = c.controller().gain_condition();
        let law = c.controller().config().law;
        let text = format!("gain condition (11): {}", g.describe());
        if g.all_hold() {
            diag.info(&text);
        } else if law.is_super_twisting() {
            diag.warning(&format!(
                "{text}. Theorem 1's condition does not hold for these gains; running anyway"
            ));
        } else {
            diag.info(&format!("{text} (not used by {})", law.name()));
        }
        self.gain_ok = g.all_hold();
        self.ctrl = Some(c);
        self.last = None;
        self.restored = None;
        self.pending = None;
        self.params_seen_valid = false;
        // Sized here, so that following a change of gains between steps does not allocate.
        self.params_seen
            .reserve(values.len().saturating_sub(Self::first_parameter()));
        Ok(())
    }

    fn update_outputs(&mut self, _time: f64, values: &mut Values) {
        self.apply_restored(values);
        self.follow_gains(values);
        let Some(c) = &self.ctrl else { return };
        let h = &L::HANDLES;
        let inp = inputs_from(h, values);
        // A fresh evaluation at a sample instant, the last sample's values between samples.
        let (shown, out) = c.shown(&inp);
        let x = &shown.state;
        values.set_array(h.Tau, &shown.tau.into());
        values.set_array(h.TauCmd, &shown.tau_cmd.into());
        values.set_array(h.E, &shown.e.into());
        values.set_array(h.S, &shown.s.into());
        values.set(h.L, x.l);
        values.set_array(h.Delta, &x.delta.into());
        values.set_array(h.Chi, &x.chi.into());
        values.set_array(h.BHat, &x.b_hat);
        values.set_bool(h.GainConditionOk, self.gain_ok);
        self.last = out.map(|o| (inp, o));
    }

    fn do_step(&mut self, time: f64, h: f64, values: &mut Values) -> ModelResult {
        self.apply_restored(values);
        self.follow_gains(values);
        if let Some(e) = &self.pending {
            return Err(e.clone());
        }
        let c = self
            .ctrl
            .as_mut()
            .ok_or("the controller is not initialized")?;
        let inp = inputs_from(&L::HANDLES, values);
        inp.check_finite().map_err(|e| e.0)?;
        let at_t = match &self.last {
            Some((i, o)) if same_inputs(i, &inp) => Some(*o),
            _ => None,
        };
        // Every sample instant in [time, time + h), with the inputs held. Finite but huge
        // inputs can overflow the law: a sample then fails instead of hiding an inf.
        c.step(time, h, &inp, at_t).map_err(|e| e.0)?;
        self.last = None;
        Ok(())
    }

    fn save_state(&self, w: &mut StateWriter) {
        w.u32(STATE_VERSION);
        // A state restored but not yet applied is still the state of this instance.
        let saved = self.restored.or_else(|| {
            self.ctrl.as_ref().map(|c| Restored {
                state: *c.controller().state(),
                t0: c.clock().t0(),
                next: c.clock().next(),
                held: c.held().copied(),
            })
        });
        let Some(r) = saved else {
            w.bool(false);
            return;
        };
        w.bool(true);
        write_state(w, &r.state);
        w.f64(r.t0);
        w.u64(r.next);
        w.bool(r.held.is_some());
        if let Some(h) = &r.held {
            for v in [h.tau, h.tau_cmd, h.e, h.s] {
                for x in v.iter() {
                    w.f64(*x);
                }
            }
            write_state(w, &h.state);
        }
    }

    fn load_state(&mut self, r: &mut StateReader) -> ModelResult {
        let version = r.u32()?;
        if version != STATE_VERSION {
            return Err(format!(
                "serialized {} state has version {version}, this FMU reads {STATE_VERSION}",
                L::IDENTIFIER
            ));
        }
        if !r.bool()? {
            *self = Self::with_layout(self.layout.clone());
            return Ok(());
        }
        let state = read_state(r)?;
        let t0 = r.f64()?;
        let next = r.u64()?;
        let held = if r.bool()? {
            let mut v = [SVector::<f64, N>::zeros(); 4];
            for x in &mut v {
                for e in x.iter_mut() {
                    *e = r.f64()?;
                }
            }
            Some(Sample {
                tau: v[0],
                tau_cmd: v[1],
                e: v[2],
                s: v[3],
                state: read_state(r)?,
            })
        } else {
            None
        };
        if !t0.is_finite()
            || held.is_some_and(|h| {
                !h.tau
                    .iter()
                    .chain(&h.tau_cmd)
                    .chain(&h.e)
                    .chain(&h.s)
                    .all(|x| x.is_finite())
            })
        {
            return Err("serialized controller state holds a non-finite value".into());
        }
        *self = Self {
            restored: Some(Restored {
                state,
                t0,
                next,
                held,
            }),
            ..Self::with_layout(self.layout.clone())
        };
        Ok(())
    }
}

fn write_state<const N: usize>(w: &mut StateWriter, x: &State<N>) {
    for v in x.delta.iter() {
        w.f64(*v);
    }
    w.f64(x.l);
    for v in x.chi.iter() {
        w.f64(*v);
    }
    for v in x.b_hat {
        w.f64(v);
    }
}

fn read_state<const N: usize>(r: &mut StateReader) -> ModelResult<State<N>> {
    let mut x = State::<N>::zero();
    for v in x.delta.iter_mut() {
        *v = r.f64()?;
    }
    x.l = r.f64()?;
    for v in x.chi.iter_mut() {
        *v = r.f64()?;
    }
    for v in &mut x.b_hat {
        *v = r.f64()?;
    }
    if !x.is_finite() {
        return Err("serialized controller state holds a non-finite value".into());
    }
    Ok(x)
}
