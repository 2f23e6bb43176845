//! The simulated arm, independent of FMI: the true 2-link dynamics, the paper's disturbance,
//! sensor noise and the integrators.
//!
//! One communication step `step(t, h, τ, τ_ext)` holds the applied torques over `[t, t+h]`,
//! evaluates the disturbance at the integrator's own stage times, and integrates
//! `M q̈ = τ + τ_ext + τd(t) − C q̇ − G`. Measured outputs are the true state plus noise drawn
//! once per communication point (at construction, then after each successful step), so a
//! rolled-back state reproduces exactly the same outputs.
//!
//! [`robot::RobotPlant`] is the same plant for any serial chain of N joints; both share
//! [`stepping`] (integrators, step errors, the noise draw).

pub mod integrate;
pub mod robot;
pub mod stepping;

use nalgebra::{Vector2, Vector4};

use crate::dynamics::two_link::solve_spd2;
use crate::dynamics::{Manipulator, TwoLinkArm, TwoLinkForm, TwoLinkParams};
use crate::rng::Xoshiro256;
pub use stepping::{
    DOPRI_DEFAULT_MAX_STEP, Integrator, IntegratorKind, RK4_DEFAULT_MAX_STEP, StepError,
    StepFailure, StepWork,
};
use stepping::{all_finite, check_noise, check_request, draw_noise, positive_finite};

crate::choice_enum! {
    /// The built-in disturbance torque τd(t).
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
    pub enum DisturbanceKind {
        /// τd = 0.
        None => ("none", "no disturbance"),
        /// Section 5.2: `τd1 = 8 sin t + 0.5 sin 200πt`, `τd2 = 6 cos 2t + 0.5 sin 200πt`, N·m.
        #[default]
        Paper52 => (
            "paper_5_2",
            "tau_d1 = 8 sin t + 0.5 sin 200 pi t, tau_d2 = 6 cos 2t + 0.5 sin 200 pi t (Section 5.2)"
        ),
    }
}

/// The disturbance and its amplitude scale (τd is multiplied by `scale`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disturbance {
    pub kind: DisturbanceKind,
    pub scale: f64,
}

impl Disturbance {
    /// Section 5.2's disturbance at full scale.
    pub const DEFAULT: Self = Self {
        kind: DisturbanceKind::Paper52,
        scale: 1.0,
    };
}

impl Default for Disturbance {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl Disturbance {
    /// τd at time `t`, N·m.
    pub fn torque(&self, t: f64) -> Vector2<f64> {
        match self.kind {
            DisturbanceKind::None => Vector2::zeros(),
            DisturbanceKind::Paper52 => {
                let hf = 0.5 * (200.0 * std::f64::consts::PI * t).sin();
                self.scale * Vector2::new(8.0 * t.sin() + hf, 6.0 * (2.0 * t).cos() + hf)
            }
        }
    }
}

/// Everything that defines a plant run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantParams {
    pub arm: TwoLinkParams,
    pub form: TwoLinkForm,
    /// Initial joint angles, rad (Section 5.2: 0.7, -0.1).
    pub q0: [f64; 2],
    /// Initial joint velocities, rad/s.
    pub dq0: [f64; 2],
    pub disturbance: Disturbance,
    /// Amplitude `a` of the uniform noise in [-a, a] added to each measured angle, rad.
    pub noise_q: f64,
    /// Amplitude of the uniform noise added to each measured velocity, rad/s.
    pub noise_dq: f64,
    /// Seed of the noise generator.
    pub seed: u64,
    pub integrator: Integrator,
}

impl PlantParams {
    /// The paper's true arm, the Section 5.2 initial state and disturbance, no noise, RK4.
    pub const DEFAULT: Self = Self {
        arm: TwoLinkParams::paper_true(),
        form: TwoLinkForm::Consistent,
        q0: [0.7, -0.1],
        dq0: [0.0, 0.0],
        disturbance: Disturbance::DEFAULT,
        noise_q: 0.0,
        noise_dq: 0.0,
        seed: 0,
        integrator: Integrator::DEFAULT,
    };
}

