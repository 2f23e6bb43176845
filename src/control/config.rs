//! Controller parameters, their Table 1 defaults and their validation.

use nalgebra::{ArrayStorage, SVector};

use super::ControlError;

crate::choice_enum! {
    /// Which control law computes the commanded torque.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
    pub enum Law {
        /// Adaptive super-twisting SMC, (7) with (8) or (40).
        Astsmc => ("ASTSMC", "adaptive super-twisting sliding-mode control, eq. (7)"),
        /// ASTSMC with saturation compensation, (25)-(30).
        Astsmcsc => ("ASTSMCSC", "ASTSMC with saturation compensation, eqs. (25)-(30)"),
        /// Adaptive non-singular fast terminal SMC, (38) (the paper's reference 26).
        Anftsmc => ("ANFTSMC", "adaptive non-singular fast terminal SMC, eq. (38) (ref. [26])"),
        /// Adaptive nonlinear SMC, (39) (the paper's reference 36), read as in `docs/paper-notes.md`.
        Ansmc => ("ANSMC", "adaptive nonlinear SMC, eq. (39) (ref. [36])"),
        /// Computed-torque PD baseline `τ = C0 q̇ + G0 + M0 (q̈d − Kd ė − Kp e)`.
        CtcPd => (
            "CTC_PD",
            "computed-torque PD baseline tau = C0 dq + G0 + M0 (ddq_ref - Kd de - Kp e)"
        ),
    }
}

impl Law {
    /// Whether the law uses the adaptive coefficient L (and δ).
    pub fn is_super_twisting(self) -> bool {
        matches!(self, Law::Astsmc | Law::Astsmcsc)
    }
}

crate::choice_enum! {
    /// The adaptive law for L used by ASTSMC and ASTSMCSC.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
    pub enum AdaptiveLaw {
        /// (8)/(30): `L̇ = r sign(‖s‖ − σ)` while `L ≥ L_min`, `L̇ = κ` below.
        PaperEq8 => (
            "paper_eq8",
            "eq. (8)/(30): dL = r sign(|s| - sigma) while L >= L_min, kappa below"
        ),
        /// (40), the paper's reference 29: `L̇ = r` while `‖s‖ > 0`, else 0 (L never falls).
        Ref29Eq40 => ("ref29_eq40", "eq. (40), ref. [29]: dL = r while |s| > 0, else 0"),
    }
}

crate::choice_enum! {
    /// Which auxiliary system (26) ASTSMCSC integrates.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
    pub enum ChiForm {
        /// As printed: `χ̇ = −a χ + τ̃`.
        Printed => ("printed", "as printed: dchi = -a chi + (tau - tau_cmd)"),
        /// `χ̇ = −a χ + M0⁻¹ τ̃`, with which the χ terms cancel exactly in `s̄̇` (`docs/paper-notes.md`).
        M0Scaled => (
            "m0_scaled",
            "dchi = -a chi + M0^-1 (tau - tau_cmd), exact cancellation in ds_bar"
        ),
    }
}

/// The sliding surface (2)-(3): `s = ė + ħ1 e + ħ2 μ(e) sig^α(e)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceParams<const N: usize> {
    /// Exponent α, 0 < α < 1.
    pub alpha: f64,
    /// Switching thresholds θ_i > 0 of μ (on `|e_i|^(1−α)`).
    pub theta: SVector<f64, N>,
    /// ħ1 (diagonal), 1/s.
    pub hbar1: SVector<f64, N>,
    /// ħ2 (diagonal).
    pub hbar2: SVector<f64, N>,
}

/// Gains of (7)/(29) and of the adaptive laws (8)/(30)/(40).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SuperTwistingParams<const N: usize> {
    pub k1: SVector<f64, N>,
    pub k2: SVector<f64, N>,
    pub k3: SVector<f64, N>,
    pub k4: SVector<f64, N>,
    /// Initial value of L.
    pub l0: f64,
    /// Floor of law (8): below it L rises at κ.
    pub l_min: f64,
    /// Rate r of laws (8) and (40), 1/s.
    pub r: f64,
    /// Recovery rate κ of law (8) below L_min, 1/s.
    pub kappa: f64,
    /// Dead zone σ on ‖s‖ of law (8) (not given by the paper), rad/s.
    pub sigma: f64,
    pub adaptive_law: AdaptiveLaw,
}

