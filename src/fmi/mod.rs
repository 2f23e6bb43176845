//! The FMI 2.0 Co-Simulation export layer, written once for every model.
//!
//! - [`model`]: what a model implements ([`model::FmuModel`]) and how it declares variables;
//! - [`values`]: the variable store and the typed handles models use;
//! - [`registry`]: the models a binary serves, handed to the layer by the crate root;
//! - [`capabilities`]: what the FMUs support, declared in the XML and obeyed by the calls;
//! - [`fmi2_machine`]: the FMI 2.0 CS state machine, as allowed-state masks per function;
//! - [`instance`]: one instance: the calls under the state machine, checks and dispatch;
//! - [`access`]: typed get/set checks; [`logging`]: log categories and sinks;
//! - [`host`]: a model with its values behind a type-erased interface;
//! - [`snapshot`]: saved FMU states and their serialized framing; [`codec`]: the byte format;
//! - [`ffi`]: the 34 C functions (the only `unsafe` code of the crate);
//! - [`xml`]: `modelDescription.xml` and the HTML documentation, generated from the declaration.

pub mod access;
pub mod capabilities;
pub mod codec;
pub mod ffi;
pub mod fmi2_machine;
pub mod host;
pub mod instance;
pub mod logging;
pub mod model;
pub mod registry;
pub mod snapshot;
pub mod values;
pub mod xml;
