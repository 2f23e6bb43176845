//! The FMI 2.0 Co-Simulation export layer, written once for every model.
//!
//! - [`model`]: what a model implements ([`model::FmuModel`]) and how it declares variables;
//! - [`values`]: the variable store;
//! - [`instance`]: the state machine, argument checks and dispatch, in safe Rust;
//! - [`registry`]: the models a binary serves, handed to the layer by the crate root;
//! - [`ffi`]: the 34 C functions (the only `unsafe` code of the crate);
//! - [`codec`]: the serialized FMU state format;
//! - [`xml`]: `modelDescription.xml` and the HTML documentation, generated from the declaration.

pub mod codec;
pub mod ffi;
pub mod instance;
pub mod model;
pub mod registry;
pub mod values;
pub mod xml;
