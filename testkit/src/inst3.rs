//! One FMI 3 Co-Simulation instance of a loaded binary ([`Api3`]), with a recording logger:
//! the calls a test makes, each returning the FMU's status, for tests that drive the C API as
//! an importer does (the conformance matrix, the clocked master).

// The FMU-state pointers are handed to the FMU under test unread: checking them is the FMU's
// job, and what the tests test.
#![allow(clippy::not_unsafe_ptr_arg_deref)]

use std::ffi::CString;

use fmi_sys::fmi3::*;

use crate::dist3::Api3;
use crate::logger::{Record, Recorder, Sink, logger3};

pub const OK: fmi3Status = fmi3Status_fmi3OK;
pub const ERROR: fmi3Status = fmi3Status_fmi3Error;

/// One instance with its own logger sink; freed on drop.
pub struct Inst3<'a> {
    pub api: &'a Api3,
    pub c: fmi3Instance,
    pub sink: Box<Sink<Recorder>>,
}

/// What `fmi3DoStep` returned through its output arguments.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Step {
    pub event_handling_needed: bool,
    pub terminate_simulation: bool,
    pub early_return: bool,
    pub last_successful_time: f64,
}

impl<'a> Inst3<'a> {
    /// `fmi3InstantiateCoSimulation` of the model with `token`, resources at the extracted
    /// FMU's `resources/` (FMI 3's plain path with a trailing separator).
    pub fn new(
        api: &'a Api3,
        token: &str,
        name: &str,
        event_mode: bool,
        logging: bool,
    ) -> Option<Self> {
        let res = api
            .fmu
            .as_ref()
            .map(crate::dist3::resource_path3)
            .unwrap_or_default();
        Self::cs(api, token, name, &res, event_mode, logging)
    }

    /// `fmi3InstantiateCoSimulation` with resources at `resources` (no event mode).
    pub fn new_at(api: &'a Api3, token: &str, name: &str, resources: &str) -> Option<Self> {
        Self::cs(api, token, name, resources, false, false)
    }

    fn cs(
        api: &'a Api3,
        token: &str,
        name: &str,
        resources: &str,
        event_mode: bool,
        logging: bool,
    ) -> Option<Self> {
        let sink = Sink::new(Recorder::default());
        let name = CString::new(name).unwrap();
        let token = CString::new(token).unwrap();
        let res = CString::new(resources).unwrap();
        // SAFETY: valid C strings and a logger environment that outlive the instance.
        let c = unsafe {
            (api.instantiate_cs)(
                name.as_ptr(),
                token.as_ptr(),
                res.as_ptr(),
                false,
                logging,
                event_mode,
                false,
                std::ptr::null(),
                0,
                sink.env(),
                logger3::<Recorder>(),
                None,
            )
        };
        (!c.is_null()).then_some(Inst3 { api, c, sink })
    }

    /// `fmi3InstantiateModelExchange` of the model with `token`, resources at `resources`
    /// (a plain path with a trailing separator; "" for none), or the sink with what it logged.
    pub fn new_me(
        api: &'a Api3,
        token: &str,
        name: &str,
        resources: &str,
    ) -> Result<Self, Box<Sink<Recorder>>> {
        let sink = Sink::new(Recorder::default());
        let name = CString::new(name).unwrap();
        let token = CString::new(token).unwrap();
        let res = CString::new(resources).unwrap();
        // SAFETY: valid C strings and a logger environment that outlive the instance.
        let c = unsafe {
            (api.instantiate_me)(
                name.as_ptr(),
                token.as_ptr(),
                res.as_ptr(),
                false,
                false,
                sink.env(),
                logger3::<Recorder>(),
            )
        };
        match c.is_null() {
            true => Err(sink),
            false => Ok(Inst3 { api, c, sink }),
        }
    }

    /// Whether an error naming every word of `words` was logged after record `before`.
    pub fn logged_error(&self, before: usize, words: &[&str]) -> bool {
        self.records()[before..].iter().any(|r| {
            r.status == ERROR
                && r.message
                    .as_deref()
                    .is_some_and(|t| words.iter().all(|w| t.contains(w)))
        })
    }

    pub fn records(&self) -> Vec<Record> {
        self.sink.records()
    }

    /// The last logged message, or "".
    pub fn last_message(&self) -> String {
        self.records()
            .last()
            .and_then(|r| r.message.clone())
            .unwrap_or_default()
    }

    // The calls. SAFETY for all of them: `self.c` is a live instance of this library (or
    // null, which the FMU must refuse); every pointer passed is valid for its count.

