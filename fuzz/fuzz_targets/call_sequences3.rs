//! The FMI 3 twin of `call_sequences`: random call sequences with random arguments through the
//! FMI 3 C API (the `extern "C"` exports, linked from the rlib): up to 3 instances of any
//! model (the built-in ones, and a PUMA 560 arm, a Panda controller and a UR5 trajectory built
//! from their resources), with and without event mode, Co-Simulation and Model Exchange
//! instances (of the plants), FMU states, every function, null pointers, unknown references,
//! inner elements of arrays, wrong `nValues` and `nContinuousStates`, the clock, special
//! values.
//! Findings: a crash, a sanitizer report, a caught panic or a badly formed log call (see
//! common.rs), a leak at the end of an input.
#![no_main]

#[path = "common.rs"]
mod common;

use std::ffi::{CString, c_char};
use std::ptr::{null, null_mut};
use std::sync::OnceLock;

use astsmc_fmu::fmi::v3::ffi::*;
use astsmc_fmu::{fmi3InstantiateCoSimulation, fmi3InstantiateModelExchange};
use astsmc_testkit::{Model, models, n_vrs};
use common::{
    Bytes, CATEGORIES, Handle, MAX_INSTANCES, Out, Pool, States, logger3_env, read_strings,
    robot_targets, state_calls, value_refs,
};
use fmi_sys::fmi3::*;
use libfuzzer_sys::fuzz_target;

const OK: fmi3Status = fmi3Status_fmi3OK;

struct Slot {
    c: fmi3Instance,
    /// Value references in use: values, then time and the clock.
    n_vrs: u32,
    t: f64,
    /// The longest step: 1 s, or 10 ms for a robot model, whose step costs time in proportion
    /// to its length (as in `call_sequences`).
    max_h: f64,
    /// (model, loggingOn, eventModeUsed) when made with valid arguments: it may be pooled.
    /// A Model Exchange instance is never pooled.
    pooled: Option<(usize, bool, bool)>,
    /// The number of continuous states (0 for a Co-Simulation instance).
    nx: usize,
}

/// Instances of earlier inputs, reset, as in `call_sequences`.
static POOL: Pool<(usize, bool, bool)> = Pool::new();

fn to_pool(s: Slot) {
    match s.pooled {
        Some(key) => POOL.keep(
            key,
            s.c,
            // As many per (model, loggingOn, eventModeUsed) as an input can hold.
            MAX_INSTANCES,
            |c| fmi3Reset(c) == OK && fmi3SetDebugLogging(c, key.1, 0, null()) == OK,
            |c| fmi3FreeInstance(c),
        ),
        None => fmi3FreeInstance(s.c),
    }
}

/// Each model's instantiation token, resource path and number of value references, worked
/// out once for the process (listing a model's variables for every "instantiate" was a fifth
/// of the time), whether it is a described model, and whether it accepts event mode.
struct Target {
    token: CString,
    resources: CString,
    n_vrs: u32,
    described: bool,
    event_mode: bool,
}

/// A built-in model needs no resources; the process has none for it.
const NO_RESOURCES: &std::ffi::CStr = c"/nonexistent/resources/";

static TARGETS: OnceLock<Vec<Target>> = OnceLock::new();

fn targets() -> Vec<Target> {
    let mut t: Vec<Target> = models()
        .iter()
        .map(|m| Target {
            token: CString::new(m.guid()).unwrap(),
            resources: NO_RESOURCES.to_owned(),
            n_vrs: n_vrs(m),
            described: false,
            event_mode: true,
        })
        .collect();
    for (m, dir) in robot_targets("staged3") {
        t.push(Target {
            token: CString::new(Model::guid(&m)).unwrap(),
            // FMI 3's form: a plain path with a trailing separator.
            resources: CString::new(format!("{}/", dir.display())).unwrap(),
            n_vrs: n_vrs(&m),
            described: true,
            event_mode: true,
        });
    }
    // Asked once: a model without clocks refuses event mode, after it is built.
    for target in &mut t {
        let c = instantiate(
            c"probe".as_ptr(),
            target.token.as_ptr(),
            target.resources.as_ptr(),
            false,
            true,
            0,
        );
        target.event_mode = !c.is_null();
        if !c.is_null() {
            fmi3FreeInstance(c);
        }
    }
    t
}

