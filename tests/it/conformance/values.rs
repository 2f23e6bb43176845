//! The arguments of the getters and setters: value references, types, causalities,
//! enumeration items, non-finite and huge values.

use super::*;

/// The C name without its `fmi2` prefix (`GetReal`), as the cases are named.
pub(super) fn short_name(f: F) -> &'static str {
    c_name(f).trim_start_matches("fmi2")
}

/// Where a getter or setter of values is called in these cases: setters in the instantiated
/// state (every kind of variable settable), getters after a step.
pub(super) fn access_state(f: F) -> Reach {
    match f {
        F::SetReal | F::SetInteger | F::SetBoolean | F::SetString => Reach::Instantiated,
        _ => Reach::StepComplete,
    }
}

/// `f`, a getter or setter of values, on `vrs` (a setter with one value each); its status.
pub(super) fn access(i: &mut Inst, f: F, vrs: &[u32]) -> fmi2Status {
    let n = vrs.len();
    match f {
        F::GetReal => i.get_real(vrs).0,
        F::GetInteger => i.get_integer(vrs).0,
        F::GetBoolean => i.get_boolean(vrs).0,
        F::GetString => i.get_string(vrs),
        F::SetReal => i.set_real(vrs, &vec![1.0; n]),
        F::SetInteger => i.set_integer(vrs, &vec![1; n]),
        F::SetBoolean => i.set_boolean(vrs, &vec![1; n]),
        F::SetString => i.set_string(vrs),
        _ => unreachable!("{f:?} is not a getter or setter of values"),
    }
}

#[test]
fn value_references_types_and_causalities_are_checked() {
    per_model("value-references", load, |cases, m, api| {
        unknown_value_references(cases, &api, m);
        empty_arrays(cases, &api, m);
        for (vr, d) in m.variables().iter().enumerate() {
            let v = (vr as u32, d);
            types(cases, &api, m, v);
            causality(cases, &api, m, v);
            stored_values(cases, &api, m, v);
        }
    });
}

/// Value references past the last variable: refused by every getter and setter, and a
/// setter stores nothing (not even the known references of the same call).
fn unknown_value_references(cases: &mut Cases, api: &Api, m: &ModelEntry) {
    let id = m.identifier;
    let n = m.variables().len() as u32;
    let param = settable_before(m, is_real)[0];
    let pname = m.variables()[param as usize].name.clone();
    for bad in [n, n + 1, 1000, u32::MAX] {
        let word = format!("unknown value reference {bad}");
        let w = word.as_str();
        for f in [
            F::GetReal,
            F::GetInteger,
            F::GetBoolean,
            F::GetString,
            F::SetString,
        ] {
            cases.case(format!("{id}: {} vr={bad}", short_name(f)), |c| {
                refused(c, api, m, access_state(f), ERROR, &[c_name(f), w], |i| {
                    access(i, f, &[bad])
                })
            });
        }
        for (what, call) in [("SetReal", 0), ("SetInteger", 1), ("SetBoolean", 2)] {
            cases.case(
                format!("{id}: {what} [{pname}, {bad}] stores nothing"),
                |c| {
                    let mut i = at(api, m, Reach::Instantiated);
                    let before = i.n_recs();
                    let st = match call {
                        0 => i.set_real(&[param, bad], &[start_of(m, param) + 0.5, 1.0]),
                        1 => i.set_integer(&[bad], &[1]),
                        _ => i.set_boolean(&[bad], &[1]),
                    };
                    c.status(st, ERROR, what);
                    c.expect(i.logged_error(before, &[w]), || i.last_message());
                    // In the error state the getters still answer: the value is the start.
                    let (s, y) = i.get_real(&[param]);
                    c.status(s, OK, "GetReal in the error state");
                    c.expect(y[0] == start_of(m, param), || {
                        format!("{pname} changed to {}", y[0])
                    });
                    c.result(i.recovers());
                },
            );
        }
    }
}

