//! The call matrix: every function in every reachable state (and on a NULL instance),
//! checked against the standard's table.

use super::*;

/// Calls `f` with valid arguments in the instance's current state `s`; returns its status
/// (WRONG for a status-less function that gave a wrong result) and what went wrong besides.
pub(super) fn call(i: &mut Inst, m: &ModelEntry, f: F, s: St) -> (fmi2Status, Vec<String>) {
    let mut notes = Vec::new();
    let status = match f {
        F::GetTypesPlatform | F::GetVersion | F::Instantiate => call_without_instance(i, m, f),
        F::GetReal | F::GetInteger | F::GetBoolean | F::GetString => {
            call_getter(i, m, f, &mut notes)
        }
        F::SetReal | F::SetInteger | F::SetBoolean | F::SetString => call_setter(i, m, f, s),
        F::GetFmuState
        | F::SetFmuState
        | F::FreeFmuState
        | F::SerializedSize
        | F::Serialize
        | F::DeSerialize => call_fmu_state(i, f, &mut notes),
        F::GetDirectionalDerivative | F::SetRealInputDerivatives | F::GetRealOutputDerivatives => {
            call_derivatives(i, m, f)
        }
        F::GetStatus
        | F::GetRealStatus
        | F::GetIntegerStatus
        | F::GetBooleanStatus
        | F::GetStringStatus => call_status(i, f, &mut notes),
        _ => call_life_cycle(i, f),
    };
    (status, notes)
}

/// The first variable of `kind` (none if there is none).
fn first_of(m: &ModelEntry, kind: fn(VarType) -> bool) -> Vec<u32> {
    vrs_where(m, |d| kind(d.ty)).into_iter().take(1).collect()
}

/// The functions that take no instance (`fmi2Instantiate` makes a second one).
fn call_without_instance(i: &mut Inst, m: &ModelEntry, f: F) -> fmi2Status {
    match f {
        F::GetTypesPlatform => {
            // SAFETY: no arguments; returns a static string.
            let p = unsafe { (i.api.get_types_platform)() };
            // SAFETY: non-null results are static NUL-terminated strings.
            if !p.is_null() && unsafe { CStr::from_ptr(p) } == c"default" {
                OK
            } else {
                WRONG
            }
        }
        F::GetVersion => {
            // SAFETY: as above.
            let p = unsafe { (i.api.get_version)() };
            // SAFETY: as above.
            if !p.is_null() && unsafe { CStr::from_ptr(p) } == c"2.0" {
                OK
            } else {
                WRONG
            }
        }
        F::Instantiate => match new_inst(i.api, m, "second", false) {
            Some(mut other) => {
                let ok = other.setup(None) == OK;
                other.free();
                if ok { OK } else { WRONG }
            }
            None => WRONG,
        },
        _ => unreachable!("{f:?}"),
    }
}

/// The life cycle: logging, initialization, stepping, termination, reset, freeing.
fn call_life_cycle(i: &mut Inst, f: F) -> fmi2Status {
    match f {
        F::SetDebugLogging => i.set_debug_logging(true, &[c"logAll"]),
        F::FreeInstance => {
            i.free();
            OK
        }
        F::SetupExperiment => i.setup(None),
        F::EnterInit => i.enter(),
        F::ExitInit => i.exit(),
        F::Terminate => i.terminate(),
        F::Reset => i.reset(),
        F::DoStep => i.step(H),
        // SAFETY: live instance.
        F::CancelStep => unsafe { (i.api.cancel_step)(i.c) },
        _ => unreachable!("{f:?}"),
    }
}

/// The getters of values, on the first variable of their type.
fn call_getter(i: &mut Inst, m: &ModelEntry, f: F, notes: &mut Vec<String>) -> fmi2Status {
    match f {
        F::GetReal => {
            let vrs = first_of(m, is_real);
            let (st, y) = i.get_real(&vrs);
            if st == OK && !y.iter().all(|x| x.is_finite()) {
                notes.push(format!("fmi2GetReal gave {y:?}"));
            }
            st
        }
        F::GetInteger => i.get_integer(&first_of(m, is_int)).0,
        F::GetBoolean => {
            let (st, y) = i.get_boolean(&first_of(m, is_bool));
            if st == OK && !y.iter().all(|&b| b == 0 || b == 1) {
                notes.push(format!("fmi2GetBoolean gave {y:?}"));
            }
            st
        }
        F::GetString => i.get_string(&[]),
        _ => unreachable!("{f:?}"),
    }
}

