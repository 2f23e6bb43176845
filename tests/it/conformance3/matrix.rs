//! The call matrix: every function in every reachable state, checked against the
//! standard's table.

use super::*;

/// An unclocked variable of `ty` and causality, if the model has one (for valid get/set).
pub(super) fn first_var(
    m: &ModelEntry,
    ty: fn(VarType) -> bool,
    settable: bool,
) -> Option<(u32, usize, f64)> {
    let l = layout3(m);
    let vars = m.variables();
    l.variables
        .iter()
        .filter(|v| ty(v.decl.ty) && !v.clocked)
        .find(|v| !settable || v.decl.causality == Causality::Input)
        .map(|v| (v.vr, v.count, vars[v.first].start.unwrap_or(0.0)))
}

pub(super) fn is_real(t: VarType) -> bool {
    t == VarType::Real
}

/// A Float64 variable the standard lets an importer set in `s` (an input, or a parameter
/// before initialization is exited, or a tunable one after), with its start values.
pub(super) fn settable_var(m: &ModelEntry, s: St) -> (u32, Vec<f64>) {
    let l = layout3(m);
    let vars = m.variables();
    let before = matches!(s, Instantiated | InitMode);
    let v = l
        .variables
        .iter()
        .filter(|v| v.decl.ty == VarType::Real)
        .find(|v| match v.decl.causality {
            Causality::Input => true,
            Causality::Parameter => {
                before || v.decl.variability == astsmc_fmu::fmi::model::Variability::Tunable
            }
            _ => false,
        })
        .expect("a settable Float64 variable");
    (
        v.vr,
        vars[v.range()]
            .iter()
            .map(|x| x.start.unwrap_or(0.0))
            .collect(),
    )
}

/// Calls `f` with valid arguments (for the state `s` the instance is in); the status and any
/// problem noticed on the way.
pub(super) fn call(i: &mut Inst3, m: &ModelEntry, f: &str, s: St) -> (fmi3Status, Vec<String>) {
    let mut notes = Vec::new();
    let groups: [Group; 6] = [
        call_life_cycle,
        call_values,
        call_empty_values,
        call_fmu_state,
        call_clocks,
        call_other_interfaces,
    ];
    let status = groups
        .iter()
        .find_map(|g| g(i, (m, f, s), &mut notes))
        .unwrap_or_else(|| panic!("no call for {f}"));
    (status, notes)
}

/// The calls of one group of functions: None if `f` is not one of them.
type Group = fn(&mut Inst3, (&ModelEntry, &str, St), &mut Vec<String>) -> Option<fmi3Status>;

/// The life cycle: logging, the modes, stepping, termination, reset, freeing.
fn call_life_cycle(
    i: &mut Inst3,
    (m, f, s): (&ModelEntry, &str, St),
    notes: &mut Vec<String>,
) -> Option<fmi3Status> {
    let (c, api) = (i.c, i.api);
    // SAFETY (for every raw call below): `c` is a live instance of this library; every
    // pointer is null with a count of 0, or valid for its count.
    Some(unsafe {
        match f {
            "fmi3SetDebugLogging" => i.set_debug_logging(true, &[c"logAll"]),
            "fmi3FreeInstance" => {
                i.free();
                OK
            }
            "fmi3EnterInitializationMode" => i.enter_init(0.0, None),
            "fmi3ExitInitializationMode" => i.exit_init(),
            "fmi3EnterEventMode" => i.enter_event_mode(),
            "fmi3Terminate" => i.terminate(),
            "fmi3Reset" => i.reset(),
            "fmi3EnterConfigurationMode" => (api.enter_configuration_mode)(c),
            "fmi3ExitConfigurationMode" => (api.exit_configuration_mode)(c),
            "fmi3EnterStepMode" => i.enter_step_mode(),
            "fmi3DoStep" => {
                let t = match s {
                    StepMode => {
                        // From the time the instance reached (the clocked one is at 0).
                        let (st, t) = i.get_f64(&[layout3(m).time_vr], 1);
                        if st != OK {
                            notes.push("time unreadable".into());
                        }
                        t[0]
                    }
                    _ => 0.0,
                };
                let (st, o) = i.step(t, H);
                if st == OK && o.last_successful_time != t + H {
                    notes.push(format!("lastSuccessfulTime {}", o.last_successful_time));
                }
                st
            }
            "fmi3ActivateModelPartition" => (api.activate_model_partition)(c, 0, 0.0),
            _ => return None,
        }
    })
}

