//! Adaptive laws for the coefficient L of ASTSMC/ASTSMCSC.

use super::config::{AdaptiveLaw, SuperTwistingParams};
use crate::math::sign;

/// `L̇` at the current `L` and `‖s‖` (‖s̄‖ under compensation, law (30)).
///
/// - (8)/(30): `r sign(‖s‖ − σ)` while `L ≥ L_min`, `κ` below (so `L̇ = 0` exactly at
///   `‖s‖ = σ`, because `sign(0) = 0`);
/// - (40): `r` while `‖s‖ > 0`, else 0.
#[inline]
pub fn l_dot<const N: usize>(p: &SuperTwistingParams<N>, l: f64, norm_s: f64) -> f64 {
    match p.adaptive_law {
        AdaptiveLaw::PaperEq8 => {
            if l >= p.l_min {
                p.r * sign(norm_s - p.sigma)
            } else {
                p.kappa
            }
        }
        AdaptiveLaw::Ref29Eq40 => {
            if norm_s > 0.0 {
                p.r
            } else {
                0.0
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::config::{ControllerConfig, Law};

    fn params(law: AdaptiveLaw) -> SuperTwistingParams<2> {
        let mut p = ControllerConfig::<2>::table1(Law::Astsmc).st;
        p.adaptive_law = law;
        p
    }

    /// Integrates L by forward Euler against a prescribed ‖s‖(t).
    fn run(p: &SuperTwistingParams<2>, norm_s: impl Fn(f64) -> f64, t_end: f64) -> Vec<f64> {
        let h = 1e-3;
        let mut l = p.l0;
        let mut out = vec![l];
        let n = (t_end / h).round() as usize;
        for k in 0..n {
            l += h * l_dot(p, l, norm_s(k as f64 * h));
            out.push(l);
        }
        out
    }

    #[test]
    fn eq8_rises_outside_the_dead_zone_and_falls_inside() {
        let p = params(AdaptiveLaw::PaperEq8);
        assert_eq!(l_dot(&p, 1.0, 0.2), p.r);
        assert_eq!(l_dot(&p, 1.0, 0.01), -p.r);
        assert_eq!(l_dot(&p, 1.0, p.sigma), 0.0);
        // ‖s‖ = 0.5 > σ for 1 s: L rises by r·1 s; then ‖s‖ = 0.01 < σ: L falls.
        let l = run(&p, |t| if t < 1.0 { 0.5 } else { 0.01 }, 1.5);
        assert!(l.windows(2).take(1000).all(|w| w[1] > w[0]));
        assert!((l[1000] - (p.l0 + p.r * 1.0)).abs() < 1e-9);
        assert!(l.windows(2).skip(1000).take(300).all(|w| w[1] < w[0]));
    }

    #[test]
    fn eq8_recovers_below_l_min_and_stays_near_it_in_the_dead_zone() {
        let p = params(AdaptiveLaw::PaperEq8);
        assert_eq!(l_dot(&p, 0.5 * p.l_min, 0.0), p.kappa);
        assert_eq!(l_dot(&p, 0.5 * p.l_min, 10.0), p.kappa);
        // Inside the dead zone for long: L falls to L_min, then chatters just around it,
        // never further below than one Euler step of r.
        let l = run(&p, |_| 0.0, 3.0);
        let tail = &l[1000..];
        let lo = tail.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = tail.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        assert!(lo >= p.l_min - p.r * 1e-3 - 1e-12, "lo = {lo}");
        assert!(lo < p.l_min, "L must dip below L_min to trigger recovery");
        assert!(hi <= p.l_min + p.r * 1e-3 + 1e-12, "hi = {hi}");
        // Every step below L_min is followed by a rise.
        for w in l.windows(2) {
            if w[0] < p.l_min {
                assert!(w[1] > w[0]);
            }
        }
    }

    #[test]
    fn eq40_never_falls() {
        let p = params(AdaptiveLaw::Ref29Eq40);
        let l = run(&p, |t| (3.0 * t).sin().abs() * 0.1, 5.0);
        assert!(l.windows(2).all(|w| w[1] >= w[0]));
        assert!(*l.last().unwrap() > p.l0 + 0.9 * p.r * 5.0);
        assert_eq!(l_dot(&p, 7.0, 0.0), 0.0);
        assert_eq!(l_dot(&p, 7.0, 1e-300), p.r);
    }
}