/// The setters of values, on the first variable of their type settable in state `s`, to its
/// start value.
fn call_setter(i: &mut Inst, m: &ModelEntry, f: F, s: St) -> fmi2Status {
    let in_step = matches!(s, StepComplete | Terminated | Error);
    let pick = |kind: fn(VarType) -> bool| -> Vec<u32> {
        let v = if in_step {
            settable_in_step(m, kind)
        } else {
            settable_before(m, kind)
        };
        v.into_iter().take(1).collect()
    };
    match f {
        F::SetReal => {
            let vrs = pick(is_real);
            let vals: Vec<f64> = vrs.iter().map(|&v| start_of(m, v)).collect();
            i.set_real(&vrs, &vals)
        }
        F::SetInteger => {
            let vrs = pick(is_int);
            let vals: Vec<i32> = vrs.iter().map(|&v| start_of(m, v) as i32).collect();
            i.set_integer(&vrs, &vals)
        }
        F::SetBoolean => {
            let vrs = pick(is_bool);
            let vals: Vec<i32> = vrs.iter().map(|&v| start_of(m, v) as i32).collect();
            i.set_boolean(&vrs, &vals)
        }
        F::SetString => i.set_string(&[]),
        _ => unreachable!("{f:?}"),
    }
}

/// The FMU-state functions, given a state of this instance taken in this very state.
fn call_fmu_state(i: &mut Inst, f: F, notes: &mut Vec<String>) -> fmi2Status {
    if f == F::GetFmuState {
        let (st, p) = i.get_state();
        if st == OK && p.is_null() {
            notes.push("fmi2GetFMUstate gave OK and NULL".into());
        }
        return st;
    }
    // A state of this instance taken in this very state (allowed in every live state).
    let (st, p) = i.get_state();
    let Some(bytes) = (st == OK).then(|| i.state_bytes(p)).flatten() else {
        notes.push("could not prepare an FMU state".into());
        return WRONG;
    };
    let before = i.n_recs();
    let mut checked = |st: fmi2Status, got| {
        if st == OK {
            notes.extend(state_note(got, &bytes));
        }
        st
    };
    let st = match f {
        F::SetFmuState => i.set_state(p),
        F::FreeFmuState => i.free_state(p),
        F::SerializedSize => {
            let (st, n) = i.serialized_size(p);
            checked(st, FromState::Size(n))
        }
        F::Serialize => {
            let (st, b) = i.serialize(p, bytes.len());
            checked(st, FromState::Bytes(b))
        }
        _ => {
            let (st, q) = i.deserialize(&bytes);
            let again = if st == OK { i.state_bytes(q) } else { None };
            checked(st, FromState::Deserialized(again))
        }
    };
    if i.n_recs() < before {
        notes.push("log shrank".into());
    }
    st
}

/// The derivative functions: one-element arrays, a count of one each (the first real output
/// or real variable).
fn call_derivatives(i: &mut Inst, m: &ModelEntry, f: F) -> fmi2Status {
    match f {
        F::GetDirectionalDerivative => {
            let (unknown, known) = (real_outputs(m), first_of(m, is_real));
            let (dv, mut out) = ([1.0], [0.0]);
            let f = i.api.get_directional_derivative;
            // SAFETY: one-element arrays for counts of one.
            unsafe {
                f(
                    i.c,
                    unknown.as_ptr(),
                    1,
                    known.as_ptr(),
                    1,
                    dv.as_ptr(),
                    out.as_mut_ptr(),
                )
            }
        }
        F::SetRealInputDerivatives => {
            let (vrs, order, v) = (first_of(m, is_real), [1], [0.0]);
            let f = i.api.set_real_input_derivatives;
            // SAFETY: one-element arrays for a count of one.
            unsafe { f(i.c, vrs.as_ptr(), 1, order.as_ptr(), v.as_ptr()) }
        }
        F::GetRealOutputDerivatives => {
            let (vrs, order, mut v) = (real_outputs(m), [1], [0.0]);
            let f = i.api.get_real_output_derivatives;
            // SAFETY: one-element arrays for a count of one.
            unsafe { f(i.c, vrs.as_ptr(), 1, order.as_ptr(), v.as_mut_ptr()) }
        }
        _ => unreachable!("{f:?}"),
    }
}

