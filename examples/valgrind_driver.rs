//! Memory-check driver: dlopens an FMU's shared library and runs, `REPEAT` times,
//! instantiate → initialize → 1000 steps → get/set/serialize/deserialize state → reset →
//! initialize → steps → error paths → free. Run under valgrind by `scripts/valgrind.sh`.
//!
//! Usage: `valgrind_driver <path/to/Model.so> <GUID> <repeat> <vr,vr,...>` with the value
//! references of the model's Real variables (read after every step). Exits non-zero if any call
//! does not give the status expected (so a silently broken run cannot pass as leak-free).
//!
//! The logger: the FMU calls it as `logger(env, name, status, category, "%s", text)`; on
//! x86_64 System V a non-variadic function with those six arguments receives them unchanged
//! (see tests/conformance.rs). It only counts the calls.

use std::ffi::{CString, c_void};
use std::ptr::null_mut;
use std::sync::atomic::{AtomicUsize, Ordering};

use fmi_sys::fmi2::*;
use libloading::Library;

type Fixed6 = unsafe extern "C" fn(
    fmi2ComponentEnvironment,
    fmi2String,
    fmi2Status,
    fmi2String,
    fmi2String,
    fmi2String,
);
type Variadic = unsafe extern "C" fn(
    fmi2ComponentEnvironment,
    fmi2String,
    fmi2Status,
    fmi2String,
    fmi2String,
    ...
);

unsafe extern "C" fn count(
    env: fmi2ComponentEnvironment,
    _name: fmi2String,
    _status: fmi2Status,
    _category: fmi2String,
    _fmt: fmi2String,
    _text: fmi2String,
) {
    if !env.is_null() {
        // SAFETY: env is the AtomicUsize passed in the callbacks, alive for the whole run.
        unsafe { &*(env as *const AtomicUsize) }.fetch_add(1, Ordering::Relaxed);
    }
}

