//! The closed loop trajectory → controller → plant in pure Rust (no FMI), at a fixed
//! communication step, in Gauss–Seidel order.
//!
//! This is the reference that the three FMUs co-simulated in fmpy must reproduce to 1e-12, so
//! it performs exactly the float operations the FMUs perform, in the same order. At every
//! communication point `t` (starting at `t0`, then `t += h`):
//!
//! 1. `ref = trajectory.eval(t)`;
//! 2. `out = controller.output(q_meas(t), dq_meas(t), ref)` (the plant's measured outputs at t);
//! 3. the signals at t are recorded;
//! 4. `plant.step(t, h, out.tau)`, then `controller.advance(out, h)`;
//! 5. `t += h`.
//!
//! After the last step the signals at the final time are recorded too (output evaluated,
//! no step), so a run of `steps` steps records `steps + 1` points, like an FMU master that
//! reads the outputs at the start and after every `fmi2DoStep`.

use std::fmt;

use nalgebra::Vector2;

use crate::control::{ControlError, Controller, ControllerConfig, Inputs, Law, Output};
use crate::dynamics::{TwoLinkArm, TwoLinkForm, TwoLinkParams};
use crate::plant::{Plant, PlantParams};
use crate::trajectory::Trajectory;

/// Everything that defines one closed-loop run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopSpec {
    pub controller: ControllerConfig<2>,
    /// The controller's nominal model (M0, C0, G0).
    pub nominal: TwoLinkParams,
    pub nominal_form: TwoLinkForm,
    pub plant: PlantParams,
    pub trajectory: Trajectory<2>,
    /// Start time, s.
    pub t0: f64,
    /// Communication step, s.
    pub h: f64,
    /// Number of communication steps.
    pub steps: usize,
}

/// Default communication step, s (a 1 kHz torque loop).
pub const DEFAULT_STEP: f64 = 1e-3;
/// Default run length of the paper's scenarios, s (two periods of the 5.2 reference).
pub const DEFAULT_DURATION: f64 = 20.0;

impl LoopSpec {
    /// Section 5.2: q(0) = (0.7, −0.1), the 5.2 disturbance and reference, Table 1 gains,
    /// nominal model of Section 5.2, 20 s at 1 ms.
    pub fn paper_5_2(law: Law) -> Self {
        Self {
            controller: ControllerConfig::table1(law),
            nominal: TwoLinkParams::paper_nominal(),
            nominal_form: TwoLinkForm::Consistent,
            plant: PlantParams::default(),
            trajectory: Trajectory::paper_5_2(),
            t0: 0.0,
            h: DEFAULT_STEP,
            steps: (DEFAULT_DURATION / DEFAULT_STEP).round() as usize,
        }
    }

    /// Section 5.4: q(0) = (0.3, 0.2), limits ±35 N·m, a = diag(5, 5), the exponential
    /// reference; the disturbance of 5.2 is kept (the paper does not say otherwise).
    pub fn paper_5_4(law: Law) -> Self {
        let mut s = Self::paper_5_2(law);
        s.controller = s.controller.with_symmetric_limits(35.0);
        s.plant.q0 = [0.3, 0.2];
        s.trajectory = Trajectory::paper_5_4();
        s
    }
}

/// The signals at every communication point (index k: time `t[k]`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Record {
    pub t: Vec<f64>,
    /// True joint angles, rad.
    pub q: Vec<[f64; 2]>,
    /// True joint velocities, rad/s.
    pub dq: Vec<[f64; 2]>,
    /// Measured angles (true + noise): what the controller sees, rad.
    pub q_meas: Vec<[f64; 2]>,
    pub dq_meas: Vec<[f64; 2]>,
    pub q_ref: Vec<[f64; 2]>,
    pub dq_ref: Vec<[f64; 2]>,
    pub ddq_ref: Vec<[f64; 2]>,
    /// Saturated torque applied to the plant, N·m.
    pub tau: Vec<[f64; 2]>,
    /// Commanded torque before saturation, N·m.
    pub tau_cmd: Vec<[f64; 2]>,
    /// Tracking error of the measured angles `q_meas − q_ref` (the controller's e), rad.
    pub e: Vec<[f64; 2]>,
    /// The law's sliding variable (s̄ under compensation).
    pub s: Vec<[f64; 2]>,
    pub l: Vec<f64>,
    pub delta: Vec<[f64; 2]>,
    pub chi: Vec<[f64; 2]>,
    pub b_hat: Vec<[f64; 3]>,
}

impl Record {
    fn with_capacity(n: usize) -> Self {
        Self {
            t: Vec::with_capacity(n),
            q: Vec::with_capacity(n),
            dq: Vec::with_capacity(n),
            q_meas: Vec::with_capacity(n),
            dq_meas: Vec::with_capacity(n),
            q_ref: Vec::with_capacity(n),
            dq_ref: Vec::with_capacity(n),
            ddq_ref: Vec::with_capacity(n),
            tau: Vec::with_capacity(n),
            tau_cmd: Vec::with_capacity(n),
            e: Vec::with_capacity(n),
            s: Vec::with_capacity(n),
            l: Vec::with_capacity(n),
            delta: Vec::with_capacity(n),
            chi: Vec::with_capacity(n),
            b_hat: Vec::with_capacity(n),
        }
    }

    pub fn len(&self) -> usize {
        self.t.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// True tracking error `q − q_ref` at point k, rad.
    pub fn true_error(&self, k: usize) -> [f64; 2] {
        [
            self.q[k][0] - self.q_ref[k][0],
            self.q[k][1] - self.q_ref[k][1],
        ]
    }

    /// Indices of the points with `t0 ≤ t ≤ t1`.
    pub fn window(&self, t0: f64, t1: f64) -> impl Iterator<Item = usize> + '_ {
        (0..self.len()).filter(move |&k| self.t[k] >= t0 && self.t[k] <= t1)
    }

