//! The FMI 2.0 Co-Simulation C API: the only place with `unsafe`.
//!
//! Every function checks its pointers, turns them into slices and strings, and hands them to
//! the safe [`Instance`]. Every entry point runs under `catch_unwind`, so no panic reaches the
//! host. The types come from `fmi-sys` (bindgen over the standard's headers), and each export
//! is checked at compile time against the header's function-pointer type.

#![allow(non_snake_case)]
// The exports take raw pointers because the C ABI does; their contract is the FMI standard's,
// and every pointer is checked for null before it is used.
#![allow(clippy::not_unsafe_ptr_arg_deref)]

use std::ffi::{CStr, CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

use fmi_sys::fmi2::*;

use super::instance::{
    Call, Category, GetKind, INSTANCE_MAGIC, Instance, LogSink, SNAPSHOT_MAGIC, Snapshot, Status,
};
use crate::models::{self, ModelEntry};

type Logger = unsafe extern "C" fn(
    fmi2ComponentEnvironment,
    fmi2String,
    fmi2Status,
    fmi2String,
    fmi2String,
    ...
);

fn status(s: Status) -> fmi2Status {
    match s {
        Status::Ok => fmi2Status_fmi2OK,
        Status::Warning => fmi2Status_fmi2Warning,
        Status::Discard => fmi2Status_fmi2Discard,
        Status::Error => fmi2Status_fmi2Error,
        Status::Fatal => fmi2Status_fmi2Fatal,
    }
}

fn category_cstr(c: Category) -> &'static CStr {
    match c {
        Category::Events => c"logEvents",
        Category::Warning => c"logStatusWarning",
        Category::Error => c"logStatusError",
        Category::Fatal => c"logStatusFatal",
        Category::Calls => c"logCalls",
    }
}

/// The importer's logger. Messages are always passed through a `"%s"` format, so that a `%`
/// in a name or a value can never be read as a conversion.
struct CLogger {
    logger: Logger,
    env: fmi2ComponentEnvironment,
    name: CString,
}

impl CLogger {
    fn emit(&self, status_: Status, category: &CStr, message: &str) {
        let text = CString::new(message.replace('\0', "\u{FFFD}")).unwrap_or_default();
        // SAFETY: `logger` is the non-null function pointer the importer passed to
        // fmi2Instantiate, valid for the instance's lifetime; every string argument is a valid
        // NUL-terminated C string that outlives the call, and "%s" consumes exactly one.
        unsafe {
            (self.logger)(
                self.env,
                self.name.as_ptr(),
                status(status_),
                category.as_ptr(),
                c"%s".as_ptr(),
                text.as_ptr(),
            );
        }
    }
}

impl LogSink for CLogger {
    fn log(&self, status_: Status, category: Category, message: &str) {
        self.emit(status_, category_cstr(category), message);
    }
}

fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// The instance behind `c`, if `c` looks like one of ours.
///
/// # Safety
/// `c` must be null or a pointer returned by `fmi2Instantiate` of this library that has not
/// been freed (the standard's contract with the importer).
unsafe fn instance<'a>(c: fmi2Component) -> Option<&'a mut Instance> {
    if c.is_null() {
        return None;
    }
    let inst = c as *mut Instance;
    // SAFETY: by the caller's contract `inst` points to a live `Instance` (repr(C), magic
    // first); the magic check catches a snapshot or other foreign pointer passed by mistake.
    unsafe {
        if (*inst).magic != INSTANCE_MAGIC {
            return None;
        }
        Some(&mut *inst)
    }
}

/// Runs `f` on the instance under `catch_unwind` and the state machine's check for `call`.
fn with<T>(
    c: fmi2Component,
    call: Call,
    f: impl FnOnce(&mut Instance) -> Result<T, String>,
) -> Result<T, fmi2Status> {
    // SAFETY: `c` comes from the importer, which passes what fmi2Instantiate returned.
    let Some(inst) = (unsafe { instance(c) }) else {
        return Err(fmi2Status_fmi2Error);
    };
    match catch_unwind(AssertUnwindSafe(|| inst.run(call, f))) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(s)) => Err(status(s)),
        Err(payload) => Err(status(inst.on_panic(call, &panic_text(&*payload)))),
    }
}

/// Like [`with`], for calls that only return a status.
fn call_status(
    c: fmi2Component,
    call: Call,
    f: impl FnOnce(&mut Instance) -> Result<(), String>,
) -> fmi2Status {
    match with(c, call, f) {
        Ok(()) => {
            // SAFETY: as in `with`; the instance is still live.
            unsafe { instance(c) }.map_or(fmi2Status_fmi2Error, |i| status(i.ok_status()))
        }
        Err(s) => s,
    }
}

