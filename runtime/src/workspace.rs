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
    /// Dynamics derivatives (`dynamics::derivatives`), base coordinates: joint axes `S_i`,
    /// their rates `S'_i`, `psi_i`, the bodies' inertia rates and momenta.
    pub s: Vec<Motion<S>>,
    pub sdot: Vec<Motion<S>>,
    pub psi: Vec<Motion<S>>,
    pub icdot: Vec<RigidInertia<S>>,
    pub hc: Vec<Wrench<S>>,
    /// Composite inertias in base coordinates, and per row `I^c_i S_i` (for the mass
    /// matrix of `aba_derivatives`).
    pub icc: Vec<RigidInertia<S>>,
    pub ic_s: Vec<Wrench<S>>,
    /// The per-joint results of the derivatives' passes base to tip
    /// (`derivatives::rnea_derivative_terms`).
    pub terms: Vec<S>,
    /// `M^-1` columns' bias forces and accelerations (`mass_matrix_inverse`).
    pub fm: Vec<Wrench<S>>,
    pub am: Vec<Motion<S>>,
    /// `qdd` and two n x n matrices (`aba_derivatives`).
    pub qdd: Vec<S>,
    pub mat_a: Vec<S>,
    pub mat_b: Vec<S>,
    /// `M`, its `L D L^T` factors (`L`, `L D`, `L^-1`, `D^-1`) (`symmetric_inverse`).
    pub mat_m: Vec<S>,
    pub mat_l: Vec<S>,
    pub mat_ld: Vec<S>,
    pub mat_x: Vec<S>,
    pub ldl_d_inv: Vec<S>,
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
            s: vec![Motion::zero(); n],
            sdot: vec![Motion::zero(); n],
            psi: vec![Motion::zero(); n],
            icdot: vec![RigidInertia::zero(); n],
            hc: vec![Wrench::zero(); n],
            icc: vec![RigidInertia::zero(); n],
            ic_s: vec![Wrench::zero(); n],
            terms: vec![z; crate::dynamics::sweep::TERMS_PER_JOINT * n],
            fm: vec![Wrench::zero(); n],
            am: vec![Motion::zero(); n],
            qdd: vec![z; n],
            mat_a: vec![z; n * n],
            mat_b: vec![z; n * n],
            mat_m: vec![z; n * n],
            mat_l: vec![z; n * n],
            mat_ld: vec![z; n * n],
            mat_x: vec![z; n * n],
            ldl_d_inv: vec![z; n],
        }
    }
}
