//! A controller run at its own sample period under communication steps of any length.
//!
//! The controller is a sampled-data controller with period `Ts` on the grid
//! `t_k = t0 + k Ts`. At each sample instant it evaluates the law for its inputs and moves its
//! state by one forward-Euler step of `Ts` ([`Controller::output`], [`Controller::advance`]);
//! the torque and every other output are held until the next sample (zero-order hold).
//!
//! A communication step from t by h takes every sample instant in `[t, t + h)`, each with the
//! inputs held at their values at t (an importer holds them over the step). A communication
//! point that is a sample instant shows a fresh evaluation for the inputs just set (direct
//! feedthrough); a point between samples shows the values of the last sample taken. A sample
//! instant within `1e-6 Ts` of a communication point counts as that point, so that times
//! accumulated by an importer (`t += h`) do not move a sample across it.
//!
//! With `h = Ts` this is exactly one evaluation and one Euler step of `Ts` per communication
//! step, the same operations as a controller stepped at the communication step.

use nalgebra::SVector;

use super::{AdaptiveLaw, ControlError, Controller, Inputs, Output, State};
use crate::dynamics::Manipulator;

/// A sample instant closer than this many periods to a communication point is at that point.
const AT: f64 = 1e-6;

/// Most samples one communication step may take (1000 s at 1 ms, well under a second of
/// work): a longer step is refused up front rather than holding the importer for hours.
pub const MAX_SAMPLES_PER_STEP: u64 = 1_000_000;

/// What a controller shows from one sample: the evaluation's outputs and the state it was
/// made at.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample<const N: usize> {
    /// Saturated torque, N·m.
    pub tau: SVector<f64, N>,
    /// Commanded torque before saturation, N·m.
    pub tau_cmd: SVector<f64, N>,
    /// Tracking error, rad.
    pub e: SVector<f64, N>,
    /// The law's sliding variable.
    pub s: SVector<f64, N>,
    /// The internal state the evaluation was made at.
    pub state: State<N>,
}

impl<const N: usize> Sample<N> {
    pub fn of(out: &Output<N>, state: &State<N>) -> Self {
        Self {
            tau: out.tau,
            tau_cmd: out.tau_cmd,
            e: out.e,
            s: out.s,
            state: *state,
        }
    }
}

/// The sample grid `t0 + k Ts` and the index of the next sample not yet taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleClock {
    period: f64,
    t0: f64,
    next: u64,
}

impl SampleClock {
    /// A grid of period `period` (s, positive and finite) starting at `t0`, no sample taken.
    pub fn new(period: f64, t0: f64) -> Result<Self, ControlError> {
        Self::resume(period, t0, 0)
    }

    /// A grid on which the samples before index `next` have been taken (a restored state).
    pub fn resume(period: f64, t0: f64, next: u64) -> Result<Self, ControlError> {
        if !(period > 0.0 && period.is_finite()) {
            return Err(ControlError(format!(
                "sample_period must be positive and finite (got {period})"
            )));
        }
        if !t0.is_finite() {
            return Err(ControlError(format!(
                "the first sample instant must be finite (got {t0})"
            )));
        }
        Ok(Self { period, t0, next })
    }

    /// Sample period Ts, s.
    pub fn period(&self) -> f64 {
        self.period
    }

    /// Time of sample 0, s.
    pub fn t0(&self) -> f64 {
        self.t0
    }

    /// Index of the next sample to take.
    pub fn next(&self) -> u64 {
        self.next
    }

    /// Whether the next sample is at `t` (within `1e-6 Ts`).
    pub fn is_due(&self, t: f64) -> bool {
        self.next as f64 <= (t - self.t0) / self.period + AT
    }

    /// How many samples not yet taken lie before `t` (one within `1e-6 Ts` of `t` does not).
    pub fn due_before(&self, t: f64) -> u64 {
        let end = ((t - self.t0) / self.period - AT).ceil();
        // `as` saturates: a step longer than 2^64 periods is not an overflow here.
        let end = if end > 0.0 { end as u64 } else { 0 };
        end.saturating_sub(self.next)
    }
}

/// A [`Controller`] with its sample clock and the values it holds between samples.
#[derive(Clone, Debug)]
pub struct SampledController<const N: usize, M> {
    ctrl: Controller<N, M>,
    clock: SampleClock,
    /// The last sample while the current time lies between samples; `None` at a sample
    /// instant, where the outputs are evaluated for the inputs.
    held: Option<Sample<N>>,
}

