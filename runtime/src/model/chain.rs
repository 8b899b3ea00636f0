//! The constant model of a serial chain: what the algorithms read, generic over the
//! scalar, apart from the per-call workspace (`crate::workspace`).

pub use super::joint::{JointKind, JointLimits};
use crate::algebra::{
    Mat3, Motion, PureDualQuat, Quat, RigidInertia, Transform, UnitDualQuat, Vec3,
};
use crate::scalar::Scalar;

/// Everything an algorithm needs of one movable joint and the body it moves.
#[derive(Clone, Debug, PartialEq)]
pub struct JointParams<S> {
    pub kind: JointKind,
    /// Pose of the joint frame (= its child link frame) at `q = 0` in the frame of the
    /// previous movable joint (the base frame for the first joint), fixed joints between
    /// the two composed in.
    pub origin: Transform<S>,
    /// The rotation of `origin` as a unit quaternion.
    pub origin_rot: Quat<S>,
    /// Unit joint axis in the joint frame.
    pub axis: Vec3<S>,
    /// Motion subspace in the joint frame: `(axis, 0)` revolute, `(0, axis)` prismatic.
    pub subspace: Motion<S>,
    /// `Some(k)` when the subspace is a signed unit vector `+-e_k` of the 6-vector
    /// `(w, v)` (`k < 3` angular, `k >= 3` linear): the joint axis lies on a coordinate
    /// axis of the joint frame, as in most URDFs. The articulated-body algorithm then
    /// knows row and column `k` of `I^a = I^A - U U^T / D` to be exactly zero. Derived
    /// from `subspace` by [`ChainParams::new`], like `origin_rot` and `screw0` from their
    /// sources: parameters edited by hand must keep it in step.
    pub subspace_index: Option<usize>,
    /// The joint screw `s_i0` in the base frame at `q = 0` (eq 17): `(a, p x a)` for a
    /// revolute joint through point `p` with axis `a`, `(0, a)` for a prismatic joint.
    pub screw0: PureDualQuat<S>,
    /// Lumped inertia of the body this joint moves, in the joint frame.
    pub inertia: RigidInertia<S>,
}

/// The constant parameters of a chain, in the scalar the algorithms run on.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainParams<S> {
    pub joints: Vec<JointParams<S>>,
    /// Pose of the tip frame in the frame of the last movable joint.
    pub tip: Transform<S>,
    /// The rotation of `tip` as a unit quaternion.
    pub tip_rot: Quat<S>,
    /// Tip pose at `q = 0`, `x_c0` of eq 18.
    pub x_c0: UnitDualQuat<S>,
    /// Gravity acceleration in the base frame.
    pub gravity: Vec3<S>,
}

impl<S: Scalar> ChainParams<S> {
    #[inline(always)]
    pub fn dof(&self) -> usize {
        self.joints.len()
    }
}

/// `Some(k)` when `m` is `+-e_k` of `(w, v)` exactly.
fn unit_index(m: &Motion<f64>) -> Option<usize> {
    let c = [m.re.x, m.re.y, m.re.z, m.du.x, m.du.y, m.du.z];
    let mut nonzero = (0..6).filter(|&k| c[k] != 0.0);
    match (nonzero.next(), nonzero.next()) {
        (Some(k), None) if c[k].abs() == 1.0 => Some(k),
        _ => None,
    }
}

/// What [`ChainParams::new`] takes per joint: kind, origin, unit axis, lumped inertia.
pub type JointSpec = (JointKind, Transform<f64>, Vec3<f64>, RigidInertia<f64>);

impl ChainParams<f64> {
    /// The same parameters in another scalar type (e.g. the symbolic one of the code
    /// generator, where they become constants).
    pub fn cast<T: Scalar>(&self) -> ChainParams<T> {
        let c = T::from_f64;
        ChainParams {
            joints: self
                .joints
                .iter()
                .map(|j| JointParams {
                    kind: j.kind,
                    origin: j.origin.map(c),
                    origin_rot: j.origin_rot.map(c),
                    axis: j.axis.map(c),
                    subspace: j.subspace.map(c),
                    subspace_index: j.subspace_index,
                    screw0: j.screw0.map(c),
                    inertia: j.inertia.map(c),
                })
                .collect(),
            tip: self.tip.map(c),
            tip_rot: self.tip_rot.map(c),
            x_c0: self.x_c0.map(c),
            gravity: self.gravity.map(c),
        }
    }

    /// Builds the parameters from per-joint origins, axes and inertias, precomputing the
    /// screws `s_i0` (eq 17) and `x_c0` (eq 18).
    pub fn new(joints: Vec<JointSpec>, tip: Transform<f64>, gravity: Vec3<f64>) -> Self {
        let mut frame = Transform::identity();
        let mut out = Vec::with_capacity(joints.len());
        for (kind, origin, axis, inertia) in joints {
            frame = frame.compose(&origin);
            let a0 = frame.rot.mul_vec(axis);
            let p0 = frame.trans;
            let (subspace, screw0) = if kind.is_prismatic() {
                (
                    Motion::new(Vec3::zeros(), axis),
                    PureDualQuat::new(Vec3::zeros(), a0),
                )
            } else {
                (
                    Motion::new(axis, Vec3::zeros()),
                    PureDualQuat::new(a0, p0.cross(a0)),
                )
            };
            out.push(JointParams {
                kind,
                origin,
                origin_rot: Quat::from_rotation_matrix(&origin.rot),
                axis,
                subspace_index: unit_index(&subspace),
                subspace,
                screw0,
                inertia,
            });
        }
        let tip_frame = frame.compose(&tip);
        let x_c0 = transform_to_udq(&tip_frame);
        ChainParams {
            joints: out,
            tip,
            tip_rot: Quat::from_rotation_matrix(&tip.rot),
            x_c0,
            gravity,
        }
    }
}

