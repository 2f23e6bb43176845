//! The robot FMUs of `dist/<Robot>/`, through the C API as importers see them: each imports
//! with the `fmi` crate and runs its life cycle at the robot's joint count; an FMU whose
//! description was edited after packaging, or that lost it, is refused at `fmi2Instantiate`
//! (NULL, with the reason logged), never run as another model than its XML declares.
//!
//! Needs `./build-fmu.sh` first (`./test.sh` runs it).

use astsmc_testkit::inst2::Inst2;
use astsmc_testkit::{Api, Recorder, import, shared_lib};
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::{FmiImport, FmiStatus};

/// The shipped robots: folder in dist/, joint count and plant identifier.
const ROBOTS: [(&str, usize, &str); 3] = [
    ("Puma560", 6, "Puma560Arm"),
    ("Panda", 7, "PandaArm"),
    ("UR5", 6, "UR5Arm"),
];

/// The Real inputs and the Real outputs of an FMU.
fn real_io(imp: &fmi::fmi2::import::Fmi2Import) -> (Vec<u32>, Vec<u32>) {
    use fmi::schema::fmi2::{Causality, ScalarVariableElement};
    let vars = &imp.model_description().model_variables.variables;
    let of = |c: Causality| {
        vars.iter()
            .filter(|v| v.causality == c && matches!(v.elem, ScalarVariableElement::Real(_)))
            .map(|v| v.value_reference)
            .collect::<Vec<u32>>()
    };
    (of(Causality::Input), of(Causality::Output))
}

#[test]
fn a_saved_robot_state_continues_bit_for_bit_also_through_bytes_into_another_instance() {
    for (robot, _, arm) in ROBOTS {
        for id in [arm, "SlidingModeController"] {
            let imp = import(&format!("{robot}/{id}"));
            let (ins, outs) = real_io(&imp);
            let start = |name: &str| {
                let mut inst = imp.instantiate_cs(name, false, false).expect("instantiate");
                inst.setup_experiment(None, 0.0, None).expect("setup");
                inst.enter_initialization_mode().expect("enter");
                inst.exit_initialization_mode().expect("exit");
                inst
            };
            let steps = |inst: &mut fmi::fmi2::instance::InstanceCS, from: usize| {
                let mut y = vec![0.0; outs.len()];
                (from..from + 100)
                    .map(|k| {
                        let t = k as f64 * 1e-3;
                        let u: Vec<f64> = (0..ins.len())
                            .map(|i| 0.2 * ((i + 1) as f64 * t).sin())
                            .collect();
                        inst.set_real(&ins, &u).expect("set");
                        inst.do_step(t, 1e-3, true).expect("step");
                        inst.get_real(&outs, &mut y).expect("get");
                        y.clone()
                    })
                    .collect::<Vec<_>>()
            };
            let mut inst = start("a");
            steps(&mut inst, 0);
            let saved = inst.get_fmu_state().expect("get state");
            let bytes = inst.serialize_fmu_state(&saved).expect("serialize");
            let first = steps(&mut inst, 100);
            inst.set_fmu_state(&saved).ok().expect("set state");
            assert_eq!(first, steps(&mut inst, 100), "{robot}/{id}: restored");
            let mut other = start("b");
            let restored = other.deserialize_fmu_state(&bytes).expect("deserialize");
            other
                .set_fmu_state(&restored)
                .ok()
                .expect("set deserialized");
            assert_eq!(first, steps(&mut other, 100), "{robot}/{id}: deserialized");
        }
    }
}

/// Name, value reference and whether it is a Real output, of every variable.
fn names(imp: &fmi::fmi2::import::Fmi2Import) -> Vec<(String, u32, bool)> {
    use fmi::schema::fmi2::{Causality, ScalarVariableElement};
    imp.model_description()
        .model_variables
        .variables
        .iter()
        .map(|v| {
            let real_output = v.causality == Causality::Output
                && matches!(v.elem, ScalarVariableElement::Real(_));
            (v.name.clone(), v.value_reference, real_output)
        })
        .collect()
}

