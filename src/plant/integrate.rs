//! Explicit Runge–Kutta integrators over fixed-size state vectors (no heap allocation).
//!
//! Both take the right-hand side `f(t, x)` as a closure that may fail (e.g. a mass matrix
//! that lost positive definiteness); the failure is passed through with its time.

use nalgebra::SVector;

/// Why an integration failed, and when.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Failure<E> {
    pub time: f64,
    pub kind: FailureKind<E>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FailureKind<E> {
    /// The right-hand side failed.
    Rhs(E),
    /// A stage or the new state holds NaN or ±∞.
    NonFinite,
    /// The adaptive step fell below the smallest step representable at this time.
    StepUnderflow { h: f64 },
    /// The adaptive integrator needed more than [`MAX_STEPS_PER_CALL`] steps.
    TooManySteps,
}

/// Work done by one integration call.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Work {
    pub rhs_evals: u64,
    pub accepted: u64,
    pub rejected: u64,
}

fn finite<const D: usize>(x: &SVector<f64, D>) -> bool {
    x.iter().all(|v| v.is_finite())
}

/// Number of equal RK4 sub-steps for a communication step `h` with steps at most `max_step`:
/// `ceil(h / max_step)`, except that a ratio within 1e-9 above an integer counts as that
/// integer (so that 1e-3 / 1e-4, which rounds to slightly more than 10, gives 10 sub-steps).
pub fn rk4_substeps(h: f64, max_step: f64) -> u64 {
    let r = h / max_step;
    ((r * (1.0 - 1e-9)).ceil() as u64).max(1)
}

/// Integrates from `t` to `t + h` with `n` equal classical RK4 steps.
pub fn rk4<const D: usize, E, F>(
    f: &mut F,
    t: f64,
    x: &SVector<f64, D>,
    h: f64,
    n: u64,
    work: &mut Work,
) -> Result<SVector<f64, D>, Failure<E>>
where
    F: FnMut(f64, &SVector<f64, D>) -> Result<SVector<f64, D>, E>,
{
    let dt = h / n as f64;
    let mut y = *x;
    let mut eval = |tt: f64, yy: &SVector<f64, D>, work: &mut Work| {
        work.rhs_evals += 1;
        let k = f(tt, yy).map_err(|e| Failure {
            time: tt,
            kind: FailureKind::Rhs(e),
        })?;
        if finite(&k) {
            Ok(k)
        } else {
            Err(Failure {
                time: tt,
                kind: FailureKind::NonFinite,
            })
        }
    };
    for i in 0..n {
        // Stage times from the start, not accumulated, so sub-step i starts at t + i dt.
        let ti = t + i as f64 * dt;
        let k1 = eval(ti, &y, work)?;
        let k2 = eval(ti + 0.5 * dt, &(y + (0.5 * dt) * k1), work)?;
        let k3 = eval(ti + 0.5 * dt, &(y + (0.5 * dt) * k2), work)?;
        let k4 = eval(ti + dt, &(y + dt * k3), work)?;
        y += (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        if !finite(&y) {
            return Err(Failure {
                time: ti + dt,
                kind: FailureKind::NonFinite,
            });
        }
        work.accepted += 1;
    }
    Ok(y)
}

/// Settings of the adaptive Dormand–Prince 5(4) integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dopri54Settings {
    pub rtol: f64,
    pub atol: f64,
    pub max_step: f64,
}

/// Upper bound on adaptive steps within one call, so a stiff or broken model fails the step
/// instead of hanging the simulation.
pub const MAX_STEPS_PER_CALL: u64 = 1_000_000;

