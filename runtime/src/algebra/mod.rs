//! The algebra: vectors, quaternions, (unit, pure) dual quaternions, spatial vectors.

pub mod dense;
pub mod dual_quat;
pub mod quat;
pub mod spatial;
pub mod vec3;

pub use dual_quat::{
    DualNumber, DualQuat, NormalizeError, PureDualQuat, ScrewParameters, Twist, UnitDualQuat,
};
pub use quat::Quat;
pub use spatial::{cross_force, ArticulatedInertia, Motion, RigidInertia, Transform, Wrench};
pub use vec3::{Mat3, Sym3, Vec3};
