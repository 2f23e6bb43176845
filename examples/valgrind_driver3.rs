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
//! initialization; `MEMCHECK_ME=nx;unknown vrs;known vrs;nSeed` (a plant's state derivatives,
//! its states and Float64 inputs, and the number of values those have) runs the Model Exchange
//! face too (see [`model_exchange`]). Exits non-zero if any call does not give the status
//! expected.

use std::ffi::CString;
use std::path::Path;

use astsmc_testkit::dist3::Api3;
use astsmc_testkit::{Counter, Sink, logger3};
use fmi_sys::fmi3::{fmi3Float64, fmi3Instance};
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
                initialize(&api, c, &int_vrs, &ints);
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
                    initialize(&api, c, &int_vrs, &ints);
                    ok("terminate", (api.terminate)(c));
                }
            }
            (api.free_instance)(c);
        }
    }
    if let Some(me) = memcheck::model_exchange() {
        // SAFETY: the same library; `model_exchange` makes and frees its own instances.
        unsafe { model_exchange(&api, &st, &args, &calls, &me, &path, n_values) };
    }
    memcheck::finish("valgrind_driver3", &args, calls.count(), api);
}

/// Sets the Int64s `vrs` to `values` and initializes instance `c` at t = 0.
///
/// # Safety
/// `c` is a live instance of `api` in the Instantiated state.
unsafe fn initialize(api: &Api3, c: fmi3Instance, vrs: &[u32], values: &[i64]) {
    // SAFETY: as the caller promises; the slices are valid for their lengths.
    unsafe {
        ok(
            "set Int64s",
            (api.set_int64)(c, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len()),
        );
        ok("enter", (api.enter_init)(c, false, 0.0, 0.0, false, 0.0));
        ok("exit", (api.exit_init)(c));
    }
}

/// The Model Exchange face, `REPEAT` times, as the FMI 2 driver runs it: instantiate →
/// initialize → event iteration → 1000 explicit Euler steps of the importer (set time, get
/// states, derivatives, a directional and an adjoint derivative, set states, completed
/// integrator step, read the Float64s) → a state round trip → error paths (a wrong number of
/// states, a NaN state) → reset → initialize → terminate → free.
///
/// # Safety
/// `api` is a loaded plant library; `me` names its state derivatives, states and inputs.
unsafe fn model_exchange(
    api: &Api3,
    st: &memcheck::StateFns<u8>,
    args: &memcheck::Args,
    calls: &Sink<Counter>,
    me: &memcheck::Exchange,
    path: &CString,
    n_values: usize,
) {
    let (nx, vrs, h) = (me.nx, &args.vrs, 1e-4);
    let (mut x, mut dx) = (vec![0.0; nx], vec![0.0; nx]);
    let seed: Vec<fmi3Float64> = (0..me.n_seed).map(|k| 1.0 / (k + 1) as f64).collect();
    let seed_x: Vec<fmi3Float64> = (0..nx).map(|k| 1.0 / (k + 1) as f64).collect();
    let (mut jv, mut vj) = (vec![0.0; nx], vec![0.0; me.n_seed]);
    let mut y = vec![0.0; n_values];
    let mut flags = [false; 5];
    let mut next = 0.0;
    let (mut event, mut stop) = (false, false);
    let (int_vrs, ints) = memcheck::integer_settings();
    for r in 0..args.repeat {
        let name = CString::new(format!("valgrind3-me{r}")).unwrap();
        // SAFETY (every call below): `c` is the live instance from
        // fmi3InstantiateModelExchange; every pointer is valid for the count passed; states
        // are freed exactly once.
        unsafe {
            let c = (api.instantiate_me)(
                name.as_ptr(),
                args.id.as_ptr(),
                path.as_ptr(),
                false,
                true,
                calls.env(),
                logger3::<Counter>(),
            );
            if c.is_null() {
                fail("fmi3InstantiateModelExchange gave NULL");
            }
            ok(
                "SetDebugLogging",
                (api.set_debug_logging)(c, true, 0, std::ptr::null()),
            );
            for pass in 0..2 {
                initialize(api, c, &int_vrs, &ints);
                flags[0] = true;
                while flags[0] {
                    let [f0, f1, f2, f3, f4] = &mut flags;
                    ok(
                        "update discrete states",
                        (api.update_discrete_states)(c, f0, f1, f2, f3, f4, &mut next),
                    );
                }
                ok("continuous-time mode", (api.enter_continuous_time_mode)(c));
                let mut t = 0.0;
                let n = if pass == 0 { 1000 } else { 100 };
                for _ in 0..n {
                    ok("set time", (api.set_time)(c, t));
                    ok("states", (api.get_continuous_states)(c, x.as_mut_ptr(), nx));
                    ok(
                        "derivatives",
                        (api.get_continuous_state_derivatives)(c, dx.as_mut_ptr(), nx),
                    );
                    let (u, k) = (&me.unknowns, &me.knowns);
                    ok(
                        "directional derivative",
                        (api.get_directional_derivative)(
                            c,
                            u.as_ptr(),
                            u.len(),
                            k.as_ptr(),
                            k.len(),
                            seed.as_ptr(),
                            seed.len(),
                            jv.as_mut_ptr(),
                            nx,
                        ),
                    );
                    ok(
                        "adjoint derivative",
                        (api.get_adjoint_derivative)(
                            c,
                            u.as_ptr(),
                            u.len(),
                            k.as_ptr(),
                            k.len(),
                            seed_x.as_ptr(),
                            nx,
                            vj.as_mut_ptr(),
                            vj.len(),
                        ),
                    );
                    for (xi, di) in x.iter_mut().zip(&dx) {
                        *xi += h * di;
                    }
                    t += h;
                    ok("set time", (api.set_time)(c, t));
                    ok("set states", (api.set_continuous_states)(c, x.as_ptr(), nx));
                    ok(
                        "completed step",
                        (api.completed_integrator_step)(c, true, &mut event, &mut stop),
                    );
                    ok(
                        "get",
                        (api.get_float64)(c, vrs.as_ptr(), vrs.len(), y.as_mut_ptr(), n_values),
                    );
                }
                memcheck::exchange_error_paths(
                    st,
                    c,
                    nx,
                    |n| (api.get_continuous_state_derivatives)(c, dx.as_mut_ptr(), n),
                    |x| (api.set_continuous_states)(c, x.as_ptr(), x.len()),
                );
                if pass == 1 {
                    initialize(api, c, &int_vrs, &ints);
                    ok("terminate", (api.terminate)(c));
                }
            }
            (api.free_instance)(c);
        }
    }
    println!(
        "valgrind_driver3: {} Model Exchange runs ({nx} states)",
        args.repeat
    );
}
