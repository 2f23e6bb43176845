//! Described models (built from the FMU's `resources/` at instantiation) get the FMI 3 face for
//! free: the same `Registry::resolve` path, with FMI 3's `resourcePath` (a plain path with a
//! trailing separator) in place of FMI 2's `file:` URI, and the XML from the `ModelInfo` with
//! its start overrides. A small fake family stands in for the robots: its resources name a
//! file with two gains and a sample period, which override the declaration's start values.

use std::ffi::CString;
use std::path::Path;

use astsmc_fmu::fmi::codec::{StateReader, StateWriter};
use astsmc_fmu::fmi::host::Host;
use astsmc_fmu::fmi::model::{Diagnostics, FmuModel, ModelResult, VarDecl};
use astsmc_fmu::fmi::registry::{
    Described, Family, MANIFEST, Manifest, ModelInfo, Registry, Resources,
};
use astsmc_fmu::fmi::v3::ffi::{
    fmi3DoStep, fmi3EnterInitializationMode, fmi3ExitInitializationMode, fmi3FreeInstance,
    fmi3GetFloat64, fmi3GetIntervalDecimal, fmi3SetFloat64, instantiate_co_simulation,
};
use astsmc_fmu::fmi::v3::xml::model_description;
use astsmc_fmu::fmi::values::Values;
use astsmc_testkit::{Recorder, Sink, TempDir, logger3};
use fmi_sys::fmi3::*;

astsmc_fmu::declare_variables! {
    pub struct Var: VARIABLES {
        U[2] => dimensionless_input("u", 0.0, "Input {i}"),
        Y[2] => dimensionless_output("y", "gain[{i}] u[{i}] at the last sample").clocked(),
        Gain[2] => dimensionless_parameter("gain", 1.0, "Gain {i}"),
        Ts => parameter("ts", 1e-3, "s", "Sample period").sample_period(),
    }
}

/// y = gain u, sampled (every sample in a step takes the inputs held).
#[derive(Clone)]
struct Gain;

impl FmuModel for Gain {
    const IDENTIFIER: &'static str = "GainArm";
    const DESCRIPTION: &'static str = "y = gain u";
    const DOCUMENTATION: &'static str = "";
    const VARIABLES: &'static [VarDecl] = VARIABLES;
    fn new(_: &Values) -> Self {
        Gain
    }
    fn initialize(&mut self, _: f64, _: &mut Values, _: &mut dyn Diagnostics) -> ModelResult {
        Ok(())
    }
    fn update_outputs(&mut self, _: f64, v: &mut Values) {
        let (u, g) = (v.get_array(Var::U), v.get_array(Var::Gain));
        v.set_array(Var::Y, &[g[0] * u[0], g[1] * u[1]]);
    }
    fn do_step(&mut self, _: f64, _: f64, _: &mut Values) -> ModelResult {
        Ok(())
    }
    fn save_state(&self, _: &mut StateWriter) {}
    fn load_state(&mut self, _: &mut StateReader) -> ModelResult {
        Ok(())
    }
}

/// Reads `gains = FILE` (three numbers: gain[1], gain[2], ts) from the resources.
fn load(res: &Resources) -> Result<Described, String> {
    let (name, text) = res.file("gains")?;
    let x: Vec<f64> = text
        .split_whitespace()
        .map(|w| {
            w.parse()
                .map_err(|_| format!("{name}: `{w}` is not a number"))
        })
        .collect::<Result<_, _>>()?;
    let [g1, g2, ts] = x[..] else {
        return Err(format!("{name}: expected three numbers"));
    };
    let info = ModelInfo {
        identifier: Gain::IDENTIFIER.into(),
        description: Gain::DESCRIPTION.into(),
        documentation: String::new(),
        declarations: VARIABLES,
        start_overrides: vec![
            (Var::Gain.element(1).index(), g1),
            (Var::Gain.element(2).index(), g2),
            (Var::Ts.index(), ts),
        ],
        enums: &[],
        fingerprint: format!("{name}:{text}"),
        element_labels: Vec::new(),
    };
    let values = info.start_values();
    Ok(Described {
        host: Box::new(Host::from_parts(Gain::new(&values), values)),
        info,
    })
}

static FAMILIES: [Family; 1] = [Family {
    name: "gain-test",
    load,
}];

static REGISTRY: Registry = Registry {
    shipped: &[],
    unshipped: &[],
    families: &FAMILIES,
};

