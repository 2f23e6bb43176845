//! The paper's controllers (ASTSMC, ASTSMCSC, ANFTSMC, ANSMC) and a computed-torque PD
//! baseline, generic over the number of joints N and the nominal model, with no FMI.
//!
//! Sampling semantics (docs/controller.md): [`Controller::output`] is pure: the torque at t is
//! a function of the inputs at t and the internal state at t, and may be evaluated any number
//! of times. [`Controller::advance`] moves the internal state (δ, L, χ, b̂, δ̂) from t to t + h
//! by one forward-Euler step, with the derivatives of that same evaluation (inputs held over
//! the step). Neither allocates. [`SampledController`] runs them once per sample period,
//! whatever the communication step.
//!
//! ```
//! use astsmc_fmu::control::{Controller, ControllerConfig, Inputs, Law};
//! # use astsmc_fmu::dynamics::{DynamicsTerms, Manipulator};
//! # use nalgebra::{SMatrix, SVector};
//! # struct Unit;
//! # impl Manipulator<2> for Unit {
//! #     fn terms(&self, _: &SVector<f64, 2>, _: &SVector<f64, 2>) -> DynamicsTerms<2> {
//! #         DynamicsTerms { m: SMatrix::identity(), c: SMatrix::zeros(), g: SVector::zeros() }
//! #     }
//! # }
//! let mut ctrl = Controller::new(ControllerConfig::<2>::table1(Law::Astsmc), Unit).unwrap();
//! let inputs = Inputs::<2>::zeros();
//! let out = ctrl.output(&inputs);      // torque at t
//! ctrl.advance(&out, 1e-3).unwrap();  // state at t + h
//! ```

use std::fmt;

use nalgebra::SVector;

use crate::dynamics::Manipulator;

pub mod adaptive;
pub mod config;
pub mod gain_condition;
mod laws;
pub mod sampled;
pub mod surface;

pub use config::{
    AdaptiveLaw, AnftsmcParams, AnsmcParams, ChiForm, CompensationParams, ControllerConfig,
    CtcParams, Law, SuperTwistingParams, SurfaceParams, TorqueLimits,
};
pub use gain_condition::{GainCondition, JointGainCondition};
pub use sampled::{Sample, SampleClock, SampledController};

/// Why a configuration, an input or a step was rejected.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ControlError(pub String);

impl fmt::Display for ControlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ControlError {}

/// Measured joint state and reference at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inputs<const N: usize> {
    /// Measured positions, rad.
    pub q: SVector<f64, N>,
    /// Measured velocities, rad/s.
    pub dq: SVector<f64, N>,
    /// Reference positions, rad.
    pub q_ref: SVector<f64, N>,
    /// Reference velocities, rad/s.
    pub dq_ref: SVector<f64, N>,
    /// Reference accelerations, rad/s².
    pub ddq_ref: SVector<f64, N>,
}

impl<const N: usize> Inputs<N> {
    pub fn zeros() -> Self {
        let z = SVector::zeros();
        Self {
            q: z,
            dq: z,
            q_ref: z,
            dq_ref: z,
            ddq_ref: z,
        }
    }

    /// From plain arrays (the trajectory's and the plant's types).
    pub fn from_arrays(
        q: [f64; N],
        dq: [f64; N],
        q_ref: [f64; N],
        dq_ref: [f64; N],
        ddq_ref: [f64; N],
    ) -> Self {
        Self {
            q: SVector::from(q),
            dq: SVector::from(dq),
            q_ref: SVector::from(q_ref),
            dq_ref: SVector::from(dq_ref),
            ddq_ref: SVector::from(ddq_ref),
        }
    }

