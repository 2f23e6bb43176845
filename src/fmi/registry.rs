//! The models a binary serves, as the layer sees them: handed over by the crate that declares
//! them (see [`export_fmi2!`](crate::export_fmi2)), never imported from it.
//!
//! Two kinds of model:
//! - a *built-in* model ([`ModelEntry`]) is fixed at compile time and picked by its GUID;
//! - a *described* model belongs to a [`Family`] and is built at instantiation from files the
//!   FMU carries in `resources/` (a robot description, say): the folder holds a manifest
//!   ([`MANIFEST`]) naming the family, and the family's loader builds the model from it. Its
//!   GUID covers the files it read, so an FMU whose resources were edited after packaging is
//!   refused instead of simulating another model than its `modelDescription.xml` declares.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use super::codec::Fnv1a64;
use super::host::{Host, ModelHost};
use super::model::{EnumType, FmuModel, ScalarVariable, VarDecl, scalar_variables};
use super::values::Values;

/// What the XML, the GUID and an instance know of one model.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelInfo {
    pub identifier: String,
    /// One line for `modelDescription.xml`'s `description`.
    pub description: String,
    /// Longer text for `documentation/index.html`.
    pub documentation: String,
    /// The declarations, scalars and arrays (see [`declare_variables!`](crate::declare_variables)).
    pub declarations: &'static [VarDecl],
    /// Start values, by value reference, that replace the declarations' (a described model's
    /// defaults, such as torque limits from the robot's effort limits).
    pub start_overrides: Vec<(usize, f64)>,
    pub enums: &'static [&'static EnumType],
    /// What else the GUID covers: the content of the files a described model was built from;
    /// empty for a built-in model.
    pub fingerprint: String,
    /// Names of the elements of the arrays as long as this list (a robot's joints): in such
    /// an array's description `{i}` reads as the element's name (`q[3]`: "angle of joint
    /// panda_joint3"); FMI 3, which declares an array as one variable, lists them. Empty:
    /// `{i}` is the element's index.
    pub element_labels: Vec<String>,
}

/// Length of a GUID as written: `{8-4-4-4-12}` hex digits with dashes and braces.
const GUID_LEN: usize = 38;

/// Bumped when the layer changes what a GUID must cover (capabilities, state format).
const LAYER_REVISION: &str = "astsmc-fmi2-layer-1";

impl ModelInfo {
    /// The FMI 2 scalar variables, in value-reference order, with their start values.
    pub fn variables(&self) -> Vec<ScalarVariable> {
        let mut vars = scalar_variables(self.declarations);
        let mut vr = 0;
        for d in self.declarations {
            for k in 0..d.element_count() {
                let v = &mut vars[vr];
                if d.labelled_by(&self.element_labels) {
                    d.element_into_labelled(k, v, &self.element_labels);
                }
                if let Some(x) = self.start_override(vr) {
                    v.start = Some(x);
                }
                vr += 1;
            }
        }
        vars
    }

    /// The start value that replaces the declaration's for value reference `vr`, if any (the
    /// last given wins, as in `start_values`): what the XML and the GUID show.
    fn start_override(&self, vr: usize) -> Option<f64> {
        self.start_overrides
            .iter()
            .rev()
            .find(|o| o.0 == vr)
            .map(|o| o.1)
    }

    /// The variable store at the start values (overrides applied).
    pub fn start_values(&self) -> Values {
        let mut values = Values::from_start(self.declarations);
        for &(vr, x) in &self.start_overrides {
            if vr < values.len() {
                values.set_raw(vr, x);
            }
        }
        values
    }

    /// The model's GUID: a hash of everything its modelDescription declares (and, for a
    /// described model, of the files it was built from), so it is fixed for a model and
    /// changes whenever its variables or its description change.
    pub fn guid(&self) -> String {
        use std::fmt::Write;
        // Streamed into the hash, one reused variable at a time: a fresh instance of a
        // described model computes it, and building the text (tens of kB for a 7-joint arm)
        // was most of what fmi2Instantiate cost.
        let mut h = Fnv1a64::default();
        let mut scratch: Option<ScalarVariable> = None;
        // Writing to the hasher cannot fail.
        let _ = write!(h, "{LAYER_REVISION}|{}|", self.identifier);
        let mut vr = 0;
        for d in self.declarations {
            for k in 0..d.element_count() {
                let v = match &mut scratch {
                    Some(v) => v,
                    None => scratch.insert(d.element(k)),
                };
                d.element_into_labelled(k, v, &self.element_labels);
                if let Some(x) = self.start_override(vr) {
                    v.start = Some(x);
                }
                let _ = v.write_guid_text(&mut h);
                h.write_bytes(b"|");
                vr += 1;
            }
        }
        for e in self.enums {
            let _ = write!(h, "{e:?}|");
        }
        // Built-in models hash exactly what they always have, so their GUIDs are unchanged.
        if !self.fingerprint.is_empty() {
            h.write_bytes(b"described|");
            h.write_bytes(self.fingerprint.as_bytes());
        }
        let a = h.0;
        // The second half hashes the same text followed by `#`.
        h.write_bytes(b"#");
        let b = h.0;
        format!(
            "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
            a >> 32,
            (a >> 16) & 0xffff,
            a & 0xffff,
            b >> 48,
            b & 0xffff_ffff_ffff
        )
    }
}

