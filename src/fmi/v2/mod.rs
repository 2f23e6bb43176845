//! The FMI 2.0 Co-Simulation face, the same shape as [`super::v3`]: [`machine`] (the
//! standard's state machine and the face over the shared instance), [`ffi`] (the C
//! functions) and [`xml`] (`modelDescription.xml` and the HTML documentation).

pub mod ffi;
pub mod machine;
pub mod xml;

pub use machine::{Call, Fmi2, State};
