//! One FMI 2 Co-Simulation instance of a binary's exports ([`Api`]: a loaded copy of a built
//! FMU, or [`Api::in_process`], the crate's own functions), with its own logger sink: the
//! calls a test makes, each returning the FMU's status, for tests that drive the C API as an
//! importer does (the conformance matrix, the zero-allocation counts, the robot FMUs). The
//! FMI 3 twin is [`crate::inst3`].
//!
//! The calls that the zero-allocation tests measure (`set_real`, `get_real_into`,
//! `step_at`, `serialized_size`, `serialize_into`, ...) allocate nothing themselves; the
//! convenient ones that return a `Vec` do.

// The FMU-state pointers are handed to the FMU under test unread: checking them is the FMU's
// job, and what the tests test.
#![allow(clippy::not_unsafe_ptr_arg_deref)]

use std::ffi::{CStr, CString, c_char};
use std::ptr::{null, null_mut};

use fmi_sys::fmi2::*;

use crate::dist::Api;
use crate::logger::{Receiver, Record, Recorder, Sink};

pub const OK: fmi2Status = fmi2Status_fmi2OK;
pub const ERROR: fmi2Status = fmi2Status_fmi2Error;
/// The step [`Inst2::recovers`] takes.
pub const H: f64 = 1e-3;

/// A call that succeeded: fmi2OK. A call that did its job never returns fmi2Warning, even
/// when it logged a warning (the controller's gain condition), because strict importers treat
/// anything else as a failure.
pub fn success(s: fmi2Status) -> bool {
    s == OK
}

/// One instance with its own logger sink (receiver `R`); freed on drop, with the FMU states
/// it still holds.
pub struct Inst2<'a, R: Receiver = Recorder> {
    pub api: &'a Api,
    pub c: fmi2Component,
    pub sink: Box<Sink<R>>,
    _cb: Box<fmi2CallbackFunctions>,
    pub name: String,
    /// The communication point reached, tracked on our side.
    pub t: f64,
    /// The FMU states got or deserialized through this driver and not freed yet.
    pub states: Vec<fmi2FMUstate>,
}

impl<'a> Inst2<'a, Recorder> {
    /// `fmi2Instantiate` of the model with `guid` as a Co-Simulation instance `name`, with a
    /// recording logger and a resource location that does not exist.
    pub fn new(api: &'a Api, guid: &str, name: &str, logging_on: bool) -> Option<Self> {
        Self::with(
            api,
            guid,
            name,
            "file:///nonexistent/resources",
            logging_on,
            Recorder::default(),
        )
        .ok()
    }
}

impl<'a, R: Receiver> Inst2<'a, R> {
    /// `fmi2Instantiate` with every argument given; if the FMU refuses, the sink with what it
    /// logged.
    pub fn with(
        api: &'a Api,
        guid: &str,
        name: &str,
        resource_uri: &str,
        logging_on: bool,
        receiver: R,
    ) -> Result<Self, Box<Sink<R>>> {
        Self::with_type(
            api,
            fmi2Type_fmi2CoSimulation,
            guid,
            name,
            resource_uri,
            logging_on,
            receiver,
        )
    }

    /// [`Inst2::with`] for the interface `fmu_type` (`fmi2ModelExchange` or
    /// `fmi2CoSimulation`).
    pub fn with_type(
        api: &'a Api,
        fmu_type: fmi2Type,
        guid: &str,
        name: &str,
        resource_uri: &str,
        logging_on: bool,
        receiver: R,
    ) -> Result<Self, Box<Sink<R>>> {
        let sink = Sink::new(receiver);
        let cb = Box::new(sink.callbacks());
        let cname = CString::new(name).unwrap();
        let guid = CString::new(guid).unwrap();
        let uri = CString::new(resource_uri).unwrap();
        // SAFETY: valid C strings and a callbacks struct that outlive the instance.
        let c = unsafe {
            (api.instantiate)(
                cname.as_ptr(),
                fmu_type,
                guid.as_ptr(),
                uri.as_ptr(),
                &*cb,
                0,
                logging_on as fmi2Boolean,
            )
        };
        if c.is_null() {
            return Err(sink);
        }
        Ok(Inst2 {
            api,
            c,
            sink,
            _cb: cb,
            name: name.to_string(),
            t: 0.0,
            states: Vec::new(),
        })
    }