impl Default for PlantParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl PlantParams {
    /// Rejects parameters the model cannot run with, naming the parameter and the reason.
    pub fn validate(&self) -> Result<(), String> {
        let a = &self.arm;
        let positive = [
            ("m1", a.m1, "kg"),
            ("m2", a.m2, "kg"),
            ("l1", a.l1, "m"),
            ("l2", a.l2, "m"),
            ("J1", a.j1, "kg.m2"),
            ("J2", a.j2, "kg.m2"),
        ];
        for (name, v, unit) in positive {
            if !positive_finite(v) {
                return Err(format!(
                    "{name} = {v} {unit} is invalid: a mass, length or inertia must be positive and finite"
                ));
            }
        }
        let finite = [
            ("g", a.g),
            ("q0[1]", self.q0[0]),
            ("q0[2]", self.q0[1]),
            ("dq0[1]", self.dq0[0]),
            ("dq0[2]", self.dq0[1]),
            ("disturbance_scale", self.disturbance.scale),
        ];
        for (name, v) in finite {
            if !v.is_finite() {
                return Err(format!("{name} = {v} is invalid: it must be finite"));
            }
        }
        check_noise("noise_q", self.noise_q)?;
        check_noise("noise_dq", self.noise_dq)?;
        self.integrator.validate()?;
        // The consistent M is positive definite whenever the masses, lengths and inertias are
        // positive; the printed form's need not be, so check it at the initial angles.
        let arm = TwoLinkArm::new(self.arm, self.form);
        let q0 = Vector2::from(self.q0);
        let m = arm.mass_matrix(&q0);
        if !(m[(0, 0)] > 0.0 && m.determinant() > 0.0) {
            return Err(format!(
                "the mass matrix at q0 = ({}, {}) is not positive definite (M = [[{}, {}], [{}, {}]])",
                q0[0],
                q0[1],
                m[(0, 0)],
                m[(0, 1)],
                m[(1, 0)],
                m[(1, 1)]
            ));
        }
        Ok(())
    }
}

/// The 2-link plant's complete internal state (what a saved FMU state must hold); its noise
/// is `[q1, q2, dq1, dq2]` offsets.
pub type PlantState = stepping::ArmState<2, 4>;

/// The simulated 2-link arm.
#[derive(Clone, Debug, PartialEq)]
pub struct Plant {
    params: PlantParams,
    arm: TwoLinkArm,
    state: PlantState,
}

impl Plant {
    /// A plant at time `t0` in its initial state, after validating `params`. The first noise
    /// sample (for the outputs at `t0`) is drawn here.
    pub fn new(params: PlantParams, t0: f64) -> Result<Self, String> {
        params.validate()?;
        if !t0.is_finite() {
            return Err(format!("start time {t0} s is not finite"));
        }
        let mut state = PlantState {
            t: t0,
            q: Vector2::from(params.q0),
            dq: Vector2::from(params.dq0),
            rng: Xoshiro256::from_seed(params.seed),
            noise: [0.0; 4],
            h_next: 0.0,
        };
        state.noise = draw_noise(&mut state.rng, params.noise_q, params.noise_dq);
        Ok(Self {
            arm: TwoLinkArm::new(params.arm, params.form),
            params,
            state,
        })
    }

    pub fn params(&self) -> &PlantParams {
        &self.params
    }

    pub fn arm(&self) -> &TwoLinkArm {
        &self.arm
    }

    pub fn state(&self) -> &PlantState {
        &self.state
    }

    /// Replaces the internal state (e.g. from a saved FMU state). Rejects non-finite states.
    pub fn set_state(&mut self, state: PlantState) -> Result<(), String> {
        let all = [
            state.t,
            state.q[0],
            state.q[1],
            state.dq[0],
            state.dq[1],
            state.noise[0],
            state.noise[1],
            state.noise[2],
            state.noise[3],
            state.h_next,
        ];
        if all.iter().any(|v| !v.is_finite()) || state.h_next < 0.0 {
            return Err("the plant state holds a non-finite value or a negative step".into());
        }
        self.state = state;
        Ok(())
    }

