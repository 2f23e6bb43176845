//! The FMI 3.0 `modelDescription.xml`, `terminalsAndIcons/terminalsAndIcons.xml` and
//! documentation page, generated from the same declarations as FMI 2's (see [`crate::fmi::v2::xml`]),
//! with the variables as [`crate::fmi::v3::variables`] maps them.

use std::fmt::Write;

use crate::fmi::capabilities::CAPABILITIES3;
use crate::fmi::model::{Bus, Causality, ScalarVariable, VarType, Variability};
use crate::fmi::registry::ModelInfo;
use crate::fmi::v3::variables::{
    CLOCK_NAME, Layout3, Variable3, description3, starts3, type_name3,
};
use crate::fmi::xml::{
    GENERATION_TOOL, UNITS, causality, documentation_page, enum_items, esc,
    log_categories_and_default_experiment, num, used_units,
};

/// The start attribute's text of one element value.
fn value_text(ty: VarType, x: f64) -> String {
    match ty {
        VarType::Real => num(x),
        VarType::Boolean => (x != 0.0).to_string(),
        VarType::Integer | VarType::Enumeration(_) => format!("{}", x as i64),
    }
}

/// The `<Float64 .../>` (or other type) element of one variable.
fn variable_element(
    v: &Variable3,
    vars: &[ScalarVariable],
    clock_vr: Option<u32>,
    labels: &[String],
) -> Result<String, String> {
    let d = v.decl;
    let description = description3(d, labels);
    if description.is_empty() {
        return Err(format!("variable {} has no description", d.name));
    }
    let tag = match d.ty {
        VarType::Enumeration(_) => "Enumeration",
        ty => type_name3(ty),
    };
    // Clocked variables change only at the clock's activations: discrete.
    let variability = match (v.clocked, d.variability) {
        (true, _) => "discrete",
        (false, Variability::Constant) => "constant",
        (false, Variability::Fixed) => "fixed",
        (false, Variability::Tunable) => "tunable",
        (false, Variability::Discrete) => "discrete",
        (false, Variability::Continuous) => "continuous",
    };
    let mut a = format!(
        "name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{}\" variability=\"{variability}\"",
        esc(d.name),
        v.vr,
        esc(&description),
        causality(d.causality)
    );
    match d.causality {
        Causality::Parameter => a.push_str(" initial=\"exact\""),
        Causality::Output | Causality::Local => a.push_str(" initial=\"calculated\""),
        Causality::Input => {}
    }
    if let (true, Some(c)) = (v.clocked, clock_vr) {
        write!(a, " clocks=\"{c}\"").unwrap();
    }
    // The unit comes with a declared type named after it (see `model_description`).
    match (d.ty, d.unit) {
        (VarType::Enumeration(e), _) => write!(a, " declaredType=\"{}\"", esc(e.name)).unwrap(),
        (_, Some(u)) => write!(a, " declaredType=\"{}\"", esc(u)).unwrap(),
        _ => {}
    }
    let bound = |x: f64| match d.ty {
        VarType::Real => num(x),
        _ => format!("{}", x as i64),
    };
    if let Some(m) = d.min {
        write!(a, " min=\"{}\"", bound(m)).unwrap();
    }
    if let Some(m) = d.max {
        write!(a, " max=\"{}\"", bound(m)).unwrap();
    }
    if let Some(starts) = starts3(v, vars) {
        let text: Vec<String> = starts.iter().map(|&x| value_text(d.ty, x)).collect();
        write!(a, " start=\"{}\"", text.join(" ")).unwrap();
    }
    Ok(if v.is_array() {
        format!(
            "<{tag} {a}>\n      <Dimension start=\"{}\"/>\n    </{tag}>",
            v.count
        )
    } else {
        format!("<{tag} {a}/>")
    })
}

