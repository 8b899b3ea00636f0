//! The paper's experiment (section 4) in simulation: the end effector turns a quarter
//! turn about a fixed vertical line while one of its axes keeps pointing at the line;
//! the coupled UDQ law and the decoupled law (with the same gains, and with tuned gains)
//! track it at 200 Hz on a plant that differs from the controller's model.

mod config;
mod csv;
mod run;
mod setup;
mod stats;

pub use config::*;
pub use csv::*;
pub use run::*;
pub use setup::*;
pub use stats::*;

use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::time::Instant;
use udq_runtime::algebra::{Mat3, Quat, Twist, UnitDualQuat, Vec3};
use udq_runtime::control::{
    quaternion_error, solve_ik, tracking_errors, Desired, Redundancy, ResolvedAcceleration,
    ScrewTrajectory, TaskLaw,
};
use udq_runtime::control::{Keep, LimitBounds, TorqueBound};
use udq_runtime::kinematics::spatial_to_conventional;
use udq_runtime::sim::{Plant, PlantConfig, Rng};
/// Which implementation a run's controller evaluates the robot with.
pub use udq_runtime::Backend;
use udq_runtime::{ChainModel, GenericChain, JointKind, Kinodynamics};