    /// Rejects NaN and infinite inputs, naming the first offending one (1-based index).
    pub fn check_finite(&self) -> Result<(), ControlError> {
        for (name, v) in [
            ("q", &self.q),
            ("dq", &self.dq),
            ("q_ref", &self.q_ref),
            ("dq_ref", &self.dq_ref),
            ("ddq_ref", &self.ddq_ref),
        ] {
            for (i, x) in v.iter().enumerate() {
                if !x.is_finite() {
                    return Err(ControlError(format!(
                        "input {name}[{}] is not finite ({x})",
                        i + 1
                    )));
                }
            }
        }
        Ok(())
    }
}

/// The internal state of every law (a law leaves the fields it does not use at 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State<const N: usize> {
    /// δ of (7)/(29) for ASTSMC/ASTSMCSC; δ̂ of (39) for ANSMC.
    pub delta: SVector<f64, N>,
    /// Adaptive coefficient L (ASTSMC/ASTSMCSC).
    pub l: f64,
    /// Auxiliary state χ of (26) (ASTSMCSC).
    pub chi: SVector<f64, N>,
    /// Adaptive gains b̂0, b̂1, b̂2 of (38) (ANFTSMC).
    pub b_hat: [f64; 3],
}

impl<const N: usize> State<N> {
    pub fn zero() -> Self {
        Self {
            delta: SVector::zeros(),
            l: 0.0,
            chi: SVector::zeros(),
            b_hat: [0.0; 3],
        }
    }

    /// The start state: L = L0, everything else 0 (the paper gives no other initial values).
    pub fn initial(cfg: &ControllerConfig<N>) -> Self {
        Self {
            l: cfg.st.l0,
            ..Self::zero()
        }
    }

    /// `self + h · rate`, field by field (forward Euler).
    pub fn euler(&self, rate: &State<N>, h: f64) -> Self {
        Self {
            delta: self.delta + rate.delta * h,
            l: self.l + h * rate.l,
            chi: self.chi + rate.chi * h,
            b_hat: core::array::from_fn(|j| self.b_hat[j] + h * rate.b_hat[j]),
        }
    }

    pub fn is_finite(&self) -> bool {
        self.l.is_finite()
            && self.delta.iter().all(|x| x.is_finite())
            && self.chi.iter().all(|x| x.is_finite())
            && self.b_hat.iter().all(|x| x.is_finite())
    }
}

/// One evaluation of a law at a communication point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output<const N: usize> {
    /// Saturated torque (25): what the plant receives, N·m.
    pub tau: SVector<f64, N>,
    /// Commanded torque τ̄ before saturation, N·m.
    pub tau_cmd: SVector<f64, N>,
    /// Tracking error `e = q − q_ref`, rad.
    pub e: SVector<f64, N>,
    /// `ė = q̇ − q̇_ref`, rad/s.
    pub de: SVector<f64, N>,
    /// The law's sliding variable: s of (2) for ASTSMC, s̄ = s − χ for ASTSMCSC, the
    /// surfaces of (38)/(39) for ANFTSMC/ANSMC, s of (2) (reported only) for CTC_PD.
    pub s: SVector<f64, N>,
    /// L̇ used in the `(L̇/L) s` term (0 for laws without L), 1/s.
    pub l_dot: f64,
    /// Derivatives of the internal state at this instant.
    pub rate: State<N>,
    /// Which state/configuration this evaluation belongs to.
    epoch: u64,
}

impl<const N: usize> Output<N> {
    /// Rejects an evaluation whose torques, error or surface overflowed (finite but huge
    /// inputs can do that); a step must not succeed behind non-finite outputs.
    pub fn check_finite(&self) -> Result<(), ControlError> {
        for (name, v) in [
            ("tau_cmd", &self.tau_cmd),
            ("tau", &self.tau),
            ("e", &self.e),
            ("s", &self.s),
        ] {
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(ControlError(format!(
                    "output {name}[{}] = {} is not finite for these inputs (out of range)",
                    i + 1,
                    v[i]
                )));
            }
        }
        Ok(())
    }
}

