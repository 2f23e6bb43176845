//! The FMI 2.0 Model Exchange call matrix: every function that takes an instance, in every
//! reachable state of a Model Exchange instance of each model with continuous states (the
//! plants), checked against the standard's table (FMI 2.0.4, section 3.2.3), written out here
//! independently of the layer's masks. A call the table allows, with valid arguments, gives
//! fmi2OK and logs no error; any other gives fmi2Error with the function's name and "illegal
//! call sequence" logged; in every case fmi2Reset and a new initialization make the instance
//! usable again (nothing panics across the boundary).

use super::*;

/// The states of a Model Exchange instance that can be reached (fatal never is).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum MeState {
    Instantiated,
    InitMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    /// fmi2Error from an unknown value reference in continuous-time mode.
    Error,
}

const STATES: [MeState; 6] = [
    MeState::Instantiated,
    MeState::InitMode,
    MeState::EventMode,
    MeState::ContinuousTimeMode,
    MeState::Terminated,
    MeState::Error,
];

/// The table, one letter per state in the order of [`STATES`] (i, n, v: event mode, o:
/// continuous-time mode, t, e), '.' where the call is not allowed. The Co-Simulation-only
/// functions are allowed in no state of a Model Exchange instance.
const TABLE: [(&str, &str); 41] = [
    ("fmi2SetDebugLogging", "invote"),
    ("fmi2FreeInstance", "invote"),
    ("fmi2SetupExperiment", "i....."),
    ("fmi2EnterInitializationMode", "i....."),
    ("fmi2ExitInitializationMode", ".n...."),
    ("fmi2Terminate", "..vo.."),
    ("fmi2Reset", "invote"),
    ("fmi2GetReal", ".nvote"),
    ("fmi2GetInteger", ".nvote"),
    ("fmi2GetBoolean", ".nvote"),
    ("fmi2GetString", ".nvote"),
    ("fmi2SetReal", "invo.."),
    ("fmi2SetInteger", "inv..."),
    ("fmi2SetBoolean", "inv..."),
    ("fmi2SetString", "inv..."),
    ("fmi2GetFMUstate", "invote"),
    ("fmi2SetFMUstate", "invote"),
    ("fmi2FreeFMUstate", "invote"),
    ("fmi2SerializedFMUstateSize", "invote"),
    ("fmi2SerializeFMUstate", "invote"),
    ("fmi2DeSerializeFMUstate", "invote"),
    ("fmi2GetDirectionalDerivative", ".nvote"),
    ("fmi2SetRealInputDerivatives", "......"),
    ("fmi2GetRealOutputDerivatives", "......"),
    ("fmi2DoStep", "......"),
    ("fmi2CancelStep", "......"),
    ("fmi2GetStatus", "......"),
    ("fmi2GetRealStatus", "......"),
    ("fmi2GetIntegerStatus", "......"),
    ("fmi2GetBooleanStatus", "......"),
    ("fmi2GetStringStatus", "......"),
    ("fmi2EnterEventMode", "..vo.."),
    ("fmi2NewDiscreteStates", "..v..."),
    ("fmi2EnterContinuousTimeMode", "..v..."),
    ("fmi2CompletedIntegratorStep", "...o.."),
    ("fmi2SetTime", "..vo.."),
    ("fmi2SetContinuousStates", "...o.."),
    ("fmi2GetEventIndicators", ".nvote"),
    ("fmi2GetContinuousStates", ".nvote"),
    ("fmi2GetDerivatives", ".nvote"),
    ("fmi2GetNominalsOfContinuousStates", "i.vote"),
];

fn allowed(f: &str, s: MeState) -> bool {
    let row = TABLE.iter().find(|(g, _)| *g == f).expect("a row").1;
    let k = STATES.iter().position(|&t| t == s).unwrap();
    row.as_bytes()[k] != b'.'
}

type MeInst<'a> = astsmc_testkit::inst2::Inst2<'a, Recorder>;

/// A Model Exchange instance of `m`.
fn me_inst<'a>(api: &'a Api, m: &ModelEntry) -> Result<MeInst<'a>, String> {
    MeInst::with_type(
        api,
        fmi2Type_fmi2ModelExchange,
        m.guid(),
        "me-conformance",
        "file:///nonexistent",
        false,
        Recorder::default(),
    )
    .map_err(|_| "fmi2Instantiate(fmi2ModelExchange) gave NULL".to_string())
}

fn to_continuous_time(i: &mut MeInst) -> Result<(), String> {
    let steps = [
        ("setup", i.setup(None)),
        ("enter", i.enter()),
        ("exit", i.exit()),
        ("newDiscreteStates", i.new_discrete_states().0),
        ("enterContinuousTimeMode", i.enter_continuous_time_mode()),
    ];
    match steps.iter().find(|(_, s)| *s != OK) {
        None => Ok(()),
        Some((what, s)) => Err(format!("{what} gave {s}")),
    }
}

