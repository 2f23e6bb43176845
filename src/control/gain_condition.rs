//! The gain condition (11) of Theorem 1, `9 k1² k2² + 8 k2² k3 < 4 k3 k4`, per joint, and the
//! eigenvalues behind it.
//!
//! Finding (see docs/controller.md): (11) is exactly `det > 0` of
//! `Ω1 = k1 [[k1² + 2k3, 0, −k1], [0, 5k2² + 2k4, −3k2], [−k1, −3k2, 1]]`; the paper prints
//! the (2,2) entry of Ω1 in (18) as `k2² + 2k4`, for which `det > 0` needs the stricter
//! `9 k1² k2² + 16 k2² k3 < 4 k3 k4`. Both are reported; `holds` is (11) as printed.

use nalgebra::Matrix3;

use super::config::SuperTwistingParams;

/// (11) for one joint, with the eigenvalues of the matrices of the proof.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointGainCondition {
    /// `9 k1² k2² + 8 k2² k3`.
    pub lhs: f64,
    /// `4 k3 k4`.
    pub rhs: f64,
    /// `lhs < rhs` (and all gains positive).
    pub holds: bool,
    /// Smallest eigenvalue of Ω1 as printed in (18) (entry (2,2) = `k2² + 2k4`).
    pub omega1_printed_min_eig: f64,
    /// Smallest eigenvalue of Ω1 with entry (2,2) = `5k2² + 2k4`, whose positivity is (11).
    pub omega1_consistent_min_eig: f64,
    /// Smallest eigenvalue of Λ1 of (18) (positive for any positive gains).
    pub lambda1_min_eig: f64,
}

/// (11) for every joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GainCondition<const N: usize> {
    pub joints: [JointGainCondition; N],
}

impl<const N: usize> GainCondition<N> {
    pub fn evaluate(p: &SuperTwistingParams<N>) -> Self {
        Self {
            joints: core::array::from_fn(|i| joint(p.k1[i], p.k2[i], p.k3[i], p.k4[i])),
        }
    }

    /// Whether (11) holds on every joint.
    pub fn all_hold(&self) -> bool {
        self.joints.iter().all(|j| j.holds)
    }

    /// One line per joint, for the initialization log.
    pub fn describe(&self) -> String {
        let mut out = String::new();
        for (i, j) in self.joints.iter().enumerate() {
            if i > 0 {
                out.push_str("; ");
            }
            // ASCII only: the text goes to FMI loggers, which may not expect UTF-8.
            out.push_str(&format!(
                "joint {}: 9 k1^2 k2^2 + 8 k2^2 k3 = {} {} 4 k3 k4 = {} ({}); \
                 min eig Omega1 = {:.4} (as printed in (18): {:.4}), min eig Lambda1 = {:.4}",
                i + 1,
                j.lhs,
                if j.holds { "<" } else { ">=" },
                j.rhs,
                if j.holds { "holds" } else { "VIOLATED" },
                j.omega1_consistent_min_eig,
                j.omega1_printed_min_eig,
                j.lambda1_min_eig,
            ));
        }
        out
    }
}

fn min_eig(m: Matrix3<f64>) -> f64 {
    m.symmetric_eigenvalues().min()
}

fn joint(k1: f64, k2: f64, k3: f64, k4: f64) -> JointGainCondition {
    let lhs = 9.0 * k1 * k1 * k2 * k2 + 8.0 * k2 * k2 * k3;
    let rhs = 4.0 * k3 * k4;
    let positive = k1 > 0.0 && k2 > 0.0 && k3 > 0.0 && k4 > 0.0;
    let omega = |m22: f64| {
        k1 * Matrix3::new(
            k1 * k1 + 2.0 * k3,
            0.0,
            -k1,
            0.0,
            m22,
            -3.0 * k2,
            -k1,
            -3.0 * k2,
            1.0,
        )
    };
    let lambda1 = k2
        * Matrix3::new(
            2.0 * k1 * k1 + k3,
            0.0,
            0.0,
            0.0,
            k2 * k2 + k4,
            -k2,
            0.0,
            -k2,
            1.0,
        );
    JointGainCondition {
        lhs,
        rhs,
        holds: positive && lhs < rhs,
        omega1_printed_min_eig: min_eig(omega(k2 * k2 + 2.0 * k4)),
        omega1_consistent_min_eig: min_eig(omega(5.0 * k2 * k2 + 2.0 * k4)),
        lambda1_min_eig: min_eig(lambda1),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::config::{ControllerConfig, Law};

    #[test]
    fn table1_gains_violate_eq11() {
        let p = ControllerConfig::<2>::table1(Law::Astsmc).st;
        let g = GainCondition::evaluate(&p);
        assert!(!g.all_hold());
        for j in g.joints {
            assert_eq!((j.lhs, j.rhs), (17.0, 4.0));
            assert!(!j.holds);
            assert!(j.omega1_printed_min_eig < 0.0 && j.omega1_consistent_min_eig < 0.0);
            assert!(j.lambda1_min_eig > 0.0);
        }
        assert!(g.describe().contains("VIOLATED"));
    }

    #[test]
    fn eq11_is_positive_definiteness_of_the_consistent_omega1() {
        // Sweep k4 across the boundary 4k3k4 = 9k1²k2² + 8k2²k3; the consistent Ω1 turns
        // positive definite exactly there, the printed one only at the 16k2²k3 boundary.
        let (k1, k2, k3) = (0.7, 1.3, 2.0);
        let b11 = (9.0 * k1 * k1 * k2 * k2 + 8.0 * k2 * k2 * k3) / (4.0 * k3);
        let b16 = (9.0 * k1 * k1 * k2 * k2 + 16.0 * k2 * k2 * k3) / (4.0 * k3);
        for f in [0.9, 0.99, 1.01, 1.1] {
            let j = joint(k1, k2, k3, f * b11);
            assert_eq!(j.holds, f > 1.0);
            assert_eq!(j.omega1_consistent_min_eig > 0.0, f > 1.0, "f={f}");
            let j = joint(k1, k2, k3, f * b16);
            assert_eq!(j.omega1_printed_min_eig > 0.0, f > 1.0, "f={f}");
        }
        // Negative gains never satisfy the theorem's hypothesis.
        assert!(!joint(-1.0, 1.0, 1.0, 100.0).holds);
    }

    #[test]
    fn per_joint_evaluation() {
        let mut p = ControllerConfig::<2>::table1(Law::Astsmc).st;
        p.k4[1] = 10.0;
        let g = GainCondition::evaluate(&p);
        assert!(!g.joints[0].holds);
        assert!(g.joints[1].holds);
        assert!(!g.all_hold());
    }
}
