//! Value references (unknown, an array's inner element, the clock, time), type mismatches,
//! `nValues`, and non-finite values.

use super::*;

#[test]
fn value_references_types_and_sizes_are_checked() {
    per_model("fmi3-values", load, |cases, m, api| {
        let l: Layout3 = layout3(m);
        bad_references(cases, &api, m, &l);
        time_sizes_and_causality(cases, &api, m, &l);
        clocks_and_empty(cases, &api, m, &l);
    });
}

/// The array of Float64 of the model (for the inner-element and size cases).
fn first_array(l: &Layout3) -> &Variable3 {
    l.variables
        .iter()
        .find(|v| v.count > 1 && v.decl.ty == VarType::Real)
        .unwrap()
}

/// Unknown value references, an array's inner element, wrong sizes: refused with the reason.
fn bad_references(cases: &mut Cases, api: &Api3, m: &ModelEntry, l: &Layout3) {
    let id = m.identifier;
    let array = first_array(l);
    let unknown = l.time_vr + 2;
    let bad: Vec<(String, Vec<u32>, usize, &str)> = vec![
        (
            format!("unknown value reference {unknown}"),
            vec![unknown],
            1,
            "unknown value reference",
        ),
        (
            format!("element 2 of {}", array.name()),
            vec![array.vr + 1],
            1,
            "FMI 3 reads and writes an array whole",
        ),
        (
            format!("{} with nValues one short", array.name()),
            vec![array.vr],
            array.count - 1,
            "nValues",
        ),
        (
            format!("{} with nValues one more", array.name()),
            vec![array.vr],
            array.count + 1,
            "nValues",
        ),
    ];
    for (what, vrs, n, needle) in &bad {
        cases.case(format!("{id}: get {what}"), |c| {
            let mut i = reach(api, m, Reach::StepMode).unwrap();
            let (s, _) = i.get_f64(vrs, *n);
            c.status(s, ERROR, what);
            c.expect(i.last_message().contains(needle), || i.last_message());
        });
    }
}

/// Time, the sizes of arrays and the causality of outputs.
fn time_sizes_and_causality(cases: &mut Cases, api: &Api3, m: &ModelEntry, l: &Layout3) {
    let id = m.identifier;
    let array = first_array(l);
    cases.case(
        format!("{id}: time reads as the time reached, and cannot be set"),
        |c| {
            let mut i = reach(api, m, Reach::StepMode).unwrap();
            let (s, t) = i.get_f64(&[l.time_vr], 1);
            c.status(s, OK, "get time");
            c.expect(t == [H], || format!("time {t:?}"));
            c.status(i.set_f64(&[l.time_vr], &[0.0]), ERROR, "set time");
            c.expect(
                i.last_message().contains("independent variable time"),
                || i.last_message(),
            );
        },
    );
    cases.case(
        format!("{id}: a Float64 variable through fmi3GetInt64 names its type"),
        |c| {
            let i = reach(api, m, Reach::StepMode).unwrap();
            let mut v = vec![0i64; array.count];
            // SAFETY: a live instance; `v` has room for the count.
            let s = unsafe { (api.get_int64)(i.c, &array.vr, 1, v.as_mut_ptr(), v.len()) };
            c.status(s, ERROR, "fmi3GetInt64");
            c.expect(i.last_message().contains("is Float64, not Int64"), || {
                i.last_message()
            });
        },
    );
    cases.case(format!("{id}: an output cannot be set"), |c| {
        let out = l
            .with_causality(Causality::Output)
            .find(|v| v.decl.ty == VarType::Real)
            .unwrap();
        let mut i = reach(api, m, Reach::StepMode).unwrap();
        c.status(
            i.set_f64(&[out.vr], &vec![0.0; out.count]),
            ERROR,
            "set output",
        );
        c.expect(i.last_message().contains("it is an output"), || {
            i.last_message()
        });
    });
}

/// The clock is no Float64, clocked outputs are not readable between ticks, and
/// `nValueReferences = 0`.
fn clocks_and_empty(cases: &mut Cases, api: &Api3, m: &ModelEntry, l: &Layout3) {
    let id = m.identifier;
    if let Some(clock) = l.clock {
        cases.case(format!("{id}: the clock is not a Float64"), |c| {
            let mut i = reach(api, m, Reach::StepMode).unwrap();
            c.status(i.get_f64(&[clock.vr], 1).0, ERROR, "get clock as Float64");
            c.expect(i.last_message().contains("is a Clock"), || i.last_message());
        });
        cases.case(
            format!("{id}: clocked outputs in Step Mode under event mode"),
            |c| {
                let mut i = reach(api, m, Reach::ClockedStepMode).unwrap();
                let tau = l.variables.iter().find(|v| v.clocked).unwrap();
                c.status(
                    i.get_f64(&[tau.vr], tau.count).0,
                    ERROR,
                    "get clocked output",
                );
                c.expect(i.last_message().contains("clocked by sample_clock"), || {
                    i.last_message()
                });
            },
        );
    }
    cases.case(format!("{id}: nValueReferences = 0 reads nothing"), |c| {
        let mut i = reach(api, m, Reach::StepMode).unwrap();
        c.status(i.get_f64(&[], 0).0, OK, "empty get");
    });
}

#[test]
fn non_finite_values_are_refused_unchanged() {
    per_model("fmi3-non-finite", load, |cases, m, api| {
        let l = layout3(m);
        let vars = m.variables();
        for v in l.variables.iter().filter(|v| {
            v.decl.ty == VarType::Real
                && matches!(v.decl.causality, Causality::Input | Causality::Parameter)
        }) {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                cases.case(
                    format!("{} {} = {bad} (last element)", m.identifier, v.name()),
                    |c| {
                        let mut i = reach(&api, m, Reach::Instantiated).unwrap();
                        let mut x: Vec<f64> = vars[v.range()]
                            .iter()
                            .map(|s| s.start.unwrap_or(0.0))
                            .collect();
                        let before = x.clone();
                        *x.last_mut().unwrap() = bad;
                        c.status(i.set_f64(&[v.vr], &x), ERROR, "set");
                        c.expect(i.last_message().contains("not finite"), || i.last_message());
                        let (s, now) = i.get_f64(&[v.vr], v.count);
                        c.status(s, OK, "get after the refused set");
                        c.expect(now == before, || {
                            format!("{now:?} != {before:?}: a value changed")
                        });
                    },
                );
            }
        }
    });
}
