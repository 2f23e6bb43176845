//! Cost of one control update (2 joints) per law: `output` (the torque at a communication
//! point: one nominal-model evaluation, the law and the saturation) and `output + advance`
//! (plus the forward-Euler step of the internal state).
//!
//!     cargo bench --bench control_update
//!
//! Inputs and states are those of the pure-Rust closed loop of scenario 5.2 (5.4 for the
//! saturating cases) at 64 communication points spread over the run, visited in turn, so the
//! branches of the surface and of the adaptive law are taken as in a real run.

use std::hint::black_box;

use astsmc_fmu::closed_loop::{ClosedLoop, LoopSpec};
use astsmc_fmu::control::{ChiForm, Controller, Inputs, Law, State};
use astsmc_fmu::dynamics::TwoLinkArm;
use criterion::{BatchSize, Criterion, criterion_group, criterion_main};

type Ctrl = Controller<2, TwoLinkArm>;

/// 64 (inputs, state) pairs from the closed loop of `spec`, every `spec.steps / 64` steps.
fn samples(spec: &LoopSpec) -> (Ctrl, Vec<(Inputs<2>, State<2>)>) {
    let mut lp = ClosedLoop::new(spec).unwrap();
    let every = spec.steps / 64;
    let mut out = Vec::with_capacity(64);
    for k in 0..64 * every {
        if k % every == 0 {
            out.push((lp.inputs(), *lp.controller.state()));
        }
        lp.step().unwrap();
    }
    (lp.controller.clone(), out)
}

fn cases() -> Vec<(String, LoopSpec)> {
    let mut v: Vec<(String, LoopSpec)> = Law::ALL
        .iter()
        .map(|&law| (format!("{} (5.2)", law.name()), LoopSpec::paper_5_2(law)))
        .collect();
    for form in [ChiForm::Printed, ChiForm::M0Scaled] {
        let mut s = LoopSpec::paper_5_4(Law::Astsmcsc);
        s.controller.comp.form = form;
        s.steps = 4000; // the first 4 s, where it saturates
        v.push((format!("ASTSMCSC {form:?} (5.4, saturating)"), s));
    }
    v
}

fn bench(c: &mut Criterion) {
    for (name, spec) in cases() {
        let (ctrl, points) = samples(&spec);
        let h = spec.h;
        let mut g = c.benchmark_group(format!("control_update/{name}"));
        // `output` is pure: evaluate at each sample's state.
        let ctrls: Vec<Ctrl> = points
            .iter()
            .map(|(_, x)| {
                let mut c = ctrl.clone();
                c.set_state(*x).unwrap();
                c
            })
            .collect();
        let mut i = 0;
        g.bench_function("output", |b| {
            b.iter(|| {
                i = (i + 1) & 63; // a mask, not `%`: a division would cost as much as the law
                // By reference: copying the whole Output out would be timed too.
                let out = ctrls[i].output(black_box(&points[i].0));
                black_box(&out);
            })
        });
        let mut j = 0;
        g.bench_function("output+advance", |b| {
            b.iter_batched_ref(
                || {
                    j = (j + 1) & 63;
                    (ctrls[j].clone(), points[j].0)
                },
                |(c, inp)| {
                    let out = c.output(inp);
                    c.advance(&out, h).unwrap();
                    black_box(c.state().l)
                },
                BatchSize::SmallInput,
            )
        });
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
