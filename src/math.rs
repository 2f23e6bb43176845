//! Scalar helpers shared by the control laws and the models.
//!
//! The paper's `sign` is the mathematical one, with `sign(0) = 0`; Rust's `f64::signum`
//! returns `±1` at `±0`, which would inject a full switching term at the exact equilibrium,
//! so the laws never use it.

/// `sign(x)`: `1` for `x > 0`, `-1` for `x < 0`, `0` for `x = ±0`; NaN stays NaN so that a
/// corrupted signal is never hidden behind a valid-looking switching term.
#[inline]
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        // 0.0, -0.0 -> 0.0; NaN -> NaN.
        x * 0.0
    }
}

/// `sig^a(x) = |x|^a sign(x)`, never `powf` on a negative base.
#[inline]
pub fn sig(x: f64, a: f64) -> f64 {
    x.abs().powf(a) * sign(x)
}

/// `sig^(1/2)(x) = sqrt(|x|) sign(x)` (the super-twisting term), with `sqrt` instead of `powf`.
#[inline]
pub fn sig_half(x: f64) -> f64 {
    x.abs().sqrt() * sign(x)
}

/// `sin(x)/x`, equal to 1 at `x = 0` (the limit), accurate for tiny `x`.
#[inline]
pub fn sinc(x: f64) -> f64 {
    if x == 0.0 { 1.0 } else { x.sin() / x }
}

/// Clamps `x` into `[lo, hi]` (assumes `lo <= hi`); NaN passes through unchanged, unlike
/// a saturation that would turn a corrupted command into a plausible bound.
#[inline]
pub fn saturate(x: f64, lo: f64, hi: f64) -> f64 {
    if x > hi {
        hi
    } else if x < lo {
        lo
    } else {
        x
    }
}

/// Euclidean norm of a slice-like vector, summed in index order (deterministic).
#[inline]
pub fn norm<const N: usize>(v: &nalgebra::SVector<f64, N>) -> f64 {
    let mut acc = 0.0;
    for x in v.iter() {
        acc += x * x;
    }
    acc.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sign_of_zero_is_zero() {
        assert_eq!(sign(0.0), 0.0);
        assert_eq!(sign(-0.0), 0.0);
        assert_eq!(sign(3.5), 1.0);
        assert_eq!(sign(-1e-300), -1.0);
        assert_eq!(sign(f64::MIN_POSITIVE / 4.0), 1.0);
        assert_eq!(sign(f64::INFINITY), 1.0);
        assert_eq!(sign(f64::NEG_INFINITY), -1.0);
        assert!(sign(f64::NAN).is_nan());
        // The reason this function exists.
        assert_eq!(0.0f64.signum(), 1.0);
    }

    #[test]
    fn sig_is_odd_and_matches_the_power_on_positive_arguments() {
        for &a in &[0.1, 0.5, 1.0, 1.5, 2.0] {
            for &x in &[1e-8, 0.3, 1.0, 2.7, 1e3] {
                let p = sig(x, a);
                assert!((p - f64::powf(x, a)).abs() <= 1e-15 * p.abs().max(1.0));
                assert_eq!(sig(-x, a), -p);
            }
            assert_eq!(sig(0.0, a), 0.0);
            assert_eq!(sig(-0.0, a), 0.0);
            // powf on a negative base would be NaN here.
            assert!(sig(-2.0, a).is_finite());
        }
        assert_eq!(sig_half(-4.0), -2.0);
        assert_eq!(sig_half(9.0), 3.0);
        assert_eq!(sig_half(0.0), 0.0);
        assert!((sig_half(-0.37) - sig(-0.37, 0.5)).abs() < 1e-16);
    }

    #[test]
    fn sinc_and_saturate() {
        assert_eq!(sinc(0.0), 1.0);
        assert_eq!(sinc(1e-200), 1.0);
        assert!((sinc(1.0) - 1.0f64.sin()).abs() < 1e-16);
        assert!((sinc(std::f64::consts::PI)).abs() < 1e-15);
        assert_eq!(saturate(5.0, -1.0, 2.0), 2.0);
        assert_eq!(saturate(-5.0, -1.0, 2.0), -1.0);
        assert_eq!(saturate(0.5, -1.0, 2.0), 0.5);
        assert!(saturate(f64::NAN, -1.0, 2.0).is_nan());
        let v = nalgebra::SVector::<f64, 2>::new(3.0, -4.0);
        assert_eq!(norm(&v), 5.0);
    }
}
