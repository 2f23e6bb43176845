//! Cost of the rigid-body algorithms for the Panda (N = 7), the PUMA 560 and the UR5 (N = 6):
//! RNEA (inverse dynamics), CRBA (mass matrix; `crba_world`, the world-frame CRBA that
//! `mass_and_bias` shares, beside it), ABA (forward dynamics), `mass_and_bias`
//! (M and C q̇ + G, what a computed-torque law needs) and the analytical derivatives of forward
//! dynamics (q̈, ∂q̈/∂q, ∂q̈/∂q̇, M⁻¹), one call each at a fixed random state.
//! benches/pinocchio/compare.sh sets these beside Pinocchio's (it builds this bench with
//! RUSTFLAGS="-C target-cpu=native" into target/native); derivatives.sh the derivatives.
//!
//!     cargo bench --bench rigid_body

use std::hint::black_box;

use astsmc_fmu::dynamics::Manipulator;
use astsmc_fmu::dynamics::rigid_body::{Chain, DerivativesWorkspace, Workspace};
use astsmc_fmu::rng::Xoshiro256;
use astsmc_fmu::robots::Builtin;
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::SVector;

fn bench_robot<const N: usize>(c: &mut Criterion, b: Builtin) {
    let chain: Chain<N> = b.description().unwrap().chain().unwrap();
    let mut r = Xoshiro256::from_seed(7);
    let mut v = || SVector::<f64, N>::from_fn(|_, _| r.uniform_symmetric(2.0));
    let (q, dq, ddq, tau) = (v(), v(), v(), v());
    let mut ws = Workspace::<N>::default();
    let name = b.name();
    c.bench_function(&format!("{name} rnea"), |bch| {
        bch.iter(|| chain.rnea(&mut ws, black_box(&q), black_box(&dq), black_box(&ddq)))
    });
    c.bench_function(&format!("{name} crba"), |bch| {
        bch.iter(|| chain.crba(&mut ws, black_box(&q)))
    });
    c.bench_function(&format!("{name} crba_world"), |bch| {
        bch.iter(|| chain.crba_world(&mut ws, black_box(&q)))
    });
    c.bench_function(&format!("{name} aba"), |bch| {
        bch.iter(|| chain.aba(&mut ws, black_box(&q), black_box(&dq), black_box(&tau)))
    });
    c.bench_function(&format!("{name} mass_and_bias"), |bch| {
        bch.iter(|| chain.mass_and_bias(black_box(&q), black_box(&dq)))
    });
    // v_s = 0: the description's friction by sign, a few flops per joint (Pinocchio's model
    // has none; the plant's tanh adds N of them).
    let mut dws = DerivativesWorkspace::<N>::default();
    c.bench_function(&format!("{name} aba derivatives"), |bch| {
        bch.iter(|| {
            chain.aba_derivatives(
                &mut dws,
                black_box(&q),
                black_box(&dq),
                black_box(&tau),
                black_box(0.0),
            )
        })
    });
}

fn benches(c: &mut Criterion) {
    bench_robot::<7>(c, Builtin::Panda);
    bench_robot::<6>(c, Builtin::Puma560);
    bench_robot::<6>(c, Builtin::Ur5);
}

criterion_group!(rigid_body, benches);
criterion_main!(rigid_body);
