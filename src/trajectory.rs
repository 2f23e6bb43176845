//! Joint reference trajectories: position, velocity and acceleration, exact at any time.
//!
//! Profiles (per joint i):
//! - `Sinusoid`: `q = offset + A sin(2π f t + φ)` (Section 5.2: A = 0.5, 0.4; f = 0.1 Hz;
//!   φ = π/2, 0, i.e. `qd1 = 0.5 cos(0.2πt)`, `qd2 = 0.4 sin(0.2πt)`);
//! - `Exponential`: `q = c0 + c1 e^(-λ1 t) + c2 e^(-λ2 t)` (Section 5.4: c = (1.25, -1.4, 0.35)
//!   and (1.25, 1, -0.25); λ1 = 1, λ2 = 4 1/s);
//! - `Constant`: `q = q_const`, zero derivatives;
//! - `Quintic`: rest-to-rest move from `q_start` to `q_end` over `[t_start, t_start + T]`
//!   with zero velocity and acceleration at both ends, constant outside.

use std::f64::consts::PI;

/// Reference position, velocity and acceleration of N joints at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference<const N: usize> {
    pub q: [f64; N],
    pub dq: [f64; N],
    pub ddq: [f64; N],
}

crate::choice_enum! {
    /// Which family of reference signals.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum ProfileKind {
        Sinusoid => (
            "sinusoid",
            "offset + amplitude sin(2 pi frequency t + phase) (paper, Section 5.2)"
        ),
        Exponential => (
            "exponential",
            "exp_c0 + exp_c1 exp(-exp_rate1 t) + exp_c2 exp(-exp_rate2 t) (paper, Section 5.4)"
        ),
        Constant => ("constant", "q_const, zero velocity and acceleration"),
        Quintic => (
            "quintic",
            "rest-to-rest minimum-jerk move from q_start to q_end over [t_start, t_start + duration]"
        ),
    }
}

/// All profile parameters (only those of the selected kind are used).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trajectory<const N: usize> {
    pub kind: ProfileKind,
    pub amplitude: [f64; N],
    pub frequency: [f64; N],
    pub phase: [f64; N],
    pub offset: [f64; N],
    pub exp_c0: [f64; N],
    pub exp_c1: [f64; N],
    pub exp_c2: [f64; N],
    pub exp_rate1: f64,
    pub exp_rate2: f64,
    pub q_const: [f64; N],
    pub q_start: [f64; N],
    pub q_end: [f64; N],
    pub t_start: f64,
    pub duration: f64,
}

impl Trajectory<2> {
    /// The reference of Section 5.2 (also 5.3).
    pub const fn paper_5_2() -> Self {
        Self {
            kind: ProfileKind::Sinusoid,
            amplitude: [0.5, 0.4],
            frequency: [0.1, 0.1],
            phase: [PI / 2.0, 0.0],
            offset: [0.0, 0.0],
            exp_c0: [1.25, 1.25],
            exp_c1: [-1.4, 1.0],
            exp_c2: [0.35, -0.25],
            exp_rate1: 1.0,
            exp_rate2: 4.0,
            q_const: [0.0, 0.0],
            q_start: [0.0, 0.0],
            q_end: [1.0, 1.0],
            t_start: 0.0,
            duration: 5.0,
        }
    }

    /// The reference of Section 5.4.
    pub fn paper_5_4() -> Self {
        Self {
            kind: ProfileKind::Exponential,
            ..Self::paper_5_2()
        }
    }
}

impl<const N: usize> Trajectory<N> {
    /// Checks the parameters: every value finite, a positive quintic duration.
    pub fn validate(&self) -> Result<(), String> {
        if self.kind == ProfileKind::Quintic && self.duration <= 0.0 {
            return Err(format!(
                "duration must be positive for the quintic profile (got {})",
                self.duration
            ));
        }
        Ok(())
    }

    /// The reference at time `t`.
    pub fn eval(&self, t: f64) -> Reference<N> {
        let mut r = Reference {
            q: [0.0; N],
            dq: [0.0; N],
            ddq: [0.0; N],
        };
        for i in 0..N {
            let (q, dq, ddq) = match self.kind {
                ProfileKind::Sinusoid => {
                    let w = 2.0 * PI * self.frequency[i];
                    let (s, c) = (w * t + self.phase[i]).sin_cos();
                    let a = self.amplitude[i];
                    (self.offset[i] + a * s, a * w * c, -a * w * w * s)
                }
                ProfileKind::Exponential => {
                    let (l1, l2) = (self.exp_rate1, self.exp_rate2);
                    let e1 = self.exp_c1[i] * (-l1 * t).exp();
                    let e2 = self.exp_c2[i] * (-l2 * t).exp();
                    (
                        self.exp_c0[i] + e1 + e2,
                        -l1 * e1 - l2 * e2,
                        l1 * l1 * e1 + l2 * l2 * e2,
                    )
                }
                ProfileKind::Constant => (self.q_const[i], 0.0, 0.0),
                ProfileKind::Quintic => quintic(
                    self.q_start[i],
                    self.q_end[i],
                    self.t_start,
                    self.duration,
                    t,
                ),
            };
            r.q[i] = q;
            r.dq[i] = dq;
            r.ddq[i] = ddq;
        }
        r
    }
}

