//! # udq-runtime
//!
//! Unit dual quaternion (UDQ) algebra, serial-chain models read from URDF, and the
//! kinematics and dynamics algorithms of udq, each written once and generic over
//! [`Scalar`] so that `udq-codegen` can trace them into robot-specific code.
//!
//! Equation numbers refer to Chandra, Corrales-Ramon and Mezouar, "Resolved-Acceleration
//! Control of Serial Robotic Manipulators Using Unit Dual Quaternions", IFAC World
//! Congress 2020.
//!
//! - [`algebra`]: quaternions, dual quaternions, [`UnitDualQuat`] poses, twists, `Ad`,
//!   `vec`, `exp`/`ln`, spatial vectors and inertias;
//! - [`model`]: the constant chain model from a URDF ([`ChainModel`]);
//! - [`kinematics`]: forward kinematics (eq 18), screw Jacobian (eq 19-21), its
//!   derivative (eq 38), spatial vs conventional acceleration (eq 22-24);
//! - [`dynamics`]: RNEA, CRBA, ABA, energies;
//! - [`functions`]: the table of the functions computed for a chain ([`FUNCTIONS`]) and
//!   [`evaluate`](functions::evaluate), their one binding to the algorithms;
//! - [`Kinodynamics`]: the interface shared by the generic path ([`GenericChain`]) and
//!   generated code.
//!
//! Without its default `std` feature the crate is `no_std` (no allocation either) and
//! holds only what generated modules need: [`Scalar`] (elementary functions from the
//! `libm` crate), the algebra, the function table, [`Kinodynamics`], [`EvalError`], [`OpCount`], joint kinds
//! and limits, and [`ConstChain`]. The URDF reader, the generic path, the algorithms'
//! allocating workspace, the controllers and the simulator need `std`.

#![cfg_attr(not(feature = "std"), no_std)]
// The algorithms index several per-joint arrays by the joint number, as the tables of
// Featherstone (2008) do; iterator chains would hide that structure.
#![allow(clippy::needless_range_loop)]

pub mod algebra;
pub mod batch;
#[cfg(feature = "std")]
pub mod control;
pub mod dynamics;
pub mod functions;
#[cfg(feature = "std")]
pub mod generic;
pub mod interface;
#[cfg(feature = "std")]
pub mod kinematics;
pub mod lanes;
pub mod model;
#[cfg(feature = "std")]
pub mod registry;
pub mod scalar;
#[cfg(feature = "std")]
pub mod sim;
#[cfg(feature = "std")]
pub mod workspace;

pub use algebra::{DualQuat, PureDualQuat, Quat, Twist, UnitDualQuat, Vec3};
pub use functions::{Function, FunctionId, Input, Shape, FUNCTIONS};
#[cfg(feature = "std")]
pub use generic::GenericChain;
pub use interface::{
    all_finite, check_input, check_output, input_array, output_array, Backend, EvalError,
    Kinodynamics, OpCount, UnknownBackend,
};
#[cfg(feature = "std")]
pub use model::{ChainModel, ChainParams, ModelError};
pub use model::{ConstChain, ConstJoint, JointKind, JointLimits};
pub use scalar::{Real, Scalar};
#[cfg(feature = "std")]
pub use workspace::Workspace;