/// A new instance driven to `s`, each call checked.
fn reach<'a>(api: &'a Api, m: &ModelEntry, s: MeState) -> Result<MeInst<'a>, String> {
    let mut i = me_inst(api, m)?;
    let ok = |what: &str, st: fmi2Status| match st {
        OK => Ok(()),
        _ => Err(format!("driving to {s:?}: {what} gave {st}")),
    };
    match s {
        MeState::Instantiated => {}
        MeState::InitMode => {
            ok("setup", i.setup(None))?;
            ok("enter", i.enter())?;
        }
        MeState::EventMode => {
            ok("setup", i.setup(None))?;
            ok("enter", i.enter())?;
            ok("exit", i.exit())?;
        }
        MeState::ContinuousTimeMode | MeState::Terminated | MeState::Error => {
            to_continuous_time(&mut i)?;
            match s {
                MeState::Terminated => ok("terminate", i.terminate())?,
                MeState::Error => {
                    let st = i.get_real(&[m.variables().len() as u32]).0;
                    if st != ERROR {
                        return Err(format!("an unknown value reference gave {st}"));
                    }
                }
                _ => {}
            }
        }
    }
    Ok(i)
}

/// Calls `f` with valid arguments (empty value-reference lists for the getters and setters,
/// the state vector's length for the Model Exchange functions).
fn call(i: &mut MeInst, m: &ModelEntry, f: &str) -> fmi2Status {
    let nx = m
        .variables()
        .iter()
        .filter(|d| d.derivative.is_some())
        .count();
    let der = m
        .variables()
        .iter()
        .position(|d| d.derivative.is_some_and(|e| e.equals.is_none()))
        .unwrap() as u32;
    let tau = reals(m, Causality::Input)[0];
    let mut x = vec![0.0; nx];
    let c = i.c;
    let api = i.api;
    let none: [u32; 0] = [];
    let (mut r, mut n) = ([0.0f64; 1], [0i32; 1]);
    let mut s: fmi2String = null();
    let mut st: fmi2FMUstate = null_mut();
    let mut sz = 0usize;
    let mut stat: fmi2Status = 0;
    // SAFETY: a live instance of this library; every pointer is valid for its count.
    unsafe {
        match f {
            "fmi2SetDebugLogging" => (api.set_debug_logging)(c, 1, 0, null()),
            "fmi2FreeInstance" => {
                i.free();
                OK
            }
            "fmi2SetupExperiment" => i.setup(None),
            "fmi2EnterInitializationMode" => i.enter(),
            "fmi2ExitInitializationMode" => i.exit(),
            "fmi2Terminate" => i.terminate(),
            "fmi2Reset" => i.reset(),
            "fmi2GetReal" => (api.get_real)(c, none.as_ptr(), 0, r.as_mut_ptr()),
            "fmi2GetInteger" => (api.get_integer)(c, none.as_ptr(), 0, n.as_mut_ptr()),
            "fmi2GetBoolean" => (api.get_boolean)(c, none.as_ptr(), 0, n.as_mut_ptr()),
            "fmi2GetString" => (api.get_string)(c, none.as_ptr(), 0, &mut s),
            "fmi2SetReal" => (api.set_real)(c, [tau].as_ptr(), 1, [0.5].as_ptr()),
            "fmi2SetInteger" => (api.set_integer)(c, none.as_ptr(), 0, n.as_ptr()),
            "fmi2SetBoolean" => (api.set_boolean)(c, none.as_ptr(), 0, n.as_ptr()),
            "fmi2SetString" => (api.set_string)(c, none.as_ptr(), 0, &s),
            "fmi2GetFMUstate" => {
                let got = (api.get_fmu_state)(c, &mut st);
                if got == OK {
                    (api.free_fmu_state)(c, &mut st);
                }
                got
            }
            "fmi2SetFMUstate"
            | "fmi2FreeFMUstate"
            | "fmi2SerializedFMUstateSize"
            | "fmi2SerializeFMUstate" => {
                // A state taken now (where that is allowed: the same states as the call).
                let got = (api.get_fmu_state)(c, &mut st);
                if got != OK {
                    return got;
                }
                let s2 = match f {
                    "fmi2SetFMUstate" => (api.set_fmu_state)(c, st),
                    "fmi2FreeFMUstate" => (api.free_fmu_state)(c, &mut st),
                    "fmi2SerializedFMUstateSize" => (api.serialized_size)(c, st, &mut sz),
                    _ => {
                        let _ = (api.serialized_size)(c, st, &mut sz);
                        let mut buf = vec![0u8; sz];
                        (api.serialize)(c, st, buf.as_mut_ptr().cast(), sz)
                    }
                };
                if !st.is_null() {
                    (api.free_fmu_state)(c, &mut st);
                }
                s2
            }
            "fmi2DeSerializeFMUstate" => {
                let got = (api.get_fmu_state)(c, &mut st);
                if got != OK {
                    return got;
                }
                let _ = (api.serialized_size)(c, st, &mut sz);
                let mut buf = vec![0u8; sz];
                let _ = (api.serialize)(c, st, buf.as_mut_ptr().cast(), sz);
                (api.free_fmu_state)(c, &mut st);
                let got = (api.deserialize)(c, buf.as_ptr().cast(), sz, &mut st);
                if !st.is_null() {
                    (api.free_fmu_state)(c, &mut st);
                }
                got
            }
            "fmi2GetDirectionalDerivative" => i.directional(&[der], &[tau], &[1.0], &mut r),
            "fmi2SetRealInputDerivatives" => {
                (api.set_real_input_derivatives)(c, [tau].as_ptr(), 1, [1].as_ptr(), r.as_ptr())
            }
            "fmi2GetRealOutputDerivatives" => (api.get_real_output_derivatives)(
                c,
                [0u32].as_ptr(),
                1,
                [1].as_ptr(),
                r.as_mut_ptr(),
            ),
            "fmi2DoStep" => (api.do_step)(c, 0.0, H, 1),
            "fmi2CancelStep" => (api.cancel_step)(c),
            "fmi2GetStatus" => (api.get_status)(c, fmi2StatusKind_fmi2DoStepStatus, &mut stat),
            "fmi2GetRealStatus" => {
                (api.get_real_status)(c, fmi2StatusKind_fmi2LastSuccessfulTime, r.as_mut_ptr())
            }
            "fmi2GetIntegerStatus" => {
                (api.get_integer_status)(c, fmi2StatusKind_fmi2DoStepStatus, n.as_mut_ptr())
            }
            "fmi2GetBooleanStatus" => {
                (api.get_boolean_status)(c, fmi2StatusKind_fmi2Terminated, n.as_mut_ptr())
            }
            "fmi2GetStringStatus" => {
                (api.get_string_status)(c, fmi2StatusKind_fmi2PendingStatus, &mut s)
            }
            "fmi2EnterEventMode" => i.enter_event_mode(),
            "fmi2NewDiscreteStates" => i.new_discrete_states().0,
            "fmi2EnterContinuousTimeMode" => i.enter_continuous_time_mode(),
            "fmi2CompletedIntegratorStep" => i.completed_integrator_step().0,
            "fmi2SetTime" => i.set_time(0.25),
            "fmi2SetContinuousStates" => {
                x.iter_mut()
                    .enumerate()
                    .for_each(|(k, v)| *v = 0.1 * k as f64);
                i.set_states(&x)
            }
            "fmi2GetEventIndicators" => i.get_event_indicators(&mut []),
            "fmi2GetContinuousStates" => i.get_states(&mut x),
            "fmi2GetDerivatives" => i.get_derivatives(&mut x),
            "fmi2GetNominalsOfContinuousStates" => i.get_nominals(&mut x),
            _ => unreachable!("{f}"),
        }
    }
}