/// The getters and setters of the types the models have, on a variable of the type.
fn call_values(
    i: &mut Inst3,
    (m, f, s): (&ModelEntry, &str, St),
    notes: &mut Vec<String>,
) -> Option<fmi3Status> {
    let (c, api) = (i.c, i.api);
    // SAFETY (for every raw call below): `c` is a live instance of this library; every
    // pointer is null with a count of 0, or valid for its count.
    Some(unsafe {
        match f {
            "fmi3GetFloat64" => {
                let (vr, n, _) = first_var(m, is_real, false).unwrap();
                let (st, y) = i.get_f64(&[vr], n);
                if st == OK && !y.iter().all(|x| x.is_finite()) {
                    notes.push(format!("fmi3GetFloat64 gave {y:?}"));
                }
                st
            }
            "fmi3SetFloat64" => {
                let (vr, x) = settable_var(m, s);
                i.set_f64(&[vr], &x)
            }
            "fmi3GetInt64" => match first_var(m, |t| matches!(t, VarType::Enumeration(_)), false) {
                Some((vr, n, _)) => {
                    let mut v = vec![0i64; n];
                    let st = (api.get_int64)(c, &vr, 1, v.as_mut_ptr(), n);
                    if st == OK && v.iter().any(|&x| x < 1) {
                        notes.push(format!("enumeration values {v:?}"));
                    }
                    st
                }
                None => (api.get_int64)(c, null(), 0, null_mut(), 0),
            },
            "fmi3GetInt32" => match first_var(m, |t| t == VarType::Integer, false) {
                Some((vr, n, _)) => (api.get_int32)(c, &vr, 1, vec![0i32; n].as_mut_ptr(), n),
                None => (api.get_int32)(c, null(), 0, null_mut(), 0),
            },
            "fmi3GetBoolean" => match first_var(m, |t| t == VarType::Boolean, false) {
                Some((vr, n, _)) => (api.get_boolean)(c, &vr, 1, vec![false; n].as_mut_ptr(), n),
                None => (api.get_boolean)(c, null(), 0, null_mut(), 0),
            },
            _ => return None,
        }
    })
}

/// The getters and setters of the types the models do not have (`nValueReferences = 0`),
/// and the variable dependencies.
fn call_empty_values(
    i: &mut Inst3,
    (_m, f, _s): (&ModelEntry, &str, St),
    _notes: &mut Vec<String>,
) -> Option<fmi3Status> {
    let (c, api) = (i.c, i.api);
    // SAFETY (for every raw call below): `c` is a live instance of this library; every
    // pointer is null with a count of 0, or valid for its count.
    Some(unsafe {
        match f {
            "fmi3GetFloat32" => (api.get_float32)(c, null(), 0, null_mut(), 0),
            "fmi3GetInt8" => (api.get_int8)(c, null(), 0, null_mut(), 0),
            "fmi3GetUInt8" => (api.get_uint8)(c, null(), 0, null_mut(), 0),
            "fmi3GetInt16" => (api.get_int16)(c, null(), 0, null_mut(), 0),
            "fmi3GetUInt16" => (api.get_uint16)(c, null(), 0, null_mut(), 0),
            "fmi3GetUInt32" => (api.get_uint32)(c, null(), 0, null_mut(), 0),
            "fmi3GetUInt64" => (api.get_uint64)(c, null(), 0, null_mut(), 0),
            "fmi3GetString" => (api.get_string)(c, null(), 0, null_mut(), 0),
            "fmi3GetBinary" => (api.get_binary)(c, null(), 0, null_mut(), null_mut(), 0),
            "fmi3GetClock" => (api.get_clock)(c, null(), 0, null_mut()),
            "fmi3SetFloat32" => (api.set_float32)(c, null(), 0, null(), 0),
            "fmi3SetInt8" => (api.set_int8)(c, null(), 0, null(), 0),
            "fmi3SetUInt8" => (api.set_uint8)(c, null(), 0, null(), 0),
            "fmi3SetInt16" => (api.set_int16)(c, null(), 0, null(), 0),
            "fmi3SetUInt16" => (api.set_uint16)(c, null(), 0, null(), 0),
            "fmi3SetInt32" => (api.set_int32)(c, null(), 0, null(), 0),
            "fmi3SetUInt32" => (api.set_uint32)(c, null(), 0, null(), 0),
            "fmi3SetInt64" => (api.set_int64)(c, null(), 0, null(), 0),
            "fmi3SetUInt64" => (api.set_uint64)(c, null(), 0, null(), 0),
            "fmi3SetBoolean" => (api.set_boolean)(c, null(), 0, null(), 0),
            "fmi3SetString" => (api.set_string)(c, null(), 0, null(), 0),
            "fmi3SetBinary" => (api.set_binary)(c, null(), 0, null(), null(), 0),
            "fmi3SetClock" => (api.set_clock)(c, null(), 0, null()),
            "fmi3GetNumberOfVariableDependencies" => {
                let mut n = 0;
                (api.get_number_of_variable_dependencies)(c, 0, &mut n)
            }
            "fmi3GetVariableDependencies" => (api.get_variable_dependencies)(
                c,
                0,
                null_mut(),
                null_mut(),
                null_mut(),
                null_mut(),
                0,
            ),
            _ => return None,
        }
    })
}