/// The complete FMI 3.0 `modelDescription.xml` of a model (start values with the model's
/// overrides; the `instantiationToken` is the model's GUID, the same as FMI 2's).
pub fn model_description(m: &ModelInfo) -> Result<String, String> {
    let layout = Layout3::new(m.declarations)?;
    let vars = m.variables();
    let guid = m.guid();
    let mut x = String::new();
    let w = &mut x;
    writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#).unwrap();
    writeln!(
        w,
        r#"<fmiModelDescription fmiVersion="3.0" modelName="{id}" instantiationToken="{guid}" description="{desc}" generationTool="{tool}" version="{ver}" variableNamingConvention="structured">"#,
        id = m.identifier,
        desc = esc(&m.description),
        tool = GENERATION_TOOL,
        ver = env!("CARGO_PKG_VERSION"),
    )
    .unwrap();
    let continuous = m.declarations.iter().any(|d| d.derivative.is_some());
    if continuous {
        writeln!(
            w,
            "  {}",
            CAPABILITIES3.model_exchange_element(&m.identifier)
        )
        .unwrap();
    }
    writeln!(
        w,
        "  {}",
        CAPABILITIES3.co_simulation_element(&m.identifier, layout.clock.is_some(), continuous)
    )
    .unwrap();

    let mut units = used_units(&vars)?;
    if !units.contains(&"s") {
        units.push("s"); // the unit of time
    }
    writeln!(w, "  <UnitDefinitions>").unwrap();
    for u in &units {
        let (_, base) = UNITS.iter().find(|(n, _)| n == u).expect("checked");
        let attrs: String = base.iter().map(|(b, e)| format!(" {b}=\"{e}\"")).collect();
        writeln!(w, "    <Unit name=\"{}\"><BaseUnit{attrs}/></Unit>", esc(u)).unwrap();
    }
    writeln!(w, "  </UnitDefinitions>").unwrap();

    for v in &layout.variables {
        if let VarType::Enumeration(e) = v.decl.ty
            && !m.enums.iter().any(|k| std::ptr::eq(*k, e))
        {
            return Err(format!(
                "variable {} uses enumeration {}, which the model's ENUMS does not list",
                v.name(),
                e.name
            ));
        }
    }
    // Units are given by a Float64 type per unit rather than by a variable's `unit`
    // attribute: both are FMI 3.0, and importers that read only declared types (the `fmi`
    // crate) then read every variable.
    writeln!(w, "  <TypeDefinitions>").unwrap();
    for u in &units {
        writeln!(
            w,
            "    <Float64Type name=\"{}\" unit=\"{}\"/>",
            esc(u),
            esc(u)
        )
        .unwrap();
    }
    {
        for e in m.enums {
            writeln!(
                w,
                "    <EnumerationType name=\"{}\" description=\"{}\">",
                esc(e.name),
                esc(e.description)
            )
            .unwrap();
            enum_items(w, e, "      ");
            writeln!(w, "    </EnumerationType>").unwrap();
        }
    }
    writeln!(w, "  </TypeDefinitions>").unwrap();

    log_categories_and_default_experiment(w, |d| d.replace("fmi2", "fmi3"));

    writeln!(w, "  <ModelVariables>").unwrap();
    writeln!(
        w,
        "    <Float64 name=\"time\" valueReference=\"{}\" description=\"Simulation time\" causality=\"independent\" variability=\"continuous\" declaredType=\"s\"/>",
        layout.time_vr
    )
    .unwrap();
    let clock_vr = layout.clock.map(|c| c.vr);
    if let Some(c) = layout.clock {
        let period = &vars[c.period_index];
        let interval = period.start.expect("a parameter has a start value");
        writeln!(
            w,
            "    <Clock name=\"{CLOCK_NAME}\" valueReference=\"{}\" description=\"{}\" causality=\"input\" intervalVariability=\"constant\" intervalDecimal=\"{}\"/>",
            c.vr,
            esc(&format!(
                "Sample instants startTime + k {} of the model (interval: the start value of {}, s); activate it at each one under eventModeUsed",
                period.name, period.name
            )),
            num(interval)
        )
        .unwrap();
    }
    // The FMI 3 value reference of the variable holding value index `i`.
    let vr_of = |i: usize| layout.owner_of(i).expect("a value index").vr;
    for v in &layout.variables {
        let mut element = variable_element(v, &vars, clock_vr, &m.element_labels)?;
        if let Some(der) = v.decl.derivative {
            // The state's value reference, after the type's other attributes.
            let at = element.find(" declaredType=").unwrap_or_else(|| {
                element.find('>').expect("an element") - usize::from(!v.is_array())
            });
            element.insert_str(at, &format!(" derivative=\"{}\"", vr_of(der.of)));
        }
        writeln!(w, "    {element}").unwrap();
    }
    writeln!(w, "  </ModelVariables>").unwrap();

    let inputs: Vec<String> = layout
        .with_causality(Causality::Input)
        .map(|v| v.vr.to_string())
        .collect();
    // The continuous states (Model Exchange's knowns besides the inputs), in order.
    let mut states: Vec<u32> = layout
        .variables
        .iter()
        .filter_map(|v| v.decl.derivative.map(|d| vr_of(d.of)))
        .collect();
    states.sort_unstable();
    let line = |w: &mut String, tag: &str, vr: u32, deps: &[String], kind: &str| {
        let kinds = vec![kind; deps.len()].join(" ");
        writeln!(
            w,
            "    <{tag} valueReference=\"{vr}\" dependencies=\"{}\" dependenciesKind=\"{kinds}\"/>",
            deps.join(" ")
        )
        .unwrap();
    };
    let input_vrs: Vec<u32> = layout
        .with_causality(Causality::Input)
        .map(|v| v.vr)
        .collect();
    writeln!(w, "  <ModelStructure>").unwrap();
    for v in layout.with_causality(Causality::Output) {
        // An output that is a state is that state (factor 1); the others depend on the
        // states (Model Exchange; conservatively all of them) and on the inputs only with
        // direct feedthrough.
        if states.contains(&v.vr) {
            line(w, "Output", v.vr, &[v.vr.to_string()], "constant");
            continue;
        }
        let mut deps: Vec<String> = Vec::new();
        if let (true, Some(c)) = (v.clocked, clock_vr) {
            deps.push(c.to_string());
        }
        let mut known: Vec<u32> = states.clone();
        if v.decl.depends_on_inputs {
            known.extend(&input_vrs);
        }
        known.sort_unstable();
        deps.extend(known.iter().map(|k| k.to_string()));
        line(w, "Output", v.vr, &deps, "dependent");
    }
    // A derivative equal to a state depends on it alone, with factor 1; the others on every
    // state and input.
    for v in layout
        .variables
        .iter()
        .filter(|v| v.decl.derivative.is_some())
    {
        match v.decl.derivative.and_then(|d| d.equals) {
            Some(i) => line(
                w,
                "ContinuousStateDerivative",
                v.vr,
                &[vr_of(i).to_string()],
                "constant",
            ),
            None => {
                let mut known: Vec<u32> = states.clone();
                known.extend(&input_vrs);
                known.sort_unstable();
                let deps: Vec<String> = known.iter().map(|k| k.to_string()).collect();
                line(w, "ContinuousStateDerivative", v.vr, &deps, "dependent");
            }
        }
    }
    // Clocked variables are initialized at the clock's first activation, not listed here.
    // At initialization the knowns are the inputs and the parameters (initial="exact"): an
    // output depends on the parameters (conservatively all of them) and on the inputs only
    // with direct feedthrough (without the attribute, on every known).
    let parameters: Vec<String> = layout
        .with_causality(Causality::Parameter)
        .map(|v| v.vr.to_string())
        .collect();
    // A derivative depends on the parameters and, unless it equals a state, on the inputs.
    for v in layout.variables.iter().filter(|v| {
        !v.clocked && (v.decl.causality == Causality::Output || v.decl.derivative.is_some())
    }) {
        let with_inputs = match v.decl.derivative {
            Some(d) => d.equals.is_none(),
            None => v.decl.depends_on_inputs,
        };
        let mut deps = parameters.clone();
        if with_inputs {
            deps.extend(inputs.iter().cloned());
        }
        line(w, "InitialUnknown", v.vr, &deps, "dependent");
    }
    writeln!(w, "  </ModelStructure>").unwrap();
    writeln!(w, "</fmiModelDescription>").unwrap();
    Ok(x)
}