/// A controller: configuration, nominal model and internal state.
#[derive(Clone, Debug)]
pub struct Controller<const N: usize, M> {
    config: ControllerConfig<N>,
    nominal: M,
    state: State<N>,
    /// Bumped whenever the state or configuration changes, so that [`Controller::advance`]
    /// can refuse an evaluation made before the change.
    epoch: u64,
}

impl<const N: usize, M: Manipulator<N>> Controller<N, M> {
    /// A controller in its start state, after validating `config`.
    pub fn new(config: ControllerConfig<N>, nominal: M) -> Result<Self, ControlError> {
        config.validate()?;
        Ok(Self {
            state: State::initial(&config),
            config,
            nominal,
            epoch: 0,
        })
    }

    pub fn config(&self) -> &ControllerConfig<N> {
        &self.config
    }

    pub fn nominal(&self) -> &M {
        &self.nominal
    }

    pub fn state(&self) -> &State<N> {
        &self.state
    }

    /// Replaces the internal state (e.g. restoring a saved FMU state).
    pub fn set_state(&mut self, state: State<N>) -> Result<(), ControlError> {
        if !state.is_finite() {
            return Err(ControlError(
                "restored controller state is not finite".into(),
            ));
        }
        if self.config.law.is_super_twisting() && state.l <= 0.0 {
            return Err(ControlError(format!(
                "restored adaptive coefficient L = {} is not positive",
                state.l
            )));
        }
        self.state = state;
        self.epoch += 1;
        Ok(())
    }

    /// Back to the start state.
    pub fn reset(&mut self) {
        self.state = State::initial(&self.config);
        self.epoch += 1;
    }

    /// Changes gains during a run. Structural choices (law, adaptive law, χ form, α, θ,
    /// L0, L_min, r, β1, β2, torque limits) must stay as they are.
    pub fn set_gains(&mut self, config: ControllerConfig<N>) -> Result<(), ControlError> {
        if !self.config.structural_eq(&config) {
            return Err(ControlError(
                "only gains may change during a run (law, adaptive law, chi form, alpha, theta, \
                 L0, L_min, r, beta1, beta2 and torque limits are fixed)"
                    .into(),
            ));
        }
        config.validate()?;
        if config != self.config {
            self.config = config;
            self.epoch += 1;
        }
        Ok(())
    }

    /// The gain condition (11) for the configured gains.
    pub fn gain_condition(&self) -> GainCondition<N> {
        GainCondition::evaluate(&self.config.st)
    }

    /// The torque and state derivatives at the current instant. Pure and allocation-free;
    /// non-finite inputs give non-finite outputs (check them with [`Inputs::check_finite`]).
    #[inline]
    pub fn output(&self, inputs: &Inputs<N>) -> Output<N> {
        let mut out = laws::evaluate(&self.config, &self.nominal, &self.state, inputs);
        out.epoch = self.epoch;
        out
    }

    /// Whether `out` was evaluated for the current state and gains (so that
    /// [`Controller::advance`] will accept it).
    pub fn is_current(&self, out: &Output<N>) -> bool {
        out.epoch == self.epoch
    }

