//! The FMI 2.0 Co-Simulation export layer, written once for every model.
//!
//! - [`model`]: what a model implements ([`model::FmuModel`]) and how it declares variables;
//! - [`values`]: the variable store;
//! - [`codec`]: the serialized FMU state format.

pub mod codec;
pub mod model;
pub mod values;
