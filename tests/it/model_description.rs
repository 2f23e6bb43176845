//! The committed `modelDescription/<Model>.xml` (and the FMI 3.0 one in `modelDescription/fmi3/`)
//! must be exactly what the code declares: the variable declaration is the single source of
//! truth, and this test catches drift.
//! After changing variables, run `./build-fmu.sh --update` and commit the XML.

use astsmc_fmu::fmi::model::{Causality, VarType};
use astsmc_fmu::fmi::registry::ModelInfo;
use astsmc_fmu::fmi::v2::xml::{documentation_html, model_description};
use astsmc_fmu::fmi::v3;
use astsmc_fmu::models::{MODELS, ModelEntry};

/// Each model's committed `modelDescription/<dir><id>.xml` against what `generate` writes
/// from the declaration; returns the generated text for further checks.
fn committed_matches(
    m: &ModelEntry,
    dir: &str,
    generate: fn(&ModelInfo) -> Result<String, String>,
) -> String {
    let path = format!(
        "{}/modelDescription/{dir}{}.xml",
        env!("CARGO_MANIFEST_DIR"),
        m.identifier
    );
    let committed = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{path}: {e} (run ./build-fmu.sh --update)"));
    let generated = generate(&m.info()).expect("the declaration is valid");
    assert!(
        committed == generated,
        "{path} is out of date: run ./build-fmu.sh --update and commit it"
    );
    generated
}

#[test]
fn committed_model_descriptions_match_the_declarations() {
    for m in &MODELS {
        committed_matches(m, "", model_description);
    }
}

#[test]
fn committed_fmi3_model_descriptions_match_the_declarations() {
    for m in &MODELS {
        let generated = committed_matches(m, "fmi3/", v3::xml::model_description);
        assert!(generated.contains(&format!("instantiationToken=\"{}\"", m.guid())));
    }
}

#[test]
fn guids_are_distinct_and_names_unique() {
    let guids: Vec<&str> = MODELS.iter().map(|m| m.guid()).collect();
    for (i, g) in guids.iter().enumerate() {
        assert!(!guids[..i].contains(g), "two models share GUID {g}");
    }
    for m in &MODELS {
        let variables = m.variables();
        let names: Vec<&str> = variables.iter().map(|v| v.name.as_str()).collect();
        for (i, n) in names.iter().enumerate() {
            assert!(
                !names[..i].contains(n),
                "{}: {n} declared twice",
                m.identifier
            );
        }
    }
}

#[test]
fn every_input_and_parameter_has_a_start_and_every_variable_a_description() {
    for m in &MODELS {
        for v in m.variables() {
            let who = format!("{}: {}", m.identifier, v.name);
            assert!(!v.description.is_empty(), "{who} has no description");
            match v.causality {
                Causality::Input | Causality::Parameter => {
                    assert!(v.start.is_some(), "{who} has no start")
                }
                Causality::Output | Causality::Local => {
                    assert!(v.start.is_none(), "{who} is calculated")
                }
            }
        }
        let html = documentation_html(&m.info());
        // Importers such as fmpy take an enumeration's integer: the docs list each item with it.
        for e in m.enums {
            for (i, (item, _)) in e.items.iter().enumerate() {
                let row = format!("<tr><td>{}</td><td>{}</td>", i + 1, item);
                assert!(html.contains(&row), "{}: docs lack {row}", m.identifier);
            }
            // The enumeration's section (up to its table) names the variables that use it.
            let head = format!("<h2>Enumeration {}</h2>", e.name);
            let start = html.find(&head).expect("enumeration section");
            let section = &html[start..start + html[start..].find("<table>").expect("table")];
            for v in m.variables() {
                if matches!(v.ty, VarType::Enumeration(t) if t.name == e.name) {
                    let named = format!("<code>{}</code>", v.name);
                    assert!(
                        section.contains(&named),
                        "{}: {head} lacks {named}",
                        m.identifier
                    );
                }
            }
        }
        for v in m.variables() {
            assert!(
                html.contains(&v.name),
                "{}: docs lack {}",
                m.identifier,
                v.name
            );
        }
    }
}