/// `n` elements at `p`, or an error naming the argument if `p` is null while `n > 0`.
///
/// # Safety
/// If non-null, `p` must point to `n` valid, initialized elements that live for `'a`.
unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(format!("{what} is NULL while nvr = {n}"));
    }
    // SAFETY: non-null, and by the caller's contract valid for n elements.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// Mutable counterpart of [`slice`].
///
/// # Safety
/// If non-null, `p` must point to `n` writable elements that live for `'a`.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(format!("{what} is NULL while nvr = {n}"));
    }
    // SAFETY: non-null, and by the caller's contract valid and writable for n elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// A C string argument as `&str`.
///
/// # Safety
/// If non-null, `p` must point to a NUL-terminated string.
unsafe fn str_arg<'a>(p: fmi2String, what: &str) -> Result<&'a str, String> {
    if p.is_null() {
        return Err(format!("{what} is NULL"));
    }
    // SAFETY: non-null and NUL-terminated by the caller's contract.
    unsafe { CStr::from_ptr(p) }
        .to_str()
        .map_err(|_| format!("{what} is not valid UTF-8"))
}

/// The snapshot behind an `fmi2FMUstate`, if it looks like one of ours.
///
/// # Safety
/// `s` must be null or a pointer this library returned as an `fmi2FMUstate` and not freed.
unsafe fn snapshot<'a>(s: fmi2FMUstate) -> Result<&'a mut Snapshot, String> {
    if s.is_null() {
        return Err("FMUstate is NULL".into());
    }
    let p = s as *mut Snapshot;
    // SAFETY: by the caller's contract `p` is a live `Snapshot` (repr(C), magic first).
    unsafe {
        if (*p).magic != SNAPSHOT_MAGIC {
            return Err("FMUstate is not an FMU state of this library".into());
        }
        Ok(&mut *p)
    }
}

// ----- inquiry ---------------------------------------------------------------------------

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    fmi2TypesPlatform.as_ptr().cast()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    fmi2Version.as_ptr().cast()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    call_status(c, Call::SetDebugLogging, |inst| {
        // SAFETY: the importer passes nCategories valid C strings (null checked per element).
        let ptrs = unsafe { slice(categories, nCategories, "categories[]") }?;
        let mut names = Vec::with_capacity(ptrs.len());
        for (i, &p) in ptrs.iter().enumerate() {
            // SAFETY: each element is null or a NUL-terminated string, per the standard.
            names.push(unsafe { str_arg(p, &format!("categories[{i}]")) }?);
        }
        inst.set_debug_logging(loggingOn != 0, &names)
    })
}

// ----- life cycle ------------------------------------------------------------------------

