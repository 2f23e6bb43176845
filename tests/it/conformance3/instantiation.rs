//! The arguments of fmi3InstantiateCoSimulation, and logging.

use super::*;

pub(super) fn instantiate_raw(
    api: &Api3,
    name: *const std::ffi::c_char,
    token: *const std::ffi::c_char,
    event_mode: bool,
    n_required: usize,
    sink: &Sink<Recorder>,
) -> fmi3Instance {
    let vr = [0u32];
    // SAFETY: the strings are null or valid; `vr` has one element for n_required <= 1.
    unsafe {
        (api.instantiate_cs)(
            name,
            token,
            c"/nonexistent/resources/".as_ptr(),
            false,
            false,
            event_mode,
            false,
            vr.as_ptr(),
            n_required,
            sink.env(),
            logger3::<Recorder>(),
            None,
        )
    }
}

#[test]
fn instantiation_arguments_are_checked() {
    per_model("fmi3-instantiation", load, |cases, m, api| {
        let token = CString::new(m.guid()).unwrap();
        bad_arguments(cases, &api, m, &token);
        event_mode(cases, &api, m, &token);
        other_interfaces(cases, &api, m, &token);
        without_logger(cases, &api, m, &token);
    });
}

/// A bad argument: what, instanceName, instantiationToken, eventModeUsed,
/// nRequiredIntermediateVariables, and the words of the error.
type BadArgs = (
    &'static str,
    *const std::ffi::c_char,
    *const std::ffi::c_char,
    bool,
    usize,
    &'static str,
);

/// Each argument bad in turn (`token`: the model's good one).
fn bad_argument_table(token: &CStr) -> Vec<BadArgs> {
    vec![
        (
            "a NULL instanceName",
            null(),
            token.as_ptr(),
            false,
            0,
            "instanceName is NULL",
        ),
        (
            "a blank instanceName",
            c"  ".as_ptr(),
            token.as_ptr(),
            false,
            0,
            "white space",
        ),
        (
            "a NULL instantiationToken",
            c"x".as_ptr(),
            null(),
            false,
            0,
            "instantiationToken is NULL",
        ),
        (
            "an unknown token",
            c"x".as_ptr(),
            c"{not-ours}".as_ptr(),
            false,
            0,
            "matches no built-in model",
        ),
        (
            "required intermediate variables",
            c"x".as_ptr(),
            token.as_ptr(),
            false,
            1,
            "intermediateUpdate",
        ),
    ]
}

/// Every bad argument of [`bad_argument_table`] gives NULL and the reason.
fn bad_arguments(cases: &mut Cases, api: &Api3, m: &ModelEntry, token: &CStr) {
    let id = m.identifier;
    for (what, name, tok, ev, n, needle) in bad_argument_table(token) {
        cases.case(format!("{id}: {what}"), |c| {
            let sink = Sink::new(Recorder::default());
            let p = instantiate_raw(api, name, tok, ev, n, &sink);
            c.expect(p.is_null(), || "not NULL".into());
            let r = sink.records();
            c.expect(
                r.last().is_some_and(|r| {
                    r.status == ERROR
                        && r.message.as_deref().is_some_and(|t| {
                            t.contains(needle) && t.contains("fmi3InstantiateCoSimulation")
                        })
                }),
                || format!("{r:?}"),
            );
        });
    }
}

/// eventModeUsed: accepted by the model with a clock, refused with the reason by the others.
fn event_mode(cases: &mut Cases, api: &Api3, m: &ModelEntry, token: &CStr) {
    let id = m.identifier;
    cases.case(
        format!(
            "{id}: eventModeUsed is {} ",
            if has_clock(m) { "accepted" } else { "refused" }
        ),
        |c| {
            let sink = Sink::new(Recorder::default());
            let p = instantiate_raw(api, c"x".as_ptr(), token.as_ptr(), true, 0, &sink);
            c.expect(p.is_null() != has_clock(m), || {
                format!("{:?}", sink.records())
            });
            if !p.is_null() {
                // SAFETY: a live instance, freed once.
                unsafe { (api.free_instance)(p) };
            } else {
                c.expect(
                    sink.records().last().is_some_and(|r| {
                        r.message
                            .as_deref()
                            .is_some_and(|t| t.contains("hasEventMode = false"))
                    }),
                    || format!("{:?}", sink.records()),
                );
            }
        },
    );
}