    /// Largest `|q_i − q_ref,i|` over joints and the points with `t0 ≤ t ≤ t1`, rad.
    pub fn max_abs_error(&self, t0: f64, t1: f64) -> f64 {
        self.window(t0, t1)
            .flat_map(|k| self.true_error(k))
            .fold(0.0, |m: f64, x| m.max(x.abs()))
    }

    /// Root mean square of `q_i − q_ref,i` for joint `i` over `t0 ≤ t ≤ t1`, rad.
    pub fn rms_error(&self, joint: usize, t0: f64, t1: f64) -> f64 {
        let (mut sum, mut n) = (0.0, 0usize);
        for k in self.window(t0, t1) {
            let e = self.true_error(k)[joint];
            sum += e * e;
            n += 1;
        }
        if n == 0 { 0.0 } else { (sum / n as f64).sqrt() }
    }

    fn push(&mut self, t: f64, plant: &Plant, inp: &Inputs<2>, out: &Output<2>, ctrl: &Ctrl) {
        let a = |v: &Vector2<f64>| [v[0], v[1]];
        let x = ctrl.state();
        self.t.push(t);
        self.q.push(a(&plant.q_true()));
        self.dq.push(a(&plant.dq_true()));
        self.q_meas.push(a(&inp.q));
        self.dq_meas.push(a(&inp.dq));
        self.q_ref.push(a(&inp.q_ref));
        self.dq_ref.push(a(&inp.dq_ref));
        self.ddq_ref.push(a(&inp.ddq_ref));
        self.tau.push(a(&out.tau));
        self.tau_cmd.push(a(&out.tau_cmd));
        self.e.push(a(&out.e));
        self.s.push(a(&out.s));
        self.l.push(x.l);
        self.delta.push(a(&x.delta));
        self.chi.push(a(&x.chi));
        self.b_hat.push(x.b_hat);
    }
}

/// Why a run stopped.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopError {
    /// Communication point at which it failed, s.
    pub time: f64,
    pub message: String,
}

impl fmt::Display for LoopError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "closed loop failed at t = {} s: {}",
            self.time, self.message
        )
    }
}

impl std::error::Error for LoopError {}

type Ctrl = Controller<2, TwoLinkArm>;

/// The loop's parts, stepped one communication point at a time (for benchmarks and for
/// callers that do not want a [`Record`]).
pub struct ClosedLoop {
    pub trajectory: Trajectory<2>,
    pub controller: Ctrl,
    pub plant: Plant,
    pub t: f64,
    pub h: f64,
}

impl ClosedLoop {
    pub fn new(spec: &LoopSpec) -> Result<Self, LoopError> {
        let fail = |message: String| LoopError {
            time: spec.t0,
            message,
        };
        if !(spec.h > 0.0 && spec.h.is_finite() && spec.t0.is_finite()) {
            return Err(fail(format!(
                "t0 = {} and h = {} must be finite with h > 0",
                spec.t0, spec.h
            )));
        }
        spec.trajectory.validate().map_err(fail)?;
        let nominal = TwoLinkArm::new(spec.nominal, spec.nominal_form);
        let controller =
            Controller::new(spec.controller, nominal).map_err(|e: ControlError| fail(e.0))?;
        let plant = Plant::new(spec.plant, spec.t0).map_err(fail)?;
        Ok(Self {
            trajectory: spec.trajectory,
            controller,
            plant,
            t: spec.t0,
            h: spec.h,
        })
    }

    /// The controller's inputs at the current communication point.
    #[inline]
    pub fn inputs(&self) -> Inputs<2> {
        let r = self.trajectory.eval(self.t);
        let q = self.plant.q_measured();
        let dq = self.plant.dq_measured();
        Inputs::from_arrays([q[0], q[1]], [dq[0], dq[1]], r.q, r.dq, r.ddq)
    }

    /// One communication step from `self.t`, given the evaluation at `self.t`.
    #[inline]
    pub fn step_with(&mut self, inp: &Inputs<2>, out: &Output<2>) -> Result<(), LoopError> {
        let t = self.t;
        let fail = |message: String| LoopError { time: t, message };
        inp.check_finite().map_err(|e| fail(e.0))?;
        self.plant
            .step(t, self.h, out.tau, Vector2::zeros())
            .map_err(|e| fail(e.to_string()))?;
        self.controller
            .advance(out, self.h)
            .map_err(|e| fail(e.0))?;
        self.t += self.h;
        Ok(())
    }

    /// One communication step from `self.t`; returns the evaluation made at `self.t`.
    #[inline]
    pub fn step(&mut self) -> Result<Output<2>, LoopError> {
        let inp = self.inputs();
        let out = self.controller.output(&inp);
        self.step_with(&inp, &out)?;
        Ok(out)
    }
}

/// Runs `spec` and records the signals at every communication point (`steps + 1` points).
pub fn run(spec: &LoopSpec) -> Result<Record, LoopError> {
    let mut lp = ClosedLoop::new(spec)?;
    let mut rec = Record::with_capacity(spec.steps + 1);
    for _ in 0..spec.steps {
        let inp = lp.inputs();
        let out = lp.controller.output(&inp);
        rec.push(lp.t, &lp.plant, &inp, &out, &lp.controller);
        lp.step_with(&inp, &out)?;
    }
    let inp = lp.inputs();
    let out = lp.controller.output(&inp);
    rec.push(lp.t, &lp.plant, &inp, &out, &lp.controller);
    Ok(rec)
}
