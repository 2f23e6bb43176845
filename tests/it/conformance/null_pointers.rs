//! NULL for every pointer argument, and our own pointers of the other kind.
//!
//! SAFETY (all the closures that call the FMU directly): live instance; each non-null pointer
//! is valid for the count passed; the null ones are what the case is about.

use super::*;

#[test]
fn null_pointers_are_refused_for_every_pointer_argument() {
    per_model("null-pointers", load, |cases, m, api| {
        let on = &mut On {
            cases,
            api: &api,
            m,
        };
        debug_logging(on);
        values(on);
        fmu_states(on);
        serialization(on);
        derivatives_and_status(on);
        foreign_pointers(on);
    });
}

/// One model's cases, each a call on a fresh instance checked by [`refused`].
struct On<'a> {
    cases: &'a mut Cases,
    api: &'a Api,
    m: &'a ModelEntry,
}

impl On<'_> {
    /// The case `name`: `f` on a fresh instance in `r` gives `want` (see [`refused`]).
    fn case(
        &mut self,
        name: &str,
        r: Reach,
        want: fmi2Status,
        words: &[&str],
        f: impl FnOnce(&mut Inst) -> fmi2Status,
    ) {
        let (api, m) = (self.api, self.m);
        self.cases.case(format!("{}: {name}", m.identifier), |c| {
            refused(c, api, m, r, want, words, f)
        });
    }
}

/// fmi2SetDebugLogging with NULL categories.
fn debug_logging(on: &mut On) {
    let sc = Reach::StepComplete;
    on.case(
        "SetDebugLogging categories=NULL, n=1",
        sc,
        ERROR,
        &["fmi2SetDebugLogging", "categories"],
        |i| unsafe { (i.api.set_debug_logging)(i.c, 1, 1, null()) },
    );
    on.case(
        "SetDebugLogging categories[0]=NULL",
        sc,
        ERROR,
        &["fmi2SetDebugLogging", "categories[0]"],
        |i| unsafe {
            let cats = [null::<c_char>()];
            (i.api.set_debug_logging)(i.c, 1, 1, cats.as_ptr())
        },
    );
    on.case(
        "SetDebugLogging categories=NULL, n=0",
        sc,
        OK,
        &[],
        |i| unsafe { (i.api.set_debug_logging)(i.c, 1, 0, null()) },
    );
}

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

/// Every getter and setter with NULL value references or values.
fn values(on: &mut On) {
    let (api, m) = (on.api, on.m);
    let at = (api, m);
    let cases = &mut *on.cases;
    let vr = [vrs_where(m, |d| is_real(d.ty))[0]];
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
}

/// fmi2GetFMUstate, fmi2SetFMUstate and fmi2FreeFMUstate with NULL.
fn fmu_states(on: &mut On) {
    let sc = Reach::StepComplete;
    on.case(
        "GetFMUstate FMUstate=NULL",
        sc,
        ERROR,
        &["fmi2GetFMUstate", "NULL"],
        |i| unsafe { (i.api.get_fmu_state)(i.c, null_mut()) },
    );
    on.case(
        "SetFMUstate FMUstate=NULL",
        sc,
        ERROR,
        &["fmi2SetFMUstate", "NULL"],
        |i| unsafe { (i.api.set_fmu_state)(i.c, null_mut()) },
    );
    // The standard frees nothing for a NULL *FMUstate; with no slot at all there is
    // nowhere to write the NULL it returns: documented as an error.
    on.case(
        "FreeFMUstate FMUstate=NULL",
        sc,
        ERROR,
        &["fmi2FreeFMUstate", "NULL"],
        |i| unsafe { (i.api.free_fmu_state)(i.c, null_mut()) },
    );
    on.case("FreeFMUstate *FMUstate=NULL", sc, OK, &[], |i| unsafe {
        let mut s: fmi2FMUstate = null_mut();
        (i.api.free_fmu_state)(i.c, &mut s)
    });
}