/// Scheduled Execution is refused with the reason, and so is Model Exchange of a model
/// without continuous states.
fn other_interfaces(cases: &mut Cases, api: &Api3, m: &ModelEntry, token: &CStr) {
    let id = m.identifier;
    cases.case(
        format!("{id}: Model Exchange and Scheduled Execution give NULL with the reason"),
        |c| {
            let sink = Sink::new(Recorder::default());
            // SAFETY: valid strings; the FMU must refuse the interface types it lacks.
            let me = unsafe {
                (api.instantiate_me)(
                    c"x".as_ptr(),
                    token.as_ptr(),
                    null(),
                    false,
                    false,
                    sink.env(),
                    logger3::<Recorder>(),
                )
            };
            // SAFETY: as above.
            let se = unsafe {
                (api.instantiate_se)(
                    c"x".as_ptr(),
                    token.as_ptr(),
                    null(),
                    false,
                    false,
                    sink.env(),
                    logger3::<Recorder>(),
                    None,
                    None,
                    None,
                )
            };
            // A plant (continuous states) is a Model Exchange FMU too.
            let continuous = m.variables().iter().any(|d| d.derivative.is_some());
            c.expect(me.is_null() != continuous && se.is_null(), || {
                format!("ME {me:?}, SE {se:?}")
            });
            if !me.is_null() {
                // SAFETY: a live instance just made, freed once.
                unsafe { (api.free_instance)(me) };
            }
            let r = sink.records();
            let says = |r: &astsmc_testkit::logger::Record, w: &str| {
                r.message.as_deref().is_some_and(|t| t.contains(w))
            };
            let me_refused = |r: &astsmc_testkit::logger::Record| {
                says(r, "fmi3InstantiateModelExchange")
                    && says(r, "no continuous states and supports Co-Simulation only")
            };
            let se_refused = |r: &astsmc_testkit::logger::Record| {
                says(r, "fmi3InstantiateScheduledExecution")
                    && says(r, "do not support Scheduled Execution")
            };
            c.expect(
                match continuous {
                    true => r.len() == 1 && se_refused(&r[0]),
                    false => r.len() == 2 && me_refused(&r[0]) && se_refused(&r[1]),
                },
                || format!("{r:?}"),
            );
        },
    );
}

/// Without a logger: never called, and the instance works.
fn without_logger(cases: &mut Cases, api: &Api3, m: &ModelEntry, token: &CStr) {
    let id = m.identifier;
    cases.case(format!("{id}: a NULL logMessage is never called"), |c| {
        // SAFETY: valid strings, no logger: errors must then not be logged at all.
        let no_logger = |token: &CStr| unsafe {
            (api.instantiate_cs)(
                c"x".as_ptr(),
                token.as_ptr(),
                null(),
                false,
                true,
                false,
                false,
                null(),
                0,
                null_mut(),
                None,
                None,
            )
        };
        let p = no_logger(c"{not-ours}");
        c.expect(p.is_null(), || "not NULL".into());
        // A good token: the instance works without a logger.
        let p = no_logger(token);
        c.expect(!p.is_null(), || "NULL".into());
        // SAFETY: a live instance; an error path that would log.
        unsafe {
            c.status(
                (api.do_step)(
                    p, 0.0, H, true, &mut false, &mut false, &mut false, &mut 0.0,
                ),
                ERROR,
                "step when instantiated",
            );
            (api.free_instance)(p);
        }
    });
}

#[test]
fn logging_follows_logging_on_and_the_categories() {
    per_model("fmi3-logging", load, |cases, m, api| {
        let id = m.identifier;
        // An instance with logging on that asks for one category, and how that must end.
        let logging_on = |c: &mut Case, name, (category, want): (&CStr, _)| {
            let mut i = Inst3::new(&api, m.guid(), name, false, true).unwrap();
            let what = format!("set {category:?}");
            c.status(i.set_debug_logging(true, &[category]), want, &what);
            i
        };
        cases.case(
            format!("{id}: with logging off only errors are logged"),
            |c| {
                let mut i = Inst3::new(&api, m.guid(), "quiet", false, false).unwrap();
                i.enter_init(0.0, None);
                i.exit_init();
                i.step(0.0, H);
                let r = i.records();
                c.expect(r.iter().all(|r| r.status == 1 || r.status == ERROR), || {
                    format!("{r:?}")
                });
            },
        );
        cases.case(
            format!("{id}: logCalls logs every call with its arguments"),
            |c| {
                let mut i = logging_on(c, "chatty", (c"logCalls", OK));
                i.enter_init(0.0, None);
                i.exit_init();
                i.step(0.0, H);
                let r = i.records();
                c.expect(
                    r.iter().any(|r| {
                        r.category.as_deref() == Some("logCalls")
                            && r.message.as_deref().is_some_and(|t| {
                                t.starts_with("fmi3DoStep(currentCommunicationPoint=0")
                            })
                    }),
                    || format!("{r:?}"),
                );
            },
        );
        cases.case(
            format!("{id}: an unknown category is refused with the declared ones"),
            |c| {
                let i = logging_on(c, "x", (c"logNonsense", ERROR));
                c.expect(i.last_message().contains("logStatusError"), || {
                    i.last_message()
                });
            },
        );
    });
}
