//! Joint-space rigid-body dynamics of a serial chain.

//!
//! Without `std` only [`sweep`] is here (what generated code calls); the algorithms
//! need the allocating workspace.

#[cfg(feature = "std")]
pub mod aba;
#[cfg(feature = "std")]
pub mod crba;
#[cfg(feature = "std")]
pub mod derivatives;
#[cfg(feature = "std")]
pub mod energy;
#[cfg(feature = "std")]
pub mod rnea;
pub mod sweep;

#[cfg(feature = "std")]
pub use aba::{aba, forward_dynamics};
#[cfg(feature = "std")]
pub use crba::mass_matrix;
#[cfg(feature = "std")]
pub use derivatives::{
    aba_derivative_terms, aba_derivatives, mass_matrix_inverse, rnea_derivatives,
};
#[cfg(feature = "std")]
pub use energy::{kinetic_energy, potential_energy};
#[cfg(feature = "std")]
pub use rnea::{gravity_torque, nonlinear_effects, rnea};
