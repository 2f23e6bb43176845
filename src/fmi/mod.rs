//! The FMI 2.0 and FMI 3.0 Co-Simulation export layer, written once for every model: two faces
//! over one instance.
//!
//! - [`model`]: what a model implements ([`model::FmuModel`]) and how it declares variables;
//! - [`values`]: the variable store and the typed handles models use;
//! - [`registry`]: the models a binary serves, handed to the layer by the crate root;
//! - [`capabilities`]: what the FMUs support, declared in the XML and obeyed by the calls;
//! - [`instance`]: one instance: the calls under a face's state machine, checks and dispatch;
//! - [`v2`] and [`v3`]: the two faces, each the same shape: `machine` (the standard's state
//!   machine, as allowed-state masks per function, the calls declared with
//!   `calls!`), `ffi` (the C functions), `xml` (`modelDescription.xml` and the HTML
//!   documentation, generated from the declaration); [`v3`] itself holds what the FMI 3.0
//!   face adds (arrays, the life cycle with Event Mode, the sample clock) and
//!   [`v3::variables`] its variables and value references;
//! - [`access`]: typed get/set checks; [`logging`]: log categories and sinks;
//! - [`host`]: a model with its values behind a type-erased interface;
//! - [`snapshot`]: saved FMU states and their serialized framing; [`codec`]: the byte format;
//! - [`v2::ffi`]: the 34 FMI 2.0 C functions; [`v3::ffi`]: the 75 FMI 3.0 ones; `ffi_shared`:
//!   what both declare their exports over (the entry guard, pointer arguments, the FMU-state
//!   functions). These three are the only `unsafe` code of the crate;
//! - [`v3::xml`] also writes `terminalsAndIcons.xml`.

pub mod access;
mod calls;
pub(crate) use calls::calls;
pub mod capabilities;
pub mod codec;
mod ffi_shared;
pub mod host;
pub mod instance;
pub mod logging;
pub mod model;
pub mod registry;
pub mod snapshot;
pub mod status;
pub mod v2;
pub mod v3;
pub mod values;
pub mod xml;