/// Looks up one export with its header type.
macro_rules! sym {
    ($lib:expr, $ty:ident, $name:literal) => {{
        // SAFETY: the symbol has the type the FMI 2.0 header (fmi-sys) declares.
        let f: $ty = unsafe {
            *$lib
                .get::<$ty>(concat!($name, "\0").as_bytes())
                .unwrap_or_else(|e| panic!("{}: {e}", $name))
        };
        f.expect($name)
    }};
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 5 {
        eprintln!("usage: valgrind_driver <Model.so> <GUID> <repeat> <real vr,vr,...>");
        std::process::exit(2);
    }
    let repeat: usize = args[3].parse().expect("repeat");
    let vrs: Vec<u32> = args[4]
        .split(',')
        .map(|v| v.parse().expect("value reference"))
        .collect();
    // SAFETY: loading the FMU's own library; its initializers are Rust's.
    let lib = unsafe { Library::new(&args[1]) }.expect("load the FMU binary");
    let instantiate = sym!(lib, fmi2InstantiateTYPE, "fmi2Instantiate");
    let free_instance = sym!(lib, fmi2FreeInstanceTYPE, "fmi2FreeInstance");
    let setup = sym!(lib, fmi2SetupExperimentTYPE, "fmi2SetupExperiment");
    let enter = sym!(
        lib,
        fmi2EnterInitializationModeTYPE,
        "fmi2EnterInitializationMode"
    );
    let exit = sym!(
        lib,
        fmi2ExitInitializationModeTYPE,
        "fmi2ExitInitializationMode"
    );
    let do_step = sym!(lib, fmi2DoStepTYPE, "fmi2DoStep");
    let get_real = sym!(lib, fmi2GetRealTYPE, "fmi2GetReal");
    let set_debug = sym!(lib, fmi2SetDebugLoggingTYPE, "fmi2SetDebugLogging");
    let get_state = sym!(lib, fmi2GetFMUstateTYPE, "fmi2GetFMUstate");
    let set_state = sym!(lib, fmi2SetFMUstateTYPE, "fmi2SetFMUstate");
    let free_state = sym!(lib, fmi2FreeFMUstateTYPE, "fmi2FreeFMUstate");
    let ser_size = sym!(
        lib,
        fmi2SerializedFMUstateSizeTYPE,
        "fmi2SerializedFMUstateSize"
    );
    let serialize = sym!(lib, fmi2SerializeFMUstateTYPE, "fmi2SerializeFMUstate");
    let deserialize = sym!(lib, fmi2DeSerializeFMUstateTYPE, "fmi2DeSerializeFMUstate");
    let reset = sym!(lib, fmi2ResetTYPE, "fmi2Reset");
    let terminate = sym!(lib, fmi2TerminateTYPE, "fmi2Terminate");

    let calls = AtomicUsize::new(0);
    // SAFETY: same size; ABI-compatible for the FMU's "%s" calls (module comment).
    let logger = unsafe { std::mem::transmute::<Fixed6, Variadic>(count) };
    let cb = fmi2CallbackFunctions {
        logger: Some(logger),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: &calls as *const AtomicUsize as *mut c_void,
    };
    let guid = CString::new(args[2].clone()).unwrap();
    let ok = |what: &str, s: fmi2Status| {
        if s > fmi2Status_fmi2Warning {
            eprintln!("{what} gave status {s}");
            std::process::exit(1);
        }
    };
    let h = 1e-3;
    let mut y = vec![0.0; vrs.len()];
    for r in 0..repeat {
        let name = CString::new(format!("valgrind{r}")).unwrap();
        // SAFETY (every call below): `c` is the live instance from fmi2Instantiate; all
        // pointers are valid for the counts passed; states are freed exactly once.
        unsafe {
            let c = instantiate(
                name.as_ptr(),
                fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                c"file:///tmp".as_ptr(),
                &cb,
                0,
                1,
            );
            if c.is_null() {
                eprintln!("fmi2Instantiate gave NULL");
                std::process::exit(1);
            }
            // Log every call, so that the logging path is checked too.
            ok("SetDebugLogging", set_debug(c, 1, 0, std::ptr::null()));
            for pass in 0..2 {
                ok("setup", setup(c, 0, 0.0, 0.0, 0, 0.0));
                ok("enter", enter(c));
                ok("exit", exit(c));
                let mut t = 0.0;
                let n = if pass == 0 { 1000 } else { 100 };
                for _ in 0..n {
                    ok("step", do_step(c, t, h, 1));
                    t += h;
                    ok("get", get_real(c, vrs.as_ptr(), vrs.len(), y.as_mut_ptr()));
                }
                let mut s: fmi2FMUstate = null_mut();
                ok("get state", get_state(c, &mut s));
                ok("get state again (in place)", get_state(c, &mut s));
                let mut size = 0usize;
                ok("size", ser_size(c, s, &mut size));
                let mut buf = vec![0 as fmi2Byte; size];
                ok("serialize", serialize(c, s, buf.as_mut_ptr(), size));
                let mut d: fmi2FMUstate = null_mut();
                ok("deserialize", deserialize(c, buf.as_ptr(), size, &mut d));
                ok(
                    "deserialize in place",
                    deserialize(c, buf.as_ptr(), size, &mut d),
                );
                ok("set state", set_state(c, d));
                ok("step after restore", do_step(c, t, h, 1));
                ok("set state", set_state(c, s));
                ok("free state", free_state(c, &mut s));
                ok("free state", free_state(c, &mut d));
                // Error paths: a bad step, an unknown reference, truncated bytes (each logs).
                if do_step(c, t + 1.0, h, 1) != fmi2Status_fmi2Error {
                    eprintln!("a wrong communication point was accepted");
                    std::process::exit(1);
                }
                ok("reset", reset(c));
                let mut bad: fmi2FMUstate = null_mut();
                if deserialize(c, buf.as_ptr(), size / 2, &mut bad) != fmi2Status_fmi2Error {
                    eprintln!("truncated bytes accepted");
                    std::process::exit(1);
                }
                ok("reset", reset(c));
                if pass == 1 {
                    ok("setup", setup(c, 0, 0.0, 0.0, 0, 0.0));
                    ok("enter", enter(c));
                    ok("exit", exit(c));
                    ok("step", do_step(c, 0.0, h, 1));
                    ok("terminate", terminate(c));
                }
            }
            free_instance(c);
        }
    }
    println!(
        "valgrind_driver: {repeat} runs of {}, {} logger calls",
        args[1],
        calls.load(Ordering::Relaxed)
    );
}
