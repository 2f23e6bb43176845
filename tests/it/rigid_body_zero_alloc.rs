//! The rigid-body algorithms allocate nothing per call: the model is parsed once at set-up,
//! and each call's scratch lives on the stack (a `Workspace`). A per-thread counting
//! allocator counts the heap allocations made while counting is switched on; a count, not a
//! time.

use astsmc_fmu::dynamics::Manipulator;
use astsmc_fmu::dynamics::rigid_body::{Chain, DerivativesWorkspace, Workspace};
use astsmc_fmu::robots::Builtin;
use astsmc_testkit::allocations_in;
use nalgebra::SVector;

fn check<const N: usize>(b: Builtin) {
    let chain: Chain<N> = b.description().unwrap().chain().unwrap();
    let q = SVector::<f64, N>::from_fn(|i, _| 0.1 * i as f64 - 0.3);
    let dq = SVector::<f64, N>::from_fn(|i, _| 0.5 - 0.2 * i as f64);
    let ddq = SVector::<f64, N>::from_element(0.7);
    let mut ws = Workspace::<N>::default();
    let mut dws = DerivativesWorkspace::<N>::default();
    let (n, _) = allocations_in(|| {
        let mut acc = 0.0;
        for _ in 0..10 {
            acc += chain.rnea(&mut ws, &q, &dq, &ddq).sum();
            acc += chain.crba(&mut ws, &q).sum();
            acc += chain.coriolis_matrix(&mut ws, &q, &dq).sum();
            acc += chain.gravity_torque(&mut ws, &q).sum();
            acc += chain.terms_with(&mut ws, &q, &dq).m.sum();
            acc += chain.aba(&mut ws, &q, &dq, &ddq).unwrap().sum();
            acc += chain
                .forward_dynamics(&mut ws, &q, &dq, &ddq)
                .unwrap()
                .sum();
            acc += chain.friction_torque(&dq).sum();
            acc += chain.terms(&q, &dq).c.sum();
            acc += chain.mass_matrix(&q).sum();
            acc += chain.kinetic_energy(&mut ws, &q, &dq) + chain.potential_energy(&mut ws, &q);
            let d = chain.aba_derivatives(&mut dws, &q, &dq, &ddq, 0.1);
            acc += d.ddq_dq.sum() + d.ddq_ddq.sum() + d.minv.sum();
            acc += chain.rnea_derivatives(&mut dws, &q, &dq, &ddq).0.sum();
            acc += chain
                .plant_forward_dynamics(&mut ws, &q, &dq, &ddq, 0.1)
                .unwrap()
                .sum();
        }
        acc
    });
    assert_eq!(n, 0, "{}: {n} allocations", b.name());
}

#[test]
fn the_algorithms_allocate_nothing() {
    check::<6>(Builtin::Puma560);
    check::<7>(Builtin::Panda);
    check::<6>(Builtin::Ur5);
    check::<2>(Builtin::TwoLink);
}

#[test]
fn the_counter_sees_an_allocation() {
    // The check above can fail: parsing a description allocates.
    let (n, d) = allocations_in(|| Builtin::TwoLink.description().unwrap());
    assert!(n > 0);
    assert_eq!(d.dof(), 2);
}
