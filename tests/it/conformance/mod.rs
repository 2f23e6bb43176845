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

use astsmc_fmu::fmi::model::{Causality, ScalarVariable, VarType, Variability};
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

// ----- cases (the test kit's) -------------------------------------------------------------

use astsmc_testkit::cases::{Case, Cases};
use astsmc_testkit::matrix::{
    FromState, assert_told_apart, per_model, state_afterwards, state_note,
};

fn models() -> &'static [ModelEntry] {
    assert!(!astsmc_testkit::models().is_empty());
    astsmc_testkit::models()
}

// ----- shared by the groups ------------------------------------------------------------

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

fn x_start(d: &ScalarVariable) -> f64 {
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

mod fmu_states;
mod instantiation;
mod logging;
mod matrix;
mod me_matrix;
mod null_pointers;
mod stepping;
mod table;
mod values;

use fmu_states::with_checksum;
use stepping::guarded;
use table::St::*;
use table::*;
