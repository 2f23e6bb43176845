//! FMI 2.0.4 Co-Simulation conformance matrix, through the raw C API of the built FMUs.
//!
//! What is loaded: for every model in `MODELS`, the `binaries/linux64/<id>.so` extracted from
//! `dist/<id>.fmu` (the file an importer loads; `./test.sh` runs `./build-fmu.sh` first). A
//! missing FMU fails the test. Each model's copy is extracted to its own directory, so the
//! library is also loaded several times in one process under different file names.
//!
//! The table of allowed calls (FMI 2.0.4, section 4.2.4) is written out here independently of
//! the layer's own masks. Every one of the 34 functions is called in every reachable state
//! and the status is checked against the table; the state the instance is in afterwards is
//! identified by probe calls (each on a fresh copy of the same call sequence) and compared
//! with the state the standard prescribes. States that cannot be reached:
//! - stepInProgress / stepCanceled: only after `fmi2DoStep` returned `fmi2Pending`
//!   (`canRunAsynchronuously` is false: every step completes before `fmi2DoStep` returns);
//! - stepFailed: only after `fmi2DoStep` returned `fmi2Discard`; these FMUs report a failed
//!   step with `fmi2Error` (then the instance is in the error state, as the standard allows);
//! - fatal: never entered; even a panic inside the layer is caught and reported as `fmi2Error`.
//!
//! Then: null pointers for every pointer argument, `nvr = 0`, unknown value references, type
//! and causality mismatches, NaN/±Inf/±1e308 for every Real input and parameter, bad step
//! sizes and communication points, FMU state misuse, instantiation arguments and the logger.
//! Each group prints how many cases it ran; every case asserts its status and, where the
//! standard says the instance stays usable, that it is.
//!
//! The logger is the test kit's (`astsmc_testkit::logger`): C code formats each message with
//! the C library, as a C importer would, and the recorder keeps the format string beside the
//! text, so the tests check that the layer always passes exactly `"%s"`. The FMUs ship
//! `binaries/linux64` only, hence this module is x86_64 Linux only.
#![cfg(all(target_arch = "x86_64", target_os = "linux"))]

use std::ffi::{CStr, CString, c_char};
use std::ptr::{null, null_mut};

use astsmc_fmu::fmi::model::{Causality, VarType, Variability};
use astsmc_testkit::dist::{Api, SYMBOLS};
use astsmc_testkit::inst2::success;
use astsmc_testkit::{ModelEntry, Recorder, reals, vrs_where};
use fmi_sys::fmi2::*;

const OK: fmi2Status = fmi2Status_fmi2OK;
const WARNING: fmi2Status = fmi2Status_fmi2Warning;
const DISCARD: fmi2Status = fmi2Status_fmi2Discard;
const ERROR: fmi2Status = fmi2Status_fmi2Error;
/// Not an FMI status: a function without a status (fmi2GetVersion, ...) gave a wrong result.
const WRONG: fmi2Status = 99;
const H: f64 = 1e-3;

// ----- the library -----------------------------------------------------------------------

/// Extracts `dist/<id>.fmu` and loads its binary; panics (fails) if the FMU is missing.
fn load(m: &ModelEntry) -> Api {
    Api::from_dist(m.identifier)
}

// ----- the logger ------------------------------------------------------------------------

/// One call of the logger, as received (the message formatted by the C library).
type Rec = astsmc_testkit::Record;

/// Where one instance's logger calls go; its address is the componentEnvironment.
type Sink = astsmc_testkit::Sink<Recorder>;

fn callbacks(sink: &Sink) -> Box<fmi2CallbackFunctions> {
    Box::new(sink.callbacks())
}

fn new_sink() -> Box<Sink> {
    Sink::new(Recorder::default())
}

// ----- one instance (the kit's FMI 2 driver) ---------------------------------------------

type Inst<'a> = astsmc_testkit::inst2::Inst2<'a>;

/// A new instance of `m` named `name`, or None if fmi2Instantiate refuses.
fn new_inst<'a>(api: &'a Api, m: &ModelEntry, name: &str, logging_on: bool) -> Option<Inst<'a>> {
    Inst::new(api, m.guid(), name, logging_on)
}

// ----- model facts -----------------------------------------------------------------------

fn is_int(ty: VarType) -> bool {
    matches!(ty, VarType::Integer | VarType::Enumeration(_))
}

/// Variables of `kind` settable before initialization is exited (parameters and inputs).
fn settable_before(m: &ModelEntry, kind: fn(VarType) -> bool) -> Vec<u32> {
    vrs_where(m, |d| {
        kind(d.ty)
            && matches!(d.causality, Causality::Parameter | Causality::Input)
            && d.variability != Variability::Constant
    })
}

/// Variables of `kind` settable in step-complete state (inputs and tunable parameters).
fn settable_in_step(m: &ModelEntry, kind: fn(VarType) -> bool) -> Vec<u32> {
    vrs_where(m, |d| {
        kind(d.ty)
            && (d.causality == Causality::Input
                || (d.causality == Causality::Parameter && d.variability == Variability::Tunable))
    })
}

fn real_outputs(m: &ModelEntry) -> Vec<u32> {
    reals(m, Causality::Output)
}

fn is_real(t: VarType) -> bool {
    t == VarType::Real
}
fn is_bool(t: VarType) -> bool {
    t == VarType::Boolean
}

fn start_of(m: &ModelEntry, vr: u32) -> f64 {
    m.variables()[vr as usize].start.unwrap_or(0.0)
}

// ----- the standard's table --------------------------------------------------------------