/// The serialization calls with NULL states, sizes and buffers.
fn serialization(on: &mut On) {
    let sc = Reach::StepComplete;
    on.case(
        "SerializedFMUstateSize FMUstate=NULL",
        sc,
        ERROR,
        &["fmi2SerializedFMUstateSize", "NULL"],
        |i| unsafe {
            let mut n = 0usize;
            (i.api.serialized_size)(i.c, null_mut(), &mut n)
        },
    );
    on.case(
        "SerializedFMUstateSize size=NULL",
        sc,
        ERROR,
        &["fmi2SerializedFMUstateSize", "size"],
        |i| {
            let (_, s) = i.get_state();
            // SAFETY: s is a live state of this instance; size is the NULL under test.
            unsafe { (i.api.serialized_size)(i.c, s, null_mut()) }
        },
    );
    on.case(
        "SerializeFMUstate FMUstate=NULL",
        sc,
        ERROR,
        &["fmi2SerializeFMUstate", "NULL"],
        |i| unsafe {
            let mut b = [0 as fmi2Byte; 4096];
            (i.api.serialize)(i.c, null_mut(), b.as_mut_ptr(), b.len())
        },
    );
    on.case(
        "SerializeFMUstate serializedState=NULL",
        sc,
        ERROR,
        &["fmi2SerializeFMUstate", "serializedState"],
        |i| {
            let (_, s) = i.get_state();
            let (_, n) = i.serialized_size(s);
            // SAFETY: s is a live state; the buffer is the NULL under test.
            unsafe { (i.api.serialize)(i.c, s, null_mut(), n) }
        },
    );
    on.case(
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
        },
    );
    on.case(
        "DeSerializeFMUstate FMUstate=NULL",
        sc,
        ERROR,
        &["fmi2DeSerializeFMUstate", "NULL"],
        |i| {
            let (_, s) = i.get_state();
            let b = i.state_bytes(s).unwrap_or_default();
            // SAFETY: b is readable for its length; the slot is the NULL under test.
            unsafe { (i.api.deserialize)(i.c, b.as_ptr().cast(), b.len(), null_mut()) }
        },
    );
}

/// The derivative and status getters with NULL arguments.
fn derivatives_and_status(on: &mut On) {
    let sc = Reach::StepComplete;
    let ins = Reach::Instantiated;
    on.case(
        "GetDirectionalDerivative all NULL",
        sc,
        ERROR,
        &["fmi2GetDirectionalDerivative"],
        |i| unsafe {
            (i.api.get_directional_derivative)(i.c, null(), 1, null(), 1, null(), null_mut())
        },
    );
    on.case(
        "SetRealInputDerivatives all NULL",
        ins,
        ERROR,
        &["fmi2SetRealInputDerivatives"],
        |i| unsafe { (i.api.set_real_input_derivatives)(i.c, null(), 1, null(), null()) },
    );
    on.case(
        "GetRealOutputDerivatives all NULL",
        sc,
        ERROR,
        &["fmi2GetRealOutputDerivatives"],
        |i| unsafe { (i.api.get_real_output_derivatives)(i.c, null(), 1, null(), null_mut()) },
    );
    on.case(
        "GetStatus value=NULL",
        sc,
        ERROR,
        &["fmi2GetStatus", "NULL"],
        |i| unsafe { (i.api.get_status)(i.c, fmi2StatusKind_fmi2DoStepStatus, null_mut()) },
    );
    on.case(
        "GetRealStatus value=NULL",
        sc,
        ERROR,
        &["fmi2GetRealStatus", "NULL"],
        |i| unsafe {
            (i.api.get_real_status)(i.c, fmi2StatusKind_fmi2LastSuccessfulTime, null_mut())
        },
    );
    on.case(
        "GetIntegerStatus value=NULL",
        sc,
        ERROR,
        &["fmi2GetIntegerStatus", "NULL"],
        |i| unsafe { (i.api.get_integer_status)(i.c, fmi2StatusKind_fmi2DoStepStatus, null_mut()) },
    );
    on.case(
        "GetBooleanStatus value=NULL",
        sc,
        ERROR,
        &["fmi2GetBooleanStatus", "NULL"],
        |i| unsafe { (i.api.get_boolean_status)(i.c, fmi2StatusKind_fmi2Terminated, null_mut()) },
    );
    on.case(
        "GetStringStatus value=NULL",
        sc,
        ERROR,
        &["fmi2GetStringStatus", "NULL"],
        |i| unsafe { (i.api.get_string_status)(i.c, fmi2StatusKind_fmi2PendingStatus, null_mut()) },
    );
}

/// Our own pointers passed where the other kind is expected.
fn foreign_pointers(on: &mut On) {
    let sc = Reach::StepComplete;
    // Our own pointers passed where the other kind is expected (both are checked by a
    // tag in their first word before use).
    on.case("an FMU state passed as the instance", sc, ERROR, &[], |i| {
        let (_, s) = i.get_state();
        // SAFETY: s is a live allocation of this library; the FMU must not take it for
        // an instance.
        let st = unsafe { (i.api.do_step)(s, i.t, H, 1) };
        // The instance itself was not involved: restore the expected error state.
        i.step_at(-1.0, H);
        st
    });
    on.case(
        "an instance passed as the FMU state",
        sc,
        ERROR,
        &["fmi2SetFMUstate"],
        |i| unsafe { (i.api.set_fmu_state)(i.c, i.c) },
    );
}