// Dormand–Prince 5(4) tableau (Dormand & Prince 1980; Hairer, Nørsett & Wanner, Table 5.2).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
// 5th-order weights (also the last row of A: the method is FSAL).
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Error weights: 5th-order minus 4th-order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// Integrates from `t` to `t + h` with adaptive Dormand–Prince 5(4) steps (local
/// extrapolation: the 5th-order solution is propagated). `h_mem` is the step proposed for
/// the next step, carried across calls (0 means "none yet": start from `max_step`, which the
/// controller shrinks if needed). The last step is shortened to land exactly on `t + h`.
pub fn dopri54<const D: usize, E, F>(
    f: &mut F,
    t: f64,
    x: &SVector<f64, D>,
    h: f64,
    s: &Dopri54Settings,
    h_mem: &mut f64,
    work: &mut Work,
) -> Result<SVector<f64, D>, Failure<E>>
where
    F: FnMut(f64, &SVector<f64, D>) -> Result<SVector<f64, D>, E>,
{
    let t_end = t + h;
    let mut eval = |tt: f64, yy: &SVector<f64, D>, work: &mut Work| {
        work.rhs_evals += 1;
        let k = f(tt, yy).map_err(|e| Failure {
            time: tt,
            kind: FailureKind::Rhs(e),
        })?;
        if finite(&k) {
            Ok(k)
        } else {
            Err(Failure {
                time: tt,
                kind: FailureKind::NonFinite,
            })
        }
    };
    let mut tc = t;
    let mut y = *x;
    let mut hp = if *h_mem > 0.0 {
        h_mem.min(s.max_step)
    } else {
        s.max_step
    };
    let mut k1 = eval(tc, &y, work)?;
    let mut steps = 0u64;
    let mut last_rejected = false;
    loop {
        let remaining = t_end - tc;
        // Land exactly on t_end. A remainder up to 1 % longer than the proposed step is taken
        // whole (as Hairer's DOPRI5 does) rather than leaving a sliver, which rounding could
        // make shorter than the time resolution; it may never exceed max_step (to rounding).
        let truncated = remaining <= 1.01 * hp && remaining <= s.max_step * (1.0 + 1e-9);
        let hs = if truncated { remaining } else { hp };
        if hs.is_nan() || hs <= 16.0 * f64::EPSILON * tc.abs().max(1.0) {
            return Err(Failure {
                time: tc,
                kind: FailureKind::StepUnderflow { h: hs },
            });
        }
        steps += 1;
        if steps > MAX_STEPS_PER_CALL {
            return Err(Failure {
                time: tc,
                kind: FailureKind::TooManySteps,
            });
        }
        let k2 = eval(tc + C2 * hs, &(y + hs * (A21 * k1)), work)?;
        let k3 = eval(tc + C3 * hs, &(y + hs * (A31 * k1 + A32 * k2)), work)?;
        let k4 = eval(
            tc + C4 * hs,
            &(y + hs * (A41 * k1 + A42 * k2 + A43 * k3)),
            work,
        )?;
        let k5 = eval(
            tc + C5 * hs,
            &(y + hs * (A51 * k1 + A52 * k2 + A53 * k3 + A54 * k4)),
            work,
        )?;
        let t_new = if truncated { t_end } else { tc + hs };
        let k6 = eval(
            t_new,
            &(y + hs * (A61 * k1 + A62 * k2 + A63 * k3 + A64 * k4 + A65 * k5)),
            work,
        )?;
        let y_new = y + hs * (B1 * k1 + B3 * k3 + B4 * k4 + B5 * k5 + B6 * k6);
        if !finite(&y_new) {
            return Err(Failure {
                time: t_new,
                kind: FailureKind::NonFinite,
            });
        }
        let k7 = eval(t_new, &y_new, work)?;
        let e = hs * (E1 * k1 + E3 * k3 + E4 * k4 + E5 * k5 + E6 * k6 + E7 * k7);
        // RMS of the error scaled by the mixed tolerance (Hairer's norm).
        let mut sum = 0.0;
        for i in 0..D {
            let sc = s.atol + s.rtol * y[i].abs().max(y_new[i].abs());
            sum += (e[i] / sc).powi(2);
        }
        let err = (sum / D as f64).sqrt();
        // Step-size factor: safety 0.9, bounded to [0.2, 5], and no growth right after a
        // rejection (Hairer's facmax = 1 there).
        let fac_max = if last_rejected { 1.0 } else { 5.0 };
        let fac = if err == 0.0 {
            fac_max
        } else {
            (0.9 * err.powf(-0.2)).clamp(0.2, fac_max)
        };
        if err <= 1.0 {
            work.accepted += 1;
            let h_next = (hs * fac).min(s.max_step);
            tc = t_new;
            y = y_new;
            k1 = k7;
            last_rejected = false;
            if truncated {
                // A step cut short to land on t_end says little about the step the
                // solution allows: keep the larger of the two proposals for the next call.
                *h_mem = h_next.max(hp.min(s.max_step));
                return Ok(y);
            }
            hp = h_next;
        } else {
            work.rejected += 1;
            hp = hs * fac;
            last_rejected = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    // Harmonic oscillator x'' = -x, exact solution (cos t, -sin t).
    fn osc(_t: f64, x: &Vector2<f64>) -> Result<Vector2<f64>, ()> {
        Ok(Vector2::new(x[1], -x[0]))
    }

    #[test]
    fn substep_count() {
        assert_eq!(rk4_substeps(1e-3, 1e-4), 10);
        assert_eq!(rk4_substeps(1e-3, 3e-4), 4);
        assert_eq!(rk4_substeps(1e-5, 1e-4), 1);
        assert_eq!(rk4_substeps(0.1, 0.01), 10);
        assert_eq!(rk4_substeps(0.10001, 0.01), 11);
    }

    #[test]
    fn rk4_is_fourth_order() {
        let x0 = Vector2::new(1.0, 0.0);
        let err = |n: u64| {
            let mut w = Work::default();
            let y = rk4(&mut osc, 0.0, &x0, 1.0, n, &mut w).unwrap();
            assert_eq!(w.rhs_evals, 4 * n);
            (y[0] - 1f64.cos()).abs().max((y[1] + 1f64.sin()).abs())
        };
        let ratio = err(10) / err(20);
        assert!((ratio - 16.0).abs() < 1.0, "error ratio {ratio}");
    }

    #[test]
    fn dopri_meets_tolerance_and_adapts() {
        let x0 = Vector2::new(1.0, 0.0);
        let mut errs = vec![];
        for tol in [1e-6, 1e-9, 1e-12] {
            let s = Dopri54Settings {
                rtol: tol,
                atol: tol,
                max_step: 1.0,
            };
            let mut h_mem = 0.0;
            let mut w = Work::default();
            let mut y = x0;
            // Ten calls of 1 s each, as a simulation of ten communication steps would.
            for i in 0..10 {
                y = dopri54(&mut osc, i as f64, &y, 1.0, &s, &mut h_mem, &mut w).unwrap();
            }
            let e = (y[0] - 10f64.cos()).abs().max((y[1] + 10f64.sin()).abs());
            errs.push((e, w));
            // Global error over 10 s is within a small multiple of the tolerance.
            assert!(e < 100.0 * tol, "tol {tol}: error {e}");
        }
        // Tighter tolerance costs more steps and gives smaller errors.
        assert!(errs[0].1.accepted < errs[1].1.accepted && errs[1].1.accepted < errs[2].1.accepted);
        assert!(errs[0].0 > errs[1].0 && errs[1].0 > errs[2].0);
    }

    #[test]
    fn dopri_respects_max_step() {
        let s = Dopri54Settings {
            rtol: 1e-3,
            atol: 1e-3,
            max_step: 0.01,
        };
        let mut h_mem = 0.0;
        let mut w = Work::default();
        dopri54(
            &mut osc,
            0.0,
            &Vector2::new(1.0, 0.0),
            1.0,
            &s,
            &mut h_mem,
            &mut w,
        )
        .unwrap();
        assert!(w.accepted >= 100, "{w:?}");
        assert!(h_mem <= 0.01);
    }

    #[test]
    fn failures_carry_time_and_kind() {
        let mut blow = |t: f64, x: &Vector2<f64>| -> Result<Vector2<f64>, ()> {
            if t > 0.5 {
                Ok(Vector2::new(f64::NAN, x[0]))
            } else {
                Ok(*x)
            }
        };
        let mut w = Work::default();
        let e = rk4(&mut blow, 0.0, &Vector2::new(1.0, 0.0), 1.0, 10, &mut w).unwrap_err();
        assert_eq!(e.kind, FailureKind::NonFinite);
        assert!(e.time > 0.5 && e.time <= 0.6, "{e:?}");
        let mut fail = |t: f64, _: &Vector2<f64>| -> Result<Vector2<f64>, &'static str> {
            if t > 0.25 {
                Err("boom")
            } else {
                Ok(Vector2::zeros())
            }
        };
        let s = Dopri54Settings {
            rtol: 1e-6,
            atol: 1e-6,
            max_step: 0.1,
        };
        let mut h_mem = 0.0;
        let e = dopri54(
            &mut fail,
            0.0,
            &Vector2::zeros(),
            1.0,
            &s,
            &mut h_mem,
            &mut w,
        )
        .unwrap_err();
        assert_eq!(e.kind, FailureKind::Rhs("boom"));
        assert!(e.time > 0.25 && e.time <= 0.4, "{e:?}");
    }
}