/// A rigid transform as a unit dual quaternion.
pub fn transform_to_udq(t: &Transform<f64>) -> UnitDualQuat<f64> {
    UnitDualQuat::from_rotation_translation(Quat::from_rotation_matrix(&t.rot), t.trans)
}

/// How close (rad) an rpy angle must be to a multiple of pi/2 to be taken as exactly that
/// multiple: only the rounding of the f64 nearest to it (`1.5707963267948966`,
/// `3.141592653589793`), whose sine or cosine libm would give as 6e-17 instead of 0.
/// Values written short, like Baxter's `1.57079632679` (4.9e-12 off), are kept as written:
/// snapping them would move the model by up to 2.5e-9 in `qdd_aba` against Pinocchio.
pub const QUARTER_TURN_SNAP: f64 = 4.0 * f64::EPSILON;

/// `(sin a, cos a)`, exact (0, +-1) when `a` is within [`QUARTER_TURN_SNAP`] of a multiple
/// of pi/2.
pub fn snapped_sin_cos(a: f64) -> (f64, f64) {
    snapped_sin_cos_within(a, QUARTER_TURN_SNAP)
}

/// `(sin a, cos a)`, exact (0, +-1) when `a` is within `tol` (at least
/// [`QUARTER_TURN_SNAP`]) of a multiple of pi/2.
pub fn snapped_sin_cos_within(a: f64, tol: f64) -> (f64, f64) {
    let tol = tol.max(QUARTER_TURN_SNAP);
    let k = (a / core::f64::consts::FRAC_PI_2).round();
    if (a - k * core::f64::consts::FRAC_PI_2).abs() <= tol && k.abs() < 1e6 {
        match (k as i64).rem_euclid(4) {
            0 => (0.0, 1.0),
            1 => (1.0, 0.0),
            2 => (0.0, -1.0),
            _ => (-1.0, 0.0),
        }
    } else {
        a.sin_cos()
    }
}

/// `R = Rz(yaw) Ry(pitch) Rx(roll)`: URDF's fixed-axis roll-pitch-yaw (angles near a
/// multiple of pi/2 snapped, see [`QUARTER_TURN_SNAP`]).
pub fn rpy_to_matrix(rpy: [f64; 3]) -> Mat3<f64> {
    rpy_to_matrix_snapped(rpy, QUARTER_TURN_SNAP)
}

/// [`rpy_to_matrix`] with angles within `tol` of a multiple of pi/2 taken as exactly that
/// multiple (the opt-in `snap_angles` of the URDF reader).
pub fn rpy_to_matrix_snapped(rpy: [f64; 3], tol: f64) -> Mat3<f64> {
    let (sr, cr) = snapped_sin_cos_within(rpy[0], tol);
    let (sp, cp) = snapped_sin_cos_within(rpy[1], tol);
    let (sy, cy) = snapped_sin_cos_within(rpy[2], tol);
    Mat3 {
        m: [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ],
    }
}

/// A movable joint of the chain, as named in the URDF.
#[derive(Clone, Debug, PartialEq)]
pub struct JointInfo {
    pub name: String,
    pub kind: JointKind,
    pub limits: JointLimits,
}

/// One lumped rigid body: the links it holds and its inertia in the frame of the joint
/// that moves it.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyInfo {
    pub joint: String,
    pub links: Vec<String>,
    pub mass: f64,
    pub com: [f64; 3],
    pub inertia_about_com: [[f64; 3]; 3],
}

/// A serial chain read from a URDF: names, limits and the constant parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainModel {
    pub base: String,
    pub tip: String,
    pub joints: Vec<JointInfo>,
    /// Every URDF joint on the path base -> tip as `(name, type)`, fixed ones included.
    pub urdf_path: Vec<(String, String)>,
    pub bodies: Vec<BodyInfo>,
    /// Links rigidly attached to the base (they influence no value).
    pub links_fixed_to_base: Vec<String>,
    pub params: ChainParams<f64>,
}

impl ChainModel {
    pub fn dof(&self) -> usize {
        self.joints.len()
    }
    /// The gravity acceleration in the base frame, m/s^2 (by default
    /// [`GRAVITY`](super::GRAVITY), `(0, 0, -9.81)`).
    pub fn gravity(&self) -> [f64; 3] {
        self.params.gravity.to_array()
    }
    /// The same chain under another gravity (base frame, m/s^2; a wall- or
    /// ceiling-mounted arm): every dynamics function of the generic path then uses it. An
    /// error if a component is not finite.
    pub fn with_gravity(mut self, gravity: [f64; 3]) -> Result<Self, super::ModelError> {
        self.params.gravity = Vec3::from_f64(super::urdf::check_gravity(gravity)?);
        Ok(self)
    }
    pub fn joint_names(&self) -> Vec<&str> {
        self.joints.iter().map(|j| j.name.as_str()).collect()
    }
    /// The first joint from which every body outward has neither mass nor inertia (a
    /// kinematics-only URDF: from joint 0). Each such joint's row of the mass matrix is
    /// zero, so `M(q)` is singular at every `q` and forward dynamics is undefined.
    pub fn massless_from(&self) -> Option<usize> {
        let params = &self.params;
        let is_massless = |i: &crate::algebra::RigidInertia<f64>| {
            let o = &i.i_o;
            i.mass == 0.0
                && [i.h.x, i.h.y, i.h.z, o.xx, o.yy, o.zz, o.xy, o.xz, o.yz]
                    .iter()
                    .all(|v| *v == 0.0)
        };
        let mut first = None;
        for (k, j) in params.joints.iter().enumerate().rev() {
            if is_massless(&j.inertia) {
                first = Some(k);
            } else {
                break;
            }
        }
        first
    }
}