    pub fn q_true(&self) -> Vector2<f64> {
        self.state.q
    }

    pub fn dq_true(&self) -> Vector2<f64> {
        self.state.dq
    }

    /// Measured angles: true angles plus this communication point's noise, rad.
    pub fn q_measured(&self) -> Vector2<f64> {
        self.state.q + Vector2::new(self.state.noise[0], self.state.noise[1])
    }

    /// Measured velocities: true velocities plus this communication point's noise, rad/s.
    pub fn dq_measured(&self) -> Vector2<f64> {
        self.state.dq + Vector2::new(self.state.noise[2], self.state.noise[3])
    }

    /// Total mechanical energy of the true state, J (see [`TwoLinkArm::energy`]).
    pub fn energy(&self) -> f64 {
        self.arm.energy(&self.state.q, &self.state.dq)
    }

    /// Model Exchange: sets the true state `(q, q̇)` an importer's integrator proposes
    /// (finite values, checked by the caller); time, noise and generator are left alone.
    pub fn set_arm_state(&mut self, q: Vector2<f64>, dq: Vector2<f64>) {
        self.state.q = q;
        self.state.dq = dq;
    }

    /// Model Exchange: the whole torque acting on the arm at time `t` with `tau + tau_ext =
    /// applied`: `applied + τ_d(t)`, N·m.
    pub fn applied_torque(&self, t: f64, applied: &Vector2<f64>) -> Vector2<f64> {
        applied + self.params.disturbance.torque(t)
    }

    /// Model Exchange: `q̈` of the state at time `t` with `tau + tau_ext = applied` (the right-
    /// hand side [`Plant::step`] integrates, bit for bit); `None` for a mass matrix that is
    /// not positive definite or a non-finite result.
    pub fn acceleration(&self, t: f64, applied: &Vector2<f64>) -> Option<Vector2<f64>> {
        let tau = self.applied_torque(t, applied);
        self.arm
            .acceleration(&self.state.q, &self.state.dq, &tau)
            .filter(all_finite)
    }

