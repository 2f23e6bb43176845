//! Threads, determinism and rollback, for every FMU in `dist/` (loaded with the `fmi` crate,
//! as a Rust importer would; a missing FMU fails):
//! - 8 instances on 8 threads give bit-identical results to the same 8 runs one after another;
//! - the same run twice is bit-identical;
//! - get the FMU state at t1, run to t2, set it back, run to t2 again: bit-identical; the same
//!   through serialized bytes restored into another instance on another thread.
//!
//! Measurement noise is switched on (every parameter whose name starts with `noise_` gets a
//! non-zero amplitude, and a `seed` parameter differs per run) so that the random generator
//! is part of what must be reproduced and restored. The eight runs differ (seed, input
//! amplitudes), so that an instance reading another's data would show.

use astsmc_fmu::fmi::model::{Causality, VarType};
use astsmc_testkit::{ModelEntry, models, reals, vrs_where as vrs};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::FmiStatus;

const H: f64 = 1e-3;
const STEPS: usize = 400;
const THREADS: usize = 8;

fn import(m: &ModelEntry) -> Fmi2Import {
    astsmc_testkit::import(m.identifier)
}

/// One communication point: every Real output, as bits, and every Boolean output.
type Sample = Vec<u64>;

/// The run's parameters: noise on, seed `k`, and the first Real parameter scaled by
/// 1 + k/100 (so that runs differ also for a model without inputs or noise).
fn configure(inst: &mut InstanceCS, m: &ModelEntry, k: usize) {
    if let Some(vr) = m
        .variables()
        .iter()
        .position(|d| d.causality == Causality::Parameter && d.ty == VarType::Real)
    {
        let x = m.variables()[vr].start.unwrap_or(0.0) * (1.0 + k as f64 / 100.0);
        inst.set_real(&[vr as u32], &[x]).expect("first parameter");
    }
    for (vr, d) in m.variables().iter().enumerate() {
        if d.causality != Causality::Parameter {
            continue;
        }
        if d.name.starts_with("noise_") && d.ty == VarType::Real {
            inst.set_real(&[vr as u32], &[1e-3])
                .expect("noise amplitude");
        }
        if d.name == "seed" && d.ty == VarType::Integer {
            inst.set_integer(&[vr as u32], &[1000 + k as i32])
                .expect("seed");
        }
    }
}

fn start(imp: &Fmi2Import, m: &ModelEntry, k: usize) -> InstanceCS {
    let mut inst = imp
        .instantiate_cs(&format!("run{k}"), false, false)
        .expect("instantiate");
    configure(&mut inst, m, k);
    inst.setup_experiment(None, 0.0, None).expect("setup");
    inst.enter_initialization_mode().expect("enter");
    inst.exit_initialization_mode().expect("exit");
    inst
}

/// Sets run `k`'s inputs for communication point `n`, steps, and samples the outputs.
fn step(inst: &mut InstanceCS, m: &ModelEntry, k: usize, n: usize) -> Sample {
    let t = n as f64 * H;
    let ins = reals(m, Causality::Input);
    let u: Vec<f64> = (0..ins.len())
        .map(|j| 0.05 * (k + 1) as f64 * ((j + 1) as f64 * 3.0 * t).sin())
        .collect();
    inst.set_real(&ins, &u).expect("inputs");
    inst.do_step(t, H, true).expect("step");
    let outs = reals(m, Causality::Output);
    let mut y = vec![0.0; outs.len()];
    inst.get_real(&outs, &mut y).expect("outputs");
    let bools = vrs(m, |d| {
        d.causality == Causality::Output && d.ty == VarType::Boolean
    });
    let mut b = vec![0; bools.len()];
    inst.get_boolean(&bools, &mut b).expect("boolean outputs");
    assert!(y.iter().all(|x| x.is_finite()), "{}: {y:?}", m.identifier);
    y.iter()
        .map(|x| x.to_bits())
        .chain(b.iter().map(|&x| x as u64))
        .collect()
}

