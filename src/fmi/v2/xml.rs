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
    writeln!(w, "  {}", CAPABILITIES.co_simulation_element(&m.identifier)).unwrap();

    let variables = m.variables();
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
        writeln!(w, "      {}", type_element(d)).unwrap();
        writeln!(w, "    </ScalarVariable>").unwrap();
    }
    writeln!(w, "  </ModelVariables>").unwrap();

    // ModelStructure indices are 1-based positions in ModelVariables.
    let inputs: Vec<String> = variables
        .iter()
        .enumerate()
        .filter(|(_, d)| d.causality == Causality::Input)
        .map(|(i, _)| (i + 1).to_string())
        .collect();
    let outputs: Vec<(usize, &ScalarVariable)> = variables
        .iter()
        .enumerate()
        .filter(|(_, d)| d.causality == Causality::Output)
        .collect();
    writeln!(w, "  <ModelStructure>").unwrap();
    if !outputs.is_empty() {
        writeln!(w, "    <Outputs>").unwrap();
        for (i, d) in &outputs {
            let deps = if d.depends_on_inputs {
                inputs.join(" ")
            } else {
                String::new()
            };
            let kinds = vec!["dependent"; inputs.len()].join(" ");
            let kinds = if d.depends_on_inputs {
                kinds
            } else {
                String::new()
            };
            writeln!(
                w,
                "      <Unknown index=\"{}\" dependencies=\"{deps}\" dependenciesKind=\"{kinds}\"/>",
                i + 1
            )
            .unwrap();
        }
        writeln!(w, "    </Outputs>").unwrap();
        // At initialization the knowns are the inputs and the parameters (initial="exact").
        // An output depends on the parameters (conservatively all of them) and on the
        // inputs only with direct feedthrough: without the attribute FMI 2 would read "every
        // known", and a strict importer would see an algebraic loop through the inputs.
        writeln!(w, "    <InitialUnknowns>").unwrap();
        for (i, d) in &outputs {
            let deps: Vec<String> = variables
                .iter()
                .enumerate()
                .filter(|(_, k)| {
                    k.causality == Causality::Parameter
                        || (d.depends_on_inputs && k.causality == Causality::Input)
                })
                .map(|(k, _)| (k + 1).to_string())
                .collect();
            let kinds = vec!["dependent"; deps.len()].join(" ");
            writeln!(
                w,
                "      <Unknown index=\"{}\" dependencies=\"{}\" dependenciesKind=\"{kinds}\"/>",
                i + 1,
                deps.join(" ")
            )
            .unwrap();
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
            "FMI 2.0 Co-Simulation. GUID <code>{}</code>. Generated by {GENERATION_TOOL}.",
            m.guid()
        ),
    )
}
