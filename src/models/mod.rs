//! The FMUs: each is a thin declaration of variables over a pure-Rust model. This registry is
//! the only list of them: the crate root hands it to the C layer, which picks a model by the
//! GUID passed to `fmi2Instantiate`, and `fmu-meta` writes each one's `modelDescription.xml`
//! and documentation from it.

pub use crate::fmi::model::Bus;
pub use crate::fmi::registry::{Family, ModelEntry, Registry, entry};

pub mod controller_core;
pub mod enumerations;
pub mod feedthrough;
pub mod joint_trajectory;
mod plant_exchange;
mod plant_state;
pub mod robot;
pub mod robot_arm;
pub mod sliding_mode_controller;
pub mod two_link_arm;

/// The signal buses of the closed loop (FMI 3 terminals): each is an output bus of one FMU and
/// an input bus of another, with the same members on both sides.
pub static JOINT_STATES: Bus = Bus {
    name: "joint_states",
    description: "Measured joint angles q (rad) and velocities dq (rad/s)",
};
pub static REFERENCES: Bus = Bus {
    name: "references",
    description: "Reference joint angles q_ref (rad), velocities dq_ref (rad/s) and accelerations ddq_ref (rad/s2)",
};
pub static TORQUES: Bus = Bus {
    name: "torques",
    description: "Joint torques tau (N.m) the controller applies to the arm",
};

/// Every model this binary exports and `build-fmu.sh` packages into `dist/`.
pub static MODELS: [ModelEntry; 3] = [
    entry::<joint_trajectory::JointTrajectory>(),
    entry::<two_link_arm::TwoLinkArm>(),
    entry::<sliding_mode_controller::SlidingModeController>(),
];

/// Models the binary also serves but that are not shipped: the benchmarks' FFI floor.
pub static UNSHIPPED: [ModelEntry; 1] = [entry::<feedthrough::Feedthrough>()];

/// Every model this binary serves, as handed to the FMI layer.
pub static REGISTRY: Registry = Registry {
    shipped: &MODELS,
    unshipped: &UNSHIPPED,
    families: FAMILIES,
};

/// The families of models built from a robot description in the FMU's resources.
pub static FAMILIES: &[Family] = &[
    robot_arm::ARM_FAMILY,
    robot::CONTROLLER_FAMILY,
    robot::TRAJECTORY_FAMILY,
];

pub fn find_by_guid(guid: &str) -> Option<&'static ModelEntry> {
    REGISTRY.find_by_guid(guid)
}

/// A model by `modelIdentifier`, shipped or not.
pub fn find_by_identifier(identifier: &str) -> Option<&'static ModelEntry> {
    REGISTRY.find_by_identifier(identifier)
}