/// A field-less enum and the array of all its variants in declaration order, written once.
macro_rules! enum_with_all {
    ($(#[$doc:meta])* $name:ident, $all:ident: [$($(#[$vdoc:meta])* $v:ident),* $(,)?]) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        enum $name {
            $($(#[$vdoc])* $v),*
        }
        const $all: [$name; [$(stringify!($v)),*].len()] = [$($name::$v),*];
    };
}

enum_with_all! {
    /// The states of the standard's state machine.
    St, ALL_ST: [
        Start,
        Instantiated,
        InitMode,
        StepComplete,
        StepInProgress,
        StepFailed,
        StepCanceled,
        Terminated,
        Error,
        Fatal,
    ]
}
use St::*;

enum_with_all! {
    /// The 34 functions of FMI 2.0 Co-Simulation, in the order of `SYMBOLS`.
    F, ALL_F: [
        GetTypesPlatform,
        GetVersion,
        SetDebugLogging,
        Instantiate,
        FreeInstance,
        SetupExperiment,
        EnterInit,
        ExitInit,
        Terminate,
        Reset,
        GetReal,
        GetInteger,
        GetBoolean,
        GetString,
        SetReal,
        SetInteger,
        SetBoolean,
        SetString,
        GetFmuState,
        SetFmuState,
        FreeFmuState,
        SerializedSize,
        Serialize,
        DeSerialize,
        GetDirectionalDerivative,
        SetRealInputDerivatives,
        GetRealOutputDerivatives,
        DoStep,
        CancelStep,
        GetStatus,
        GetRealStatus,
        GetIntegerStatus,
        GetBooleanStatus,
        GetStringStatus,
    ]
}

/// The C name; `SYMBOLS` (loaded) is in the same order.
fn c_name(f: F) -> &'static str {
    SYMBOLS[ALL_F.iter().position(|&g| g == f).unwrap()]
}

/// FMI 2.0.4 section 4.2.4, "state machine of calling sequence from master to slave" (the
/// Co-Simulation table): the states in which each function may be called. Written from the
/// standard, not from the layer.
fn allowed_in(f: F) -> Vec<St> {
    // Where the standard's row is mostly marked: every state but those listed.
    let all_but = |except: &[St]| ALL_ST.into_iter().filter(|s| !except.contains(s)).collect();
    let live_not_in_progress = || all_but(&[Start, StepInProgress, Fatal]);
    let getters = || all_but(&[Start, Instantiated, StepInProgress, Fatal]);
    let setters = || vec![Instantiated, InitMode, StepComplete];
    match f {
        F::GetTypesPlatform | F::GetVersion => ALL_ST.to_vec(),
        F::SetDebugLogging => all_but(&[Start, Fatal]),
        F::Instantiate => vec![Start],
        F::FreeInstance | F::Reset => live_not_in_progress(),
        F::SetupExperiment | F::EnterInit => vec![Instantiated],
        F::ExitInit => vec![InitMode],
        F::Terminate => vec![StepComplete, StepFailed],
        F::GetReal | F::GetInteger | F::GetBoolean | F::GetString => getters(),
        F::SetReal | F::SetInteger | F::SetBoolean | F::SetString => setters(),
        F::GetFmuState
        | F::SetFmuState
        | F::FreeFmuState
        | F::SerializedSize
        | F::Serialize
        | F::DeSerialize => live_not_in_progress(),
        F::GetDirectionalDerivative => getters(),
        F::SetRealInputDerivatives => setters(),
        F::GetRealOutputDerivatives => {
            vec![StepComplete, StepFailed, StepCanceled, Terminated, Error]
        }
        F::DoStep => vec![StepComplete],
        F::CancelStep => vec![StepInProgress],
        F::GetStatus
        | F::GetRealStatus
        | F::GetIntegerStatus
        | F::GetBooleanStatus
        | F::GetStringStatus => vec![StepComplete, StepInProgress, StepFailed, Terminated],
    }
}

fn allowed(f: F, s: St) -> bool {
    allowed_in(f).contains(&s)
}

/// The status of an allowed call with valid arguments, as these FMUs document it: the
/// optional functions they do not provide (capability flags false) return fmi2Error with a
/// reason; status kinds they cannot report give fmi2Discard (standard, section 4.2.3).
fn status_when_allowed(f: F) -> fmi2Status {
    match f {
        F::GetDirectionalDerivative | F::SetRealInputDerivatives | F::GetRealOutputDerivatives => {
            ERROR
        }
        // Asked for fmi2DoStepStatus / fmi2PendingStatus, which exist only after fmi2Pending.
        F::GetStatus | F::GetIntegerStatus | F::GetStringStatus => DISCARD,
        _ => OK,
    }
}

/// The state after a call in `s` that returned `status`; None: the instance is gone.
fn next_state(f: F, s: St, status: fmi2Status) -> Option<St> {
    if status == ERROR {
        return Some(Error);
    }
    if status != OK {
        return Some(s);
    }
    Some(match f {
        F::FreeInstance => return None,
        F::EnterInit => InitMode,
        F::ExitInit | F::DoStep => StepComplete,
        F::Terminate => Terminated,
        F::Reset => Instantiated,
        _ => s,
    })
}

enum_with_all! {
    /// Reachable states, with how the instance is driven there.
    Reach, REACHABLE: [
        Instantiated,
        InitMode,
        StepComplete,
        Terminated,
        /// fmi2Error from an illegal call in the instantiated state.
        ErrorFromInstantiated,
        /// fmi2Error from an unknown value reference after a step.
        ErrorFromStepComplete,
    ]
}

impl Reach {
    fn state(self) -> St {
        match self {
            Reach::Instantiated => Instantiated,
            Reach::InitMode => InitMode,
            Reach::StepComplete => StepComplete,
            Reach::Terminated => Terminated,
            Reach::ErrorFromInstantiated | Reach::ErrorFromStepComplete => Error,
        }
    }
}

/// A new instance driven to `r`, each call checked.
fn reach<'a>(api: &'a Api, m: &ModelEntry, r: Reach) -> Result<Inst<'a>, String> {
    let mut i = new_inst(api, m, "conformance", false).ok_or("fmi2Instantiate gave NULL")?;
    let expect = |what: &str, s: fmi2Status| {
        if success(s) {
            Ok(())
        } else {
            Err(format!("driving to {r:?}: {what} gave {s}"))
        }
    };
    match r {
        Reach::Instantiated => {}
        Reach::ErrorFromInstantiated => {
            let s = i.step(H);
            if s != ERROR {
                return Err(format!("fmi2DoStep when instantiated gave {s}"));
            }
        }
        _ => {
            expect("setup", i.setup(None))?;
            expect("enter", i.enter())?;
            if r != Reach::InitMode {
                expect("exit", i.exit())?;
                expect("step", i.step(H))?;
            }
            match r {
                Reach::Terminated => expect("terminate", i.terminate())?,
                Reach::ErrorFromStepComplete => {
                    let (s, _) = i.get_real(&[m.variables().len() as u32]);
                    if s != ERROR {
                        return Err(format!("unknown value reference gave {s}"));
                    }
                }
                _ => {}
            }
        }
    }
    Ok(i)
}

/// Probe calls that tell the reachable states apart; each runs on a fresh copy.
const PROBES: [F; 5] = [
    F::SetupExperiment,
    F::ExitInit,
    F::DoStep,
    F::GetReal,
    F::GetRealStatus,
];
const IDENTIFIABLE: [St; 5] = [Instantiated, InitMode, StepComplete, Terminated, Error];

fn probe(i: &mut Inst, f: F) -> fmi2Status {
    match f {
        F::SetupExperiment => i.setup(None),
        F::ExitInit => i.exit(),
        F::DoStep => i.step(H),
        F::GetReal => i.get_real(&[]).0,
        F::GetRealStatus => i.real_status(fmi2StatusKind_fmi2LastSuccessfulTime).0,
        _ => unreachable!(),
    }
}

fn signature(s: St) -> [bool; 5] {
    PROBES.map(|p| allowed(p, s))
}

/// The state an instance made by `make` is in, from the probes' statuses.
fn identify<'a>(make: &dyn Fn() -> Result<Inst<'a>, String>) -> Result<St, String> {
    let mut sig = [false; 5];
    for (k, &p) in PROBES.iter().enumerate() {
        let mut i = make()?;
        let s = probe(&mut i, p);
        if !success(s) && s != ERROR {
            return Err(format!("probe {} gave {s}", c_name(p)));
        }
        sig[k] = success(s);
    }
    IDENTIFIABLE
        .iter()
        .copied()
        .find(|&st| signature(st) == sig)
        .ok_or_else(|| format!("probe statuses {sig:?} fit no state"))
}

// ----- cases (the test kit's) -------------------------------------------------------------

use astsmc_testkit::cases::{Case, Cases};
use astsmc_testkit::matrix::{
    FromState, assert_told_apart, per_model, state_afterwards, state_note,
};

fn models() -> &'static [ModelEntry] {
    assert!(!astsmc_testkit::models().is_empty());
    astsmc_testkit::models()
}

// ----- the matrix ------------------------------------------------------------------------

