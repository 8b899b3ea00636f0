//! Robot models: the constant description of a serial chain, read from a URDF.

#[cfg(feature = "std")]
pub mod chain;
pub mod constant;
#[cfg(feature = "std")]
pub mod error;
pub mod joint;
#[cfg(feature = "std")]
pub mod urdf;
#[cfg(feature = "std")]
pub mod xml_limits;

#[cfg(feature = "std")]
pub use chain::{
    rpy_to_matrix, rpy_to_matrix_snapped, snapped_sin_cos, snapped_sin_cos_within,
    transform_to_udq, BodyInfo, ChainModel, ChainParams, JointInfo, JointParams,
};
pub use constant::{ConstChain, ConstJoint};
#[cfg(feature = "std")]
pub use error::ModelError;
pub use joint::{JointKind, JointLimits};
#[cfg(feature = "std")]
pub use urdf::{
    chain_from_robot, chain_from_robot_with, chain_from_urdf_file, chain_from_urdf_file_with,
    chain_from_urdf_str, chain_from_urdf_str_with, check_gravity, UrdfOptions, GRAVITY,
};
#[cfg(feature = "std")]
pub use xml_limits::XmlLimits;
