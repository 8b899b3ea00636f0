//! Screw-based kinematics of a serial chain (section 2.3 of the paper).

pub mod acceleration;
pub mod forward;
pub mod jacobian;
pub mod joint;

pub use acceleration::{conventional_to_spatial, spatial_to_conventional};
pub use forward::forward_kinematics;
pub use jacobian::{
    jacobian_derivative, jacobian_derivative_times_qd, kinematics, screw_jacobian,
    screw_jacobian_adjoint, tip_jacobian, tip_jacobian_derivative, tip_twist,
};
pub use joint::{joint_transform, joint_trig, screw_displacement, JointTrig};