fn run(imp: &Fmi2Import, m: &ModelEntry, k: usize) -> Vec<Sample> {
    let mut inst = start(imp, m, k);
    (0..STEPS).map(|n| step(&mut inst, m, k, n)).collect()
}

#[test]
fn eight_threads_match_eight_sequential_runs_bit_for_bit() {
    let mut checks = 0;
    for m in models() {
        let imp = import(m);
        let seq: Vec<_> = (0..THREADS).map(|k| run(&imp, m, k)).collect();
        // The runs differ from each other, so a mix-up between instances would show.
        for k in 1..THREADS {
            assert_ne!(seq[0], seq[k], "{}: runs 0 and {k} are equal", m.identifier);
        }
        let par: Vec<_> = std::thread::scope(|s| {
            let hs: Vec<_> = (0..THREADS)
                .map(|k| {
                    let imp = &imp;
                    s.spawn(move || run(imp, m, k))
                })
                .collect();
            hs.into_iter().map(|h| h.join().expect("thread")).collect()
        });
        for k in 0..THREADS {
            assert!(
                seq[k] == par[k],
                "{}: run {k} on a thread differs from the sequential run",
                m.identifier
            );
            checks += 1;
        }
        // Same run twice (a third time, after the threads).
        assert!(
            run(&imp, m, 3) == seq[3],
            "{}: a repeated run differs",
            m.identifier
        );
        checks += 1;
    }
    println!("threads/determinism: {checks} bit-identical comparisons of {STEPS} steps");
    assert_eq!(checks, models().len() * (THREADS + 1));
}

#[test]
fn rollback_to_a_saved_state_repeats_bit_for_bit_with_noise() {
    const T1: usize = 150;
    let mut checks = 0;
    for m in models() {
        let imp = import(m);
        let k = 5;
        let mut inst = start(&imp, m, k);
        for n in 0..T1 {
            step(&mut inst, m, k, n);
        }
        let saved = inst.get_fmu_state().expect("get state");
        let bytes = inst.serialize_fmu_state(&saved).expect("serialize");
        let first: Vec<Sample> = (T1..STEPS).map(|n| step(&mut inst, m, k, n)).collect();
        // The state is not just the start: the continuation differs from a fresh run's.
        assert!(
            first[0] != run(&imp, m, k)[0],
            "{}: state at t1 looks like t = 0",
            m.identifier
        );

        // Rolled back in the same instance, twice.
        for _ in 0..2 {
            inst.set_fmu_state(&saved).ok().expect("set state");
            let again: Vec<Sample> = (T1..STEPS).map(|n| step(&mut inst, m, k, n)).collect();
            assert!(first == again, "{}: rollback diverges", m.identifier);
            checks += 1;
        }

        // The bytes, restored into another instance on another thread.
        let other: Vec<Sample> = std::thread::scope(|s| {
            s.spawn(|| {
                let mut o = start(&imp, m, 0);
                let st = o.deserialize_fmu_state(&bytes).expect("deserialize");
                o.set_fmu_state(&st).ok().expect("set deserialized state");
                (T1..STEPS).map(|n| step(&mut o, m, k, n)).collect()
            })
            .join()
            .expect("thread")
        });
        assert!(first == other, "{}: restored bytes diverge", m.identifier);
        checks += 1;

        // A full reset then the same run reproduces the original from t = 0.
        inst.reset().expect("reset");
        configure(&mut inst, m, k);
        inst.setup_experiment(None, 0.0, None).expect("setup");
        inst.enter_initialization_mode().expect("enter");
        inst.exit_initialization_mode().expect("exit");
        let after_reset: Vec<Sample> = (0..STEPS).map(|n| step(&mut inst, m, k, n)).collect();
        assert!(
            after_reset == run(&imp, m, k),
            "{}: run after reset differs",
            m.identifier
        );
        checks += 1;
    }
    println!("threads/rollback: {checks} bit-identical continuations");
    assert_eq!(checks, models().len() * 4);
}