/// Saturation compensation (26): `χ̇ = −a χ + τ̃` (or the M0⁻¹-scaled form).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CompensationParams<const N: usize> {
    /// a (diagonal), 1/s.
    pub a: SVector<f64, N>,
    pub form: ChiForm,
}

/// ANFTSMC (38): `s = e + l1 sig^β1(e) + l2 sig^β2(ė)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnftsmcParams<const N: usize> {
    pub l1: SVector<f64, N>,
    pub l2: SVector<f64, N>,
    pub beta1: f64,
    pub beta2: f64,
    pub h: SVector<f64, N>,
    pub lambda0: f64,
    pub lambda1: f64,
    pub lambda2: f64,
}

/// ANSMC (39): `s = G (ė + ρ e)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnsmcParams<const N: usize> {
    pub rho: SVector<f64, N>,
    pub g: SVector<f64, N>,
    pub varsigma1: SVector<f64, N>,
    pub varsigma2: SVector<f64, N>,
}

/// Computed-torque PD baseline gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CtcParams<const N: usize> {
    /// Kp (diagonal), 1/s².
    pub kp: SVector<f64, N>,
    /// Kd (diagonal), 1/s.
    pub kd: SVector<f64, N>,
}

/// Per-joint torque limits of (25), N·m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorqueLimits<const N: usize> {
    pub tau_min: SVector<f64, N>,
    pub tau_max: SVector<f64, N>,
}

/// Everything a controller needs besides the nominal model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerConfig<const N: usize> {
    pub law: Law,
    pub surface: SurfaceParams<N>,
    pub st: SuperTwistingParams<N>,
    pub comp: CompensationParams<N>,
    pub anftsmc: AnftsmcParams<N>,
    pub ansmc: AnsmcParams<N>,
    pub ctc: CtcParams<N>,
    pub limits: TorqueLimits<N>,
}

/// Default σ (the paper gives none), rad/s.
pub const DEFAULT_SIGMA: f64 = 0.05;
/// Default torque limit magnitude: wide enough never to bind in the paper's scenarios.
pub const DEFAULT_TAU_LIMIT: f64 = 1e6;
/// Default CTC_PD gains (not in the paper): ω_n = 10 rad/s, ζ = 1.
pub const DEFAULT_CTC_KP: f64 = 100.0;
pub const DEFAULT_CTC_KD: f64 = 20.0;

impl<const N: usize> ControllerConfig<N> {
    /// Table 1 of the paper for every joint (plus σ = 0.05, a = 5, wide limits, CTC ω_n = 10).
    pub const fn table1(law: Law) -> Self {
        const fn v<const N: usize>(x: f64) -> SVector<f64, N> {
            SVector::from_array_storage(ArrayStorage([[x; N]; 1]))
        }
        Self {
            law,
            surface: SurfaceParams {
                alpha: 0.5,
                theta: v(0.1),
                hbar1: v(1.0),
                hbar2: v(1.0),
            },
            st: SuperTwistingParams {
                k1: v(1.0),
                k2: v(1.0),
                k3: v(1.0),
                k4: v(1.0),
                l0: 1.0,
                l_min: 0.1,
                r: 10.0,
                kappa: 2.0,
                sigma: DEFAULT_SIGMA,
                adaptive_law: AdaptiveLaw::PaperEq8,
            },
            comp: CompensationParams {
                a: v(5.0),
                form: ChiForm::Printed,
            },
            anftsmc: AnftsmcParams {
                l1: v(0.1),
                l2: v(0.1),
                beta1: 2.0,
                beta2: 1.5,
                h: v(5.0),
                lambda0: 50.0,
                lambda1: 50.0,
                lambda2: 20.0,
            },
            ansmc: AnsmcParams {
                rho: v(5.0),
                g: v(1.0),
                varsigma1: v(20.0),
                varsigma2: v(10.0),
            },
            ctc: CtcParams {
                kp: v(DEFAULT_CTC_KP),
                kd: v(DEFAULT_CTC_KD),
            },
            limits: TorqueLimits {
                tau_min: v(-DEFAULT_TAU_LIMIT),
                tau_max: v(DEFAULT_TAU_LIMIT),
            },
        }
    }

