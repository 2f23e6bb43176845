//! What every simulated arm shares: the integration methods and their settings, the step
//! errors, the sensor noise draw, and one communication step's integration (input checks,
//! method dispatch, failure mapping). The 2-link [`Plant`](super::Plant) and the n-joint
//! [`RobotPlant`](super::robot::RobotPlant) differ only in their right-hand side.

use std::fmt;

use nalgebra::SVector;

use super::integrate::{self, Dopri54Settings, FailureKind, Work};
use crate::rng::Xoshiro256;

/// A simulated arm's complete internal state (what a saved FMU state must hold), `D = 2N`:
/// the 2-link plant's ([`PlantState`](super::PlantState)) and every robot plant's
/// ([`RobotPlantState`](super::robot::RobotPlantState)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmState<const N: usize, const D: usize> {
    /// Time of the state, s.
    pub t: f64,
    /// True joint positions, rad (m for a prismatic joint).
    pub q: SVector<f64, N>,
    /// True joint velocities, rad/s (m/s).
    pub dq: SVector<f64, N>,
    /// Noise generator, advanced by the draws made so far.
    pub rng: Xoshiro256,
    /// The noise drawn at this communication point: N position offsets, then N velocity
    /// offsets.
    pub noise: [f64; D],
    /// Dormand–Prince step proposed for the next step, s (0: none yet; unused by RK4).
    pub h_next: f64,
}

impl<const N: usize, const D: usize> ArmState<N, D> {
    /// `[q, q̇]`, the integrator's state vector.
    fn packed(&self) -> SVector<f64, D> {
        SVector::from_fn(|i, _| if i < N { self.q[i] } else { self.dq[i - N] })
    }

    /// One communication step from `t` to `t + h` of `ẋ = rhs(t, x)`, `x = [q, q̇]`, with
    /// `integrator` (see [`integrate_step`]); on success the state is the integrated one,
    /// with the step proposed for the next one and the noise of the new communication point
    /// (amplitudes `noise_q`, `noise_dq`). On failure the state is left as it was.
    pub(crate) fn integrate<F>(
        &mut self,
        integrator: &Integrator,
        rhs: &mut F,
        (t, h): (f64, f64),
        (noise_q, noise_dq): (f64, f64),
    ) -> Result<Work, StepError>
    where
        F: FnMut(f64, &SVector<f64, D>) -> Result<SVector<f64, D>, StepFailure>,
    {
        let mut h_next = self.h_next;
        let x0 = self.packed();
        let (x, work) = integrate_step(integrator, rhs, t, h, &x0, &mut h_next)?;
        self.t = t + h;
        self.q = SVector::from_fn(|i, _| x[i]);
        self.dq = SVector::from_fn(|i, _| x[N + i]);
        self.h_next = h_next;
        self.noise = draw_noise(&mut self.rng, noise_q, noise_dq);
        Ok(work)
    }
}

/// Default largest RK4 step, s: 100 steps per period of the 100 Hz disturbance term.
pub const RK4_DEFAULT_MAX_STEP: f64 = 1e-4;
/// Default largest Dormand–Prince step, s: 10 steps per period of the 100 Hz term, so each
/// period is sampled by 70 stages and the error estimate cannot step over the oscillation;
/// within that bound the error controller picks the step.
pub const DOPRI_DEFAULT_MAX_STEP: f64 = 1e-3;

/// The integration method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    /// Classical RK4; a communication step `h` is split into `ceil(h / max_step)` equal steps.
    Rk4 { max_step: f64 },
    /// Adaptive Dormand–Prince 5(4) with mixed error tolerance `atol + rtol |x|` per state
    /// component, steps at most `max_step`, step size remembered across communication steps.
    DormandPrince54 { rtol: f64, atol: f64, max_step: f64 },
}

crate::choice_enum! {
    /// Which integration method, without its settings.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum IntegratorKind {
        /// [`Integrator::Rk4`].
        Rk4 => (
            "rk4",
            "classical Runge-Kutta 4, ceil(h / max_step) equal sub-steps per communication step"
        ),
        /// [`Integrator::DormandPrince54`].
        DormandPrince54 => (
            "dopri54",
            "adaptive Dormand-Prince 5(4), steps at most dopri_max_step"
        ),
    }
}

