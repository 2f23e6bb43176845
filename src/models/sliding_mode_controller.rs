//! The `SlidingModeController` FMU: the paper's controllers over [`crate::control`], with the
//! nominal 2-link model of [`crate::dynamics`]. Everything but the nominal model is shared
//! with the controllers of other robots ([`super::controller_core`]).

use crate::control::ControllerConfig;
use crate::dynamics::{TwoLinkArm, TwoLinkForm, TwoLinkParams};
use crate::fmi::model::VarDecl;
use crate::fmi::values::Values;

pub use super::controller_core::{
    ADAPTIVE_LAW, CHI_FORM, CONTROLLER, ControllerFmu, ControllerLayout, DEFAULT_SAMPLE_PERIOD,
    Handles,
};

/// The start values of the nominal model: Section 5.2's.
const NOMINAL: TwoLinkParams = TwoLinkParams::paper_nominal();

crate::controller_variables!(
    TwoLinkControllerVar,
    gain_condition_doc: "Whether the gain condition (11) 9 k1^2 k2^2 + 8 k2^2 k3 < 4 k3 k4 holds on both joints",
    nominal: {
                M1Nom => parameter("m1_nom", NOMINAL.m1, "kg", "Nominal point mass of link 1 (m10, > 0)"),
                M2Nom => parameter("m2_nom", NOMINAL.m2, "kg", "Nominal point mass of link 2 (m20, > 0)"),
                L1Nom => parameter("l1_nom", NOMINAL.l1, "m", "Nominal length of link 1 (l10, > 0)"),
                L2Nom => parameter("l2_nom", NOMINAL.l2, "m", "Nominal length of link 2 (l20, > 0)"),
                J1Nom => parameter("J1_nom", NOMINAL.j1, "kg.m2", "Nominal inertia at joint 1 (J10, > 0)"),
                J2Nom => parameter("J2_nom", NOMINAL.j2, "kg.m2", "Nominal inertia at joint 2 (J20, > 0)"),
                GNom => parameter("g_nom", NOMINAL.g, "m/s2", "Nominal gravitational acceleration"),
    }
);

/// Typed handles to the 2-link controller's variables.
pub type Var = TwoLinkControllerVar<2>;
/// The variable declarations, in value-reference order.
pub const VARIABLES: &[VarDecl] = Var::VARIABLES;

/// The 2-link controller: the nominal model is the paper's closed-form arm (eq. 37, consistent
/// form) with the parameters `m1_nom` ... `g_nom`.
#[derive(Clone, Copy, Debug, Default)]
pub struct TwoLinkNominal;

/// The controller FMU of the paper's 2-link arm.
pub type SlidingModeController = ControllerFmu<2, TwoLinkNominal>;