    /// Symmetric limits `±limit` on every joint.
    pub fn with_symmetric_limits(mut self, limit: f64) -> Self {
        self.limits.tau_min = SVector::repeat(-limit);
        self.limits.tau_max = SVector::repeat(limit);
        self
    }

    /// Checks every parameter (of every law, so that switching `law` never exposes an
    /// unchecked value); the error names the parameter and says why.
    pub fn validate(&self) -> Result<(), ControlError> {
        let s = &self.surface;
        if !(s.alpha > 0.0 && s.alpha < 1.0) {
            return Err(err(format!("alpha must lie in (0, 1) (got {})", s.alpha)));
        }
        positive_vec("theta", &s.theta)?;
        finite_vec("hbar1", &s.hbar1)?;
        finite_vec("hbar2", &s.hbar2)?;
        let st = &self.st;
        for (name, k) in [
            ("k1", &st.k1),
            ("k2", &st.k2),
            ("k3", &st.k3),
            ("k4", &st.k4),
        ] {
            finite_vec(name, k)?;
        }
        positive("L0", st.l0)?;
        positive("L_min", st.l_min)?;
        positive("r", st.r)?;
        positive("kappa", st.kappa)?;
        if !(st.sigma >= 0.0 && st.sigma.is_finite()) {
            return Err(err(format!(
                "sigma must be finite and non-negative (got {})",
                st.sigma
            )));
        }
        finite_vec("a", &self.comp.a)?;
        let an = &self.anftsmc;
        finite_vec("anftsmc_l1", &an.l1)?;
        positive_vec("anftsmc_l2", &an.l2)?;
        finite_vec("anftsmc_h", &an.h)?;
        // β1 ≥ 1 keeps |e|^(β1−1) finite at e = 0; 1 < β2 < 2 keeps |ė|^(2−β2) and
        // ‖ė‖^(β2−1) finite at ė = 0 (the non-singular range of the surface).
        if !(an.beta1 >= 1.0 && an.beta1.is_finite()) {
            return Err(err(format!(
                "anftsmc_beta1 must be finite and >= 1 (got {})",
                an.beta1
            )));
        }
        if !(an.beta2 > 1.0 && an.beta2 < 2.0) {
            return Err(err(format!(
                "anftsmc_beta2 must lie in (1, 2) (got {})",
                an.beta2
            )));
        }
        for (name, x) in [
            ("anftsmc_lambda0", an.lambda0),
            ("anftsmc_lambda1", an.lambda1),
            ("anftsmc_lambda2", an.lambda2),
        ] {
            finite(name, x)?;
        }
        let ans = &self.ansmc;
        finite_vec("ansmc_rho", &ans.rho)?;
        finite_vec("ansmc_G", &ans.g)?;
        finite_vec("ansmc_varsigma1", &ans.varsigma1)?;
        finite_vec("ansmc_varsigma2", &ans.varsigma2)?;
        finite_vec("ctc_kp", &self.ctc.kp)?;
        finite_vec("ctc_kd", &self.ctc.kd)?;
        let l = &self.limits;
        for i in 0..N {
            let (lo, hi) = (l.tau_min[i], l.tau_max[i]);
            if lo.is_nan() || hi.is_nan() {
                return Err(err(format!(
                    "tau_min[{}] and tau_max[{}] must not be NaN",
                    i + 1,
                    i + 1
                )));
            }
            if lo > hi {
                return Err(err(format!(
                    "tau_min[{}] = {lo} exceeds tau_max[{}] = {hi}",
                    i + 1,
                    i + 1
                )));
            }
        }
        Ok(())
    }

