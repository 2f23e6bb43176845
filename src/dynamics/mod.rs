//! Rigid-body manipulator dynamics `M(q) q̈ + C(q, q̇) q̇ + G(q) = τ`, independent of FMI.
//!
//! The plant integrates the true model; the controllers use a nominal model through the same
//! trait, so an n-joint arm can be plugged into both.

use nalgebra::{SMatrix, SVector};

pub mod rigid_body;
pub mod two_link;

pub use two_link::{TwoLinkArm, TwoLinkForm, TwoLinkParams};

/// `M(q)`, `C(q, q̇)` and `G(q)` evaluated together, so that the trigonometric terms they
/// share are computed once per evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DynamicsTerms<const N: usize> {
    /// Mass (inertia) matrix M(q), symmetric positive definite, kg·m².
    pub m: SMatrix<f64, N, N>,
    /// Coriolis/centrifugal matrix C(q, q̇), such that the torque is C q̇.
    pub c: SMatrix<f64, N, N>,
    /// Gravity torque G(q), N·m.
    pub g: SVector<f64, N>,
}

/// An N-joint manipulator model.
pub trait Manipulator<const N: usize> {
    /// M, C and G at (q, q̇), sharing the common sub-expressions.
    fn terms(&self, q: &SVector<f64, N>, dq: &SVector<f64, N>) -> DynamicsTerms<N>;

    /// Mass matrix M(q).
    fn mass_matrix(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        self.terms(q, &SVector::zeros()).m
    }

    /// `M(q)` and the bias torque `C(q, q̇) q̇ + G(q)`: all a computed-torque law needs. A
    /// model with a cheaper way to the bias than forming `C` (Newton–Euler) overrides it.
    fn mass_and_bias(
        &self,
        q: &SVector<f64, N>,
        dq: &SVector<f64, N>,
    ) -> (SMatrix<f64, N, N>, SVector<f64, N>) {
        let t = self.terms(q, dq);
        (t.m, t.c * dq + t.g)
    }
}
