//! Random call sequences with random arguments through the C API (the `extern "C"` exports,
//! linked from the rlib): up to 3 instances of any model (Model Exchange instances of the
//! plants too), FMU states, every function (the Model Exchange ones with right and wrong state
//! counts), null pointers, unknown references, special values. Findings: a crash, a sanitizer report, a
//! caught panic or a badly formed log call (see common.rs), a leak at the end of an input.
//!
//! Speed: GUIDs are computed once, and instances made with valid arguments are reset and
//! reused by later inputs (see `Pool`).
//!
//! Step sizes are kept <= 10 ms: a plant step costs time proportional to h (RK4 sub-steps of
//! 0.1 ms; a 1 s step of the 6-joint arm is 40 000 articulated-body evaluations), which made
//! large steps most of an input's time without reaching new code. Large and huge steps are
//! covered by tests/it/conformance/ and tests/it/sampling.rs.
#![no_main]

#[path = "common.rs"]
mod common;

use std::ffi::{CString, c_char};
use std::ptr::{null, null_mut};
use std::sync::OnceLock;

use astsmc_fmu::fmi::v2::ffi::*;
use astsmc_fmu::fmi2Instantiate;
use astsmc_testkit::{Model, models, n_vrs};
use common::{
    Bytes, CATEGORIES, Handle, MAX_INSTANCES, Out, Pool, States, callbacks, read_strings,
    robot_targets, state_calls, value_refs,
};
use fmi_sys::fmi2::*;
use libfuzzer_sys::fuzz_target;

struct Slot {
    c: fmi2Component,
    n_vars: u32,
    t: f64,
    /// (model, loggingOn, Model Exchange) when made with valid arguments: it may go back to
    /// the pool.
    pooled: Option<(usize, bool, bool)>,
    /// Its number of continuous states (0 for a model without them).
    nx: usize,
}

/// Instances left by earlier inputs, by (model, loggingOn). fmi2Instantiate still runs when
/// the pool has none and for every invalid argument, and fmi2FreeInstance for every "free"
/// of a built-in model's instance in the input.
static POOL: Pool<(usize, bool, bool)> = Pool::new();

/// Back to the state fmi2Instantiate leaves (reset, logging as at instantiation) and into
/// the pool; freed if that fails or the pool is full.
fn to_pool(s: Slot) {
    match s.pooled {
        Some((m, logging, me)) => POOL.keep(
            (m, logging, me),
            s.c,
            // As many per (target, loggingOn) as an input can hold.
            MAX_INSTANCES,
            |c| {
                fmi2Reset(c) == fmi2Status_fmi2OK
                    && fmi2SetDebugLogging(c, logging as fmi2Boolean, 0, null())
                        == fmi2Status_fmi2OK
            },
            |c| fmi2FreeInstance(c),
        ),
        None => fmi2FreeInstance(s.c),
    }
}

/// One model the inputs may instantiate: its GUID, its `fmuResourceLocation`, its number
/// of value references, and whether it is a described model.
struct Target {
    guid: CString,
    resources: CString,
    n_vars: u32,
    described: bool,
    /// Its number of continuous states (Model Exchange models have some).
    nx: usize,
}

/// The built-in models and the robot models (PUMA 560 plant, Panda controller, UR5
/// trajectory, built from their descriptions in resources folders of their own), computed
/// once for the process. In a static: LeakSanitizer does not scan thread-local storage.
static TARGETS: OnceLock<Vec<Target>> = OnceLock::new();

fn targets() -> Vec<Target> {
    let mut t: Vec<Target> = models()
        .iter()
        .map(|m| Target {
            guid: CString::new(m.guid()).unwrap(),
            resources: CString::new("file:///nonexistent/resources").unwrap(),
            n_vars: n_vrs(m),
            described: false,
            nx: states_of(m),
        })
        .collect();
    for (m, dir) in robot_targets("staged") {
        t.push(Target {
            guid: CString::new(Model::guid(&m)).unwrap(),
            resources: CString::new(format!("file://{}", dir.display())).unwrap(),
            n_vars: n_vrs(&m),
            described: true,
            nx: states_of(&m),
        });
    }
    t
}

