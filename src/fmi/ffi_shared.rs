//! What the C functions of both faces share: the guard every entry point runs under (the
//! instance behind the pointer, `catch_unwind`, the state machine's check), pointer arguments
//! as slices and strings, and the six FMU-state functions, which FMI 2 and FMI 3 define alike.
//! [`super::v2::ffi`] and [`super::v3::ffi`] declare the exports over these.

// One of the FFI modules that may use `unsafe` (the crate root denies it elsewhere).
#![allow(unsafe_code)]
// Pointer arguments are the C ABI's; every one is checked for null before it is used.
#![allow(clippy::not_unsafe_ptr_arg_deref)]

use std::ffi::{CStr, c_char, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

use super::instance::{Face, Instance};
use super::snapshot::Snapshot;
use super::status::Status;

/// An FMU state as both headers pass it (`fmi2FMUstate`, `fmi3FMUState`).
type StatePtr = *mut c_void;

pub(super) fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// What the shared entry points need of a face's C side, reached from the face's call
/// enumeration: given the call, [`with`], [`call_status`] and the functions below know the
/// instance and state types, the status codes to return and the names to use in messages.
pub(super) trait FaceCall: Copy {
    type Face: Face<Call = Self>;
    /// The face's `fmiXStatus`.
    type CStatus: Copy;
    const ERROR: Self::CStatus;
    /// The header's name of the FMU state arguments ("FMUstate" in FMI 2, "FMUState" in 3).
    const FMU_STATE: &'static str;
    /// What a saved state of this face is called when another pointer is passed for one.
    const STATE_KIND: &'static str;
    /// The function that tells the size a serialized state needs.
    const SIZE_FUNCTION: &'static str;
    fn c_status(s: Status) -> Self::CStatus;
}

/// The instance of face `F` behind `c`, if `c` looks like one.
///
/// # Safety
/// `c` must be null or a pointer returned by this library's instantiation of either face that
/// has not been freed (the standard's contract with the importer).
unsafe fn instance<'a, F: Face>(c: *mut c_void) -> Option<&'a mut Instance<F>> {
    if c.is_null() {
        return None;
    }
    let inst = c as *mut Instance<F>;
    // SAFETY: by the caller's contract `inst` points to a live instance of this library
    // (repr(C), magic first, whatever the face); the magic check catches an instance of the
    // other face, a saved state or another foreign pointer passed by mistake.
    unsafe {
        if (*inst).magic != F::INSTANCE_MAGIC {
            return None;
        }
        Some(&mut *inst)
    }
}

/// Runs `f` on the instance under `catch_unwind` and the state machine's check for `call`.
pub(super) fn with<C: FaceCall, T>(
    c: *mut c_void,
    call: C,
    f: impl FnOnce(&mut Instance<C::Face>) -> Result<T, String>,
) -> Result<T, C::CStatus> {
    // SAFETY: `c` comes from the importer, which passes what instantiation returned.
    let Some(inst) = (unsafe { instance::<C::Face>(c) }) else {
        return Err(C::ERROR);
    };
    match catch_unwind(AssertUnwindSafe(|| inst.run(call, f))) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(s)) => Err(C::c_status(s)),
        Err(payload) => Err(C::c_status(inst.on_panic(call, &panic_text(&*payload)))),
    }
}

/// Like [`with`], for calls that only return a status.
pub(super) fn call_status<C: FaceCall>(
    c: *mut c_void,
    call: C,
    f: impl FnOnce(&mut Instance<C::Face>) -> Result<(), String>,
) -> C::CStatus {
    match with(c, call, f) {
        Ok(()) => {
            // SAFETY: as in `with`; the instance is still live.
            unsafe { instance::<C::Face>(c) }.map_or(C::ERROR, |i| C::c_status(i.ok_status()))
        }
        Err(s) => s,
    }
}