/// `nvr = 0`: nothing to do, fmi2OK.
fn empty_arrays(cases: &mut Cases, api: &Api, m: &ModelEntry) {
    let id = m.identifier;
    for f in [
        F::GetReal,
        F::GetInteger,
        F::GetBoolean,
        F::GetString,
        F::SetReal,
        F::SetInteger,
        F::SetBoolean,
        F::SetString,
    ] {
        cases.case(format!("{id}: {} nvr=0", c_name(f)), |c| {
            refused(c, api, m, access_state(f), OK, &[], |i| access(i, f, &[]))
        });
    }
}

/// Type mismatches: every variable through every getter of another type; every Real read
/// twice in one call gives the same value twice.
fn types(cases: &mut Cases, api: &Api, m: &ModelEntry, (vr, d): (u32, &ScalarVariable)) {
    let id = m.identifier;
    let nm = d.name.as_str();
    let string = |_: VarType| false;
    for (f, of_its_type) in [
        (F::GetReal, is_real as fn(VarType) -> bool),
        (F::GetInteger, is_int),
        (F::GetBoolean, is_bool),
        (F::GetString, string),
    ] {
        if !of_its_type(d.ty) {
            cases.case(format!("{id}: {} on {nm}", short_name(f)), |c| {
                let words = [c_name(f), nm];
                refused(c, api, m, Reach::StepComplete, ERROR, &words, |i| {
                    access(i, f, &[vr])
                })
            });
        }
    }
    // Every variable read twice in one call gives the same value twice.
    if is_real(d.ty) {
        cases.case(format!("{id}: GetReal [{nm}, {nm}]"), |c| {
            let i = at(api, m, Reach::StepComplete);
            let (s, y) = i.get_real(&[vr, vr]);
            c.status(s, OK, "GetReal");
            c.expect(y[0].to_bits() == y[1].to_bits() && y[0].is_finite(), || {
                format!("{y:?}")
            });
        });
    }
}

/// Which variable can be set when.
fn causality(cases: &mut Cases, api: &Api, m: &ModelEntry, (vr, d): (u32, &ScalarVariable)) {
    let id = m.identifier;
    let nm = d.name.as_str();
    // Causality: outputs never settable; fixed parameters only before init exit;
    // inputs and tunable parameters also in step-complete state.
    let settable_before_exit = matches!(d.causality, Causality::Parameter | Causality::Input);
    let settable_in_step = d.causality == Causality::Input
        || (d.causality == Causality::Parameter && d.variability == Variability::Tunable);
    for (r, ok) in [
        (Reach::Instantiated, settable_before_exit),
        (Reach::InitMode, settable_before_exit),
        (Reach::StepComplete, settable_in_step),
    ] {
        let x = d.start.unwrap_or(0.0);
        let want = if ok { OK } else { ERROR };
        cases.case(format!("{id}: set {nm} in {r:?}"), |c| {
            refused(c, api, m, r, want, &[nm], |i| match d.ty {
                VarType::Real => i.set_real(&[vr], &[x]),
                VarType::Boolean => i.set_boolean(&[vr], &[x as i32]),
                _ => i.set_integer(&[vr], &[x as i32]),
            })
        });
    }
}