/// The buses of a model, in the order of their first member, with their members.
pub fn buses(m: &ModelInfo) -> Vec<(&'static Bus, Vec<&'static str>)> {
    let mut out: Vec<(&'static Bus, Vec<&'static str>)> = Vec::new();
    for d in m.declarations {
        if let Some(b) = d.bus {
            match out.iter_mut().find(|(k, _)| std::ptr::eq(*k, b)) {
                Some((_, members)) => members.push(d.name),
                None => out.push((b, vec![d.name])),
            }
        }
    }
    out
}

/// `terminalsAndIcons/terminalsAndIcons.xml`: one terminal per signal bus, members matched by
/// name (`matchingRule="bus"`), so that a tool connects a bus of one FMU to the bus of the same
/// kind of another at once.
pub fn terminals_and_icons(m: &ModelInfo) -> String {
    let mut x = String::new();
    let w = &mut x;
    writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#).unwrap();
    let buses = buses(m);
    if buses.is_empty() {
        writeln!(w, r#"<fmiTerminalsAndIcons fmiVersion="3.0"/>"#).unwrap();
        return x;
    }
    writeln!(w, r#"<fmiTerminalsAndIcons fmiVersion="3.0">"#).unwrap();
    writeln!(w, "  <Terminals>").unwrap();
    for (bus, members) in buses {
        writeln!(
            w,
            "    <Terminal name=\"{}\" matchingRule=\"bus\" terminalKind=\"_astsmc_{}\" description=\"{}\">",
            esc(bus.name),
            esc(bus.name),
            esc(bus.description)
        )
        .unwrap();
        for name in members {
            writeln!(
                w,
                "      <TerminalMemberVariable variableName=\"{n}\" memberName=\"{n}\" variableKind=\"signal\"/>",
                n = esc(name)
            )
            .unwrap();
        }
        writeln!(w, "    </Terminal>").unwrap();
    }
    writeln!(w, "  </Terminals>").unwrap();
    writeln!(w, "</fmiTerminalsAndIcons>").unwrap();
    x
}

/// `documentation/index.html` of the FMI 3.0 FMU: the FMI 2 page with the FMI 3 facts (the
/// variables table names the values as FMI 2 does; FMI 3 addresses an array whole).
pub fn documentation_html(m: &ModelInfo) -> String {
    documentation_page(
        m,
        &format!(
            "FMI 3.0 {}. instantiationToken <code>{}</code> (the GUID of the FMI 2.0 \
             FMU of the same model). An array <code>q[1]</code> ... <code>q[n]</code> below is \
             the one FMI 3 variable <code>q</code>, at the value reference of <code>q[1]</code>. \
             Generated by {GENERATION_TOOL}.",
            if m.declarations.iter().any(|d| d.derivative.is_some()) {
                "Co-Simulation and Model Exchange"
            } else {
                "Co-Simulation"
            },
            m.guid()
        ),
    )
}

#[cfg(test)]
// The handles of the test tables are not all read: the tests check the value references.
#[allow(dead_code)]
mod tests {
    use super::*;
    use crate::fmi::model::EnumType;

    static MODE: EnumType = EnumType {
        name: "Mode",
        description: "Mode",
        items: &[("a", "A"), ("b", "B")],
    };
    static STATES: Bus = Bus {
        name: "states",
        description: "States",
    };

    crate::declare_variables! {
        struct Var: VARIABLES {
            Q[2] => input("q", 0.0, "rad", "Angle of joint {i}").on_bus(&STATES),
            Tau[2] => output("tau", "N.m", "Torque of joint {i}").feedthrough().clocked(),
            Ok => boolean_output("ok", "Fine"),
            Sel => enumeration_parameter("sel", &MODE, 1, "Selector"),
            Gains[2] => dimensionless_parameter("gains", 0.0, "Gain {i}").start_each(&[1.5, 2.5]),
            Ts => parameter("ts", 1e-3, "s", "Sample period").sample_period(),
        }
    }

    static ENUMS: [&EnumType; 1] = [&MODE];

    fn info(overrides: Vec<(usize, f64)>) -> ModelInfo {
        ModelInfo {
            identifier: "M".into(),
            description: "A model".into(),
            documentation: String::new(),
            declarations: VARIABLES,
            start_overrides: overrides,
            enums: &ENUMS,
            fingerprint: String::new(),
            element_labels: Vec::new(),
        }
    }

    #[test]
    fn arrays_are_one_variable_with_a_dimension_and_their_starts() {
        let x = model_description(&info(vec![(7, 3.5), (8, 2e-3)])).unwrap();
        assert!(x.contains(r#"<Float64 name="q" valueReference="0" description="Angle of joint i" causality="input" variability="continuous" declaredType="rad" start="0.0 0.0">"#), "{x}");
        assert!(x.contains(r#"<Dimension start="2"/>"#));
        assert!(x.contains(r#"name="gains" valueReference="6""#));
        assert!(x.contains(r#"start="1.5 3.5""#), "the override of gains[2]");
        assert!(x.contains(r#"<Enumeration name="sel" valueReference="5" description="Selector" causality="parameter" variability="fixed" initial="exact" declaredType="Mode" start="2"/>"#), "{x}");
        assert!(x.contains(r#"<EnumerationType name="Mode""#));
        assert!(x.contains(r#"<Float64Type name="N.m" unit="N.m"/>"#));
        assert!(x.contains(r#"<Boolean name="ok" valueReference="4""#));
        // time at n = 9, the clock at n + 1, interval the overridden start of ts.
        assert!(x.contains(r#"<Float64 name="time" valueReference="9""#));
        assert!(x.contains(r#"<Clock name="sample_clock" valueReference="10""#));
        assert!(x.contains(r#"intervalVariability="constant" intervalDecimal="0.002""#));
        assert!(x.contains(r#"name="tau" valueReference="2" description="Torque of joint i" causality="output" variability="discrete" initial="calculated" clocks="10""#), "{x}");
        assert!(x.contains(r#"<Output valueReference="2" dependencies="10 0" dependenciesKind="dependent dependent"/>"#));
        assert!(x.contains(r#"<Output valueReference="4" dependencies="" dependenciesKind=""/>"#));
        // ok (4) has no feedthrough: the parameters sel, gains and ts, not the input q.
        assert!(
            x.contains(r#"<InitialUnknown valueReference="4" dependencies="5 6 8" dependenciesKind="dependent dependent dependent"/>"#),
            "{x}"
        );
        assert!(!x.contains(r#"<InitialUnknown valueReference="2""#));
        assert!(x.contains(r#"hasEventMode="true""#));
    }

    #[test]
    fn each_bus_is_a_terminal_of_its_members() {
        let t = terminals_and_icons(&info(vec![]));
        assert!(t.contains(r#"<Terminal name="states" matchingRule="bus" terminalKind="_astsmc_states" description="States">"#));
        assert!(t.contains(
            r#"<TerminalMemberVariable variableName="q" memberName="q" variableKind="signal"/>"#
        ));
        assert_eq!(t.matches("<Terminal ").count(), 1);
    }
}
