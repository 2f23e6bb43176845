//! Analytical derivatives of the plant's forward dynamics, after Carpentier & Mansard,
//! "Analytical Derivatives of Rigid Body Dynamics Algorithms" (RSS 2018): the derivatives of
//! inverse dynamics (RNEA) taken at the articulated-body algorithm's `q̈`, then mapped through
//! `M⁻¹`.
//!
//! # What is differentiated
//!
//! The plant's accelerations ([`Chain::plant_forward_dynamics`], the right-hand side that
//! `crate::plant::RobotPlant` integrates):
//!
//! ```text
//! q̈ = ABA(q, q̇, τ − F(q̇)),   F_i(q̇) = b_i q̇_i + f_c,i tanh(q̇_i / v_s)     (v_s > 0)
//!                            F_i(q̇) = b_i q̇_i + f_c,i sign(q̇_i)           (v_s = 0)
//! ```
//!
//! with `τ` the whole applied torque (the plant's `tau + tau_ext` plus its disturbance at that
//! time: all three enter alike, so `∂q̈/∂τ_ext = ∂q̈/∂τ`). Armature is in `M`, a payload in
//! the last body's inertia. Since `RNEA(q, q̇, q̈) + F(q̇) = τ` holds along the solution,
//!
//! ```text
//! ∂q̈/∂q = −M⁻¹ ∂RNEA/∂q,   ∂q̈/∂q̇ = −M⁻¹ (∂RNEA/∂q̇ + ∂F/∂q̇),   ∂q̈/∂τ = M⁻¹
//! ∂F_i/∂q̇_i = b_i + (f_c,i / v_s) (1 − tanh²(q̇_i / v_s))    (b_i for v_s = 0: sign' = 0)
//! ```
//!
//! with the RNEA derivatives at fixed `q̈` equal to the ABA's result, `M` from the composite
//! inertias of the same pass and `M⁻¹` from its Cholesky factor (`M = L Lᵀ`,
//! `M⁻¹ = L⁻ᵀ L⁻¹`).
//!
//! # The RNEA derivatives as implemented
//!
//! Everything is in the base frame, as in [`Chain`]: `S_i` the axis of joint `i` (a motion),
//! `I_i` the inertia of body `i`, `v_i = v_{i−1} + S_i q̇_i`,
//! `a_i = a_{i−1} + S_i q̈_i + v_i × S_i q̇_i` (`v_{−1} = 0`, `a_{−1} = (0, −g)`),
//! `f_i = I_i a_i + v_i ×* I_i v_i`, `τ_i = S_i · Σ_{k≥i} f_k + armature_i q̈_i`.
//!
//! Moving joint `j` moves every body `k ≥ j` rigidly about `S_j`: their axes and inertias
//! change as `∂S_k/∂q_j = S_j × S_k`, `∂I_k/∂q_j = (S_j ×*) I_k − I_k (S_j ×)`, and with the
//! Jacobi identity
//!
//! ```text
//! ∂v_k/∂q_j = S_j × v_k − w_j,                  w_j = S_j × v_{j−1}
//! ∂a_k/∂q_j = S_j × a_k + v_k × w_j + u_j,       u_j = w_j × v_{j−1} − S_j × a_{j−1}
//! ∂v_k/∂q̇_j = S_j,   ∂a_k/∂q̇_j = S_j × v_k − 2 w_j                       (k ≥ j)
//! ```
//!
//! The part `S_j ×` of each is the rigid motion, under which `f_k` turns as a force and the
//! pairing `τ` is invariant; what is left is linear in `w_j`, `u_j`, `S_j`:
//!
//! ```text
//! Σ_{k≥i} ∂f_k/∂q_j = S_j ×* F_i + B_i w_j + I^c_i u_j      (j ≤ i: without S_j ×* F_i)
//! Σ_{k≥i} ∂f_k/∂q̇_j = −B_i S_j − 2 I^c_i w_j
//! ```
//!
//! with the composites `F_i = Σ_{k≥i} f_k`, `I^c_i = Σ_{k≥i} I_k` and
//! `B_i = Σ_{k≥i} [I_k (v_k ×) − (I_k v_k) ×̄* − (v_k ×*) I_k]` (`×̄*` as in
//! [`super::spatial::Force::cross_bar_matrix`]). Written in 3×3 blocks, with the body's
//! rotational inertia `J` and first moment `h` about the base origin, `v = (ω, ν)` and its
//! momentum `I v = (n, p)`, that matrix acts on the angular part of its argument alone:
//!
//! ```text
//! B(I, v) [x_ω; x_v] = [A x_ω; 2 p × x_ω],
//! A = J [ω]× − [ω]× J + ν hᵀ + h νᵀ − 2 (h·ν) E + [n]×
//! ```
//!
//! so each body adds a 3×3 matrix and its momentum to the composites. With `P_i = B_iᵀ S_i`
//! (its angular part), `Q_i = I^c_i S_i`, `D_j = S_j ×* F_j + B_j w_j + I^c_j u_j` and
//! `E_j = −B_j S_j − 2 I^c_j w_j`:
//!
//! ```text
//! j ≤ i:  ∂τ_i/∂q_j = P_i · w_j + Q_i · u_j,     ∂τ_i/∂q̇_j = −P_i · S_j − 2 Q_i · w_j
//! j > i:  ∂τ_i/∂q_j = S_i · D_j,                 ∂τ_i/∂q̇_j = S_i · E_j
//! ```
//!
//! and `M_ij = S_i · Q_j` (`i ≤ j`) plus the armature on the diagonal. One forward pass, one
//! backward pass and `N²` six-vector products; nothing allocates.
//!
//! # Non-finite input
//!
//! Nothing panics: NaN in the input gives NaN in the results. A mass matrix that is not
//! positive definite (only with a degenerate model) gives NaN `M⁻¹` and derivatives, and the
//! `q̈` that [`Chain::aba`] refuses is NaN; [`AbaDerivatives::is_finite`] tells both.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