impl Integrator {
    /// The method, without its settings.
    pub const fn kind(&self) -> IntegratorKind {
        match self {
            Integrator::Rk4 { .. } => IntegratorKind::Rk4,
            Integrator::DormandPrince54 { .. } => IntegratorKind::DormandPrince54,
        }
    }
}

impl Default for Integrator {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl Integrator {
    /// RK4 with its default largest step.
    pub const DEFAULT: Self = Self::Rk4 {
        max_step: RK4_DEFAULT_MAX_STEP,
    };

    /// Dormand-Prince with its default tolerances and largest step.
    pub const fn dopri_default() -> Self {
        Self::DormandPrince54 {
            rtol: 1e-8,
            atol: 1e-10,
            max_step: DOPRI_DEFAULT_MAX_STEP,
        }
    }

    /// Rejects settings the integrator cannot run with, naming the setting and the reason.
    pub fn validate(&self) -> Result<(), String> {
        let max_step = match *self {
            Integrator::Rk4 { max_step } => max_step,
            Integrator::DormandPrince54 {
                rtol,
                atol,
                max_step,
            } => {
                if !positive_finite(rtol) {
                    return Err(format!(
                        "relative tolerance {rtol} is invalid: it must be positive and finite"
                    ));
                }
                if !positive_finite(atol) {
                    return Err(format!(
                        "absolute tolerance {atol} is invalid: it must be positive and finite"
                    ));
                }
                max_step
            }
        };
        if !positive_finite(max_step) {
            return Err(format!(
                "max_step = {max_step} s is invalid: the internal step must be positive and finite"
            ));
        }
        Ok(())
    }
}

/// Why a step failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepFailure {
    /// The communication step size is not positive and finite.
    BadStepSize(f64),
    /// An input torque is NaN or infinite.
    NonFiniteInput,
    /// The state or its derivative became NaN or infinite.
    NonFiniteState,
    /// `M(q)` lost positive definiteness (the 2-link arm's printed form; a chain whose
    /// articulated inertia at a joint vanishes, e.g. a point mass on its own joint axis).
    MassNotPositiveDefinite,
    /// The adaptive step fell below what the time resolution allows.
    StepUnderflow(f64),
    /// The adaptive integrator exceeded its step budget within one communication step.
    TooManySteps,
}

/// A failed step: when (the integrator's time at failure) and why. The plant state is left
/// as it was before the step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepError {
    pub time: f64,
    pub failure: StepFailure,
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let t = self.time;
        match self.failure {
            StepFailure::BadStepSize(h) => {
                write!(
                    f,
                    "at t = {t} s: step size {h} s is not positive and finite"
                )
            }
            StepFailure::NonFiniteInput => write!(f, "at t = {t} s: an input torque is not finite"),
            StepFailure::NonFiniteState => {
                write!(
                    f,
                    "at t = {t} s: the arm's state became non-finite (NaN or infinite)"
                )
            }
            StepFailure::MassNotPositiveDefinite => {
                write!(
                    f,
                    "at t = {t} s: the mass matrix is no longer positive definite"
                )
            }
            StepFailure::StepUnderflow(h) => write!(
                f,
                "at t = {t} s: the adaptive step fell to {h} s; the tolerance cannot be met"
            ),
            StepFailure::TooManySteps => write!(
                f,
                "at t = {t} s: the communication step needs more than {} internal steps; \
                 use shorter communication steps or a larger max_step",
                integrate::MAX_STEPS_PER_CALL
            ),
        }
    }
}

impl std::error::Error for StepError {}

/// Work done by one communication step (for benchmarks and diagnostics).
pub type StepWork = Work;