impl<const N: usize, M: Manipulator<N>> SampledController<N, M> {
    /// `ctrl` sampled every `period` s from `t0` on. Law (8) lowers L by `r Ts` per sample
    /// inside its dead zone, so ASTSMC/ASTSMCSC with (8) need `Ts < L_min / r` to keep L > 0.
    pub fn new(ctrl: Controller<N, M>, period: f64, t0: f64) -> Result<Self, ControlError> {
        let clock = SampleClock::new(period, t0)?;
        let cfg = ctrl.config();
        if cfg.law.is_super_twisting() && cfg.st.adaptive_law == AdaptiveLaw::PaperEq8 {
            let limit = cfg.st.l_min / cfg.st.r;
            if period >= limit {
                return Err(ControlError(format!(
                    "sample_period = {period} s must be shorter than L_min/r = {limit} s: inside \
                     the dead zone of law (8) L falls by r sample_period per sample and would \
                     reach zero"
                )));
            }
        }
        Ok(Self {
            ctrl,
            clock,
            held: None,
        })
    }

    pub fn controller(&self) -> &Controller<N, M> {
        &self.ctrl
    }

    /// The controller, e.g. to change gains (they take effect at the next sample).
    pub fn controller_mut(&mut self) -> &mut Controller<N, M> {
        &mut self.ctrl
    }

    pub fn clock(&self) -> &SampleClock {
        &self.clock
    }

    /// The values held from the last sample, while between samples.
    pub fn held(&self) -> Option<&Sample<N>> {
        self.held.as_ref()
    }

    /// Puts back a saved state, the index of the next sample and the held values.
    pub fn restore(
        &mut self,
        state: State<N>,
        next: u64,
        held: Option<Sample<N>>,
    ) -> Result<(), ControlError> {
        if let Some(h) = &held {
            let finite = |v: &SVector<f64, N>| v.iter().all(|x| x.is_finite());
            if !(finite(&h.tau)
                && finite(&h.tau_cmd)
                && finite(&h.e)
                && finite(&h.s)
                && h.state.is_finite())
            {
                return Err(ControlError("restored held sample is not finite".into()));
            }
        }
        self.ctrl.set_state(state)?;
        self.clock.next = next;
        self.held = held;
        Ok(())
    }

    /// What the controller shows now for `inputs`: a fresh evaluation at a sample instant
    /// (also returned, for [`step`](Self::step) to reuse), the held sample between samples.
    pub fn shown(&self, inputs: &Inputs<N>) -> (Sample<N>, Option<Output<N>>) {
        match &self.held {
            Some(h) => (*h, None),
            None => {
                let out = self.ctrl.output(inputs);
                (Sample::of(&out, self.ctrl.state()), Some(out))
            }
        }
    }

