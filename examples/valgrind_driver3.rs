//! Memory-check driver for the FMI 3 face, the twin of `valgrind_driver`: dlopens an FMU's
//! shared library and runs, `REPEAT` times, instantiate → initialize → 1000 steps (reading
//! every Float64 variable after each) → get/set/serialize/deserialize state → error paths →
//! reset → initialize → steps → terminate → free. With a clock, every other repetition runs
//! under event mode with the clock activated at every step. Run under valgrind by
//! `scripts/valgrind.sh`.
//!
//! Usage: `valgrind_driver3 <Model.so> <instantiationToken> <repeat> <vr,vr,...> <nValues>
//! <clock vr | ->` with the value references of the model's Float64 variables and their number
//! of values; `MEMCHECK_INTEGERS=vr=value,...` sets Int64s (enumerations) before every
//! initialization. Exits non-zero if any call does not give the status expected.

use std::ffi::CString;
use std::path::Path;

use astsmc_testkit::dist3::Api3;
use astsmc_testkit::{Counter, Sink, logger3};
use memcheck::{fail, ok, refused, state_fns};

mod memcheck;

fn main() {
    let (args, [n_values, clock]) = memcheck::args(
        "valgrind_driver3 <Model.so> <token> <repeat> <vr,vr,...> <nValues> <clock vr | ->",
    );
    let vrs = &args.vrs;
    let n_values: usize = n_values.parse().expect("nValues");
    let clock: Option<u32> = (clock != "-").then(|| clock.parse().expect("clock vr"));
    let api = Api3::open(Path::new(&args.lib));
    let (_, path) = memcheck::resources(&args.lib);
    let st = state_fns!(api);
    let calls = Sink::new(Counter::default());
    let h = 1e-3;
    let mut y = vec![0.0; n_values];
    let (mut ev, mut term, mut early, mut last) = (false, false, false, 0.0);
    let mut flags = [false; 5];
    let mut next = 0.0;
    let (int_vrs, ints) = memcheck::integer_settings();
    for r in 0..args.repeat {
        let clocked = clock.filter(|_| r % 2 == 1);
        let name = CString::new(format!("valgrind3-{r}")).unwrap();
        // SAFETY (every call below): `c` is the live instance from
        // fmi3InstantiateCoSimulation; all pointers are valid for the counts passed; states
        // are freed exactly once.
        unsafe {
            let c = (api.instantiate_cs)(
                name.as_ptr(),
                args.id.as_ptr(),
                path.as_ptr(),
                false,
                true,
                clocked.is_some(),
                false,
                std::ptr::null(),
                0,
                calls.env(),
                logger3::<Counter>(),
                None,
            );
            if c.is_null() {
                fail("fmi3InstantiateCoSimulation gave NULL");
            }
            ok(
                "SetDebugLogging",
                (api.set_debug_logging)(c, true, 0, std::ptr::null()),
            );
            let [f0, f1, f2, f3, f4] = &mut flags;
            for pass in 0..2 {
                ok(
                    "set Int64s",
                    (api.set_int64)(
                        c,
                        int_vrs.as_ptr(),
                        int_vrs.len(),
                        ints.as_ptr(),
                        ints.len(),
                    ),
                );
                ok("enter", (api.enter_init)(c, false, 0.0, 0.0, false, 0.0));
                ok("exit", (api.exit_init)(c));
                let mut t = 0.0;
                let n = if pass == 0 { 1000 } else { 100 };
                for _ in 0..n {
                    if let Some(k) = clocked {
                        ok("tick", (api.set_clock)(c, &k, 1, &true));
                        ok(
                            "get",
                            (api.get_float64)(c, vrs.as_ptr(), vrs.len(), y.as_mut_ptr(), n_values),
                        );
                        ok(
                            "update",
                            (api.update_discrete_states)(c, f0, f1, f2, f3, f4, &mut next),
                        );
                        ok("step mode", (api.enter_step_mode)(c));
                    }
                    ok(
                        "step",
                        (api.do_step)(c, t, h, true, &mut ev, &mut term, &mut early, &mut last),
                    );
                    t += h;
                    match clocked {
                        Some(_) => ok("event mode", (api.enter_event_mode)(c)),
                        None => ok(
                            "get",
                            (api.get_float64)(c, vrs.as_ptr(), vrs.len(), y.as_mut_ptr(), n_values),
                        ),
                    }
                }
                let (s, d, buf) = memcheck::round_trip(&st, c);
                // Error paths: a wrong communication point, truncated bytes (each logs).
                refused(
                    "a wrong communication point was accepted",
                    (api.do_step)(
                        c,
                        t + 1.0,
                        h,
                        true,
                        &mut ev,
                        &mut term,
                        &mut early,
                        &mut last,
                    ),
                );
                // Restoring a state continues after the error.
                memcheck::restore_and_free(&st, c, "set state after the error", s, d);
                memcheck::truncated_refused(&st, c, &buf);
                if pass == 1 {
                    ok(
                        "set Int64s",
                        (api.set_int64)(
                            c,
                            int_vrs.as_ptr(),
                            int_vrs.len(),
                            ints.as_ptr(),
                            ints.len(),
                        ),
                    );
                    ok("enter", (api.enter_init)(c, false, 0.0, 0.0, false, 0.0));
                    ok("exit", (api.exit_init)(c));
                    ok("terminate", (api.terminate)(c));
                }
            }
            (api.free_instance)(c);
        }
    }
    memcheck::finish("valgrind_driver3", &args, calls.count(), api);
}
