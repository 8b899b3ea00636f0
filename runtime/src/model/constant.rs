//! A chain model as constant data: what a generated module carries of its robot (the
//! names, limits and lumped chain parameters read from the URDF), so that nothing reads a
//! URDF at run time for a generated robot. Only `&'static` data and plain arrays, so that
//! a generated module can hold it in a `const` in any crate, `no_std` ones included;
//! [`ChainModel::from_const`] turns it back into the model the URDF reader gives.

#[cfg(feature = "std")]
use super::chain::{BodyInfo, ChainModel, ChainParams, JointInfo};
use super::joint::{JointKind, JointLimits};
use crate::algebra::{RigidInertia, Transform, Vec3};

/// One movable joint and the lumped body it moves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstJoint {
    pub name: &'static str,
    pub kind: JointKind,
    pub limits: JointLimits,
    /// [`super::JointParams::origin`]: the joint frame at `q = 0` in the previous
    /// movable joint's frame, fixed joints composed in.
    pub origin: Transform<f64>,
    /// Unit axis in the joint frame.
    pub axis: Vec3<f64>,
    /// Lumped inertia of the body, in the joint frame.
    pub inertia: RigidInertia<f64>,
    /// The URDF links lumped into the body.
    pub links: &'static [&'static str],
    /// [`BodyInfo`]: mass, centre of mass and inertia about it, as the reader gave them.
    pub mass: f64,
    pub com: [f64; 3],
    pub inertia_about_com: [[f64; 3]; 3],
}

/// A whole chain as constant data.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstChain {
    pub base: &'static str,
    pub tip: &'static str,
    pub joints: &'static [ConstJoint],
    /// The tip frame in the last movable joint's frame.
    pub tip_origin: Transform<f64>,
    pub gravity: Vec3<f64>,
    /// Every URDF joint on the path base -> tip as `(name, type)`.
    pub urdf_path: &'static [(&'static str, &'static str)],
    pub links_fixed_to_base: &'static [&'static str],
}

#[cfg(feature = "std")]
impl ChainModel {
    /// The model a [`ConstChain`] describes: equal (`==`) to the one the URDF reader gave
    /// when the constant was generated, the chain parameters recomputed from the same
    /// `f64` values by [`ChainParams::new`].
    pub fn from_const(c: &ConstChain) -> Self {
        let params = ChainParams::new(
            c.joints
                .iter()
                .map(|j| (j.kind, j.origin, j.axis, j.inertia))
                .collect(),
            c.tip_origin,
            c.gravity,
        );
        ChainModel {
            base: c.base.to_string(),
            tip: c.tip.to_string(),
            joints: c
                .joints
                .iter()
                .map(|j| JointInfo {
                    name: j.name.to_string(),
                    kind: j.kind,
                    limits: j.limits,
                })
                .collect(),
            urdf_path: c
                .urdf_path
                .iter()
                .map(|(a, b)| (a.to_string(), b.to_string()))
                .collect(),
            bodies: c
                .joints
                .iter()
                .map(|j| BodyInfo {
                    joint: j.name.to_string(),
                    links: j.links.iter().map(|l| l.to_string()).collect(),
                    mass: j.mass,
                    com: j.com,
                    inertia_about_com: j.inertia_about_com,
                })
                .collect(),
            links_fixed_to_base: c
                .links_fixed_to_base
                .iter()
                .map(|l| l.to_string())
                .collect(),
            params,
        }
    }
}
