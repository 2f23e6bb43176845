//! The paper's planar 2-link arm, eq. (37).
//!
//! Angles are measured from the horizontal; each link is a point mass at its end plus a
//! rotational inertia J about its joint. The consistent form (default) is the one derived in
//! `docs/paper-notes.md`:
//!
//! - `M11 = (m1+m2) l1² + m2 l2² + 2 m2 l1 l2 cos q2 + J1`
//! - `M12 = M21 = m2 l2² + m2 l1 l2 cos q2`, `M22 = m2 l2² + J2`
//! - `C = h [[-q̇2, -(q̇1+q̇2)], [q̇1, 0]]`, `h = m2 l1 l2 sin q2`
//! - `G = g [(m1+m2) l1 cos q1 + m2 l2 cos(q1+q2), m2 l2 cos(q1+q2)]`
//!
//! [`TwoLinkForm::PaperPrinted`] is eq. (37) exactly as printed, typos included (kept only to
//! reproduce the printed model): `M22` replaced by `M11`, `C = h [[-q̇1, -2 q̇1], [0, q̇2]]`
//! and `cos q2` instead of `cos q1` in `G1`. It is not a mechanical system: its `G` has no
//! potential and `Ṁ - 2C` is not skew-symmetric, so its energy is not conserved.

use nalgebra::{Matrix2, SVector, Vector2};

use super::{DynamicsTerms, Manipulator};

/// Physical parameters of the 2-link arm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoLinkParams {
    /// Point mass at the end of link 1, kg.
    pub m1: f64,
    /// Point mass at the end of link 2, kg.
    pub m2: f64,
    /// Length of link 1, m.
    pub l1: f64,
    /// Length of link 2, m.
    pub l2: f64,
    /// Rotational inertia added at joint 1, kg·m².
    pub j1: f64,
    /// Rotational inertia added at joint 2, kg·m².
    pub j2: f64,
    /// Gravitational acceleration, m/s².
    pub g: f64,
}

impl TwoLinkParams {
    /// The true arm of the paper's Section 5 (below eq. 37).
    pub const fn paper_true() -> Self {
        Self {
            m1: 0.5,
            m2: 1.5,
            l1: 1.0,
            l2: 0.8,
            j1: 5.0,
            j2: 5.0,
            g: 9.8,
        }
    }

    /// The controllers' nominal model (m10, m20, l10, l20, J10, J20 of Section 5.2).
    pub const fn paper_nominal() -> Self {
        Self {
            m1: 0.3,
            m2: 1.0,
            l1: 1.0,
            l2: 0.8,
            j1: 3.0,
            j2: 3.0,
            g: 9.8,
        }
    }
}

impl Default for TwoLinkParams {
    fn default() -> Self {
        Self::paper_true()
    }
}

crate::choice_enum! {
    /// Which equations of motion the arm uses.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
    pub enum TwoLinkForm {
        /// Physically consistent equations (`docs/paper-notes.md`); the default.
        #[default]
        Consistent => (
            "consistent",
            "physically consistent form of eq. (37) (see the documentation)"
        ),
        /// Eq. (37) literally as printed in the paper, typos included.
        PaperPrinted => (
            "paper_printed",
            "eq. (37) literally as printed in the paper, typos included"
        ),
    }
}

/// The 2-link arm: parameters and form.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TwoLinkArm {
    pub params: TwoLinkParams,
    pub form: TwoLinkForm,
}

impl TwoLinkArm {
    pub const fn new(params: TwoLinkParams, form: TwoLinkForm) -> Self {
        Self { params, form }
    }

    /// Potential energy `V(q) = g [(m1+m2) l1 sin q1 + m2 l2 sin(q1+q2)]`, J (zero with both
    /// links horizontal), so that the consistent `G = ∂V/∂q`.
    pub fn potential_energy(&self, q: &Vector2<f64>) -> f64 {
        let p = &self.params;
        p.g * ((p.m1 + p.m2) * p.l1 * q[0].sin() + p.m2 * p.l2 * (q[0] + q[1]).sin())
    }

