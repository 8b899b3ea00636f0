//! The per-call workspace of the generic algorithms, allocated once per model
//! (Pinocchio's `Data`): no algorithm allocates when it runs.

use crate::algebra::{ArticulatedInertia, Motion, RigidInertia, Transform, Twist, Wrench};
use crate::model::ChainParams;
use crate::scalar::Scalar;

/// Scratch space sized for one chain.
#[derive(Clone, Debug)]
pub struct Workspace<S> {
    /// Joint transforms `X_i` (frame i in frame i-1) at the current `q`.
    pub x: Vec<Transform<S>>,
    /// Body velocities and accelerations in body frames.
    pub v: Vec<Motion<S>>,
    pub a: Vec<Motion<S>>,
    /// Body wrenches (RNEA), bias forces (ABA).
    pub f: Vec<Wrench<S>>,
    /// Composite rigid-body inertias (CRBA).
    pub ic: Vec<RigidInertia<S>>,
    /// Articulated-body inertias and the ABA quantities `U_i`, `D_i^-1`, `u_i`, `c_i`.
    pub ia: Vec<ArticulatedInertia<S>>,
    pub u: Vec<Wrench<S>>,
    pub d_inv: Vec<S>,
    pub u_scalar: Vec<S>,
    pub c: Vec<Motion<S>>,
    /// Jacobian columns (screw Jacobian, base frame).
    pub jac: Vec<Twist<S>>,
    /// Jacobian derivative columns.
    pub jdot: Vec<Twist<S>>,
    /// A vector of zeros of length n (qd = 0 or qdd = 0 arguments).
    pub zeros: Vec<S>,
}

impl<S: Scalar> Workspace<S> {
    pub fn new(params: &ChainParams<S>) -> Self {
        let n = params.dof();
        let z = S::zero();
        let ai = ArticulatedInertia::from_rigid(&RigidInertia::zero());
        Self {
            x: vec![Transform::identity(); n],
            v: vec![Motion::zero(); n],
            a: vec![Motion::zero(); n],
            f: vec![Wrench::zero(); n],
            ic: vec![RigidInertia::zero(); n],
            ia: vec![ai; n],
            u: vec![Wrench::zero(); n],
            d_inv: vec![z; n],
            u_scalar: vec![z; n],
            c: vec![Motion::zero(); n],
            jac: vec![Twist::zero(); n],
            jdot: vec![Twist::zero(); n],
            zeros: vec![z; n],
        }
    }
}