    /// Advances the internal state over `h` by forward Euler, with the derivatives of `out`
    /// (the evaluation at the start of the step, inputs held). Fails, leaving the state as it
    /// was, if `out` belongs to an earlier state or configuration, if `h` is not positive, or
    /// if the new state would be non-finite or have L ≤ 0 (h ≥ L_min/r can do that).
    pub fn advance(&mut self, out: &Output<N>, h: f64) -> Result<(), ControlError> {
        if !self.is_current(out) {
            return Err(ControlError(
                "the evaluation passed to advance() was made before the controller's state or \
                 gains changed"
                    .into(),
            ));
        }
        if !(h > 0.0 && h.is_finite()) {
            return Err(ControlError(format!(
                "step size must be positive and finite (got {h})"
            )));
        }
        let next = self.state.euler(&out.rate, h);
        if !next.is_finite() {
            return Err(ControlError(format!(
                "controller state became non-finite over the step of {h} s (inputs or nominal \
                 model out of range?)"
            )));
        }
        if self.config.law.is_super_twisting() && next.l <= 0.0 {
            return Err(ControlError(format!(
                "adaptive coefficient L would become {} over the step of {h} s; the step must be \
                 shorter than L_min/r = {} s",
                next.l,
                self.config.st.l_min / self.config.st.r
            )));
        }
        self.state = next;
        self.epoch += 1;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::{TwoLinkArm, TwoLinkForm, TwoLinkParams};
    use crate::math::{sig, sig_half, sign};
    use nalgebra::Vector2;

    type Ctrl = Controller<2, TwoLinkArm>;

    fn nominal() -> TwoLinkArm {
        TwoLinkArm::new(TwoLinkParams::paper_nominal(), TwoLinkForm::Consistent)
    }

    fn ctrl(cfg: ControllerConfig<2>) -> Ctrl {
        Controller::new(cfg, nominal()).unwrap()
    }

    /// Deterministic pseudo-random numbers in [-1, 1) (no external crate needed).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }
        fn vec(&mut self, scale: f64) -> Vector2<f64> {
            Vector2::new(scale * self.next(), scale * self.next())
        }
        fn inputs(&mut self, scale: f64) -> Inputs<2> {
            Inputs {
                q: self.vec(scale),
                dq: self.vec(scale),
                q_ref: self.vec(scale),
                dq_ref: self.vec(scale),
                ddq_ref: self.vec(scale),
            }
        }
        fn state(&mut self) -> State<2> {
            State {
                delta: self.vec(3.0),
                l: 0.1 + 5.0 * (self.next() + 1.0),
                chi: self.vec(2.0),
                b_hat: [
                    self.next().abs() * 5.0,
                    self.next().abs() * 5.0,
                    self.next().abs(),
                ],
            }
        }
    }

    fn close(a: &Vector2<f64>, b: &Vector2<f64>, tol: f64) -> bool {
        (a - b).abs().max() <= tol * (1.0 + a.abs().max())
    }

    /// Independent implementations of the printed laws (three separate M0 products, as in
    /// the paper), to check the implementation's algebraic rearrangement.
    fn printed(cfg: &ControllerConfig<2>, x: &State<2>, inp: &Inputs<2>) -> Vector2<f64> {
        let d = nominal().terms(&inp.q, &inp.dq);
        let (m0, c0, g0) = (d.m, d.c, d.g);
        let e = inp.q - inp.q_ref;
        let de = inp.dq - inp.dq_ref;
        let base = c0 * inp.dq + g0 + m0 * inp.ddq_ref;
        let sp = &cfg.surface;
        let st = &cfg.st;
        let wp = |i: usize| {
            let mu = surface::mu(e[i], sp.alpha, sp.theta[i]);
            sp.hbar2[i] * mu * sig(e[i], sp.alpha)
        };
        let wp_dot =
            |i: usize| surface::wp_and_rate(e[i], de[i], sp.alpha, sp.theta[i], sp.hbar2[i]).1;
        match cfg.law {
            Law::Astsmc | Law::Astsmcsc => {
                let sc = cfg.law == Law::Astsmcsc;
                let s = Vector2::from_fn(|i, _| de[i] + sp.hbar1[i] * e[i] + wp(i));
                let sb = if sc { s - x.chi } else { s };
                let ldot = adaptive::l_dot(st, x.l, sb.norm());
                let l = x.l;
                let inner = Vector2::from_fn(|i, _| sp.hbar1[i] * de[i] + wp_dot(i));
                let st_term = Vector2::from_fn(|i, _| {
                    -st.k1[i] * l.sqrt() * sig_half(sb[i]) - st.k2[i] * l * sb[i] - ldot / l * sb[i]
                        + x.delta[i]
                });
                let achi = if sc {
                    m0 * cfg.comp.a.component_mul(&x.chi)
                } else {
                    Vector2::zeros()
                };
                base - m0 * inner - achi + m0 * st_term
            }
            Law::Anftsmc => {
                let p = &cfg.anftsmc;
                let s = Vector2::from_fn(|i, _| {
                    e[i] + p.l1[i] * sig(e[i], p.beta1) + p.l2[i] * sig(de[i], p.beta2)
                });
                let eq = Vector2::from_fn(|i, _| {
                    de[i].abs().powf(2.0 - p.beta2)
                        * (1.0 + p.beta1 * p.l1[i] * e[i].abs().powf(p.beta1 - 1.0))
                        * sign(de[i])
                        / (p.beta2 * p.l2[i])
                });
                let gain =
                    x.b_hat[0] + x.b_hat[1] * inp.q.norm() + x.b_hat[2] * inp.dq.norm_squared();
                let sw = Vector2::from_fn(|i, _| -p.h[i] * s[i] - gain * sign(s[i]));
                base - m0 * eq + m0 * sw
            }
            Law::Ansmc => {
                let p = &cfg.ansmc;
                let s = Vector2::from_fn(|i, _| p.g[i] * (de[i] + p.rho[i] * e[i]));
                let t1 = -(m0 * p.rho.component_mul(&de));
                let inner =
                    Vector2::from_fn(|i, _| -p.varsigma1[i] * s[i] - x.delta[i] * sign(s[i]));
                let t2 = m0 * p.g.component_mul(&inner);
                base + t1 + t2
            }
            Law::CtcPd => {
                let p = &cfg.ctc;
                base - m0 * (p.kd.component_mul(&de) + p.kp.component_mul(&e))
            }
        }
    }

