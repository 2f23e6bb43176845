//! Memory-check driver: dlopens an FMU's shared library and runs, `REPEAT` times,
//! instantiate → initialize → 1000 steps → get/set/serialize/deserialize state → reset →
//! initialize → steps → error paths → free. Run under valgrind by `scripts/valgrind.sh`.
//!
//! Usage: `valgrind_driver <path/to/Model.so> <GUID> <repeat> <vr,vr,...>` with the value
//! references of the model's Real variables (read after every step);
//! `MEMCHECK_INTEGERS=vr=value,...` sets Integers before every initialization;
//! `MEMCHECK_ME=nx;unknown vrs;known vrs` (a plant's states and its derivatives, comma-separated
//! value references) runs the Model Exchange face too (see [`model_exchange`]). Exits non-zero if any call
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
    if let Some(me) = memcheck::model_exchange() {
        // SAFETY: the same library; `model_exchange` makes and frees its own instances.
        unsafe { model_exchange(&api, &st, &args, &cb, &me, &uri, &int_vrs, &ints) };
    }
    memcheck::finish("valgrind_driver", &args, calls.count(), api);
}

/// The Model Exchange face, `REPEAT` times: instantiate → initialize → event iteration →
/// 1000 explicit Euler steps of the importer (set time, get states, derivatives, directional
/// derivatives, set states, completed integrator step, read the Reals) → a state round trip →
/// error paths (a wrong `nx`, a NaN state) → reset → initialize → terminate → free.
///
/// # Safety
/// `api` is a loaded plant library; `me` names its states and derivatives.
#[allow(clippy::too_many_arguments)]
unsafe fn model_exchange(
    api: &Api,
    st: &memcheck::StateFns<fmi2Byte>,
    args: &memcheck::Args,
    cb: &fmi2CallbackFunctions,
    me: &memcheck::Exchange,
    uri: &CString,
    int_vrs: &[u32],
    ints: &[fmi2Integer],
) {
    let (nx, vrs, h) = (me.nx, &args.vrs, 1e-4);
    let (mut x, mut dx, mut jv) = (vec![0.0; nx], vec![0.0; nx], vec![0.0; nx]);
    let seed: Vec<f64> = (0..me.n_seed).map(|k| 1.0 / (k + 1) as f64).collect();
    let mut y = vec![0.0; vrs.len()];
    let mut info = fmi2EventInfo {
        newDiscreteStatesNeeded: 0,
        terminateSimulation: 0,
        nominalsOfContinuousStatesChanged: 0,
        valuesOfContinuousStatesChanged: 0,
        nextEventTimeDefined: 0,
        nextEventTime: 0.0,
    };
    let (mut event, mut stop) = (0, 0);
    for r in 0..args.repeat {
        let name = CString::new(format!("valgrind-me{r}")).unwrap();
        // SAFETY (every call below): `c` is the live instance from fmi2Instantiate; every
        // pointer is valid for the count passed; states are freed exactly once.
        unsafe {
            let c = (api.instantiate)(
                name.as_ptr(),
                fmi2Type_fmi2ModelExchange,
                args.id.as_ptr(),
                uri.as_ptr(),
                cb,
                0,
                1,
            );
            if c.is_null() {
                fail("fmi2Instantiate (Model Exchange) gave NULL");
            }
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
                info.newDiscreteStatesNeeded = 1;
                while info.newDiscreteStatesNeeded != 0 {
                    ok(
                        "new discrete states",
                        (api.new_discrete_states)(c, &mut info),
                    );
                }
                ok("continuous-time mode", (api.enter_continuous_time_mode)(c));
                let mut t = 0.0;
                let n = if pass == 0 { 1000 } else { 100 };
                for _ in 0..n {
                    ok("set time", (api.set_time)(c, t));
                    ok("states", (api.get_continuous_states)(c, x.as_mut_ptr(), nx));
                    ok("derivatives", (api.get_derivatives)(c, dx.as_mut_ptr(), nx));
                    ok(
                        "directional derivative",
                        (api.get_directional_derivative)(
                            c,
                            me.unknowns.as_ptr(),
                            me.unknowns.len(),
                            me.knowns.as_ptr(),
                            me.knowns.len(),
                            seed.as_ptr(),
                            jv.as_mut_ptr(),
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
                        (api.completed_integrator_step)(c, 1, &mut event, &mut stop),
                    );
                    ok(
                        "get",
                        (api.get_real)(c, vrs.as_ptr(), vrs.len(), y.as_mut_ptr()),
                    );
                }
                memcheck::exchange_error_paths(
                    st,
                    c,
                    nx,
                    |n| (api.get_derivatives)(c, dx.as_mut_ptr(), n),
                    |x| (api.set_continuous_states)(c, x.as_ptr(), x.len()),
                );
                if pass == 1 {
                    ok("setup", (api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0));
                    ok("enter", (api.enter_init)(c));
                    ok("exit", (api.exit_init)(c));
                    ok("terminate", (api.terminate)(c));
                }
            }
            (api.free_instance)(c);
        }
    }
    println!(
        "valgrind_driver: {} Model Exchange runs ({nx} states)",
        args.repeat
    );
}