/// The FMU-state functions, given a state of this instance taken in this very state.
fn call_fmu_state(
    i: &mut Inst3,
    (_m, f, _s): (&ModelEntry, &str, St),
    notes: &mut Vec<String>,
) -> Option<fmi3Status> {
    let c = i.c;
    Some(match f {
        "fmi3GetFMUState" => {
            let (st, p) = i.get_state();
            if st == OK && p.is_null() {
                notes.push("fmi3GetFMUState gave OK and NULL".into());
            }
            st
        }
        "fmi3SetFMUState"
        | "fmi3FreeFMUState"
        | "fmi3SerializedFMUStateSize"
        | "fmi3SerializeFMUState"
        | "fmi3DeserializeFMUState" => {
            // A state of this instance taken in this very state.
            let (st, p) = i.get_state();
            let Some(bytes) = (st == OK).then(|| i.state_bytes(p)).flatten() else {
                if !c.is_null() {
                    notes.push("could not prepare an FMU state".into());
                }
                return Some(ERROR);
            };
            let mut checked = |st: fmi3Status, got| {
                if st == OK {
                    notes.extend(state_note(got, &bytes));
                }
                st
            };
            match f {
                "fmi3SetFMUState" => i.set_state(p),
                "fmi3FreeFMUState" => i.free_state(p),
                "fmi3SerializedFMUStateSize" => {
                    let (st, n) = i.serialized_size(p);
                    checked(st, FromState::Size(n))
                }
                "fmi3SerializeFMUState" => {
                    let (st, b) = i.serialize(p, bytes.len());
                    checked(st, FromState::Bytes(b))
                }
                _ => {
                    let (st, q) = i.deserialize(&bytes);
                    let again = if st == OK { i.state_bytes(q) } else { None };
                    checked(st, FromState::Deserialized(again))
                }
            }
        }
        _ => return None,
    })
}

/// The clock functions and the discrete-state updates.
fn call_clocks(
    i: &mut Inst3,
    (m, f, _s): (&ModelEntry, &str, St),
    notes: &mut Vec<String>,
) -> Option<fmi3Status> {
    let (c, api) = (i.c, i.api);
    let clock = has_clock(m).then(|| clock_vr(m));
    // SAFETY (for every raw call below): `c` is a live instance of this library; every
    // pointer is null with a count of 0, or valid for its count.
    Some(unsafe {
        match f {
            "fmi3GetIntervalDecimal" => {
                let mut x = [0.0];
                let mut q = [0 as fmi3IntervalQualifier];
                match clock {
                    Some(vr) => {
                        let st =
                            (api.get_interval_decimal)(c, &vr, 1, x.as_mut_ptr(), q.as_mut_ptr());
                        if st == OK
                            && (x[0] != 1e-3 || q[0] != fmi3IntervalQualifier_fmi3IntervalUnchanged)
                        {
                            notes.push(format!("interval {x:?} {q:?}"));
                        }
                        st
                    }
                    None => (api.get_interval_decimal)(c, null(), 0, null_mut(), null_mut()),
                }
            }
            "fmi3GetShiftDecimal" => {
                let mut x = [7.0];
                match clock {
                    Some(vr) => {
                        let st = (api.get_shift_decimal)(c, &vr, 1, x.as_mut_ptr());
                        if st == OK && x[0] != 0.0 {
                            notes.push(format!("shift {x:?}"));
                        }
                        st
                    }
                    None => (api.get_shift_decimal)(c, null(), 0, null_mut()),
                }
            }
            "fmi3GetIntervalFraction" => {
                (api.get_interval_fraction)(c, null(), 0, null_mut(), null_mut(), null_mut())
            }
            "fmi3GetShiftFraction" => {
                (api.get_shift_fraction)(c, null(), 0, null_mut(), null_mut())
            }
            "fmi3SetIntervalDecimal" => (api.set_interval_decimal)(c, null(), 0, null()),
            "fmi3SetIntervalFraction" => (api.set_interval_fraction)(c, null(), 0, null(), null()),
            "fmi3SetShiftDecimal" => (api.set_shift_decimal)(c, null(), 0, null()),
            "fmi3SetShiftFraction" => (api.set_shift_fraction)(c, null(), 0, null(), null()),
            "fmi3EvaluateDiscreteStates" => (api.evaluate_discrete_states)(c),
            "fmi3UpdateDiscreteStates" => {
                let (st, any) = i.update();
                if st == OK && any {
                    notes.push("fmi3UpdateDiscreteStates set a flag".into());
                }
                st
            }
            _ => return None,
        }
    })
}

