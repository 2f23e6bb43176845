//! Random bytes into fmi2DeSerializeFMUstate, then fmi2SetFMUstate and steps. Three ways to
//! build the bytes from the input, so that the checks behind the checksum are reached too:
//! raw bytes; a valid header for the model with the input as payload and a correct checksum;
//! a valid state of the model with input-chosen bytes overwritten and the checksum fixed up.
//! Findings: a crash, a sanitizer report, a caught panic (common.rs), a leak, a timeout, or
//! fmi2OK with a non-finite Real output after an accepted state.
//!
//! Speed: one instance per model lives for the whole process; each input restores it to a
//! state saved after initialization (fmi2SetFMUstate, which the conformance tests show
//! continues bit for bit) instead of instantiating, initializing and stepping again.
#![no_main]

#[path = "common.rs"]
mod common;

use std::ffi::CString;
use std::ptr::{null, null_mut};
use std::sync::Mutex;

use astsmc_fmu::fmi::codec::{FORMAT_VERSION, MAGIC, fnv1a64};
use astsmc_fmu::fmi::v2::ffi::*;
use astsmc_fmu::fmi::model::Causality;
use astsmc_fmu::fmi2Instantiate;
use astsmc_testkit::{ModelEntry, models, reals};
use common::{Bytes, Out, callbacks};
use fmi_sys::fmi2::*;
use libfuzzer_sys::fuzz_target;

fn with_checksum(mut body: Vec<u8>) -> Vec<u8> {
    let s = fnv1a64(&body);
    body.extend_from_slice(&s.to_le_bytes());
    body
}

/// One model's instance, kept across inputs, with what each input needs of the model: the
/// instance's FMU state and serialized bytes after initialization and 0..=3 steps of 1 ms,
/// made once, so that an input restores one (fmi2SetFMUstate) instead of resetting,
/// initializing and stepping again, and edits bytes instead of serializing again.
struct Fixture {
    guid: CString,
    outs: Vec<u32>,
    c: fmi2Component,
    bases: Vec<(fmi2FMUstate, Vec<u8>)>,
}

impl Fixture {
    fn new(m: &'static ModelEntry) -> Fixture {
        let mut f = Fixture {
            guid: CString::new(m.guid()).unwrap(),
            outs: reals(m, Causality::Output),
            c: null_mut(),
            bases: Vec::new(),
        };
        f.instantiate();
        let c = f.c;
        fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
        fmi2EnterInitializationMode(c);
        fmi2ExitInitializationMode(c);
        let mut t = 0.0;
        for k in 0..4 {
            if k > 0 {
                assert_eq!(fmi2DoStep(c, t, 1e-3, 1), fmi2Status_fmi2OK);
                t += 1e-3;
            }
            let mut s: fmi2FMUstate = null_mut();
            assert_eq!(fmi2GetFMUstate(c, &mut s), fmi2Status_fmi2OK);
            let mut size = 0usize;
            fmi2SerializedFMUstateSize(c, s, &mut size);
            let mut buf = vec![0u8; size];
            fmi2SerializeFMUstate(c, s, buf.as_mut_ptr().cast(), size);
            f.bases.push((s, buf));
        }
        f
    }

    fn instantiate(&mut self) {
        self.c = fmi2Instantiate(
            c"fuzz".as_ptr(),
            fmi2Type_fmi2CoSimulation,
            self.guid.as_ptr(),
            null(),
            callbacks(),
            0,
            0,
        );
        assert!(!self.c.is_null());
    }

    /// The instance, initialized and stepped `steps` times; a new one if it refuses the
    /// saved state (an earlier input left it failed, say).
    fn restore(&mut self, steps: usize) -> fmi2Component {
        let base = self.bases[steps].0;
        if fmi2SetFMUstate(self.c, base) != fmi2Status_fmi2OK {
            fmi2FreeInstance(self.c);
            self.instantiate();
            assert_eq!(fmi2SetFMUstate(self.c, base), fmi2Status_fmi2OK);
        }
        self.c
    }
}

// SAFETY: an instance may move between threads, used by one at a time (the Mutex).
unsafe impl Send for Fixture {}

/// In a static, not a thread-local: LeakSanitizer does not scan thread-local storage and
/// would report the instances as leaked.
static FIXTURES: Mutex<Vec<Fixture>> = Mutex::new(Vec::new());

fuzz_target!(|data: &[u8]| {
    let mut fixtures = FIXTURES.lock().unwrap();
    if fixtures.is_empty() {
        *fixtures = models().iter().map(Fixture::new).collect();
    }
    let mut b = Bytes::new(data);
    let k = b.u8() as usize % fixtures.len();
    one_input(&mut fixtures[k], b);
});

fn one_input(f: &mut Fixture, mut b: Bytes) {
    let mode = b.u8() % 3;
    let steps_before = (b.u8() % 4) as usize;
    let c = f.restore(steps_before);
    let (guid, outs) = (&f.guid, &f.outs);
    let bytes: Vec<u8> = match mode {
        0 => b.rest().to_vec(),
        1 => {
            let payload = b.rest();
            let mut w = Vec::new();
            w.extend_from_slice(MAGIC);
            w.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
            w.extend_from_slice(&(guid.as_bytes().len() as u32).to_le_bytes());
            w.extend_from_slice(guid.as_bytes());
            w.extend_from_slice(&(payload.len() as u64).to_le_bytes());
            w.extend_from_slice(payload);
            with_checksum(w)
        }
        _ => {
            let valid = &f.bases[steps_before].1;
            let mut body = valid[..valid.len() - 8].to_vec();
            while !b.done() {
                let at = ((b.u8() as usize) << 8 | b.u8() as usize) % body.len();
                body[at] = b.u8();
            }
            with_checksum(body)
        }
    };
    let mut st: fmi2FMUstate = null_mut();
    if fmi2DeSerializeFMUstate(c, bytes.as_ptr().cast(), bytes.len(), &mut st) == fmi2Status_fmi2OK
    {
        fmi2SetFMUstate(c, st);
        let mut now = 0.0;
        fmi2GetRealStatus(c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut now);
        let mut y = Out::new(0.0, outs.len());
        for _ in 0..3 {
            if fmi2DoStep(c, now, 1e-3, 1) > fmi2Status_fmi2Warning {
                break;
            }
            now += 1e-3;
            if fmi2GetReal(c, outs.as_ptr(), outs.len(), y.as_mut_ptr()) == fmi2Status_fmi2OK {
                assert!(
                    y.values().iter().all(|x| x.is_finite()),
                    "fmi2OK with non-finite outputs {:?}",
                    y.values()
                );
            }
        }
        fmi2FreeFMUstate(c, &mut st);
    }
}