/// What is stored: enumeration items, Integer and Boolean values.
fn stored_values(cases: &mut Cases, api: &Api, m: &ModelEntry, (vr, d): (u32, &ScalarVariable)) {
    let id = m.identifier;
    let nm = d.name.as_str();
    let settable_before_exit = matches!(d.causality, Causality::Parameter | Causality::Input);
    // Enumerations: every item accepted, everything else refused unchanged.
    if let VarType::Enumeration(e) = d.ty
        && settable_before_exit
    {
        let k = e.items.len() as i32;
        for v in [0, -1, k + 1, i32::MAX, i32::MIN] {
            cases.case(format!("{id}: {nm} = {v}"), |c| {
                let mut i = at(api, m, Reach::InitMode);
                c.status(i.set_integer(&[vr], &[v]), ERROR, "SetInteger");
                c.expect(i.last_message().contains("not an item"), || {
                    i.last_message()
                });
                let (_, y) = i.get_integer(&[vr]);
                c.expect(y[0] as f64 == x_start(d), || {
                    format!("{nm} is now {}", y[0])
                });
                c.result(i.recovers());
            });
        }
        for v in 1..=k {
            cases.case(format!("{id}: {nm} = {v}"), |c| {
                let mut i = at(api, m, Reach::Instantiated);
                c.status(i.set_integer(&[vr], &[v]), OK, "SetInteger");
                c.status(i.setup(None), OK, "setup");
                c.status(i.enter(), OK, "enter");
                let (s, y) = i.get_integer(&[vr]);
                c.status(s, OK, "GetInteger");
                c.expect(y[0] == v, || format!("read back {}", y[0]));
            });
        }
    }
    if d.ty == VarType::Integer && settable_before_exit {
        for v in [i32::MIN, -1, 0, i32::MAX] {
            cases.case(format!("{id}: {nm} = {v} reads back exactly"), |c| {
                let i = at(api, m, Reach::InitMode);
                let want = if d.min.is_some_and(|lo| (v as f64) < lo)
                    || d.max.is_some_and(|hi| (v as f64) > hi)
                {
                    ERROR
                } else {
                    OK
                };
                c.status(i.set_integer(&[vr], &[v]), want, "SetInteger");
                if want == OK {
                    let (s, y) = i.get_integer(&[vr]);
                    c.status(s, OK, "GetInteger");
                    c.expect(y[0] == v, || format!("read back {}", y[0]));
                }
            });
        }
    }
    if d.ty == VarType::Boolean && settable_before_exit {
        cases.case(format!("{id}: {nm} = 2 reads back as fmi2True"), |c| {
            let i = at(api, m, Reach::InitMode);
            c.status(i.set_boolean(&[vr], &[2]), OK, "SetBoolean");
            let (s, y) = i.get_boolean(&[vr]);
            c.status(s, OK, "GetBoolean");
            c.expect(y[0] == 1, || format!("read back {}", y[0]));
        });
    }
}

#[test]
fn non_finite_values_are_refused_unchanged() {
    per_model("non-finite-values", load, |cases, m, api| {
        let id = m.identifier;
        for (r, vrs) in [
            (Reach::Instantiated, settable_before(m, is_real)),
            (Reach::InitMode, settable_before(m, is_real)),
            (Reach::StepComplete, settable_in_step(m, is_real)),
        ] {
            for vr in vrs {
                let d = &m.variables()[vr as usize];
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    cases.case(format!("{id}: {} = {bad} in {r:?}", d.name), |c| {
                        let mut i = at(&api, m, r);
                        // The value before, readable where the getters are allowed.
                        let old = if r == Reach::Instantiated {
                            x_start(d)
                        } else {
                            i.get_real(&[vr]).1[0]
                        };
                        let before = i.n_recs();
                        c.status(i.set_real(&[vr], &[bad]), ERROR, "SetReal");
                        c.expect(
                            i.logged_error(before, &["fmi2SetReal", &d.name, "not finite"]),
                            || i.last_message(),
                        );
                        let (s, y) = i.get_real(&[vr]);
                        c.status(s, OK, "GetReal in the error state");
                        c.expect(y[0].to_bits() == old.to_bits(), || {
                            format!("stored {} (was {old})", y[0])
                        });
                        c.result(i.recovers());
                    });
                }
            }
        }
    });
}