/// Frees the instance behind `c` if it is one of the face of `call` (the `FreeInstance` of
/// both faces; `call` is that face's `FreeInstance`).
pub(super) fn free_instance<C: FaceCall>(c: *mut c_void, call: C) {
    // Unwind safe: a panic leaves nothing half-changed that is used afterwards (the instance
    // is either still live or gone).
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: `c` is null or a live instance of this library (standard's contract).
        let Some(inst) = (unsafe { instance::<C::Face>(c) }) else {
            return;
        };
        if inst.run(call, |_| Ok(())).is_err() {
            return;
        }
        inst.magic = 0;
        // SAFETY: `c` was created by Box::into_raw at instantiation and is freed only here;
        // the magic is cleared first so that a second free is refused where the memory
        // still reads as before (best effort: the standard makes a second call undefined).
        drop(unsafe { Box::from_raw(c as *mut Instance<C::Face>) });
    }));
}

/// `n` elements at `p`, or an error naming the argument and its count (`count`) if `p` is
/// null while `n > 0`.
///
/// # Safety
/// If non-null, `p` must point to `n` valid, initialized elements that live for `'a`.
pub(super) unsafe fn slice<'a, T>(
    p: *const T,
    n: usize,
    what: &str,
    count: &str,
) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(format!("{what} is NULL while {count} = {n}"));
    }
    // SAFETY: non-null, and by the caller's contract valid for n elements.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// Mutable counterpart of [`slice`].
///
/// # Safety
/// If non-null, `p` must point to `n` writable elements that live for `'a`.
pub(super) unsafe fn slice_mut<'a, T>(
    p: *mut T,
    n: usize,
    what: &str,
    count: &str,
) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(format!("{what} is NULL while {count} = {n}"));
    }
    // SAFETY: non-null, and by the caller's contract valid and writable for n elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// A C string argument as `&str`.
///
/// # Safety
/// If non-null, `p` must point to a NUL-terminated string.
pub(super) unsafe fn str_arg<'a>(p: *const c_char, what: &str) -> Result<&'a str, String> {
    if p.is_null() {
        return Err(format!("{what} is NULL"));
    }
    // SAFETY: non-null and NUL-terminated by the caller's contract.
    unsafe { CStr::from_ptr(p) }
        .to_str()
        .map_err(|_| format!("{what} is not valid UTF-8"))
}

/// The saved state of face `C::Face` behind `s`, if it looks like one.
///
/// # Safety
/// `s` must be null or a pointer this library returned as an FMU state and not freed.
unsafe fn snapshot<'a, C: FaceCall>(s: StatePtr) -> Result<&'a mut Snapshot<C::Face>, String> {
    if s.is_null() {
        return Err(format!("{} is NULL", C::FMU_STATE));
    }
    let p = s as *mut Snapshot<C::Face>;
    // SAFETY: by the caller's contract `p` is a live saved state of this library (repr(C),
    // magic first, whatever the face); a state of the other face has another magic.
    unsafe {
        if (*p).magic != <C::Face as Face>::SNAPSHOT_MAGIC {
            return Err(format!(
                "{} is not {} of this library",
                C::FMU_STATE,
                C::STATE_KIND
            ));
        }
        Ok(&mut *p)
    }
}

/// The slot an importer passes for a state to be written into, or an error if it is NULL.
///
/// # Safety
/// `slot` must be null or writable (the standard's contract).
unsafe fn state_slot<'a, C: FaceCall>(slot: *mut StatePtr) -> Result<&'a mut StatePtr, String> {
    if slot.is_null() {
        return Err(format!("{} is NULL", C::FMU_STATE));
    }
    // SAFETY: non-null; the importer passes a writable slot holding a state of ours or NULL.
    Ok(unsafe { &mut *slot })
}

/// `fmiXGetFMUstate`: a new saved state into an empty slot, or the current one into the state
/// the slot holds.
pub(super) fn get_fmu_state<C: FaceCall>(
    c: *mut c_void,
    call: C,
    slot: *mut StatePtr,
) -> C::CStatus {
    call_status(c, call, |inst| {
        // SAFETY: the importer passes a writable slot or NULL.
        let slot = unsafe { state_slot::<C>(slot) }?;
        if slot.is_null() {
            let s = inst.get_fmu_state(None)?.expect("a new snapshot");
            *slot = Box::into_raw(s) as StatePtr;
        } else {
            // SAFETY: a non-null slot holds a state this library returned earlier.
            let s = unsafe { snapshot::<C>(*slot) }?;
            inst.get_fmu_state(Some(s))?;
        }
        Ok(())
    })
}

