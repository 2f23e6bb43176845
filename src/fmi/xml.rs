//! What the two versions' `modelDescription.xml` and documentation pages share: the units,
//! the generator's name, escaping and number formatting, enumeration items, the log
//! categories and default experiment, and the HTML page. [`super::v2::xml`] and
//! [`super::v3::xml`] write the rest, each in its version's schema.

use std::fmt::Write;

use crate::fmi::logging::LOG_CATEGORIES;
use crate::fmi::model::{Causality, EnumType, ScalarVariable, VarType, Variability};
use crate::fmi::registry::ModelInfo;

/// SI decomposition of every unit a model may use: `(name, [(base unit, exponent)])`.
pub const UNITS: &[(&str, &[(&str, i32)])] = &[
    ("rad", &[("rad", 1)]),
    ("rad/s", &[("rad", 1), ("s", -1)]),
    ("rad/s2", &[("rad", 1), ("s", -2)]),
    ("N.m", &[("kg", 1), ("m", 2), ("s", -2)]),
    ("N.m.s", &[("kg", 1), ("m", 2), ("s", -1)]),
    ("J", &[("kg", 1), ("m", 2), ("s", -2)]),
    ("s", &[("s", 1)]),
    ("Hz", &[("s", -1)]),
    ("1/s", &[("s", -1)]),
    ("1/s2", &[("s", -2)]),
    ("kg", &[("kg", 1)]),
    ("m", &[("m", 1)]),
    ("kg.m2", &[("kg", 1), ("m", 2)]),
    ("m/s", &[("m", 1), ("s", -1)]),
    ("m/s2", &[("m", 1), ("s", -2)]),
];

/// Version of this generator, written as `generationTool`.
pub const GENERATION_TOOL: &str = concat!("astsmc-fmu ", env!("CARGO_PKG_VERSION"));

pub(crate) fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Shortest text that reads back as exactly `x`.
pub(crate) fn num(x: f64) -> String {
    format!("{x:?}")
}

pub(crate) fn causality(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
    }
}

pub(crate) fn variability(v: Variability) -> &'static str {
    match v {
        Variability::Constant => "constant",
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

/// The units used by `vars`, in declaration order, checked against [`UNITS`].
pub(crate) fn used_units(vars: &[ScalarVariable]) -> Result<Vec<&'static str>, String> {
    let mut used: Vec<&'static str> = Vec::new();
    for v in vars {
        if let Some(u) = v.unit {
            if !UNITS.iter().any(|(n, _)| *n == u) {
                return Err(format!(
                    "variable {} uses unit \"{u}\", which UNITS does not define",
                    v.name
                ));
            }
            if !used.contains(&u) {
                used.push(u);
            }
        }
    }
    Ok(used)
}

/// The `<Item>`s of an enumeration type at `indent`: values from 1 in the declaration's order
/// (both versions' schemas number them so).
pub(crate) fn enum_items(w: &mut String, e: &EnumType, indent: &str) {
    for (i, (n, d)) in e.items.iter().enumerate() {
        writeln!(
            w,
            "{indent}<Item name=\"{}\" value=\"{}\" description=\"{}\"/>",
            esc(n),
            i + 1,
            esc(d)
        )
        .unwrap();
    }
}

/// `<LogCategories>` (each description as `describe` words it for the version) and the
/// `<DefaultExperiment>` of the paper's runs, which both versions write alike.
pub(crate) fn log_categories_and_default_experiment(
    w: &mut String,
    describe: impl Fn(&str) -> String,
) {
    writeln!(w, "  <LogCategories>").unwrap();
    for (n, d) in LOG_CATEGORIES {
        writeln!(
            w,
            "    <Category name=\"{n}\" description=\"{}\"/>",
            esc(&describe(d))
        )
        .unwrap();
    }
    writeln!(w, "  </LogCategories>").unwrap();
    writeln!(
        w,
        r#"  <DefaultExperiment startTime="0.0" stopTime="20.0" stepSize="0.001"/>"#
    )
    .unwrap();
}