/// ±1e308 for every Real parameter and input: a declared min/max refuses it at fmi2SetReal;
/// otherwise it is stored, and the model either refuses it at initialization (fmi2Error with
/// a reason) or runs, in which case every fmi2OK must come with finite outputs.
#[test]
fn huge_finite_values_never_give_non_finite_outputs_with_ok() {
    per_model("huge-values", load, |cases, m, api| {
        let id = m.identifier;
        // Each enumeration parameter at each of its items (the others at their start), so
        // that every profile / integrator / form is exercised.
        let mut selections: Vec<Option<(u32, i32)>> = vec![None];
        for (vr, d) in m.variables().iter().enumerate() {
            if let VarType::Enumeration(e) = d.ty
                && d.causality == Causality::Parameter
            {
                for k in 1..=e.items.len() as i32 {
                    if k as f64 != x_start(d) {
                        selections.push(Some((vr as u32, k)));
                    }
                }
            }
        }
        for sel in selections {
            let label = sel.map_or(String::new(), |(v, k)| {
                format!(" with {} = {k}", m.variables()[v as usize].name)
            });
            let select = |i: &Inst, c: &mut Case| {
                if let Some((v, k)) = sel {
                    c.status(i.set_integer(&[v], &[k]), OK, "select the enumeration item");
                }
            };
            // The same values into what is settable before initialization, and into what is
            // settable between steps.
            for (between_steps, vrs) in [
                (false, settable_before(m, is_real)),
                (true, settable_in_step(m, is_real)),
            ] {
                for vr in vrs {
                    let d = &m.variables()[vr as usize];
                    for x in [1e308, -1e308] {
                        let what = format!("{} = {x:e}{label}", d.name);
                        let when = match between_steps {
                            false => "before initialization",
                            true => "between steps",
                        };
                        cases.case(format!("{id}: {what} {when}"), |c| {
                            let mut i = at(&api, m, Reach::Instantiated);
                            select(&i, c);
                            if between_steps {
                                huge_between_steps(c, &mut i, m, (vr, x), &what);
                            } else {
                                huge_before_initialization(c, &mut i, m, (vr, x), &what);
                            }
                            c.result(i.recovers());
                        });
                    }
                }
            }
        }
    });
}

/// `x` into `vr` after the first step, then steps whose outputs must be finite or refused.
fn huge_between_steps(c: &mut Case, i: &mut Inst, m: &ModelEntry, (vr, x): (u32, f64), what: &str) {
    for (w, s) in [
        ("setup", i.setup(None)),
        ("enter", i.enter()),
        ("exit", i.exit()),
    ] {
        c.status(s, OK, w);
    }
    c.status(i.step(H), OK, "first step");
    c.status(i.set_real(&[vr], &[x]), OK, "SetReal");
    steps_are_finite_or_refused(c, i, m, what);
}

/// `x` into `vr` before initialization: refused outside a declared [min, max]; otherwise
/// initialization refuses it with a reason or the steps' outputs are finite or refused.
fn huge_before_initialization(
    c: &mut Case,
    i: &mut Inst,
    m: &ModelEntry,
    (vr, x): (u32, f64),
    what: &str,
) {
    let d = &m.variables()[vr as usize];
    let outside = d.min.is_some_and(|lo| x < lo) || d.max.is_some_and(|hi| x > hi);
    let before = i.n_recs();
    let s = i.set_real(&[vr], &[x]);
    if outside {
        c.status(s, ERROR, "SetReal outside [min, max]");
        c.expect(i.logged_error(before, &[&d.name, "outside"]), || {
            i.last_message()
        });
        return;
    }
    c.status(s, OK, "SetReal");
    c.status(i.setup(None), OK, "setup");
    c.status(i.enter(), OK, "enter");
    let before = i.n_recs();
    match i.exit() {
        OK => steps_are_finite_or_refused(c, i, m, what),
        ERROR => c.expect(
            i.logged_error(before, &["fmi2ExitInitializationMode"]),
            || "refused silently".into(),
        ),
        s => c.errs.push(format!("fmi2ExitInitializationMode gave {s}")),
    }
}