    pub fn enter_init(&mut self, start: f64, stop: Option<f64>) -> fmi3Status {
        // SAFETY: see above.
        unsafe {
            (self.api.enter_init)(
                self.c,
                false,
                0.0,
                start,
                stop.is_some(),
                stop.unwrap_or(0.0),
            )
        }
    }
    pub fn exit_init(&mut self) -> fmi3Status {
        // SAFETY: see above.
        unsafe { (self.api.exit_init)(self.c) }
    }
    pub fn enter_event_mode(&mut self) -> fmi3Status {
        // SAFETY: see above.
        unsafe { (self.api.enter_event_mode)(self.c) }
    }
    pub fn enter_step_mode(&mut self) -> fmi3Status {
        // SAFETY: see above.
        unsafe { (self.api.enter_step_mode)(self.c) }
    }
    pub fn terminate(&mut self) -> fmi3Status {
        // SAFETY: see above.
        unsafe { (self.api.terminate)(self.c) }
    }
    // Model Exchange.

    pub fn enter_continuous_time_mode(&mut self) -> fmi3Status {
        // SAFETY: see above.
        unsafe { (self.api.enter_continuous_time_mode)(self.c) }
    }
    pub fn set_time(&mut self, t: f64) -> fmi3Status {
        // SAFETY: see above.
        unsafe { (self.api.set_time)(self.c, t) }
    }
    pub fn set_states(&mut self, x: &[f64]) -> fmi3Status {
        // SAFETY: see above.
        unsafe { (self.api.set_continuous_states)(self.c, x.as_ptr(), x.len()) }
    }
    pub fn get_states(&mut self, x: &mut [f64]) -> fmi3Status {
        // SAFETY: see above.
        unsafe { (self.api.get_continuous_states)(self.c, x.as_mut_ptr(), x.len()) }
    }
    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> fmi3Status {
        // SAFETY: see above.
        unsafe { (self.api.get_continuous_state_derivatives)(self.c, dx.as_mut_ptr(), dx.len()) }
    }
    pub fn get_nominals(&mut self, x: &mut [f64]) -> fmi3Status {
        // SAFETY: see above.
        unsafe { (self.api.get_nominals_of_continuous_states)(self.c, x.as_mut_ptr(), x.len()) }
    }
    pub fn n_states(&mut self) -> (fmi3Status, usize) {
        let mut n = usize::MAX;
        // SAFETY: see above.
        let s = unsafe { (self.api.get_number_of_continuous_states)(self.c, &mut n) };
        (s, n)
    }
    pub fn n_event_indicators(&mut self) -> (fmi3Status, usize) {
        let mut n = usize::MAX;
        // SAFETY: see above.
        let s = unsafe { (self.api.get_number_of_event_indicators)(self.c, &mut n) };
        (s, n)
    }
    /// `fmi3CompletedIntegratorStep`: the status, enterEventMode and terminateSimulation.
    pub fn completed_integrator_step(&mut self) -> (fmi3Status, bool, bool) {
        let (mut e, mut t) = (true, true);
        // SAFETY: see above.
        let s = unsafe { (self.api.completed_integrator_step)(self.c, true, &mut e, &mut t) };
        (s, e, t)
    }
    /// `fmi3GetDirectionalDerivative`: `sensitivity = J seed`.
    pub fn directional(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> fmi3Status {
        // SAFETY: see above.
        unsafe {
            (self.api.get_directional_derivative)(
                self.c,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                seed.as_ptr(),
                seed.len(),
                sensitivity.as_mut_ptr(),
                sensitivity.len(),
            )
        }
    }
    /// `fmi3GetAdjointDerivative`: `sensitivity = Jᵀ seed`.
    pub fn adjoint(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> fmi3Status {
        // SAFETY: see above.
        unsafe {
            (self.api.get_adjoint_derivative)(
                self.c,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                seed.as_ptr(),
                seed.len(),
                sensitivity.as_mut_ptr(),
                sensitivity.len(),
            )
        }
    }

    pub fn reset(&mut self) -> fmi3Status {
        // SAFETY: see above.
        unsafe { (self.api.reset)(self.c) }
    }
    pub fn get_f64(&mut self, vrs: &[u32], n: usize) -> (fmi3Status, Vec<f64>) {
        let mut v = vec![0.0; n];
        // SAFETY: see above.
        let s =
            unsafe { (self.api.get_float64)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), n) };
        (s, v)
    }
    pub fn set_f64(&mut self, vrs: &[u32], values: &[f64]) -> fmi3Status {
        // SAFETY: see above.
        unsafe {
            (self.api.set_float64)(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        }
    }
    pub fn get_i32(&mut self, vrs: &[u32], n: usize) -> (fmi3Status, Vec<i32>) {
        let mut v = vec![0; n];
        // SAFETY: see above.
        let s = unsafe { (self.api.get_int32)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), n) };
        (s, v)
    }
    pub fn set_i64(&mut self, vrs: &[u32], values: &[i64]) -> fmi3Status {
        // SAFETY: see above.
        unsafe {
            (self.api.set_int64)(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        }
    }
    pub fn set_clock(&mut self, vr: u32) -> fmi3Status {
        // SAFETY: see above.
        unsafe { (self.api.set_clock)(self.c, &vr, 1, &true) }
    }
    /// `fmi3UpdateDiscreteStates`; the status and whether any output flag was set.
    pub fn update(&mut self) -> (fmi3Status, bool) {
        let mut f = [false; 5];
        let mut next = 0.0;
        let [a, b, c, d, e] = &mut f;
        // SAFETY: see above.
        let s = unsafe { (self.api.update_discrete_states)(self.c, a, b, c, d, e, &mut next) };
        (s, f.iter().any(|&x| x))
    }
    pub fn step(&mut self, t: f64, h: f64) -> (fmi3Status, Step) {
        let mut o = Step::default();
        // SAFETY: see above.
        let s = unsafe {
            (self.api.do_step)(
                self.c,
                t,
                h,
                true,
                &mut o.event_handling_needed,
                &mut o.terminate_simulation,
                &mut o.early_return,
                &mut o.last_successful_time,
            )
        };
        (s, o)
    }
}

