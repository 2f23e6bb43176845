//! Loads every built `dist/*.fmu` with the `fmi` crate (as a Rust importer would) and checks
//! the life cycle: instantiate, initialize, step, get/set, reset, FMU state save/restore with
//! bit-identical continuation, serialization round trip, and instances on several threads.
//!
//! Needs `./build-fmu.sh` first (`./test.sh` runs it); a missing FMU fails the test.

use std::ops::Range;

use astsmc_fmu::fmi::model::Causality;
use astsmc_testkit::{ModelEntry, fmu_path, import, models, reals, vrs_where};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::FmiStatus;

fn real_outputs(m: &ModelEntry) -> Vec<u32> {
    reals(m, Causality::Output)
}

fn real_inputs(m: &ModelEntry) -> Vec<u32> {
    vrs_where(m, |d| d.causality == Causality::Input)
}

const H: f64 = 1e-3;

/// Sets a deterministic, time-varying input and steps once; returns the outputs after it.
fn step_once(inst: &mut InstanceCS, m: &ModelEntry, t: f64) -> Vec<f64> {
    let ins = real_inputs(m);
    let vals: Vec<f64> = (0..ins.len())
        .map(|k| 0.1 * ((k + 1) as f64 * t).sin())
        .collect();
    inst.set_real(&ins, &vals).expect("set inputs");
    inst.do_step(t, H, true).expect("step");
    let outs = real_outputs(m);
    let mut y = vec![0.0; outs.len()];
    inst.get_real(&outs, &mut y).expect("get outputs");
    y
}

/// Steps `ks` (step k from t = k H) and returns every output after every step.
fn steps(inst: &mut InstanceCS, m: &ModelEntry, ks: Range<usize>) -> Vec<Vec<f64>> {
    ks.map(|k| step_once(inst, m, k as f64 * H)).collect()
}

/// Sets up the experiment from t = 0 and initializes.
fn initialize(inst: &mut InstanceCS) {
    inst.setup_experiment(None, 0.0, None).expect("setup");
    inst.enter_initialization_mode().expect("enter init");
    inst.exit_initialization_mode().expect("exit init");
}

fn start(imp: &Fmi2Import, name: &str) -> InstanceCS {
    let mut inst = imp.instantiate_cs(name, false, false).expect("instantiate");
    initialize(&mut inst);
    inst
}

/// Runs `n` steps from t = 0 and returns every output after every step.
fn run(imp: &Fmi2Import, m: &ModelEntry, n: usize, name: &str) -> Vec<Vec<f64>> {
    steps(&mut start(imp, name), m, 0..n)
}

#[test]
fn every_model_is_built() {
    for m in models() {
        fmu_path(m.identifier);
    }
}

#[test]
fn life_cycle_and_reset_give_identical_runs() {
    for m in models() {
        let imp = import(m.identifier);
        let a = run(&imp, m, 200, "a");
        // Same run after fmi2Reset on one instance.
        let mut inst = start(&imp, "r");
        steps(&mut inst, m, 0..50);
        inst.reset().expect("reset");
        initialize(&mut inst);
        let b = steps(&mut inst, m, 0..200);
        assert_eq!(
            a, b,
            "{}: a reset run differs from a fresh run",
            m.identifier
        );
        assert!(
            a.iter().flatten().all(|x| x.is_finite()),
            "{}: non-finite output",
            m.identifier
        );
        assert_eq!(inst.last_successful_time().expect("time"), 200.0 * H);
        inst.terminate().expect("terminate");
    }
}

