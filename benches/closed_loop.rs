//! The pure-Rust closed loop of scenario 5.2 (src/closed_loop.rs): the whole 20 s run at
//! 1 ms (20 000 communication steps) per controller law, and its parts run alone with the
//! loop's own signals: the plant (20 000 `Plant::step` with the recorded torques), the
//! controller (20 000 `output` + `advance` with the recorded measurements and references)
//! and the reference (20 000 `Trajectory::eval`). The parts add up to the loop (less the
//! recording), so their times give each one's share.
//!
//!     cargo bench --bench closed_loop
//!
//! One iteration is a whole run (tens of ms), so the groups use flat sampling with 10
//! samples: under a minute for the five laws. Times are the thread's CPU time
//! (`CLOCK_THREAD_CPUTIME_ID`, through `iter_custom`), so that waiting for a core on a shared
//! machine is not counted. `benches/fmu_step.rs` times the same loop through the three FMUs
//! side by side with this one.

use std::hint::black_box;
use std::time::Duration;

use astsmc_fmu::closed_loop::{self, ClosedLoop, LoopSpec};
use astsmc_fmu::control::{Controller, Inputs, Law};
use astsmc_fmu::dynamics::TwoLinkArm;
use astsmc_fmu::plant::Plant;
use astsmc_testkit::timing::cpu_iters;
use criterion::{Criterion, SamplingMode, criterion_group, criterion_main};
use nalgebra::Vector2;

fn bench(c: &mut Criterion) {
    for law in Law::ALL {
        let spec = LoopSpec::paper_5_2(law);
        let rec = closed_loop::run(&spec).expect("the 5.2 loop runs");
        let n = spec.steps;
        let tau: Vec<Vector2<f64>> = rec.tau[..n].iter().map(|t| Vector2::from(*t)).collect();
        let inputs: Vec<Inputs<2>> = (0..n)
            .map(|k| {
                Inputs::from_arrays(
                    rec.q_meas[k],
                    rec.dq_meas[k],
                    rec.q_ref[k],
                    rec.dq_ref[k],
                    rec.ddq_ref[k],
                )
            })
            .collect();
        let nominal = TwoLinkArm::new(spec.nominal, spec.nominal_form);
        let ctrl0 = Controller::new(spec.controller, nominal).unwrap();

        let mut g = c.benchmark_group(format!("closed_loop_5.2_20s/{}", law.name()));
        g.sampling_mode(SamplingMode::Flat)
            .sample_size(10)
            .warm_up_time(Duration::from_millis(300))
            .measurement_time(Duration::from_secs(1));
        g.bench_function("run (records every signal)", |b| {
            b.iter_custom(|iters| cpu_iters(iters, || closed_loop::run(black_box(&spec)).unwrap()))
        });
        g.bench_function("ClosedLoop::step (no record)", |b| {
            b.iter_custom(|iters| {
                cpu_iters(iters, || {
                    let mut lp = ClosedLoop::new(black_box(&spec)).unwrap();
                    for _ in 0..n {
                        black_box(lp.step().unwrap());
                    }
                    lp.plant.q_true()
                })
            })
        });
        g.bench_function("plant alone", |b| {
            b.iter_custom(|iters| {
                cpu_iters(iters, || {
                    let mut p = Plant::new(spec.plant, 0.0).unwrap();
                    let mut t = 0.0;
                    for &tk in &tau {
                        p.step(t, spec.h, black_box(tk), Vector2::zeros()).unwrap();
                        t += spec.h;
                    }
                    p.q_true()
                })
            })
        });
        g.bench_function("controller alone", |b| {
            b.iter_custom(|iters| {
                cpu_iters(iters, || {
                    let mut ctrl = ctrl0.clone();
                    for inp in &inputs {
                        let o = ctrl.output(black_box(inp));
                        ctrl.advance(&o, spec.h).unwrap();
                    }
                    ctrl.state().l
                })
            })
        });
        g.bench_function("trajectory alone", |b| {
            b.iter_custom(|iters| {
                cpu_iters(iters, || {
                    for k in 0..n {
                        black_box(spec.trajectory.eval(black_box(k as f64 * spec.h)));
                    }
                })
            })
        });
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
