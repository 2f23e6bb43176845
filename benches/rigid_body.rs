//! Cost of the rigid-body algorithms for the Panda (N = 7), the PUMA 560 and the UR5 (N = 6):
//! RNEA (inverse dynamics), CRBA (mass matrix), ABA (forward dynamics) and `mass_and_bias`
//! (M and C q̇ + G, what a computed-torque law needs), one call each at a fixed random state.
//! benches/pinocchio/compare.sh sets these beside Pinocchio's (it builds this bench with
//! RUSTFLAGS="-C target-cpu=native" into target/native).
//!
//!     cargo bench --bench rigid_body

use std::hint::black_box;

use astsmc_fmu::dynamics::Manipulator;
use astsmc_fmu::dynamics::rigid_body::{Chain, Workspace};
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
    c.bench_function(&format!("{name} aba"), |bch| {
        bch.iter(|| chain.aba(&mut ws, black_box(&q), black_box(&dq), black_box(&tau)))
    });
    c.bench_function(&format!("{name} mass_and_bias"), |bch| {
        bch.iter(|| chain.mass_and_bias(black_box(&q), black_box(&dq)))
    });
}

fn benches(c: &mut Criterion) {
    bench_robot::<7>(c, Builtin::Panda);
    bench_robot::<6>(c, Builtin::Puma560);
    bench_robot::<6>(c, Builtin::Ur5);
}

criterion_group!(rigid_body, benches);
criterion_main!(rigid_body);