/// The documentation page with `face`, a paragraph on the FMI version of the FMU, after the
/// model's documentation.
pub(crate) fn documentation_page(m: &ModelInfo, face: &str) -> String {
    let mut h = String::new();
    let w = &mut h;
    writeln!(
        w,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{id}</title>\n<style>body{{font-family:sans-serif;max-width:60em;margin:2em auto;line-height:1.4}}table{{border-collapse:collapse}}td,th{{border:1px solid #bbb;padding:.2em .5em;text-align:left;vertical-align:top}}</style></head><body>",
        id = m.identifier
    )
    .unwrap();
    writeln!(
        w,
        "<h1>{}</h1>\n<p>{}</p>",
        m.identifier,
        esc(&m.description)
    )
    .unwrap();
    for para in m.documentation.split("\n\n") {
        writeln!(w, "<p>{}</p>", esc(para.trim())).unwrap();
    }
    writeln!(w, "<p>{face}</p>").unwrap();
    let variables = m.variables();
    for e in m.enums {
        writeln!(
            w,
            "<h2>Enumeration {}</h2>\n<p>{}</p>",
            esc(e.name),
            esc(e.description)
        )
        .unwrap();
        // Importers differ in how they take an enumeration (fmpy: the integer value only),
        // so say which variables use it and that the value is what to set.
        let users: Vec<&str> = variables
            .iter()
            .filter(|d| matches!(d.ty, VarType::Enumeration(t) if t.name == e.name))
            .map(|d| d.name.as_str())
            .collect();
        let codes: Vec<String> = users
            .iter()
            .map(|n| format!("<code>{}</code>", esc(n)))
            .collect();
        writeln!(
            w,
            "<p>Variables: {}. Set the integer value, e.g. <code>{}</code> = {} for {} (fmpy: <code>start_values={{'{}': {}}}</code>).</p>",
            codes.join(", "),
            esc(users.first().copied().unwrap_or("name")),
            e.items.len(),
            esc(e.items.last().map_or("", |x| x.0)),
            esc(users.first().copied().unwrap_or("name")),
            e.items.len()
        )
        .unwrap();
        writeln!(
            w,
            "<table><tr><th>value</th><th>item</th><th>meaning</th></tr>"
        )
        .unwrap();
        for (i, (n, d)) in e.items.iter().enumerate() {
            writeln!(
                w,
                "<tr><td>{}</td><td>{}</td><td>{}</td></tr>",
                i + 1,
                esc(n),
                esc(d)
            )
            .unwrap();
        }
        writeln!(w, "</table>").unwrap();
    }
    writeln!(w, "<h2>Variables</h2>\n<table><tr><th>name</th><th>causality</th><th>variability</th><th>type</th><th>start</th><th>unit</th><th>description</th></tr>").unwrap();
    for d in &variables {
        let ty = match d.ty {
            VarType::Real => "Real".to_string(),
            VarType::Integer => "Integer".to_string(),
            VarType::Boolean => "Boolean".to_string(),
            VarType::Enumeration(e) => e.name.to_string(),
        };
        let start = match (d.start, d.ty) {
            (None, _) => String::new(),
            (Some(s), VarType::Enumeration(e)) => {
                let i = s as usize;
                format!(
                    "{} ({})",
                    i,
                    e.items.get(i.wrapping_sub(1)).map_or("?", |x| x.0)
                )
            }
            (Some(s), VarType::Boolean) => (s != 0.0).to_string(),
            (Some(s), _) => num(s),
        };
        writeln!(
            w,
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&d.name),
            causality(d.causality),
            variability(d.variability),
            esc(&ty),
            esc(&start),
            esc(d.unit.unwrap_or("1")),
            esc(&d.description)
        )
        .unwrap();
    }
    writeln!(w, "</table>\n</body></html>").unwrap();
    h
}
