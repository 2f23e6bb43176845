//! The Model Exchange face both plant FMUs (the 2-link arm and every robot arm) share: their
//! state vector `x = (q, q̇)`, and the products with the Jacobian of `ẋ` and of the outputs
//! equal to a state that `fmi2GetDirectionalDerivative` (and FMI 3's directional and adjoint
//! derivatives) ask for, from the analytical blocks `∂q̈/∂q`, `∂q̈/∂q̇`, `∂q̈/∂τ`.

use nalgebra::SMatrix;

use crate::fmi::model::{ModelResult, Product};
use crate::fmi::values::Array;

/// The value references of a plant's variables that enter its Jacobian.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PlantRefs<const N: usize> {
    pub tau: Array<N>,
    pub tau_ext: Array<N>,
    /// The measured outputs: under Model Exchange the states themselves.
    pub q: Array<N>,
    pub dq: Array<N>,
    pub q_true: Array<N>,
    pub dq_true: Array<N>,
    pub der_q: Array<N>,
    pub der_dq: Array<N>,
}

/// A known of the Jacobian: a state or an input, with its joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Known {
    Q(usize),
    Dq(usize),
    Tau(usize),
    TauExt(usize),
}

/// An unknown: a state derivative, or an output equal to a state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Unknown {
    DerQ(usize),
    DerDq(usize),
    Q(usize),
    Dq(usize),
}

fn index<const N: usize>(a: Array<N>, vr: u32) -> Option<usize> {
    let k = (vr as usize).checked_sub(a.first())?;
    (k < N).then_some(k)
}

impl<const N: usize> PlantRefs<N> {
    fn known(&self, vr: u32) -> Option<Known> {
        None.or_else(|| index(self.q, vr).map(Known::Q))
            .or_else(|| index(self.dq, vr).map(Known::Dq))
            .or_else(|| index(self.tau, vr).map(Known::Tau))
            .or_else(|| index(self.tau_ext, vr).map(Known::TauExt))
    }

    fn unknown(&self, vr: u32) -> Option<Unknown> {
        None.or_else(|| index(self.der_q, vr).map(Unknown::DerQ))
            .or_else(|| index(self.der_dq, vr).map(Unknown::DerDq))
            .or_else(|| index(self.q, vr).map(Unknown::Q))
            .or_else(|| index(self.q_true, vr).map(Unknown::Q))
            .or_else(|| index(self.dq, vr).map(Unknown::Dq))
            .or_else(|| index(self.dq_true, vr).map(Unknown::Dq))
    }

    /// Refuses, naming it, a known or unknown this plant has no partial derivatives for
    /// (before anything is computed).
    pub fn check(&self, unknowns: &[u32], knowns: &[u32]) -> ModelResult {
        if let Some(vr) = knowns.iter().find(|&&vr| self.known(vr).is_none()) {
            return Err(format!(
                "value reference {vr} is not a known of this plant's Jacobian (the states q, dq and the inputs tau, tau_ext)"
            ));
        }
        if let Some(vr) = unknowns.iter().find(|&&vr| self.unknown(vr).is_none()) {
            return Err(format!(
                "value reference {vr}: the plant provides the partial derivatives of the state derivatives der(q), der(dq) and of the outputs equal to a state (q, dq, q_true, dq_true), not of this output"
            ));
        }
        Ok(())
    }
}

/// The plant's Jacobian blocks at a point: `q̈`'s derivatives, and which commands pass the
/// drives (a clamped command has no effect on `q̈`).
pub(crate) struct PlantJacobian<'a, const N: usize> {
    pub ddq_dq: &'a SMatrix<f64, N, N>,
    pub ddq_ddq: &'a SMatrix<f64, N, N>,
    /// `∂q̈/∂τ_ext = M⁻¹`.
    pub minv: &'a SMatrix<f64, N, N>,
    /// `∂τ_applied,j/∂τ_j`: 1 inside the drive's limit, 0 where the command is clamped.
    pub command_gain: &'a [f64; N],
}

impl<const N: usize> PlantJacobian<'_, N> {
    fn entry(&self, u: Unknown, k: Known) -> f64 {
        let one = |a: usize, b: usize| if a == b { 1.0 } else { 0.0 };
        match (u, k) {
            (Unknown::DerQ(i) | Unknown::Dq(i), Known::Dq(j)) => one(i, j),
            (Unknown::Q(i), Known::Q(j)) => one(i, j),
            (Unknown::DerDq(i), Known::Q(j)) => self.ddq_dq[(i, j)],
            (Unknown::DerDq(i), Known::Dq(j)) => self.ddq_ddq[(i, j)],
            (Unknown::DerDq(i), Known::Tau(j)) => self.minv[(i, j)] * self.command_gain[j],
            (Unknown::DerDq(i), Known::TauExt(j)) => self.minv[(i, j)],
            _ => 0.0,
        }
    }

    /// `out = J seed` or `Jᵀ seed` (see [`crate::fmi::model::FmuModel::jacobian_product`])
    /// for the unknowns and knowns `refs` has checked.
    pub fn product(
        &self,
        refs: &PlantRefs<N>,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        out: &mut [f64],
        product: Product,
    ) -> ModelResult {
        refs.check(unknowns, knowns)?;
        let unknown = |vr: u32| refs.unknown(vr).unwrap_or(Unknown::Q(usize::MAX));
        let known = |vr: u32| refs.known(vr).unwrap_or(Known::Q(usize::MAX));
        // A seed's zeros are skipped: a zero seed contributes nothing (with a finite entry the
        // term is an exact ±0), and an importer's seeds are mostly unit vectors.
        match product {
            Product::Directional => {
                for (o, &u) in out.iter_mut().zip(unknowns) {
                    let u = unknown(u);
                    *o = knowns
                        .iter()
                        .zip(seed)
                        .filter(|&(_, &s)| s != 0.0)
                        .map(|(&k, &s)| self.entry(u, known(k)) * s)
                        .sum();
                }
            }
            Product::Adjoint => {
                for (o, &k) in out.iter_mut().zip(knowns) {
                    let k = known(k);
                    *o = unknowns
                        .iter()
                        .zip(seed)
                        .filter(|&(_, &s)| s != 0.0)
                        .map(|(&u, &s)| self.entry(unknown(u), k) * s)
                        .sum();
                }
            }
        }
        Ok(())
    }
}
