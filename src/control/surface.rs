//! The sliding surface (2)-(3) and the derivative ℘̇ of (6).
//!
//! Per joint, with `p = |e|^(1−α)` and `x = (π/2) p/θ`:
//! - `p ≥ θ`: `℘ = ħ2 sig^α(e)`, `℘̇ = α ħ2 |e|^(α−1) ė`;
//! - `0 < p < θ`: `℘ = ħ2 sin(x) sig^α(e)`,
//!   `℘̇ = α ħ2 sin(x) |e|^(α−1) ė + cos(x) ħ2 π (1−α)/(2θ) ė`;
//! - `e = 0`: `℘ = 0`, `℘̇ = ħ2 π/(2θ) ė`.
//!
//! Implementation notes (same values, safer arithmetic): `|e|^α = |e|/p` and
//! `|e|^(α−1) = 1/p`, so one `powf` per joint; in the middle case
//! `sin(x) |e|^(α−1) = sinc(x) π/(2θ)`, which stays finite however small `|e|` is, where the
//! printed product `sin(x) · |e|^(α−1)` overflows to `inf · 0`-like forms for subnormal `e`.

use std::f64::consts::FRAC_PI_2;

use nalgebra::SVector;

use super::config::SurfaceParams;
use crate::math::{sign, sinc};

/// Which case of (3)/(6) a tracking error falls in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Branch {
    /// `|e|^(1−α) ≥ θ`: μ = 1.
    Outer,
    /// `0 < |e|^(1−α) < θ`: μ = sin((π/2)|e|^(1−α)/θ).
    Inner,
    /// `e = 0`.
    Zero,
}

/// The branch of (3) that `e` falls in.
pub fn branch(e: f64, alpha: f64, theta: f64) -> Branch {
    if e == 0.0 {
        Branch::Zero
    } else if e.abs().powf(1.0 - alpha) >= theta {
        Branch::Outer
    } else {
        Branch::Inner
    }
}

/// `(℘(e), ℘̇(e, ė))` for one joint.
#[inline]
pub fn wp_and_rate(e: f64, de: f64, alpha: f64, theta: f64, hbar2: f64) -> (f64, f64) {
    let ae = e.abs();
    if ae == 0.0 {
        return (0.0, hbar2 * (FRAC_PI_2 / theta) * de);
    }
    let p = ae.powf(1.0 - alpha);
    let sig_a = (ae / p) * sign(e);
    if p >= theta {
        (hbar2 * sig_a, alpha * hbar2 * de / p)
    } else {
        let x = FRAC_PI_2 * p / theta;
        let (sn, cs) = x.sin_cos();
        let k = FRAC_PI_2 / theta;
        let rate = hbar2 * de * (alpha * sinc(x) * k + cs * k * (1.0 - alpha));
        (hbar2 * sn * sig_a, rate)
    }
}

/// `μ(e)` of (3) (for documentation and tests; the laws use [`wp_and_rate`]).
pub fn mu(e: f64, alpha: f64, theta: f64) -> f64 {
    let p = e.abs().powf(1.0 - alpha);
    if p >= theta {
        1.0
    } else {
        (FRAC_PI_2 * p / theta).sin()
    }
}