/// The `dependencies` of each entry of an FMI 2 `<ModelStructure>` list (`Outputs`,
/// `InitialUnknowns`), by the unknown's index; checks that each has its kinds.
fn unknowns(xml: &str, list: &str) -> Vec<(usize, Vec<usize>)> {
    let start = xml.find(&format!("<{list}>")).expect("the list");
    let end = xml.find(&format!("</{list}>")).expect("its end");
    let attr = |line: &str, name: &str| -> Option<String> {
        let key = format!("{name}=\"");
        let i = line.find(&key)? + key.len();
        Some(line[i..i + line[i..].find('"')?].to_string())
    };
    xml[start..end]
        .lines()
        .filter(|l| l.contains("<Unknown "))
        .map(|l| {
            let index = attr(l, "index").unwrap().parse().unwrap();
            let deps = attr(l, "dependencies").expect("every unknown has dependencies");
            let kinds = attr(l, "dependenciesKind").expect("and their kinds");
            let deps: Vec<usize> = deps
                .split_whitespace()
                .map(|d| d.parse().unwrap())
                .collect();
            assert_eq!(kinds.split_whitespace().count(), deps.len(), "{l}");
            assert!(deps.windows(2).all(|w| w[0] < w[1]), "ascending: {l}");
            (index, deps)
        })
        .collect()
}

#[test]
fn outputs_and_initial_unknowns_depend_on_inputs_only_through_feedthrough() {
    for m in &MODELS {
        let variables = m.variables();
        let xml = model_description(&m.info()).unwrap();
        // The continuous states (Model Exchange's knowns besides the inputs), 1-based.
        let states: Vec<usize> = variables
            .iter()
            .filter_map(|v| v.derivative.map(|d| d.of + 1))
            .collect();
        for (index, deps) in unknowns(&xml, "Outputs") {
            // At a communication point only the inputs are knowns, with feedthrough (and in
            // continuous-time mode the states).
            let v = &variables[index - 1];
            assert!(
                deps.iter().all(|&d| states.contains(&d)
                    || variables[d - 1].causality == Causality::Input),
                "{}: {}",
                m.identifier,
                v.name
            );
            let on_inputs = deps
                .iter()
                .any(|&d| variables[d - 1].causality == Causality::Input);
            assert_eq!(
                on_inputs, v.depends_on_inputs,
                "{}: {}",
                m.identifier, v.name
            );
        }
        for (index, deps) in unknowns(&xml, "InitialUnknowns") {
            let v = &variables[index - 1];
            // A state derivative other than der(q) = dq depends on the inputs (the torques).
            let on_inputs = v.depends_on_inputs || v.derivative.is_some_and(|d| d.equals.is_none());
            for &d in &deps {
                let known = &variables[d - 1];
                assert!(
                    known.causality == Causality::Parameter
                        || (known.causality == Causality::Input && on_inputs),
                    "{}: {} is not a known of {} at initialization",
                    m.identifier,
                    known.name,
                    v.name
                );
            }
        }
    }
    // The plant: q and dq at initialization follow from the parameters, never from tau, so
    // that a controller's tau → plant → q → controller is no algebraic loop there.
    let plant = MODELS
        .iter()
        .find(|m| m.identifier == "TwoLinkArm")
        .unwrap();
    let variables = plant.variables();
    let index = |name: &str| 1 + variables.iter().position(|v| v.name == name).unwrap();
    let tau = index("tau[1]");
    let initial = unknowns(
        &model_description(&plant.info()).unwrap(),
        "InitialUnknowns",
    );
    let q = initial.iter().find(|(i, _)| *i == index("q[1]")).unwrap();
    assert!(!q.1.contains(&tau) && !q.1.is_empty(), "{q:?}");
    // Model Exchange: der(q) = dq depends on dq alone; der(dq) on the states and inputs.
    let xml = model_description(&plant.info()).unwrap();
    let derivatives = unknowns(&xml, "Derivatives");
    let der = |name: &str| {
        derivatives
            .iter()
            .find(|(i, _)| *i == index(name))
            .unwrap()
            .1
            .clone()
    };
    assert_eq!(der("der(q[2])"), vec![index("dq[2]")]);
    let ddq = der("der(dq[1])");
    for k in ["q[1]", "q[2]", "dq[1]", "dq[2]", "tau[1]", "tau_ext[2]"] {
        assert!(
            ddq.contains(&index(k)),
            "der(dq[1]) depends on {k}: {ddq:?}"
        );
    }
    assert_eq!(ddq.len(), 8, "{ddq:?}");
    let initial_ddq = initial
        .iter()
        .find(|(i, _)| *i == index("der(dq[1])"))
        .unwrap();
    assert!(initial_ddq.1.contains(&tau), "{initial_ddq:?}");
    // An output that is a state depends on itself alone; the others on the states.
    let outputs = unknowns(&xml, "Outputs");
    let out = |name: &str| {
        outputs
            .iter()
            .find(|(i, _)| *i == index(name))
            .unwrap()
            .1
            .clone()
    };
    assert_eq!(out("q[1]"), vec![index("q[1]")]);
    assert_eq!(out("dq[2]"), vec![index("dq[2]")]);
    assert_eq!(out("energy").len(), 4);
}