/// A built-in model: what the layer needs to know of it, without its type.
pub struct ModelEntry {
    pub identifier: &'static str,
    pub description: &'static str,
    pub documentation: &'static str,
    /// The declarations, scalars and arrays (see [`declare_variables!`](crate::declare_variables)).
    pub declarations: &'static [VarDecl],
    pub enums: &'static [&'static EnumType],
    pub new_host: fn() -> Box<dyn ModelHost>,
    /// The GUID, worked out once: every `fmi2Instantiate` compares against it. Kept inline,
    /// not on the heap: a static's heap memory is never freed, and an importer that unloads
    /// the library (dlclose) would lose it for good, which memory checkers rightly report.
    guid: OnceLock<[u8; GUID_LEN]>,
}

fn new_host<M: FmuModel>() -> Box<dyn ModelHost> {
    Box::new(Host::<M>::new())
}

/// The registry entry of model `M`.
pub const fn entry<M: FmuModel>() -> ModelEntry {
    ModelEntry {
        identifier: M::IDENTIFIER,
        description: M::DESCRIPTION,
        documentation: M::DOCUMENTATION,
        declarations: M::VARIABLES,
        enums: M::ENUMS,
        new_host: new_host::<M>,
        guid: OnceLock::new(),
    }
}

impl ModelEntry {
    pub fn info(&self) -> ModelInfo {
        ModelInfo {
            identifier: self.identifier.to_string(),
            description: self.description.to_string(),
            documentation: self.documentation.to_string(),
            declarations: self.declarations,
            start_overrides: Vec::new(),
            enums: self.enums,
            fingerprint: String::new(),
            element_labels: Vec::new(),
        }
    }

    /// The FMI 2 scalar variables, in value-reference order.
    pub fn variables(&self) -> Vec<ScalarVariable> {
        scalar_variables(self.declarations)
    }

    pub fn guid(&self) -> &str {
        let bytes = self.guid.get_or_init(|| {
            let text = self.info().guid();
            let mut b = [0u8; GUID_LEN];
            b.copy_from_slice(text.as_bytes());
            b
        });
        // The bytes are those of a GUID string: ASCII hex digits, dashes and braces.
        std::str::from_utf8(bytes).expect("a GUID is ASCII")
    }
}

/// The file in an FMU's `resources/` folder that makes it a described model: `key = value`
/// lines (`#` starts a comment), at least `family = NAME` and `identifier = ID`; the family
/// reads the other keys (e.g. `robot = panda.dh`).
pub const MANIFEST: &str = "astsmc-model.cfg";

/// A described model's manifest, read from [`MANIFEST`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Manifest {
    entries: Vec<(String, String)>,
}

impl Manifest {
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut entries: Vec<(String, String)> = Vec::new();
        for (n, line) in text.lines().enumerate() {
            let line = line.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let Some((k, v)) = line.split_once('=') else {
                return Err(format!(
                    "{MANIFEST} line {}: expected `key = value`, found `{line}`",
                    n + 1
                ));
            };
            let (k, v) = (k.trim(), v.trim());
            if entries.iter().any(|(e, _)| e == k) {
                return Err(format!("{MANIFEST} line {}: `{k}` given twice", n + 1));
            }
            entries.push((k.to_string(), v.to_string()));
        }
        Ok(Self { entries })
    }

    /// The value of `key`, or an error naming the missing key.
    pub fn get(&self, key: &str) -> Result<&str, String> {
        self.entries
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
            .ok_or_else(|| format!("{MANIFEST} has no `{key} = ...` line"))
    }

    /// The text of the manifest, in the form [`parse`](Self::parse) reads.
    pub fn to_text(&self) -> String {
        let mut s =
            String::from("# Which model this FMU is; read by the binary at instantiation.\n");
        for (k, v) in &self.entries {
            s.push_str(&format!("{k} = {v}\n"));
        }
        s
    }

    pub fn new(entries: &[(&str, &str)]) -> Self {
        Self {
            entries: entries
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect(),
        }
    }
}

