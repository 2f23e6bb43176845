//! Cost of one 1 ms communication step of the n-joint plant (`plant::robot::RobotPlant`)
//! for the PUMA 560 (N = 6) and the Panda (N = 7), with the description's armature and
//! friction and the paper-style disturbance, for RK4 at the 2-link plant's default step (1e-4 s:
//! 10 sub-steps, 40 ABA calls), dopri54 at `Integrator::dopri_default` and at the robot plants'
//! default (`ROBOT_INTEGRATOR_DEFAULT`). Printed before the timings: each
//! integrator's accuracy over 1 s against RK4 at a 1 µs step, for docs/robots.md.
//!
//!     cargo bench --bench robot_plant

use std::hint::black_box;

use astsmc_fmu::dynamics::rigid_body::{Chain, Workspace};
use astsmc_fmu::plant::Integrator;
use astsmc_fmu::plant::robot::{
    ROBOT_INTEGRATOR_DEFAULT, RobotPlant, RobotPlantParams, plant_chain, plant_defaults,
};
use astsmc_fmu::robots::Builtin;
use astsmc_testkit::timing::restarting;
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::SVector;

const H: f64 = 1e-3;

fn configs() -> [(&'static str, Integrator); 3] {
    [
        ("rk4 max_step 1e-4 (2-link default)", Integrator::default()),
        ("dopri54 rtol 1e-8", Integrator::dopri_default()),
        (
            "dopri54 rtol 3e-9 (robot default)",
            ROBOT_INTEGRATOR_DEFAULT,
        ),
    ]
}

fn chain<const N: usize>(b: Builtin) -> Chain<N> {
    let d = b.description().unwrap();
    let (a, v, c) = plant_defaults::<N>(&d).unwrap();
    plant_chain(&d, &a, &v, &c, 0.0, [0.0; 3]).unwrap()
}

/// The plant at rest at a bent posture, and the open-loop torque: gravity held at that
/// posture plus a sinusoid of 10 % of each effort limit, so that the arm moves.
#[allow(clippy::type_complexity)]
fn setup<const N: usize, const D: usize>(
    b: Builtin,
    integrator: Integrator,
) -> (RobotPlant<N, D>, Box<dyn Fn(f64) -> SVector<f64, N>>) {
    let chain = chain::<N>(b);
    let q0: [f64; N] = core::array::from_fn(|i| 0.3 - 0.1 * i as f64);
    let hold = chain.gravity_torque(&mut Workspace::default(), &SVector::from(q0));
    let limits = chain.effort_limits();
    let params = RobotPlantParams {
        q0,
        integrator,
        ..RobotPlantParams::for_chain(&chain)
    };
    let plant = RobotPlant::new(chain, params, 0.0).unwrap();
    let torque = move |t: f64| {
        SVector::<f64, N>::from_fn(|i, _| hold[i] + 0.1 * limits[i] * (2.0 * t + i as f64).sin())
    };
    (plant, Box::new(torque))
}

/// True (q, q̇) at every communication point over 1 s.
fn trajectory<const N: usize, const D: usize>(
    b: Builtin,
    integrator: Integrator,
) -> Vec<[SVector<f64, N>; 2]> {
    let (mut plant, torque) = setup::<N, D>(b, integrator);
    (0..1000)
        .map(|k| {
            let t = k as f64 * H;
            plant.step(t, H, torque(t), SVector::zeros()).unwrap();
            [plant.q_true(), plant.dq_true()]
        })
        .collect()
}

fn accuracy<const N: usize, const D: usize>(b: Builtin) {
    let reference = trajectory::<N, D>(b, Integrator::Rk4 { max_step: 1e-6 });
    println!(
        "{}: accuracy over 1 s, 1 ms steps, vs RK4 at 1e-6 s:",
        b.name()
    );
    for (name, integ) in configs() {
        let x = trajectory::<N, D>(b, integ);
        let (mut eq, mut edq) = (0.0f64, 0.0f64);
        for (a, r) in x.iter().zip(&reference) {
            eq = eq.max((a[0] - r[0]).abs().max());
            edq = edq.max((a[1] - r[1]).abs().max());
        }
        println!("  {name:<30} max|dq| {eq:.3e} rad, max|ddq| {edq:.3e} rad/s");
    }
}

fn bench_robot<const N: usize, const D: usize>(c: &mut Criterion, b: Builtin) {
    let mut group = c.benchmark_group(format!("robot_plant_step_1ms {}", b.name()));
    for (name, integ) in configs() {
        let (start, torque) = setup::<N, D>(b, integ);
        // Restart every 2 s of simulated time so the state stays in the range the
        // accuracy figures cover.
        let mut step = restarting(start, 2000, H, |plant, t| {
            plant
                .step(black_box(t), H, torque(t), SVector::zeros())
                .unwrap()
        });
        group.bench_function(name, |bch| bch.iter(&mut step));
    }
    group.finish();
}

fn benches(c: &mut Criterion) {
    accuracy::<6, 12>(Builtin::Puma560);
    accuracy::<7, 14>(Builtin::Panda);
    bench_robot::<6, 12>(c, Builtin::Puma560);
    bench_robot::<7, 14>(c, Builtin::Panda);
}

criterion_group!(robot_plant, benches);
criterion_main!(robot_plant);