    #[test]
    fn every_law_matches_its_printed_form() {
        let mut rng = Lcg(7);
        for law in Law::ALL {
            for adaptive in [AdaptiveLaw::PaperEq8, AdaptiveLaw::Ref29Eq40] {
                let mut cfg = ControllerConfig::table1(law);
                cfg.st.adaptive_law = adaptive;
                let mut c = ctrl(cfg);
                for _ in 0..200 {
                    let x = rng.state();
                    c.set_state(x).unwrap();
                    let scale = if rng.next() > 0.0 { 1.0 } else { 0.003 };
                    let inp = rng.inputs(scale);
                    let out = c.output(&inp);
                    let want = printed(&cfg, &x, &inp);
                    assert!(
                        close(&out.tau_cmd, &want, 1e-12),
                        "{law:?}/{adaptive:?}: {} vs {want}",
                        out.tau_cmd
                    );
                    assert_eq!(out.tau, out.tau_cmd, "wide limits never bind");
                }
            }
        }
    }

    #[test]
    fn state_rates_follow_the_printed_laws() {
        let mut rng = Lcg(11);
        for _ in 0..100 {
            let x = rng.state();
            let inp = rng.inputs(0.5);
            // ASTSMC: δ̇ = −k3 L sign(s) − k4 L² s.
            let mut c = ctrl(ControllerConfig::table1(Law::Astsmc));
            c.set_state(x).unwrap();
            let o = c.output(&inp);
            for i in 0..2 {
                let want = -sign(o.s[i]) * x.l - x.l * x.l * o.s[i];
                assert!((o.rate.delta[i] - want).abs() <= 1e-12 * (1.0 + want.abs()));
            }
            assert_eq!(o.rate.l, o.l_dot);
            assert_eq!(o.rate.chi, Vector2::zeros());
            // ANSMC: δ̂̇_i = ς2_i ‖G s‖.
            let mut c = ctrl(ControllerConfig::table1(Law::Ansmc));
            c.set_state(x).unwrap();
            let o = c.output(&inp);
            assert!((o.rate.delta[0] - 10.0 * o.s.norm()).abs() < 1e-12 * (1.0 + o.rate.delta[0]));
            // ANFTSMC: b̂̇ = λ ‖s‖ ‖ė‖^(β2−1) (1, ‖q‖, ‖q̇‖²).
            let mut c = ctrl(ControllerConfig::table1(Law::Anftsmc));
            c.set_state(x).unwrap();
            let o = c.output(&inp);
            let common = o.s.norm() * o.de.norm().powf(0.5);
            let want = [
                50.0 * common,
                50.0 * common * inp.q.norm(),
                20.0 * common * inp.dq.norm_squared(),
            ];
            for (got, want) in o.rate.b_hat.iter().zip(want) {
                assert!((got - want).abs() <= 1e-12 * (1.0 + want));
            }
            // CTC_PD has no state.
            let c = ctrl(ControllerConfig::table1(Law::CtcPd));
            assert_eq!(c.output(&inp).rate, State::zero());
        }
    }