impl ControllerLayout<2> for TwoLinkNominal {
    const IDENTIFIER: &'static str = "SlidingModeController";
    const DESCRIPTION: &'static str = "Adaptive super-twisting sliding-mode control (ASTSMC, ASTSMCSC) of a 2-link arm, with the paper's comparison controllers";
    const DOCUMENTATION: &'static str = "\
Sampling: the controller is a sampled-data controller with period sample_period (Ts, default \
1 ms) on the grid t_k = t0 + k Ts from the start time t0, independent of the communication \
step. At each sample instant it evaluates the law for its inputs and advances its internal \
states (delta, L, chi, b_hat, delta_hat) by one forward-Euler step of Ts with the derivatives \
of that evaluation; every output is then held until the next sample (zero-order hold). \
fmi2DoStep(t, h) takes every sample instant in [t, t + h), each with the inputs held at their \
values at t, so any communication step works: h = Ts gives one sample per step; h = n Ts \
gives n; h < Ts or h not a multiple of Ts gives the samples that fall inside the step (none \
for some steps). At a communication point that is a sample instant, tau, tau_cmd, e and s are \
functions of the inputs at that point and of the internal state there (direct feedthrough, \
declared in ModelStructure: fmi2GetReal after fmi2SetReal returns the torque for the inputs \
just set, any number of times), and L, delta, chi and b_hat are that state. At a point between \
samples every output is that of the last sample, whatever the inputs set since. A sample \
instant within 1e-6 Ts of a communication point counts as that point. Tunable gains changed \
between samples take effect at the next sample. Torques are N.m, angles rad.

Notation: e = q - q_ref, de = dq - dq_ref, M0, C0, G0 the nominal model (m1_nom ... g_nom, \
consistent form of eq. (37), evaluated once per update), mu and wp of eqs. (2)-(3), \
sig^a(x) = |x|^a sign(x), sign(0) = 0. Every law computes tau_cmd = C0 dq + G0 + M0 v and \
tau = min(max(tau_cmd, tau_min), tau_max) per joint, eq. (25); default limits +-1e6 N.m do not \
bind.

ASTSMC (eq. 7): s = de + hbar1 e + hbar2 mu(e) sig^alpha(e); v = ddq_ref - hbar1 de - dwp \
- k1 sqrt(L) sig^(1/2)(s) - k2 L s - (dL/L) s + delta; ddelta = -k3 L sign(s) - k4 L^2 s. \
dwp is eq. (6): alpha hbar2 |e|^(alpha-1) de if |e|^(1-alpha) >= theta; \
alpha hbar2 sin(x)|e|^(alpha-1) de + cos(x) hbar2 pi (1-alpha)/(2 theta) de with \
x = (pi/2)|e|^(1-alpha)/theta if 0 < |e|^(1-alpha) < theta (computed as \
hbar2 de (pi/(2 theta)) (alpha sin(x)/x + (1-alpha) cos(x)), the same value without overflow \
for tiny e); hbar2 pi/(2 theta) de at e = 0. dL is the adaptive law evaluated at t: \
adaptive_law = paper_eq8: dL = r sign(||s|| - sigma) while L >= L_min, kappa below; \
ref29_eq40: dL = r while ||s|| > 0, else 0. L(0) = L0, delta(0) = 0.

ASTSMCSC (eqs. 25-30): s_bar = s - chi replaces s in v, ddelta and the adaptive law (30), and \
v has the extra term -a chi. chi_form = printed: dchi = -a chi + (tau - tau_cmd) as printed in \
(26); m0_scaled: dchi = -a chi + M0^-1 (tau - tau_cmd), with which the chi terms cancel \
exactly in ds_bar (with the printed form they cancel only if M0 = I). chi(0) = 0. Without \
saturation and with chi = 0 ASTSMCSC equals ASTSMC exactly.

ANFTSMC (eq. 38): s = e + l1 sig^beta1(e) + l2 sig^beta2(de); v = ddq_ref \
- |de|^(2-beta2) (1 + beta1 l1 |e|^(beta1-1)) sign(de)/(beta2 l2) - h s \
- (b0 + b1 ||q|| + b2 ||dq||^2) sign(s); db_j = lambda_j ||s|| ||de||^(beta2-1) times \
(1, ||q||, ||dq||^2); b_hat(0) = 0.

ANSMC (eq. 39, read with tau'0 = C0 dq + G0 + M0 ddq_ref, the printed 'M0 ddq_d sign(s)' being \
a typesetting slip): s = G (de + rho e); v = ddq_ref - rho de + G (-varsigma1 s \
- delta_hat sign(s)); ddelta_hat = varsigma2 ||G s||; delta_hat(0) = 0 (output as delta).

CTC_PD (baseline, not in the paper): v = ddq_ref - ctc_kd de - ctc_kp e; s reports the \
surface (2).

Gain condition (11), 9 k1^2 k2^2 + 8 k2^2 k3 < 4 k3 k4 per joint: logged at initialization \
with the numbers (with status fmi2Warning in category logStatusWarning when it fails for \
ASTSMC/ASTSMCSC, info in logEvents otherwise; fmi2ExitInitializationMode returns fmi2OK \
either way) and output as gain_condition_ok; it is never a reason to refuse. Table 1's gains \
(all 1) violate it (17 >= 4). (11) is exactly positive definiteness of Omega1 with entry (2,2) = 5 k2^2 + 2 k4; \
the Omega1 printed in (18) has k2^2 + 2 k4 there, which would need 16 k2^2 k3 instead of 8.

Defaults are Table 1 (alpha = 0.5, theta = 0.1, hbar1 = hbar2 = k1..k4 = 1, L0 = 1, L_min = 0.1, \
r = 10, kappa = 2; ANFTSMC l1 = l2 = 0.1, beta1 = 2, beta2 = 1.5, h = 5, lambda = 50, 50, 20; \
ANSMC rho = 5, G = 1, varsigma1 = 20, varsigma2 = 10), the nominal model of Section 5.2 \
(m1_nom = 0.3 kg, m2_nom = 1 kg, l1_nom = 1 m, l2_nom = 0.8 m, J1_nom = J2_nom = 3 kg.m2, \
g_nom = 9.8 m/s2) and, where the paper gives nothing: sigma = 0.05 rad/s, a = 5 1/s \
(Section 5.4), ctc_kp = 100 1/s2, ctc_kd = 20 1/s, tau limits +-1e6 N.m, sample_period = \
1 ms (the DefaultExperiment's step).

Rejected at fmi2ExitInitializationMode with the reason: alpha outside (0, 1); theta, L0, \
L_min, r or kappa not positive; sigma negative; tau_min > tau_max; anftsmc_l2 not positive, \
anftsmc_beta1 < 1, anftsmc_beta2 outside (1, 2); non-positive nominal masses, lengths or \
inertias; a sample_period that is not positive, or for ASTSMC/ASTSMCSC with paper_eq8 not \
shorter than L_min/r (inside the dead zone L falls by r Ts per sample); any non-finite \
parameter. fmi2DoStep fails with the reason on non-finite inputs, on finite inputs so large \
that tau_cmd, tau, e or s overflow, on a step spanning more than 1e6 samples (1000 s at \
1 ms), on a non-finite state, and after a refused change of tunable gains (the previous gains \
stay in use). Tunable between steps: \
hbar1, hbar2, k1..k4, kappa, sigma, a and the ANFTSMC, ANSMC and CTC_PD gains; structural \
choices (controller, adaptive_law, chi_form), alpha, theta, L0, L_min, r, the exponents, the \
limits, the nominal model and sample_period are fixed.";
    const VARIABLES: &'static [VarDecl] = VARIABLES;
    const HANDLES: Handles<2> = Var::HANDLES;
    type Nominal = TwoLinkArm;

    fn nominal(&self, v: &Values) -> Result<TwoLinkArm, String> {
        Ok(TwoLinkArm::new(nominal_from(v)?, TwoLinkForm::Consistent))
    }
}

/// The controller configuration the variables describe.
pub fn config_from(v: &Values) -> ControllerConfig<2> {
    super::controller_core::config_from(&Var::HANDLES, v)
}

/// The nominal model the variables describe, after checking it.
pub fn nominal_from(v: &Values) -> Result<TwoLinkParams, String> {
    let p = TwoLinkParams {
        m1: v.get(Var::M1Nom),
        m2: v.get(Var::M2Nom),
        l1: v.get(Var::L1Nom),
        l2: v.get(Var::L2Nom),
        j1: v.get(Var::J1Nom),
        j2: v.get(Var::J2Nom),
        g: v.get(Var::GNom),
    };
    for (name, x) in [
        ("m1_nom", p.m1),
        ("m2_nom", p.m2),
        ("l1_nom", p.l1),
        ("l2_nom", p.l2),
        ("J1_nom", p.j1),
        ("J2_nom", p.j2),
    ] {
        if !(x > 0.0 && x.is_finite()) {
            return Err(format!(
                "{name} = {x} is invalid: a nominal mass, length or inertia must be positive and finite"
            ));
        }
    }
    if !p.g.is_finite() {
        return Err(format!("g_nom = {} is invalid: it must be finite", p.g));
    }
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closed_loop::{LoopSpec, run};
    use crate::control::{ChiForm, Law};
    use crate::fmi::codec::{StateReader, StateWriter};
    use crate::fmi::model::{Causality, scalar_variables};
    use crate::fmi::model::{Diagnostics, FmuModel};
    use crate::fmi::values::Scalar;
    use crate::models::joint_trajectory::{self, JointTrajectory};
    use crate::models::two_link_arm::{self, TwoLinkArm as ArmFmu};

    #[derive(Default)]
    struct Log {
        warnings: Vec<String>,
        infos: Vec<String>,
    }
    impl Diagnostics for Log {
        fn warning(&mut self, m: &str) {
            self.warnings.push(m.to_string());
        }
        fn info(&mut self, m: &str) {
            self.infos.push(m.to_string());
        }
    }

    fn start(set: &[(Scalar, f64)]) -> (SlidingModeController, Values, Log) {
        let mut v = Values::from_start(VARIABLES);
        for &(var, x) in set {
            v.set(var, x);
        }
        let mut m = SlidingModeController::new(&v);
        let mut log = Log::default();
        m.initialize(0.0, &mut v, &mut log).unwrap();
        m.update_outputs(0.0, &mut v);
        (m, v, log)
    }

    fn rejected(set: &[(Scalar, f64)], needle: &str) {
        let mut v = Values::from_start(VARIABLES);
        for &(var, x) in set {
            v.set(var, x);
        }
        let mut m = SlidingModeController::new(&v);
        let e = m
            .initialize(0.0, &mut v, &mut Log::default())
            .expect_err(needle);
        assert!(e.contains(needle), "'{e}' should mention '{needle}'");
    }

    #[test]
    fn defaults_are_table_1_and_the_names_are_the_agreed_ones() {
        let v = Values::from_start(VARIABLES);
        assert_eq!(config_from(&v), ControllerConfig::table1(Law::Astsmc));
        assert_eq!(nominal_from(&v).unwrap(), TwoLinkParams::paper_nominal());
        let variables = scalar_variables(VARIABLES);
        let names: Vec<&str> = variables.iter().map(|d| d.name.as_str()).collect();
        for n in [
            "q[1]",
            "q[2]",
            "dq[1]",
            "dq[2]",
            "q_ref[1]",
            "q_ref[2]",
            "dq_ref[1]",
            "dq_ref[2]",
            "ddq_ref[1]",
            "ddq_ref[2]",
            "tau[1]",
            "tau[2]",
            "tau_cmd[1]",
            "tau_cmd[2]",
            "e[1]",
            "e[2]",
            "s[1]",
            "s[2]",
            "L",
            "delta[1]",
            "delta[2]",
            "chi[1]",
            "chi[2]",
            "gain_condition_ok",
            "controller",
            "adaptive_law",
            "alpha",
            "theta[1]",
            "hbar1[1]",
            "hbar2[2]",
            "k1[1]",
            "k4[2]",
            "L0",
            "L_min",
            "r",
            "kappa",
            "sigma",
            "a[1]",
            "chi_form",
            "tau_max[1]",
            "tau_min[2]",
            "m1_nom",
            "m2_nom",
            "l1_nom",
            "l2_nom",
            "J1_nom",
            "J2_nom",
            "g_nom",
            "anftsmc_l1[1]",
            "anftsmc_l2[2]",
            "anftsmc_beta1",
            "anftsmc_beta2",
            "anftsmc_h[1]",
            "anftsmc_lambda0",
            "anftsmc_lambda1",
            "anftsmc_lambda2",
            "ansmc_rho[1]",
            "ansmc_G[2]",
            "ansmc_varsigma1[1]",
            "ansmc_varsigma2[2]",
            "ctc_kp[1]",
            "ctc_kd[2]",
            "sample_period",
        ] {
            assert!(names.contains(&n), "missing {n}");
        }
        for (i, a) in names.iter().enumerate() {
            assert!(!names[i + 1..].contains(a), "duplicate {a}");
        }
        // Feedthrough exactly on the outputs computed from the inputs at t.
        for d in variables
            .iter()
            .filter(|d| d.causality == Causality::Output)
        {
            let ft = ["tau[", "tau_cmd[", "e[", "s["]
                .iter()
                .any(|p| d.name.starts_with(p));
            assert_eq!(d.depends_on_inputs, ft, "{}", d.name);
        }
        // follow_gains compares values[SlidingModeController::first_parameter()..]: exactly the parameters.
        for (i, d) in variables.iter().enumerate() {
            assert_eq!(
                d.causality == Causality::Parameter,
                i >= SlidingModeController::first_parameter(),
                "{}",
                d.name
            );
        }
        assert_eq!(CONTROLLER.value_of("CTC_PD"), Some(5));
        assert_eq!(ADAPTIVE_LAW.value_of("ref29_eq40"), Some(2));
        assert_eq!(CHI_FORM.value_of("m0_scaled"), Some(2));
    }

    #[test]
    fn invalid_parameters_are_rejected_with_reasons() {
        rejected(&[(Var::Alpha, 1.0)], "alpha");
        rejected(&[(Var::Alpha, 0.0)], "alpha");
        rejected(&[(Var::Theta.element(2), 0.0)], "theta[2]");
        rejected(&[(Var::LMin, -0.1)], "L_min");
        rejected(&[(Var::L0, 0.0)], "L0");
        rejected(&[(Var::R, 0.0)], "r must");
        rejected(
            &[
                (Var::TauMin.element(1), 40.0),
                (Var::TauMax.element(1), 35.0),
            ],
            "tau_min[1] = 40 exceeds tau_max[1] = 35",
        );
        rejected(&[(Var::M1Nom, 0.0)], "m1_nom");
        rejected(&[(Var::K2.element(1), f64::NAN)], "k2[1]");
        rejected(&[(Var::Dq.element(2), f64::INFINITY)], "dq[2]");
        rejected(
            &[(Var::SamplePeriod, 0.0)],
            "sample_period must be positive",
        );
        rejected(&[(Var::SamplePeriod, f64::NAN)], "sample_period");
        // Table 1: L_min / r = 0.01 s; law (8) would drive L to zero with Ts = 10 ms.
        rejected(
            &[(Var::SamplePeriod, 0.01)],
            "shorter than L_min/r = 0.01 s",
        );
        rejected(
            &[(Var::SamplePeriod, 0.005), (Var::LMin, 0.04)],
            "L_min/r = 0.004",
        );
        // Laws without L take any period.
        start(&[(Var::SamplePeriod, 0.05), (Var::Controller, 3.0)]);
    }

    #[test]
    fn every_communication_step_runs_and_one_period_steps_equal_the_loop_at_that_period() {
        let steps_in = |h: f64| (2.0 / h).round() as usize;
        let plant_set = [];
        // Scenario 5.2 for 2 s at 1 ms is the reference; the error at 2 s is what it gives.
        let (_, e_ref) = cosim_at(&[], &plant_set, 1.0, steps_in(1e-3), 1e-3);
        let end_ref = e_ref.last().unwrap()[0]
            .abs()
            .max(e_ref.last().unwrap()[1].abs());
        for h in [0.5e-3, 3e-3, 32e-3, 0.1] {
            for law in 1..=5 {
                let ctrl_set = [(Var::Controller, f64::from(law))];
                let (taus, errs) = cosim_at(&ctrl_set, &plant_set, 1.0, steps_in(h), h);
                assert!(
                    taus.iter().chain(&errs).flatten().all(|x| x.is_finite()),
                    "h = {h}, law {law}"
                );
            }
            let (_, errs) = cosim_at(&[], &plant_set, 1.0, steps_in(h), h);
            let end = errs.last().unwrap()[0]
                .abs()
                .max(errs.last().unwrap()[1].abs());
            eprintln!("h = {h}: |e(2 s)| = {end:.3e} (1 ms: {end_ref:.3e})");
            assert!(end < 0.05, "h = {h}: ASTSMC lost track, |e(2 s)| = {end}");
        }
        // A sample period of 2 ms stepped at 2 ms is the controller stepped at 2 ms.
        let ctrl_set = [(Var::SamplePeriod, 2e-3)];
        let (taus, _) = cosim_at(&ctrl_set, &plant_set, 1.0, 200, 2e-3);
        let mut spec = LoopSpec::paper_5_2(Law::Astsmc);
        spec.h = 2e-3;
        spec.steps = 200;
        let r = run(&spec).unwrap();
        for (k, (a, b)) in taus.iter().zip(&r.tau).enumerate() {
            assert_eq!(a, b, "step {k}");
        }
    }

    #[test]
    fn between_samples_the_outputs_hold_the_last_sample() {
        let (mut m, mut v, _) = start(&[(Var::Q.element(1), 0.2)]);
        let tau0 = v.get_array(Var::Tau);
        m.do_step(0.0, 0.5e-3, &mut v).unwrap();
        // 0.5 ms: no sample since 0; new inputs change nothing shown.
        v.set(Var::Q.element(1), 0.4);
        m.update_outputs(0.5e-3, &mut v);
        assert_eq!(v.get_array(Var::Tau), tau0);
        assert_eq!(v.get(Var::E.element(1)), 0.2);
        assert_eq!(v.get(Var::L), 1.0);
        m.do_step(0.5e-3, 0.5e-3, &mut v).unwrap();
        // 1 ms: a sample instant; the outputs follow the inputs at 1 ms and the state there.
        m.update_outputs(1e-3, &mut v);
        assert_eq!(v.get(Var::E.element(1)), 0.4);
        assert_eq!(v.get(Var::L), 1.0 + 10.0 * 1e-3);
        assert_ne!(v.get_array(Var::Tau), tau0);
    }

    #[test]
    fn the_gain_condition_is_logged_with_numbers_and_never_refuses() {
        let (_, v, log) = start(&[]);
        assert!(!v.get_bool(Var::GainConditionOk));
        assert_eq!(log.warnings.len(), 1);
        let w = &log.warnings[0];
        assert!(
            w.contains("= 17 >= 4 k3 k4 = 4") && w.contains("VIOLATED"),
            "{w}"
        );
        // Gains satisfying (11): k4 = 10 gives 4 k3 k4 = 40 > 17.
        let (_, v, log) = start(&[(Var::K4.element(1), 10.0), (Var::K4.element(2), 10.0)]);
        assert!(v.get_bool(Var::GainConditionOk));
        assert!(log.warnings.is_empty());
        assert!(log.infos.iter().any(|m| m.contains("holds")));
        // Not a warning for laws that do not use the gains.
        let (_, _, log) = start(&[(Var::Controller, 4.0)]);
        assert!(log.warnings.is_empty());
    }

    #[test]
    fn outputs_follow_the_inputs_set_and_steps_reject_non_finite_inputs() {
        let (mut m, mut v, _) = start(&[]);
        let tau0 = v.get_array(Var::Tau);
        v.set(Var::Q.element(1), 0.3);
        m.update_outputs(0.0, &mut v);
        let tau1 = v.get_array(Var::Tau);
        assert_ne!(tau0, tau1);
        m.update_outputs(0.0, &mut v);
        assert_eq!(v.get_array(Var::Tau), tau1, "repeated evaluation is pure");
        assert_eq!(v.get(Var::E.element(1)), 0.3);
        assert_eq!(v.get(Var::L), 1.0);
        m.do_step(0.0, 1e-3, &mut v).unwrap();
        m.update_outputs(1e-3, &mut v);
        assert_eq!(v.get(Var::L), 1.0 + 10.0 * 1e-3, "‖s‖ > σ: L rises at r");
        v.set(Var::QRef.element(2), f64::NAN);
        m.update_outputs(1e-3, &mut v);
        let e = m.do_step(1e-3, 1e-3, &mut v).unwrap_err();
        assert!(e.contains("q_ref[2]"), "{e}");
        // Huge finite inputs overflow the law: the step fails instead of hiding an inf.
        for law in 1..=5 {
            let (mut m, mut v, _) = start(&[(Var::Controller, law as f64)]);
            v.set(Var::Q.element(1), 1e308);
            v.set(Var::QRef.element(1), -1e308);
            m.update_outputs(0.0, &mut v);
            let e = m.do_step(0.0, 1e-3, &mut v).unwrap_err();
            assert!(e.contains("not finite"), "law {law}: {e}");
        }
    }

    #[test]
    fn tunable_gains_take_effect_and_bad_ones_fail_the_next_step() {
        let (mut m, mut v, _) = start(&[(Var::Q.element(1), 0.2)]);
        let before = v.get_array(Var::Tau);
        v.set(Var::K2.element(1), 5.0);
        m.update_outputs(0.0, &mut v);
        assert_ne!(v.get_array(Var::Tau), before);
        m.do_step(0.0, 1e-3, &mut v).unwrap();
        v.set(Var::Sigma, -1.0);
        m.update_outputs(1e-3, &mut v);
        let e = m.do_step(1e-3, 1e-3, &mut v).unwrap_err();
        assert!(e.contains("sigma"), "{e}");
        // Still refused while the value stays (the parameters are compared once).
        m.update_outputs(1e-3, &mut v);
        let e = m.do_step(1e-3, 1e-3, &mut v).unwrap_err();
        assert!(e.contains("sigma"), "{e}");
        v.set(Var::Sigma, 0.01);
        m.update_outputs(1e-3, &mut v);
        m.do_step(1e-3, 1e-3, &mut v).unwrap();
    }

    /// Runs trajectory → controller → plant through the three models' FmuModel callbacks,
    /// in the order an FMU master uses (Gauss–Seidel, outputs refreshed after each set and
    /// step), and returns the torque applied at each communication point.
    fn cosim(
        ctrl_set: &[(Scalar, f64)],
        plant_set: &[(Scalar, f64)],
        traj_profile: f64,
        steps: usize,
    ) -> Vec<[f64; 2]> {
        cosim_at(ctrl_set, plant_set, traj_profile, steps, 1e-3).0
    }

    /// [`cosim`] at communication step `h`; also returns the true tracking error at each point.
    fn cosim_at(
        ctrl_set: &[(Scalar, f64)],
        plant_set: &[(Scalar, f64)],
        traj_profile: f64,
        steps: usize,
        h: f64,
    ) -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
        let mut log = Log::default();
        let mut tv = Values::from_start(joint_trajectory::VARIABLES);
        tv.set(joint_trajectory::Var::Profile, traj_profile);
        let mut tm = JointTrajectory::new(&tv);
        tm.initialize(0.0, &mut tv, &mut log).unwrap();
        let mut pv = Values::from_start(two_link_arm::VARIABLES);
        for &(var, x) in plant_set {
            pv.set(var, x);
        }
        let mut pm = ArmFmu::new(&pv);
        pm.initialize(0.0, &mut pv, &mut log).unwrap();
        let mut cv = Values::from_start(VARIABLES);
        for &(var, x) in ctrl_set {
            cv.set(var, x);
        }
        let mut cm = SlidingModeController::new(&cv);
        cm.initialize(0.0, &mut cv, &mut log).unwrap();
        let mut t = 0.0;
        tm.update_outputs(t, &mut tv);
        pm.update_outputs(t, &mut pv);
        let mut taus = Vec::new();
        let mut errors = Vec::new();
        for _ in 0..steps {
            use joint_trajectory::Var as T;
            use two_link_arm::Var as P;
            cv.set_array(Var::Q, &pv.get_array(P::Q));
            cv.set_array(Var::Dq, &pv.get_array(P::Dq));
            cv.set_array(Var::QRef, &tv.get_array(T::QRef));
            cv.set_array(Var::DqRef, &tv.get_array(T::DqRef));
            cv.set_array(Var::DdqRef, &tv.get_array(T::DdqRef));
            cm.update_outputs(t, &mut cv);
            let tau = cv.get_array(Var::Tau);
            taus.push(tau);
            let (q, q_ref) = (pv.get_array(P::QTrue), tv.get_array(T::QRef));
            errors.push([q[0] - q_ref[0], q[1] - q_ref[1]]);
            pv.set_array(P::Tau, &tau);
            pm.update_outputs(t, &mut pv);
            tm.do_step(t, h, &mut tv).unwrap();
            cm.do_step(t, h, &mut cv).unwrap();
            pm.do_step(t, h, &mut pv).unwrap();
            let end = t + h;
            tm.update_outputs(end, &mut tv);
            cm.update_outputs(end, &mut cv);
            pm.update_outputs(end, &mut pv);
            t = end;
        }
        (taus, errors)
    }

    #[test]
    fn the_three_models_reproduce_the_pure_rust_loop_bit_for_bit() {
        let steps = 3000;
        for (law, chi) in [(1.0, 1.0), (2.0, 2.0), (3.0, 1.0), (4.0, 1.0), (5.0, 1.0)] {
            // Scenario 5.4 (saturating), so that ASTSMCSC's compensation is exercised.
            let ctrl_set = [
                (Var::Controller, law),
                (Var::ChiForm, chi),
                (Var::TauMax.element(1), 35.0),
                (Var::TauMax.element(2), 35.0),
                (Var::TauMin.element(1), -35.0),
                (Var::TauMin.element(2), -35.0),
            ];
            let plant_set = [
                (two_link_arm::Var::Q0.element(1), 0.3),
                (two_link_arm::Var::Q0.element(2), 0.2),
            ];
            let taus = cosim(&ctrl_set, &plant_set, 2.0, steps);
            let mut spec = LoopSpec::paper_5_4(Law::ALL[law as usize - 1]);
            spec.controller.comp.form = if chi == 2.0 {
                ChiForm::M0Scaled
            } else {
                ChiForm::Printed
            };
            spec.steps = steps;
            let r = run(&spec).unwrap();
            assert!(
                taus.iter().zip(&r.tau).any(|(a, _)| a[0].abs() == 35.0),
                "saturates"
            );
            for (k, (a, b)) in taus.iter().zip(&r.tau).enumerate() {
                assert_eq!(a, b, "law {law}: step {k}");
            }
        }
    }

    #[test]
    fn a_saved_state_continues_bit_for_bit() {
        let (mut m, mut v, _) = start(&[(Var::Controller, 2.0), (Var::TauMax.element(1), 5.0)]);
        let drive = |v: &mut Values, k: usize| {
            let t = k as f64 * 1e-3;
            v.set(Var::Q.element(1), 0.5 * t.sin() - 0.3);
            v.set(Var::Dq.element(2), 0.2 * t.cos());
        };
        for k in 0..200 {
            drive(&mut v, k);
            m.update_outputs(0.0, &mut v);
            m.do_step(0.0, 1e-3, &mut v).unwrap();
        }
        m.update_outputs(0.0, &mut v);
        let mut w = StateWriter::new();
        m.save_state(&mut w);
        let bytes = w.into_bytes();
        let mut m2 = SlidingModeController::new(&v);
        let mut v2 = v.clone();
        let mut r = StateReader::new(&bytes);
        m2.load_state(&mut r).unwrap();
        r.finish().unwrap();
        for k in 200..400 {
            drive(&mut v, k);
            drive(&mut v2, k);
            m.update_outputs(0.0, &mut v);
            m2.update_outputs(0.0, &mut v2);
            assert_eq!(v, v2, "k = {k}");
            m.do_step(0.0, 1e-3, &mut v).unwrap();
            m2.do_step(0.0, 1e-3, &mut v2).unwrap();
        }
        assert!(v.get(Var::Chi.element(1)) != 0.0);
        // Saved between samples: the held values and the sample grid are restored too.
        let (mut m, mut v, _) = start(&[(Var::Controller, 2.0), (Var::TauMax.element(1), 5.0)]);
        let mut t = 0.0;
        for k in 0..41 {
            drive(&mut v, k);
            m.update_outputs(t, &mut v);
            m.do_step(t, 0.75e-3, &mut v).unwrap();
            t += 0.75e-3;
        }
        m.update_outputs(t, &mut v);
        assert!(m.sampled().unwrap().held().is_some(), "between samples");
        let mut w = StateWriter::new();
        m.save_state(&mut w);
        let mut m2 = SlidingModeController::new(&v);
        let mut v2 = v.clone();
        m2.load_state(&mut StateReader::new(&w.into_bytes()))
            .unwrap();
        for k in 41..200 {
            drive(&mut v, k);
            drive(&mut v2, k);
            m.update_outputs(t, &mut v);
            m2.update_outputs(t, &mut v2);
            assert_eq!(v, v2, "k = {k}");
            m.do_step(t, 0.75e-3, &mut v).unwrap();
            m2.do_step(t, 0.75e-3, &mut v2).unwrap();
            t += 0.75e-3;
        }
        // Corrupted state is refused.
        let mut bad = bytes.clone();
        bad[0] = 9;
        assert!(m2.load_state(&mut StateReader::new(&bad)).is_err());
    }
}
