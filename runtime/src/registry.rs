//! What a registry of generated robots holds (written by `udq_codegen`'s builder with
//! `.registry(true)`): one [`RobotInfo`] per robot, found by name, and static dispatch on
//! a robot chosen at run time ([`RobotFn`]).

use crate::interface::{Kinodynamics, OpCount};
use crate::model::ChainModel;

/// What the registry knows of a generated robot. Everything is compiled in: nothing here
/// reads a file.
pub struct RobotInfo {
    pub name: &'static str,
    /// The URDF it was generated from, relative to its manifest (or crate).
    pub urdf: &'static str,
    /// SHA-256 of that URDF's text.
    pub urdf_sha256: &'static str,
    pub base: &'static str,
    pub tip: &'static str,
    pub dof: usize,
    pub joint_names: &'static [&'static str],
    pub op_counts: &'static [(&'static str, OpCount)],
    /// A new instance behind the common interface.
    pub make: fn() -> Box<dyn Kinodynamics + Send>,
    /// The chain model the module was generated from ([`ChainModel::from_const`] of the
    /// module's `MODEL`), for the generic path on the same chain.
    pub model: fn() -> ChainModel,
    /// The rpy snapping tolerance the module was generated with (`None`: the URDF as
    /// written).
    pub snap_angles: Option<f64>,
    /// With snapping: the chain as the URDF writes it.
    pub model_as_written: &'static Option<crate::model::ConstChain>,
    /// With snapping: the operation counts on the chain as written.
    pub op_counts_as_written: Option<&'static [(&'static str, OpCount)]>,
}

impl std::fmt::Debug for RobotInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RobotInfo")
            .field("name", &self.name)
            .field("dof", &self.dof)
            .field("urdf", &self.urdf)
            .finish()
    }
}

/// Asking for a robot that was not generated.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownRobot {
    pub name: String,
    pub known: Vec<&'static str>,
}

impl std::fmt::Display for UnknownRobot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "no generated code for robot '{}' (generated: {}); add it to the manifest and rebuild",
            self.name,
            if self.known.is_empty() {
                "none".to_string()
            } else {
                self.known.join(", ")
            }
        )
    }
}
impl std::error::Error for UnknownRobot {}

/// Code to run on a generated robot chosen by name at run time, with the robot's own
/// type (static dispatch): a registry's `with_robot` calls [`RobotFn::call`] with it.
pub trait RobotFn {
    type Output;
    fn call<K: Kinodynamics + Clone + Send + 'static>(self, robot: K) -> Self::Output;
}

/// The entry named `name` of a registry.
pub fn find(robots: &'static [RobotInfo], name: &str) -> Result<&'static RobotInfo, UnknownRobot> {
    robots
        .iter()
        .find(|r| r.name == name)
        .ok_or_else(|| UnknownRobot {
            name: name.to_string(),
            known: robots.iter().map(|r| r.name).collect(),
        })
}