    /// Kinetic energy `½ q̇ᵀ M(q) q̇` with the consistent mass matrix, J.
    pub fn kinetic_energy(&self, q: &Vector2<f64>, dq: &Vector2<f64>) -> f64 {
        let m = consistent_mass(&self.params, q[1].cos());
        0.5 * dq.dot(&(m * dq))
    }

    /// Total mechanical energy `½ q̇ᵀ M q̇ + V`, J, of the physical (consistent) arm at the
    /// state, whichever form is integrated: it is conserved by the consistent form without
    /// torque, not by the printed one.
    pub fn energy(&self, q: &Vector2<f64>, dq: &Vector2<f64>) -> f64 {
        self.kinetic_energy(q, dq) + self.potential_energy(q)
    }

    /// Joint accelerations `q̈ = M⁻¹ (τ − C q̇ − G)`, solved without forming `M⁻¹`.
    /// `None` if `M` is not positive definite or the result is not finite.
    pub fn acceleration(
        &self,
        q: &Vector2<f64>,
        dq: &Vector2<f64>,
        tau: &Vector2<f64>,
    ) -> Option<Vector2<f64>> {
        let t = self.terms(q, dq);
        solve_spd2(&t.m, &(tau - t.c * dq - t.g))
    }
}

/// The accelerations of [`TwoLinkArm::acceleration`] and their partial derivatives, in
/// closed form ([`TwoLinkArm::acceleration_derivatives`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoLinkDerivatives {
    /// `q̈`, rad/s².
    pub ddq: Vector2<f64>,
    /// `∂q̈/∂q`, entry `(i, j) = ∂q̈_i/∂q_j`, 1/s².
    pub ddq_dq: Matrix2<f64>,
    /// `∂q̈/∂q̇`, 1/s.
    pub ddq_ddq: Matrix2<f64>,
    /// `∂q̈/∂τ = M⁻¹`, 1/(kg·m²).
    pub minv: Matrix2<f64>,
}

impl TwoLinkArm {
    /// `q̈` and its derivatives at `(q, q̇, τ)`, in closed form for either form: with
    /// `b = τ − C(q, q̇) q̇ − G(q)` and `M q̈ = b`,
    ///
    /// ```text
    /// ∂q̈/∂q_j = M⁻¹ (−∂(C q̇)/∂q_j − ∂G/∂q_j − (∂M/∂q_j) q̈),   ∂q̈/∂q̇_j = −M⁻¹ ∂(C q̇)/∂q̇_j
    /// ```
    ///
    /// where only `q2` enters `M` and `C` (through `h = m2 l1 l2 sin q2`, `∂h/∂q2 =
    /// m2 l1 l2 cos q2`). Consistent form: `C q̇ = h (−2 q̇1 q̇2 − q̇2², q̇1²)`,
    /// `∂M/∂q2 = [[−2h, −h], [−h, 0]]`; printed form: `C q̇ = h (−q̇1² − 2 q̇1 q̇2, q̇2²)`,
    /// `∂M/∂q2 = [[−2h, −h], [−h, −2h]]`, and `G1` with `cos q2` in place of `cos q1`. `q̈`
    /// is [`TwoLinkArm::acceleration`]'s, bit for bit; `None` as there.
    pub fn acceleration_derivatives(
        &self,
        q: &Vector2<f64>,
        dq: &Vector2<f64>,
        tau: &Vector2<f64>,
    ) -> Option<TwoLinkDerivatives> {
        let ddq = self.acceleration(q, dq, tau)?;
        let p = &self.params;
        let t = self.terms(q, dq);
        let m = t.m;
        let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
        let minv = Matrix2::new(m[(1, 1)], -m[(0, 1)], -m[(1, 0)], m[(0, 0)]) / det;
        let (s2, c2) = q[1].sin_cos();
        let s1 = q[0].sin();
        let s12 = (q[0] + q[1]).sin();
        let k = p.m2 * p.l1 * p.l2;
        let (h, dh) = (k * s2, k * c2);
        let (w1, w2) = (dq[0], dq[1]);
        let gs12 = p.g * p.m2 * p.l2 * s12;
        // (∂(C q̇)/∂q2 per unit of h', ∂(C q̇)/∂q̇1, ∂(C q̇)/∂q̇2, ∂M/∂q2, ∂G/∂q1, ∂G/∂q2)
        let (cq, dc_dw1, dc_dw2, dm_dq2, dg_dq1, dg_dq2) = match self.form {
            TwoLinkForm::Consistent => (
                Vector2::new(-2.0 * w1 * w2 - w2 * w2, w1 * w1),
                Vector2::new(-2.0 * h * w2, 2.0 * h * w1),
                Vector2::new(-2.0 * h * (w1 + w2), 0.0),
                Matrix2::new(-2.0 * h, -h, -h, 0.0),
                Vector2::new(-p.g * (p.m1 + p.m2) * p.l1 * s1 - gs12, -gs12),
                Vector2::new(-gs12, -gs12),
            ),
            TwoLinkForm::PaperPrinted => (
                Vector2::new(-w1 * w1 - 2.0 * w1 * w2, w2 * w2),
                Vector2::new(-2.0 * h * (w1 + w2), 0.0),
                Vector2::new(-2.0 * h * w1, 2.0 * h * w2),
                Matrix2::new(-2.0 * h, -h, -h, -2.0 * h),
                Vector2::new(-gs12, -gs12),
                Vector2::new(-p.g * (p.m1 + p.m2) * p.l1 * s2 - gs12, -gs12),
            ),
        };
        let col_q1 = minv * (-dg_dq1);
        let col_q2 = minv * (-(cq * dh) - dg_dq2 - dm_dq2 * ddq);
        let ddq_dq = Matrix2::from_columns(&[col_q1, col_q2]);
        let ddq_ddq = Matrix2::from_columns(&[minv * (-dc_dw1), minv * (-dc_dw2)]);
        Some(TwoLinkDerivatives {
            ddq,
            ddq_dq,
            ddq_ddq,
            minv,
        })
    }
}