    #[test]
    fn the_l_dot_over_l_term_uses_the_rate_of_eq8_at_t() {
        let inp = Inputs::from_arrays([0.5, -0.2], [0.1, 0.3], [0.0; 2], [0.0; 2], [0.0; 2]);
        let cfg = ControllerConfig::table1(Law::Astsmc);
        let a = ctrl(cfg);
        let mut cfg20 = cfg;
        cfg20.st.r = 20.0;
        let b = ctrl(cfg20);
        let (oa, ob) = (a.output(&inp), b.output(&inp));
        assert!(oa.s.norm() > cfg.st.sigma);
        assert_eq!((oa.l_dot, ob.l_dot), (10.0, 20.0));
        // Only the (L̇/L) s term differs: Δτ = M0 (−(ΔL̇/L) s), L = L0 = 1.
        let m0 = nominal().terms(&inp.q, &inp.dq).m;
        let want = m0 * (-(20.0 - 10.0) / 1.0 * oa.s);
        assert!(close(&(ob.tau_cmd - oa.tau_cmd), &want, 1e-12));
    }

    #[test]
    fn saturation_bounds_hold_for_every_law() {
        let mut rng = Lcg(3);
        for law in Law::ALL {
            let mut cfg = ControllerConfig::table1(law);
            cfg.limits.tau_min = Vector2::new(-3.0, -35.0);
            cfg.limits.tau_max = Vector2::new(7.0, 35.0);
            let mut c = ctrl(cfg);
            let (mut low, mut high, mut inside) = (0, 0, 0);
            for _ in 0..500 {
                let inp = rng.inputs(2.0);
                let out = c.output(&inp);
                for i in 0..2 {
                    let (lo, hi) = (cfg.limits.tau_min[i], cfg.limits.tau_max[i]);
                    assert!(out.tau[i] >= lo && out.tau[i] <= hi, "{law:?}: {}", out.tau);
                    if out.tau_cmd[i] > hi {
                        assert_eq!(out.tau[i], hi);
                        high += 1;
                    } else if out.tau_cmd[i] < lo {
                        assert_eq!(out.tau[i], lo);
                        low += 1;
                    } else {
                        assert_eq!(out.tau[i], out.tau_cmd[i]);
                        inside += 1;
                    }
                }
                c.advance(&out, 1e-3).unwrap();
            }
            // The sample must exercise every case, or the test proves nothing.
            assert!(
                low > 0 && high > 0 && inside > 0,
                "{law:?}: {low} {high} {inside}"
            );
        }
    }

