//! FMI 3.0 Co-Simulation conformance matrix, through the raw C API of the built FMUs: the
//! twin of [`crate::conformance`] for the FMI 3 face.
//!
//! What is loaded: for every model in `MODELS`, the `binaries/x86_64-linux/<id>.so` extracted
//! from `dist/fmi3/<id>.fmu`; a missing FMU fails the test.
//!
//! The allowed calls are written out here from the standard (FMI 3.0 sections 2.3 and 4.2),
//! independently of the layer's masks. Every one of the 71 functions that take an instance is
//! called in every reachable state, and the status is checked; the state afterwards is
//! identified by probe calls on fresh copies of the same sequence and compared with the state
//! the standard prescribes. Reachable: Instantiated, Initialization Mode, Step Mode (with and
//! without event mode), Event Mode (the controller, which has a clock, under
//! `eventModeUsed`), Terminated (by `fmi3Terminate` and by an error). Configuration Mode does
//! not exist (no structural parameters), Intermediate Update Mode is never entered, and no
//! call returns `fmi3Fatal`.
//!
//! Then: null pointers for every pointer argument, value references (unknown, an array's
//! inner element, the clock, time), type mismatches and `nValues`, NaN/±Inf for every Float64
//! input and parameter, FMU states (foreign pointers, corrupted bytes, bytes of the FMI 2
//! face), instantiation arguments, and logging. The logger is the test kit's FMI 3 logger.
#![cfg(all(target_arch = "x86_64", target_os = "linux"))]

use std::ffi::{CStr, CString};
use std::ptr::{null, null_mut};

use astsmc_fmu::fmi::fmi3_variables::Layout3;
use astsmc_fmu::fmi::model::{Causality, VarType};
use astsmc_testkit::cases::{Case, Cases};
use astsmc_testkit::inst3::{ERROR, Inst3, OK};
use astsmc_testkit::matrix::{
    FromState, assert_told_apart, per_model, state_afterwards, state_note,
};
use astsmc_testkit::{Api, Api3, ModelEntry, Recorder, Sink, dist3::SYMBOLS3, layout3, logger3};
use fmi_sys::fmi3::*;

const H: f64 = 1e-3;

fn models() -> &'static [ModelEntry] {
    assert!(!astsmc_testkit::models().is_empty());
    astsmc_testkit::models()
}

/// Extracts `dist/fmi3/<id>.fmu` and loads its binary; panics (fails) if the FMU is missing.
fn load(m: &ModelEntry) -> Api3 {
    Api3::from_dist(m.identifier)
}

// ----- the standard's table --------------------------------------------------------------

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum St {
    Instantiated,
    InitMode,
    EventMode,
    StepMode,
    /// Terminated, entered by fmi3Terminate or by an error (the standard's one state).
    Terminated,
}
use St::*;

/// FMI 3.0 section 2.3 (common states) and 4.2 (Step Mode): the states in which each function
/// that takes an instance may be called, for a Co-Simulation FMU without structural
/// parameters. Written from the standard, not from the layer.
fn allowed(f: &str, s: St) -> bool {
    let any = true;
    let set = s != Terminated;
    match f {
        "fmi3SetDebugLogging" | "fmi3FreeInstance" | "fmi3Reset" => any,
        "fmi3EnterInitializationMode" => s == Instantiated,
        "fmi3ExitInitializationMode" => s == InitMode,
        "fmi3EnterEventMode" => s == StepMode,
        "fmi3Terminate" => matches!(s, EventMode | StepMode),
        "fmi3GetClock" | "fmi3SetClock" => s == EventMode,
        "fmi3GetNumberOfVariableDependencies" | "fmi3GetVariableDependencies" => any,
        "fmi3GetFMUState"
        | "fmi3SetFMUState"
        | "fmi3FreeFMUState"
        | "fmi3SerializedFMUStateSize"
        | "fmi3SerializeFMUState"
        | "fmi3DeserializeFMUState" => any,
        "fmi3GetDirectionalDerivative" | "fmi3GetAdjointDerivative" => s != Instantiated,
        "fmi3EnterConfigurationMode" | "fmi3ExitConfigurationMode" => false,
        "fmi3GetIntervalDecimal"
        | "fmi3GetIntervalFraction"
        | "fmi3GetShiftDecimal"
        | "fmi3GetShiftFraction"
        | "fmi3SetIntervalDecimal"
        | "fmi3SetIntervalFraction"
        | "fmi3SetShiftDecimal"
        | "fmi3SetShiftFraction" => matches!(s, InitMode | EventMode),
        "fmi3EvaluateDiscreteStates" | "fmi3UpdateDiscreteStates" | "fmi3EnterStepMode" => {
            s == EventMode
        }
        "fmi3GetOutputDerivatives" => matches!(s, StepMode | Terminated),
        "fmi3DoStep" => s == StepMode,
        f if f.starts_with("fmi3Get") && is_type(&f[7..]) => any,
        f if f.starts_with("fmi3Set") && is_type(&f[7..]) => set,
        // Model Exchange and Scheduled Execution functions: not this FMU's interface.
        _ => false,
    }
}

