//! The models a binary serves, as the layer sees them: handed over by the crate that declares
//! them (see [`export_fmi2!`](crate::export_fmi2)), never imported from it.

use super::codec::fnv1a64;
use super::host::{Host, ModelHost};
use super::model::{EnumType, FmuModel, ScalarVariable, VarDecl, scalar_variables};

/// What the layer needs to know of one model, without its type.
pub struct ModelEntry {
    pub identifier: &'static str,
    pub description: &'static str,
    pub documentation: &'static str,
    /// The declarations, scalars and arrays (see [`declare_variables!`](crate::declare_variables)).
    pub declarations: &'static [VarDecl],
    pub enums: &'static [&'static EnumType],
    pub new_host: fn() -> Box<dyn ModelHost>,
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
    }
}

/// Bumped when the layer changes what a GUID must cover (capabilities, state format).
const LAYER_REVISION: &str = "astsmc-fmi2-layer-1";

impl ModelEntry {
    /// The FMI 2 scalar variables, in value-reference order.
    pub fn variables(&self) -> Vec<ScalarVariable> {
        scalar_variables(self.declarations)
    }

    /// The model's GUID: a hash of everything its modelDescription declares, so it is fixed
    /// for a model and changes whenever its variables change.
    pub fn guid(&self) -> String {
        let mut text = format!("{LAYER_REVISION}|{}|", self.identifier);
        for v in self.variables() {
            text.push_str(&v.guid_text());
            text.push('|');
        }
        for e in self.enums {
            text.push_str(&format!("{e:?}|"));
        }
        let a = fnv1a64(text.as_bytes());
        let b = fnv1a64(format!("{text}#").as_bytes());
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

/// Every model a binary serves.
pub struct Registry {
    /// The models packaged as FMUs (and named when a GUID matches none).
    pub shipped: &'static [ModelEntry],
    /// Models the binary also serves but that are not packaged (e.g. benchmark fixtures).
    pub unshipped: &'static [ModelEntry],
}

impl Registry {
    pub fn all(&self) -> impl Iterator<Item = &'static ModelEntry> + use<> {
        self.shipped.iter().chain(self.unshipped)
    }

    pub fn find_by_guid(&self, guid: &str) -> Option<&'static ModelEntry> {
        self.all().find(|m| m.guid() == guid)
    }

    /// A model by `modelIdentifier`, shipped or not.
    pub fn find_by_identifier(&self, identifier: &str) -> Option<&'static ModelEntry> {
        self.all().find(|m| m.identifier == identifier)
    }
}