/// The FMU state calls.
impl Inst3<'_> {
    pub fn get_state(&mut self) -> (fmi3Status, fmi3FMUState) {
        let mut p: fmi3FMUState = std::ptr::null_mut();
        // SAFETY: a live instance and a writable slot.
        let s = unsafe { (self.api.get_fmu_state)(self.c, &mut p) };
        (s, p)
    }
    pub fn set_state(&mut self, p: fmi3FMUState) -> fmi3Status {
        // SAFETY: a live instance; `p` is one of its states (or what the test wants refused).
        unsafe { (self.api.set_fmu_state)(self.c, p) }
    }
    pub fn free_state(&mut self, mut p: fmi3FMUState) -> fmi3Status {
        // SAFETY: as above.
        unsafe { (self.api.free_fmu_state)(self.c, &mut p) }
    }
    pub fn serialized_size(&mut self, p: fmi3FMUState) -> (fmi3Status, usize) {
        let mut n = 0;
        // SAFETY: as above, and a writable slot.
        let s = unsafe { (self.api.serialized_size)(self.c, p, &mut n) };
        (s, n)
    }
    pub fn serialize(&mut self, p: fmi3FMUState, size: usize) -> (fmi3Status, Vec<u8>) {
        let mut b = vec![0u8; size];
        // SAFETY: as above; `size` writable bytes.
        let s = unsafe { (self.api.serialize)(self.c, p, b.as_mut_ptr(), size) };
        (s, b)
    }
    /// The serialized bytes of state `p`, if both calls succeed.
    pub fn state_bytes(&mut self, p: fmi3FMUState) -> Option<Vec<u8>> {
        let (s, n) = self.serialized_size(p);
        if s != OK {
            return None;
        }
        let (s, b) = self.serialize(p, n);
        (s == OK).then_some(b)
    }
    pub fn deserialize(&mut self, bytes: &[u8]) -> (fmi3Status, fmi3FMUState) {
        let mut p: fmi3FMUState = std::ptr::null_mut();
        // SAFETY: `bytes` is readable for its length; a writable slot.
        let s = unsafe { (self.api.deserialize)(self.c, bytes.as_ptr(), bytes.len(), &mut p) };
        (s, p)
    }
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&std::ffi::CStr]) -> fmi3Status {
        let ptrs: Vec<fmi3String> = categories.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: `ptrs` holds valid C strings for its length.
        unsafe { (self.api.set_debug_logging)(self.c, on, ptrs.len(), ptrs.as_ptr()) }
    }
    /// Frees the instance now (the drop then does nothing).
    pub fn free(&mut self) {
        // SAFETY: a live instance, freed once (the pointer is cleared).
        unsafe { (self.api.free_instance)(self.c) };
        self.c = std::ptr::null_mut();
    }
}

impl Drop for Inst3<'_> {
    fn drop(&mut self) {
        // SAFETY: the instance is live (or null) and freed once.
        unsafe { (self.api.free_instance)(self.c) };
    }
}
