//! Memory-check driver: dlopens an FMU's shared library and runs, `REPEAT` times,
//! instantiate → initialize → 1000 steps → get/set/serialize/deserialize state → reset →
//! initialize → steps → error paths → free. Run under valgrind by `scripts/valgrind.sh`.
//!
//! Usage: `valgrind_driver <path/to/Model.so> <GUID> <repeat> <vr,vr,...>` with the value
//! references of the model's Real variables (read after every step);
//! `MEMCHECK_INTEGERS=vr=value,...` sets Integers before every initialization. Exits non-zero if any call
//! does not give the status expected (so a silently broken run cannot pass as leak-free).
//!
//! The logger is the test kit's (it formats each message in C, so the formatting path is
//! checked too); its receiver only counts the calls.

use std::ffi::CString;
use std::path::Path;

use astsmc_testkit::dist::Api;
use astsmc_testkit::{Counter, Sink};
use fmi_sys::fmi2::*;
use memcheck::{fail, ok, refused, state_fns};

mod memcheck;

fn main() {
    let (args, []) = memcheck::args("valgrind_driver <Model.so> <GUID> <repeat> <real vr,vr,...>");
    let vrs = &args.vrs;
    let api = Api::open(Path::new(&args.lib));
    let (uri, _) = memcheck::resources(&args.lib);
    let st = state_fns!(api);
    let calls = Sink::new(Counter::default());
    let cb = calls.callbacks();
    let h = 1e-3;
    let mut y = vec![0.0; vrs.len()];
    let (int_vrs, ints) = memcheck::integer_settings();
    let ints: Vec<fmi2Integer> = ints
        .iter()
        .map(|&v| fmi2Integer::try_from(v).unwrap_or_else(|_| fail("an Integer out of range")))
        .collect();
    for r in 0..args.repeat {
        let name = CString::new(format!("valgrind{r}")).unwrap();
        // SAFETY (every call below): `c` is the live instance from fmi2Instantiate; all
        // pointers are valid for the counts passed; states are freed exactly once.
        unsafe {
            let c = (api.instantiate)(
                name.as_ptr(),
                fmi2Type_fmi2CoSimulation,
                args.id.as_ptr(),
                uri.as_ptr(),
                &cb,
                0,
                1,
            );
            if c.is_null() {
                fail("fmi2Instantiate gave NULL");
            }
            // Log every call, so that the logging path is checked too.
            ok(
                "SetDebugLogging",
                (api.set_debug_logging)(c, 1, 0, std::ptr::null()),
            );
            for pass in 0..2 {
                ok(
                    "set Integers",
                    (api.set_integer)(c, int_vrs.as_ptr(), int_vrs.len(), ints.as_ptr()),
                );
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
                let (s, d, buf) = memcheck::round_trip(&st, c);
                ok("step after restore", (api.do_step)(c, t, h, 1));
                memcheck::restore_and_free(&st, c, "set state", s, d);
                // Error paths: a bad step, an unknown reference, truncated bytes (each logs).
                refused(
                    "a wrong communication point was accepted",
                    (api.do_step)(c, t + 1.0, h, 1),
                );
                memcheck::truncated_refused(&st, c, &buf);
                if pass == 1 {
                    ok(
                        "set Integers",
                        (api.set_integer)(c, int_vrs.as_ptr(), int_vrs.len(), ints.as_ptr()),
                    );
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
    memcheck::finish("valgrind_driver", &args, calls.count(), api);
}