/// `fmiXSetFMUstate`.
pub(super) fn set_fmu_state<C: FaceCall>(c: *mut c_void, call: C, state: StatePtr) -> C::CStatus {
    call_status(c, call, |inst| {
        // SAFETY: `state` is null or a state this library returned.
        let s = unsafe { snapshot::<C>(state) }?;
        inst.set_fmu_state(s)
    })
}

/// `fmiXFreeFMUstate`: frees the state the slot holds (none: nothing to do) and clears it.
pub(super) fn free_fmu_state<C: FaceCall>(
    c: *mut c_void,
    call: C,
    slot: *mut StatePtr,
) -> C::CStatus {
    call_status(c, call, |_| {
        // SAFETY: the importer passes a writable slot or NULL.
        let slot = unsafe { state_slot::<C>(slot) }?;
        if slot.is_null() {
            return Ok(());
        }
        // SAFETY: a non-null slot holds a state this library returned.
        let s = unsafe { snapshot::<C>(*slot) }?;
        s.magic = 0;
        // SAFETY: the state was created by Box::into_raw in this file and is freed once: the
        // slot is cleared below and the magic is zeroed.
        drop(unsafe { Box::from_raw(*slot as *mut Snapshot<C::Face>) });
        *slot = std::ptr::null_mut();
        Ok(())
    })
}

/// `fmiXSerializedFMUstateSize`.
pub(super) fn serialized_size<C: FaceCall>(
    c: *mut c_void,
    call: C,
    state: StatePtr,
    size: *mut usize,
) -> C::CStatus {
    call_status(c, call, |inst| {
        if size.is_null() {
            return Err("size is NULL".into());
        }
        // SAFETY: `state` is null or a state this library returned.
        let s = unsafe { snapshot::<C>(state) }?;
        let n = inst.serialized_len(s)?;
        // SAFETY: non-null and writable per the standard.
        unsafe { size.write(n) };
        Ok(())
    })
}

/// `fmiXSerializeFMUstate`: the state's bytes into the `size` bytes at `out`.
pub(super) fn serialize<C: FaceCall>(
    c: *mut c_void,
    call: C,
    state: StatePtr,
    out: *mut u8,
    size: usize,
) -> C::CStatus {
    call_status(c, call, |inst| {
        // SAFETY: `state` is null or a state this library returned.
        let s = unsafe { snapshot::<C>(state) }?;
        let bytes = inst.serialize(s)?;
        if size < bytes.len() {
            return Err(format!(
                "size {size} is smaller than the serialized state ({} bytes, see {})",
                bytes.len(),
                C::SIZE_FUNCTION
            ));
        }
        // SAFETY: the importer passes `size` writable bytes.
        let out = unsafe { slice_mut(out, size, "serializedState", "size") }?;
        out[..bytes.len()].copy_from_slice(&bytes);
        Ok(())
    })
}

/// `fmiXDeSerializeFMUstate`: the `size` bytes at `bytes` into a new state (empty slot) or
/// into the state the slot holds.
pub(super) fn deserialize<C: FaceCall>(
    c: *mut c_void,
    call: C,
    bytes: *const u8,
    size: usize,
    slot: *mut StatePtr,
) -> C::CStatus {
    call_status(c, call, |inst| {
        // SAFETY: the importer passes a writable slot or NULL.
        let slot = unsafe { state_slot::<C>(slot) }?;
        // SAFETY: the importer passes `size` readable bytes.
        let bytes = unsafe { slice(bytes, size, "serializedState", "size") }?;
        if slot.is_null() {
            *slot = Box::into_raw(inst.deserialize(bytes)?) as StatePtr;
        } else {
            // SAFETY: a non-null slot holds a state this library returned.
            let s = unsafe { snapshot::<C>(*slot) }?;
            inst.deserialize_into(bytes, s)?;
        }
        Ok(())
    })
}