#[test]
fn each_robot_fmu_declares_its_joints_and_runs_its_life_cycle() {
    for (robot, n, arm) in ROBOTS {
        for id in [arm, "SlidingModeController", "JointTrajectory"] {
            let imp = import(&format!("{robot}/{id}"));
            let vars = names(&imp);
            let per_joint = match id {
                "JointTrajectory" => "q_ref[",
                "SlidingModeController" => "tau[",
                _ => "q_true[",
            };
            let count = vars
                .iter()
                .filter(|(name, ..)| name.starts_with(per_joint))
                .count();
            assert_eq!(count, n, "{robot}/{id}: {per_joint}...] elements");
            let outs: Vec<u32> = vars
                .iter()
                .filter(|(_, _, real_output)| *real_output)
                .map(|(_, vr, _)| *vr)
                .collect();
            let run = |imp: &fmi::fmi2::import::Fmi2Import| {
                let mut inst = imp.instantiate_cs("r", false, false).expect("instantiate");
                inst.setup_experiment(None, 0.0, None).expect("setup");
                inst.enter_initialization_mode().expect("enter");
                inst.exit_initialization_mode().expect("exit");
                let mut y = vec![0.0; outs.len()];
                let mut all = Vec::new();
                for k in 0..50 {
                    inst.do_step(k as f64 * 1e-3, 1e-3, true).expect("step");
                    inst.get_real(&outs, &mut y).expect("get");
                    assert!(y.iter().all(|x| x.is_finite()), "{robot}/{id}: {y:?}");
                    all.push(y.clone());
                }
                all
            };
            // Two instances of one import give the same run: nothing is shared between them.
            assert_eq!(run(&imp), run(&imp), "{robot}/{id}");
        }
    }
}

/// `fmi2Instantiate` of the extracted FMU `fmu` (dist-relative) after `edit` has changed its
/// extracted files: the instance pointer (null or not) and the logged messages.
fn instantiate_after(fmu: &str, id: &str, edit: impl FnOnce(&std::path::Path)) -> (bool, String) {
    let imp = import(fmu);
    let guid = imp.model_description().guid.clone();
    let resources = imp.archive_path().join("resources");
    edit(&resources);
    let api = Api::open(&shared_lib(&imp, id));
    let uri = format!("file://{}", resources.display());
    let (ok, records) = match Inst2::with(&api, &guid, "robot", &uri, false, Recorder::default()) {
        Ok(mut inst) => {
            inst.free();
            (true, inst.recs())
        }
        Err(sink) => (false, sink.records()),
    };
    let text: Vec<String> = records.into_iter().filter_map(|r| r.message).collect();
    (ok, text.join("\n"))
}

#[test]
fn an_unchanged_fmu_instantiates_and_an_edited_or_missing_description_is_refused() {
    let fmu = "Panda/SlidingModeController";
    let id = "SlidingModeController";
    let (ok, log) = instantiate_after(fmu, id, |_| {});
    assert!(ok, "the FMU as built must instantiate: {log}");

    let (ok, log) = instantiate_after(fmu, id, |r| {
        let p = r.join("panda.dh");
        let text = std::fs::read_to_string(&p).unwrap();
        std::fs::write(&p, text.replacen("effort=87", "effort=88", 1)).unwrap();
    });
    assert!(
        !ok && log.contains("changed after the FMU was built"),
        "{log}"
    );

    let (ok, log) = instantiate_after(fmu, id, |r| {
        std::fs::write(
            r.join("panda.dh"),
            "convention standard\njoint j1 revolute a=0 alpha=0 d=0 theta=0 mass=0",
        )
        .unwrap();
    });
    assert!(
        !ok && log.contains("panda.dh") && log.contains("mass"),
        "{log}"
    );

    let (ok, log) = instantiate_after(fmu, id, |r| {
        std::fs::remove_file(r.join("panda.dh")).unwrap();
    });
    assert!(!ok && log.contains("cannot read"), "{log}");

    let (ok, log) = instantiate_after(fmu, id, |r| {
        std::fs::remove_file(r.join("astsmc-model.cfg")).unwrap();
    });
    assert!(!ok && log.contains("matches no built-in model"), "{log}");
}
