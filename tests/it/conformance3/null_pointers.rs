//! NULL for every pointer argument.

use super::*;

/// A call with one bad pointer.
pub(super) type Bad = Box<dyn Fn(&mut Inst3) -> fmi3Status>;

/// Out-argument number `arg`: `p`, or NULL if it is the one to pass as NULL (`null_arg`).
pub(super) fn out<T>(p: &mut T, arg: usize, null_arg: usize) -> *mut T {
    if arg == null_arg { null_mut() } else { p }
}

/// Runs `f` on an instance in `r`; it must fail with an error naming `arg`.
pub(super) fn refused(
    c: &mut Case,
    api: &Api3,
    m: &ModelEntry,
    r: Reach,
    what: &str,
    arg: &str,
    f: impl FnOnce(&mut Inst3) -> fmi3Status,
) {
    let mut i = match reach(api, m, r) {
        Ok(i) => i,
        Err(e) => return c.errs.push(e),
    };
    let s = f(&mut i);
    c.status(s, ERROR, what);
    let msg = i.last_message();
    c.expect(msg.contains(what) && msg.contains(arg), || {
        format!("{what}: message {msg:?} does not name {arg}")
    });
}

#[test]
fn null_pointers_are_refused_for_every_pointer_argument() {
    per_model("fmi3-null-pointers", load, |cases, m, api| {
        let (vr, n, _) = first_var(m, is_real, false).unwrap();
        let id = m.identifier;
        let mut checks = value_checks(vr, n);
        checks.extend(logging_and_state_checks());
        checks.extend(do_step_checks());
        for (what, arg, r, f) in &checks {
            cases.case(format!("{id}: {what} with {arg} NULL"), |c| {
                refused(c, &api, m, *r, what, arg, f)
            });
        }
        if has_clock(m) {
            for (what, arg, f) in &clocked_checks(clock_vr(m)) {
                cases.case(format!("{id}: {what} with {arg} NULL"), |c| {
                    refused(c, &api, m, Reach::EventMode, what, arg, f)
                });
            }
        }
    });
}

/// A function, the argument passed as NULL, where it is called, and the call.
type Check = (&'static str, &'static str, Reach, Bad);

// SAFETY (all the closures below): the instance is live; the pointers are NULL on purpose
// (the FMU must refuse them before use) or valid for their counts.

/// The getters and setters of values, on `vr` (`n` values).
fn value_checks(vr: u32, n: usize) -> Vec<Check> {
    vec![
        (
            "fmi3GetFloat64",
            "valueReferences",
            Reach::StepMode,
            Box::new(move |i| unsafe {
                (i.api.get_float64)(i.c, null(), 1, [0.0; 8].as_mut_ptr(), n)
            }),
        ),
        (
            "fmi3GetFloat64",
            "values",
            Reach::StepMode,
            Box::new(move |i| unsafe { (i.api.get_float64)(i.c, &vr, 1, null_mut(), n) }),
        ),
        (
            "fmi3SetFloat64",
            "valueReferences",
            Reach::StepMode,
            Box::new(move |i| unsafe { (i.api.set_float64)(i.c, null(), 1, [0.0; 8].as_ptr(), n) }),
        ),
        (
            "fmi3SetFloat64",
            "values",
            Reach::StepMode,
            Box::new(move |i| unsafe { (i.api.set_float64)(i.c, &vr, 1, null(), n) }),
        ),
        (
            "fmi3GetInt64",
            "values",
            Reach::StepMode,
            Box::new(|i| unsafe { (i.api.get_int64)(i.c, &0, 1, null_mut(), 1) }),
        ),
        (
            "fmi3SetBoolean",
            "valueReferences",
            Reach::Instantiated,
            Box::new(|i| unsafe { (i.api.set_boolean)(i.c, null(), 1, [false].as_ptr(), 1) }),
        ),
    ]
}

