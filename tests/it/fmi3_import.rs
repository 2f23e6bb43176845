//! A second FMI 3.0 importer: every built `dist/fmi3/*.fmu` through the `fmi` crate (its XML
//! parser reads our modelDescription, its bindings call our binary), over the life cycle:
//! instantiate, initialize, steps with every input set, reset and a second run that must be
//! bit-identical, terminate; the controller once more under event mode with its clock ticked
//! at every step; a model without event mode refuses `eventModeUsed`.
//!
//! Needs `./build-fmu.sh` first (`./test.sh` runs it); a missing FMU fails the test.

use astsmc_testkit::{import3, models};
use fmi::EventFlags;
use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::instance::InstanceCS;
use fmi::fmi3::schema::{AbstractVariableTrait, ArrayableVariableTrait, Causality, Dimension};
use fmi::fmi3::{CoSimulation, Common, Fmi3Model, GetSet};
use fmi::traits::FmiImport;

const H: f64 = 1e-3;

/// The Float64 variables of `causality`, as the crate's schema reads them: (value reference,
/// number of values).
fn float64s(imp: &Fmi3Import, causality: Causality) -> Vec<(u32, usize)> {
    imp.model_description()
        .model_variables
        .float64()
        .iter()
        .filter(|v| v.causality() == causality)
        .map(|v| {
            let n = v
                .dimensions()
                .iter()
                .map(|d| match d {
                    Dimension::Fixed(n) => *n as usize,
                    Dimension::Variable(_) => panic!("{}: no structural parameters", v.name()),
                })
                .product();
            (v.value_reference(), n)
        })
        .collect()
}

fn clock_vr(imp: &Fmi3Import) -> Option<u32> {
    imp.model_description()
        .model_variables
        .iter_abstract()
        .find(|v| v.name() == "sample_clock")
        .map(|v| v.value_reference())
}

/// Sets every input to a deterministic time-varying value, steps, and returns every Float64
/// output after the step. With `tick` (an instance in Event Mode at t with its clock active or
/// not yet), the sample at t is taken by the clock before the step, and the outputs at t + H
/// are read in Event Mode with the clock active there.
fn step(inst: &mut InstanceCS, imp: &Fmi3Import, t: f64, tick: Option<u32>) -> Vec<f64> {
    let ins = float64s(imp, Causality::Input);
    let vrs: Vec<u32> = ins.iter().map(|(v, _)| *v).collect();
    let n: usize = ins.iter().map(|(_, n)| n).sum();
    let vals: Vec<f64> = (0..n).map(|k| 0.1 * ((k + 1) as f64 * t).sin()).collect();
    inst.set_float64(&vrs, &vals).expect("set inputs");
    if let Some(c) = tick {
        inst.set_clock(&[c], &[true]).expect("tick");
        let mut flags = EventFlags::default();
        inst.update_discrete_states(&mut flags).expect("update");
        assert!(!flags.discrete_states_need_update && !flags.terminate_simulation);
        inst.enter_step_mode().expect("step mode");
    }
    let (mut ev, mut term, mut early, mut last) = (false, false, false, 0.0);
    inst.do_step(t, H, true, &mut ev, &mut term, &mut early, &mut last)
        .expect("step");
    assert!(
        !ev && !term && !early,
        "no event, no termination, no early return"
    );
    assert_eq!(last, t + H, "lastSuccessfulTime");
    if let Some(c) = tick {
        // The clocked outputs at t + H are read with the clock active there; its sample is
        // taken at the next call, with the inputs of t + H.
        inst.enter_event_mode().expect("event mode");
        inst.set_clock(&[c], &[true]).expect("tick");
    }
    let outs = float64s(imp, Causality::Output);
    let vrs: Vec<u32> = outs.iter().map(|(v, _)| *v).collect();
    let n: usize = outs.iter().map(|(_, n)| n).sum();
    let mut y = vec![0.0; n];
    inst.get_float64(&vrs, &mut y).expect("get outputs");
    y
}

fn run(imp: &Fmi3Import, n: usize, event_mode: bool) -> Vec<Vec<f64>> {
    let mut inst = imp
        .instantiate_cs("fmi3-import", false, false, event_mode, false, &[])
        .expect("instantiate");
    inst.enter_initialization_mode(None, 0.0, None)
        .expect("enter init");
    inst.exit_initialization_mode().expect("exit init");
    let out = (0..n)
        .map(|k| step(&mut inst, imp, k as f64 * H, None))
        .collect();
    inst.terminate().expect("terminate");
    out
}

#[test]
fn every_fmu_runs_its_life_cycle_and_a_reset_gives_the_same_run() {
    for m in models() {
        let imp = import3(m.identifier);
        let md = imp.model_description();
        assert_eq!(md.fmi_version, "3.0");
        assert_eq!(md.instantiation_token, m.guid(), "the FMI 2 GUID");
        assert!(!float64s(&imp, Causality::Output).is_empty());

        let mut inst = imp
            .instantiate_cs("fmi3-import", false, false, false, false, &[])
            .expect("instantiate");
        let mut runs = Vec::new();
        for _ in 0..2 {
            inst.enter_initialization_mode(None, 0.0, Some(1.0))
                .expect("enter init");
            inst.exit_initialization_mode().expect("exit init");
            runs.push(
                (0..50)
                    .map(|k| step(&mut inst, &imp, k as f64 * H, None))
                    .collect::<Vec<_>>(),
            );
            inst.terminate().expect("terminate");
            inst.reset().expect("reset");
        }
        assert_eq!(
            runs[0], runs[1],
            "{}: the run after fmi3Reset",
            m.identifier
        );
        assert_eq!(
            runs[0],
            run(&imp, 50, false),
            "{}: a new instance",
            m.identifier
        );
        let moved = runs[0].first() != runs[0].last();
        assert!(moved, "{}: the outputs change over the run", m.identifier);
    }
}

#[test]
fn the_controller_ticked_at_every_step_gives_the_unclocked_outputs() {
    let imp = import3("SlidingModeController");
    let clock = clock_vr(&imp).expect("the controller has a sample clock");
    let free = run(&imp, 100, false);
    let mut inst = imp
        .instantiate_cs("fmi3-import-clocked", false, false, true, false, &[])
        .expect("instantiate with eventModeUsed");
    inst.enter_initialization_mode(None, 0.0, None)
        .expect("enter init");
    inst.exit_initialization_mode()
        .expect("exit init (to Event Mode)");
    let ticked: Vec<Vec<f64>> = (0..100)
        .map(|k| step(&mut inst, &imp, k as f64 * H, Some(clock)))
        .collect();
    assert_eq!(free, ticked);
}

#[test]
fn a_model_without_event_mode_refuses_event_mode_used() {
    for id in ["TwoLinkArm", "JointTrajectory"] {
        let imp = import3(id);
        assert_eq!(clock_vr(&imp), None);
        assert!(
            imp.instantiate_cs("fmi3-import", false, false, true, false, &[])
                .is_err(),
            "{id}"
        );
    }
}
