//! astsmc-fmu: adaptive super-twisting sliding-mode control for robot manipulators, as FMI 2.0
//! and FMI 3.0 Co-Simulation FMUs.
//!
//! Layers, from the bottom: [`math`] and [`rng`], [`dynamics`] (manipulator models, rigid-body
//! algorithms), [`robots`] (robot descriptions from URDF or DH tables), [`plant`] (the
//! simulated arm), [`control`] (the control laws) and [`trajectory`] (reference profiles) are
//! pure Rust and know nothing of FMI; [`fmi`] is the export layer, which knows nothing of
//! control; [`models`] declares each FMU's variables over a pure-Rust model;
//! [`closed_loop`] couples the pure-Rust parts without FMI, as the reference for the
//! co-simulation.

// `unsafe` is confined to the C APIs (`fmi::v2::ffi`, `fmi::v3::ffi` and what both share,
// which allow it), and every block there says why it is sound.
#![deny(unsafe_code)]
#![deny(clippy::undocumented_unsafe_blocks)]

pub mod cartesian;
pub mod choice;
pub mod closed_loop;
pub mod control;
pub mod dynamics;
pub mod fmi;
pub mod math;
pub mod models;
pub mod plant;
pub mod rng;
pub mod robots;
pub mod trajectory;

// The C entry points of the FMUs, over the models this binary serves: the FMI 2.0 face and the
// FMI 3.0 face (their symbols differ: fmi2* and fmi3*).
export_fmi2!(models::REGISTRY);
export_fmi3!(models::REGISTRY);