/// fmi3SetDebugLogging and the FMU-state functions.
fn logging_and_state_checks() -> Vec<Check> {
    vec![
        (
            "fmi3SetDebugLogging",
            "categories",
            Reach::Instantiated,
            Box::new(|i| unsafe { (i.api.set_debug_logging)(i.c, true, 1, null()) }),
        ),
        (
            "fmi3SetDebugLogging",
            "categories[0]",
            Reach::Instantiated,
            Box::new(|i| unsafe { (i.api.set_debug_logging)(i.c, true, 1, [null()].as_ptr()) }),
        ),
        (
            "fmi3GetFMUState",
            "FMUState",
            Reach::StepMode,
            Box::new(|i| unsafe { (i.api.get_fmu_state)(i.c, null_mut()) }),
        ),
        (
            "fmi3SetFMUState",
            "FMUState",
            Reach::StepMode,
            Box::new(|i| unsafe { (i.api.set_fmu_state)(i.c, null_mut()) }),
        ),
        (
            "fmi3FreeFMUState",
            "FMUState",
            Reach::StepMode,
            Box::new(|i| unsafe { (i.api.free_fmu_state)(i.c, null_mut()) }),
        ),
        (
            "fmi3SerializedFMUStateSize",
            "size",
            Reach::StepMode,
            Box::new(|i| {
                let (_, p) = i.get_state();
                unsafe { (i.api.serialized_size)(i.c, p, null_mut()) }
            }),
        ),
        (
            "fmi3SerializedFMUStateSize",
            "FMUState",
            Reach::StepMode,
            Box::new(|i| unsafe { (i.api.serialized_size)(i.c, null_mut(), &mut 0) }),
        ),
        (
            "fmi3SerializeFMUState",
            "serializedState",
            Reach::StepMode,
            Box::new(|i| {
                let (_, p) = i.get_state();
                unsafe { (i.api.serialize)(i.c, p, null_mut(), 100_000) }
            }),
        ),
        (
            "fmi3DeserializeFMUState",
            "serializedState",
            Reach::StepMode,
            Box::new(|i| unsafe { (i.api.deserialize)(i.c, null(), 10, &mut null_mut()) }),
        ),
        (
            "fmi3DeserializeFMUState",
            "FMUState",
            Reach::StepMode,
            Box::new(|i| unsafe { (i.api.deserialize)(i.c, [0u8; 4].as_ptr(), 4, null_mut()) }),
        ),
    ]
}

/// fmi3DoStep's out-arguments, each NULL in turn.
fn do_step_checks() -> Vec<Check> {
    let mut checks = Vec::new();
    for (k, arg) in [
        "eventHandlingNeeded",
        "terminateSimulation",
        "earlyReturn",
        "lastSuccessfulTime",
    ]
    .into_iter()
    .enumerate()
    {
        let f: Bad = Box::new(move |i| {
            let (mut flags, mut last) = ([false; 3], 0.0);
            let [e, t, r] = flags.each_mut();
            let (e, t, r) = (out(e, 0, k), out(t, 1, k), out(r, 2, k));
            // SAFETY: as above; the other out-arguments are valid.
            unsafe { (i.api.do_step)(i.c, H, H, true, e, t, r, out(&mut last, 3, k)) }
        });
        checks.push(("fmi3DoStep", arg, Reach::StepMode, f));
    }
    checks
}

/// The clock functions and fmi3UpdateDiscreteStates, on `clock` in Event Mode.
fn clocked_checks(clock: u32) -> Vec<(&'static str, &'static str, Bad)> {
    let mut clocked: Vec<(&str, &str, Bad)> = vec![
        (
            "fmi3SetClock",
            "values",
            Box::new(move |i| unsafe { (i.api.set_clock)(i.c, &clock, 1, null()) }),
        ),
        (
            "fmi3SetClock",
            "valueReferences",
            Box::new(|i| unsafe { (i.api.set_clock)(i.c, null(), 1, [true].as_ptr()) }),
        ),
        (
            "fmi3GetIntervalDecimal",
            "intervals",
            Box::new(move |i| unsafe {
                (i.api.get_interval_decimal)(i.c, &clock, 1, null_mut(), &mut 0)
            }),
        ),
        (
            "fmi3GetIntervalDecimal",
            "qualifiers",
            Box::new(move |i| unsafe {
                (i.api.get_interval_decimal)(i.c, &clock, 1, &mut 0.0, null_mut())
            }),
        ),
        (
            "fmi3GetShiftDecimal",
            "shifts",
            Box::new(move |i| unsafe { (i.api.get_shift_decimal)(i.c, &clock, 1, null_mut()) }),
        ),
    ];
    // fmi3UpdateDiscreteStates' first and last out-arguments, each NULL in turn.
    for (k, arg) in [(0, "discreteStatesNeedUpdate"), (5, "nextEventTime")] {
        let f: Bad = Box::new(move |i| {
            let (mut flags, mut next) = ([false; 5], 0.0);
            let [a, b, c, d, e] = flags.each_mut();
            let (a, next) = (out(a, 0, k), out(&mut next, 5, k));
            // SAFETY: as above; the other out-arguments are valid.
            unsafe { (i.api.update_discrete_states)(i.c, a, b, c, d, e, next) }
        });
        clocked.push(("fmi3UpdateDiscreteStates", arg, f));
    }
    clocked
}
