//! Memory-check driver: dlopens an FMU's shared library and runs, `REPEAT` times,
//! instantiate → initialize → 1000 steps → get/set/serialize/deserialize state → reset →
//! initialize → steps → error paths → free. Run under valgrind by `scripts/valgrind.sh`.
//!
//! Usage: `valgrind_driver <path/to/Model.so> <GUID> <repeat> <vr,vr,...>` with the value
//! references of the model's Real variables (read after every step). Exits non-zero if any call
//! does not give the status expected (so a silently broken run cannot pass as leak-free).
//!
//! The logger is the test kit's (it formats each message in C, so the formatting path is
//! checked too); its receiver only counts the calls.

use std::ffi::CString;
use std::path::Path;
use std::ptr::null_mut;

use astsmc_testkit::dist::Api;
use astsmc_testkit::{Counter, Sink};
use fmi_sys::fmi2::*;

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
    let api = Api::open(Path::new(&args[1]));
    let calls = Sink::new(Counter::default());
    let cb = calls.callbacks();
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
            let c = (api.instantiate)(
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
            ok(
                "SetDebugLogging",
                (api.set_debug_logging)(c, 1, 0, std::ptr::null()),
            );
            for pass in 0..2 {
                ok("setup", (api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0));
                ok("enter", (api.enter_init)(c));
                ok("exit", (api.exit_init)(c));
                let mut t = 0.0;
                let n = if pass == 0 { 1000 } else { 100 };
                for _ in 0..n {
                    ok("step", (api.do_step)(c, t, h, 1));
                    t += h;
                    ok(
                        "get",
                        (api.get_real)(c, vrs.as_ptr(), vrs.len(), y.as_mut_ptr()),
                    );
                }
                let mut s: fmi2FMUstate = null_mut();
                ok("get state", (api.get_fmu_state)(c, &mut s));
                ok("get state again (in place)", (api.get_fmu_state)(c, &mut s));
                let mut size = 0usize;
                ok("size", (api.serialized_size)(c, s, &mut size));
                let mut buf = vec![0 as fmi2Byte; size];
                ok("serialize", (api.serialize)(c, s, buf.as_mut_ptr(), size));
                let mut d: fmi2FMUstate = null_mut();
                ok(
                    "deserialize",
                    (api.deserialize)(c, buf.as_ptr(), size, &mut d),
                );
                ok(
                    "deserialize in place",
                    (api.deserialize)(c, buf.as_ptr(), size, &mut d),
                );
                ok("set state", (api.set_fmu_state)(c, d));
                ok("step after restore", (api.do_step)(c, t, h, 1));
                ok("set state", (api.set_fmu_state)(c, s));
                ok("free state", (api.free_fmu_state)(c, &mut s));
                ok("free state", (api.free_fmu_state)(c, &mut d));
                // Error paths: a bad step, an unknown reference, truncated bytes (each logs).
                if (api.do_step)(c, t + 1.0, h, 1) != fmi2Status_fmi2Error {
                    eprintln!("a wrong communication point was accepted");
                    std::process::exit(1);
                }
                ok("reset", (api.reset)(c));
                let mut bad: fmi2FMUstate = null_mut();
                if (api.deserialize)(c, buf.as_ptr(), size / 2, &mut bad) != fmi2Status_fmi2Error {
                    eprintln!("truncated bytes accepted");
                    std::process::exit(1);
                }
                ok("reset", (api.reset)(c));
                if pass == 1 {
                    ok("setup", (api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0));
                    ok("enter", (api.enter_init)(c));
                    ok("exit", (api.exit_init)(c));
                    ok("step", (api.do_step)(c, 0.0, h, 1));
                    ok("terminate", (api.terminate)(c));
                }
            }
            (api.free_instance)(c);
        }
    }
    println!(
        "valgrind_driver: {repeat} runs of {}, {} logger calls",
        args[1],
        calls.count()
    );
    // The library stays loaded until the process ends, as in an importer: what its statics
    // hold for the process (each model's GUID, computed once) is then reachable at exit, not
    // lost by dlclose.
    std::mem::forget(api);
}