    // The calls. SAFETY for all of them: `self.c` is a live instance of this library (or
    // null, which the FMU must refuse); every pointer passed is null or valid for the count.

    pub fn setup(&mut self, stop: Option<f64>) -> fmi2Status {
        // SAFETY: see above.
        let s = unsafe {
            (self.api.setup_experiment)(
                self.c,
                0,
                0.0,
                0.0,
                stop.is_some() as fmi2Boolean,
                stop.unwrap_or(0.0),
            )
        };
        if s == OK {
            self.t = 0.0;
        }
        s
    }
    pub fn enter(&mut self) -> fmi2Status {
        // SAFETY: see above.
        unsafe { (self.api.enter_init)(self.c) }
    }
    pub fn exit(&mut self) -> fmi2Status {
        // SAFETY: see above.
        unsafe { (self.api.exit_init)(self.c) }
    }
    pub fn terminate(&mut self) -> fmi2Status {
        // SAFETY: see above.
        unsafe { (self.api.terminate)(self.c) }
    }
    pub fn reset(&mut self) -> fmi2Status {
        // SAFETY: see above.
        let s = unsafe { (self.api.reset)(self.c) };
        if s == OK {
            self.t = 0.0;
        }
        s
    }
    pub fn step_at(&mut self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: see above.
        let s = unsafe { (self.api.do_step)(self.c, t, h, 1) };
        if success(s) {
            self.t = t + h;
        }
        s
    }
    pub fn step(&mut self, h: f64) -> fmi2Status {
        self.step_at(self.t, h)
    }
    // ----- Model Exchange --------------------------------------------------------------

    pub fn set_time(&mut self, t: f64) -> fmi2Status {
        // SAFETY: see above.
        unsafe { (self.api.set_time)(self.c, t) }
    }
    pub fn set_states(&mut self, x: &[f64]) -> fmi2Status {
        // SAFETY: see above.
        unsafe { (self.api.set_continuous_states)(self.c, x.as_ptr(), x.len()) }
    }
    pub fn get_states(&mut self, x: &mut [f64]) -> fmi2Status {
        // SAFETY: see above.
        unsafe { (self.api.get_continuous_states)(self.c, x.as_mut_ptr(), x.len()) }
    }
    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> fmi2Status {
        // SAFETY: see above.
        unsafe { (self.api.get_derivatives)(self.c, dx.as_mut_ptr(), dx.len()) }
    }
    pub fn get_nominals(&mut self, x: &mut [f64]) -> fmi2Status {
        // SAFETY: see above.
        unsafe { (self.api.get_nominals)(self.c, x.as_mut_ptr(), x.len()) }
    }
    pub fn get_event_indicators(&mut self, z: &mut [f64]) -> fmi2Status {
        // SAFETY: see above.
        unsafe { (self.api.get_event_indicators)(self.c, z.as_mut_ptr(), z.len()) }
    }
    pub fn enter_event_mode(&mut self) -> fmi2Status {
        // SAFETY: see above.
        unsafe { (self.api.enter_event_mode)(self.c) }
    }
    /// `fmi2NewDiscreteStates`; the event info it wrote.
    pub fn new_discrete_states(&mut self) -> (fmi2Status, fmi2EventInfo) {
        let mut info = fmi2EventInfo {
            newDiscreteStatesNeeded: 7,
            terminateSimulation: 7,
            nominalsOfContinuousStatesChanged: 7,
            valuesOfContinuousStatesChanged: 7,
            nextEventTimeDefined: 7,
            nextEventTime: f64::NAN,
        };
        // SAFETY: see above.
        let s = unsafe { (self.api.new_discrete_states)(self.c, &mut info) };
        (s, info)
    }
    pub fn enter_continuous_time_mode(&mut self) -> fmi2Status {
        // SAFETY: see above.
        unsafe { (self.api.enter_continuous_time_mode)(self.c) }
    }
    /// `fmi2CompletedIntegratorStep`; whether the FMU asks for event mode, and to terminate.
    pub fn completed_integrator_step(&mut self) -> (fmi2Status, fmi2Boolean, fmi2Boolean) {
        let (mut event, mut stop) = (7, 7);
        // SAFETY: see above.
        let s = unsafe { (self.api.completed_integrator_step)(self.c, 1, &mut event, &mut stop) };
        (s, event, stop)
    }
    /// `fmi2GetDirectionalDerivative` into `out` (as long as `unknowns`; `seed` as `knowns`).
    pub fn directional(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        out: &mut [f64],
    ) -> fmi2Status {
        assert_eq!((unknowns.len(), knowns.len()), (out.len(), seed.len()));
        // SAFETY: see above.
        unsafe {
            (self.api.get_directional_derivative)(
                self.c,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                seed.as_ptr(),
                out.as_mut_ptr(),
            )
        }
    }

