//! Cost of one 1 ms communication step of the plant, for each integrator, and (printed
//! before the timings) each integrator's accuracy over 5 s against RK4 at a 1 µs step, so
//! that docs/plant.md can state the cost/accuracy trade-off.
//!
//!     cargo bench --bench plant_step

use std::hint::black_box;

use astsmc_fmu::plant::{Integrator, Plant, PlantParams};
use astsmc_testkit::timing::restarting;
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector2;

const H: f64 = 1e-3;

/// The open-loop torque of the Python cross-check (tests/python/test_plant.py).
fn torque(t: f64) -> Vector2<f64> {
    Vector2::new(15.0 + 10.0 * (2.0 * t).sin(), 4.0 + 5.0 * (3.0 * t).cos())
}

fn configs() -> Vec<(&'static str, Integrator)> {
    vec![
        ("rk4 max_step 1e-4 (default)", Integrator::default()),
        ("rk4 max_step 1e-3", Integrator::Rk4 { max_step: 1e-3 }),
        ("dopri54 rtol 1e-8 (default)", Integrator::dopri_default()),
        (
            "dopri54 rtol 1e-10",
            Integrator::DormandPrince54 {
                rtol: 1e-10,
                atol: 1e-12,
                max_step: 1e-3,
            },
        ),
    ]
}

/// True (q, q̇) at every communication point over `horizon`, with the default plant (paper
/// arm, Section 5.2 disturbance) and the total right-hand-side evaluations.
fn trajectory(integrator: Integrator, h: f64, horizon: f64) -> (Vec<[f64; 4]>, u64) {
    let mut plant = Plant::new(
        PlantParams {
            integrator,
            ..PlantParams::default()
        },
        0.0,
    )
    .unwrap();
    let n = (horizon / h).round() as usize;
    let mut out = Vec::with_capacity(n);
    let mut evals = 0;
    for k in 0..n {
        let t = k as f64 * h;
        evals += plant
            .step(t, h, torque(t), Vector2::zeros())
            .unwrap()
            .rhs_evals;
        let s = plant.state();
        out.push([s.q[0], s.q[1], s.dq[0], s.dq[1]]);
    }
    (out, evals)
}

fn accuracy_table() {
    let horizon = 5.0;
    for h in [1e-3, 1e-2] {
        let (reference, _) = trajectory(Integrator::Rk4 { max_step: 1e-6 }, h, horizon);
        println!(
            "accuracy over {horizon} s, communication step {h} s, vs RK4 at 1e-6 s (max over the run):"
        );
        println!(
            "  {:<30} {:>12} {:>14} {:>14}",
            "integrator", "evals/1ms", "max|dq| rad", "max|ddq| rad/s"
        );
        for (name, integ) in configs() {
            let (x, evals) = trajectory(integ, h, horizon);
            let (mut eq, mut edq) = (0.0f64, 0.0f64);
            for (a, b) in x.iter().zip(&reference) {
                eq = eq.max((a[0] - b[0]).abs()).max((a[1] - b[1]).abs());
                edq = edq.max((a[2] - b[2]).abs()).max((a[3] - b[3]).abs());
            }
            let per_ms = evals as f64 / (horizon / 1e-3);
            println!("  {name:<30} {per_ms:>12.2} {eq:>14.3e} {edq:>14.3e}");
        }
    }
}

fn bench(c: &mut Criterion) {
    accuracy_table();
    let mut group = c.benchmark_group("plant_step_1ms");
    for (name, integ) in configs() {
        let start = Plant::new(
            PlantParams {
                integrator: integ,
                ..PlantParams::default()
            },
            0.0,
        )
        .unwrap();
        // Restart every 20 s of simulated time so the state stays in the range the
        // accuracy table covers.
        let mut step = restarting(start, 20_000, H, |plant, t| {
            plant
                .step(black_box(t), H, torque(t), Vector2::zeros())
                .unwrap()
        });
        group.bench_function(name, |b| b.iter(&mut step));
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