/// The status getters, each asked for one kind.
fn call_status(i: &mut Inst, f: F, notes: &mut Vec<String>) -> fmi2Status {
    match f {
        F::GetStatus => {
            let mut v: fmi2Status = 77;
            // SAFETY: a writable slot.
            unsafe { (i.api.get_status)(i.c, fmi2StatusKind_fmi2DoStepStatus, &mut v) }
        }
        F::GetRealStatus => {
            let (st, x) = i.real_status(fmi2StatusKind_fmi2LastSuccessfulTime);
            if st == OK && x != i.t {
                notes.push(format!("fmi2LastSuccessfulTime {x}, expected {}", i.t));
            }
            st
        }
        F::GetIntegerStatus => {
            let mut v = 77;
            // SAFETY: a writable slot.
            unsafe { (i.api.get_integer_status)(i.c, fmi2StatusKind_fmi2DoStepStatus, &mut v) }
        }
        F::GetBooleanStatus => {
            let mut v = 77;
            // SAFETY: a writable slot.
            let st =
                unsafe { (i.api.get_boolean_status)(i.c, fmi2StatusKind_fmi2Terminated, &mut v) };
            if st == OK && v != 0 {
                notes.push(format!(
                    "fmi2Terminated status is {v}; the slave never asks to stop"
                ));
            }
            st
        }
        F::GetStringStatus => {
            let mut v: fmi2String = null();
            // SAFETY: a writable slot.
            unsafe { (i.api.get_string_status)(i.c, fmi2StatusKind_fmi2PendingStatus, &mut v) }
        }
        _ => unreachable!("{f:?}"),
    }
}

/// The status the standard (and these FMUs' documented choices) give `f` in state `s`.
pub(super) fn expected_status(m: &ModelEntry, f: F, s: St) -> fmi2Status {
    match f {
        // No instance argument: valid whatever state an existing instance is in.
        F::GetTypesPlatform | F::GetVersion | F::Instantiate => OK,
        _ if allowed(f, s) => status_when_allowed(f, has_continuous_states(m)),
        _ => ERROR,
    }
}

/// Whether `m` declares state derivatives (a plant: Model Exchange too).
pub(super) fn has_continuous_states(m: &ModelEntry) -> bool {
    m.variables().iter().any(|d| d.derivative.is_some())
}

#[test]
fn all_44_functions_are_exported_under_the_standard_names() {
    let mut cases = Cases::new("exports");
    assert_eq!(SYMBOLS.len(), 44);
    let layer: std::collections::BTreeSet<&str> =
        astsmc_fmu::fmi::v2::ffi::EXPORTED.iter().copied().collect();
    let ours: std::collections::BTreeSet<&str> = SYMBOLS.iter().copied().collect();
    cases.case(
        "the layer exports exactly the header's 34 CS and 10 ME functions",
        |c| {
            c.expect(layer == ours, || {
                format!("layer {layer:?} vs header {ours:?}")
            });
        },
    );
    for m in models() {
        // Loading resolves every symbol (a missing one panics there).
        cases.case(format!("{}: 44 symbols resolve", m.identifier), |_| {
            let _ = load(m);
        });
    }
    cases.finish();
}

#[test]
fn every_function_in_every_state_follows_the_standard_table() {
    // A test of the test: the probes tell every identifiable state apart.
    assert_told_apart(&IDENTIFIABLE, signature);
    per_model("state-matrix", load, |cases, m, api| {
        // The start state: no instance. Every function taking one is refused for NULL.
        for f in ALL_F {
            if matches!(f, F::GetTypesPlatform | F::GetVersion | F::Instantiate) {
                continue;
            }
            cases.case(
                format!("{} start: {} on NULL", m.identifier, c_name(f)),
                |c| {
                    let s = null_component_call(&api, f);
                    if f == F::FreeInstance {
                        // void: surviving the call is the check.
                    } else {
                        c.status(s, ERROR, c_name(f));
                    }
                },
            );
        }
        cases.case(format!("{} start: fmi2Instantiate", m.identifier), |c| {
            c.expect(new_inst(&api, m, "start", false).is_some(), || {
                "NULL".into()
            });
        });
        for r in REACHABLE {
            let s = r.state();
            for f in ALL_F {
                let name = format!("{} {r:?}: {}", m.identifier, c_name(f));
                cases.case(name, |c| {
                    let mut i = match reach(&api, m, r) {
                        Ok(i) => i,
                        Err(e) => return c.errs.push(e),
                    };
                    let before = i.n_recs();
                    let (got, notes) = call(&mut i, m, f, s);
                    c.errs.extend(notes);
                    // A plant in the error state it reached before initialization has no arm to
                    // differentiate yet: its directional derivatives are refused, with why.
                    let want = match (f, r) {
                        (F::GetDirectionalDerivative, Reach::ErrorFromInstantiated)
                            if has_continuous_states(m) =>
                        {
                            ERROR
                        }
                        _ => expected_status(m, f, s),
                    };
                    c.status(got, want, c_name(f));
                    if got == ERROR && f != F::FreeInstance {
                        let mut words = vec![c_name(f)];
                        if !allowed(f, s) {
                            words.push("illegal call sequence");
                        }
                        c.expect(i.logged_error(before, &words), || {
                            format!("no error logged naming {words:?}: {:?}", i.last_message())
                        });
                    }
                    if success(got) || got == DISCARD {
                        c.expect(!i.logged_status_since(before, ERROR), || {
                            format!("an error was logged: {:?}", i.last_message())
                        });
                    }
                    c.result(i.log_is_well_formed());
                    // The state afterwards, from fresh copies of the same sequence.
                    let after = (next_state(f, s, want), i.c.is_null());
                    drop(i);
                    // Wherever it is, fmi2Reset (allowed in every live state) makes it usable.
                    let sequence = (|| reach(&api, m, r), |i: &mut _| drop(call(i, m, f, s)));
                    state_afterwards(c, after, sequence, identify, |c, mut i| {
                        c.result(i.recovers())
                    });
                });
            }
        }
    });
}

