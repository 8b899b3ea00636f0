//! Joint-space rigid-body dynamics of a serial chain.

pub mod aba;
pub mod crba;
pub mod derivatives;
pub mod energy;
pub mod rnea;

pub use aba::aba;
pub use crba::mass_matrix;
pub use derivatives::{
    aba_derivative_terms, aba_derivatives, mass_matrix_inverse, rnea_derivatives,
};
pub use energy::{kinetic_energy, potential_energy};
pub use rnea::{gravity_torque, nonlinear_effects, rnea};