/// A resources folder of the fake family (removed when the guard drops).
fn resources(gains: &str) -> TempDir {
    let staged = tempfile::Builder::new()
        .prefix("astsmc-fmi3-described-")
        .tempdir()
        .unwrap();
    let dir = staged.path();
    let m = Manifest::new(&[
        ("family", "gain-test"),
        ("identifier", "GainArm"),
        ("gains", "gains.txt"),
    ]);
    std::fs::write(dir.join(MANIFEST), m.to_text()).unwrap();
    std::fs::write(dir.join("gains.txt"), gains).unwrap();
    staged
}

/// An instance of the fake family; `dir: None` passes no resourcePath (null).
fn instantiate(sink: &Sink<Recorder>, token: &str, dir: Option<&Path>) -> fmi3Instance {
    let token = CString::new(token).unwrap();
    // FMI 3's form: a plain path with a trailing separator.
    let path = dir.map(|d| CString::new(format!("{}/", d.display())).unwrap());
    instantiate_co_simulation(
        &REGISTRY,
        c"described".as_ptr(),
        token.as_ptr(),
        path.as_ref().map_or(std::ptr::null(), |p| p.as_ptr()),
        false,
        false,
        false,
        false,
        std::ptr::null(),
        0,
        sink.env(),
        logger3::<Recorder>(),
        None,
    )
}

/// The last message logged to `sink`, or "".
fn last_message(sink: &Sink<Recorder>) -> String {
    sink.records()
        .last()
        .and_then(|r| r.message.clone())
        .unwrap_or_default()
}

#[test]
fn a_described_model_gets_its_fmi3_xml_and_instance_from_its_resources() {
    let staged = resources("2.0 -3.0 0.002");
    let dir = staged.path();
    let d = REGISTRY.load_described(dir).unwrap();
    let token = d.info.guid();
    let xml = model_description(&d.info).unwrap();
    assert!(xml.contains(&format!("instantiationToken=\"{token}\"")));
    assert!(xml.contains(r#"name="gain" valueReference="4""#));
    assert!(xml.contains(r#"start="2.0 -3.0""#), "the overridden gains");
    assert!(
        xml.contains(r#"intervalDecimal="0.002""#),
        "the overridden period"
    );

    // Both faces resolve the model through the registry, each with its importers' location.
    let uri = format!("file://{}/", dir.display());
    assert_eq!(REGISTRY.resolve(&token, Some(&uri)).unwrap().info, d.info);
    assert_eq!(
        REGISTRY.resolve_path(&token, Some(dir)).unwrap().info,
        d.info
    );

    let sink = Sink::new(Recorder::default());
    let c = instantiate(&sink, &token, Some(dir));
    assert!(!c.is_null(), "{:?}", sink.records());
    assert_eq!(
        fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0),
        0
    );
    let mut interval = [0.0];
    let mut q = [0 as fmi3IntervalQualifier];
    assert_eq!(
        fmi3GetIntervalDecimal(c, &8, 1, interval.as_mut_ptr(), q.as_mut_ptr()),
        0
    );
    assert_eq!(interval, [0.002]);
    assert_eq!(q, [fmi3IntervalQualifier_fmi3IntervalUnchanged]);
    assert_eq!(fmi3ExitInitializationMode(c), 0);
    let u = [1.5, 2.0];
    assert_eq!(fmi3SetFloat64(c, &0, 1, u.as_ptr(), 2), 0);
    let (mut ev, mut term, mut early, mut last) = (false, false, false, 0.0);
    assert_eq!(
        fmi3DoStep(
            c, 0.0, 0.002, true, &mut ev, &mut term, &mut early, &mut last
        ),
        0
    );
    let mut y = [0.0; 2];
    assert_eq!(fmi3GetFloat64(c, &2, 1, y.as_mut_ptr(), 2), 0);
    assert_eq!(y, [3.0, -6.0]);
    fmi3FreeInstance(c);
}

#[test]
fn resources_edited_after_packaging_are_refused_with_the_reason() {
    let staged = resources("2.0 -3.0 0.002");
    let dir = staged.path();
    let token = REGISTRY.load_described(dir).unwrap().info.guid();
    std::fs::write(dir.join("gains.txt"), "2.0 -3.5 0.002").unwrap();
    let sink = Sink::new(Recorder::default());
    assert!(instantiate(&sink, &token, Some(dir)).is_null());
    let m = last_message(&sink);
    assert!(m.contains("were changed after the FMU was built"), "{m}");
    assert_eq!(sink.records().last().unwrap().status, fmi3Status_fmi3Error);

    // No resourcePath: the reason names it.
    let sink = Sink::new(Recorder::default());
    let c = instantiate(&sink, &token, None);
    assert!(c.is_null());
    let m = last_message(&sink);
    assert!(m.contains("no resourcePath was given"), "{m}");
}