const TYPES: [&str; 13] = [
    "Float32", "Float64", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64",
    "Boolean", "String", "Binary",
];

fn is_type(t: &str) -> bool {
    TYPES.contains(&t)
}

/// The status of an allowed call with the valid arguments of [`call`], as these FMUs
/// document it: what they do not provide (capability flags false) is `fmi3Error` with a reason.
fn status_when_allowed(f: &str, event_mode: bool) -> fmi3Status {
    match f {
        "fmi3GetNumberOfVariableDependencies"
        | "fmi3GetVariableDependencies"
        | "fmi3GetDirectionalDerivative"
        | "fmi3GetAdjointDerivative"
        | "fmi3GetIntervalFraction"
        | "fmi3GetShiftFraction"
        | "fmi3EvaluateDiscreteStates"
        | "fmi3GetOutputDerivatives" => ERROR,
        "fmi3EnterEventMode" if !event_mode => ERROR,
        _ => OK,
    }
}

/// The state after `f` in `s` returned `status`; None: the instance is gone.
fn next_state(f: &str, s: St, status: fmi3Status, event_mode: bool) -> Option<St> {
    if status == ERROR {
        return Some(Terminated);
    }
    Some(match f {
        "fmi3FreeInstance" => return None,
        "fmi3EnterInitializationMode" => InitMode,
        "fmi3ExitInitializationMode" if event_mode => EventMode,
        "fmi3ExitInitializationMode" => StepMode,
        "fmi3EnterEventMode" => EventMode,
        "fmi3EnterStepMode" => StepMode,
        "fmi3Terminate" => Terminated,
        "fmi3Reset" => Instantiated,
        _ => s,
    })
}

/// Reachable states, with how an instance is driven there.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Reach {
    Instantiated,
    InitMode,
    /// Step Mode of an instance without event mode, after one step.
    StepMode,
    /// Event Mode at the start (the controller under eventModeUsed).
    EventMode,
    /// Step Mode of an instance under eventModeUsed, the first tick taken.
    ClockedStepMode,
    Terminated,
    /// Terminated by an error (a step in the instantiated state).
    Failed,
}

const REACHABLE: [Reach; 7] = [
    Reach::Instantiated,
    Reach::InitMode,
    Reach::StepMode,
    Reach::EventMode,
    Reach::ClockedStepMode,
    Reach::Terminated,
    Reach::Failed,
];

impl Reach {
    fn state(self) -> St {
        match self {
            Reach::Instantiated => Instantiated,
            Reach::InitMode => InitMode,
            Reach::StepMode | Reach::ClockedStepMode => StepMode,
            Reach::EventMode => EventMode,
            Reach::Terminated | Reach::Failed => Terminated,
        }
    }
    fn event_mode(self) -> bool {
        matches!(self, Reach::EventMode | Reach::ClockedStepMode)
    }
}

fn has_clock(m: &ModelEntry) -> bool {
    layout3(m).clock.is_some()
}

fn clock_vr(m: &ModelEntry) -> u32 {
    layout3(m).clock.expect("a clock").vr
}

fn new<'a>(api: &'a Api3, m: &ModelEntry, event_mode: bool) -> Option<Inst3<'a>> {
    Inst3::new(api, m.guid(), "conformance3", event_mode, false)
}

/// A new instance driven to `r`, each call checked.
fn reach<'a>(api: &'a Api3, m: &ModelEntry, r: Reach) -> Result<Inst3<'a>, String> {
    let mut i = new(api, m, r.event_mode()).ok_or("fmi3InstantiateCoSimulation gave NULL")?;
    let expect = |what: &str, s: fmi3Status| match s {
        OK => Ok(()),
        _ => Err(format!("driving to {r:?}: {what} gave {s}")),
    };
    match r {
        Reach::Instantiated => {}
        Reach::Failed => {
            if i.step(0.0, H).0 != ERROR {
                return Err("fmi3DoStep when instantiated did not fail".into());
            }
        }
        _ => {
            expect("enter", i.enter_init(0.0, None))?;
            if r == Reach::InitMode {
                return Ok(i);
            }
            expect("exit", i.exit_init())?;
            match r {
                Reach::StepMode | Reach::Terminated => {
                    expect("step", i.step(0.0, H).0)?;
                    if r == Reach::Terminated {
                        expect("terminate", i.terminate())?;
                    }
                }
                Reach::ClockedStepMode => {
                    expect("tick", i.set_clock(clock_vr(m)))?;
                    expect("update", i.update().0)?;
                    expect("step mode", i.enter_step_mode())?;
                }
                _ => {}
            }
        }
    }
    Ok(i)
}

/// Probe calls that tell the states apart; each runs on a fresh copy.
const PROBES: [&str; 5] = [
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterStepMode",
    "fmi3Terminate",
    "fmi3GetFloat64",
];
const IDENTIFIABLE: [St; 5] = [Instantiated, InitMode, EventMode, StepMode, Terminated];