/// An FMU's `resources/` folder, as a family's loader sees it.
#[derive(Clone, Debug)]
pub struct Resources {
    pub dir: PathBuf,
    pub manifest: Manifest,
}

impl Resources {
    /// Reads the manifest of the resources folder `dir`.
    pub fn read(dir: &Path) -> Result<Self, String> {
        let path = dir.join(MANIFEST);
        let text = std::fs::read_to_string(&path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            manifest: Manifest::parse(&text)?,
        })
    }

    /// The content of the file that manifest key `key` names, with the name (for messages
    /// and the fingerprint). Names are plain file names inside the folder.
    pub fn file(&self, key: &str) -> Result<(String, String), String> {
        let name = self.manifest.get(key)?;
        if name.is_empty() || name.contains(['/', '\\']) || name == ".." {
            return Err(format!(
                "{MANIFEST}: `{key} = {name}` must name a file inside resources/"
            ));
        }
        let path = self.dir.join(name);
        let text = std::fs::read_to_string(&path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        Ok((name.to_string(), text))
    }
}

/// A model built from resources, ready for an instance.
pub struct Described {
    pub info: ModelInfo,
    pub host: Box<dyn ModelHost>,
}

/// A family of described models: one loader for every model of its kind.
pub struct Family {
    /// The `family = ...` name in the manifest.
    pub name: &'static str,
    /// Builds the model from the resources; an `Err` says what is wrong with them.
    pub load: fn(&Resources) -> Result<Described, String>,
}

/// Every model a binary serves.
pub struct Registry {
    /// The built-in models packaged as FMUs (and named when a GUID matches none).
    pub shipped: &'static [ModelEntry],
    /// Built-in models the binary also serves but that are not packaged (e.g. benchmark fixtures).
    pub unshipped: &'static [ModelEntry],
    /// The families of described models.
    pub families: &'static [Family],
}

impl Registry {
    pub fn all(&self) -> impl Iterator<Item = &'static ModelEntry> + use<> {
        self.shipped.iter().chain(self.unshipped)
    }

    pub fn find_by_guid(&self, guid: &str) -> Option<&'static ModelEntry> {
        self.all().find(|m| m.guid() == guid)
    }

    /// A built-in model by `modelIdentifier`, shipped or not.
    pub fn find_by_identifier(&self, identifier: &str) -> Option<&'static ModelEntry> {
        self.all().find(|m| m.identifier == identifier)
    }

    /// Builds the described model of the resources folder `dir` (what `fmu-meta` writes the
    /// XML of, and what an instance of that FMU runs).
    pub fn load_described(&self, dir: &Path) -> Result<Described, String> {
        let res = Resources::read(dir)?;
        let name = res.manifest.get("family")?;
        let Some(family) = self.families.iter().find(|f| f.name == name) else {
            let known: Vec<&str> = self.families.iter().map(|f| f.name).collect();
            return Err(format!(
                "{MANIFEST}: unknown family `{name}` (this binary knows: {})",
                known.join(", ")
            ));
        };
        let d = (family.load)(&res)?;
        let id = res.manifest.get("identifier")?;
        if d.info.identifier != id {
            return Err(format!(
                "{MANIFEST}: identifier `{id}` but the family built `{}`",
                d.info.identifier
            ));
        }
        Ok(d)
    }

    /// The model an importer asks for: the built-in model of `guid`, or the described model
    /// of the FMU's resources (`resource_location`, the `file:` URI an FMI 2 importer passes),
    /// whose GUID must then be `guid`.
    pub fn resolve(
        &self,
        guid: &str,
        resource_location: Option<&str>,
    ) -> Result<Described, String> {
        if let Some(d) = self.built_in(guid) {
            return Ok(d);
        }
        match resource_location {
            Some(loc) if !loc.is_empty() => self.described_at(guid, &file_uri_to_path(loc)?),
            _ => Err(self.no_model(guid, "no fmuResourceLocation was given")),
        }
    }

    /// [`resolve`](Self::resolve) for FMI 3, whose importers pass the resources folder as a
    /// plain path (`resourcePath`, with a trailing separator) and the GUID as the
    /// `instantiationToken`.
    pub fn resolve_path(
        &self,
        token: &str,
        resource_path: Option<&Path>,
    ) -> Result<Described, String> {
        if let Some(d) = self.built_in(token) {
            return Ok(d);
        }
        match resource_path {
            Some(dir) if !dir.as_os_str().is_empty() => self.described_at(token, dir),
            _ => Err(self.no_model(token, "no resourcePath was given")),
        }
    }

    fn built_in(&self, guid: &str) -> Option<Described> {
        self.find_by_guid(guid).map(|e| Described {
            info: e.info(),
            host: (e.new_host)(),
        })
    }

    /// Why `guid` gives no model: it is no built-in model's and `why` no described one's.
    fn no_model(&self, guid: &str, why: &str) -> String {
        format!(
            "GUID {guid} matches no built-in model of this binary (known: {}), and {why} to \
             read a described model from",
            self.known()
        )
    }

    fn known(&self) -> String {
        self.shipped
            .iter()
            .map(|m| format!("{} {}", m.identifier, m.guid()))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The described model of the resources folder `dir`, which must have GUID `guid`.
    fn described_at(&self, guid: &str, dir: &Path) -> Result<Described, String> {
        if !dir.join(MANIFEST).is_file() {
            return Err(format!(
                "GUID {guid} matches no built-in model of this binary (known: {}), and the \
                 resources folder {} holds no {MANIFEST}",
                self.known(),
                dir.display()
            ));
        }
        let d = self.load_described(dir)?;
        let built = d.info.guid();
        if built != guid {
            return Err(format!(
                "GUID {guid} is not the GUID of the model its resources describe ({} gives \
                 {built}): the files in {} were changed after the FMU was built; rebuild it",
                d.info.identifier,
                dir.display()
            ));
        }
        Ok(d)
    }
}