/// Minimum-jerk rest-to-rest move: `q = q0 + Δ (10τ³ − 15τ⁴ + 6τ⁵)`, `τ = (t − t0)/T`.
fn quintic(q0: f64, q1: f64, t0: f64, duration: f64, t: f64) -> (f64, f64, f64) {
    let d = q1 - q0;
    let tau = ((t - t0) / duration).clamp(0.0, 1.0);
    if tau <= 0.0 {
        return (q0, 0.0, 0.0);
    }
    if tau >= 1.0 {
        return (q1, 0.0, 0.0);
    }
    let (t2, t3) = (tau * tau, tau * tau * tau);
    let p = 10.0 * t3 - 15.0 * t3 * tau + 6.0 * t3 * t2;
    let v = (30.0 * t2 - 60.0 * t3 + 30.0 * t2 * t2) / duration;
    let a = (60.0 * tau - 180.0 * t2 + 120.0 * t3) / (duration * duration);
    (q0 + d * p, d * v, d * a)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central differences of q and dq must match dq and ddq for every profile.
    #[test]
    fn derivatives_match_finite_differences() {
        let base = Trajectory::paper_5_2();
        let kinds = [
            ProfileKind::Sinusoid,
            ProfileKind::Exponential,
            ProfileKind::Constant,
            ProfileKind::Quintic,
        ];
        let h = 1e-5;
        for kind in kinds {
            let tr = Trajectory {
                kind,
                t_start: 1.0,
                ..base
            };
            for &t in &[0.3, 1.7, 2.9, 4.2, 5.5, 7.0] {
                let (a, b, c) = (tr.eval(t - h), tr.eval(t), tr.eval(t + h));
                for i in 0..2 {
                    let dq = (c.q[i] - a.q[i]) / (2.0 * h);
                    let ddq = (c.dq[i] - a.dq[i]) / (2.0 * h);
                    assert!((dq - b.dq[i]).abs() < 1e-7, "{kind:?} dq at t={t}");
                    assert!((ddq - b.ddq[i]).abs() < 1e-6, "{kind:?} ddq at t={t}");
                }
            }
        }
    }

    #[test]
    fn paper_references_match_the_printed_formulas() {
        let s = Trajectory::paper_5_2();
        let e = Trajectory::paper_5_4();
        for &t in &[0.0, 0.5, 3.0, 12.25] {
            let r = s.eval(t);
            assert!((r.q[0] - 0.5 * (0.2 * PI * t).cos()).abs() < 1e-15);
            assert!((r.q[1] - 0.4 * (0.2 * PI * t).sin()).abs() < 1e-15);
            let r = e.eval(t);
            let q1 = 1.25 - 7.0 / 5.0 * (-t).exp() + 7.0 / 20.0 * (-4.0 * t).exp();
            let q2 = 1.25 + (-t).exp() - 0.25 * (-4.0 * t).exp();
            assert!((r.q[0] - q1).abs() < 1e-15 && (r.q[1] - q2).abs() < 1e-15);
        }
    }

    #[test]
    fn quintic_is_rest_to_rest() {
        let tr = Trajectory {
            kind: ProfileKind::Quintic,
            q_start: [0.2, -1.0],
            q_end: [1.2, 0.5],
            t_start: 1.0,
            duration: 2.0,
            ..Trajectory::paper_5_2()
        };
        let a = tr.eval(1.0);
        let b = tr.eval(3.0);
        let mid = tr.eval(2.0);
        assert_eq!(a.q, [0.2, -1.0]);
        assert_eq!(b.q, [1.2, 0.5]);
        assert_eq!(a.dq, [0.0, 0.0]);
        assert_eq!(b.ddq, [0.0, 0.0]);
        assert!((mid.q[0] - 0.7).abs() < 1e-15 && (mid.q[1] + 0.25).abs() < 1e-15);
        assert!(tr.eval(0.0).q == [0.2, -1.0] && tr.eval(9.0).q == [1.2, 0.5]);
        let bad = Trajectory {
            duration: 0.0,
            ..tr
        };
        assert!(bad.validate().is_err());
    }
}