#[test]
fn state_restore_continues_bit_identically() {
    for m in models() {
        let imp = import(m.identifier);
        let mut inst = start(&imp, "s");
        steps(&mut inst, m, 0..100);
        let saved = inst.get_fmu_state().expect("get state");
        let bytes = inst.serialize_fmu_state(&saved).expect("serialize");
        let first = steps(&mut inst, m, 100..300);

        inst.set_fmu_state(&saved).ok().expect("set state");
        let again = steps(&mut inst, m, 100..300);
        assert_eq!(first, again, "{}: restored state diverges", m.identifier);

        // Through bytes, into a second instance.
        let mut other = start(&imp, "other");
        let restored = other.deserialize_fmu_state(&bytes).expect("deserialize");
        other
            .set_fmu_state(&restored)
            .ok()
            .expect("set deserialized state");
        let third = steps(&mut other, m, 100..300);
        assert_eq!(
            first, third,
            "{}: deserialized state diverges",
            m.identifier
        );

        // Corrupted and truncated bytes are rejected.
        let mut bad = bytes.clone();
        let mid = bad.len() / 2;
        bad[mid] ^= 0x40;
        let mut fresh = start(&imp, "bad");
        assert!(
            fresh.deserialize_fmu_state(&bad).is_err(),
            "{}: corrupted state accepted",
            m.identifier
        );
        let mut fresh = start(&imp, "short");
        assert!(
            fresh
                .deserialize_fmu_state(&bytes[..bytes.len() - 3])
                .is_err(),
            "{}: truncated state accepted",
            m.identifier
        );
    }
}

#[test]
fn instances_on_threads_match_sequential_runs() {
    for m in models() {
        let imp = import(m.identifier);
        let seq: Vec<_> = (0..2)
            .map(|i| run(&imp, m, 300, &format!("seq{i}")))
            .collect();
        let par: Vec<_> = std::thread::scope(|s| {
            let hs: Vec<_> = (0..2)
                .map(|i| {
                    let imp = &imp;
                    s.spawn(move || run(imp, m, 300, &format!("par{i}")))
                })
                .collect();
            hs.into_iter().map(|h| h.join().expect("thread")).collect()
        });
        assert_eq!(seq, par, "{}: threaded runs differ", m.identifier);
    }
}

#[test]
fn wrong_calls_are_refused_and_the_instance_recovers() {
    for m in models() {
        let imp = import(m.identifier);
        let mut inst = imp.instantiate_cs("w", false, false).expect("instantiate");
        // Stepping before initialization is an illegal call sequence.
        assert!(inst.do_step(0.0, H, true).is_err());
        // After an error only reset (or free) leads on.
        assert!(inst.setup_experiment(None, 0.0, None).is_err());
        inst.reset().expect("reset after error");
        let mut inst = start(&imp, "w2");
        assert!(
            inst.do_step(0.0, -1.0, true).is_err(),
            "negative step accepted"
        );
        inst.reset().expect("reset");
        let inst = start(&imp, "w3");
        assert!(
            inst.do_step(0.5, H, true).is_err(),
            "wrong communication point accepted"
        );
        let mut inst = start(&imp, "w4");
        let outs = real_outputs(m);
        assert!(
            inst.set_real(&outs[..1], &[1.0]).is_err(),
            "output set accepted"
        );
        let mut inst = start(&imp, "w5");
        let n = m.variables().len() as u32;
        let mut y = [0.0];
        assert!(
            inst.get_real(&[n + 7], &mut y).is_err(),
            "unknown reference accepted"
        );
    }
}

#[test]
fn library_loaded_twice_under_different_paths_keeps_instances_apart() {
    for m in models() {
        // Each import extracts the archive into its own folder, so the same binary is loaded
        // from two file names into this process.
        let (a, b) = (import(m.identifier), import(m.identifier));
        let (mut ia, mut ib) = (start(&a, "a"), start(&b, "b"));
        let mut ya = Vec::new();
        let mut yb = Vec::new();
        for k in 0..100 {
            ya.push(step_once(&mut ia, m, k as f64 * H));
            yb.push(step_once(&mut ib, m, k as f64 * H));
        }
        assert_eq!(ya, yb, "{}: interleaved instances differ", m.identifier);
        assert_eq!(ya, run(&a, m, 100, "ref"), "{}", m.identifier);
    }
}