/// The local path of a `file:` URI as importers pass `fmuResourceLocation`: `file:///p`,
/// `file://localhost/p` or `file:/p`, percent-encoded; a trailing `/` is allowed.
pub fn file_uri_to_path(uri: &str) -> Result<PathBuf, String> {
    let rest = uri
        .strip_prefix("file:")
        .ok_or_else(|| format!("fmuResourceLocation `{uri}` is not a file: URI"))?;
    let path = if let Some(r) = rest.strip_prefix("//") {
        match r.find('/') {
            Some(0) => r,
            Some(i) if &r[..i] == "localhost" => &r[i..],
            _ => {
                return Err(format!(
                    "fmuResourceLocation `{uri}` names a remote host; only local files are read"
                ));
            }
        }
    } else {
        rest
    };
    if !path.starts_with('/') {
        return Err(format!(
            "fmuResourceLocation `{uri}` is not an absolute path"
        ));
    }
    let bytes = path.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| format!("fmuResourceLocation `{uri}` has a bad %-escape"))?;
            out.push(hex);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    let text = String::from_utf8(out)
        .map_err(|_| format!("fmuResourceLocation `{uri}` is not UTF-8 once decoded"))?;
    Ok(PathBuf::from(text))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uris_of_every_importer_spelling_give_the_path() {
        for (uri, path) in [
            ("file:///tmp/fmu/resources", "/tmp/fmu/resources"),
            ("file:///tmp/fmu/resources/", "/tmp/fmu/resources/"),
            ("file://localhost/tmp/a%20b/resources", "/tmp/a b/resources"),
            ("file:/tmp/x/resources", "/tmp/x/resources"),
        ] {
            assert_eq!(file_uri_to_path(uri).unwrap(), PathBuf::from(path), "{uri}");
        }
        for bad in [
            "http://x/y",
            "file://server/share",
            "file:relative",
            "file:///a%zz",
        ] {
            assert!(file_uri_to_path(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn manifests_round_trip_and_bad_lines_are_named() {
        let m = Manifest::new(&[("family", "robot-arm"), ("identifier", "PandaArm")]);
        assert_eq!(Manifest::parse(&m.to_text()).unwrap(), m);
        assert_eq!(m.get("family").unwrap(), "robot-arm");
        assert!(m.get("robot").unwrap_err().contains("`robot"));
        assert!(
            Manifest::parse("family robot-arm")
                .unwrap_err()
                .contains("line 1")
        );
        assert!(
            Manifest::parse("a = 1\na = 2")
                .unwrap_err()
                .contains("twice")
        );
    }
}
