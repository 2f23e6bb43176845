//! Rigid-body dynamics of serial chains of revolute and prismatic joints.
//!
//! [`spatial`] holds the spatial algebra (motions, forces, inertias, transforms); [`Chain`]
//! the model and the algorithms: recursive Newton–Euler (inverse dynamics), the
//! composite-rigid-body algorithm (`M`), a Christoffel-consistent Coriolis matrix (`C`, with
//! `Ṁ − 2C` skew-symmetric), gravity `G`, and the articulated-body algorithm (forward
//! dynamics). Joint armature (reflected rotor inertia) is part of `M`; viscous and Coulomb
//! friction are a separate plant term. [`crba`] holds `Chain::crba`, the mass matrix on a
//! forward pass of its own (the others share `Chain::kinematics`). [`derivatives`]
//! differentiates the plant's forward dynamics analytically (`∂q̈/∂q`, `∂q̈/∂q̇`, `M⁻¹`);
//! [`kinematics`] gives a tool frame's pose and geometric Jacobian. Robot descriptions (URDF, DH tables) that build a [`Chain`]
//! are in `crate::robots`.

pub mod chain;
pub mod crba;
pub mod derivatives;
pub mod kinematics;
pub mod spatial;

pub use chain::{Chain, JointKind, Link, Workspace};
pub use derivatives::{AbaDerivatives, DerivativesWorkspace};
pub use spatial::{Force, Inertia, Motion, Se3};
