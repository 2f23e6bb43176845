//! The model registry, as the tests see it. Every use of `astsmc_fmu::models` and of a
//! model's variable list in the kit is in this file, so that a change of the registry's shape
//! is adapted here once.

use std::path::Path;

pub use tempfile::TempDir;

use astsmc_fmu::fmi::model::{Causality, ScalarVariable, VarType};
pub use astsmc_fmu::fmi::registry::ModelInfo;
use astsmc_fmu::fmi::v3::variables::Layout3;
pub use astsmc_fmu::models::ModelEntry;
use astsmc_fmu::models::{MODELS, REGISTRY, find_by_identifier};

/// A model whose variables the helpers below can list: a built-in [`ModelEntry`] or the
/// [`ModelInfo`] of any model (a robot's, built from its description).
pub trait Model {
    fn identifier(&self) -> &str;
    fn variables(&self) -> Vec<ScalarVariable>;
    fn guid(&self) -> String;
}

impl Model for ModelEntry {
    fn identifier(&self) -> &str {
        self.identifier
    }
    fn variables(&self) -> Vec<ScalarVariable> {
        ModelEntry::variables(self)
    }
    fn guid(&self) -> String {
        ModelEntry::guid(self).to_string()
    }
}

impl Model for ModelInfo {
    fn identifier(&self) -> &str {
        &self.identifier
    }
    fn variables(&self) -> Vec<ScalarVariable> {
        ModelInfo::variables(self)
    }
    fn guid(&self) -> String {
        ModelInfo::guid(self)
    }
}

/// A robot FMU's model as an instance builds it: family `family` (`robot-controller`,
/// `robot-trajectory`, `robot-arm`) with identifier `id` over the shipped description
/// `robots/<robot>/<robot>.dh`, staged in a resources folder of its own (returned, for the
/// `fmuResourceLocation` of an in-process instance; removed when the returned guard drops).
pub fn robot_model(robot: &str, family: &str, id: &str) -> (ModelInfo, TempDir) {
    let staged = tempfile::Builder::new()
        .prefix(&format!("astsmc-testkit-{robot}-{family}-"))
        .tempdir()
        .expect("a temporary folder");
    (stage_robot(robot, family, id, staged.path()), staged)
}

/// [`robot_model`], staged in the existing folder `dir` (its files overwritten): for a
/// process that keeps its models to the end, where no guard would be dropped. Processes may
/// stage the same folder at once (`cargo fuzz coverage` runs two of a target): each file is
/// replaced whole, so that a reader sees the old or the new text, never a part.
pub fn stage_robot(robot: &str, family: &str, id: &str, dir: &Path) -> ModelInfo {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let file = format!("{robot}.dh");
    let text = std::fs::read_to_string(root.join("robots").join(robot).join(&file))
        .unwrap_or_else(|e| panic!("robots/{robot}/{file}: {e}"));
    replace_whole(&dir.join(&file), &text);
    replace_whole(
        &dir.join(astsmc_fmu::fmi::registry::MANIFEST),
        &format!("family = {family}\nidentifier = {id}\nrobot = {file}\n"),
    );
    REGISTRY
        .load_described(dir)
        .unwrap_or_else(|e| panic!("{robot} {family}: {e}"))
        .info
}

/// Writes `text` to a file of this process beside `path` and renames it over `path` (a rename
/// within a folder replaces the file at once).
fn replace_whole(path: &Path, text: &str) {
    let mut own = path.as_os_str().to_owned();
    own.push(format!(".{}.tmp", std::process::id()));
    std::fs::write(&own, text).expect("writable");
    std::fs::rename(&own, path).expect("a rename within the folder");
}

/// The shipped models (those `build-fmu.sh` packages into `dist/`).
pub fn models() -> &'static [ModelEntry] {
    &MODELS
}

/// The model called `id` (shipped or not); panics (fails the test) if there is none.
pub fn model(id: &str) -> &'static ModelEntry {
    find_by_identifier(id).unwrap_or_else(|| panic!("no model {id}"))
}

/// Value references of `m`'s variables for which `f` holds, in declaration order.
pub fn vrs_where(m: &impl Model, f: impl Fn(&ScalarVariable) -> bool) -> Vec<u32> {
    m.variables()
        .iter()
        .enumerate()
        .filter(|(_, d)| f(d))
        .map(|(i, _)| i as u32)
        .collect()
}

/// Value references of `m`'s Real variables with `causality`.
pub fn reals(m: &impl Model, causality: Causality) -> Vec<u32> {
    vrs_where(m, |d| d.causality == causality && d.ty == VarType::Real)
}

/// The value reference of the variable called `name`; panics if `m` has none.
pub fn vr_of(m: &impl Model, name: &str) -> u32 {
    m.variables()
        .iter()
        .position(|d| d.name == name)
        .unwrap_or_else(|| panic!("{} has no variable {name}", m.identifier())) as u32
}

/// The scalar variable behind value reference `vr`.
pub fn var(m: &impl Model, vr: u32) -> ScalarVariable {
    m.variables()
        .into_iter()
        .nth(vr as usize)
        .unwrap_or_else(|| panic!("{} has no value reference {vr}", m.identifier()))
}

/// The names of the variables `vrs`.
pub fn names(m: &impl Model, vrs: &[u32]) -> Vec<String> {
    let variables = m.variables();
    vrs.iter()
        .map(|&v| variables[v as usize].name.clone())
        .collect()
}

/// The number of value references `m` declares (one past the largest).
pub fn n_vrs(m: &impl Model) -> u32 {
    m.variables().len() as u32
}

/// The FMI 3 variables of `m` (arrays whole) and their value references.
pub fn layout3(m: &ModelEntry) -> Layout3 {
    Layout3::new(m.declarations).unwrap_or_else(|e| panic!("{}: {e}", m.identifier))
}

/// The FMI 3 Float64 variables of `m` of `causality`: their value references and their
/// number of values (arrays count each element).
pub fn float64s3(m: &ModelEntry, causality: Causality) -> (Vec<u32>, usize) {
    let l = layout3(m);
    let vars: Vec<_> = l
        .with_causality(causality)
        .filter(|v| v.decl.ty == VarType::Real)
        .collect();
    (
        vars.iter().map(|v| v.vr).collect(),
        vars.iter().map(|v| v.count).sum(),
    )
}

/// The FMI 3 value reference of the variable called `name` (an array by its own name, `q`);
/// panics if `m` has none.
pub fn vr3_of(m: &ModelEntry, name: &str) -> u32 {
    let l = layout3(m);
    match name {
        "time" => l.time_vr,
        _ => {
            l.variables
                .iter()
                .find(|v| v.name() == name)
                .unwrap_or_else(|| panic!("{} has no FMI 3 variable {name}", m.identifier))
                .vr
        }
    }
}
