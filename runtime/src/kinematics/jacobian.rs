//! The screw (spatial) Jacobian (eq 19-21) and its time derivative (eq 38).

use super::joint::{joint_trig, screw_displacement};
use crate::algebra::{Quat, Twist, UnitDualQuat, Vec3};
use crate::model::ChainParams;
use crate::scalar::Scalar;

/// Fills `jac` (one twist per joint) with the screw Jacobian at `q` and returns the tip
/// pose, sharing the partial products of eq 18.
///
/// Column i is the current screw of joint i in the base frame,
/// `J_i = Ad(exp(q_1/2 s_10) ... exp(q_{i-1}/2 s_{i-1,0})) s_i0` (eq 19-21), so that the
/// tip twist is `(w; v0) = J qd`, `v0` the velocity of the body point at the base origin.
///
/// It is evaluated by propagating the joint frames, a unit quaternion `r` and a position
/// `p` per frame: the current screw of a revolute joint is `(a, p x a)` with
/// `a = r axis r*`, of a prismatic joint `(0, a)`, which is what `Ad` of the partial
/// product gives, at about half the operations of applying `Ad` to the dense base-frame
/// screws. [`screw_jacobian_adjoint`] is the literal form (the tests compare the two).
#[inline]
pub fn screw_jacobian<S: Scalar>(
    p: &ChainParams<S>,
    q: &[S],
    jac: &mut [Twist<S>],
) -> UnitDualQuat<S> {
    let mut r = Quat::identity();
    let mut pos = Vec3::zeros();
    for (i, (j, &qi)) in p.joints.iter().zip(q).enumerate() {
        pos += r.rotate(j.origin.trans);
        r = r * j.origin_rot;
        let a = r.rotate(j.axis);
        if j.kind.is_prismatic() {
            jac[i] = Twist::new(Vec3::zeros(), a);
            pos += a.scale(qi);
        } else {
            jac[i] = Twist::new(a, pos.cross(a));
            let t = joint_trig(qi);
            r = r * Quat::from_parts(t.cos_half, j.axis.scale(t.sin_half));
        }
    }
    pos += r.rotate(p.tip.trans);
    r = r * p.tip_rot;
    UnitDualQuat::from_rotation_translation(r, pos)
}

/// The screw Jacobian as eq 19-21 write it, `Ad` of the partial products of eq 18 applied
/// to the base-frame screws; equal to [`screw_jacobian`].
#[inline]
pub fn screw_jacobian_adjoint<S: Scalar>(
    p: &ChainParams<S>,
    q: &[S],
    jac: &mut [Twist<S>],
) -> UnitDualQuat<S> {
    let mut x = UnitDualQuat::identity();
    for (i, (j, &qi)) in p.joints.iter().zip(q).enumerate() {
        jac[i] = if i == 0 { j.screw0 } else { x.ad(j.screw0) };
        x = x * screw_displacement(j, qi);
    }
    x * p.x_c0
}

/// Fills `jdot` with the time derivative of the screw Jacobian along `qd` (eq 38):
/// `dJ_i/dt = V_{i-1} x J_i` (the `vec` cross of eq 12), with `V_{i-1} = sum_{k<i} J_k
/// qd_k` the twist of the body that carries joint i. Returns `J_dot qd`.
#[inline]
pub fn jacobian_derivative<S: Scalar>(
    jac: &[Twist<S>],
    qd: &[S],
    jdot: &mut [Twist<S>],
) -> Twist<S> {
    let mut v = Twist::zero();
    let mut jdot_qd = Twist::zero();
    for (i, (&ji, &qdi)) in jac.iter().zip(qd).enumerate() {
        jdot[i] = v.cross(ji);
        jdot_qd = jdot_qd + jdot[i].scale(qdi);
        v = v + ji.scale(qdi);
    }
    jdot_qd
}

/// `J_dot qd` alone: `sum_i (V_{i-1} x J_i) qd_i = sum_i V_{i-1} x (J_i qd_i)`.
#[inline]
pub fn jacobian_derivative_times_qd<S: Scalar>(jac: &[Twist<S>], qd: &[S]) -> Twist<S> {
    let mut v = Twist::zero();
    let mut acc = Twist::zero();
    for (&ji, &qdi) in jac.iter().zip(qd) {
        let vi = ji.scale(qdi);
        acc = acc + v.cross(vi);
        v = v + vi;
    }
    acc
}

/// The tip twist `J qd`.
#[inline]
pub fn tip_twist<S: Scalar>(jac: &[Twist<S>], qd: &[S]) -> Twist<S> {
    let mut v = Twist::zero();
    for (&ji, &qdi) in jac.iter().zip(qd) {
        v = v + ji.scale(qdi);
    }
    v
}

/// Turns the screw Jacobian `jac` into the tip Jacobian, in place, given the tip
/// position `p` (base coordinates): world-aligned at the tip, Pinocchio's
/// `LOCAL_WORLD_ALIGNED`. Column i becomes `(w_i; v0_i + w_i x p)`: the same angular
/// rows; the linear rows the velocity of the tip origin, `p_dot = v0 + w x p` (eq 23),
/// where the screw Jacobian's are that of the body point at the base origin.
#[inline]
pub fn tip_jacobian<S: Scalar>(jac: &mut [Twist<S>], p: Vec3<S>) {
    for j in jac {
        *j = Twist::new(j.re, j.du + j.re.cross(p));
    }
}

/// Turns `jdot`, the screw Jacobian's derivative along `qd` ([`jacobian_derivative`]),
/// into the derivative of [`tip_jacobian`], in place, given the screw Jacobian `jac` and
/// the tip position `p`: column i becomes `(w_dot_i; v0_dot_i + w_dot_i x p + w_i x
/// p_dot)`, with `p_dot = v0 + w x p` from the tip twist `(w; v0) = J qd`. (Pinocchio's
/// `getFrameJacobianTimeVariation` in `LOCAL_WORLD_ALIGNED`.)
#[inline]
pub fn tip_jacobian_derivative<S: Scalar>(
    jac: &[Twist<S>],
    jdot: &mut [Twist<S>],
    qd: &[S],
    p: Vec3<S>,
) {
    let v = tip_twist(jac, qd);
    let p_dot = v.du + v.re.cross(p);
    for (jd, j) in jdot.iter_mut().zip(jac) {
        *jd = Twist::new(jd.re, jd.du + jd.re.cross(p) + j.re.cross(p_dot));
    }
}

/// The pose, screw Jacobian and `J_dot qd` in one pass (what a resolved-acceleration
/// controller needs each tick).
#[inline]
pub fn kinematics<S: Scalar>(
    p: &ChainParams<S>,
    q: &[S],
    qd: &[S],
    jac: &mut [Twist<S>],
) -> (UnitDualQuat<S>, Twist<S>) {
    let x = screw_jacobian(p, q, jac);
    let jdqd = jacobian_derivative_times_qd(jac, qd);
    (x, jdqd)
}