fn probe(i: &mut Inst3, f: &str) -> fmi3Status {
    match f {
        "fmi3EnterInitializationMode" => i.enter_init(0.0, None),
        "fmi3ExitInitializationMode" => i.exit_init(),
        "fmi3EnterStepMode" => i.enter_step_mode(),
        "fmi3Terminate" => i.terminate(),
        _ => i.get_f64(&[], 0).0,
    }
}

fn signature(s: St) -> [bool; 5] {
    PROBES.map(|p| allowed(p, s))
}

fn identify<'a>(make: &dyn Fn() -> Result<Inst3<'a>, String>) -> Result<St, String> {
    let mut sig = [false; 5];
    for (k, p) in PROBES.iter().enumerate() {
        let mut i = make()?;
        let s = probe(&mut i, p);
        if s != OK && s != ERROR {
            return Err(format!("probe {p} gave {s}"));
        }
        sig[k] = s == OK;
    }
    IDENTIFIABLE
        .iter()
        .copied()
        .find(|&st| signature(st) == sig)
        .ok_or_else(|| format!("probe statuses {sig:?} fit no state"))
}

// ----- the matrix ------------------------------------------------------------------------

/// An unclocked variable of `ty` and causality, if the model has one (for valid get/set).
fn first_var(m: &ModelEntry, ty: fn(VarType) -> bool, settable: bool) -> Option<(u32, usize, f64)> {
    let l = layout3(m);
    let vars = m.variables();
    l.variables
        .iter()
        .filter(|v| ty(v.decl.ty) && !v.clocked)
        .find(|v| !settable || v.decl.causality == Causality::Input)
        .map(|v| (v.vr, v.count, vars[v.first].start.unwrap_or(0.0)))
}

fn is_real(t: VarType) -> bool {
    t == VarType::Real
}

/// A Float64 variable the standard lets an importer set in `s` (an input, or a parameter
/// before initialization is exited, or a tunable one after), with its start values.
fn settable_var(m: &ModelEntry, s: St) -> (u32, Vec<f64>) {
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
fn call(i: &mut Inst3, m: &ModelEntry, f: &str, s: St) -> (fmi3Status, Vec<String>) {
    let mut notes = Vec::new();
    let c = i.c;
    let api = i.api;
    let clock = has_clock(m).then(|| clock_vr(m));
    // SAFETY (for every raw call below): `c` is a live instance of this library; every
    // pointer is null with a count of 0, or valid for its count.
    let status = unsafe {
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
                    return (ERROR, notes);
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
            "fmi3EnterConfigurationMode" => (api.enter_configuration_mode)(c),
            "fmi3ExitConfigurationMode" => (api.exit_configuration_mode)(c),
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
            "fmi3EnterStepMode" => i.enter_step_mode(),
            "fmi3GetOutputDerivatives" => {
                let (vr, _, _) = first_var(m, is_real, false).unwrap();
                let order = [1];
                let mut v = [0.0];
                (api.get_output_derivatives)(c, &vr, 1, order.as_ptr(), v.as_mut_ptr(), 1)
            }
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
            other => panic!("no call for {other}"),
        }
    };
    (status, notes)
}