#[unsafe(no_mangle)]
pub extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    _fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    let result = catch_unwind(|| {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        // SAFETY: non-null, and the importer passes a valid fmi2CallbackFunctions struct.
        let callbacks = unsafe { &*functions };
        let Some(logger) = callbacks.logger else {
            return std::ptr::null_mut();
        };
        // SAFETY: instanceName is null or NUL-terminated, per the standard.
        let name = match unsafe { str_arg(instanceName, "instanceName") } {
            Ok(n) if !n.is_empty() => n.to_string(),
            Ok(_) | Err(_) => {
                let l = CLogger {
                    logger,
                    env: callbacks.componentEnvironment,
                    name: CString::default(),
                };
                l.emit(
                    Status::Error,
                    c"logStatusError",
                    "fmi2Instantiate: instanceName must be a non-empty string",
                );
                return std::ptr::null_mut();
            }
        };
        let log = CLogger {
            logger,
            env: callbacks.componentEnvironment,
            name: CString::new(name.clone()).unwrap_or_default(),
        };
        let fail = |msg: &str| {
            log.emit(
                Status::Error,
                c"logStatusError",
                &format!("fmi2Instantiate: {msg}"),
            );
            std::ptr::null_mut()
        };
        if fmuType != fmi2Type_fmi2CoSimulation {
            return fail("this FMU supports Co-Simulation only (fmuType must be fmi2CoSimulation)");
        }
        // SAFETY: fmuGUID is null or NUL-terminated, per the standard.
        let guid = match unsafe { str_arg(fmuGUID, "fmuGUID") } {
            Ok(g) => g,
            Err(e) => return fail(&e),
        };
        let Some(entry) = models::find_by_guid(guid) else {
            let known: Vec<String> = models::MODELS
                .iter()
                .map(|m: &ModelEntry| format!("{} {}", m.identifier, m.guid()))
                .collect();
            return fail(&format!(
                "GUID {guid} matches no model of this binary (known: {})",
                known.join(", ")
            ));
        };
        let inst = Instance::new(
            name,
            guid.to_string(),
            (entry.new_host)(),
            Box::new(log),
            loggingOn != 0,
        );
        Box::into_raw(Box::new(inst)) as fmi2Component
    });
    result.unwrap_or(std::ptr::null_mut())
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    let _ = catch_unwind(|| {
        // SAFETY: `c` is null or a live instance from fmi2Instantiate (standard's contract).
        let Some(inst) = (unsafe { instance(c) }) else {
            return;
        };
        if inst.run(Call::FreeInstance, |_| Ok(())).is_err() {
            return;
        }
        inst.magic = 0;
        // SAFETY: `c` was created by Box::into_raw in fmi2Instantiate and is freed only here;
        // the magic is cleared first so that a second free is refused where the memory
        // still reads as before (best effort: the standard makes a second call undefined).
        drop(unsafe { Box::from_raw(c as *mut Instance) });
    });
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    toleranceDefined: fmi2Boolean,
    tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    call_status(c, Call::SetupExperiment, |inst| {
        inst.log_call(Call::SetupExperiment, || {
            format!("toleranceDefined={toleranceDefined}, tolerance={tolerance}, startTime={startTime}, stopTimeDefined={stopTimeDefined}, stopTime={stopTime}")
        });
        inst.setup_experiment(
            (toleranceDefined != 0).then_some(tolerance),
            startTime,
            (stopTimeDefined != 0).then_some(stopTime),
        )
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    call_status(c, Call::EnterInitializationMode, |i| {
        i.enter_initialization_mode()
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    call_status(c, Call::ExitInitializationMode, |i| {
        i.exit_initialization_mode()
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    call_status(c, Call::Terminate, |i| i.terminate())
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    call_status(c, Call::Reset, |i| i.reset())
}

// ----- values ----------------------------------------------------------------------------

fn get_values<T>(
    c: fmi2Component,
    call: Call,
    kind: GetKind,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut T,
    conv: impl Fn(f64) -> T,
) -> fmi2Status {
    call_status(c, call, |inst| {
        // SAFETY: the importer passes nvr value references and room for nvr values.
        let vrs = unsafe { slice(vr, nvr, "vr[]") }?;
        // SAFETY: as above.
        let out = unsafe { slice_mut(value, nvr, "value[]") }?;
        inst.log_call(call, || format!("vr={vrs:?}"));
        inst.get(vrs, kind, |i, x| out[i] = conv(x))
    })
}

fn set_values<T: Copy + std::fmt::Debug>(
    c: fmi2Component,
    call: Call,
    kind: GetKind,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const T,
    conv: impl Fn(T) -> f64,
) -> fmi2Status {
    call_status(c, call, |inst| {
        // SAFETY: the importer passes nvr value references and nvr values.
        let vrs = unsafe { slice(vr, nvr, "vr[]") }?;
        // SAFETY: as above.
        let vals = unsafe { slice(value, nvr, "value[]") }?;
        inst.log_call(call, || format!("vr={vrs:?}, value={vals:?}"));
        inst.set(vrs, kind, |i| conv(vals[i]))
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    get_values(c, Call::GetReal, GetKind::Real, vr, nvr, value, |x| x)
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    get_values(c, Call::GetInteger, GetKind::Integer, vr, nvr, value, |x| {
        x as fmi2Integer
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    get_values(c, Call::GetBoolean, GetKind::Boolean, vr, nvr, value, |x| {
        fmi2Boolean::from(x != 0.0)
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    call_status(c, Call::GetString, |inst| {
        // SAFETY: the importer passes nvr value references and room for nvr values.
        let vrs = unsafe { slice(vr, nvr, "vr[]") }?;
        // SAFETY: as above.
        unsafe { slice_mut(value, nvr, "value[]") }?;
        inst.no_strings(vrs)
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    set_values(c, Call::SetReal, GetKind::Real, vr, nvr, value, |x| x)
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    set_values(
        c,
        Call::SetInteger,
        GetKind::Integer,
        vr,
        nvr,
        value,
        f64::from,
    )
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    set_values(c, Call::SetBoolean, GetKind::Boolean, vr, nvr, value, |b| {
        if b != 0 { 1.0 } else { 0.0 }
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    call_status(c, Call::SetString, |inst| {
        // SAFETY: the importer passes nvr value references and nvr values.
        let vrs = unsafe { slice(vr, nvr, "vr[]") }?;
        // SAFETY: as above.
        unsafe { slice(value, nvr, "value[]") }?;
        inst.no_strings(vrs)
    })
}

// ----- FMU state -------------------------------------------------------------------------

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    call_status(c, Call::GetFmuState, |inst| {
        if FMUstate.is_null() {
            return Err("FMUstate is NULL".into());
        }
        // SAFETY: non-null; the importer passes a writable fmi2FMUstate slot.
        let slot = unsafe { &mut *FMUstate };
        if slot.is_null() {
            let s = inst.get_fmu_state(None)?.expect("a new snapshot");
            *slot = Box::into_raw(s) as fmi2FMUstate;
        } else {
            // SAFETY: a non-null *FMUstate is a state this library returned earlier.
            let s = unsafe { snapshot(*slot) }?;
            inst.get_fmu_state(Some(s))?;
        }
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    call_status(c, Call::SetFmuState, |inst| {
        // SAFETY: FMUstate is null or a state this library returned.
        let s = unsafe { snapshot(FMUstate) }?;
        inst.set_fmu_state(s)
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2FreeFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    call_status(c, Call::FreeFmuState, |_| {
        if FMUstate.is_null() {
            return Err("FMUstate is NULL".into());
        }
        // SAFETY: non-null; the importer passes the slot holding a state of ours or NULL.
        let slot = unsafe { &mut *FMUstate };
        if slot.is_null() {
            return Ok(());
        }
        // SAFETY: a non-null *FMUstate is a state this library returned.
        let s = unsafe { snapshot(*slot) }?;
        s.magic = 0;
        // SAFETY: the state was created by Box::into_raw in this file and is freed once: the
        // slot is cleared below and the magic is zeroed.
        drop(unsafe { Box::from_raw(*slot as *mut Snapshot) });
        *slot = std::ptr::null_mut();
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    call_status(c, Call::SerializedFmuStateSize, |inst| {
        if size.is_null() {
            return Err("size is NULL".into());
        }
        // SAFETY: FMUstate is null or a state this library returned.
        let s = unsafe { snapshot(FMUstate) }?;
        let n = inst.serialize(s)?.len();
        // SAFETY: non-null and writable per the standard.
        unsafe { *size = n };
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    call_status(c, Call::SerializeFmuState, |inst| {
        // SAFETY: FMUstate is null or a state this library returned.
        let s = unsafe { snapshot(FMUstate) }?;
        let bytes = inst.serialize(s)?;
        if size < bytes.len() {
            return Err(format!(
                "size {size} is smaller than the serialized state ({} bytes, see fmi2SerializedFMUstateSize)",
                bytes.len()
            ));
        }
        // SAFETY: the importer passes `size` writable bytes.
        let out = unsafe { slice_mut(serializedState.cast::<u8>(), size, "serializedState") }?;
        out[..bytes.len()].copy_from_slice(&bytes);
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    call_status(c, Call::DeSerializeFmuState, |inst| {
        if FMUstate.is_null() {
            return Err("FMUstate is NULL".into());
        }
        // SAFETY: the importer passes `size` readable bytes.
        let bytes = unsafe { slice(serializedState.cast::<u8>(), size, "serializedState") }?;
        // SAFETY: non-null; the importer passes a writable slot.
        let slot = unsafe { &mut *FMUstate };
        if slot.is_null() {
            *slot = Box::into_raw(inst.deserialize(bytes)?) as fmi2FMUstate;
        } else {
            // SAFETY: a non-null *FMUstate is a state this library returned.
            let s = unsafe { snapshot(*slot) }?;
            inst.deserialize_into(bytes, s)?;
        }
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    _vUnknown_ref: *const fmi2ValueReference,
    _nUnknown: usize,
    _vKnown_ref: *const fmi2ValueReference,
    _nKnown: usize,
    _dvKnown: *const fmi2Real,
    _dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    call_status(c, Call::GetDirectionalDerivative, |_| {
        Err("not supported (providesDirectionalDerivative is false)".into())
    })
}

// ----- co-simulation ---------------------------------------------------------------------

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    call_status(c, Call::SetRealInputDerivatives, |_| {
        Err("not supported (canInterpolateInputs is false)".into())
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    call_status(c, Call::GetRealOutputDerivatives, |_| {
        Err("not supported (maxOutputDerivativeOrder is 0)".into())
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    call_status(c, Call::DoStep, |inst| {
        inst.log_call(Call::DoStep, || {
            format!("currentCommunicationPoint={currentCommunicationPoint}, communicationStepSize={communicationStepSize}")
        });
        inst.do_step(currentCommunicationPoint, communicationStepSize)
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    call_status(c, Call::CancelStep, |_| Ok(()))
}

/// Status queries answer `fmi2Discard` for what this FMU cannot report (the standard's rule),
/// which leaves the instance usable.
fn status_query<T>(
    c: fmi2Component,
    call: Call,
    out: *mut T,
    answer: impl FnOnce(&Instance) -> Option<T>,
) -> fmi2Status {
    match with(c, call, |inst| {
        if out.is_null() {
            return Err("value is NULL".into());
        }
        Ok(answer(inst))
    }) {
        Ok(Some(v)) => {
            // SAFETY: checked non-null above; the importer passes a writable slot.
            unsafe { out.write(v) };
            fmi2Status_fmi2OK
        }
        Ok(None) => fmi2Status_fmi2Discard,
        Err(s) => s,
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetStatus(
    c: fmi2Component,
    _s: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    // fmi2DoStepStatus and fmi2PendingStatus only exist after fmi2Pending, which never occurs.
    status_query(c, Call::GetStatus, value, |_| None)
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    status_query(c, Call::GetRealStatus, value, |inst| {
        (s == fmi2StatusKind_fmi2LastSuccessfulTime).then(|| inst.last_successful_time())
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    _s: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    status_query(c, Call::GetIntegerStatus, value, |_| None)
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // The slave never asks to terminate the simulation.
    status_query(c, Call::GetBooleanStatus, value, |_| {
        (s == fmi2StatusKind_fmi2Terminated).then_some(fmi2False as fmi2Boolean)
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    _s: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    status_query(c, Call::GetStringStatus, value, |_| None)
}

// Each export has the exact type the standard's header declares (compile-time check).
const _: () = {
    let _: fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);
    let _: fmi2GetVersionTYPE = Some(fmi2GetVersion);
    let _: fmi2SetDebugLoggingTYPE = Some(fmi2SetDebugLogging);
    let _: fmi2InstantiateTYPE = Some(fmi2Instantiate);
    let _: fmi2FreeInstanceTYPE = Some(fmi2FreeInstance);
    let _: fmi2SetupExperimentTYPE = Some(fmi2SetupExperiment);
    let _: fmi2EnterInitializationModeTYPE = Some(fmi2EnterInitializationMode);
    let _: fmi2ExitInitializationModeTYPE = Some(fmi2ExitInitializationMode);
    let _: fmi2TerminateTYPE = Some(fmi2Terminate);
    let _: fmi2ResetTYPE = Some(fmi2Reset);
    let _: fmi2GetRealTYPE = Some(fmi2GetReal);
    let _: fmi2GetIntegerTYPE = Some(fmi2GetInteger);
    let _: fmi2GetBooleanTYPE = Some(fmi2GetBoolean);
    let _: fmi2GetStringTYPE = Some(fmi2GetString);
    let _: fmi2SetRealTYPE = Some(fmi2SetReal);
    let _: fmi2SetIntegerTYPE = Some(fmi2SetInteger);
    let _: fmi2SetBooleanTYPE = Some(fmi2SetBoolean);
    let _: fmi2SetStringTYPE = Some(fmi2SetString);
    let _: fmi2GetFMUstateTYPE = Some(fmi2GetFMUstate);
    let _: fmi2SetFMUstateTYPE = Some(fmi2SetFMUstate);
    let _: fmi2FreeFMUstateTYPE = Some(fmi2FreeFMUstate);
    let _: fmi2SerializedFMUstateSizeTYPE = Some(fmi2SerializedFMUstateSize);
    let _: fmi2SerializeFMUstateTYPE = Some(fmi2SerializeFMUstate);
    let _: fmi2DeSerializeFMUstateTYPE = Some(fmi2DeSerializeFMUstate);
    let _: fmi2GetDirectionalDerivativeTYPE = Some(fmi2GetDirectionalDerivative);
    let _: fmi2SetRealInputDerivativesTYPE = Some(fmi2SetRealInputDerivatives);
    let _: fmi2GetRealOutputDerivativesTYPE = Some(fmi2GetRealOutputDerivatives);
    let _: fmi2DoStepTYPE = Some(fmi2DoStep);
    let _: fmi2CancelStepTYPE = Some(fmi2CancelStep);
    let _: fmi2GetStatusTYPE = Some(fmi2GetStatus);
    let _: fmi2GetRealStatusTYPE = Some(fmi2GetRealStatus);
    let _: fmi2GetIntegerStatusTYPE = Some(fmi2GetIntegerStatus);
    let _: fmi2GetBooleanStatusTYPE = Some(fmi2GetBooleanStatus);
    let _: fmi2GetStringStatusTYPE = Some(fmi2GetStringStatus);
};

/// Names of the 34 exported functions (for the export check in tests).
pub const EXPORTED: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];