fn states_of(m: &impl Model) -> usize {
    m.variables()
        .iter()
        .filter(|d| d.derivative.is_some())
        .count()
}

/// The GUID-mismatch path of a described model (files read, model built, GUID compared)
/// costs more under the sanitizer than a whole input of calls, and reaches the same code
/// every time: for a described target, a wrong GUID goes with no resources, as for a
/// built-in model. tests/it/robot_fmus.rs checks the described refusals one by one.
fn resources_for(t: &Target, bad_guid: bool) -> *const c_char {
    if t.described && bad_guid {
        c"file:///nonexistent/resources".as_ptr()
    } else {
        t.resources.as_ptr()
    }
}

fuzz_target!(|data: &[u8]| one_input(data, TARGETS.get_or_init(targets)));

fn one_input(data: &[u8], targets: &[Target]) {
    let mut b = Bytes::new(data);
    let cb = callbacks();
    let mut inst: Vec<Slot> = Vec::new();
    let mut states = States::<Fmi2States>::new();
    let mut ops = 0;
    while !b.done() && ops < 200 {
        ops += 1;
        let op = b.u8() % 26;
        if op == 0 || inst.is_empty() {
            if inst.len() < MAX_INSTANCES {
                let k = b.u8() as usize;
                let m = k % targets.len();
                let guid = if k & 0x80 != 0 {
                    c"{bad}".as_ptr()
                } else {
                    targets[m].guid.as_ptr()
                };
                let name = if k & 0x40 != 0 {
                    c"".as_ptr()
                } else {
                    c"fuzz".as_ptr()
                };
                let ty = if k & 0x20 != 0 {
                    fmi2Type_fmi2ModelExchange
                } else {
                    fmi2Type_fmi2CoSimulation
                };
                let logging = k & 1 == 1;
                // Model Exchange is valid for a model with continuous states.
                let me = k & 0x20 != 0;
                let valid = k & 0xC0 == 0 && (!me || targets[m].nx > 0);
                let c = match valid.then(|| POOL.take(&(m, logging, me))).flatten() {
                    Some(c) => c,
                    None => fmi2Instantiate(
                        name,
                        ty,
                        guid,
                        resources_for(&targets[m], k & 0x80 != 0),
                        cb,
                        0,
                        logging as fmi2Boolean,
                    ),
                };
                if !c.is_null() {
                    inst.push(Slot {
                        c,
                        n_vars: targets[m].n_vars,
                        t: 0.0,
                        pooled: valid.then_some((m, logging, me)),
                        nx: targets[m].nx,
                    });
                }
            }
            continue;
        }
        let i = b.u8() as usize % inst.len();
        let c = inst[i].c;
        let nv = inst[i].n_vars;
        let n = (b.u8() % 4) as usize;
        let vrs = value_refs(&mut b, n, nv, 2);
        let null_vr = b.u8().is_multiple_of(16);
        let vr_p = if null_vr { null() } else { vrs.as_ptr() };
        match op {
            1 => {
                // Free the states through this instance first, then the instance; a
                // described model's instance goes back to the pool instead (see
                // `resources_for`: making one is most of an input's time).
                states.free_all(c);
                let s = inst.remove(i);
                match s.pooled {
                    Some((m, _, _)) if targets[m].described => to_pool(s),
                    _ => fmi2FreeInstance(c),
                }
            }
            2 => {
                let (td, tol, st, sd, sp) = (b.u8() & 1, b.real(), b.real(), b.u8() & 1, b.real());
                if fmi2SetupExperiment(c, td as i32, tol, st, sd as i32, sp) == fmi2Status_fmi2OK {
                    inst[i].t = st;
                }
            }
            3 => {
                fmi2EnterInitializationMode(c);
            }
            4 => {
                fmi2ExitInitializationMode(c);
            }
            5 => {
                fmi2Terminate(c);
            }
            6 => {
                if fmi2Reset(c) == fmi2Status_fmi2OK {
                    inst[i].t = 0.0;
                }
            }
            7 => {
                let mut out = Out::new(0.0, n);
                fmi2GetReal(
                    c,
                    vr_p,
                    n,
                    if b.u8().is_multiple_of(16) {
                        null_mut()
                    } else {
                        out.as_mut_ptr()
                    },
                );
            }
            8 => {
                let v: Vec<f64> = (0..n).map(|_| b.real()).collect();
                fmi2SetReal(c, vr_p, n, v.as_ptr());
            }
            9 => {
                let mut out = Out::new(0, n);
                fmi2GetInteger(c, vr_p, n, out.as_mut_ptr());
            }
            10 => {
                let v: Vec<i32> = (0..n).map(|_| b.u32() as i32).collect();
                fmi2SetInteger(c, vr_p, n, v.as_ptr());
            }
            11 => {
                let mut out = Out::new(0, n);
                fmi2GetBoolean(c, vr_p, n, out.as_mut_ptr());
            }
            12 => {
                let v: Vec<i32> = (0..n).map(|_| b.u8() as i32 - 1).collect();
                fmi2SetBoolean(c, vr_p, n, v.as_ptr());
            }
            13 => {
                let mut out = Out::new(null(), n);
                if fmi2GetString(c, vr_p, n, out.as_mut_ptr()) == fmi2Status_fmi2OK {
                    read_strings(out.values());
                }
                let v = vec![c"s".as_ptr(); n];
                fmi2SetString(c, vr_p, n, v.as_ptr());
            }
            14 => states.get(c, &mut b),
            15 if !states.is_empty() => states.set(c, &mut b),
            16 if !states.is_empty() => states.free(c, &mut b),
            17 if !states.is_empty() => states.round_trip(c, &mut b),
            18 => {
                let t = if b.u8().is_multiple_of(8) {
                    b.real()
                } else {
                    inst[i].t
                };
                let h = match b.u8() % 8 {
                    0 => b.real().min(1e-2),
                    1 => 1e-2,
                    _ => 1e-3,
                };
                if fmi2DoStep(c, t, h, 1) <= fmi2Status_fmi2Warning {
                    inst[i].t = t + h;
                }
            }
            19 => {
                let kind = b.u8() as u32 % 5;
                let mut st = 0;
                let mut r = 0.0;
                let mut iv = 0;
                let mut s = null();
                fmi2GetStatus(c, kind, &mut st);
                fmi2GetRealStatus(c, kind, &mut r);
                fmi2GetIntegerStatus(c, kind, &mut iv);
                fmi2GetBooleanStatus(c, kind, &mut iv);
                fmi2GetStringStatus(c, kind, &mut s);
            }
            20 => {
                let k = (b.u8() % 5) as usize;
                fmi2SetDebugLogging(c, (b.u8() & 1) as i32, k, CATEGORIES.as_ptr());
            }
            21 => {
                let mut out = Out::new(0.0, n);
                let dv = vec![1.0; n];
                let order = vec![1; n];
                fmi2GetDirectionalDerivative(c, vr_p, n, vr_p, n, dv.as_ptr(), out.as_mut_ptr());
                fmi2SetRealInputDerivatives(c, vr_p, n, order.as_ptr(), dv.as_ptr());
                fmi2GetRealOutputDerivatives(c, vr_p, n, order.as_ptr(), out.as_mut_ptr());
                fmi2CancelStep(c);
            }
            22 => {
                // Our own pointers of the other kind, and NULLs.
                if let Some(s) = states.first() {
                    fmi2DoStep(s, 0.0, 1e-3, 1);
                }
                fmi2SetFMUstate(c, c);
                fmi2DoStep(null_mut(), 0.0, 1e-3, 1);
                fmi2FreeInstance(null_mut());
            }
            23 => {
                // The Model Exchange calls an integrator makes, with the right number of
                // states or a wrong one, special values and NULLs.
                let nx = if b.u8().is_multiple_of(8) {
                    (b.u8() % 16) as usize
                } else {
                    inst[i].nx
                };
                let x: Vec<f64> = (0..nx).map(|_| b.real()).collect();
                let mut out = Out::new(0.0, nx);
                let null_x = b.u8().is_multiple_of(16);
                match b.u8() % 6 {
                    0 => {
                        fmi2SetTime(c, b.real());
                    }
                    1 => {
                        let p = if null_x { null() } else { x.as_ptr() };
                        fmi2SetContinuousStates(c, p, nx);
                    }
                    2 => {
                        let p = if null_x { null_mut() } else { out.as_mut_ptr() };
                        fmi2GetDerivatives(c, p, nx);
                    }
                    3 => {
                        fmi2GetContinuousStates(c, out.as_mut_ptr(), nx);
                    }
                    4 => {
                        fmi2GetNominalsOfContinuousStates(c, out.as_mut_ptr(), nx);
                    }
                    _ => {
                        fmi2GetEventIndicators(c, out.as_mut_ptr(), nx);
                    }
                }
            }
            24 => {
                // The event iteration and the mode changes; the directional derivative of
                // every derivative (a Jacobian column) for a seed of random references.
                match b.u8() % 5 {
                    0 => {
                        fmi2EnterEventMode(c);
                    }
                    1 => {
                        let mut info = fmi2EventInfo {
                            newDiscreteStatesNeeded: 0,
                            terminateSimulation: 0,
                            nominalsOfContinuousStatesChanged: 0,
                            valuesOfContinuousStatesChanged: 0,
                            nextEventTimeDefined: 0,
                            nextEventTime: 0.0,
                        };
                        let p = if null_vr { null_mut() } else { &mut info as *mut _ };
                        fmi2NewDiscreteStates(c, p);
                    }
                    2 => {
                        fmi2EnterContinuousTimeMode(c);
                    }
                    3 => {
                        let (mut e, mut t) = (0, 0);
                        let pe = if null_vr { null_mut() } else { &mut e as *mut _ };
                        fmi2CompletedIntegratorStep(c, 1, pe, &mut t);
                    }
                    _ => {
                        let unknowns: Vec<u32> = (nv.saturating_sub(inst[i].nx as u32)..nv).collect();
                        let mut out = Out::new(0.0, unknowns.len());
                        let dv: Vec<f64> = (0..n).map(|_| b.real()).collect();
                        fmi2GetDirectionalDerivative(
                            c,
                            unknowns.as_ptr(),
                            unknowns.len(),
                            vr_p,
                            n,
                            dv.as_ptr(),
                            out.as_mut_ptr(),
                        );
                    }
                }
            }
            _ => {
                let mut out = Out::new(0.0, nv as usize);
                let all: Vec<u32> = (0..nv).collect();
                fmi2GetReal(c, all.as_ptr(), all.len(), out.as_mut_ptr());
            }
        }
    }
    // Everything is released, so that a leak is a finding.
    states.release(
        inst.first().map(|s| s.c),
        || {
            fmi2Instantiate(
                c"cleanup".as_ptr(),
                fmi2Type_fmi2CoSimulation,
                targets[0].guid.as_ptr(),
                null(),
                cb,
                0,
                0,
            )
        },
        |c| fmi2FreeInstance(c),
    );
    for s in inst {
        to_pool(s);
    }
}

state_calls!(
    Fmi2States,
    fmi2Status_fmi2OK,
    fmi2GetFMUstate,
    fmi2SetFMUstate,
    fmi2FreeFMUstate,
    fmi2SerializedFMUstateSize,
    fmi2SerializeFMUstate,
    fmi2DeSerializeFMUstate
);
