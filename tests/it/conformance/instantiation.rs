//! The arguments of fmi2Instantiate, one binary for every model, many live instances.

use super::*;

#[test]
fn instantiation_arguments_are_checked() {
    per_model("instantiate", load, |cases, m, api| {
        arguments(cases, &api, m);
        instances(cases, &api, m);
    });
}

/// The arguments of fmi2Instantiate: instanceName, fmuType, fmuGUID, fmuResourceLocation,
/// whether `functions` is given, and whether it holds a logger.
type Args = (fmi2String, fmi2Type, fmi2String, fmi2String, bool, bool);

/// Calls fmi2Instantiate with the given arguments; whether it made an instance (freed at
/// once), and the log.
fn instantiate_with(
    api: &Api,
    (name, ty, guid, res, with_cb, with_logger): Args,
) -> (bool, Vec<Rec>) {
    let sink = new_sink();
    let mut cb = callbacks(&sink);
    if !with_logger {
        cb.logger = None;
    }
    let p: *const fmi2CallbackFunctions = if with_cb { &*cb } else { null() };
    // SAFETY: every pointer is null or a valid C string / struct for the call.
    let c = unsafe { (api.instantiate)(name, ty, guid, res, p, 1, 1) };
    let recs = sink.recs.lock().unwrap().clone();
    if !c.is_null() {
        // SAFETY: a live instance, freed once.
        unsafe { (api.free_instance)(c) };
    }
    (!c.is_null(), recs)
}

/// Whether an error was logged whose text contains `w`.
fn errs_with(recs: &[Rec], w: &str) -> bool {
    recs.iter()
        .any(|r| r.status == ERROR && r.message.as_deref().is_some_and(|t| t.contains(w)))
}

/// Each argument valid or not (for the model's GUID `g`; `continuous`: the model has
/// continuous states, so Model Exchange too): whether an instance is made, and the word its
/// error names.
fn argument_table(
    g: fmi2String,
    continuous: bool,
) -> [(&'static str, Args, bool, &'static str); 11] {
    let cs = fmi2Type_fmi2CoSimulation;
    let res = c"file:///tmp".as_ptr();
    let name = c"i".as_ptr();
    [
        ("valid", (name, cs, g, res, true, true), true, ""),
        (
            "resource location NULL (not used)",
            (name, cs, g, null(), true, true),
            true,
            "",
        ),
        (
            "instanceName NULL",
            (null(), cs, g, res, true, true),
            false,
            "instanceName",
        ),
        (
            "instanceName empty",
            (c"".as_ptr(), cs, g, res, true, true),
            false,
            "instanceName",
        ),
        (
            "GUID NULL",
            (name, cs, null(), res, true, true),
            false,
            "fmuGUID",
        ),
        (
            "GUID unknown",
            (
                name,
                cs,
                c"{00000000-0000-0000-0000-000000000000}".as_ptr(),
                res,
                true,
                true,
            ),
            false,
            "matches no built-in model",
        ),
        (
            "GUID empty",
            (name, cs, c"".as_ptr(), res, true, true),
            false,
            "matches no built-in model",
        ),
        (
            "fmuType ModelExchange",
            (name, fmi2Type_fmi2ModelExchange, g, res, true, true),
            continuous,
            if continuous { "" } else { "Co-Simulation only" },
        ),
        (
            "fmuType 7",
            (name, 7, g, res, true, true),
            false,
            "Co-Simulation",
        ),
        ("functions NULL", (name, cs, g, res, false, true), false, ""),
        ("logger NULL", (name, cs, g, res, true, false), false, ""),
    ]
}

/// fmi2Instantiate with every argument of [`argument_table`], and a non-UTF-8 name.
fn arguments(cases: &mut Cases, api: &Api, m: &ModelEntry) {
    let id = m.identifier;
    let guid = CString::new(m.guid()).unwrap();
    let g = guid.as_ptr();
    for (what, args, made, word) in argument_table(g, super::matrix::has_continuous_states(m)) {
        cases.case(format!("{id}: fmi2Instantiate {what}"), |c| {
            let (ok, recs) = instantiate_with(api, args);
            c.expect(ok == made, || format!("instance made: {ok}"));
            if !word.is_empty() {
                c.expect(errs_with(&recs, word), || {
                    format!("no error naming {word:?}: {recs:?}")
                });
            }
            c.expect(recs.iter().all(|r| r.fmt.as_deref() == Some("%s")), || {
                "format not %s".into()
            });
        });
    }
    let (cs, res) = (fmi2Type_fmi2CoSimulation, c"file:///tmp".as_ptr());
    cases.case(format!("{id}: non-UTF-8 instance name"), |c| {
        let (ok, recs) = instantiate_with(api, (c"bad\xff\xfe".as_ptr(), cs, g, res, true, true));
        c.expect(ok || errs_with(&recs, "instanceName"), || {
            "refused silently".into()
        });
    });
}

/// One binary serves every model, and many instances live at once.
fn instances(cases: &mut Cases, api: &Api, m: &ModelEntry) {
    let id = m.identifier;
    // One binary serves every model: each model instantiates from each model's copy.
    for other in models() {
        cases.case(
            format!("{id}'s binary instantiates {}", other.identifier),
            |c| {
                let mut i = at(api, other, Reach::StepComplete);
                c.result(i.recovers());
            },
        );
    }
    cases.case(
        format!("{id}: 100 instances alive at once are independent"),
        |c| {
            let mut all: Vec<Inst> = (0..100)
                .map(|k| {
                    at(
                        api,
                        m,
                        if k % 2 == 0 {
                            Reach::StepComplete
                        } else {
                            Reach::Instantiated
                        },
                    )
                })
                .collect();
            for (k, i) in all.iter_mut().enumerate() {
                let want = if k % 2 == 0 { OK } else { ERROR };
                c.status(i.step(H), want, "DoStep");
            }
        },
    );
}