/// Reset and a new initialization into continuous-time mode, then one evaluation.
fn recovers(i: &mut MeInst, m: &ModelEntry) -> Result<(), String> {
    if i.c.is_null() {
        return Ok(());
    }
    if i.reset() != OK {
        return Err("fmi2Reset failed".into());
    }
    to_continuous_time(i).map_err(|e| format!("not usable after reset: {e}"))?;
    let nx = m
        .variables()
        .iter()
        .filter(|d| d.derivative.is_some())
        .count();
    let mut dx = vec![f64::NAN; nx];
    match i.get_derivatives(&mut dx) {
        OK if dx.iter().all(|v| v.is_finite()) => Ok(()),
        st => Err(format!("fmi2GetDerivatives after reset gave {st}: {dx:?}")),
    }
}

#[test]
fn every_function_in_every_model_exchange_state_follows_the_standard_table() {
    // The table covers every exported function that takes an instance.
    let names: Vec<&str> = TABLE.iter().map(|(f, _)| *f).collect();
    let takes_instance: Vec<&str> = SYMBOLS
        .iter()
        .copied()
        .filter(|f| {
            !matches!(
                *f,
                "fmi2GetTypesPlatform" | "fmi2GetVersion" | "fmi2Instantiate"
            )
        })
        .collect();
    assert_eq!(names, takes_instance);
    let mut models = 0;
    per_model("me-state-matrix", load, |cases, m, api| {
        if !matrix::has_continuous_states(m) {
            return;
        }
        models += 1;
        for s in STATES {
            for (f, _) in TABLE {
                cases.case(format!("{} ME {s:?}: {f}", m.identifier), |c| {
                    let mut i = match reach(&api, m, s) {
                        Ok(i) => i,
                        Err(e) => return c.errs.push(e),
                    };
                    let before = i.n_recs();
                    let got = call(&mut i, m, f);
                    let want = if allowed(f, s) { OK } else { ERROR };
                    c.status(got, want, f);
                    if got == ERROR && !i.c.is_null() {
                        let mut words = vec![f];
                        if !allowed(f, s) {
                            words.push("illegal call sequence");
                        }
                        c.expect(i.logged_error(before, &words), || {
                            format!("no error logged naming {words:?}: {:?}", i.last_message())
                        });
                    }
                    if got == OK && !i.c.is_null() {
                        c.expect(!i.logged_status_since(before, ERROR), || {
                            format!("an error was logged: {:?}", i.last_message())
                        });
                    }
                    c.result(recovers(&mut i, m));
                });
            }
        }
    });
    assert!(models > 0, "no model with continuous states");
}
