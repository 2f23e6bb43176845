//! The FMUs: each is a thin declaration of variables over a pure-Rust model. This registry is
//! the only list of them: the C layer picks a model by the GUID passed to `fmi2Instantiate`,
//! and `fmu-meta` writes each one's `modelDescription.xml` and documentation from it.

use crate::fmi::instance::{Host, ModelHost};
use crate::fmi::model::{EnumType, FmuModel, ScalarVariable, VarDecl, scalar_variables};

pub mod feedthrough;
pub mod joint_trajectory;
pub mod sliding_mode_controller;
pub mod two_link_arm;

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
        let a = crate::fmi::codec::fnv1a64(text.as_bytes());
        let b = crate::fmi::codec::fnv1a64(format!("{text}#").as_bytes());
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

/// Every model this binary exports and `build-fmu.sh` packages into `dist/`.
pub static MODELS: &[ModelEntry] = &[
    entry::<joint_trajectory::JointTrajectory>(),
    entry::<two_link_arm::TwoLinkArm>(),
    entry::<sliding_mode_controller::SlidingModeController>(),
];

/// Models the binary also serves but that are not shipped: the benchmarks' FFI floor.
pub static UNSHIPPED: &[ModelEntry] = &[entry::<feedthrough::Feedthrough>()];

fn all() -> impl Iterator<Item = &'static ModelEntry> {
    MODELS.iter().chain(UNSHIPPED)
}

pub fn find_by_guid(guid: &str) -> Option<&'static ModelEntry> {
    all().find(|m| m.guid() == guid)
}

/// A model by `modelIdentifier`, shipped or not.
pub fn find_by_identifier(identifier: &str) -> Option<&'static ModelEntry> {
    all().find(|m| m.identifier == identifier)
}
