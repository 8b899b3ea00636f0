//! Task-space control: the paper's trajectory, the coupled UDQ and decoupled laws, the
//! resolved-acceleration torque law, inverse kinematics.

pub mod bounded;
pub mod dls;
pub mod ik;
pub mod laws;
pub mod resolved;
pub mod trajectory;

pub use bounded::{BoundState, Keep, LimitBounds, TorqueBound};
pub use dls::{DampedLeastSquares, DlsError, DlsInfo};
pub use ik::solve_ik;
pub use laws::{
    coupled, decoupled, decoupled_separate, pose_error, quaternion_error, tracking_errors,
    CoupledTerms, TaskLaw, TaskState,
};
pub use resolved::{twist_of, Redundancy, ResolvedAcceleration, Tick};
pub use trajectory::{Desired, ScrewTrajectory};

use crate::interface::EvalError;

/// Why a controller refused to act.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ControlError {
    #[error("non-finite {0}")]
    NonFinite(String),
    #[error("{0}")]
    Invalid(String),
    #[error("{0}")]
    Unreachable(String),
    #[error(transparent)]
    Eval(#[from] EvalError),
}