    /// Advances from `t` to `t + h` with `tau + tau_ext` held constant over the step. On
    /// failure the state is unchanged and the error says when and why.
    pub fn step(
        &mut self,
        t: f64,
        h: f64,
        tau: Vector2<f64>,
        tau_ext: Vector2<f64>,
    ) -> Result<StepWork, StepError> {
        let applied = tau + tau_ext;
        check_request(t, h, &applied)?;
        let arm = self.arm;
        let dist = self.params.disturbance;
        // RK4's second and third stages are at the same time: the disturbance (three sines)
        // is evaluated once for both, the same value as twice (same time, same function).
        let mut last_dist = (f64::NAN, Vector2::zeros());
        let mut rhs = |tt: f64, x: &Vector4<f64>| -> Result<Vector4<f64>, StepFailure> {
            let q = Vector2::new(x[0], x[1]);
            let dq = Vector2::new(x[2], x[3]);
            let d = arm.terms(&q, &dq);
            if tt.to_bits() != last_dist.0.to_bits() {
                last_dist = (tt, dist.torque(tt));
            }
            let b = applied + last_dist.1 - d.c * dq - d.g;
            match solve_spd2(&d.m, &b) {
                Some(ddq) => Ok(Vector4::new(dq[0], dq[1], ddq[0], ddq[1])),
                None if all_finite(x) && all_finite(&b) => {
                    Err(StepFailure::MassNotPositiveDefinite)
                }
                None => Err(StepFailure::NonFiniteState),
            }
        };
        let p = &self.params;
        self.state
            .integrate(&p.integrator, &mut rhs, (t, h), (p.noise_q, p.noise_dq))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use integrate::Work;

    fn zero() -> Vector2<f64> {
        Vector2::zeros()
    }

    /// A free (unforced, undisturbed) arm from a state with both kinetic and potential energy.
    fn free_params(g: f64, integrator: Integrator) -> PlantParams {
        PlantParams {
            arm: TwoLinkParams {
                g,
                ..TwoLinkParams::paper_true()
            },
            q0: [0.7, -0.1],
            dq0: [1.5, -2.0],
            disturbance: Disturbance {
                kind: DisturbanceKind::None,
                scale: 1.0,
            },
            integrator,
            ..PlantParams::default()
        }
    }

    /// Runs 10 s of communication steps `h` with zero torque; returns the largest relative
    /// energy deviation, the range of the kinetic energy relative to the energy (to show the
    /// motion is not trivial) and the work done.
    fn energy_drift(p: PlantParams, h: f64) -> (f64, f64, Work) {
        let mut plant = Plant::new(p, 0.0).unwrap();
        let e0 = plant.energy();
        let (mut worst, mut kmin, mut kmax) = (0.0f64, f64::MAX, f64::MIN);
        let mut total = Work::default();
        let n = (10.0 / h).round() as usize;
        for i in 0..n {
            let w = plant.step(i as f64 * h, h, zero(), zero()).unwrap();
            total.rhs_evals += w.rhs_evals;
            total.accepted += w.accepted;
            total.rejected += w.rejected;
            worst = worst.max((plant.energy() - e0).abs() / e0.abs());
            let k = plant
                .arm()
                .kinetic_energy(&plant.q_true(), &plant.dq_true());
            kmin = kmin.min(k);
            kmax = kmax.max(k);
        }
        assert!((plant.state().t - 10.0).abs() < 1e-9);
        (worst, (kmax - kmin) / e0.abs(), total)
    }

    #[test]
    fn rk4_conserves_energy_without_gravity() {
        let (drift, _, w) = energy_drift(free_params(0.0, Integrator::default()), 1e-3);
        assert!(drift < 1e-9, "relative energy drift {drift:e}");
        // 10 sub-steps of 4 stages per 1 ms step.
        assert_eq!(w.rhs_evals, 10_000 * 10 * 4);
    }

    #[test]
    fn rk4_conserves_energy_with_gravity() {
        let (drift, k_range, _) = energy_drift(free_params(9.8, Integrator::default()), 1e-3);
        assert!(drift < 1e-9, "relative energy drift {drift:e}");
        // The arm swings: kinetic and potential energy exchange a sizeable fraction.
        assert!(k_range > 0.1, "kinetic range {k_range}");
    }

    #[test]
    fn dopri_conserves_energy_to_its_tolerance() {
        // Communication and maximum steps of 0.1 s, so the error controller, not the step
        // bound, chooses the steps (at 1 ms steps every tolerance gives the same result).
        for g in [0.0, 9.8] {
            let mut evals = vec![];
            for rtol in [1e-8, 1e-10] {
                let integ = Integrator::DormandPrince54 {
                    rtol,
                    atol: rtol * 1e-2,
                    max_step: 0.1,
                };
                let (drift, _, w) = energy_drift(free_params(g, integ), 0.1);
                // The energy is an O(1) function of the state: its drift over 10 s stays
                // within a decade of the local tolerance, and within the RK4 bound at 1e-10.
                assert!(
                    drift < 10.0 * rtol,
                    "g = {g}, rtol {rtol:e}: drift {drift:e}, {w:?}"
                );
                if rtol <= 1e-10 {
                    assert!(drift < 1e-9, "g = {g}, rtol {rtol:e}: drift {drift:e}");
                }
                evals.push(w.rhs_evals);
            }
            // The tighter tolerance is bought with more steps.
            assert!(evals[1] > evals[0], "g = {g}: {evals:?}");
        }
    }

    #[test]
    fn printed_form_does_not_conserve_energy() {
        let p = PlantParams {
            form: TwoLinkForm::PaperPrinted,
            ..free_params(9.8, Integrator::default())
        };
        let (drift, _, _) = energy_drift(p, 1e-3);
        assert!(drift > 1e-3, "drift {drift:e}");
    }

    /// The true trajectory over 1 s under a torque profile and the paper's disturbance.
    fn trajectory(integrator: Integrator) -> Vec<Vector4<f64>> {
        let p = PlantParams {
            integrator,
            ..PlantParams::default()
        };
        let mut plant = Plant::new(p, 0.0).unwrap();
        let mut out = vec![];
        for i in 0..1000 {
            let t = i as f64 * 1e-3;
            let tau = Vector2::new(20.0 * (3.0 * t).sin() + 10.0, 5.0 * (5.0 * t).cos());
            plant.step(t, 1e-3, tau, zero()).unwrap();
            let s = plant.state();
            out.push(Vector4::new(s.q[0], s.q[1], s.dq[0], s.dq[1]));
        }
        out
    }

    fn max_diff(a: &[Vector4<f64>], b: &[Vector4<f64>]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).fixed_rows::<2>(0).abs().max())
            .fold(0.0, f64::max)
    }

    #[test]
    fn both_integrators_agree_with_a_fine_reference_under_disturbance() {
        let reference = trajectory(Integrator::Rk4 { max_step: 1e-6 });
        let rk4 = max_diff(&trajectory(Integrator::default()), &reference);
        let dopri = max_diff(&trajectory(Integrator::dopri_default()), &reference);
        assert!(rk4 < 1e-11, "RK4 max |Δq| {rk4:e}");
        assert!(dopri < 1e-8, "DOPRI max |Δq| {dopri:e}");
        // Evaluating τd once per communication step instead of at the stages is a visible
        // difference at this accuracy (what the test above would catch).
        let coarse = max_diff(&trajectory(Integrator::Rk4 { max_step: 1e-3 }), &reference);
        assert!(coarse > 10.0 * rk4, "coarse {coarse:e} vs {rk4:e}");
    }

    #[test]
    fn disturbance_values() {
        let d = Disturbance::default();
        let t = 0.3;
        let hf = 0.5 * (200.0 * std::f64::consts::PI * t).sin();
        let v = d.torque(t);
        assert!((v[0] - (8.0 * t.sin() + hf)).abs() < 1e-15);
        assert!((v[1] - (6.0 * (2.0 * t).cos() + hf)).abs() < 1e-15);
        let half = Disturbance {
            kind: DisturbanceKind::Paper52,
            scale: 0.5,
        };
        assert!((half.torque(t) - 0.5 * v).abs().max() < 1e-15);
        let none = Disturbance {
            kind: DisturbanceKind::None,
            scale: 1.0,
        };
        assert_eq!(none.torque(t), zero());
    }

    fn noisy(seed: u64) -> PlantParams {
        PlantParams {
            noise_q: 1e-3,
            noise_dq: 2e-2,
            seed,
            ..PlantParams::default()
        }
    }

    fn measured_run(p: PlantParams, n: usize) -> Vec<[f64; 8]> {
        let mut plant = Plant::new(p, 0.0).unwrap();
        let mut out = vec![];
        for i in 0..n {
            let (q, dq, qt, dqt) = (
                plant.q_measured(),
                plant.dq_measured(),
                plant.q_true(),
                plant.dq_true(),
            );
            out.push([q[0], q[1], dq[0], dq[1], qt[0], qt[1], dqt[0], dqt[1]]);
            plant.step(i as f64 * 1e-3, 1e-3, zero(), zero()).unwrap();
        }
        out
    }

    #[test]
    fn noise_has_the_asked_amplitude_and_zero_mean() {
        let run = measured_run(noisy(11), 20_000);
        for (j, a) in [(0, 1e-3), (1, 1e-3), (2, 2e-2), (3, 2e-2)] {
            let e: Vec<f64> = run.iter().map(|r| r[j] - r[j + 4]).collect();
            let n = e.len() as f64;
            let mean = e.iter().sum::<f64>() / n;
            let max = e.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let var = e.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
            // Rounding of (true + noise) - true adds ~1e-16; the bound is the amplitude.
            assert!(
                max <= a * (1.0 + 1e-9) && max > 0.99 * a,
                "output {j}: max {max}"
            );
            assert!(
                mean.abs() < 5.0 * a / (3.0 * n).sqrt(),
                "output {j}: mean {mean}"
            );
            assert!(
                (var / (a * a / 3.0) - 1.0).abs() < 0.05,
                "output {j}: var {var}"
            );
        }
        // Channels are not copies of each other.
        assert_ne!(run[5][0] - run[5][4], run[5][1] - run[5][5]);
    }

    #[test]
    fn same_seed_same_outputs_other_seed_other_noise_same_truth() {
        let a = measured_run(noisy(5), 500);
        let b = measured_run(noisy(5), 500);
        let c = measured_run(noisy(6), 500);
        assert_eq!(a, b);
        assert_ne!(a, c);
        // The noise only affects measurements, never the true motion.
        assert!(a.iter().zip(&c).all(|(x, y)| x[4..] == y[4..]));
        // Zero amplitude: measured equals true.
        let clean = measured_run(PlantParams::default(), 50);
        assert!(clean.iter().all(|r| r[..4] == r[4..]));
    }

    #[test]
    fn rollback_reproduces_the_outputs_exactly() {
        let mut plant = Plant::new(noisy(9), 0.0).unwrap();
        let tau = Vector2::new(3.0, -1.0);
        for i in 0..100 {
            plant.step(i as f64 * 1e-3, 1e-3, tau, zero()).unwrap();
        }
        let saved = *plant.state();
        let mut first = vec![];
        for i in 100..150 {
            plant.step(i as f64 * 1e-3, 1e-3, tau, zero()).unwrap();
            first.push((plant.q_measured(), plant.dq_measured()));
        }
        plant.set_state(saved).unwrap();
        for (k, i) in (100..150).enumerate() {
            plant.step(i as f64 * 1e-3, 1e-3, tau, zero()).unwrap();
            assert_eq!((plant.q_measured(), plant.dq_measured()), first[k]);
        }
    }

    #[test]
    fn dopri_state_carries_its_step_size() {
        let mut plant = Plant::new(
            PlantParams {
                integrator: Integrator::dopri_default(),
                ..PlantParams::default()
            },
            0.0,
        )
        .unwrap();
        assert_eq!(plant.state().h_next, 0.0);
        plant.step(0.0, 1e-3, zero(), zero()).unwrap();
        let h = plant.state().h_next;
        assert!(h > 0.0 && h <= DOPRI_DEFAULT_MAX_STEP, "h_next {h}");
    }

    #[test]
    fn non_finite_state_is_an_error_and_leaves_the_state() {
        for integrator in [Integrator::default(), Integrator::dopri_default()] {
            let p = PlantParams {
                integrator,
                ..PlantParams::default()
            };
            let mut plant = Plant::new(p, 0.0).unwrap();
            plant.step(0.0, 1e-3, zero(), zero()).unwrap();
            let before = plant.clone();
            // A finite but absurd torque: q̇ overflows, then C q̇ becomes ∞ and NaN follows.
            let err = plant
                .step(1e-3, 1.0, Vector2::new(1e300, 1e300), zero())
                .unwrap_err();
            assert_eq!(err.failure, StepFailure::NonFiniteState, "{integrator:?}");
            assert!(err.time >= 1e-3 && err.time <= 1.001, "{err}");
            assert!(err.to_string().contains("non-finite"), "{err}");
            assert_eq!(plant, before);
            // A non-finite input is rejected before integrating.
            let err = plant
                .step(1e-3, 1e-3, Vector2::new(f64::NAN, 0.0), zero())
                .unwrap_err();
            assert_eq!(err.failure, StepFailure::NonFiniteInput);
            let err = plant
                .step(1e-3, 1e-3, zero(), Vector2::new(0.0, f64::INFINITY))
                .unwrap_err();
            assert_eq!(err.failure, StepFailure::NonFiniteInput);
            for h in [0.0, -1e-3, f64::NAN] {
                let err = plant.step(1e-3, h, zero(), zero()).unwrap_err();
                assert!(matches!(err.failure, StepFailure::BadStepSize(_)));
            }
            assert_eq!(plant, before);
            // A step that would take hours is refused, not attempted.
            let err = plant.step(1e-3, 1e9, zero(), zero()).unwrap_err();
            assert_eq!(err.failure, StepFailure::TooManySteps, "{integrator:?}");
            assert!(err.to_string().contains("internal steps"), "{err}");
            assert_eq!(plant, before);
            // And the plant still works afterwards.
            plant.step(1e-3, 1e-3, zero(), zero()).unwrap();
        }
    }

    #[test]
    fn bad_parameters_are_rejected_with_their_name() {
        let base = PlantParams::default();
        let cases: Vec<(PlantParams, &str)> = vec![
            (
                PlantParams {
                    arm: TwoLinkParams {
                        m1: 0.0,
                        ..base.arm
                    },
                    ..base
                },
                "m1",
            ),
            (
                PlantParams {
                    arm: TwoLinkParams {
                        m2: -1.0,
                        ..base.arm
                    },
                    ..base
                },
                "m2",
            ),
            (
                PlantParams {
                    arm: TwoLinkParams {
                        l1: 0.0,
                        ..base.arm
                    },
                    ..base
                },
                "l1",
            ),
            (
                PlantParams {
                    arm: TwoLinkParams {
                        l2: f64::NAN,
                        ..base.arm
                    },
                    ..base
                },
                "l2",
            ),
            (
                PlantParams {
                    arm: TwoLinkParams {
                        j1: -5.0,
                        ..base.arm
                    },
                    ..base
                },
                "J1",
            ),
            (
                PlantParams {
                    arm: TwoLinkParams {
                        j2: 0.0,
                        ..base.arm
                    },
                    ..base
                },
                "J2",
            ),
            (
                PlantParams {
                    arm: TwoLinkParams {
                        g: f64::INFINITY,
                        ..base.arm
                    },
                    ..base
                },
                "g",
            ),
            (
                PlantParams {
                    integrator: Integrator::Rk4 { max_step: 0.0 },
                    ..base
                },
                "max_step",
            ),
            (
                PlantParams {
                    integrator: Integrator::Rk4 { max_step: -1e-4 },
                    ..base
                },
                "max_step",
            ),
            (
                PlantParams {
                    integrator: Integrator::DormandPrince54 {
                        rtol: 1e-8,
                        atol: 1e-10,
                        max_step: 0.0,
                    },
                    ..base
                },
                "max_step",
            ),
            (
                PlantParams {
                    integrator: Integrator::DormandPrince54 {
                        rtol: 0.0,
                        atol: 1e-10,
                        max_step: 1e-3,
                    },
                    ..base
                },
                "relative tolerance",
            ),
            (
                PlantParams {
                    integrator: Integrator::DormandPrince54 {
                        rtol: 1e-8,
                        atol: -1.0,
                        max_step: 1e-3,
                    },
                    ..base
                },
                "absolute tolerance",
            ),
            (
                PlantParams {
                    noise_q: -1e-3,
                    ..base
                },
                "noise_q",
            ),
            (
                PlantParams {
                    noise_dq: f64::NAN,
                    ..base
                },
                "noise_dq",
            ),
            (
                PlantParams {
                    q0: [f64::NAN, 0.0],
                    ..base
                },
                "q0[1]",
            ),
            (
                PlantParams {
                    disturbance: Disturbance {
                        kind: DisturbanceKind::Paper52,
                        scale: f64::NAN,
                    },
                    ..base
                },
                "disturbance_scale",
            ),
        ];
        for (p, name) in cases {
            let e = Plant::new(p, 0.0).unwrap_err();
            assert!(e.starts_with(name) || e.contains(name), "{name}: {e}");
        }
        assert!(Plant::new(base, 0.0).is_ok());
        assert!(Plant::new(base, f64::NAN).is_err());
    }
}
