//! The FMI 2.0 and FMI 3.0 Co-Simulation export layer, written once for every model: two faces
//! over one instance.
//!
//! - [`model`]: what a model implements ([`model::FmuModel`]) and how it declares variables;
//! - [`values`]: the variable store and the typed handles models use;
//! - [`registry`]: the models a binary serves, handed to the layer by the crate root;
//! - [`capabilities`]: what the FMUs support, declared in the XML and obeyed by the calls;
//! - [`fmi2_machine`]: the FMI 2.0 CS state machine, as allowed-state masks per function;
//! - [`fmi3_machine`]: the FMI 3.0 CS state machine beside it, the same way;
//! - [`instance`]: one instance: the calls under a face's state machine, checks and dispatch;
//! - [`fmi3`]: what the FMI 3.0 face adds (arrays, the life cycle with Event Mode, the sample
//!   clock); [`fmi3_variables`]: its variables and value references;
//! - [`access`]: typed get/set checks; [`logging`]: log categories and sinks;
//! - [`host`]: a model with its values behind a type-erased interface;
//! - [`snapshot`]: saved FMU states and their serialized framing; [`codec`]: the byte format;
//! - [`ffi`]: the 34 FMI 2.0 C functions; [`ffi3`]: the 75 FMI 3.0 ones; `ffi_shared`: what
//!   both declare their exports over (the entry guard, pointer arguments, the FMU-state
//!   functions). These three are the only `unsafe` code of the crate;
//! - [`xml`]: `modelDescription.xml` and the HTML documentation, generated from the
//!   declaration; [`xml3`]: the same for FMI 3.0, and `terminalsAndIcons.xml`.

pub mod access;
pub mod capabilities;
pub mod codec;
pub mod ffi;
pub mod ffi3;
mod ffi_shared;
pub mod fmi2_machine;
pub mod fmi3;
pub mod fmi3_machine;
pub mod fmi3_variables;
pub mod host;
pub mod instance;
pub mod logging;
pub mod model;
pub mod registry;
pub mod snapshot;
pub mod values;
pub mod xml;
pub mod xml3;