    /// The communication step from `t` by `h`: takes every sample in `[t, t + h)` with
    /// `inputs` held. `at_t` may be an evaluation for `inputs` made since the last change of
    /// state or gains (the one behind the outputs shown at t); it is used for the first sample
    /// instead of evaluating again. Returns the number of samples taken. On an error the state,
    /// the clock and the held values are as they were.
    pub fn step(
        &mut self,
        t: f64,
        h: f64,
        inputs: &Inputs<N>,
        at_t: Option<Output<N>>,
    ) -> Result<u64, ControlError> {
        if !(h > 0.0 && h.is_finite()) {
            return Err(ControlError(format!(
                "step size must be positive and finite (got {h})"
            )));
        }
        let end = t + h;
        let n = self.clock.due_before(end);
        if n > MAX_SAMPLES_PER_STEP {
            return Err(ControlError(format!(
                "a step of {h} s spans {n} samples of sample_period = {} s, more than the \
                 {MAX_SAMPLES_PER_STEP} one step may take; use shorter communication steps",
                self.clock.period
            )));
        }
        let before = (*self.ctrl.state(), self.clock.next);
        let mut reuse = at_t.filter(|o| self.ctrl.is_current(o));
        let mut last = self.held;
        for _ in 0..n {
            let out = match reuse.take() {
                Some(o) => o,
                None => self.ctrl.output(inputs),
            };
            let taken = out
                .check_finite()
                .map(|()| Sample::of(&out, self.ctrl.state()))
                .and_then(|s| self.ctrl.advance(&out, self.clock.period).map(|()| s));
            match taken {
                Ok(s) => {
                    last = Some(s);
                    self.clock.next += 1;
                }
                Err(e) => {
                    // The state before the step was valid, so restoring it cannot fail.
                    if self.clock.next != before.1 {
                        self.ctrl.set_state(before.0)?;
                        self.clock.next = before.1;
                    }
                    return Err(e);
                }
            }
        }
        self.held = if self.clock.is_due(end) { None } else { last };
        Ok(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{ControllerConfig, Law};
    use crate::dynamics::{TwoLinkArm, TwoLinkForm, TwoLinkParams};

    type Sc = SampledController<2, TwoLinkArm>;

    fn ctrl(law: Law) -> Controller<2, TwoLinkArm> {
        let nominal = TwoLinkArm::new(TwoLinkParams::paper_nominal(), TwoLinkForm::Consistent);
        Controller::new(ControllerConfig::table1(law), nominal).unwrap()
    }

    fn inputs(k: u32) -> Inputs<2> {
        let x = f64::from(k) * 1e-3;
        Inputs::from_arrays(
            [0.3 * x.sin() + 0.2, -0.1],
            [0.1, x.cos()],
            [0.5, 0.0],
            [0.0, 0.1],
            [0.0, 0.0],
        )
    }

    #[test]
    fn the_clock_counts_samples_before_a_time_and_tolerates_rounding() {
        let c = SampleClock::new(1e-3, 0.0).unwrap();
        assert!(c.is_due(0.0));
        assert_eq!(c.due_before(1e-3), 1);
        assert_eq!(c.due_before(0.5e-3), 1);
        assert_eq!(c.due_before(3e-3), 3);
        assert_eq!(c.due_before(3.5e-3), 4);
        assert_eq!(c.due_before(0.0), 0);
        // 0.1 + 0.2 = 0.30000000000000004: still the sample instant 300, not past it.
        let c = SampleClock::resume(1e-3, 0.0, 300).unwrap();
        assert!(c.is_due(0.1 + 0.2));
        assert_eq!(c.due_before(0.1 + 0.2), 0);
        let mut t = 0.0;
        for _ in 0..1000 {
            t += 1e-4;
        }
        assert_ne!(t, 0.1, "accumulated time is off the grid by rounding");
        let c = SampleClock::resume(1e-3, 0.0, 100).unwrap();
        assert!(c.is_due(t));
        assert_eq!(c.due_before(t), 0);
        // A grid that starts elsewhere.
        let c = SampleClock::new(2e-3, 1.0).unwrap();
        assert_eq!(c.due_before(1.005), 3);
        assert!(SampleClock::new(0.0, 0.0).is_err());
        assert!(SampleClock::new(f64::NAN, 0.0).is_err());
        assert!(SampleClock::new(1e-3, f64::INFINITY).is_err());
    }

    #[test]
    fn a_period_that_law_8_cannot_sustain_is_refused() {
        // Table 1: L_min / r = 0.01 s.
        let e = Sc::new(ctrl(Law::Astsmc), 0.01, 0.0).unwrap_err();
        assert!(e.0.contains("L_min/r = 0.01"), "{e}");
        assert!(Sc::new(ctrl(Law::Astsmcsc), 0.02, 0.0).is_err());
        assert!(Sc::new(ctrl(Law::Astsmc), 0.0099, 0.0).is_ok());
        // Laws without L, and law (40), which never lowers L, take any period.
        assert!(Sc::new(ctrl(Law::Anftsmc), 0.05, 0.0).is_ok());
        let mut cfg = ControllerConfig::table1(Law::Astsmc);
        cfg.st.adaptive_law = AdaptiveLaw::Ref29Eq40;
        let c = Controller::new(cfg, *ctrl(Law::Astsmc).nominal()).unwrap();
        assert!(Sc::new(c, 0.05, 0.0).is_ok());
    }

    /// The controller stepped by hand at its period, inputs changing every `per` samples.
    fn by_hand(law: Law, samples: u32, per: u32) -> Vec<Sample<2>> {
        let mut c = ctrl(law);
        let mut out = Vec::new();
        for k in 0..samples {
            let o = c.output(&inputs(k - k % per));
            out.push(Sample::of(&o, c.state()));
            c.advance(&o, 1e-3).unwrap();
        }
        out
    }

    #[test]
    fn steps_of_several_periods_take_one_sample_per_period_with_the_inputs_held() {
        for law in Law::ALL {
            let want = by_hand(law, 60, 3);
            let mut c = Sc::new(ctrl(law), 1e-3, 0.0).unwrap();
            let mut t = 0.0;
            for j in 0..20u32 {
                let inp = inputs(3 * j);
                let (shown, at_t) = c.shown(&inp);
                assert_eq!(shown, want[3 * j as usize], "{law:?}: point {j}");
                assert!(at_t.is_some(), "every point is a sample instant");
                assert_eq!(c.step(t, 3e-3, &inp, at_t).unwrap(), 3);
                t += 3e-3;
            }
            assert_eq!(c.clock().next(), 60);
        }
    }

    #[test]
    fn steps_shorter_than_the_period_hold_the_last_sample() {
        let law = Law::Astsmcsc;
        let want = by_hand(law, 10, 1);
        let mut c = Sc::new(ctrl(law), 1e-3, 0.0).unwrap();
        let mut t = 0.0;
        for j in 0..20u32 {
            // Inputs change at every point; only those at sample instants are sampled.
            let inp = inputs(j / 2);
            let (shown, at_t) = c.shown(&inp);
            let k = (j / 2) as usize;
            assert_eq!(shown, want[k], "point {j}");
            assert_eq!(at_t.is_some(), j % 2 == 0, "point {j}");
            // Between samples the shown values ignore the inputs.
            if j % 2 == 1 {
                assert_eq!(c.shown(&inputs(77)).0, want[k]);
            }
            let n = c.step(t, 0.5e-3, &inp, at_t).unwrap();
            assert_eq!(n, u64::from(j % 2 == 0), "point {j}");
            t += 0.5e-3;
        }
    }

    #[test]
    fn steps_off_the_grid_sample_where_the_grid_says() {
        // h = 1.5 Ts: points 0, 1.5, 3, 4.5, ... ms; samples at 0, 1, 2, 3, ... ms, each with
        // the inputs of the last point at or before it.
        let law = Law::Astsmc;
        let mut hand = ctrl(law);
        let mut c = Sc::new(ctrl(law), 1e-3, 0.0).unwrap();
        let mut t = 0.0;
        for j in 0..40u32 {
            let inp = inputs(j);
            let (shown, at_t) = c.shown(&inp);
            assert_eq!(at_t.is_some(), j % 2 == 0, "point {j}");
            let n = c.step(t, 1.5e-3, &inp, at_t).unwrap();
            let mut last = None;
            for _ in 0..n {
                let o = hand.output(&inp);
                last = Some(Sample::of(&o, hand.state()));
                hand.advance(&o, 1e-3).unwrap();
            }
            assert_eq!(n, if j % 2 == 0 { 2 } else { 1 }, "point {j}");
            if j % 2 == 0 {
                assert_eq!(
                    c.held(),
                    last.as_ref(),
                    "point {j}: holds the sample at t + 1 ms"
                );
            } else {
                assert!(c.held().is_none(), "t + h is a sample instant");
            }
            let _ = shown;
            t += 1.5e-3;
        }
        assert_eq!(c.controller().state(), hand.state());
    }

    #[test]
    fn a_failed_step_changes_nothing() {
        let mut c = Sc::new(ctrl(Law::CtcPd), 1e-3, 0.0).unwrap();
        let ok = inputs(0);
        c.step(0.0, 0.5e-3, &ok, None).unwrap();
        let (held, next) = (c.held().copied(), c.clock().next());
        let mut huge = ok;
        huge.q[0] = 1e308;
        huge.q_ref[0] = -1e308;
        // 0.5 ms to 3.5 ms: samples 1, 2, 3; the first already fails on the overflow.
        let e = c.step(0.5e-3, 3e-3, &huge, None).unwrap_err();
        assert!(e.0.contains("not finite"), "{e}");
        assert_eq!((c.held().copied(), c.clock().next()), (held, next));
        assert!(c.step(0.5e-3, 0.0, &ok, None).is_err());
        // A step of 1e9 s would take 1e12 samples: refused at once, nothing changed.
        let e = c.step(0.5e-3, 1e9, &ok, None).unwrap_err();
        assert!(e.0.contains("more than the 1000000"), "{e}");
        assert_eq!((c.held().copied(), c.clock().next()), (held, next));
        // The longest step allowed is taken.
        let n = c.step(0.5e-3, 1e3, &ok, None).unwrap();
        assert_eq!(n, MAX_SAMPLES_PER_STEP);
    }
}