    #[test]
    fn chi_decays_to_zero_when_nothing_saturates() {
        for form in [ChiForm::Printed, ChiForm::M0Scaled] {
            let mut cfg = ControllerConfig::table1(Law::Astsmcsc);
            cfg.comp.form = form;
            let mut c = ctrl(cfg);
            let mut x = *c.state();
            x.chi = Vector2::new(0.8, -0.5);
            c.set_state(x).unwrap();
            let inp = Inputs::from_arrays([0.1, 0.2], [0.0; 2], [0.1, 0.2], [0.0; 2], [0.0; 2]);
            let h = 1e-3;
            let mut prev = c.state().chi;
            for k in 1..=3000 {
                let out = c.output(&inp);
                assert_eq!(out.tau, out.tau_cmd, "limits must not bind in this test");
                c.advance(&out, h).unwrap();
                let chi = c.state().chi;
                // Forward Euler of χ̇ = −a χ: χ_k = (1 − a h)^k χ_0 exactly up to rounding.
                let want = x.chi * (1.0 - 5.0 * h).powi(k);
                assert!(close(&chi, &want, 1e-12), "{form:?} k={k}: {chi} vs {want}");
                assert!(chi.norm() < prev.norm());
                prev = chi;
            }
            assert!(
                prev.norm() < 1e-6 * x.chi.norm(),
                "{form:?}: {}",
                prev.norm()
            );
        }
    }

    #[test]
    fn chi_is_driven_by_the_saturation_error() {
        for form in [ChiForm::Printed, ChiForm::M0Scaled] {
            let mut cfg = ControllerConfig::table1(Law::Astsmcsc).with_symmetric_limits(35.0);
            cfg.comp.form = form;
            let c = ctrl(cfg);
            // Far below the reference: the law asks for a large positive torque.
            let inp = Inputs::from_arrays([0.3, 0.2], [0.0; 2], [1.25, 1.25], [0.0; 2], [0.0; 2]);
            let out = c.output(&inp);
            let tilde = out.tau - out.tau_cmd;
            assert!(tilde.iter().any(|&t| t != 0.0));
            let m0 = nominal().terms(&inp.q, &inp.dq).m;
            let want = match form {
                ChiForm::Printed => tilde,
                ChiForm::M0Scaled => m0.try_inverse().unwrap() * tilde,
            };
            assert!(close(&out.rate.chi, &want, 1e-12), "{form:?}");
        }
    }

    #[test]
    fn astsmcsc_is_astsmc_while_chi_is_zero_and_nothing_saturates() {
        let mut a = ctrl(ControllerConfig::table1(Law::Astsmc));
        let mut b = ctrl(ControllerConfig::table1(Law::Astsmcsc));
        for k in 0..2000 {
            let t = k as f64 * 1e-3;
            let inp = Inputs::from_arrays(
                [0.2 * t.sin(), 0.1 * t.cos()],
                [0.2 * t.cos(), -0.1 * t.sin()],
                [0.0; 2],
                [0.0; 2],
                [0.0; 2],
            );
            let (oa, ob) = (a.output(&inp), b.output(&inp));
            assert_eq!(oa.tau, ob.tau);
            assert_eq!(oa.s, ob.s);
            assert_eq!(ob.rate.chi, Vector2::zeros());
            a.advance(&oa, 1e-3).unwrap();
            b.advance(&ob, 1e-3).unwrap();
        }
        assert_eq!(a.state().l, b.state().l);
    }

    #[test]
    fn output_is_pure_and_advance_uses_its_rates() {
        let mut c = ctrl(ControllerConfig::table1(Law::Astsmcsc).with_symmetric_limits(5.0));
        let mut rng = Lcg(5);
        let inp = rng.inputs(1.0);
        let before = *c.state();
        let o1 = c.output(&inp);
        let o2 = c.output(&inp);
        assert_eq!(o1, o2);
        assert_eq!(*c.state(), before);
        // An evaluation for other inputs at the same instant is still valid (a set after
        // a get); the last one passed to advance decides the step.
        let other = c.output(&rng.inputs(1.0));
        c.advance(&other, 1e-3).unwrap();
        assert_eq!(*c.state(), before.euler(&other.rate, 1e-3));
        // After the step, the old evaluation is stale.
        let err = c.advance(&o1, 1e-3).unwrap_err();
        assert!(err.0.contains("before"), "{err}");
    }