/// The functions of the other interfaces and the derivatives.
fn call_other_interfaces(
    i: &mut Inst3,
    (m, f, _s): (&ModelEntry, &str, St),
    _notes: &mut Vec<String>,
) -> Option<fmi3Status> {
    let (c, api) = (i.c, i.api);
    // SAFETY (for every raw call below): `c` is a live instance of this library; every
    // pointer is null with a count of 0, or valid for its count.
    Some(unsafe {
        match f {
            "fmi3GetDirectionalDerivative" | "fmi3GetAdjointDerivative" => {
                let (vr, _, _) = first_var(m, is_real, false).unwrap();
                let seed = [1.0];
                let mut out = [0.0];
                let g = if f == "fmi3GetDirectionalDerivative" {
                    api.get_directional_derivative
                } else {
                    api.get_adjoint_derivative
                };
                g(c, &vr, 1, &vr, 1, seed.as_ptr(), 1, out.as_mut_ptr(), 1)
            }
            "fmi3EnterContinuousTimeMode" => (api.enter_continuous_time_mode)(c),
            "fmi3CompletedIntegratorStep" => {
                let (mut a, mut b) = (false, false);
                (api.completed_integrator_step)(c, true, &mut a, &mut b)
            }
            "fmi3SetTime" => (api.set_time)(c, 0.0),
            "fmi3SetContinuousStates" => (api.set_continuous_states)(c, null(), 0),
            "fmi3GetContinuousStateDerivatives" => {
                (api.get_continuous_state_derivatives)(c, null_mut(), 0)
            }
            "fmi3GetEventIndicators" => (api.get_event_indicators)(c, null_mut(), 0),
            "fmi3GetContinuousStates" => (api.get_continuous_states)(c, null_mut(), 0),
            "fmi3GetNominalsOfContinuousStates" => {
                (api.get_nominals_of_continuous_states)(c, null_mut(), 0)
            }
            "fmi3GetNumberOfEventIndicators" => {
                let mut n = 0;
                (api.get_number_of_event_indicators)(c, &mut n)
            }
            "fmi3GetNumberOfContinuousStates" => {
                let mut n = 0;
                (api.get_number_of_continuous_states)(c, &mut n)
            }
            "fmi3GetOutputDerivatives" => {
                let (vr, _, _) = first_var(m, is_real, false).unwrap();
                let order = [1];
                let mut v = [0.0];
                (api.get_output_derivatives)(c, &vr, 1, order.as_ptr(), v.as_mut_ptr(), 1)
            }
            _ => return None,
        }
    })
}

/// The functions that take an instance, in the header's order.
pub(super) fn functions() -> Vec<&'static str> {
    SYMBOLS3
        .iter()
        .copied()
        .filter(|f| !matches!(*f, "fmi3GetVersion") && !f.starts_with("fmi3Instantiate"))
        .collect()
}