/// The surface `s = ė + ħ1 e + ℘(e)` and `℘̇`, for all joints.
#[inline]
pub fn surface<const N: usize>(
    p: &SurfaceParams<N>,
    e: &SVector<f64, N>,
    de: &SVector<f64, N>,
) -> (SVector<f64, N>, SVector<f64, N>) {
    let mut s = SVector::<f64, N>::zeros();
    let mut wp_dot = SVector::<f64, N>::zeros();
    for i in 0..N {
        let (wp, rate) = wp_and_rate(e[i], de[i], p.alpha, p.theta[i], p.hbar2[i]);
        s[i] = de[i] + p.hbar1[i] * e[i] + wp;
        wp_dot[i] = rate;
    }
    (s, wp_dot)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::sig;

    const ALPHAS: [f64; 4] = [0.5, 1.0 / 3.0, 0.2, 0.8];
    const THETAS: [f64; 3] = [0.1, 0.5, 1.5];

    fn wp(e: f64, alpha: f64, theta: f64, hbar2: f64) -> f64 {
        wp_and_rate(e, 0.0, alpha, theta, hbar2).0
    }

    /// |e| at which |e|^(1−α) = θ.
    fn switch_point(alpha: f64, theta: f64) -> f64 {
        theta.powf(1.0 / (1.0 - alpha))
    }

    /// Central difference of ℘ in e: ℘̇ must equal d℘/de · ė.
    fn check_rate_at(e: f64, alpha: f64, theta: f64, hbar2: f64, h: f64, tol: f64) {
        let fd = (wp(e + h, alpha, theta, hbar2) - wp(e - h, alpha, theta, hbar2)) / (2.0 * h);
        for de in [1.0, -0.37, 2.5] {
            let (_, rate) = wp_and_rate(e, de, alpha, theta, hbar2);
            let want = fd * de;
            assert!(
                (rate - want).abs() <= tol * want.abs().max(1e-12),
                "℘̇ at e={e:e}, α={alpha}, θ={theta}: {rate} vs FD {want}"
            );
        }
    }

    #[test]
    fn the_printed_formulas_hold_on_each_branch() {
        for alpha in ALPHAS {
            for theta in THETAS {
                let es = switch_point(alpha, theta);
                for &e in &[3.0 * es, 0.4 * es, -0.4 * es, -3.0 * es] {
                    let hbar2 = 1.3;
                    let p = e.abs().powf(1.0 - alpha);
                    let (w, rate) = wp_and_rate(e, 0.7, alpha, theta, hbar2);
                    // (2)-(3) as printed, with sig^α and μ.
                    let w_printed = hbar2 * mu(e, alpha, theta) * sig(e, alpha);
                    assert!((w - w_printed).abs() <= 1e-14 * w.abs().max(1e-300));
                    // (6) as printed.
                    let x = FRAC_PI_2 * p / theta;
                    let printed = if p >= theta {
                        alpha * hbar2 * e.abs().powf(alpha - 1.0) * 0.7
                    } else {
                        alpha * hbar2 * x.sin() * e.abs().powf(alpha - 1.0) * 0.7
                            + x.cos() * hbar2 * std::f64::consts::PI * (1.0 - alpha) / (2.0 * theta)
                                * 0.7
                    };
                    assert!(
                        (rate - printed).abs() <= 1e-13 * printed.abs(),
                        "e={e}: {rate} vs {printed}"
                    );
                }
            }
        }
    }

    #[test]
    fn rate_matches_central_differences_inside_each_branch() {
        for alpha in ALPHAS {
            for theta in THETAS {
                let es = switch_point(alpha, theta);
                for &e in &[
                    5.0 * es,
                    1.7 * es,
                    0.6 * es,
                    0.1 * es,
                    -0.1 * es,
                    -0.6 * es,
                    -5.0 * es,
                ] {
                    let b = branch(e, alpha, theta);
                    assert_ne!(b, Branch::Zero);
                    let h = 1e-6 * e.abs();
                    check_rate_at(e, alpha, theta, 0.8, h, 1e-7);
                }
            }
        }
    }

    #[test]
    fn rate_matches_central_differences_at_both_switching_points() {
        for alpha in ALPHAS {
            for theta in THETAS {
                let es = switch_point(alpha, theta);
                for &e in &[es, -es] {
                    // The FD straddles the switch: one side is Outer, the other Inner.
                    let h = 1e-7 * es;
                    assert_eq!(branch(e * (1.0 + 1e-6), alpha, theta), Branch::Outer);
                    assert_eq!(branch(e * (1.0 - 1e-6), alpha, theta), Branch::Inner);
                    check_rate_at(e, alpha, theta, 1.0, h, 1e-6);
                    // ℘̇ is continuous across the switch (the two formulas agree there).
                    let (_, lo) = wp_and_rate(e * (1.0 - 1e-9), 1.0, alpha, theta, 1.0);
                    let (_, hi) = wp_and_rate(e * (1.0 + 1e-9), 1.0, alpha, theta, 1.0);
                    assert!((lo - hi).abs() <= 1e-7 * hi.abs(), "{lo} vs {hi}");
                }
            }
        }
    }

    #[test]
    fn non_singular_and_continuous_at_zero() {
        for alpha in ALPHAS {
            for theta in THETAS {
                let (w, rate) = wp_and_rate(0.0, 2.0, alpha, theta, 1.5);
                assert_eq!(w, 0.0);
                let want = 1.5 * std::f64::consts::PI / (2.0 * theta) * 2.0;
                assert_eq!(rate, want);
                // Central difference across e = 0 (℘ is odd and C¹ there).
                // h small enough that sin(x)/x = 1 − x²/6 is within the tolerance.
                let h = 1e-100;
                check_rate_at(0.0, alpha, theta, 1.5, h, 1e-6);
                // The middle case tends to the third as e → 0, even for subnormal e.
                for e in [1e-30, -1e-300, 5e-324, -5e-324] {
                    let (w, r) = wp_and_rate(e, 2.0, alpha, theta, 1.5);
                    assert!(w.is_finite() && r.is_finite());
                    assert!((r - want).abs() <= 1e-9 * want, "e={e:e}: {r} vs {want}");
                }
                assert_eq!(sign(wp(1e-20, alpha, theta, 1.0)), 1.0);
                assert_eq!(sign(wp(-1e-20, alpha, theta, 1.0)), -1.0);
            }
        }
    }

    #[test]
    fn rate_is_the_time_derivative_along_a_trajectory() {
        // e(t) = 0.3 sin(2t) crosses zero and both switching points; ℘̇ along it must match
        // the central difference of ℘(e(t)) in t.
        let (alpha, theta) = (0.5, 0.1);
        let e = |t: f64| 0.3 * (2.0 * t).sin();
        let de = |t: f64| 0.6 * (2.0 * t).cos();
        let h = 1e-7;
        for k in 1..200 {
            let t = k as f64 * 0.0157;
            let fd =
                (wp(e(t + h), alpha, theta, 1.0) - wp(e(t - h), alpha, theta, 1.0)) / (2.0 * h);
            let (_, rate) = wp_and_rate(e(t), de(t), alpha, theta, 1.0);
            assert!(
                (rate - fd).abs() < 1e-5 * fd.abs().max(1.0),
                "t={t}: {rate} vs {fd}"
            );
        }
    }

    #[test]
    fn vector_surface() {
        let p = SurfaceParams::<2> {
            alpha: 0.5,
            theta: SVector::from([0.1, 0.2]),
            hbar1: SVector::from([2.0, 3.0]),
            hbar2: SVector::from([1.0, 0.5]),
        };
        let e = SVector::from([0.25, -0.0001]);
        let de = SVector::from([0.1, -0.2]);
        let (s, wd) = surface(&p, &e, &de);
        for i in 0..2 {
            let (w, r) = wp_and_rate(e[i], de[i], 0.5, p.theta[i], p.hbar2[i]);
            assert_eq!(s[i], de[i] + p.hbar1[i] * e[i] + w);
            assert_eq!(wd[i], r);
        }
        assert_eq!(branch(e[0], 0.5, 0.1), Branch::Outer);
        assert_eq!(branch(e[1], 0.5, 0.2), Branch::Inner);
    }
}
