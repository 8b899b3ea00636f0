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

/// Why a controller refused to act. Every variant names the setting or input at fault and
/// carries the offending value, so a caller can react to the kind of failure (and nothing
/// is allocated to report one: a tick that fails allocates nothing either).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// A setting, an input or a computed value that is not finite: `what` names it,
    /// `index` is its entry when it is one of an array's.
    #[error("{what}{} is not finite ({value})", Entry(*.index))]
    NonFinite {
        what: &'static str,
        index: Option<usize>,
        value: f64,
    },
    /// A setting outside its range: `must` says what it must be (`"positive"`,
    /// `"non-negative"`).
    #[error("{what}{} = {value} must be {must}", Entry(*.index))]
    OutOfRange {
        what: &'static str,
        index: Option<usize>,
        value: f64,
        must: &'static str,
    },
    /// A per-joint array (`what`) of the wrong length.
    #[error("{what} has {len} entries for {dof} joints")]
    Length {
        what: &'static str,
        len: usize,
        dof: usize,
    },
    /// A measured state whose positions or velocities are not one per joint.
    #[error("state has {q} positions and {qd} velocities for {dof} joints")]
    State { q: usize, qd: usize, dof: usize },
    /// [`Tick`] buffers made for another number of joints.
    #[error("the Tick buffers are not sized for {dof} joints (make them with new_tick)")]
    TickBuffers { dof: usize },
    /// A redundant arm's controller needs the rest posture its null space pulls towards.
    #[error(
        "a redundant arm ({dof} joints) needs a rest posture for its null space: \
         Redundancy::new(rest) with {dof} entries"
    )]
    NoRestPosture { dof: usize },
    /// The torque-bounded law's solver is sized for at most `max` joints.
    #[error("the torque-bounded law takes at most {max} joints, not {dof}")]
    TooManyJoints { dof: usize, max: usize },
    /// A trajectory line with a zero direction vector.
    #[error("the trajectory line has a zero direction")]
    ZeroDirection,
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

/// `[i]` after a name when the value is an array's entry, nothing otherwise.
struct Entry(Option<usize>);

impl core::fmt::Display for Entry {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self.0 {
            Some(i) => write!(f, "[{i}]"),
            None => Ok(()),
        }
    }
}

impl ControlError {
    /// The first non-finite entry of `v` (named `what`), if any.
    #[inline(always)]
    pub(crate) fn check_finite(what: &'static str, v: &[f64]) -> Result<(), Self> {
        // branch-free on the way through; the index is looked for only on failure
        if v.iter().fold(true, |ok, x| ok & x.is_finite()) {
            return Ok(());
        }
        let i = v.iter().position(|x| !x.is_finite()).unwrap_or(0);
        Err(Self::NonFinite {
            what,
            index: Some(i),
            value: v[i],
        })
    }

    /// A finite scalar setting that is positive (`strict`) or non-negative.
    pub(crate) fn check_sign(what: &'static str, value: f64, strict: bool) -> Result<(), Self> {
        if !value.is_finite() {
            return Err(Self::NonFinite {
                what,
                index: None,
                value,
            });
        }
        if value < 0.0 || (strict && value == 0.0) {
            return Err(Self::OutOfRange {
                what,
                index: None,
                value,
                must: if strict { "positive" } else { "non-negative" },
            });
        }
        Ok(())
    }
}