/// Calls `f` with a NULL instance and otherwise harmless arguments.
pub(super) fn null_component_call(api: &Api, f: F) -> fmi2Status {
    let c = null_mut();
    let vr = [0u32];
    let mut r = [0.0f64];
    let mut n = [0i32];
    let mut sz = 0usize;
    let mut st: fmi2FMUstate = null_mut();
    let mut s: fmi2String = null();
    let mut stat: fmi2Status = 0;
    // SAFETY: every pointer is valid for a count of one; the component is NULL, which the
    // FMU must refuse before touching anything.
    unsafe {
        match f {
            F::SetDebugLogging => (api.set_debug_logging)(c, 1, 0, null()),
            F::FreeInstance => {
                (api.free_instance)(c);
                OK
            }
            F::SetupExperiment => (api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0),
            F::EnterInit => (api.enter_init)(c),
            F::ExitInit => (api.exit_init)(c),
            F::Terminate => (api.terminate)(c),
            F::Reset => (api.reset)(c),
            F::GetReal => (api.get_real)(c, vr.as_ptr(), 1, r.as_mut_ptr()),
            F::GetInteger => (api.get_integer)(c, vr.as_ptr(), 1, n.as_mut_ptr()),
            F::GetBoolean => (api.get_boolean)(c, vr.as_ptr(), 1, n.as_mut_ptr()),
            F::GetString => (api.get_string)(c, vr.as_ptr(), 1, &mut s),
            F::SetReal => (api.set_real)(c, vr.as_ptr(), 1, r.as_ptr()),
            F::SetInteger => (api.set_integer)(c, vr.as_ptr(), 1, n.as_ptr()),
            F::SetBoolean => (api.set_boolean)(c, vr.as_ptr(), 1, n.as_ptr()),
            F::SetString => (api.set_string)(c, vr.as_ptr(), 1, &s),
            F::GetFmuState => (api.get_fmu_state)(c, &mut st),
            F::SetFmuState => (api.set_fmu_state)(c, st),
            F::FreeFmuState => (api.free_fmu_state)(c, &mut st),
            F::SerializedSize => (api.serialized_size)(c, st, &mut sz),
            F::Serialize => (api.serialize)(c, st, null_mut(), 0),
            F::DeSerialize => (api.deserialize)(c, null(), 0, &mut st),
            F::GetDirectionalDerivative => (api.get_directional_derivative)(
                c,
                vr.as_ptr(),
                1,
                vr.as_ptr(),
                1,
                r.as_ptr(),
                r.as_mut_ptr(),
            ),
            F::SetRealInputDerivatives => {
                (api.set_real_input_derivatives)(c, vr.as_ptr(), 1, n.as_ptr(), r.as_ptr())
            }
            F::GetRealOutputDerivatives => {
                (api.get_real_output_derivatives)(c, vr.as_ptr(), 1, n.as_ptr(), r.as_mut_ptr())
            }
            F::DoStep => (api.do_step)(c, 0.0, H, 1),
            F::CancelStep => (api.cancel_step)(c),
            F::GetStatus => (api.get_status)(c, fmi2StatusKind_fmi2DoStepStatus, &mut stat),
            F::GetRealStatus => {
                (api.get_real_status)(c, fmi2StatusKind_fmi2LastSuccessfulTime, r.as_mut_ptr())
            }
            F::GetIntegerStatus => {
                (api.get_integer_status)(c, fmi2StatusKind_fmi2DoStepStatus, n.as_mut_ptr())
            }
            F::GetBooleanStatus => {
                (api.get_boolean_status)(c, fmi2StatusKind_fmi2Terminated, n.as_mut_ptr())
            }
            F::GetStringStatus => {
                (api.get_string_status)(c, fmi2StatusKind_fmi2PendingStatus, &mut s)
            }
            F::GetTypesPlatform | F::GetVersion | F::Instantiate => unreachable!(),
        }
    }
}