pub(crate) fn positive_finite(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

pub(crate) fn all_finite<const D: usize>(x: &SVector<f64, D>) -> bool {
    x.iter().all(|v| v.is_finite())
}

/// Rejects a noise amplitude that is negative or not finite, naming it.
pub(crate) fn check_noise(name: &str, a: f64) -> Result<(), String> {
    if a >= 0.0 && a.is_finite() {
        Ok(())
    } else {
        Err(format!(
            "{name} = {a} is invalid: a noise amplitude must be finite and >= 0"
        ))
    }
}

/// One communication point's noise for a state `(q, q̇)` of `D = 2N` components: N draws
/// of amplitude `noise_q` (the angles), then N of `noise_dq` (the velocities). All D draws
/// are made whatever the amplitudes, so that the sequence on q does not depend on whether
/// q̇ is noisy and vice versa.
pub(crate) fn draw_noise<const D: usize>(
    rng: &mut Xoshiro256,
    noise_q: f64,
    noise_dq: f64,
) -> [f64; D] {
    core::array::from_fn(|i| rng.uniform_symmetric(if i < D / 2 { noise_q } else { noise_dq }))
}

/// Refuses a communication step that is not positive and finite, at a non-finite time, or
/// with a non-finite applied torque, before anything is integrated.
pub(crate) fn check_request<const N: usize>(
    t: f64,
    h: f64,
    applied: &SVector<f64, N>,
) -> Result<(), StepError> {
    if !positive_finite(h) || !t.is_finite() {
        return Err(StepError {
            time: t,
            failure: StepFailure::BadStepSize(h),
        });
    }
    if !all_finite(applied) {
        return Err(StepError {
            time: t,
            failure: StepFailure::NonFiniteInput,
        });
    }
    Ok(())
}

/// Integrates `ẋ = rhs(t, x)` from `t` to `t + h` with `integrator`. `h_next` is the
/// Dormand–Prince step carried across communication steps; it is updated only on success,
/// so a failed step leaves the caller's state as it was. Returns the new state and the work.
pub(crate) fn integrate_step<const D: usize, F>(
    integrator: &Integrator,
    rhs: &mut F,
    t: f64,
    h: f64,
    x0: &SVector<f64, D>,
    h_next: &mut f64,
) -> Result<(SVector<f64, D>, Work), StepError>
where
    F: FnMut(f64, &SVector<f64, D>) -> Result<SVector<f64, D>, StepFailure>,
{
    let mut work = Work::default();
    let mut h_mem = *h_next;
    let result = match *integrator {
        Integrator::Rk4 { max_step } => {
            let n = integrate::rk4_substeps(h, max_step);
            // Refuse up front rather than hold the importer for hours (h = 1e9 s would
            // need 1e13 sub-steps); the same bound as the adaptive integrator's.
            if n > integrate::MAX_STEPS_PER_CALL {
                return Err(StepError {
                    time: t,
                    failure: StepFailure::TooManySteps,
                });
            }
            integrate::rk4(rhs, t, x0, h, n, &mut work)
        }
        Integrator::DormandPrince54 {
            rtol,
            atol,
            max_step,
        } => {
            let s = Dopri54Settings {
                rtol,
                atol,
                max_step,
            };
            integrate::dopri54(rhs, t, x0, h, &s, &mut h_mem, &mut work)
        }
    };
    let x = result.map_err(|f| StepError {
        time: f.time,
        failure: match f.kind {
            FailureKind::Rhs(e) => e,
            FailureKind::NonFinite => StepFailure::NonFiniteState,
            FailureKind::StepUnderflow { h } => StepFailure::StepUnderflow(h),
            FailureKind::TooManySteps => StepFailure::TooManySteps,
        },
    })?;
    // Return only a finite new state; the integrators already check, this keeps the
    // invariant local to the commit.
    if !all_finite(&x) {
        return Err(StepError {
            time: t + h,
            failure: StepFailure::NonFiniteState,
        });
    }
    *h_next = h_mem;
    Ok((x, work))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_draws_angles_first_then_velocities() {
        let mut a = Xoshiro256::from_seed(3);
        let mut b = a;
        let n: [f64; 6] = draw_noise(&mut a, 1e-3, 2.0);
        let expect: [f64; 6] =
            core::array::from_fn(|i| b.uniform_symmetric(if i < 3 { 1e-3 } else { 2.0 }));
        assert_eq!(n, expect);
        assert_eq!(a, b);
        assert!(n[..3].iter().all(|v| v.abs() <= 1e-3));
        assert!(n[3..].iter().any(|v| v.abs() > 1e-3));
        // Zero amplitude still advances the generator by one draw per component.
        let mut c = Xoshiro256::from_seed(3);
        let z: [f64; 6] = draw_noise(&mut c, 0.0, 0.0);
        assert_eq!(z, [0.0; 6]);
        assert_eq!(c, a);
    }

    #[test]
    fn integrator_settings_are_checked() {
        assert!(Integrator::default().validate().is_ok());
        assert!(Integrator::dopri_default().validate().is_ok());
        let e = Integrator::Rk4 { max_step: f64::NAN }
            .validate()
            .unwrap_err();
        assert!(e.starts_with("max_step"), "{e}");
    }
}