use super::chain::{Chain, Workspace};
use super::spatial::{Force, Inertia, Motion};

/// The results of [`Chain::aba_derivatives`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AbaDerivatives<const N: usize> {
    /// `q̈`, rad/s² (m/s²): the plant's accelerations, as [`Chain::plant_forward_dynamics`].
    pub ddq: SVector<f64, N>,
    /// `∂q̈/∂q`, entry `(i, j) = ∂q̈_i/∂q_j`, 1/s².
    pub ddq_dq: SMatrix<f64, N, N>,
    /// `∂q̈/∂q̇`, entry `(i, j) = ∂q̈_i/∂q̇_j`, 1/s.
    pub ddq_ddq: SMatrix<f64, N, N>,
    /// `∂q̈/∂τ = M⁻¹`, armature included, 1/(kg·m²) (1/kg for a prismatic joint).
    pub minv: SMatrix<f64, N, N>,
}

impl<const N: usize> AbaDerivatives<N> {
    /// Whether every entry is finite (false after NaN input or a mass matrix that is not
    /// positive definite).
    pub fn is_finite(&self) -> bool {
        self.ddq.iter().all(|x| x.is_finite())
            && self.ddq_dq.iter().all(|x| x.is_finite())
            && self.ddq_ddq.iter().all(|x| x.is_finite())
            && self.minv.iter().all(|x| x.is_finite())
    }
}

impl<const N: usize> Default for AbaDerivatives<N> {
    fn default() -> Self {
        Self {
            ddq: SVector::zeros(),
            ddq_dq: SMatrix::zeros(),
            ddq_ddq: SMatrix::zeros(),
            minv: SMatrix::zeros(),
        }
    }
}

/// Per-call scratch of the derivatives: the kinematics of [`Workspace`] and the per-body
/// terms of the two passes. Make one per thread and reuse it; nothing in it outlives a call.
#[derive(Clone, Copy, Debug)]
pub struct DerivativesWorkspace<const N: usize> {
    /// The kinematics (poses, axes, inertias in the base frame) of the last call.
    pub kinematics: Workspace<N>,
    /// `w_j = S_j × v_{j−1}`.
    w: [Motion; N],
    /// `u_j = w_j × v_{j−1} − S_j × a_{j−1}`.
    u: [Motion; N],
    /// Body force `f_k = I_k a_k + v_k ×* I_k v_k`.
    f: [Force; N],
    /// Body momentum `I_k v_k`.
    h: [Force; N],
    /// The symmetric part of the body's `A` block (its skew part is `[n_k]×`).
    a_sym: [Matrix3<f64>; N],
    /// `Q_j = I^c_j S_j`.
    qv: [Force; N],
    /// `D_j` and `E_j` of the module doc.
    d: [Force; N],
    e: [Force; N],
}

