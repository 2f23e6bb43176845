//! `modelDescription.xml` and `documentation/index.html`, generated from a model's variable
//! declaration: the only description of the variables is the one in the code.

use std::fmt::Write;

use crate::fmi::capabilities::CAPABILITIES;
use crate::fmi::model::{Causality, EnumType, ScalarVariable, VarType};
use crate::fmi::registry::ModelInfo;
use crate::fmi::xml::{
    GENERATION_TOOL, UNITS, causality, documentation_page, enum_items, esc,
    log_categories_and_default_experiment, num, used_units, variability,
};

/// `initial` as FMI 2.0 requires it for the causality (inputs have none).
fn initial(d: &ScalarVariable) -> Option<&'static str> {
    match d.causality {
        Causality::Input => None,
        Causality::Parameter => Some("exact"),
        Causality::Output | Causality::Local => Some("calculated"),
    }
}

fn type_element(d: &ScalarVariable) -> String {
    let mut attrs = String::new();
    let tag = match d.ty {
        VarType::Real => "Real",
        VarType::Integer => "Integer",
        VarType::Boolean => "Boolean",
        VarType::Enumeration(e) => {
            write!(attrs, " declaredType=\"{}\"", esc(e.name)).unwrap();
            "Enumeration"
        }
    };
    if let Some(s) = d.start {
        let text = match d.ty {
            VarType::Real => num(s),
            VarType::Boolean => (s != 0.0).to_string(),
            VarType::Integer | VarType::Enumeration(_) => format!("{}", s as i64),
        };
        write!(attrs, " start=\"{text}\"").unwrap();
    }
    if let Some(u) = d.unit {
        write!(attrs, " unit=\"{}\"", esc(u)).unwrap();
    }
    let bound = |x: f64| match d.ty {
        VarType::Real => num(x),
        _ => format!("{}", x as i64),
    };
    if let Some(m) = d.min {
        write!(attrs, " min=\"{}\"", bound(m)).unwrap();
    }
    if let Some(m) = d.max {
        write!(attrs, " max=\"{}\"", bound(m)).unwrap();
    }
    format!("<{tag}{attrs}/>")
}