    pub fn get_real(&self, vrs: &[u32]) -> (fmi2Status, Vec<f64>) {
        let mut out = vec![f64::NAN; vrs.len()];
        let s = self.get_real_into(vrs, &mut out);
        (s, out)
    }
    /// `fmi2GetReal` into `out` (as long as `vrs`).
    pub fn get_real_into(&self, vrs: &[u32], out: &mut [f64]) -> fmi2Status {
        assert_eq!(vrs.len(), out.len());
        // SAFETY: see above.
        unsafe { (self.api.get_real)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
    }
    pub fn set_real(&self, vrs: &[u32], vals: &[f64]) -> fmi2Status {
        assert_eq!(vrs.len(), vals.len());
        // SAFETY: see above.
        unsafe { (self.api.set_real)(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) }
    }
    pub fn get_integer(&self, vrs: &[u32]) -> (fmi2Status, Vec<i32>) {
        let mut out = vec![i32::MIN; vrs.len()];
        // SAFETY: see above.
        let s =
            unsafe { (self.api.get_integer)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }
    pub fn set_integer(&self, vrs: &[u32], vals: &[i32]) -> fmi2Status {
        // SAFETY: see above.
        unsafe { (self.api.set_integer)(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) }
    }
    pub fn get_boolean(&self, vrs: &[u32]) -> (fmi2Status, Vec<i32>) {
        let mut out = vec![-7; vrs.len()];
        // SAFETY: see above.
        let s =
            unsafe { (self.api.get_boolean)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }
    pub fn set_boolean(&self, vrs: &[u32], vals: &[i32]) -> fmi2Status {
        // SAFETY: see above.
        unsafe { (self.api.set_boolean)(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) }
    }
    pub fn get_string(&self, vrs: &[u32]) -> fmi2Status {
        let mut out = vec![null::<c_char>(); vrs.len()];
        // SAFETY: see above.
        unsafe { (self.api.get_string)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
    }
    pub fn set_string(&self, vrs: &[u32]) -> fmi2Status {
        let vals = vec![c"x".as_ptr(); vrs.len()];
        // SAFETY: see above.
        unsafe { (self.api.set_string)(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) }
    }
    /// A new FMU state (kept, freed on drop).
    pub fn get_state(&mut self) -> (fmi2Status, fmi2FMUstate) {
        let mut s: fmi2FMUstate = null_mut();
        // SAFETY: see above; a writable slot holding NULL asks for a new state.
        let st = unsafe { (self.api.get_fmu_state)(self.c, &mut s) };
        if !s.is_null() {
            self.states.push(s);
        }
        (st, s)
    }
    pub fn set_state(&mut self, s: fmi2FMUstate) -> fmi2Status {
        // SAFETY: see above; `s` is a state of this library (or null).
        unsafe { (self.api.set_fmu_state)(self.c, s) }
    }
    pub fn free_state(&mut self, s: fmi2FMUstate) -> fmi2Status {
        let mut slot = s;
        // SAFETY: see above; the slot holds a state of this library.
        let st = unsafe { (self.api.free_fmu_state)(self.c, &mut slot) };
        if slot.is_null() {
            self.states.retain(|&x| x != s);
        }
        st
    }
    pub fn serialized_size(&self, s: fmi2FMUstate) -> (fmi2Status, usize) {
        let mut n = 0usize;
        // SAFETY: see above.
        let st = unsafe { (self.api.serialized_size)(self.c, s, &mut n) };
        (st, n)
    }
    pub fn serialize(&self, s: fmi2FMUstate, size: usize) -> (fmi2Status, Vec<u8>) {
        let mut buf = vec![0u8; size];
        let st = self.serialize_into(s, &mut buf);
        (st, buf)
    }
    /// `fmi2SerializeFMUstate` into all of `buf`.
    pub fn serialize_into(&self, s: fmi2FMUstate, buf: &mut [u8]) -> fmi2Status {
        // SAFETY: see above; `buf` has `buf.len()` writable bytes.
        unsafe { (self.api.serialize)(self.c, s, buf.as_mut_ptr().cast(), buf.len()) }
    }
    /// Serializes a state completely (size, then bytes); None if either call fails.
    pub fn state_bytes(&self, s: fmi2FMUstate) -> Option<Vec<u8>> {
        let (st, n) = self.serialized_size(s);
        if st != OK {
            return None;
        }
        let (st, b) = self.serialize(s, n);
        (st == OK).then_some(b)
    }
    pub fn deserialize(&mut self, bytes: &[u8]) -> (fmi2Status, fmi2FMUstate) {
        let mut s: fmi2FMUstate = null_mut();
        // SAFETY: see above.
        let st =
            unsafe { (self.api.deserialize)(self.c, bytes.as_ptr().cast(), bytes.len(), &mut s) };
        if !s.is_null() {
            self.states.push(s);
        }
        (st, s)
    }
    pub fn set_debug_logging(&self, on: bool, cats: &[&CStr]) -> fmi2Status {
        let ptrs: Vec<fmi2String> = cats.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: see above.
        unsafe {
            (self.api.set_debug_logging)(self.c, on as fmi2Boolean, ptrs.len(), ptrs.as_ptr())
        }
    }
    pub fn real_status(&self, kind: fmi2StatusKind) -> (fmi2Status, f64) {
        let mut x = f64::NAN;
        // SAFETY: see above.
        let s = unsafe { (self.api.get_real_status)(self.c, kind, &mut x) };
        (s, x)
    }
    /// Frees the states still held, then the instance (the drop then does nothing).
    pub fn free(&mut self) {
        if !self.c.is_null() {
            for s in std::mem::take(&mut self.states) {
                self.free_state(s);
            }
            // SAFETY: see above; freed once, then forgotten.
            unsafe { (self.api.free_instance)(self.c) };
            self.c = null_mut();
        }
    }

    /// Reset, then a full initialization and one step: the instance is usable again.
    pub fn recovers(&mut self) -> Result<(), String> {
        let steps = [
            ("reset", self.reset()),
            ("setup", self.setup(None)),
            ("enter", self.enter()),
            ("exit", self.exit()),
            ("step", self.step(H)),
        ];
        match steps.iter().find(|(_, s)| !success(*s)) {
            None => Ok(()),
            Some((what, s)) => Err(format!("not usable after reset: {what} gave {s}")),
        }
    }
}

/// What the recording logger received.
impl Inst2<'_, Recorder> {
    pub fn recs(&self) -> Vec<Record> {
        self.sink.recs.lock().unwrap().clone()
    }

    pub fn n_recs(&self) -> usize {
        self.sink.recs.lock().unwrap().len()
    }

    /// The last logged message (text), or "".
    pub fn last_message(&self) -> String {
        self.recs()
            .last()
            .and_then(|r| r.message.clone())
            .unwrap_or_default()
    }

    /// Whether a record since `from` is an error whose text contains every one of `words`.
    pub fn logged_error(&self, from: usize, words: &[&str]) -> bool {
        self.recs()[from..].iter().any(|r| {
            r.status == ERROR
                && r.category.as_deref() == Some("logStatusError")
                && r.message
                    .as_deref()
                    .is_some_and(|t| words.iter().all(|w| t.contains(w)))
        })
    }

    pub fn logged_status_since(&self, from: usize, status: fmi2Status) -> bool {
        self.recs()[from..].iter().any(|r| r.status == status)
    }

    /// Every logger call so far used "%s", our instance name and a declared category.
    pub fn log_is_well_formed(&self) -> Result<(), String> {
        const CATEGORIES: [&str; 6] = [
            "logEvents",
            "logStatusWarning",
            "logStatusError",
            "logStatusFatal",
            "logCalls",
            "logAll",
        ];
        for r in self.recs() {
            if r.fmt.as_deref() != Some("%s") {
                return Err(format!("logger called with format {:?}", r.fmt));
            }
            if r.name.as_deref() != Some(self.name.as_str()) {
                return Err(format!("logger called with instance name {:?}", r.name));
            }
            if !r
                .category
                .as_deref()
                .is_some_and(|c| CATEGORIES.contains(&c))
            {
                return Err(format!("undeclared log category {:?}", r.category));
            }
            if r.message.is_none() {
                return Err("logger called without a message".into());
            }
        }
        Ok(())
    }
}

impl<R: Receiver> Drop for Inst2<'_, R> {
    fn drop(&mut self) {
        self.free();
    }
}