fn consistent_mass(p: &TwoLinkParams, c2: f64) -> Matrix2<f64> {
    let m12 = p.m2 * p.l2 * p.l2 + p.m2 * p.l1 * p.l2 * c2;
    let m11 =
        (p.m1 + p.m2) * p.l1 * p.l1 + p.m2 * p.l2 * p.l2 + 2.0 * p.m2 * p.l1 * p.l2 * c2 + p.j1;
    let m22 = p.m2 * p.l2 * p.l2 + p.j2;
    Matrix2::new(m11, m12, m12, m22)
}

impl Manipulator<2> for TwoLinkArm {
    fn terms(&self, q: &SVector<f64, 2>, dq: &SVector<f64, 2>) -> DynamicsTerms<2> {
        let p = &self.params;
        let (s2, c2) = q[1].sin_cos();
        let c1 = q[0].cos();
        let c12 = (q[0] + q[1]).cos();
        let h = p.m2 * p.l1 * p.l2 * s2;
        let mut m = consistent_mass(p, c2);
        let g2 = p.g * p.m2 * p.l2 * c12;
        match self.form {
            TwoLinkForm::Consistent => DynamicsTerms {
                m,
                c: Matrix2::new(-h * dq[1], -h * (dq[0] + dq[1]), h * dq[0], 0.0),
                g: Vector2::new(p.g * (p.m1 + p.m2) * p.l1 * c1 + g2, g2),
            },
            TwoLinkForm::PaperPrinted => {
                // As printed: M = [[M11, M12], [M12, M11]], C = [[-C11 q̇1, -2 C11 q̇1],
                // [0, C11 q̇2]], G1 = g ((m1+m2) l1 cos q2 + m2 l2 cos(q1+q2)).
                m[(1, 1)] = m[(0, 0)];
                DynamicsTerms {
                    m,
                    c: Matrix2::new(-h * dq[0], -2.0 * h * dq[0], 0.0, h * dq[1]),
                    g: Vector2::new(p.g * (p.m1 + p.m2) * p.l1 * c2 + g2, g2),
                }
            }
        }
    }
}