/// The complete `modelDescription.xml` of a model.
pub fn model_description(m: &ModelInfo) -> Result<String, String> {
    let guid = m.guid();
    let mut x = String::new();
    let w = &mut x;
    writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#).unwrap();
    writeln!(
        w,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{id}" guid="{guid}" description="{desc}" generationTool="{tool}" version="{ver}" variableNamingConvention="structured" numberOfEventIndicators="0">"#,
        id = m.identifier,
        desc = esc(&m.description),
        tool = GENERATION_TOOL,
        ver = env!("CARGO_PKG_VERSION"),
    )
    .unwrap();
    let variables = m.variables();
    let continuous = variables.iter().any(|v| v.derivative.is_some());
    let caps = CAPABILITIES.for_model(continuous);
    if continuous {
        writeln!(w, "  {}", caps.model_exchange_element(&m.identifier)).unwrap();
    }
    writeln!(w, "  {}", caps.co_simulation_element(&m.identifier)).unwrap();

    let units = used_units(&variables)?;
    if !units.is_empty() {
        writeln!(w, "  <UnitDefinitions>").unwrap();
        for u in &units {
            let (_, base) = UNITS.iter().find(|(n, _)| n == u).expect("checked above");
            let attrs: String = base.iter().map(|(b, e)| format!(" {b}=\"{e}\"")).collect();
            writeln!(w, "    <Unit name=\"{}\"><BaseUnit{attrs}/></Unit>", esc(u)).unwrap();
        }
        writeln!(w, "  </UnitDefinitions>").unwrap();
    }

    let enums: Vec<&EnumType> = m.enums.to_vec();
    for v in &variables {
        if let VarType::Enumeration(e) = v.ty
            && !enums.iter().any(|k| std::ptr::eq(*k, e))
        {
            return Err(format!(
                "variable {} uses enumeration {}, which the model's ENUMS does not list",
                v.name, e.name
            ));
        }
    }
    if !enums.is_empty() {
        writeln!(w, "  <TypeDefinitions>").unwrap();
        for e in &enums {
            writeln!(
                w,
                "    <SimpleType name=\"{}\" description=\"{}\">",
                esc(e.name),
                esc(e.description)
            )
            .unwrap();
            writeln!(w, "      <Enumeration>").unwrap();
            enum_items(w, e, "        ");
            writeln!(w, "      </Enumeration>").unwrap();
            writeln!(w, "    </SimpleType>").unwrap();
        }
        writeln!(w, "  </TypeDefinitions>").unwrap();
    }

    log_categories_and_default_experiment(w, |d| d.to_string());

    writeln!(w, "  <ModelVariables>").unwrap();
    for (vr, d) in variables.iter().enumerate() {
        if d.description.is_empty() {
            return Err(format!("variable {} has no description", d.name));
        }
        write!(
            w,
            "    <!-- index {} -->\n    <ScalarVariable name=\"{}\" valueReference=\"{vr}\" description=\"{}\" causality=\"{}\" variability=\"{}\"",
            vr + 1,
            esc(&d.name),
            esc(&d.description),
            causality(d.causality),
            variability(d.variability)
        )
        .unwrap();
        if let Some(i) = initial(d) {
            write!(w, " initial=\"{i}\"").unwrap();
        }
        writeln!(w, ">").unwrap();
        let mut element = type_element(d);
        if let Some(der) = d.derivative {
            // The state's index (1-based) in ModelVariables.
            element.insert_str(
                element.len() - 2,
                &format!(" derivative=\"{}\"", der.of + 1),
            );
        }
        writeln!(w, "      {element}").unwrap();
        writeln!(w, "    </ScalarVariable>").unwrap();
    }
    writeln!(w, "  </ModelVariables>").unwrap();

    // ModelStructure indices are 1-based positions in ModelVariables.
    let indices_where = |f: &dyn Fn(&ScalarVariable) -> bool| -> Vec<usize> {
        variables
            .iter()
            .enumerate()
            .filter(|(_, d)| f(d))
            .map(|(i, _)| i + 1)
            .collect()
    };
    let inputs = indices_where(&|d| d.causality == Causality::Input);
    let parameters = indices_where(&|d| d.causality == Causality::Parameter);
    // The states: what the derivatives are the derivatives of (ascending, as listed).
    let mut states: Vec<usize> = variables
        .iter()
        .filter_map(|d| d.derivative.map(|der| der.of + 1))
        .collect();
    states.sort_unstable();
    let outputs = indices_where(&|d| d.causality == Causality::Output);
    let derivatives = indices_where(&|d| d.derivative.is_some());
    let unknown = |w: &mut String, index: usize, deps: &[usize], kind: &str| {
        let kinds = vec![kind; deps.len()].join(" ");
        let deps: Vec<String> = deps.iter().map(|d| d.to_string()).collect();
        writeln!(
            w,
            "      <Unknown index=\"{index}\" dependencies=\"{}\" dependenciesKind=\"{kinds}\"/>",
            deps.join(" ")
        )
        .unwrap();
    };
    // An output depends on the states (Model Exchange's knowns: itself if it is one, else
    // conservatively all of them) and on the inputs only with direct feedthrough; without the attribute FMI 2 would read
    // "every known", and a strict importer would see an algebraic loop through the inputs.
    let output_deps = |d: &ScalarVariable| -> Vec<usize> {
        let mut deps = states.clone();
        if d.depends_on_inputs {
            deps.extend(&inputs);
        }
        deps.sort_unstable();
        deps
    };
    writeln!(w, "  <ModelStructure>").unwrap();
    if !outputs.is_empty() {
        writeln!(w, "    <Outputs>").unwrap();
        for &i in &outputs {
            // An output that is a state is that state (factor 1).
            match states.contains(&i) {
                true => unknown(w, i, &[i], "constant"),
                false => unknown(w, i, &output_deps(&variables[i - 1]), "dependent"),
            }
        }
        writeln!(w, "    </Outputs>").unwrap();
    }
    if !derivatives.is_empty() {
        // A derivative equal to a state depends on it alone, with factor 1; the others on
        // every state and input.
        writeln!(w, "    <Derivatives>").unwrap();
        for &i in &derivatives {
            match variables[i - 1].derivative.and_then(|d| d.equals) {
                Some(vr) => unknown(w, i, &[vr + 1], "constant"),
                None => {
                    let mut deps = states.clone();
                    deps.extend(&inputs);
                    deps.sort_unstable();
                    unknown(w, i, &deps, "dependent");
                }
            }
        }
        writeln!(w, "    </Derivatives>").unwrap();
    }
    // At initialization the knowns are the inputs and the parameters (initial="exact"). An
    // output depends on the parameters (conservatively all of them) and on the inputs only
    // with direct feedthrough; a derivative on the parameters and, unless it equals a state,
    // on the inputs.
    let mut initial = outputs.clone();
    initial.extend(&derivatives);
    initial.sort_unstable();
    if !initial.is_empty() {
        writeln!(w, "    <InitialUnknowns>").unwrap();
        for &i in &initial {
            let d = &variables[i - 1];
            let with_inputs = match d.derivative {
                Some(der) => der.equals.is_none(),
                None => d.depends_on_inputs,
            };
            let mut deps = parameters.clone();
            if with_inputs {
                deps.extend(&inputs);
            }
            deps.sort_unstable();
            unknown(w, i, &deps, "dependent");
        }
        writeln!(w, "    </InitialUnknowns>").unwrap();
    }
    writeln!(w, "  </ModelStructure>").unwrap();
    writeln!(w, "</fmiModelDescription>").unwrap();
    Ok(x)
}

/// `documentation/index.html`: what the FMU does and its variables with units and defaults.
pub fn documentation_html(m: &ModelInfo) -> String {
    documentation_page(
        m,
        &format!(
            "FMI 2.0 {}. GUID <code>{}</code>. Generated by {GENERATION_TOOL}.",
            if m.declarations.iter().any(|d| d.derivative.is_some()) {
                "Co-Simulation and Model Exchange"
            } else {
                "Co-Simulation"
            },
            m.guid()
        ),
    )
}