    /// Whether `other` differs from `self` only in gains that may change during a run
    /// (see [`ControllerConfig::structural_eq`]).
    pub fn structural_eq(&self, other: &Self) -> bool {
        self.law == other.law
            && self.st.adaptive_law == other.st.adaptive_law
            && self.comp.form == other.comp.form
            && self.surface.alpha == other.surface.alpha
            && self.surface.theta == other.surface.theta
            && self.st.l0 == other.st.l0
            && self.st.l_min == other.st.l_min
            && self.st.r == other.st.r
            && self.anftsmc.beta1 == other.anftsmc.beta1
            && self.anftsmc.beta2 == other.anftsmc.beta2
            && self.limits == other.limits
    }
}

fn err(message: String) -> ControlError {
    ControlError(message)
}

fn finite(name: &str, x: f64) -> Result<(), ControlError> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(err(format!("{name} must be finite (got {x})")))
    }
}

fn positive(name: &str, x: f64) -> Result<(), ControlError> {
    if x > 0.0 && x.is_finite() {
        Ok(())
    } else {
        Err(err(format!("{name} must be positive and finite (got {x})")))
    }
}

fn finite_vec<const N: usize>(name: &str, v: &SVector<f64, N>) -> Result<(), ControlError> {
    for (i, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(err(format!("{name}[{}] must be finite (got {x})", i + 1)));
        }
    }
    Ok(())
}

fn positive_vec<const N: usize>(name: &str, v: &SVector<f64, N>) -> Result<(), ControlError> {
    for (i, &x) in v.iter().enumerate() {
        if !(x > 0.0 && x.is_finite()) {
            return Err(err(format!(
                "{name}[{}] must be positive and finite (got {x})",
                i + 1
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rejects(c: ControllerConfig<2>, needle: &str) {
        let e = c.validate().expect_err(needle);
        assert!(e.0.contains(needle), "'{}' should mention '{needle}'", e.0);
    }

    #[test]
    fn table1_is_valid_and_bad_values_are_rejected_with_reasons() {
        let c = ControllerConfig::<2>::table1(Law::Astsmc);
        c.validate().unwrap();
        for alpha in [0.0, 1.0, -0.5, 1.5, f64::NAN] {
            let mut b = c;
            b.surface.alpha = alpha;
            rejects(b, "alpha");
        }
        for bad in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            let mut b = c;
            b.surface.theta[1] = bad;
            rejects(b, "theta[2]");
            let mut b = c;
            b.st.l_min = bad;
            rejects(b, "L_min");
            let mut b = c;
            b.st.l0 = bad;
            rejects(b, "L0");
            let mut b = c;
            b.st.r = bad;
            rejects(b, "r must");
        }
        let mut b = c;
        b.limits.tau_min[0] = 10.0;
        b.limits.tau_max[0] = 5.0;
        rejects(b, "tau_min[1] = 10 exceeds tau_max[1] = 5");
        let mut b = c;
        b.st.k3[0] = f64::NAN;
        rejects(b, "k3[1]");
        let mut b = c;
        b.anftsmc.beta2 = 2.0;
        rejects(b, "anftsmc_beta2");
        let mut b = c;
        b.st.sigma = -1.0;
        rejects(b, "sigma");
        // Equal limits are allowed (a fixed torque).
        let mut b = c;
        b.limits.tau_min[0] = 3.0;
        b.limits.tau_max[0] = 3.0;
        b.validate().unwrap();
    }

    #[test]
    fn structural_eq_ignores_gains_only() {
        let c = ControllerConfig::<2>::table1(Law::Astsmcsc);
        let mut g = c;
        g.st.k1[0] = 3.0;
        g.comp.a[1] = 1.0;
        g.st.sigma = 0.01;
        assert!(c.structural_eq(&g));
        let mut s = c;
        s.comp.form = ChiForm::M0Scaled;
        assert!(!c.structural_eq(&s));
        let mut s = c;
        s.limits.tau_max[0] = 35.0;
        assert!(!c.structural_eq(&s));
    }
}