    #[test]
    fn advance_rejects_bad_steps_and_keeps_the_state() {
        let mut c = ctrl(ControllerConfig::table1(Law::Astsmc));
        let mut x = *c.state();
        x.l = 0.1; // = L_min, inside the dead zone L falls at r = 10 1/s
        c.set_state(x).unwrap();
        let inp = Inputs::zeros();
        let out = c.output(&inp);
        assert_eq!(out.l_dot, -10.0);
        let e = c.advance(&out, 0.02).unwrap_err();
        assert!(e.0.contains("L_min/r = 0.01"), "{e}");
        assert_eq!(*c.state(), x);
        for h in [0.0, -1e-3, f64::NAN] {
            assert!(c.advance(&out, h).is_err());
        }
        assert_eq!(*c.state(), x);
        c.advance(&out, 1e-3).unwrap();
        assert!((c.state().l - 0.09).abs() < 1e-15);
        // Non-finite inputs give a non-finite state, which is refused.
        let bad = Inputs::from_arrays([f64::NAN, 0.0], [0.0; 2], [0.0; 2], [0.0; 2], [0.0; 2]);
        assert!(bad.check_finite().unwrap_err().0.contains("q[1]"));
        let before = *c.state();
        let out = c.output(&bad);
        assert!(c.advance(&out, 1e-3).is_err());
        assert_eq!(*c.state(), before);
        let inf = Inputs::from_arrays([0.0; 2], [0.0; 2], [0.0; 2], [0.0; 2], [0.0, f64::INFINITY]);
        assert!(inf.check_finite().unwrap_err().0.contains("ddq_ref[2]"));
    }

    #[test]
    fn gains_may_change_but_structure_may_not() {
        let mut c = ctrl(ControllerConfig::table1(Law::Astsmc));
        let mut g = *c.config();
        g.st.k1[0] = 4.0;
        let out = c.output(&Inputs::zeros());
        c.set_gains(g).unwrap();
        assert_eq!(c.config().st.k1[0], 4.0);
        assert!(
            c.advance(&out, 1e-3).is_err(),
            "an evaluation with old gains is stale"
        );
        let mut s = g;
        s.law = Law::Ansmc;
        assert!(c.set_gains(s).is_err());
        let mut n = g;
        n.st.k2[1] = f64::NAN;
        assert!(c.set_gains(n).unwrap_err().0.contains("k2[2]"));
        assert_eq!(c.config().st.k2[1], 1.0);
        assert!(
            Controller::new(
                ControllerConfig::<2> {
                    surface: SurfaceParams {
                        alpha: 1.0,
                        ..ControllerConfig::table1(Law::Astsmc).surface
                    },
                    ..ControllerConfig::table1(Law::Astsmc)
                },
                nominal()
            )
            .is_err()
        );
    }

    #[test]
    fn sign_of_zero_surface_gives_no_switching_term() {
        // At e = ė = 0 with δ = 0 every SMC law reduces to the nominal inverse dynamics.
        let inp = Inputs::from_arrays(
            [0.3, -0.4],
            [0.2, 0.1],
            [0.3, -0.4],
            [0.2, 0.1],
            [1.0, -2.0],
        );
        let d = nominal().terms(&inp.q, &inp.dq);
        let want = d.c * inp.dq + d.g + d.m * inp.ddq_ref;
        for law in [Law::Astsmc, Law::Astsmcsc, Law::Ansmc, Law::CtcPd] {
            let c = ctrl(ControllerConfig::table1(law));
            let out = c.output(&inp);
            assert_eq!(out.s, Vector2::zeros());
            assert!(close(&out.tau, &want, 1e-14), "{law:?}");
        }
        let mut c = ctrl(ControllerConfig::table1(Law::Anftsmc));
        let mut x = *c.state();
        x.b_hat = [10.0, 10.0, 10.0];
        c.set_state(x).unwrap();
        assert!(close(&c.output(&inp).tau, &want, 1e-14));
    }
}