/// The functions that take an instance, in the header's order.
fn functions() -> Vec<&'static str> {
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
    let layer: Vec<&str> = astsmc_fmu::fmi::ffi3::EXPORTED.to_vec();
    cases.case("the layer exports exactly the header's 75 functions", |c| {
        c.expect(layer == SYMBOLS3, || format!("layer {layer:?}"));
    });
    let calls: Vec<&str> = astsmc_fmu::fmi::fmi3_machine::Call3::ALL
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
                            words.push(if is_other_interface(f) {
                                "this FMU is Co-Simulation only"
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

fn is_other_interface(f: &str) -> bool {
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

// ----- pointer arguments -----------------------------------------------------------------

/// A call with one bad pointer.
type Bad = Box<dyn Fn(&mut Inst3) -> fmi3Status>;

/// Out-argument number `arg`: `p`, or NULL if it is the one to pass as NULL (`null_arg`).
fn out<T>(p: &mut T, arg: usize, null_arg: usize) -> *mut T {
    if arg == null_arg { null_mut() } else { p }
}

/// Runs `f` on an instance in `r`; it must fail with an error naming `arg`.
fn refused(
    c: &mut Case,
    api: &Api3,
    m: &ModelEntry,
    r: Reach,
    what: &str,
    arg: &str,
    f: impl FnOnce(&mut Inst3) -> fmi3Status,
) {
    let mut i = match reach(api, m, r) {
        Ok(i) => i,
        Err(e) => return c.errs.push(e),
    };
    let s = f(&mut i);
    c.status(s, ERROR, what);
    let msg = i.last_message();
    c.expect(msg.contains(what) && msg.contains(arg), || {
        format!("{what}: message {msg:?} does not name {arg}")
    });
}

#[test]
fn null_pointers_are_refused_for_every_pointer_argument() {
    per_model("fmi3-null-pointers", load, |cases, m, api| {
        let (vr, n, _) = first_var(m, is_real, false).unwrap();
        let id = m.identifier;
        // SAFETY (all closures): the instance is live; the pointers are NULL on purpose (the
        // FMU must refuse them before use) or valid for their counts.
        let mut checks: Vec<(&str, &str, Reach, Bad)> = vec![
            (
                "fmi3GetFloat64",
                "valueReferences",
                Reach::StepMode,
                Box::new(move |i| unsafe {
                    (i.api.get_float64)(i.c, null(), 1, [0.0; 8].as_mut_ptr(), n)
                }),
            ),
            (
                "fmi3GetFloat64",
                "values",
                Reach::StepMode,
                Box::new(move |i| unsafe { (i.api.get_float64)(i.c, &vr, 1, null_mut(), n) }),
            ),
            (
                "fmi3SetFloat64",
                "valueReferences",
                Reach::StepMode,
                Box::new(move |i| unsafe {
                    (i.api.set_float64)(i.c, null(), 1, [0.0; 8].as_ptr(), n)
                }),
            ),
            (
                "fmi3SetFloat64",
                "values",
                Reach::StepMode,
                Box::new(move |i| unsafe { (i.api.set_float64)(i.c, &vr, 1, null(), n) }),
            ),
            (
                "fmi3GetInt64",
                "values",
                Reach::StepMode,
                Box::new(|i| unsafe { (i.api.get_int64)(i.c, &0, 1, null_mut(), 1) }),
            ),
            (
                "fmi3SetBoolean",
                "valueReferences",
                Reach::Instantiated,
                Box::new(|i| unsafe { (i.api.set_boolean)(i.c, null(), 1, [false].as_ptr(), 1) }),
            ),
            (
                "fmi3SetDebugLogging",
                "categories",
                Reach::Instantiated,
                Box::new(|i| unsafe { (i.api.set_debug_logging)(i.c, true, 1, null()) }),
            ),
            (
                "fmi3SetDebugLogging",
                "categories[0]",
                Reach::Instantiated,
                Box::new(|i| unsafe { (i.api.set_debug_logging)(i.c, true, 1, [null()].as_ptr()) }),
            ),
            (
                "fmi3GetFMUState",
                "FMUState",
                Reach::StepMode,
                Box::new(|i| unsafe { (i.api.get_fmu_state)(i.c, null_mut()) }),
            ),
            (
                "fmi3SetFMUState",
                "FMUState",
                Reach::StepMode,
                Box::new(|i| unsafe { (i.api.set_fmu_state)(i.c, null_mut()) }),
            ),
            (
                "fmi3FreeFMUState",
                "FMUState",
                Reach::StepMode,
                Box::new(|i| unsafe { (i.api.free_fmu_state)(i.c, null_mut()) }),
            ),
            (
                "fmi3SerializedFMUStateSize",
                "size",
                Reach::StepMode,
                Box::new(|i| {
                    let (_, p) = i.get_state();
                    unsafe { (i.api.serialized_size)(i.c, p, null_mut()) }
                }),
            ),
            (
                "fmi3SerializedFMUStateSize",
                "FMUState",
                Reach::StepMode,
                Box::new(|i| unsafe { (i.api.serialized_size)(i.c, null_mut(), &mut 0) }),
            ),
            (
                "fmi3SerializeFMUState",
                "serializedState",
                Reach::StepMode,
                Box::new(|i| {
                    let (_, p) = i.get_state();
                    unsafe { (i.api.serialize)(i.c, p, null_mut(), 100_000) }
                }),
            ),
            (
                "fmi3DeserializeFMUState",
                "serializedState",
                Reach::StepMode,
                Box::new(|i| unsafe { (i.api.deserialize)(i.c, null(), 10, &mut null_mut()) }),
            ),
            (
                "fmi3DeserializeFMUState",
                "FMUState",
                Reach::StepMode,
                Box::new(|i| unsafe { (i.api.deserialize)(i.c, [0u8; 4].as_ptr(), 4, null_mut()) }),
            ),
        ];
        // fmi3DoStep's out-arguments, each NULL in turn.
        for (k, arg) in [
            "eventHandlingNeeded",
            "terminateSimulation",
            "earlyReturn",
            "lastSuccessfulTime",
        ]
        .into_iter()
        .enumerate()
        {
            let f: Bad = Box::new(move |i| {
                let (mut flags, mut last) = ([false; 3], 0.0);
                let [e, t, r] = flags.each_mut();
                let (e, t, r) = (out(e, 0, k), out(t, 1, k), out(r, 2, k));
                // SAFETY: as above; the other out-arguments are valid.
                unsafe { (i.api.do_step)(i.c, H, H, true, e, t, r, out(&mut last, 3, k)) }
            });
            checks.push(("fmi3DoStep", arg, Reach::StepMode, f));
        }
        for (what, arg, r, f) in &checks {
            cases.case(format!("{id}: {what} with {arg} NULL"), |c| {
                refused(c, &api, m, *r, what, arg, f)
            });
        }
        if has_clock(m) {
            let clock = clock_vr(m);
            let mut clocked: Vec<(&str, &str, Bad)> = vec![
                (
                    "fmi3SetClock",
                    "values",
                    Box::new(move |i| unsafe { (i.api.set_clock)(i.c, &clock, 1, null()) }),
                ),
                (
                    "fmi3SetClock",
                    "valueReferences",
                    Box::new(|i| unsafe { (i.api.set_clock)(i.c, null(), 1, [true].as_ptr()) }),
                ),
                (
                    "fmi3GetIntervalDecimal",
                    "intervals",
                    Box::new(move |i| unsafe {
                        (i.api.get_interval_decimal)(i.c, &clock, 1, null_mut(), &mut 0)
                    }),
                ),
                (
                    "fmi3GetIntervalDecimal",
                    "qualifiers",
                    Box::new(move |i| unsafe {
                        (i.api.get_interval_decimal)(i.c, &clock, 1, &mut 0.0, null_mut())
                    }),
                ),
                (
                    "fmi3GetShiftDecimal",
                    "shifts",
                    Box::new(move |i| unsafe {
                        (i.api.get_shift_decimal)(i.c, &clock, 1, null_mut())
                    }),
                ),
            ];
            // fmi3UpdateDiscreteStates' first and last out-arguments, each NULL in turn.
            for (k, arg) in [(0, "discreteStatesNeedUpdate"), (5, "nextEventTime")] {
                let f: Bad = Box::new(move |i| {
                    let (mut flags, mut next) = ([false; 5], 0.0);
                    let [a, b, c, d, e] = flags.each_mut();
                    let (a, next) = (out(a, 0, k), out(&mut next, 5, k));
                    // SAFETY: as above; the other out-arguments are valid.
                    unsafe { (i.api.update_discrete_states)(i.c, a, b, c, d, e, next) }
                });
                clocked.push(("fmi3UpdateDiscreteStates", arg, f));
            }
            for (what, arg, f) in &clocked {
                cases.case(format!("{id}: {what} with {arg} NULL"), |c| {
                    refused(c, &api, m, Reach::EventMode, what, arg, f)
                });
            }
        }
    });
}

// ----- value references and values -------------------------------------------------------

#[test]
fn value_references_types_and_sizes_are_checked() {
    per_model("fmi3-values", load, |cases, m, api| {
        let l: Layout3 = layout3(m);
        let id = m.identifier;
        let array = l
            .variables
            .iter()
            .find(|v| v.count > 1 && v.decl.ty == VarType::Real)
            .unwrap();
        let unknown = l.time_vr + 2;
        let bad: Vec<(String, Vec<u32>, usize, &str)> = vec![
            (
                format!("unknown value reference {unknown}"),
                vec![unknown],
                1,
                "unknown value reference",
            ),
            (
                format!("element 2 of {}", array.name()),
                vec![array.vr + 1],
                1,
                "FMI 3 reads and writes an array whole",
            ),
            (
                format!("{} with nValues one short", array.name()),
                vec![array.vr],
                array.count - 1,
                "nValues",
            ),
            (
                format!("{} with nValues one more", array.name()),
                vec![array.vr],
                array.count + 1,
                "nValues",
            ),
        ];
        for (what, vrs, n, needle) in &bad {
            cases.case(format!("{id}: get {what}"), |c| {
                let mut i = reach(&api, m, Reach::StepMode).unwrap();
                let (s, _) = i.get_f64(vrs, *n);
                c.status(s, ERROR, what);
                c.expect(i.last_message().contains(needle), || i.last_message());
            });
        }
        cases.case(
            format!("{id}: time reads as the time reached, and cannot be set"),
            |c| {
                let mut i = reach(&api, m, Reach::StepMode).unwrap();
                let (s, t) = i.get_f64(&[l.time_vr], 1);
                c.status(s, OK, "get time");
                c.expect(t == [H], || format!("time {t:?}"));
                c.status(i.set_f64(&[l.time_vr], &[0.0]), ERROR, "set time");
                c.expect(
                    i.last_message().contains("independent variable time"),
                    || i.last_message(),
                );
            },
        );
        cases.case(
            format!("{id}: a Float64 variable through fmi3GetInt64 names its type"),
            |c| {
                let i = reach(&api, m, Reach::StepMode).unwrap();
                let mut v = vec![0i64; array.count];
                // SAFETY: a live instance; `v` has room for the count.
                let s = unsafe { (api.get_int64)(i.c, &array.vr, 1, v.as_mut_ptr(), v.len()) };
                c.status(s, ERROR, "fmi3GetInt64");
                c.expect(i.last_message().contains("is Float64, not Int64"), || {
                    i.last_message()
                });
            },
        );
        cases.case(format!("{id}: an output cannot be set"), |c| {
            let out = l
                .with_causality(Causality::Output)
                .find(|v| v.decl.ty == VarType::Real)
                .unwrap();
            let mut i = reach(&api, m, Reach::StepMode).unwrap();
            c.status(
                i.set_f64(&[out.vr], &vec![0.0; out.count]),
                ERROR,
                "set output",
            );
            c.expect(i.last_message().contains("it is an output"), || {
                i.last_message()
            });
        });
        if let Some(clock) = l.clock {
            cases.case(format!("{id}: the clock is not a Float64"), |c| {
                let mut i = reach(&api, m, Reach::StepMode).unwrap();
                c.status(i.get_f64(&[clock.vr], 1).0, ERROR, "get clock as Float64");
                c.expect(i.last_message().contains("is a Clock"), || i.last_message());
            });
            cases.case(
                format!("{id}: clocked outputs in Step Mode under event mode"),
                |c| {
                    let mut i = reach(&api, m, Reach::ClockedStepMode).unwrap();
                    let tau = l.variables.iter().find(|v| v.clocked).unwrap();
                    c.status(
                        i.get_f64(&[tau.vr], tau.count).0,
                        ERROR,
                        "get clocked output",
                    );
                    c.expect(i.last_message().contains("clocked by sample_clock"), || {
                        i.last_message()
                    });
                },
            );
        }
        cases.case(format!("{id}: nValueReferences = 0 reads nothing"), |c| {
            let mut i = reach(&api, m, Reach::StepMode).unwrap();
            c.status(i.get_f64(&[], 0).0, OK, "empty get");
        });
    });
}

#[test]
fn non_finite_values_are_refused_unchanged() {
    per_model("fmi3-non-finite", load, |cases, m, api| {
        let l = layout3(m);
        let vars = m.variables();
        for v in l.variables.iter().filter(|v| {
            v.decl.ty == VarType::Real
                && matches!(v.decl.causality, Causality::Input | Causality::Parameter)
        }) {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                cases.case(
                    format!("{} {} = {bad} (last element)", m.identifier, v.name()),
                    |c| {
                        let mut i = reach(&api, m, Reach::Instantiated).unwrap();
                        let mut x: Vec<f64> = vars[v.range()]
                            .iter()
                            .map(|s| s.start.unwrap_or(0.0))
                            .collect();
                        let before = x.clone();
                        *x.last_mut().unwrap() = bad;
                        c.status(i.set_f64(&[v.vr], &x), ERROR, "set");
                        c.expect(i.last_message().contains("not finite"), || i.last_message());
                        let (s, now) = i.get_f64(&[v.vr], v.count);
                        c.status(s, OK, "get after the refused set");
                        c.expect(now == before, || {
                            format!("{now:?} != {before:?}: a value changed")
                        });
                    },
                );
            }
        }
    });
}

// ----- FMU states --------------------------------------------------------------------------

#[test]
fn fmu_states_are_checked_and_never_trusted() {
    per_model("fmi3-fmu-states", load, |cases, m, api| {
        let id = m.identifier;
        cases.case(
            format!("{id}: a saved state restores the run bit for bit, and the mode"),
            |c| {
                let mut i = reach(&api, m, Reach::StepMode).unwrap();
                let outs: Vec<(u32, usize)> = layout3(m)
                    .with_causality(Causality::Output)
                    .filter(|v| v.decl.ty == VarType::Real)
                    .map(|v| (v.vr, v.count))
                    .collect();
                let vrs: Vec<u32> = outs.iter().map(|o| o.0).collect();
                let n: usize = outs.iter().map(|o| o.1).sum();
                let (_, p) = i.get_state();
                let bytes = i.state_bytes(p).unwrap();
                let run = |i: &mut Inst3| -> Vec<f64> {
                    let mut t = H;
                    let mut y = Vec::new();
                    for _ in 0..20 {
                        assert_eq!(i.step(t, H).0, OK);
                        t += H;
                        y.extend(i.get_f64(&vrs, n).1);
                    }
                    y
                };
                let a = run(&mut i);
                c.status(i.set_state(p), OK, "set");
                let b = run(&mut i);
                c.expect(a == b, || "the run after fmi3SetFMUState differs".into());
                let (s, q) = i.deserialize(&bytes);
                c.status(s, OK, "deserialize");
                c.status(i.terminate(), OK, "terminate");
                // Restoring after termination puts the instance back in Step Mode, at H.
                c.status(i.set_state(q), OK, "set after terminate");
                c.expect(run(&mut i) == a, || {
                    "the run after restoring the deserialized state differs".into()
                });
            },
        );
        cases.case(
            format!("{id}: corrupted, truncated and foreign bytes are refused"),
            |c| {
                let mut i = reach(&api, m, Reach::StepMode).unwrap();
                let (_, p) = i.get_state();
                let bytes = i.state_bytes(p).unwrap();
                let mut flipped = bytes.clone();
                let k = bytes.len() / 2;
                flipped[k] ^= 0x40;
                for (what, b, needle) in [
                    ("one bit flipped", flipped, "checksum"),
                    (
                        "truncated",
                        bytes[..bytes.len() - 9].to_vec(),
                        "serialized state",
                    ),
                    ("empty", vec![], "too short"),
                ] {
                    let mut i = reach(&api, m, Reach::StepMode).unwrap();
                    let (s, _) = i.deserialize(&b);
                    c.status(s, ERROR, what);
                    c.expect(i.last_message().contains(needle), || {
                        format!("{what}: {}", i.last_message())
                    });
                }
            },
        );
        cases.case(
            format!("{id}: states of the FMI 2 face are refused, and the other way"),
            |c| {
                let api2 = Api::from_dist(id);
                // An FMI 2 instance of the same binary's model, with a serialized state.
                let sink = Sink::new(Recorder::default());
                let guid = CString::new(m.guid()).unwrap();
                let cb = sink.callbacks();
                // SAFETY: valid strings and callbacks that outlive the instance.
                let c2 = unsafe {
                    (api2.instantiate)(
                        c"fmi2".as_ptr(),
                        fmi_sys::fmi2::fmi2Type_fmi2CoSimulation,
                        guid.as_ptr(),
                        c"file:///x".as_ptr(),
                        &cb,
                        0,
                        0,
                    )
                };
                c.expect(!c2.is_null(), || "fmi2Instantiate".into());
                let mut st2: fmi_sys::fmi2::fmi2FMUstate = null_mut();
                let mut n = 0;
                // SAFETY: a live FMI 2 instance and writable slots.
                let bytes2 = unsafe {
                    (api2.get_fmu_state)(c2, &mut st2);
                    (api2.serialized_size)(c2, st2, &mut n);
                    let mut b = vec![0u8; n];
                    (api2.serialize)(c2, st2, b.as_mut_ptr().cast(), n);
                    b
                };
                let mut i = reach(&api, m, Reach::StepMode).unwrap();
                let (s, _) = i.deserialize(&bytes2);
                c.status(s, ERROR, "FMI 2 bytes into FMI 3");
                c.expect(i.last_message().contains("(FMI 3)"), || i.last_message());
                let mut i = reach(&api, m, Reach::StepMode).unwrap();
                c.status(i.set_state(st2), ERROR, "an FMI 2 state pointer");
                c.expect(i.last_message().contains("not an FMI 3 FMU state"), || {
                    i.last_message()
                });
                // An FMI 2 instance pointer is no FMI 3 instance: refused without a log.
                // SAFETY: the FMU must recognise the foreign pointer by its magic.
                c.status(
                    unsafe { (api.terminate)(c2) },
                    ERROR,
                    "fmi3Terminate on an FMI 2 instance",
                );
                let mut i = reach(&api, m, Reach::StepMode).unwrap();
                let (_, p3) = i.get_state();
                let bytes3 = i.state_bytes(p3).unwrap();
                let mut q: fmi_sys::fmi2::fmi2FMUstate = null_mut();
                // SAFETY: readable bytes and a writable slot; the FMI 2 face must refuse them.
                let s =
                    unsafe { (api2.deserialize)(c2, bytes3.as_ptr().cast(), bytes3.len(), &mut q) };
                c.status(
                    s,
                    fmi_sys::fmi2::fmi2Status_fmi2Error,
                    "FMI 3 bytes into FMI 2",
                );
                // SAFETY: a live FMI 2 instance, freed once.
                unsafe { (api2.free_instance)(c2) };
            },
        );
    });
}

// ----- instantiation and logging -----------------------------------------------------------

fn instantiate_raw(
    api: &Api3,
    name: *const std::ffi::c_char,
    token: *const std::ffi::c_char,
    event_mode: bool,
    n_required: usize,
    sink: &Sink<Recorder>,
) -> fmi3Instance {
    let vr = [0u32];
    // SAFETY: the strings are null or valid; `vr` has one element for n_required <= 1.
    unsafe {
        (api.instantiate_cs)(
            name,
            token,
            c"/nonexistent/resources/".as_ptr(),
            false,
            false,
            event_mode,
            false,
            vr.as_ptr(),
            n_required,
            sink.env(),
            logger3::<Recorder>(),
            None,
        )
    }
}

#[test]
fn instantiation_arguments_are_checked() {
    per_model("fmi3-instantiation", load, |cases, m, api| {
        let id = m.identifier;
        let token = CString::new(m.guid()).unwrap();
        let bad: Vec<(
            &str,
            *const std::ffi::c_char,
            *const std::ffi::c_char,
            bool,
            usize,
            &str,
        )> = vec![
            (
                "a NULL instanceName",
                null(),
                token.as_ptr(),
                false,
                0,
                "instanceName is NULL",
            ),
            (
                "a blank instanceName",
                c"  ".as_ptr(),
                token.as_ptr(),
                false,
                0,
                "white space",
            ),
            (
                "a NULL instantiationToken",
                c"x".as_ptr(),
                null(),
                false,
                0,
                "instantiationToken is NULL",
            ),
            (
                "an unknown token",
                c"x".as_ptr(),
                c"{not-ours}".as_ptr(),
                false,
                0,
                "matches no built-in model",
            ),
            (
                "required intermediate variables",
                c"x".as_ptr(),
                token.as_ptr(),
                false,
                1,
                "intermediateUpdate",
            ),
        ];
        for (what, name, tok, ev, n, needle) in bad {
            cases.case(format!("{id}: {what}"), |c| {
                let sink = Sink::new(Recorder::default());
                let p = instantiate_raw(&api, name, tok, ev, n, &sink);
                c.expect(p.is_null(), || "not NULL".into());
                let r = sink.records();
                c.expect(
                    r.last().is_some_and(|r| {
                        r.status == ERROR
                            && r.message.as_deref().is_some_and(|t| {
                                t.contains(needle) && t.contains("fmi3InstantiateCoSimulation")
                            })
                    }),
                    || format!("{r:?}"),
                );
            });
        }
        cases.case(
            format!(
                "{id}: eventModeUsed is {} ",
                if has_clock(m) { "accepted" } else { "refused" }
            ),
            |c| {
                let sink = Sink::new(Recorder::default());
                let p = instantiate_raw(&api, c"x".as_ptr(), token.as_ptr(), true, 0, &sink);
                c.expect(p.is_null() != has_clock(m), || {
                    format!("{:?}", sink.records())
                });
                if !p.is_null() {
                    // SAFETY: a live instance, freed once.
                    unsafe { (api.free_instance)(p) };
                } else {
                    c.expect(
                        sink.records().last().is_some_and(|r| {
                            r.message
                                .as_deref()
                                .is_some_and(|t| t.contains("hasEventMode = false"))
                        }),
                        || format!("{:?}", sink.records()),
                    );
                }
            },
        );
        cases.case(
            format!("{id}: Model Exchange and Scheduled Execution give NULL with the reason"),
            |c| {
                let sink = Sink::new(Recorder::default());
                // SAFETY: valid strings; the FMU must refuse the interface types it lacks.
                let me = unsafe {
                    (api.instantiate_me)(
                        c"x".as_ptr(),
                        token.as_ptr(),
                        null(),
                        false,
                        false,
                        sink.env(),
                        logger3::<Recorder>(),
                    )
                };
                // SAFETY: as above.
                let se = unsafe {
                    (api.instantiate_se)(
                        c"x".as_ptr(),
                        token.as_ptr(),
                        null(),
                        false,
                        false,
                        sink.env(),
                        logger3::<Recorder>(),
                        None,
                        None,
                        None,
                    )
                };
                c.expect(me.is_null() && se.is_null(), || "not NULL".into());
                let r = sink.records();
                c.expect(
                    r.len() == 2
                        && r.iter().all(|r| {
                            r.message
                                .as_deref()
                                .is_some_and(|t| t.contains("Co-Simulation only"))
                        }),
                    || format!("{r:?}"),
                );
            },
        );
        cases.case(format!("{id}: a NULL logMessage is never called"), |c| {
            // SAFETY: valid strings, no logger: errors must then not be logged at all.
            let no_logger = |token: &CStr| unsafe {
                (api.instantiate_cs)(
                    c"x".as_ptr(),
                    token.as_ptr(),
                    null(),
                    false,
                    true,
                    false,
                    false,
                    null(),
                    0,
                    null_mut(),
                    None,
                    None,
                )
            };
            let p = no_logger(c"{not-ours}");
            c.expect(p.is_null(), || "not NULL".into());
            // A good token: the instance works without a logger.
            let p = no_logger(&token);
            c.expect(!p.is_null(), || "NULL".into());
            // SAFETY: a live instance; an error path that would log.
            unsafe {
                c.status(
                    (api.do_step)(
                        p, 0.0, H, true, &mut false, &mut false, &mut false, &mut 0.0,
                    ),
                    ERROR,
                    "step when instantiated",
                );
                (api.free_instance)(p);
            }
        });
    });
}

#[test]
fn logging_follows_logging_on_and_the_categories() {
    per_model("fmi3-logging", load, |cases, m, api| {
        let id = m.identifier;
        // An instance with logging on that asks for one category, and how that must end.
        let logging_on = |c: &mut Case, name, (category, want): (&CStr, _)| {
            let mut i = Inst3::new(&api, m.guid(), name, false, true).unwrap();
            let what = format!("set {category:?}");
            c.status(i.set_debug_logging(true, &[category]), want, &what);
            i
        };
        cases.case(
            format!("{id}: with logging off only errors are logged"),
            |c| {
                let mut i = Inst3::new(&api, m.guid(), "quiet", false, false).unwrap();
                i.enter_init(0.0, None);
                i.exit_init();
                i.step(0.0, H);
                let r = i.records();
                c.expect(r.iter().all(|r| r.status == 1 || r.status == ERROR), || {
                    format!("{r:?}")
                });
            },
        );
        cases.case(
            format!("{id}: logCalls logs every call with its arguments"),
            |c| {
                let mut i = logging_on(c, "chatty", (c"logCalls", OK));
                i.enter_init(0.0, None);
                i.exit_init();
                i.step(0.0, H);
                let r = i.records();
                c.expect(
                    r.iter().any(|r| {
                        r.category.as_deref() == Some("logCalls")
                            && r.message.as_deref().is_some_and(|t| {
                                t.starts_with("fmi3DoStep(currentCommunicationPoint=0")
                            })
                    }),
                    || format!("{r:?}"),
                );
            },
        );
        cases.case(
            format!("{id}: an unknown category is refused with the declared ones"),
            |c| {
                let i = logging_on(c, "x", (c"logNonsense", ERROR));
                c.expect(i.last_message().contains("logStatusError"), || {
                    i.last_message()
                });
            },
        );
    });
}