impl<const N: usize> Default for DerivativesWorkspace<N> {
    fn default() -> Self {
        Self {
            kinematics: Workspace::default(),
            w: [Motion::ZERO; N],
            u: [Motion::ZERO; N],
            f: [Force::ZERO; N],
            h: [Force::ZERO; N],
            a_sym: [Matrix3::zeros(); N],
            qv: [Force::ZERO; N],
            d: [Force::ZERO; N],
            e: [Force::ZERO; N],
        }
    }
}

/// `J [ω]× − [ω]× J` for a symmetric `J`: the symmetric matrix `K + Kᵀ`, `K = J [ω]×`.
#[inline]
fn commutator_sym(j: &Matrix3<f64>, w: &Vector3<f64>) -> Matrix3<f64> {
    // Column c of J [ω]× is J (ω × e_c).
    let k0 = j * Vector3::new(0.0, w[2], -w[1]);
    let k1 = j * Vector3::new(-w[2], 0.0, w[0]);
    let k2 = j * Vector3::new(w[1], -w[0], 0.0);
    let k = Matrix3::from_columns(&[k0, k1, k2]);
    k + k.transpose()
}

/// The inverse of a symmetric positive definite matrix (its lower triangle is read) by its
/// Cholesky factor: `M = L Lᵀ`, `M⁻¹ = L⁻ᵀ L⁻¹`, about `N³/2` multiply-adds; `None` if a
/// pivot is not positive (NaN included). Written out for small N rather than through
/// nalgebra's general decomposition, which costs three times as much here.
fn spd_inverse<const N: usize>(m: &SMatrix<f64, N, N>) -> Option<SMatrix<f64, N, N>> {
    // Column-major storage: l[(i, j)] is at j * N + i. Work on the lower triangle.
    let mut l = *m;
    let mut inv_diag = [0.0; N];
    for j in 0..N {
        let mut d = l[(j, j)];
        for k in 0..j {
            d -= l[(j, k)] * l[(j, k)];
        }
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let ljj = d.sqrt();
        let r = 1.0 / ljj;
        l[(j, j)] = ljj;
        inv_diag[j] = r;
        for i in j + 1..N {
            let mut x = l[(i, j)];
            for k in 0..j {
                x -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = x * r;
        }
    }
    // X = L⁻¹ (lower triangular), column by column of forward substitution.
    let mut x = SMatrix::<f64, N, N>::zeros();
    for j in 0..N {
        x[(j, j)] = inv_diag[j];
        for i in j + 1..N {
            let mut acc = 0.0;
            for k in j..i {
                acc -= l[(i, k)] * x[(k, j)];
            }
            x[(i, j)] = acc * inv_diag[i];
        }
    }
    // M⁻¹ = Xᵀ X: entry (i, j) = Σ_{k ≥ max(i, j)} X_ki X_kj.
    let mut out = SMatrix::<f64, N, N>::zeros();
    for j in 0..N {
        for i in 0..=j {
            let mut acc = 0.0;
            for k in j..N {
                acc += x[(k, i)] * x[(k, j)];
            }
            out[(i, j)] = acc;
            out[(j, i)] = acc;
        }
    }
    Some(out)
}

impl<const N: usize> Chain<N> {
    /// The plant's joint friction `F(q̇)`, N·m (N): `b q̇ + f_c tanh(q̇ / v_s)` for
    /// `coulomb_velocity = v_s > 0` (the plant's regularised Coulomb friction), and
    /// [`Chain::friction_torque`] (`b q̇ + f_c sign(q̇)`) for `v_s = 0`.
    pub fn plant_friction(&self, dq: &SVector<f64, N>, coulomb_velocity: f64) -> SVector<f64, N> {
        let v_s = coulomb_velocity;
        if v_s > 0.0 {
            SVector::<f64, N>::from_fn(|i, _| {
                let l = &self.links[i];
                l.viscous * dq[i] + l.coulomb * (dq[i] / v_s).tanh()
            })
        } else {
            self.friction_torque(dq)
        }
    }

    /// `∂F_i/∂q̇_i` of [`Chain::plant_friction`] (the Jacobian is diagonal), N·m·s/rad
    /// (N·s/m): `b + (f_c / v_s)(1 − tanh²(q̇ / v_s))`, or `b` for `v_s = 0` (the derivative
    /// of `sign` away from 0, where it jumps).
    pub fn plant_friction_slope(
        &self,
        dq: &SVector<f64, N>,
        coulomb_velocity: f64,
    ) -> SVector<f64, N> {
        let v_s = coulomb_velocity;
        SVector::<f64, N>::from_fn(|i, _| {
            let l = &self.links[i];
            if v_s > 0.0 {
                let t = (dq[i] / v_s).tanh();
                l.viscous + l.coulomb / v_s * (1.0 - t * t)
            } else {
                l.viscous
            }
        })
    }

    /// The plant's accelerations `q̈ = ABA(q, q̇, τ − F(q̇))` with [`Chain::plant_friction`];
    /// [`Chain::forward_dynamics`] for `coulomb_velocity = 0`. `None` as [`Chain::aba`].
    pub fn plant_forward_dynamics(
        &self,
        ws: &mut Workspace<N>,
        q: &SVector<f64, N>,
        dq: &SVector<f64, N>,
        tau: &SVector<f64, N>,
        coulomb_velocity: f64,
    ) -> Option<SVector<f64, N>> {
        self.aba(
            ws,
            q,
            dq,
            &(tau - self.plant_friction(dq, coulomb_velocity)),
        )
    }

    /// The derivatives of inverse dynamics at `(q, q̇, q̈)`: `(∂τ/∂q, ∂τ/∂q̇)` of
    /// [`Chain::rnea`] (friction not included), entry `(i, j) = ∂τ_i/∂x_j`. The mass matrix
    /// `∂τ/∂q̈ = M` is [`Chain::crba`].
    pub fn rnea_derivatives(
        &self,
        ws: &mut DerivativesWorkspace<N>,
        q: &SVector<f64, N>,
        dq: &SVector<f64, N>,
        ddq: &SVector<f64, N>,
    ) -> (SMatrix<f64, N, N>, SMatrix<f64, N, N>) {
        self.kinematics(&mut ws.kinematics, q);
        let mut dtau_dq = SMatrix::<f64, N, N>::zeros();
        let mut dtau_ddq = SMatrix::<f64, N, N>::zeros();
        let mut m = SMatrix::<f64, N, N>::zeros();
        self.rnea_derivatives_after_kinematics(ws, dq, ddq, &mut dtau_dq, &mut dtau_ddq, &mut m);
        (dtau_dq, dtau_ddq)
    }

    /// The passes of the module doc on the kinematics in `ws`: writes `∂τ/∂q`, `∂τ/∂q̇` and
    /// the mass matrix `M` (armature included).
    fn rnea_derivatives_after_kinematics(
        &self,
        ws: &mut DerivativesWorkspace<N>,
        dq: &SVector<f64, N>,
        ddq: &SVector<f64, N>,
        dtau_dq: &mut SMatrix<f64, N, N>,
        dtau_ddq: &mut SMatrix<f64, N, N>,
        m: &mut SMatrix<f64, N, N>,
    ) {
        let s = &ws.kinematics.s;
        let inertia = &ws.kinematics.inertia;
        let mut v = Motion::ZERO;
        let mut a = Motion::new(Vector3::zeros(), -self.gravity);
        for j in 0..N {
            let sj = s[j];
            let w = sj.cross_motion(&v);
            ws.w[j] = w;
            ws.u[j] = w.cross_motion(&v) - sj.cross_motion(&a);
            let sdq = sj * dq[j];
            v += sdq;
            a += sj * ddq[j] + v.cross_motion(&sdq);
            let ij = &inertia[j];
            let h = ij.apply(&v);
            ws.h[j] = h;
            ws.f[j] = ij.apply(&a) + v.cross_force(&h);
            let hn = ij.h.dot(&v.v);
            ws.a_sym[j] =
                commutator_sym(&ij.i, &v.w) + v.v * ij.h.transpose() + ij.h * v.v.transpose()
                    - Matrix3::from_diagonal_element(2.0 * hn);
        }
        // Backward: composites of bodies k ≥ i, and the entries of row i left of and on the
        // diagonal (they need the composites of i) and of column i above it (they need D_i).
        let mut fc = Force::ZERO;
        let mut ic = Inertia::ZERO;
        let mut asym = Matrix3::<f64>::zeros();
        let mut hc = Force::ZERO;
        for i in (0..N).rev() {
            fc += ws.f[i];
            ic += inertia[i];
            asym += ws.a_sym[i];
            hc += ws.h[i];
            let si = s[i];
            // B x for the composite: (A x_ω, 2 p × x_ω), A = asym + [n]×.
            let b_apply = |x: &Motion| -> Force {
                Force::new(asym * x.w + hc.n.cross(&x.w), hc.f.cross(&x.w) * 2.0)
            };
            // P_i = Bᵀ S_i, angular part: Aᵀ S_ω + 2 S_v × p, Aᵀ = asym − [n]×.
            let p = asym * si.w + si.w.cross(&hc.n) + si.v.cross(&hc.f) * 2.0;
            let qi = ic.apply(&si);
            ws.qv[i] = qi;
            let (wi, ui) = (ws.w[i], ws.u[i]);
            ws.d[i] = si.cross_force(&fc) + b_apply(&wi) + ic.apply(&ui);
            let bs = b_apply(&si);
            let iw = ic.apply(&wi);
            ws.e[i] = Force::new(-(bs.n + iw.n * 2.0), -(bs.f + iw.f * 2.0));
            for j in 0..=i {
                let (wj, uj, sj) = (&ws.w[j], &ws.u[j], &s[j]);
                dtau_dq[(i, j)] = p.dot(&wj.w) + uj.dot(&qi);
                dtau_ddq[(i, j)] = -p.dot(&sj.w) - 2.0 * wj.dot(&qi);
            }
            for r in 0..i {
                dtau_dq[(r, i)] = s[r].dot(&ws.d[i]);
                dtau_ddq[(r, i)] = s[r].dot(&ws.e[i]);
                let mri = s[r].dot(&qi);
                m[(r, i)] = mri;
                m[(i, r)] = mri;
            }
            m[(i, i)] = si.dot(&qi) + self.links[i].armature;
        }
    }

    /// The plant's accelerations and their derivatives at `(q, q̇, τ)` (module doc):
    /// `τ` is the whole applied torque, N·m (N); `coulomb_velocity` the plant's `v_s`
    /// (`RobotPlantParams::coulomb_velocity`, rad/s or m/s; 0 for `sign`). The `q̈` is
    /// bit for bit [`Chain::plant_forward_dynamics`]'s.
    pub fn aba_derivatives(
        &self,
        ws: &mut DerivativesWorkspace<N>,
        q: &SVector<f64, N>,
        dq: &SVector<f64, N>,
        tau: &SVector<f64, N>,
        coulomb_velocity: f64,
    ) -> AbaDerivatives<N> {
        let nan = f64::NAN;
        let ddq = self
            .plant_forward_dynamics(&mut ws.kinematics, q, dq, tau, coulomb_velocity)
            .unwrap_or(SVector::from_element(nan));
        let mut dtau_dq = SMatrix::<f64, N, N>::zeros();
        let mut dtau_ddq = SMatrix::<f64, N, N>::zeros();
        let mut m = SMatrix::<f64, N, N>::zeros();
        self.rnea_derivatives_after_kinematics(ws, dq, &ddq, &mut dtau_dq, &mut dtau_ddq, &mut m);
        let slope = self.plant_friction_slope(dq, coulomb_velocity);
        for i in 0..N {
            dtau_ddq[(i, i)] += slope[i];
        }
        let minv = spd_inverse(&m).unwrap_or(SMatrix::from_element(nan));
        AbaDerivatives {
            ddq,
            ddq_dq: -(minv * dtau_dq),
            ddq_ddq: -(minv * dtau_ddq),
            minv,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Xoshiro256;

    #[test]
    fn spd_inverse_inverts_and_refuses_what_is_not_positive_definite() {
        let mut r = Xoshiro256::from_seed(3);
        for _ in 0..100 {
            let a = SMatrix::<f64, 7, 7>::from_fn(|_, _| r.uniform_symmetric(1.0));
            let m = a * a.transpose() + SMatrix::<f64, 7, 7>::identity() * 0.1;
            let inv = spd_inverse(&m).unwrap();
            assert!((inv * m - SMatrix::<f64, 7, 7>::identity()).amax() < 1e-10);
            assert_eq!(inv, inv.transpose());
        }
        let mut m = SMatrix::<f64, 3, 3>::identity();
        m[(1, 1)] = 0.0;
        assert!(spd_inverse(&m).is_none());
        m[(1, 1)] = f64::NAN;
        assert!(spd_inverse(&m).is_none());
        m[(1, 1)] = -1.0;
        assert!(spd_inverse(&m).is_none());
    }
}