#[test]
fn all_75_functions_are_exported_under_the_standard_names() {
    let mut cases = Cases::new("fmi3-exports");
    assert_eq!(SYMBOLS3.len(), 75);
    let layer: Vec<&str> = astsmc_fmu::fmi::v3::ffi::EXPORTED.to_vec();
    cases.case("the layer exports exactly the header's 75 functions", |c| {
        c.expect(layer == SYMBOLS3, || format!("layer {layer:?}"));
    });
    let calls: Vec<&str> = astsmc_fmu::fmi::v3::machine::Call::ALL
        .iter()
        .map(|c| c.name())
        .collect();
    cases.case(
        "the state machine covers every function with an instance",
        |c| {
            c.expect(calls == functions(), || format!("{calls:?}"));
        },
    );
    for m in models() {
        cases.case(
            format!("{}: 75 symbols resolve, version 3.0", m.identifier),
            |c| {
                let api = load(m);
                // SAFETY: no arguments; a static string.
                let v = unsafe { std::ffi::CStr::from_ptr((api.get_version)()) };
                c.expect(v == c"3.0", || format!("fmi3GetVersion {v:?}"));
            },
        );
    }
    cases.finish();
}

#[test]
fn every_function_in_every_state_follows_the_standard() {
    assert_told_apart(&IDENTIFIABLE, signature);
    per_model("fmi3-state-matrix", load, |cases, m, api| {
        for f in functions() {
            cases.case(format!("{} start: {f} on NULL", m.identifier), |c| {
                let mut i = new(&api, m, false).unwrap();
                let real = i.c;
                i.c = null_mut();
                let (s, _) = call(&mut i, m, f, Instantiated);
                i.c = real;
                if f != "fmi3FreeInstance" {
                    c.status(s, ERROR, f);
                }
            });
        }
        for r in REACHABLE {
            if r.event_mode() && !has_clock(m) {
                continue;
            }
            let s = r.state();
            for f in functions() {
                cases.case(format!("{} {r:?}: {f}", m.identifier), |c| {
                    let mut i = match reach(&api, m, r) {
                        Ok(i) => i,
                        Err(e) => return c.errs.push(e),
                    };
                    let before = i.records().len();
                    let (got, notes) = call(&mut i, m, f, s);
                    c.errs.extend(notes);
                    let want = match allowed(f, s) {
                        true => status_when_allowed(f, r.event_mode()),
                        false => ERROR,
                    };
                    c.status(got, want, f);
                    let recs = if i.c.is_null() { vec![] } else { i.records() };
                    if got == ERROR {
                        let mut words = vec![f];
                        if !allowed(f, s) {
                            words.push(if f == "fmi3ActivateModelPartition" {
                                "do not support Scheduled Execution"
                            } else if is_other_interface(f) {
                                "a Model Exchange function, and this instance was instantiated for Co-Simulation"
                            } else if f.contains("ConfigurationMode") {
                                "no structural parameters"
                            } else {
                                "illegal call sequence"
                            });
                        }
                        c.expect(
                            recs[before..].iter().any(|r| {
                                r.status == ERROR
                                    && r.category.as_deref() == Some("logStatusError")
                                    && r.message
                                        .as_deref()
                                        .is_some_and(|t| words.iter().all(|w| t.contains(w)))
                            }),
                            || format!("no error logged naming {words:?}: {:?}", recs.last()),
                        );
                    } else {
                        c.expect(
                            !recs[before.min(recs.len())..]
                                .iter()
                                .any(|r| r.status == ERROR),
                            || format!("an error was logged: {:?}", recs.last()),
                        );
                    }
                    let after = (next_state(f, s, want, r.event_mode()), i.c.is_null());
                    drop(i);
                    // Wherever it is, fmi3Reset makes it usable again.
                    let sequence = (|| reach(&api, m, r), |i: &mut _| drop(call(i, m, f, s)));
                    state_afterwards(c, after, sequence, identify, |c, mut i| {
                        c.status(i.reset(), OK, "fmi3Reset");
                        c.status(i.enter_init(0.0, None), OK, "enter after reset");
                        c.status(i.exit_init(), OK, "exit after reset");
                    });
                });
            }
        }
    });
}

pub(super) fn is_other_interface(f: &str) -> bool {
    matches!(
        f,
        "fmi3EnterContinuousTimeMode"
            | "fmi3CompletedIntegratorStep"
            | "fmi3SetTime"
            | "fmi3SetContinuousStates"
            | "fmi3GetContinuousStateDerivatives"
            | "fmi3GetEventIndicators"
            | "fmi3GetContinuousStates"
            | "fmi3GetNominalsOfContinuousStates"
            | "fmi3GetNumberOfEventIndicators"
            | "fmi3GetNumberOfContinuousStates"
            | "fmi3ActivateModelPartition"
    )
}
