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
    /// A setting, an input or a computed value that is not finite (the message names it).
    #[error("non-finite {0}")]
    NonFinite(String),
    /// A setting out of its range or of the wrong length (the message names it).
    #[error("{0}")]
    Invalid(String),
    /// The damped least-squares solve refused the Jacobian.
    #[error(transparent)]
    Solve(#[from] DlsError),
    /// Inverse kinematics stopped short of the target: `error` is the screw error left
    /// after `steps` steps.
    #[error("inverse kinematics did not converge (screw error {error:.2e} after {steps} steps): the start pose may be out of reach")]
    IkDidNotConverge { error: f64, steps: usize },
    #[error(transparent)]
    Eval(#[from] EvalError),
}
