//! Forward dynamics: the articulated-body algorithm (Featherstone 2008, table 7.1) and,
//! for short chains, the mass matrix and its `L D L^T` factors.

use crate::algebra::{cross_force, ArticulatedInertia, Motion, Vec3};
use crate::dynamics::derivatives::{
    articulated_step, ldl_factor, ldl_solve, DENSE_INVERSE_MAX_DOF,
};
use crate::kinematics::joint_transform;
use crate::model::ChainParams;
use crate::scalar::Scalar;
use crate::workspace::Workspace;

/// Forward dynamics `qdd = M(q)^-1 (tau - h(q, qd))`, written into `qdd`: for `n <=`
/// [`DENSE_INVERSE_MAX_DOF`] [`forward_dynamics_dense`], else [`aba`], whose cost grows
/// as `n` and not `n^3`. The choice depends on `n` only, so both paths (and the traced
/// code) run the same operations. A singular mass matrix (a body with no inertia about
/// its joint axis) makes the result non-finite.
#[inline]
pub fn forward_dynamics<S: Scalar>(
    p: &ChainParams<S>,
    ws: &mut Workspace<S>,
    q: &[S],
    qd: &[S],
    tau: &[S],
    qdd: &mut [S],
) {
    if p.dof() <= DENSE_INVERSE_MAX_DOF {
        forward_dynamics_dense(p, ws, q, qd, tau, qdd)
    } else {
        aba(p, ws, q, qd, tau, qdd)
    }
}

/// `qdd = M^-1 (tau - h)` as [`mass_matrix`](crate::dynamics::mass_matrix) (CRBA),
/// [`nonlinear_effects`](crate::dynamics::nonlinear_effects) (RNEA at `qdd = 0`) and
/// the `L D L^T` solve ([`ldl_factor`], [`ldl_solve`]), CRBA reusing RNEA's joint
/// transforms. On a 7-joint arm this is fewer operations than [`aba`],
/// with a shorter chain of dependent ones (docs/generator.md); a pivot below `1e-12
/// tr(M)` makes every entry NaN.
#[inline]
pub fn forward_dynamics_dense<S: Scalar>(
    p: &ChainParams<S>,
    ws: &mut Workspace<S>,
    q: &[S],
    qd: &[S],
    tau: &[S],
    qdd: &mut [S],
) {
    let mut m = core::mem::take(&mut ws.mat_m);
    super::rnea::nonlinear_effects(p, ws, q, qd, qdd);
    // RNEA has left the joint transforms at `q` in `ws.x`
    super::crba::mass_matrix_of_transforms(p, ws, &mut m);
    for (x, &t) in qdd.iter_mut().zip(tau) {
        *x = t - *x;
    }
    ldl_factor(ws, &m);
    ldl_solve(ws, qdd);
    ws.mat_m = m;
}

/// `qdd = M(q)^-1 (tau - h(q, qd))`, written into `qdd`, in O(n).
///
/// Pass 1: velocities `v_i`, bias accelerations `c_i = v_i x S_i qd_i`, `I^A_i = I_i`,
/// `p^A_i = v_i x* I_i v_i`. Pass 2 (tip to base): `U_i = I^A_i S_i`, `D_i = S_i^T U_i`,
/// `u_i = tau_i - S_i^T p^A_i`, and the parent receives `X^*(I^A - U U^T / D) X` and
/// `X^*(p^A + I^a c + U u / D)`. Pass 3: `a_i = X_i a_{i-1} + c_i`,
/// `qdd_i = (u_i - U_i^T a_i) / D_i`, `a_i += S_i qdd_i`, from `a_0 = -gravity`.
///
/// Where the joint axis lies on a coordinate axis `k` of the joint frame, row and column
/// `k` of `I^a = I^A - U U^T / D` are set to the zeros that `I^a S = 0` makes them
/// ([`crate::algebra::ArticulatedInertia::zero_row_column`]), so that they fold in the
/// generated code.
///
/// A body with no inertia about its joint axis (`D_i = 0`) makes the result non-finite;
/// callers that take outside models check for that (`crate::generic`).
#[inline]
pub fn aba<S: Scalar>(
    p: &ChainParams<S>,
    ws: &mut Workspace<S>,
    q: &[S],
    qd: &[S],
    tau: &[S],
    qdd: &mut [S],
) {
    let n = p.dof();
    for i in 0..n {
        let j = &p.joints[i];
        let x = joint_transform(j, q[i]);
        let vj = j.subspace.scale(qd[i]);
        let v_parent = if i == 0 { Motion::zero() } else { ws.v[i - 1] };
        let v = x.motion_to_child(&v_parent) + vj;
        ws.c[i] = v.cross(vj);
        ws.ia[i] = ArticulatedInertia::from_rigid(&j.inertia);
        let iv = j.inertia.mul_motion(&v);
        ws.f[i] = cross_force(&v, &iv);
        ws.x[i] = x;
        ws.v[i] = v;
    }
    for i in (0..n).rev() {
        let i_a = articulated_step(p, ws, i);
        let s = &p.joints[i].subspace;
        let ui = tau[i] - ws.f[i].dot_motion(s);
        ws.u_scalar[i] = ui;
        if let Some(i_a) = i_a {
            let p_a = ws.f[i] + i_a.mul_motion(&ws.c[i]) + ws.u[i].scale(ui * ws.d_inv[i]);
            let fp = ws.x[i].force_to_parent(&p_a);
            ws.f[i - 1] += fp;
        }
    }
    let mut a_parent = Motion::new(Vec3::zeros(), -p.gravity);
    for i in 0..n {
        let s = p.joints[i].subspace;
        let a = ws.x[i].motion_to_child(&a_parent) + ws.c[i];
        let qddi = (ws.u_scalar[i] - ws.u[i].dot_motion(&a)) * ws.d_inv[i];
        qdd[i] = qddi;
        a_parent = a + s.scale(qddi);
    }
}
