//! Helpers shared by several test modules.

use astsmc_fmu::models::sliding_mode_controller::Var;

/// The 2-link controller's input value references from the model's own handles, in the order
/// of `Inputs::from_arrays`: q, dq, q_ref, dq_ref, ddq_ref (joint 1, joint 2 each).
pub fn controller_inputs() -> Vec<u32> {
    [Var::Q, Var::Dq, Var::QRef, Var::DqRef, Var::DdqRef]
        .iter()
        .flat_map(|a| a.range())
        .map(|v| v as u32)
        .collect()
}
