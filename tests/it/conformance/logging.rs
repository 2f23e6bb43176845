//! The logger and fmi2SetDebugLogging: `%s`, the categories, warnings and errors.

use super::*;

#[test]
fn logging_uses_percent_s_and_follows_the_categories() {
    per_model("logging", load, |cases, m, api| {
        settings(cases, &api, m);
        errors_and_warnings(cases, &api, m);
        categories_and_names(cases, &api, m);
    });
}

/// fmi2SetDebugLogging on, off and with some categories: what is logged of the calls.
fn settings(cases: &mut Cases, api: &Api, m: &ModelEntry) {
    let id = m.identifier;
    let calls_logged = |i: &Inst, from: usize| {
        i.recs()[from..]
            .iter()
            .filter(|r| r.category.as_deref() == Some("logCalls"))
            .count()
    };
    for (what, on, cats, expect_calls) in [
        ("on, all categories (n = 0)", true, vec![], true),
        ("on, logAll", true, vec![c"logAll"], true),
        ("on, logCalls", true, vec![c"logCalls"], true),
        ("on, logEvents only", true, vec![c"logEvents"], false),
        ("off", false, vec![], false),
    ] {
        cases.case(format!("{id}: SetDebugLogging {what}"), |c| {
            let mut i = at(api, m, Reach::StepComplete);
            c.status(i.set_debug_logging(on, &cats), OK, "SetDebugLogging");
            let before = i.n_recs();
            c.status(i.step(H), OK, "DoStep");
            let n = calls_logged(&i, before);
            c.expect((n > 0) == expect_calls, || format!("{n} logCalls messages"));
            if expect_calls {
                c.expect(
                    i.recs()[before..].iter().any(|r| {
                        r.status == OK
                            && r.message
                                .as_deref()
                                .is_some_and(|t| t.starts_with("fmi2DoStep("))
                    }),
                    || "no fmi2DoStep call logged".into(),
                );
            }
            // Errors are logged whatever the settings.
            let before = i.n_recs();
            c.status(i.step_at(-5.0, H), ERROR, "bad DoStep");
            c.expect(i.logged_error(before, &["fmi2DoStep"]), || {
                "error not logged".into()
            });
            c.result(i.log_is_well_formed());
        });
    }
}

/// Errors and findings are logged whatever the settings.
fn errors_and_warnings(cases: &mut Cases, api: &Api, m: &ModelEntry) {
    let id = m.identifier;
    cases.case(
        format!("{id}: loggingOn = false at instantiation still logs errors"),
        |c| {
            let mut i = new_inst(api, m, "quiet", false).unwrap();
            c.status(i.step(H), ERROR, "DoStep when instantiated");
            c.expect(i.logged_error(0, &["illegal call sequence"]), || {
                "error not logged".into()
            });
            c.expect(i.recs().iter().all(|r| r.status == ERROR), || {
                format!("{:?}", i.recs())
            });
        },
    );
    // A finding (the controller's gain condition (11), violated by Table 1's gains) is
    // logged with status fmi2Warning in logStatusWarning whatever the logging settings,
    // but the call did its job and returns fmi2OK: strict importers (OMSimulator) treat
    // anything else from fmi2ExitInitializationMode as a failed initialization.
    for on in [false, true] {
        cases.case(
            format!(
                "{id}: a finding is logged as a warning, the call returns fmi2OK (loggingOn = {on})"
            ),
            |c| {
                let mut i = new_inst(api, m, "warn", on).unwrap();
                c.status(i.setup(None), OK, "setup");
                c.status(i.enter(), OK, "enter");
                let before = i.n_recs();
                c.status(i.exit(), OK, "fmi2ExitInitializationMode");
                let warned = i.recs()[before..].iter().any(|r| {
                    r.status == WARNING
                        && r.category.as_deref() == Some("logStatusWarning")
                        && r.message.as_deref().is_some_and(|t| {
                            t.contains("gain condition (11)") && t.contains("VIOLATED")
                        })
                });
                let expected = m.identifier == "SlidingModeController";
                c.expect(warned == expected, || {
                    format!("gain-condition warning logged: {warned}, expected {expected}")
                });
            },
        );
    }
}

/// An unknown category, and instance names that must come back verbatim.
fn categories_and_names(cases: &mut Cases, api: &Api, m: &ModelEntry) {
    let id = m.identifier;
    cases.case(
        format!("{id}: an unknown category is refused and quoted verbatim"),
        |c| {
            refused(
                c,
                api,
                m,
                Reach::StepComplete,
                ERROR,
                &["fmi2SetDebugLogging", "no%s%n%d such"],
                |i| i.set_debug_logging(true, &[c"no%s%n%d such"]),
            )
        },
    );
    cases.case(
        format!("{id}: instance name with %, quotes and UTF-8 comes back verbatim"),
        |c| {
            let name = "m\u{fc}ller %s %n \"q\"";
            let mut i = new_inst(api, m, name, true).unwrap();
            c.status(i.step(H), ERROR, "DoStep when instantiated");
            c.result(i.log_is_well_formed());
            c.expect(
                i.recs().iter().all(|r| r.name.as_deref() == Some(name)),
                || "name altered".into(),
            );
        },
    );
}