/// Solves `M x = b` for a symmetric positive definite 2×2 `M` by an explicit Cholesky
/// factorization (`M = L Lᵀ`); `None` if `M` is not positive definite or a value is not finite.
/// Only the lower triangle of `M` is read.
pub fn solve_spd2(m: &Matrix2<f64>, b: &Vector2<f64>) -> Option<Vector2<f64>> {
    let a11 = m[(0, 0)];
    if a11.is_nan() || a11 <= 0.0 {
        return None;
    }
    let l11 = a11.sqrt();
    let l21 = m[(1, 0)] / l11;
    let d = m[(1, 1)] - l21 * l21;
    if d.is_nan() || d <= 0.0 {
        return None;
    }
    let l22 = d.sqrt();
    // Forward substitution L y = b, then back substitution Lᵀ x = y.
    let y1 = b[0] / l11;
    let y2 = (b[1] - l21 * y1) / l22;
    let x2 = y2 / l22;
    let x1 = (y1 - l21 * x2) / l11;
    let x = Vector2::new(x1, x2);
    (x1.is_finite() && x2.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_closed_form_derivatives_are_central_differences_of_the_acceleration() {
        use crate::rng::Xoshiro256;
        let mut r = Xoshiro256::from_seed(25);
        for form in [TwoLinkForm::Consistent, TwoLinkForm::PaperPrinted] {
            let arm = TwoLinkArm::new(TwoLinkParams::paper_true(), form);
            for _ in 0..100 {
                let q = Vector2::new(r.uniform_symmetric(3.0), r.uniform_symmetric(3.0));
                let dq = Vector2::new(r.uniform_symmetric(3.0), r.uniform_symmetric(3.0));
                let tau = Vector2::new(r.uniform_symmetric(30.0), r.uniform_symmetric(30.0));
                let d = arm.acceleration_derivatives(&q, &dq, &tau).unwrap();
                assert_eq!(d.ddq, arm.acceleration(&q, &dq, &tau).unwrap());
                let eps = 1e-6;
                for j in 0..2 {
                    let e = Vector2::from_fn(|i, _| if i == j { eps } else { 0.0 });
                    let acc = |q: Vector2<f64>, dq: Vector2<f64>, tau: Vector2<f64>| {
                        arm.acceleration(&q, &dq, &tau).unwrap()
                    };
                    let fd_q = (acc(q + e, dq, tau) - acc(q - e, dq, tau)) / (2.0 * eps);
                    let fd_dq = (acc(q, dq + e, tau) - acc(q, dq - e, tau)) / (2.0 * eps);
                    let fd_tau = (acc(q, dq, tau + e) - acc(q, dq, tau - e)) / (2.0 * eps);
                    for (name, fd, exact) in [
                        ("q", fd_q, d.ddq_dq.column(j).into_owned()),
                        ("dq", fd_dq, d.ddq_ddq.column(j).into_owned()),
                        ("tau", fd_tau, d.minv.column(j).into_owned()),
                    ] {
                        let err = (fd - exact).amax();
                        assert!(
                            err <= 1e-6 * (1.0 + exact.amax()),
                            "{form:?}: d ddq / d {name}[{j}]: {exact:?} vs {fd:?}"
                        );
                    }
                }
            }
        }
    }

    use super::*;
    use crate::rng::Xoshiro256;

    fn arms() -> [TwoLinkArm; 2] {
        [
            TwoLinkArm::new(TwoLinkParams::paper_true(), TwoLinkForm::Consistent),
            TwoLinkArm::new(TwoLinkParams::paper_nominal(), TwoLinkForm::Consistent),
        ]
    }

    fn random_state(r: &mut Xoshiro256) -> (Vector2<f64>, Vector2<f64>) {
        let q = Vector2::new(r.uniform_symmetric(4.0), r.uniform_symmetric(4.0));
        let dq = Vector2::new(r.uniform_symmetric(5.0), r.uniform_symmetric(5.0));
        (q, dq)
    }

    #[test]
    fn paper_parameter_sets() {
        let t = TwoLinkParams::paper_true();
        assert_eq!(
            [t.m1, t.m2, t.l1, t.l2, t.j1, t.j2, t.g],
            [0.5, 1.5, 1.0, 0.8, 5.0, 5.0, 9.8]
        );
        let n = TwoLinkParams::paper_nominal();
        assert_eq!(
            [n.m1, n.m2, n.l1, n.l2, n.j1, n.j2, n.g],
            [0.3, 1.0, 1.0, 0.8, 3.0, 3.0, 9.8]
        );
        assert_eq!(TwoLinkForm::default(), TwoLinkForm::Consistent);
    }

    #[test]
    fn consistent_terms_at_a_hand_computed_state() {
        // q = (0, π/2): cos q2 = 0, sin q2 = 1, so h = m2 l1 l2 = 1.2, M12 = m2 l2² = 0.96.
        let arm = arms()[0];
        let q = Vector2::new(0.0, std::f64::consts::FRAC_PI_2);
        let dq = Vector2::new(1.0, 2.0);
        let t = arm.terms(&q, &dq);
        let tol = 1e-12;
        assert!((t.m[(0, 0)] - (2.0 + 0.96 + 5.0)).abs() < tol);
        assert!((t.m[(0, 1)] - 0.96).abs() < tol);
        assert!((t.m[(1, 0)] - 0.96).abs() < tol);
        assert!((t.m[(1, 1)] - (0.96 + 5.0)).abs() < tol);
        // C q̇ = h [-(2 q̇1 q̇2 + q̇2²), q̇1²] = 1.2 [-8, 1].
        let cdq = t.c * dq;
        assert!((cdq[0] + 9.6).abs() < tol && (cdq[1] - 1.2).abs() < tol);
        // cos(q1 + q2) = 0: G = g (m1+m2) l1 [1, 0].
        assert!((t.g[0] - 19.6).abs() < tol && t.g[1].abs() < tol);
    }

    #[test]
    fn printed_form_is_the_printed_equations() {
        let arm = TwoLinkArm::new(TwoLinkParams::paper_true(), TwoLinkForm::PaperPrinted);
        let q = Vector2::new(0.0, std::f64::consts::FRAC_PI_2);
        let dq = Vector2::new(1.0, 2.0);
        let t = arm.terms(&q, &dq);
        let tol = 1e-12;
        assert!((t.m[(1, 1)] - t.m[(0, 0)]).abs() < tol);
        // C q̇ = h [-(q̇1² + 2 q̇1 q̇2), q̇2²] = 1.2 [-5, 4].
        let cdq = t.c * dq;
        assert!((cdq[0] + 6.0).abs() < tol && (cdq[1] - 4.8).abs() < tol);
        // G1 uses cos q2 = 0 (and cos(q1+q2) = 0): G1 = 0.
        assert!(t.g[0].abs() < tol);
    }

    #[test]
    fn mass_matrix_is_symmetric_positive_definite() {
        let mut r = Xoshiro256::from_seed(1);
        for arm in arms() {
            for _ in 0..1000 {
                let (q, dq) = random_state(&mut r);
                let m = arm.terms(&q, &dq).m;
                assert_eq!(m[(0, 1)], m[(1, 0)]);
                assert_eq!(m, arm.mass_matrix(&q));
                // Sylvester's criterion.
                assert!(
                    m[(0, 0)] > 0.0 && m.determinant() > 0.0,
                    "M = {m} at q = {q}"
                );
                assert!(m.symmetric_eigenvalues().min() > 0.0);
            }
        }
    }

    #[test]
    fn mdot_minus_2c_is_skew_symmetric() {
        // Ṁ = dM(q(t))/dt = ∂M/∂q · q̇, by a central difference along q̇.
        let mut r = Xoshiro256::from_seed(2);
        let eps = 1e-6;
        for arm in arms() {
            for _ in 0..1000 {
                let (q, dq) = random_state(&mut r);
                let mdot = (arm.mass_matrix(&(q + eps * dq)) - arm.mass_matrix(&(q - eps * dq)))
                    / (2.0 * eps);
                let n = mdot - 2.0 * arm.terms(&q, &dq).c;
                let skew_err = (n + n.transpose()).abs().max();
                assert!(
                    skew_err < 1e-7 * (1.0 + n.abs().max()),
                    "N + Nᵀ = {} at q = {q}, dq = {dq}",
                    n + n.transpose()
                );
            }
        }
    }

    #[test]
    fn printed_form_breaks_skew_symmetry() {
        // The property the consistent form has is really a property of the equations: the
        // printed ones fail it (so the skew test above can fail).
        let arm = TwoLinkArm::new(TwoLinkParams::paper_true(), TwoLinkForm::PaperPrinted);
        let q = Vector2::new(0.3, 0.7);
        let dq = Vector2::new(1.0, -2.0);
        let eps = 1e-6;
        let mdot =
            (arm.mass_matrix(&(q + eps * dq)) - arm.mass_matrix(&(q - eps * dq))) / (2.0 * eps);
        let n = mdot - 2.0 * arm.terms(&q, &dq).c;
        assert!((n + n.transpose()).abs().max() > 0.1);
    }

    #[test]
    fn gravity_is_the_gradient_of_the_potential() {
        let mut r = Xoshiro256::from_seed(3);
        let eps = 1e-6;
        for arm in arms() {
            for _ in 0..1000 {
                let (q, dq) = random_state(&mut r);
                let g = arm.terms(&q, &dq).g;
                for i in 0..2 {
                    let mut e = Vector2::zeros();
                    e[i] = eps;
                    let dv = (arm.potential_energy(&(q + e)) - arm.potential_energy(&(q - e)))
                        / (2.0 * eps);
                    assert!(
                        (dv - g[i]).abs() < 1e-7,
                        "dV/dq{} = {dv}, G = {}",
                        i + 1,
                        g[i]
                    );
                }
                // G does not depend on q̇.
                assert_eq!(g, arm.terms(&q, &Vector2::zeros()).g);
            }
        }
    }

    #[test]
    fn kinetic_energy_is_quadratic_form() {
        let arm = arms()[0];
        let q = Vector2::new(0.2, -1.1);
        let dq = Vector2::new(0.4, 1.5);
        let m = arm.mass_matrix(&q);
        let k = 0.5
            * (m[(0, 0)] * dq[0] * dq[0]
                + 2.0 * m[(0, 1)] * dq[0] * dq[1]
                + m[(1, 1)] * dq[1] * dq[1]);
        assert!((arm.kinetic_energy(&q, &dq) - k).abs() < 1e-12);
        assert!((arm.energy(&q, &dq) - k - arm.potential_energy(&q)).abs() < 1e-12);
    }

    #[test]
    fn solve_spd2_solves_and_rejects() {
        let mut r = Xoshiro256::from_seed(4);
        for arm in arms() {
            for _ in 0..1000 {
                let (q, _) = random_state(&mut r);
                let m = arm.mass_matrix(&q);
                let b = Vector2::new(r.uniform_symmetric(50.0), r.uniform_symmetric(50.0));
                let x = solve_spd2(&m, &b).unwrap();
                assert!((m * x - b).abs().max() < 1e-12 * (1.0 + b.abs().max()));
            }
        }
        let b = Vector2::new(1.0, 1.0);
        assert!(solve_spd2(&Matrix2::new(1.0, 2.0, 2.0, 1.0), &b).is_none());
        assert!(solve_spd2(&Matrix2::new(-1.0, 0.0, 0.0, 1.0), &b).is_none());
        assert!(solve_spd2(&Matrix2::new(f64::NAN, 0.0, 0.0, 1.0), &b).is_none());
        assert!(solve_spd2(&Matrix2::identity(), &Vector2::new(f64::INFINITY, 0.0)).is_none());
    }

    #[test]
    fn acceleration_satisfies_the_equation_of_motion() {
        let mut r = Xoshiro256::from_seed(5);
        for arm in arms() {
            for _ in 0..200 {
                let (q, dq) = random_state(&mut r);
                let tau = Vector2::new(r.uniform_symmetric(30.0), r.uniform_symmetric(30.0));
                let ddq = arm.acceleration(&q, &dq, &tau).unwrap();
                let t = arm.terms(&q, &dq);
                let res = t.m * ddq + t.c * dq + t.g - tau;
                assert!(res.abs().max() < 1e-11, "residual {res}");
            }
        }
    }
}