/// As in `call_sequences`: a wrong token for a described model goes with no resources, which
/// reaches the same refusal as for a built-in model without reading and hashing its files;
/// so does event mode for one that refuses it. Each refusal built the model anew, and was two
/// thirds of the time (perf).
fn resources_for(t: &Target, bad_token: bool, event: bool) -> *const c_char {
    if t.described && (bad_token || (event && !t.event_mode)) {
        NO_RESOURCES.as_ptr()
    } else {
        t.resources.as_ptr()
    }
}

fuzz_target!(|data: &[u8]| {
    let targets = TARGETS.get_or_init(targets);
    one_input(data, targets)
});

fn instantiate(
    name: fmi3String,
    token: fmi3String,
    resources: fmi3String,
    logging: bool,
    event: bool,
    n_req: usize,
) -> fmi3Instance {
    let (logger, env) = logger3_env();
    let req = [0u32];
    fmi3InstantiateCoSimulation(
        name,
        token,
        resources,
        false,
        logging,
        event,
        false,
        req.as_ptr(),
        n_req,
        env,
        logger,
        None,
    )
}

fn one_input(data: &[u8], targets: &[Target]) {
    let mut b = Bytes::new(data);
    let mut inst: Vec<Slot> = Vec::new();
    let mut states = States::<Fmi3States>::new();
    let mut ops = 0;
    while !b.done() && ops < 200 {
        ops += 1;
        let op = b.u8() % 26;
        if op == 0 || inst.is_empty() {
            if inst.len() < MAX_INSTANCES {
                let k = b.u8() as usize;
                let m = k % targets.len();
                let token = if k & 0x80 != 0 {
                    c"{bad}".as_ptr()
                } else {
                    targets[m].token.as_ptr()
                };
                let name = if k & 0x40 != 0 {
                    c" ".as_ptr()
                } else {
                    c"fuzz".as_ptr()
                };
                let n_req = usize::from(k & 0x20 != 0);
                let logging = k & 1 == 1;
                let event = k & 2 == 2;
                let valid = k & 0xE0 == 0;
                let key = (m, logging, event);
                // Bit 0x10: a Model Exchange instance (of a plant; refused for the others).
                if k & 0x10 != 0 {
                    let (logger, env) = logger3_env();
                    let c = fmi3InstantiateModelExchange(
                        name,
                        token,
                        resources_for(&targets[m], k & 0x80 != 0, false),
                        false,
                        logging,
                        env,
                        logger,
                    );
                    if !c.is_null() {
                        let mut nx = 0usize;
                        fmi3GetNumberOfContinuousStates(c, &mut nx);
                        inst.push(Slot {
                            c,
                            n_vrs: targets[m].n_vrs + 2,
                            t: 0.0,
                            max_h: 0.01,
                            pooled: None,
                            nx,
                        });
                    }
                    continue;
                }
                let c = match valid.then(|| POOL.take(&key)).flatten() {
                    Some(c) => c,
                    None => instantiate(
                        name,
                        token,
                        resources_for(&targets[m], k & 0x80 != 0, event),
                        logging,
                        event,
                        n_req,
                    ),
                };
                if !c.is_null() {
                    inst.push(Slot {
                        c,
                        n_vrs: targets[m].n_vrs + 2,
                        t: 0.0,
                        max_h: if targets[m].described { 0.01 } else { 1.0 },
                        pooled: valid.then_some(key),
                        nx: 0,
                    });
                }
            }
            continue;
        }
        let i = b.u8() as usize % inst.len();
        let c = inst[i].c;
        let nv = inst[i].n_vrs;
        let n = (b.u8() % 4) as usize;
        let vrs = value_refs(&mut b, n, nv, 1);
        let vr_p = if b.u8().is_multiple_of(16) {
            null()
        } else {
            vrs.as_ptr()
        };
        // nValues: mostly a plausible count (arrays of these models hold up to 3 values).
        let nvals = match b.u8() % 4 {
            0 => b.u8() as usize % 8,
            _ => 2 * n,
        };
        match op {
            1 => {
                // A described model's instance goes back to the pool instead: making one
                // (reading and hashing its files) was two thirds of the time (perf).
                states.free_all(c);
                let s = inst.remove(i);
                match s.pooled {
                    Some((m, _, _)) if targets[m].described => to_pool(s),
                    _ => {
                        fmi3FreeInstance(c);
                    }
                }
            }
            2 => {
                let (td, tol, st, sd, sp) = (
                    b.u8() & 1 == 1,
                    b.real(),
                    b.real(),
                    b.u8() & 1 == 1,
                    b.real(),
                );
                if fmi3EnterInitializationMode(c, td, tol, st, sd, sp) == OK {
                    inst[i].t = st;
                }
            }
            3 => {
                fmi3ExitInitializationMode(c);
            }
            4 => {
                fmi3EnterEventMode(c);
            }
            5 => {
                fmi3EnterStepMode(c);
            }
            6 => {
                fmi3Terminate(c);
            }
            7 => {
                if fmi3Reset(c) == OK {
                    inst[i].t = 0.0;
                }
            }
            8 => {
                let mut out = Out::new(0.0, nvals);
                let p = if b.u8().is_multiple_of(16) {
                    null_mut()
                } else {
                    out.as_mut_ptr()
                };
                fmi3GetFloat64(c, vr_p, n, p, nvals);
            }
            9 => {
                let v: Vec<f64> = (0..nvals).map(|_| b.real()).collect();
                fmi3SetFloat64(c, vr_p, n, v.as_ptr(), nvals);
            }
            10 => {
                let mut out = Out::new(0i64, nvals);
                fmi3GetInt64(c, vr_p, n, out.as_mut_ptr(), nvals);
                let v: Vec<i64> = (0..nvals).map(|_| b.u32() as i32 as i64).collect();
                fmi3SetInt64(c, vr_p, n, v.as_ptr(), nvals);
            }
            11 => {
                let mut out = Out::new(0i32, nvals);
                fmi3GetInt32(c, vr_p, n, out.as_mut_ptr(), nvals);
                let v: Vec<i32> = (0..nvals).map(|_| b.u32() as i32).collect();
                fmi3SetInt32(c, vr_p, n, v.as_ptr(), nvals);
                let mut bo = Out::new(false, nvals);
                fmi3GetBoolean(c, vr_p, n, bo.as_mut_ptr(), nvals);
                let v: Vec<bool> = (0..nvals).map(|_| b.u8() & 1 == 1).collect();
                fmi3SetBoolean(c, vr_p, n, v.as_ptr(), nvals);
            }
            12 => {
                let mut f = Out::new(0f32, nvals);
                fmi3GetFloat32(c, vr_p, n, f.as_mut_ptr(), nvals);
                fmi3SetFloat32(c, vr_p, n, f.as_ptr(), nvals);
                let mut u = Out::new(0u64, nvals);
                fmi3GetUInt64(c, vr_p, n, u.as_mut_ptr(), nvals);
                fmi3SetUInt8(c, vr_p, n, [0u8; 8].as_ptr(), nvals.min(8));
                // The other integer types, which none of these models has (no input byte
                // read here: the corpus keeps its meaning).
                let (mut i8s, mut u8s) = (Out::new(0i8, nvals), Out::new(0u8, nvals));
                fmi3GetInt8(c, vr_p, n, i8s.as_mut_ptr(), nvals);
                fmi3SetInt8(c, vr_p, n, i8s.as_ptr(), nvals);
                fmi3GetUInt8(c, vr_p, n, u8s.as_mut_ptr(), nvals);
                let (mut i16s, mut u16s) = (Out::new(0i16, nvals), Out::new(0u16, nvals));
                fmi3GetInt16(c, vr_p, n, i16s.as_mut_ptr(), nvals);
                fmi3SetInt16(c, vr_p, n, i16s.as_ptr(), nvals);
                fmi3GetUInt16(c, vr_p, n, u16s.as_mut_ptr(), nvals);
                fmi3SetUInt16(c, vr_p, n, u16s.as_ptr(), nvals);
                let mut u32s = Out::new(0u32, nvals);
                fmi3GetUInt32(c, vr_p, n, u32s.as_mut_ptr(), nvals);
                fmi3SetUInt32(c, vr_p, n, u32s.as_ptr(), nvals);
                fmi3SetUInt64(c, vr_p, n, u.as_ptr(), nvals);
                let mut s = Out::new(null(), nvals);
                if fmi3GetString(c, vr_p, n, s.as_mut_ptr(), nvals) == OK {
                    read_strings(s.values());
                }
                let v = vec![c"s".as_ptr(); nvals];
                fmi3SetString(c, vr_p, n, v.as_ptr(), nvals);
                let mut sizes = Out::new(0usize, nvals);
                let mut bins = Out::new(null(), nvals);
                fmi3GetBinary(c, vr_p, n, sizes.as_mut_ptr(), bins.as_mut_ptr(), nvals);
                fmi3SetBinary(c, vr_p, n, sizes.as_ptr(), bins.as_ptr(), nvals);
            }
            13 => {
                let v: Vec<bool> = (0..n).map(|_| !b.u8().is_multiple_of(4)).collect();
                fmi3SetClock(c, vr_p, n, v.as_ptr());
                let mut out = Out::new(false, n);
                fmi3GetClock(c, vr_p, n, out.as_mut_ptr());
            }
            14 => {
                let mut f = [false; 5];
                let mut next = 0.0;
                let [a, bb, cc, d, e] = &mut f;
                fmi3UpdateDiscreteStates(c, a, bb, cc, d, e, &mut next);
                fmi3EvaluateDiscreteStates(c);
            }
            15 => {
                let mut x = Out::new(0.0, n);
                let mut q = Out::new(0 as fmi3IntervalQualifier, n);
                fmi3GetIntervalDecimal(c, vr_p, n, x.as_mut_ptr(), q.as_mut_ptr());
                fmi3GetShiftDecimal(c, vr_p, n, x.as_mut_ptr());
                let mut u = Out::new(0u64, n);
                let mut r = Out::new(0u64, n);
                fmi3GetIntervalFraction(c, vr_p, n, u.as_mut_ptr(), r.as_mut_ptr(), q.as_mut_ptr());
                fmi3GetShiftFraction(c, vr_p, n, u.as_mut_ptr(), r.as_mut_ptr());
                let v: Vec<f64> = (0..n).map(|_| b.real()).collect();
                fmi3SetIntervalDecimal(c, vr_p, n, v.as_ptr());
                fmi3SetShiftDecimal(c, vr_p, n, v.as_ptr());
                fmi3SetIntervalFraction(c, vr_p, n, u.as_ptr(), r.as_ptr());
                fmi3SetShiftFraction(c, vr_p, n, u.as_ptr(), r.as_ptr());
            }
            16 => states.get(c, &mut b),
            17 if !states.is_empty() => states.set(c, &mut b),
            18 if !states.is_empty() => states.free(c, &mut b),
            19 if !states.is_empty() => states.round_trip(c, &mut b),
            20 => {
                let t = if b.u8().is_multiple_of(8) {
                    b.real()
                } else {
                    inst[i].t
                };
                let h = match b.u8() % 8 {
                    0 => b.real().min(1.0),
                    1 => 0.1,
                    2 => 5e-4,
                    _ => 1e-3,
                }
                .min(inst[i].max_h);
                let (mut e, mut te, mut er, mut last) = (false, false, false, 0.0);
                if fmi3DoStep(c, t, h, true, &mut e, &mut te, &mut er, &mut last)
                    <= fmi3Status_fmi3Warning
                {
                    inst[i].t = last;
                }
            }
            21 => {
                let k = (b.u8() % 5) as usize;
                fmi3SetDebugLogging(c, b.u8() & 1 == 1, k, CATEGORIES.as_ptr());
            }
            22 => {
                let mut out = Out::new(0.0, n);
                let seed = vec![1.0; n];
                fmi3GetDirectionalDerivative(
                    c,
                    vr_p,
                    n,
                    vr_p,
                    n,
                    seed.as_ptr(),
                    n,
                    out.as_mut_ptr(),
                    n,
                );
                fmi3GetAdjointDerivative(
                    c,
                    vr_p,
                    n,
                    vr_p,
                    n,
                    seed.as_ptr(),
                    n,
                    out.as_mut_ptr(),
                    n,
                );
                let order = vec![1; n];
                fmi3GetOutputDerivatives(c, vr_p, n, order.as_ptr(), out.as_mut_ptr(), n);
                let mut k = 0usize;
                fmi3GetNumberOfVariableDependencies(c, b.u32(), &mut k);
                fmi3EnterConfigurationMode(c);
                fmi3ExitConfigurationMode(c);
            }
            23 => {
                // The Model Exchange functions, with the true number of states or not (on a
                // Co-Simulation instance: refused, with the reason).
                fmi3EnterContinuousTimeMode(c);
                let t = if b.u8().is_multiple_of(8) {
                    b.real()
                } else {
                    inst[i].t + 1e-3
                };
                if fmi3SetTime(c, t) == OK {
                    inst[i].t = t;
                }
                let mut k = 0usize;
                fmi3GetNumberOfContinuousStates(c, &mut k);
                fmi3GetNumberOfEventIndicators(c, &mut k);
                let nx = match b.u8() % 4 {
                    0 => b.u8() as usize % 16,
                    _ => inst[i].nx,
                };
                let mut x = Out::new(0.0, nx);
                let xp = if b.u8().is_multiple_of(16) {
                    null_mut()
                } else {
                    x.as_mut_ptr()
                };
                if fmi3GetContinuousStates(c, xp, nx) == OK && !xp.is_null() {
                    // Moved a little, or a special value in one of them.
                    for v in x.values_mut() {
                        *v += 1e-3 * (b.u8() as f64 - 128.0) / 128.0;
                    }
                    if nx > 0 && b.u8().is_multiple_of(8) {
                        let j = b.u8() as usize % nx;
                        x.values_mut()[j] = b.real();
                    }
                }
                fmi3SetContinuousStates(c, xp, nx);
                fmi3GetContinuousStateDerivatives(c, xp, nx);
                fmi3GetNominalsOfContinuousStates(c, xp, nx);
                fmi3GetEventIndicators(c, xp, b.u8() as usize % 2);
                let (mut e, mut te) = (false, false);
                fmi3CompletedIntegratorStep(c, true, &mut e, &mut te);
                fmi3EnterEventMode(c);
                fmi3ActivateModelPartition(c, b.u32(), b.real());
                // Instantiation with a wrong token: refused, with a reason.
                let (logger, env) = logger3_env();
                let (name, token) = (c"fuzz".as_ptr(), c"{x}".as_ptr());
                let me =
                    fmi3InstantiateModelExchange(name, token, null(), false, true, env, logger);
                let se = fmi3InstantiateScheduledExecution(
                    name,
                    token,
                    null(),
                    false,
                    true,
                    env,
                    logger,
                    None,
                    None,
                    None,
                );
                assert!(
                    me.is_null() && se.is_null(),
                    "an interface these FMUs lack instantiated"
                );
                assert!(!fmi3GetVersion().is_null());
            }
            24 => {
                // Our own pointers of the other kind, and NULLs.
                if let Some(s) = states.first() {
                    fmi3Terminate(s);
                }
                fmi3SetFMUState(c, c);
                fmi3DoStep(
                    null_mut(),
                    0.0,
                    1e-3,
                    true,
                    &mut false,
                    &mut false,
                    &mut false,
                    &mut 0.0,
                );
                fmi3FreeInstance(null_mut());
            }
            _ => {
                // Every value reference at once, with its true number of values or not.
                let all: Vec<u32> = (0..nv).collect();
                let k = b.u8() as usize % (2 * nv as usize).max(1);
                let mut out = Out::new(0.0, k);
                fmi3GetFloat64(c, all.as_ptr(), all.len(), out.as_mut_ptr(), k);
            }
        }
    }
    states.release(
        inst.first().map(|s| s.c),
        || {
            instantiate(
                c"cleanup".as_ptr(),
                targets[0].token.as_ptr(),
                targets[0].resources.as_ptr(),
                false,
                false,
                0,
            )
        },
        |c| fmi3FreeInstance(c),
    );
    for s in inst {
        to_pool(s);
    }
}

state_calls!(
    Fmi3States,
    OK,
    fmi3GetFMUState,
    fmi3SetFMUState,
    fmi3FreeFMUState,
    fmi3SerializedFMUStateSize,
    fmi3SerializeFMUState,
    fmi3DeserializeFMUState
);
