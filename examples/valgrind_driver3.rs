//! Memory-check driver for the FMI 3 face, the twin of `valgrind_driver`: dlopens an FMU's
//! shared library and runs, `REPEAT` times, instantiate → initialize → 1000 steps (reading
//! every Float64 variable after each) → get/set/serialize/deserialize state → error paths →
//! reset → initialize → steps → terminate → free. With a clock, every other repetition runs
//! under event mode with the clock activated at every step. Run under valgrind by
//! `scripts/valgrind.sh`.
//!
//! Usage: `valgrind_driver3 <Model.so> <instantiationToken> <repeat> <vr,vr,...> <nValues>
//! <clock vr | ->` with the value references of the model's Float64 variables and their number
//! of values. Exits non-zero if any call does not give the status expected.

use std::ffi::CString;
use std::path::Path;
use std::ptr::null_mut;

use astsmc_testkit::dist3::Api3;
use astsmc_testkit::{Counter, Sink, logger3};
use fmi_sys::fmi3::*;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 7 {
        eprintln!(
            "usage: valgrind_driver3 <Model.so> <token> <repeat> <vr,vr,...> <nValues> <clock vr | ->"
        );
        std::process::exit(2);
    }
    let repeat: usize = args[3].parse().expect("repeat");
    let vrs: Vec<u32> = args[4]
        .split(',')
        .map(|v| v.parse().expect("value reference"))
        .collect();
    let n_values: usize = args[5].parse().expect("nValues");
    let clock: Option<u32> = (args[6] != "-").then(|| args[6].parse().expect("clock vr"));
    let api = Api3::open(Path::new(&args[1]));
    let calls = Sink::new(Counter::default());
    let token = CString::new(args[2].clone()).unwrap();
    let ok = |what: &str, s: fmi3Status| {
        if s > fmi3Status_fmi3Warning {
            eprintln!("{what} gave status {s}");
            std::process::exit(1);
        }
    };
    let h = 1e-3;
    let mut y = vec![0.0; n_values];
    let (mut ev, mut term, mut early, mut last) = (false, false, false, 0.0);
    let mut flags = [false; 5];
    let mut next = 0.0;
    for r in 0..repeat {
        let clocked = clock.filter(|_| r % 2 == 1);
        let name = CString::new(format!("valgrind3-{r}")).unwrap();
        // SAFETY (every call below): `c` is the live instance from
        // fmi3InstantiateCoSimulation; all pointers are valid for the counts passed; states
        // are freed exactly once.
        unsafe {
            let c = (api.instantiate_cs)(
                name.as_ptr(),
                token.as_ptr(),
                c"/tmp/".as_ptr(),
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
                eprintln!("fmi3InstantiateCoSimulation gave NULL");
                std::process::exit(1);
            }
            ok(
                "SetDebugLogging",
                (api.set_debug_logging)(c, true, 0, std::ptr::null()),
            );
            let [f0, f1, f2, f3, f4] = &mut flags;
            for pass in 0..2 {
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
                let mut s: fmi3FMUState = null_mut();
                ok("get state", (api.get_fmu_state)(c, &mut s));
                ok("get state again (in place)", (api.get_fmu_state)(c, &mut s));
                let mut size = 0usize;
                ok("size", (api.serialized_size)(c, s, &mut size));
                let mut buf = vec![0u8; size];
                ok("serialize", (api.serialize)(c, s, buf.as_mut_ptr(), size));
                let mut d: fmi3FMUState = null_mut();
                ok(
                    "deserialize",
                    (api.deserialize)(c, buf.as_ptr(), size, &mut d),
                );
                ok(
                    "deserialize in place",
                    (api.deserialize)(c, buf.as_ptr(), size, &mut d),
                );
                ok("set state", (api.set_fmu_state)(c, d));
                // Error paths: a wrong communication point, truncated bytes (each logs).
                if (api.do_step)(
                    c,
                    t + 1.0,
                    h,
                    true,
                    &mut ev,
                    &mut term,
                    &mut early,
                    &mut last,
                ) != fmi3Status_fmi3Error
                {
                    eprintln!("a wrong communication point was accepted");
                    std::process::exit(1);
                }
                // Restoring a state continues after the error.
                ok("set state after the error", (api.set_fmu_state)(c, s));
                ok("free state", (api.free_fmu_state)(c, &mut s));
                ok("free state", (api.free_fmu_state)(c, &mut d));
                ok("reset", (api.reset)(c));
                let mut bad: fmi3FMUState = null_mut();
                if (api.deserialize)(c, buf.as_ptr(), size / 2, &mut bad) != fmi3Status_fmi3Error {
                    eprintln!("truncated bytes accepted");
                    std::process::exit(1);
                }
                ok("reset", (api.reset)(c));
                if pass == 1 {
                    ok("enter", (api.enter_init)(c, false, 0.0, 0.0, false, 0.0));
                    ok("exit", (api.exit_init)(c));
                    ok("terminate", (api.terminate)(c));
                }
            }
            (api.free_instance)(c);
        }
    }
    println!(
        "valgrind_driver3: {repeat} runs of {}, {} logger calls",
        args[1],
        calls.count()
    );
    // The library stays loaded until the process ends, as in an importer: what its statics
    // hold for the process (each model's GUID, computed once) is then reachable at exit, not
    // lost by dlclose.
    std::mem::forget(api);
}