/// Calls `f` with valid arguments in the instance's current state `s`; returns its status
/// (WRONG for a status-less function that gave a wrong result) and what went wrong besides.
fn call(i: &mut Inst, m: &ModelEntry, f: F, s: St) -> (fmi2Status, Vec<String>) {
    let mut notes = Vec::new();
    let in_step = matches!(s, StepComplete | Terminated | Error);
    let pick = |kind: fn(VarType) -> bool| -> Vec<u32> {
        let v = if in_step {
            settable_in_step(m, kind)
        } else {
            settable_before(m, kind)
        };
        v.into_iter().take(1).collect()
    };
    let first_of = |kind: fn(VarType) -> bool| -> Vec<u32> {
        vrs_where(m, |d| kind(d.ty)).into_iter().take(1).collect()
    };
    let status = match f {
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
        F::GetReal => {
            let vrs = first_of(is_real);
            let (st, y) = i.get_real(&vrs);
            if st == OK && !y.iter().all(|x| x.is_finite()) {
                notes.push(format!("fmi2GetReal gave {y:?}"));
            }
            st
        }
        F::GetInteger => i.get_integer(&first_of(is_int)).0,
        F::GetBoolean => {
            let (st, y) = i.get_boolean(&first_of(is_bool));
            if st == OK && !y.iter().all(|&b| b == 0 || b == 1) {
                notes.push(format!("fmi2GetBoolean gave {y:?}"));
            }
            st
        }
        F::GetString => i.get_string(&[]),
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
        F::GetFmuState => {
            let (st, p) = i.get_state();
            if st == OK && p.is_null() {
                notes.push("fmi2GetFMUstate gave OK and NULL".into());
            }
            st
        }
        F::SetFmuState | F::FreeFmuState | F::SerializedSize | F::Serialize | F::DeSerialize => {
            // A state of this instance taken in this very state (allowed in every live state).
            let (st, p) = i.get_state();
            let Some(bytes) = (st == OK).then(|| i.state_bytes(p)).flatten() else {
                notes.push("could not prepare an FMU state".into());
                return (WRONG, notes);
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
        // One-element arrays, a count of one each (the first real output or real variable).
        F::GetDirectionalDerivative => {
            let (unknown, known) = (real_outputs(m), first_of(is_real));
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
            let (vrs, order, v) = (first_of(is_real), [1], [0.0]);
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
        F::DoStep => i.step(H),
        // SAFETY: live instance.
        F::CancelStep => unsafe { (i.api.cancel_step)(i.c) },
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
    };
    (status, notes)
}

/// The status the standard (and these FMUs' documented choices) give `f` in state `s`.
fn expected_status(f: F, s: St) -> fmi2Status {
    match f {
        // No instance argument: valid whatever state an existing instance is in.
        F::GetTypesPlatform | F::GetVersion | F::Instantiate => OK,
        _ if allowed(f, s) => status_when_allowed(f),
        _ => ERROR,
    }
}

#[test]
fn all_34_functions_are_exported_under_the_standard_names() {
    let mut cases = Cases::new("exports");
    assert_eq!(SYMBOLS.len(), 34);
    let layer: std::collections::BTreeSet<&str> =
        astsmc_fmu::fmi::ffi::EXPORTED.iter().copied().collect();
    let ours: std::collections::BTreeSet<&str> = SYMBOLS.iter().copied().collect();
    cases.case(
        "the layer exports exactly the header's 34 CS functions",
        |c| {
            c.expect(layer == ours, || {
                format!("layer {layer:?} vs header {ours:?}")
            });
        },
    );
    for m in models() {
        // Loading resolves every symbol (a missing one panics there).
        cases.case(format!("{}: 34 symbols resolve", m.identifier), |_| {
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
                    let want = expected_status(f, s);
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
fn null_component_call(api: &Api, f: F) -> fmi2Status {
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

// ----- pointer arguments -----------------------------------------------------------------

/// A fresh instance in `r` (panics if it cannot be reached: the matrix reports why).
fn at<'a>(api: &'a Api, m: &ModelEntry, r: Reach) -> Inst<'a> {
    reach(api, m, r).unwrap_or_else(|e| panic!("{}: {e}", m.identifier))
}

/// Runs `f` on a fresh instance in `r`; expects `want`, an error log naming `words` when
/// `want` is fmi2Error, and that the instance recovers after fmi2Reset.
fn refused(
    c: &mut Case,
    api: &Api,
    m: &ModelEntry,
    r: Reach,
    want: fmi2Status,
    words: &[&str],
    f: impl FnOnce(&mut Inst) -> fmi2Status,
) {
    let mut i = at(api, m, r);
    let before = i.n_recs();
    let got = f(&mut i);
    c.status(got, want, words.first().copied().unwrap_or("call"));
    if want == ERROR {
        c.expect(i.logged_error(before, words), || {
            format!("no error logged with {words:?}: {:?}", i.last_message())
        });
    }
    c.result(i.log_is_well_formed());
    c.result(i.recovers());
}

#[test]
fn null_pointers_are_refused_for_every_pointer_argument() {
    per_model("null-pointers", load, |cases, m, api| {
        let id = m.identifier;
        let any_real = vrs_where(m, |d| is_real(d.ty))[0];
        let vr = [any_real];
        let sc = Reach::StepComplete;
        let ins = Reach::Instantiated;
        macro_rules! case {
            ($name:expr, $r:expr, $want:expr, $words:expr, $f:expr) => {
                cases.case(format!("{id}: {}", $name), |c| {
                    refused(c, &api, m, $r, $want, $words, $f)
                })
            };
        }
        // SAFETY (all closures below): live instance; each non-null pointer is valid for the
        // count passed; the null ones are what the case is about.
        case!(
            "SetDebugLogging categories=NULL, n=1",
            sc,
            ERROR,
            &["fmi2SetDebugLogging", "categories"],
            |i| unsafe { (i.api.set_debug_logging)(i.c, 1, 1, null()) }
        );
        case!(
            "SetDebugLogging categories[0]=NULL",
            sc,
            ERROR,
            &["fmi2SetDebugLogging", "categories[0]"],
            |i| unsafe {
                let cats = [null::<c_char>()];
                (i.api.set_debug_logging)(i.c, 1, 1, cats.as_ptr())
            }
        );
        case!(
            "SetDebugLogging categories=NULL, n=0",
            sc,
            OK,
            &[],
            |i| unsafe { (i.api.set_debug_logging)(i.c, 1, 0, null()) }
        );
        /// A getter or a setter of values of type `T`.
        enum Access<T> {
            Get(unsafe extern "C" fn(fmi2Component, *const u32, usize, *mut T) -> fmi2Status),
            Set(unsafe extern "C" fn(fmi2Component, *const u32, usize, *const T) -> fmi2Status),
        }
        use Access::{Get, Set};
        /// The three cases of one getter (after a step) or setter (when instantiated) on `vr`
        /// with a value `x`: vr NULL and value NULL (nvr = 1, refused naming the argument),
        /// both NULL with nvr = 0 (nothing to read: OK).
        fn vr_value_cases<T: Copy>(
            cases: &mut Cases,
            (api, m): (&Api, &ModelEntry),
            (name, f): (&str, Access<T>),
            vr: &[u32],
            x: T,
        ) {
            let id = m.identifier;
            let r = match f {
                Get(_) => Reach::StepComplete,
                Set(_) => Reach::Instantiated,
            };
            let call = |c, vrs, n, no_value: bool| {
                let mut slot = [x];
                let (out, value) = match no_value {
                    true => (null_mut(), null()),
                    false => (slot.as_mut_ptr(), slot.as_ptr()),
                };
                // SAFETY: value valid for one element or NULL, vrs valid for n or NULL, as
                // the case is about.
                unsafe {
                    match f {
                        Get(g) => g(c, vrs, n, out),
                        Set(s) => s(c, vrs, n, value),
                    }
                }
            };
            for (what, vrs, n, no_value, want, words) in [
                (
                    "vr=NULL, nvr=1",
                    null(),
                    1,
                    false,
                    ERROR,
                    &[name, "vr[]"][..],
                ),
                (
                    "value=NULL, nvr=1",
                    vr.as_ptr(),
                    1,
                    true,
                    ERROR,
                    &[name, "value[]"],
                ),
                ("vr=value=NULL, nvr=0", null(), 0, true, OK, &[]),
            ] {
                cases.case(format!("{id}: {name} {what}"), |c| {
                    refused(c, api, m, r, want, words, |i| call(i.c, vrs, n, no_value))
                });
            }
        }
        let at = (&api, m);
        vr_value_cases(cases, at, ("fmi2GetReal", Get(api.get_real)), &vr, 0.0);
        vr_value_cases(cases, at, ("fmi2GetInteger", Get(api.get_integer)), &vr, 0);
        vr_value_cases(cases, at, ("fmi2GetBoolean", Get(api.get_boolean)), &vr, 0);
        let nul: fmi2String = null();
        vr_value_cases(cases, at, ("fmi2GetString", Get(api.get_string)), &vr, nul);
        let pv = [settable_before(m, is_real)[0]];
        let x = start_of(m, pv[0]);
        vr_value_cases(cases, at, ("fmi2SetReal", Set(api.set_real)), &pv, x);
        vr_value_cases(cases, at, ("fmi2SetInteger", Set(api.set_integer)), &pv, 0);
        vr_value_cases(cases, at, ("fmi2SetBoolean", Set(api.set_boolean)), &pv, 0);
        let text = c"x".as_ptr();
        vr_value_cases(cases, at, ("fmi2SetString", Set(api.set_string)), &pv, text);

        case!(
            "GetFMUstate FMUstate=NULL",
            sc,
            ERROR,
            &["fmi2GetFMUstate", "NULL"],
            |i| unsafe { (i.api.get_fmu_state)(i.c, null_mut()) }
        );
        case!(
            "SetFMUstate FMUstate=NULL",
            sc,
            ERROR,
            &["fmi2SetFMUstate", "NULL"],
            |i| unsafe { (i.api.set_fmu_state)(i.c, null_mut()) }
        );
        // The standard frees nothing for a NULL *FMUstate; with no slot at all there is
        // nowhere to write the NULL it returns: documented as an error.
        case!(
            "FreeFMUstate FMUstate=NULL",
            sc,
            ERROR,
            &["fmi2FreeFMUstate", "NULL"],
            |i| unsafe { (i.api.free_fmu_state)(i.c, null_mut()) }
        );
        case!("FreeFMUstate *FMUstate=NULL", sc, OK, &[], |i| unsafe {
            let mut s: fmi2FMUstate = null_mut();
            (i.api.free_fmu_state)(i.c, &mut s)
        });
        case!(
            "SerializedFMUstateSize FMUstate=NULL",
            sc,
            ERROR,
            &["fmi2SerializedFMUstateSize", "NULL"],
            |i| unsafe {
                let mut n = 0usize;
                (i.api.serialized_size)(i.c, null_mut(), &mut n)
            }
        );
        case!(
            "SerializedFMUstateSize size=NULL",
            sc,
            ERROR,
            &["fmi2SerializedFMUstateSize", "size"],
            |i| {
                let (_, s) = i.get_state();
                // SAFETY: s is a live state of this instance; size is the NULL under test.
                unsafe { (i.api.serialized_size)(i.c, s, null_mut()) }
            }
        );
        case!(
            "SerializeFMUstate FMUstate=NULL",
            sc,
            ERROR,
            &["fmi2SerializeFMUstate", "NULL"],
            |i| unsafe {
                let mut b = [0 as fmi2Byte; 4096];
                (i.api.serialize)(i.c, null_mut(), b.as_mut_ptr(), b.len())
            }
        );
        case!(
            "SerializeFMUstate serializedState=NULL",
            sc,
            ERROR,
            &["fmi2SerializeFMUstate", "serializedState"],
            |i| {
                let (_, s) = i.get_state();
                let (_, n) = i.serialized_size(s);
                // SAFETY: s is a live state; the buffer is the NULL under test.
                unsafe { (i.api.serialize)(i.c, s, null_mut(), n) }
            }
        );
        case!(
            "DeSerializeFMUstate serializedState=NULL",
            sc,
            ERROR,
            &["fmi2DeSerializeFMUstate", "serializedState"],
            |i| {
                let (_, s) = i.get_state();
                let n = i.state_bytes(s).map_or(64, |b| b.len());
                let mut out: fmi2FMUstate = null_mut();
                // SAFETY: the bytes pointer is the NULL under test.
                unsafe { (i.api.deserialize)(i.c, null(), n, &mut out) }
            }
        );
        case!(
            "DeSerializeFMUstate FMUstate=NULL",
            sc,
            ERROR,
            &["fmi2DeSerializeFMUstate", "NULL"],
            |i| {
                let (_, s) = i.get_state();
                let b = i.state_bytes(s).unwrap_or_default();
                // SAFETY: b is readable for its length; the slot is the NULL under test.
                unsafe { (i.api.deserialize)(i.c, b.as_ptr().cast(), b.len(), null_mut()) }
            }
        );
        case!(
            "GetDirectionalDerivative all NULL",
            sc,
            ERROR,
            &["fmi2GetDirectionalDerivative"],
            |i| unsafe {
                (i.api.get_directional_derivative)(i.c, null(), 1, null(), 1, null(), null_mut())
            }
        );
        case!(
            "SetRealInputDerivatives all NULL",
            ins,
            ERROR,
            &["fmi2SetRealInputDerivatives"],
            |i| unsafe { (i.api.set_real_input_derivatives)(i.c, null(), 1, null(), null()) }
        );
        case!(
            "GetRealOutputDerivatives all NULL",
            sc,
            ERROR,
            &["fmi2GetRealOutputDerivatives"],
            |i| unsafe { (i.api.get_real_output_derivatives)(i.c, null(), 1, null(), null_mut()) }
        );
        case!(
            "GetStatus value=NULL",
            sc,
            ERROR,
            &["fmi2GetStatus", "NULL"],
            |i| unsafe { (i.api.get_status)(i.c, fmi2StatusKind_fmi2DoStepStatus, null_mut()) }
        );
        case!(
            "GetRealStatus value=NULL",
            sc,
            ERROR,
            &["fmi2GetRealStatus", "NULL"],
            |i| unsafe {
                (i.api.get_real_status)(i.c, fmi2StatusKind_fmi2LastSuccessfulTime, null_mut())
            }
        );
        case!(
            "GetIntegerStatus value=NULL",
            sc,
            ERROR,
            &["fmi2GetIntegerStatus", "NULL"],
            |i| unsafe {
                (i.api.get_integer_status)(i.c, fmi2StatusKind_fmi2DoStepStatus, null_mut())
            }
        );
        case!(
            "GetBooleanStatus value=NULL",
            sc,
            ERROR,
            &["fmi2GetBooleanStatus", "NULL"],
            |i| unsafe {
                (i.api.get_boolean_status)(i.c, fmi2StatusKind_fmi2Terminated, null_mut())
            }
        );
        case!(
            "GetStringStatus value=NULL",
            sc,
            ERROR,
            &["fmi2GetStringStatus", "NULL"],
            |i| unsafe {
                (i.api.get_string_status)(i.c, fmi2StatusKind_fmi2PendingStatus, null_mut())
            }
        );
        // Our own pointers passed where the other kind is expected (both are checked by a
        // tag in their first word before use).
        case!("an FMU state passed as the instance", sc, ERROR, &[], |i| {
            let (_, s) = i.get_state();
            // SAFETY: s is a live allocation of this library; the FMU must not take it for
            // an instance.
            let st = unsafe { (i.api.do_step)(s, i.t, H, 1) };
            // The instance itself was not involved: restore the expected error state.
            i.step_at(-1.0, H);
            st
        });
        case!(
            "an instance passed as the FMU state",
            sc,
            ERROR,
            &["fmi2SetFMUstate"],
            |i| unsafe { (i.api.set_fmu_state)(i.c, i.c) }
        );
    });
}

// ----- value references and values ------------------------------------------------------

/// The C name without its `fmi2` prefix (`GetReal`), as the cases are named.
fn short_name(f: F) -> &'static str {
    c_name(f).trim_start_matches("fmi2")
}

/// Where a getter or setter of values is called in these cases: setters in the instantiated
/// state (every kind of variable settable), getters after a step.
fn access_state(f: F) -> Reach {
    match f {
        F::SetReal | F::SetInteger | F::SetBoolean | F::SetString => Reach::Instantiated,
        _ => Reach::StepComplete,
    }
}

/// `f`, a getter or setter of values, on `vrs` (a setter with one value each); its status.
fn access(i: &mut Inst, f: F, vrs: &[u32]) -> fmi2Status {
    let n = vrs.len();
    match f {
        F::GetReal => i.get_real(vrs).0,
        F::GetInteger => i.get_integer(vrs).0,
        F::GetBoolean => i.get_boolean(vrs).0,
        F::GetString => i.get_string(vrs),
        F::SetReal => i.set_real(vrs, &vec![1.0; n]),
        F::SetInteger => i.set_integer(vrs, &vec![1; n]),
        F::SetBoolean => i.set_boolean(vrs, &vec![1; n]),
        F::SetString => i.set_string(vrs),
        _ => unreachable!("{f:?} is not a getter or setter of values"),
    }
}

#[test]
fn value_references_types_and_causalities_are_checked() {
    per_model("value-references", load, |cases, m, api| {
        let id = m.identifier;
        let n = m.variables().len() as u32;
        let param = settable_before(m, is_real)[0];
        let pname = m.variables()[param as usize].name.clone();
        for bad in [n, n + 1, 1000, u32::MAX] {
            let word = format!("unknown value reference {bad}");
            let w = word.as_str();
            for f in [
                F::GetReal,
                F::GetInteger,
                F::GetBoolean,
                F::GetString,
                F::SetString,
            ] {
                cases.case(format!("{id}: {} vr={bad}", short_name(f)), |c| {
                    refused(c, &api, m, access_state(f), ERROR, &[c_name(f), w], |i| {
                        access(i, f, &[bad])
                    })
                });
            }
            for (what, call) in [("SetReal", 0), ("SetInteger", 1), ("SetBoolean", 2)] {
                cases.case(
                    format!("{id}: {what} [{pname}, {bad}] stores nothing"),
                    |c| {
                        let mut i = at(&api, m, Reach::Instantiated);
                        let before = i.n_recs();
                        let st = match call {
                            0 => i.set_real(&[param, bad], &[start_of(m, param) + 0.5, 1.0]),
                            1 => i.set_integer(&[bad], &[1]),
                            _ => i.set_boolean(&[bad], &[1]),
                        };
                        c.status(st, ERROR, what);
                        c.expect(i.logged_error(before, &[w]), || i.last_message());
                        // In the error state the getters still answer: the value is the start.
                        let (s, y) = i.get_real(&[param]);
                        c.status(s, OK, "GetReal in the error state");
                        c.expect(y[0] == start_of(m, param), || {
                            format!("{pname} changed to {}", y[0])
                        });
                        c.result(i.recovers());
                    },
                );
            }
        }
        for f in [
            F::GetReal,
            F::GetInteger,
            F::GetBoolean,
            F::GetString,
            F::SetReal,
            F::SetInteger,
            F::SetBoolean,
            F::SetString,
        ] {
            cases.case(format!("{id}: {} nvr=0", c_name(f)), |c| {
                refused(c, &api, m, access_state(f), OK, &[], |i| access(i, f, &[]))
            });
        }
        // Type mismatches: every variable through every getter of another type.
        for (vr, d) in m.variables().iter().enumerate() {
            let vr = vr as u32;
            let nm = d.name.as_str();
            let string = |_: VarType| false;
            for (f, of_its_type) in [
                (F::GetReal, is_real as fn(VarType) -> bool),
                (F::GetInteger, is_int),
                (F::GetBoolean, is_bool),
                (F::GetString, string),
            ] {
                if !of_its_type(d.ty) {
                    cases.case(format!("{id}: {} on {nm}", short_name(f)), |c| {
                        let words = [c_name(f), nm];
                        refused(c, &api, m, Reach::StepComplete, ERROR, &words, |i| {
                            access(i, f, &[vr])
                        })
                    });
                }
            }
            // Every variable read twice in one call gives the same value twice.
            if is_real(d.ty) {
                cases.case(format!("{id}: GetReal [{nm}, {nm}]"), |c| {
                    let i = at(&api, m, Reach::StepComplete);
                    let (s, y) = i.get_real(&[vr, vr]);
                    c.status(s, OK, "GetReal");
                    c.expect(y[0].to_bits() == y[1].to_bits() && y[0].is_finite(), || {
                        format!("{y:?}")
                    });
                });
            }
            // Causality: outputs never settable; fixed parameters only before init exit;
            // inputs and tunable parameters also in step-complete state.
            let settable_before_exit =
                matches!(d.causality, Causality::Parameter | Causality::Input);
            let settable_in_step = d.causality == Causality::Input
                || (d.causality == Causality::Parameter && d.variability == Variability::Tunable);
            for (r, ok) in [
                (Reach::Instantiated, settable_before_exit),
                (Reach::InitMode, settable_before_exit),
                (Reach::StepComplete, settable_in_step),
            ] {
                let x = d.start.unwrap_or(0.0);
                let want = if ok { OK } else { ERROR };
                cases.case(format!("{id}: set {nm} in {r:?}"), |c| {
                    refused(c, &api, m, r, want, &[nm], |i| match d.ty {
                        VarType::Real => i.set_real(&[vr], &[x]),
                        VarType::Boolean => i.set_boolean(&[vr], &[x as i32]),
                        _ => i.set_integer(&[vr], &[x as i32]),
                    })
                });
            }
            // Enumerations: every item accepted, everything else refused unchanged.
            if let VarType::Enumeration(e) = d.ty
                && settable_before_exit
            {
                let k = e.items.len() as i32;
                for v in [0, -1, k + 1, i32::MAX, i32::MIN] {
                    cases.case(format!("{id}: {nm} = {v}"), |c| {
                        let mut i = at(&api, m, Reach::InitMode);
                        c.status(i.set_integer(&[vr], &[v]), ERROR, "SetInteger");
                        c.expect(i.last_message().contains("not an item"), || {
                            i.last_message()
                        });
                        let (_, y) = i.get_integer(&[vr]);
                        c.expect(y[0] as f64 == x_start(d), || {
                            format!("{nm} is now {}", y[0])
                        });
                        c.result(i.recovers());
                    });
                }
                for v in 1..=k {
                    cases.case(format!("{id}: {nm} = {v}"), |c| {
                        let mut i = at(&api, m, Reach::Instantiated);
                        c.status(i.set_integer(&[vr], &[v]), OK, "SetInteger");
                        c.status(i.setup(None), OK, "setup");
                        c.status(i.enter(), OK, "enter");
                        let (s, y) = i.get_integer(&[vr]);
                        c.status(s, OK, "GetInteger");
                        c.expect(y[0] == v, || format!("read back {}", y[0]));
                    });
                }
            }
            if d.ty == VarType::Integer && settable_before_exit {
                for v in [i32::MIN, -1, 0, i32::MAX] {
                    cases.case(format!("{id}: {nm} = {v} reads back exactly"), |c| {
                        let i = at(&api, m, Reach::InitMode);
                        let want = if d.min.is_some_and(|lo| (v as f64) < lo)
                            || d.max.is_some_and(|hi| (v as f64) > hi)
                        {
                            ERROR
                        } else {
                            OK
                        };
                        c.status(i.set_integer(&[vr], &[v]), want, "SetInteger");
                        if want == OK {
                            let (s, y) = i.get_integer(&[vr]);
                            c.status(s, OK, "GetInteger");
                            c.expect(y[0] == v, || format!("read back {}", y[0]));
                        }
                    });
                }
            }
            if d.ty == VarType::Boolean && settable_before_exit {
                cases.case(format!("{id}: {nm} = 2 reads back as fmi2True"), |c| {
                    let i = at(&api, m, Reach::InitMode);
                    c.status(i.set_boolean(&[vr], &[2]), OK, "SetBoolean");
                    let (s, y) = i.get_boolean(&[vr]);
                    c.status(s, OK, "GetBoolean");
                    c.expect(y[0] == 1, || format!("read back {}", y[0]));
                });
            }
        }
    });
}

fn x_start(d: &astsmc_fmu::fmi::model::ScalarVariable) -> f64 {
    d.start.unwrap_or(0.0)
}

/// Steps a few times; every step either succeeds with finite Real outputs or fails with
/// fmi2Error and a logged reason. Never fmi2OK with a non-finite output.
fn steps_are_finite_or_refused(c: &mut Case, i: &mut Inst, m: &ModelEntry, what: &str) {
    let outs = real_outputs(m);
    for _ in 0..5 {
        let before = i.n_recs();
        match i.step(H) {
            OK => {
                let (s, y) = i.get_real(&outs);
                c.status(s, OK, "GetReal after a step");
                if let Some(k) = y.iter().position(|x| !x.is_finite()) {
                    c.errs.push(format!(
                        "{what}: fmi2DoStep gave fmi2OK with {} = {}",
                        m.variables()[outs[k] as usize].name,
                        y[k]
                    ));
                    return;
                }
            }
            ERROR => {
                c.expect(i.logged_error(before, &["fmi2DoStep"]), || {
                    "step failed silently".into()
                });
                return;
            }
            s => return c.errs.push(format!("{what}: fmi2DoStep gave {s}")),
        }
    }
}

#[test]
fn non_finite_values_are_refused_unchanged() {
    per_model("non-finite-values", load, |cases, m, api| {
        let id = m.identifier;
        for (r, vrs) in [
            (Reach::Instantiated, settable_before(m, is_real)),
            (Reach::InitMode, settable_before(m, is_real)),
            (Reach::StepComplete, settable_in_step(m, is_real)),
        ] {
            for vr in vrs {
                let d = &m.variables()[vr as usize];
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    cases.case(format!("{id}: {} = {bad} in {r:?}", d.name), |c| {
                        let mut i = at(&api, m, r);
                        // The value before, readable where the getters are allowed.
                        let old = if r == Reach::Instantiated {
                            x_start(d)
                        } else {
                            i.get_real(&[vr]).1[0]
                        };
                        let before = i.n_recs();
                        c.status(i.set_real(&[vr], &[bad]), ERROR, "SetReal");
                        c.expect(
                            i.logged_error(before, &["fmi2SetReal", &d.name, "not finite"]),
                            || i.last_message(),
                        );
                        let (s, y) = i.get_real(&[vr]);
                        c.status(s, OK, "GetReal in the error state");
                        c.expect(y[0].to_bits() == old.to_bits(), || {
                            format!("stored {} (was {old})", y[0])
                        });
                        c.result(i.recovers());
                    });
                }
            }
        }
    });
}

/// ±1e308 for every Real parameter and input: a declared min/max refuses it at fmi2SetReal;
/// otherwise it is stored, and the model either refuses it at initialization (fmi2Error with
/// a reason) or runs, in which case every fmi2OK must come with finite outputs.
#[test]
fn huge_finite_values_never_give_non_finite_outputs_with_ok() {
    per_model("huge-values", load, |cases, m, api| {
        let id = m.identifier;
        // Each enumeration parameter at each of its items (the others at their start), so
        // that every profile / integrator / form is exercised.
        let mut selections: Vec<Option<(u32, i32)>> = vec![None];
        for (vr, d) in m.variables().iter().enumerate() {
            if let VarType::Enumeration(e) = d.ty
                && d.causality == Causality::Parameter
            {
                for k in 1..=e.items.len() as i32 {
                    if k as f64 != x_start(d) {
                        selections.push(Some((vr as u32, k)));
                    }
                }
            }
        }
        for sel in selections {
            let label = sel.map_or(String::new(), |(v, k)| {
                format!(" with {} = {k}", m.variables()[v as usize].name)
            });
            let select = |i: &Inst, c: &mut Case| {
                if let Some((v, k)) = sel {
                    c.status(i.set_integer(&[v], &[k]), OK, "select the enumeration item");
                }
            };
            // The same values into what is settable before initialization, and into what is
            // settable between steps.
            for (between_steps, vrs) in [
                (false, settable_before(m, is_real)),
                (true, settable_in_step(m, is_real)),
            ] {
                for vr in vrs {
                    let d = &m.variables()[vr as usize];
                    for x in [1e308, -1e308] {
                        let what = format!("{} = {x:e}{label}", d.name);
                        let when = match between_steps {
                            false => "before initialization",
                            true => "between steps",
                        };
                        cases.case(format!("{id}: {what} {when}"), |c| {
                            let mut i = at(&api, m, Reach::Instantiated);
                            select(&i, c);
                            if between_steps {
                                for (w, s) in [
                                    ("setup", i.setup(None)),
                                    ("enter", i.enter()),
                                    ("exit", i.exit()),
                                ] {
                                    c.status(s, OK, w);
                                }
                                c.status(i.step(H), OK, "first step");
                                c.status(i.set_real(&[vr], &[x]), OK, "SetReal");
                                steps_are_finite_or_refused(c, &mut i, m, &what);
                            } else {
                                let outside = d.min.is_some_and(|lo| x < lo)
                                    || d.max.is_some_and(|hi| x > hi);
                                let before = i.n_recs();
                                let s = i.set_real(&[vr], &[x]);
                                if outside {
                                    c.status(s, ERROR, "SetReal outside [min, max]");
                                    c.expect(i.logged_error(before, &[&d.name, "outside"]), || {
                                        i.last_message()
                                    });
                                    return c.result(i.recovers());
                                }
                                c.status(s, OK, "SetReal");
                                c.status(i.setup(None), OK, "setup");
                                c.status(i.enter(), OK, "enter");
                                let before = i.n_recs();
                                match i.exit() {
                                    OK => steps_are_finite_or_refused(c, &mut i, m, &what),
                                    ERROR => c.expect(
                                        i.logged_error(before, &["fmi2ExitInitializationMode"]),
                                        || "refused silently".into(),
                                    ),
                                    s => {
                                        c.errs.push(format!("fmi2ExitInitializationMode gave {s}"))
                                    }
                                }
                            }
                            c.result(i.recovers());
                        });
                    }
                }
            }
        }
    });
}

// ----- stepping --------------------------------------------------------------------------

/// How long a single fmi2DoStep may take before it is reported as a hang. Not a timing
/// requirement: a step of any size must return (succeed or fail) in well under a second;
/// this only keeps a hung call from hanging the whole test run.
const HANG: std::time::Duration = std::time::Duration::from_secs(30);

const GUARD_ENV: &str = "ASTSMC_CONFORMANCE_GUARDED";

/// Runs `job` (see [`run_job`]) in a child process, this test binary filtered to
/// [`guarded_child`], so that a hang can be killed after [`HANG`] and a crash is reported as a
/// failed case instead of taking the run down.
fn guarded(c: &mut Case, job: String) {
    use std::io::Read;
    use std::process::{Command, Stdio};
    // The test's name in the binary: its module path without the crate's name.
    let (_, module) = module_path!().split_once("::").unwrap();
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            &format!("{module}::guarded_child"),
            "--nocapture",
            "--test-threads=1",
        ])
        .env(GUARD_ENV, &job)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn the guarded child");
    let start = std::time::Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().expect("wait") {
            break st;
        }
        if start.elapsed() > HANG {
            let _ = child.kill();
            let _ = child.wait();
            return c.errs.push(format!(
                "{job}: had not returned after {} s: it hangs",
                HANG.as_secs()
            ));
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    };
    let mut out = String::new();
    let _ = child.stdout.take().unwrap().read_to_string(&mut out);
    for line in out.lines() {
        if let Some(e) = line.strip_prefix("GUARDED-ERR: ") {
            c.errs.push(e.to_string());
        }
    }
    c.expect(out.lines().any(|l| l == "GUARDED-DONE"), || {
        format!("{job}: the child process died ({status})")
    });
}

/// A guarded job: `step1e9|<model>` or `forged|<model>|<offset>`.
fn run_job(job: &str) -> Vec<String> {
    let parts: Vec<&str> = job.split('|').collect();
    let m = astsmc_testkit::model(parts[1]);
    let api = load(m);
    let mut c = Case::default();
    let mut i = at(&api, m, Reach::StepComplete);
    let before = i.n_recs();
    match parts[0] {
        "step1e9" => match i.step(1e9) {
            OK => {
                let (s, y) = i.get_real(&real_outputs(m));
                c.status(s, OK, "GetReal");
                c.expect(y.iter().all(|x| x.is_finite()), || format!("outputs {y:?}"));
            }
            ERROR => c.expect(i.logged_error(before, &["fmi2DoStep"]), || "silent".into()),
            s => c.errs.push(format!("DoStep gave {s}")),
        },
        "forged" => {
            let offset: usize = parts[2].parse().unwrap();
            let forged = forge_nan(&mut i, offset);
            let before = i.n_recs();
            let (s, st) = i.deserialize(&forged);
            match s {
                ERROR => c.expect(i.logged_error(before, &["fmi2DeSerializeFMUstate"]), || {
                    "silent".into()
                }),
                OK => {
                    c.status(i.set_state(st), OK, "SetFMUstate");
                    let (_, t) = i.real_status(fmi2StatusKind_fmi2LastSuccessfulTime);
                    i.t = t;
                    steps_are_finite_or_refused(&mut c, &mut i, m, "forged state");
                }
                s => c.errs.push(format!("DeSerialize gave {s}")),
            }
        }
        other => panic!("unknown job {other}"),
    }
    c.result(i.recovers());
    c.errs
}

/// The state of `i` serialized, with a NaN written over the 8 payload bytes at `offset` and
/// the checksum fixed up (a well-formed but forged state).
fn forge_nan(i: &mut Inst, offset: usize) -> Vec<u8> {
    let (_, s) = i.get_state();
    let good = i.state_bytes(s).expect("serialize");
    let mut body = good[..good.len() - 8].to_vec();
    let k = payload_start(&body) + offset;
    body[k..k + 8].copy_from_slice(&f64::NAN.to_bits().to_le_bytes());
    with_checksum(body)
}

/// Where the payload starts: after magic (8), version (4), GUID length (4), GUID and the
/// payload length (8).
fn payload_start(body: &[u8]) -> usize {
    let guid_len = u32::from_le_bytes(body[12..16].try_into().unwrap()) as usize;
    16 + guid_len + 8
}

/// The child side of [`guarded`]; does nothing in a normal run.
#[test]
fn guarded_child() {
    let Ok(job) = std::env::var(GUARD_ENV) else {
        return;
    };
    // The harness has printed "test guarded_child ... " without a newline.
    println!();
    for e in run_job(&job) {
        println!("GUARDED-ERR: {}", e.replace('\n', " "));
    }
    println!("GUARDED-DONE");
}

#[test]
fn step_sizes_and_communication_points_are_checked() {
    per_model("steps", load, |cases, m, api| {
        let id = m.identifier;
        let sc = Reach::StepComplete;
        for h in [
            0.0,
            -0.0,
            -1e-3,
            -1e308,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            cases.case(format!("{id}: h = {h}"), |c| {
                refused(
                    c,
                    &api,
                    m,
                    sc,
                    ERROR,
                    &["fmi2DoStep", "communicationStepSize"],
                    |i| i.step(h),
                )
            });
        }
        for dt in [1e-3, -1e-3, 1e-6, -1e-6, 1.0] {
            cases.case(format!("{id}: communication point off by {dt:e}"), |c| {
                refused(
                    c,
                    &api,
                    m,
                    sc,
                    ERROR,
                    &["fmi2DoStep", "differs from the time reached"],
                    |i| i.step_at(i.t + dt, H),
                )
            });
        }
        for t in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            cases.case(format!("{id}: communication point {t}"), |c| {
                refused(
                    c,
                    &api,
                    m,
                    sc,
                    ERROR,
                    &["fmi2DoStep", "currentCommunicationPoint"],
                    |i| i.step_at(t, H),
                )
            });
        }
        cases.case(
            format!("{id}: communication point off by rounding (1e-13) is accepted"),
            |c| {
                let mut i = at(&api, m, sc);
                let t = i.t + 1e-13;
                c.status(i.step_at(t, H), OK, "DoStep");
                let (s, x) = i.real_status(fmi2StatusKind_fmi2LastSuccessfulTime);
                c.status(s, OK, "GetRealStatus");
                c.expect(x == t + H, || format!("last successful time {x}"));
            },
        );
        cases.case(format!("{id}: the smallest positive step (5e-324)"), |c| {
            let mut i = at(&api, m, Reach::InitMode);
            c.status(i.exit(), OK, "exit");
            c.status(i.step(5e-324), OK, "DoStep");
            let (_, x) = i.real_status(fmi2StatusKind_fmi2LastSuccessfulTime);
            c.expect(x == 5e-324, || format!("last successful time {x}"));
            steps_are_finite_or_refused(c, &mut i, m, "after h = 5e-324");
        });
        cases.case(format!("{id}: a step past the stop time"), |c| {
            let mut i = at(&api, m, Reach::Instantiated);
            c.status(i.setup(Some(20.0)), OK, "setup with stop time 20");
            c.status(i.enter(), OK, "enter");
            c.status(i.exit(), OK, "exit");
            let before = i.n_recs();
            c.status(i.step(1e9), ERROR, "DoStep h = 1e9 past the stop time");
            c.expect(i.logged_error(before, &["past the stop time"]), || {
                i.last_message()
            });
            c.result(i.recovers());
        });
        // h = 1e9 without a stop time: the model must either take the step (finite outputs)
        // or refuse it with a reason, and return. Run on its own thread to catch a hang.
        cases.case(format!("{id}: h = 1e9 returns"), |c| {
            guarded(c, format!("step1e9|{id}"))
        });
        cases.case(
            format!("{id}: after fmi2Terminate the final values stay readable"),
            |c| {
                let mut i = at(&api, m, sc);
                let outs = real_outputs(m);
                let (_, y0) = i.get_real(&outs);
                c.status(i.terminate(), OK, "terminate");
                let (s, y1) = i.get_real(&outs);
                c.status(s, OK, "GetReal when terminated");
                c.expect(
                    y0.iter().zip(&y1).all(|(a, b)| a.to_bits() == b.to_bits()),
                    || format!("{y0:?} became {y1:?}"),
                );
                let (s, x) = i.real_status(fmi2StatusKind_fmi2LastSuccessfulTime);
                c.status(s, OK, "GetRealStatus when terminated");
                c.expect(x == i.t, || format!("last successful time {x}"));
                c.result(i.recovers());
            },
        );
        cases.case(format!("{id}: status kinds that cannot be reported give fmi2Discard and leave the instance usable"), |c| {
            let mut i = at(&api, m, sc);
            for kind in [fmi2StatusKind_fmi2DoStepStatus, fmi2StatusKind_fmi2PendingStatus, fmi2StatusKind_fmi2Terminated, 42] {
                let (s, _) = i.real_status(kind);
                c.status(s, DISCARD, "GetRealStatus");
            }
            c.status(i.step(H), OK, "DoStep after the Discards");
        });
    });
}

// ----- FMU states ------------------------------------------------------------------------

/// FNV-1a 64, the checksum of the serialized format (to forge well-formed corrupt states).
fn fnv(bytes: &[u8]) -> u64 {
    astsmc_fmu::fmi::codec::fnv1a64(bytes)
}

fn with_checksum(mut body: Vec<u8>) -> Vec<u8> {
    let s = fnv(&body);
    body.extend_from_slice(&s.to_le_bytes());
    body
}

#[test]
fn fmu_states_are_checked_and_never_trusted() {
    per_model("fmu-states", load, |cases, m, api| {
        let id = m.identifier;
        let sc = Reach::StepComplete;
        let good = {
            let mut i = at(&api, m, sc);
            let (_, s) = i.get_state();
            i.state_bytes(s).expect("serialize")
        };
        cases.case(
            format!("{id}: fmi2GetFMUstate into an existing state overwrites it"),
            |c| {
                let mut i = at(&api, m, sc);
                let (_, s) = i.get_state();
                c.status(i.step(H), OK, "step");
                let t2 = i.t;
                let mut slot = s;
                // SAFETY: the slot holds a live state of this instance.
                c.status(
                    unsafe { (i.api.get_fmu_state)(i.c, &mut slot) },
                    OK,
                    "GetFMUstate",
                );
                c.expect(slot == s, || "a new state was allocated".into());
                c.status(i.step(H), OK, "step");
                c.status(i.set_state(s), OK, "SetFMUstate");
                let (_, x) = i.real_status(fmi2StatusKind_fmi2LastSuccessfulTime);
                c.expect(x == t2, || format!("restored to {x}, expected {t2}"));
                i.t = x;
                c.status(i.step(H), OK, "step after restore");
            },
        );
        cases.case(format!("{id}: fmi2FreeFMUstate clears the slot"), |c| {
            let mut i = at(&api, m, sc);
            let (_, s) = i.get_state();
            let mut slot = s;
            // SAFETY: the slot holds a live state of this instance.
            c.status(
                unsafe { (i.api.free_fmu_state)(i.c, &mut slot) },
                OK,
                "FreeFMUstate",
            );
            c.expect(slot.is_null(), || "slot not cleared".into());
            i.states.retain(|&x| x != s);
            // SAFETY: freeing the now-NULL slot again is ignored by the standard.
            c.status(
                unsafe { (i.api.free_fmu_state)(i.c, &mut slot) },
                OK,
                "FreeFMUstate(NULL)",
            );
        });
        cases.case(format!("{id}: fmi2SerializeFMUstate buffer sizes"), |c| {
            let mut i = at(&api, m, sc);
            let (_, s) = i.get_state();
            let (_, n) = i.serialized_size(s);
            let (st, big) = i.serialize(s, n + 64);
            c.status(st, OK, "a larger buffer");
            c.expect(big[..n] == good[..], || "bytes differ".into());
            let before = i.n_recs();
            c.status(i.serialize(s, n - 1).0, ERROR, "one byte too small");
            c.expect(
                i.logged_error(before, &["fmi2SerializeFMUstate", "smaller"]),
                || i.last_message(),
            );
            c.result(i.recovers());
        });
        cases.case(
            format!("{id}: fmi2DeSerializeFMUstate into an existing state"),
            |c| {
                let mut i = at(&api, m, sc);
                c.status(i.step(H), OK, "step");
                let (_, s) = i.get_state();
                let mut slot = s;
                // SAFETY: readable bytes; the slot holds a live state of this instance.
                let st = unsafe {
                    (i.api.deserialize)(i.c, good.as_ptr().cast(), good.len(), &mut slot)
                };
                c.status(st, OK, "DeSerializeFMUstate");
                c.expect(slot == s, || "a new state was allocated".into());
                c.expect(i.state_bytes(s).as_ref() == Some(&good), || {
                    "not overwritten".into()
                });
            },
        );
        // Every truncation and every single-bit flip is refused, with a reason.
        for len in 0..good.len() {
            cases.case(format!("{id}: the first {len} bytes of a state"), |c| {
                refused(c, &api, m, sc, ERROR, &["fmi2DeSerializeFMUstate"], |i| {
                    i.deserialize(&good[..len]).0
                })
            });
        }
        for pos in 0..good.len() {
            for bit in [0u8, 7] {
                cases.case(format!("{id}: bit {bit} of byte {pos} flipped"), |c| {
                    let mut b = good.clone();
                    b[pos] ^= 1 << bit;
                    refused(c, &api, m, sc, ERROR, &["fmi2DeSerializeFMUstate"], |i| {
                        i.deserialize(&b).0
                    })
                });
            }
        }
        cases.case(format!("{id}: a trailing byte"), |c| {
            let mut b = good.clone();
            b.push(0);
            refused(c, &api, m, sc, ERROR, &["fmi2DeSerializeFMUstate"], |i| {
                i.deserialize(&b).0
            })
        });
        // Well-formed (checksum fixed up) but wrong: another format version, a trailing
        // payload byte, a non-finite value in the payload.
        let body = good[..good.len() - 8].to_vec();
        let mut v = body.clone();
        v[8] = v[8].wrapping_add(1);
        let wrong_version = with_checksum(v);
        cases.case(format!("{id}: another format version"), |c| {
            refused(
                c,
                &api,
                m,
                sc,
                ERROR,
                &["fmi2DeSerializeFMUstate", "format version"],
                |i| i.deserialize(&wrong_version).0,
            )
        });
        let guid_len = u32::from_le_bytes(body[12..16].try_into().unwrap()) as usize;
        let payload_at = 16 + guid_len + 8;
        let mut p = body.clone();
        p.push(0);
        let n = (p.len() - payload_at) as u64;
        p[16 + guid_len..payload_at].copy_from_slice(&n.to_le_bytes());
        let longer = with_checksum(p);
        cases.case(format!("{id}: a payload one byte longer"), |c| {
            refused(c, &api, m, sc, ERROR, &["fmi2DeSerializeFMUstate"], |i| {
                i.deserialize(&longer).0
            })
        });
        for k in (payload_at..body.len() - 7).step_by(8) {
            let offset = k - payload_at;
            cases.case(
                format!("{id}: NaN written at payload offset {offset}"),
                |c| {
                    // Refused, or (where those bytes are not one Real) accepted and harmless.
                    guarded(c, format!("forged|{id}|{offset}"))
                },
            );
        }
        // States of another model: as bytes and as a state object.
        for other in models().iter().filter(|o| o.identifier != m.identifier) {
            let oid = other.identifier;
            cases.case(format!("{id}: bytes of a {oid} state"), |c| {
                let mut o = at(&api, other, sc);
                let (_, s) = o.get_state();
                let b = o.state_bytes(s).unwrap();
                refused(
                    c,
                    &api,
                    m,
                    sc,
                    ERROR,
                    &["fmi2DeSerializeFMUstate", "GUID"],
                    |i| i.deserialize(&b).0,
                )
            });
            cases.case(format!("{id}: a {oid} state object"), |c| {
                let mut o = at(&api, other, sc);
                let (_, s) = o.get_state();
                refused(
                    c,
                    &api,
                    m,
                    sc,
                    ERROR,
                    &["fmi2SetFMUstate", "another model"],
                    |i| i.set_state(s),
                )
            });
        }
    });
}

// ----- instantiation ---------------------------------------------------------------------

#[test]
fn instantiation_arguments_are_checked() {
    per_model("instantiate", load, |cases, m, api| {
        let id = m.identifier;
        let guid = CString::new(m.guid()).unwrap();
        // Calls fmi2Instantiate with the given arguments; returns the component and the log.
        let inst = |name: fmi2String,
                    ty: fmi2Type,
                    guid: fmi2String,
                    res: fmi2String,
                    with_cb: bool,
                    with_logger: bool| {
            let sink = new_sink();
            let mut cb = callbacks(&sink);
            if !with_logger {
                cb.logger = None;
            }
            let p: *const fmi2CallbackFunctions = if with_cb { &*cb } else { null() };
            // SAFETY: every pointer is null or a valid C string / struct for the call.
            let c = unsafe { (api.instantiate)(name, ty, guid, res, p, 1, 1) };
            let recs = sink.recs.lock().unwrap().clone();
            if !c.is_null() {
                // SAFETY: a live instance, freed once.
                unsafe { (api.free_instance)(c) };
            }
            (!c.is_null(), recs)
        };
        let cs = fmi2Type_fmi2CoSimulation;
        let res = c"file:///tmp".as_ptr();
        let name = c"i".as_ptr();
        let g = guid.as_ptr();
        let errs_with = |recs: &[Rec], w: &str| {
            recs.iter()
                .any(|r| r.status == ERROR && r.message.as_deref().is_some_and(|t| t.contains(w)))
        };
        for (what, args, made, word) in [
            ("valid", (name, cs, g, res, true, true), true, ""),
            (
                "resource location NULL (not used)",
                (name, cs, g, null(), true, true),
                true,
                "",
            ),
            (
                "instanceName NULL",
                (null(), cs, g, res, true, true),
                false,
                "instanceName",
            ),
            (
                "instanceName empty",
                (c"".as_ptr(), cs, g, res, true, true),
                false,
                "instanceName",
            ),
            (
                "GUID NULL",
                (name, cs, null(), res, true, true),
                false,
                "fmuGUID",
            ),
            (
                "GUID unknown",
                (
                    name,
                    cs,
                    c"{00000000-0000-0000-0000-000000000000}".as_ptr(),
                    res,
                    true,
                    true,
                ),
                false,
                "matches no built-in model",
            ),
            (
                "GUID empty",
                (name, cs, c"".as_ptr(), res, true, true),
                false,
                "matches no built-in model",
            ),
            (
                "fmuType ModelExchange",
                (name, fmi2Type_fmi2ModelExchange, g, res, true, true),
                false,
                "Co-Simulation",
            ),
            (
                "fmuType 7",
                (name, 7, g, res, true, true),
                false,
                "Co-Simulation",
            ),
            ("functions NULL", (name, cs, g, res, false, true), false, ""),
            ("logger NULL", (name, cs, g, res, true, false), false, ""),
        ] {
            cases.case(format!("{id}: fmi2Instantiate {what}"), |c| {
                let (ok, recs) = inst(args.0, args.1, args.2, args.3, args.4, args.5);
                c.expect(ok == made, || format!("instance made: {ok}"));
                if !word.is_empty() {
                    c.expect(errs_with(&recs, word), || {
                        format!("no error naming {word:?}: {recs:?}")
                    });
                }
                c.expect(recs.iter().all(|r| r.fmt.as_deref() == Some("%s")), || {
                    "format not %s".into()
                });
            });
        }
        cases.case(format!("{id}: non-UTF-8 instance name"), |c| {
            let (ok, recs) = inst(c"bad\xff\xfe".as_ptr(), cs, g, res, true, true);
            c.expect(ok || errs_with(&recs, "instanceName"), || {
                "refused silently".into()
            });
        });
        // One binary serves every model: each model instantiates from each model's copy.
        for other in models() {
            cases.case(
                format!("{id}'s binary instantiates {}", other.identifier),
                |c| {
                    let mut i = at(&api, other, Reach::StepComplete);
                    c.result(i.recovers());
                },
            );
        }
        cases.case(
            format!("{id}: 100 instances alive at once are independent"),
            |c| {
                let mut all: Vec<Inst> = (0..100)
                    .map(|k| {
                        at(
                            &api,
                            m,
                            if k % 2 == 0 {
                                Reach::StepComplete
                            } else {
                                Reach::Instantiated
                            },
                        )
                    })
                    .collect();
                for (k, i) in all.iter_mut().enumerate() {
                    let want = if k % 2 == 0 { OK } else { ERROR };
                    c.status(i.step(H), want, "DoStep");
                }
            },
        );
    });
}

// ----- the logger and fmi2SetDebugLogging ------------------------------------------------

#[test]
fn logging_uses_percent_s_and_follows_the_categories() {
    per_model("logging", load, |cases, m, api| {
        let id = m.identifier;
        let calls_logged = |i: &Inst, from: usize| {
            i.recs()[from..]
                .iter()
                .filter(|r| r.category.as_deref() == Some("logCalls"))
                .count()
        };
        for (what, on, cats, expect_calls) in [
            ("on, all categories (n = 0)", true, vec![], true),
            ("on, logAll", true, vec![c"logAll"], true),
            ("on, logCalls", true, vec![c"logCalls"], true),
            ("on, logEvents only", true, vec![c"logEvents"], false),
            ("off", false, vec![], false),
        ] {
            cases.case(format!("{id}: SetDebugLogging {what}"), |c| {
                let mut i = at(&api, m, Reach::StepComplete);
                c.status(i.set_debug_logging(on, &cats), OK, "SetDebugLogging");
                let before = i.n_recs();
                c.status(i.step(H), OK, "DoStep");
                let n = calls_logged(&i, before);
                c.expect((n > 0) == expect_calls, || format!("{n} logCalls messages"));
                if expect_calls {
                    c.expect(
                        i.recs()[before..].iter().any(|r| {
                            r.status == OK
                                && r.message
                                    .as_deref()
                                    .is_some_and(|t| t.starts_with("fmi2DoStep("))
                        }),
                        || "no fmi2DoStep call logged".into(),
                    );
                }
                // Errors are logged whatever the settings.
                let before = i.n_recs();
                c.status(i.step_at(-5.0, H), ERROR, "bad DoStep");
                c.expect(i.logged_error(before, &["fmi2DoStep"]), || {
                    "error not logged".into()
                });
                c.result(i.log_is_well_formed());
            });
        }
        cases.case(
            format!("{id}: loggingOn = false at instantiation still logs errors"),
            |c| {
                let mut i = new_inst(&api, m, "quiet", false).unwrap();
                c.status(i.step(H), ERROR, "DoStep when instantiated");
                c.expect(i.logged_error(0, &["illegal call sequence"]), || {
                    "error not logged".into()
                });
                c.expect(i.recs().iter().all(|r| r.status == ERROR), || {
                    format!("{:?}", i.recs())
                });
            },
        );
        // A finding (the controller's gain condition (11), violated by Table 1's gains) is
        // logged with status fmi2Warning in logStatusWarning whatever the logging settings,
        // but the call did its job and returns fmi2OK: strict importers (OMSimulator) treat
        // anything else from fmi2ExitInitializationMode as a failed initialization.
        for on in [false, true] {
            cases.case(format!("{id}: a finding is logged as a warning, the call returns fmi2OK (loggingOn = {on})"), |c| {
                let mut i = new_inst(&api, m, "warn", on).unwrap();
                c.status(i.setup(None), OK, "setup");
                c.status(i.enter(), OK, "enter");
                let before = i.n_recs();
                c.status(i.exit(), OK, "fmi2ExitInitializationMode");
                let warned = i.recs()[before..].iter().any(|r| {
                    r.status == WARNING
                        && r.category.as_deref() == Some("logStatusWarning")
                        && r.message.as_deref().is_some_and(|t| {
                            t.contains("gain condition (11)") && t.contains("VIOLATED")
                        })
                });
                let expected = m.identifier == "SlidingModeController";
                c.expect(warned == expected, || {
                    format!("gain-condition warning logged: {warned}, expected {expected}")
                });
            });
        }
        cases.case(
            format!("{id}: an unknown category is refused and quoted verbatim"),
            |c| {
                refused(
                    c,
                    &api,
                    m,
                    Reach::StepComplete,
                    ERROR,
                    &["fmi2SetDebugLogging", "no%s%n%d such"],
                    |i| i.set_debug_logging(true, &[c"no%s%n%d such"]),
                )
            },
        );
        cases.case(
            format!("{id}: instance name with %, quotes and UTF-8 comes back verbatim"),
            |c| {
                let name = "m\u{fc}ller %s %n \"q\"";
                let mut i = new_inst(&api, m, name, true).unwrap();
                c.status(i.step(H), ERROR, "DoStep when instantiated");
                c.result(i.log_is_well_formed());
                c.expect(
                    i.recs().iter().all(|r| r.name.as_deref() == Some(name)),
                    || "name altered".into(),
                );
            },
        );
    });
}
