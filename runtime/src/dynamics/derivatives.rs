//! First-order derivatives of inverse and forward dynamics, analytically: the recursions
//! of Carpentier and Mansard ("Analytical derivatives of rigid body dynamics algorithms",
//! RSS 2018), derived here for a serial chain and written once over [`Scalar`] (the code
//! generator traces these same functions).
//!
//! All quantities of [`rnea_derivatives`] are in base coordinates, where a joint's motion
//! acts on everything outboard of it as one rigid displacement. With `S_i` the base-frame
//! axis of joint i (a column of the screw Jacobian, eq 19-21), `v_i`, `a_i` the spatial
//! velocity and acceleration of body i (`a_0 = -g`), `I_i` its inertia and
//! `f_i = I_i a_i + v_i x* I_i v_i`:
//!
//! - `dS_k/dq_j = S_j x S_k` (`j <= k`), and `S'_j = v_{j-1} x S_j` (its time derivative);
//! - `dv_k/dq_j = S_j x (v_k - v_{j-1})`,
//!   `da_k/dq_j = S_j x (a_k - a_{j-1}) + S'_j x (v_k - v_{j-1})` (`j <= k`);
//! - `dv_k/dqd_j = S_j`, `da_k/dqd_j = 2 S'_j + S_j x v_k` (`j <= k`).
//!
//! Splitting each change into the rigid displacement (under which `f_k` turns as
//! `S_j x* f_k` and the pairing `S_i . F_i` is invariant) and the rest gives, with the
//! composite sums `F_i`, `I^c_i` over the bodies from i outward,
//! `psi_j = a_{j-1} x S_j + v_{j-1} x S'_j`, and the composite Coriolis map
//! `B^c_i y = I'^c_i y + y x* h^c_i` (`I'` the rate of the inertia, [`RigidInertia::rate`],
//! `h^c` the composite momentum):
//!
//! | entry | `j <= i` | `j > i` |
//! |---|---|---|
//! | `d tau_i / d q_j` | `S_i . (I^c_i psi_j + B^c_i S'_j)` | `S_i . (S_j x* F_j + I^c_j psi_j + B^c_j S'_j)` |
//! | `d tau_i / d qd_j` | `S_i . (2 I^c_i S'_j + B^c_i S_j)` | `S_i . (2 I^c_j S'_j + B^c_j S_j)` |
//!
//! The `j <= i` entries are dot products of `psi_j, S'_j, S_j` with the per-row vectors
//! `I^c_i S_i` and `(B^c_i)^T S_i`, so the whole is O(n) spatial operations plus
//! O(n^2) six-term dot products.
//!
//! Forward dynamics follows from `M(q) ABA(q, qd, tau) + h(q, qd) = tau`:
//! `d qdd/d(q, qd) = -M^-1 d tau/d(q, qd)` at `qdd = ABA(q, qd, tau)`
//! ([`aba_derivatives`]), with `M^-1` from [`mass_matrix_inverse`].

use crate::algebra::{cross_force, ArticulatedInertia, Motion, Transform, Vec3};
use crate::dynamics::aba;
use crate::kinematics::joint_transform;
use crate::model::ChainParams;
use crate::scalar::Scalar;
use crate::workspace::Workspace;

/// `d tau / d q` and `d tau / d qd` of `tau = RNEA(q, qd, qdd)`, row-major n x n
/// (`dtau_dq[i n + j] = d tau_i / d q_j`). (`d tau / d qdd` is the mass matrix.)
#[inline]
pub fn rnea_derivatives<S: Scalar>(
    p: &ChainParams<S>,
    ws: &mut Workspace<S>,
    q: &[S],
    qd: &[S],
    qdd: &[S],
    dtau_dq: &mut [S],
    dtau_dqd: &mut [S],
) {
    let n = p.dof();
    let mut ox = Transform::identity();
    let mut v = Motion::zero();
    let mut a = Motion::new(Vec3::zeros(), -p.gravity);
    for i in 0..n {
        let j = &p.joints[i];
        ox = ox.compose(&joint_transform(j, q[i]));
        let s = ox.motion_to_parent(&j.subspace);
        let sdot = v.cross(s);
        ws.psi[i] = a.cross(s) + v.cross(sdot);
        v = v + s.scale(qd[i]);
        a = a + s.scale(qdd[i]) + sdot.scale(qd[i]);
        let inertia = j.inertia.to_parent(&ox);
        let h = inertia.mul_motion(&v);
        ws.f[i] = inertia.mul_motion(&a) + cross_force(&v, &h);
        ws.hc[i] = h;
        ws.icdot[i] = inertia.rate(&v);
        ws.ic[i] = inertia;
        ws.s[i] = s;
        ws.sdot[i] = sdot;
    }
    for i in (0..n).rev() {
        if i + 1 < n {
            ws.ic[i] = ws.ic[i].add(&ws.ic[i + 1]);
            ws.icdot[i] = ws.icdot[i].add(&ws.icdot[i + 1]);
            let (h, f) = (ws.hc[i + 1], ws.f[i + 1]);
            ws.hc[i] += h;
            ws.f[i] += f;
        }
        let (s, sdot, psi) = (ws.s[i], ws.sdot[i], ws.psi[i]);
        let (ic, icdot, hc) = (ws.ic[i], ws.icdot[i], ws.hc[i]);
        // I^c S, and B^c S = I'^c S + S x* h^c, (B^c)^T S = I'^c S - S x* h^c.
        let ic_s = ic.mul_motion(&s);
        let icdot_s = icdot.mul_motion(&s);
        let s_h = cross_force(&s, &hc);
        let bt_s = icdot_s - s_h;
        let b_s = icdot_s + s_h;
        let b_sdot = icdot.mul_motion(&sdot) + cross_force(&sdot, &hc);
        ws.dh[i] = cross_force(&s, &ws.f[i]) + ic.mul_motion(&psi) + b_sdot;
        let ic_sdot = ic.mul_motion(&sdot);
        ws.dk[i] = ic_sdot + ic_sdot + b_s;
        let row = i * n;
        for k in 0..=i {
            dtau_dq[row + k] = ic_s.dot_motion(&ws.psi[k]) + bt_s.dot_motion(&ws.sdot[k]);
            dtau_dqd[row + k] = ic_s.dot_motion(&ws.sdot[k]).twice() + bt_s.dot_motion(&ws.s[k]);
        }
        for k in i + 1..n {
            dtau_dq[row + k] = ws.dh[k].dot_motion(&s);
            dtau_dqd[row + k] = ws.dk[k].dot_motion(&s);
        }
    }
}

/// One step of the articulated-body inertia pass (tip to base), shared with
/// [`aba`](crate::dynamics::aba) so that a traced function computing both does the work once:
/// `U_i = I^A_i S_i`, `D_i^-1`, and (below the base) the parent's
/// `I^A += X^*(I^a_i) X` with `I^a_i = I^A_i - U U^T / D`, which it returns.
#[inline(always)]
pub(crate) fn articulated_step<S: Scalar>(
    p: &ChainParams<S>,
    ws: &mut Workspace<S>,
    i: usize,
) -> Option<ArticulatedInertia<S>> {
    let s = &p.joints[i].subspace;
    let ia = ws.ia[i];
    let u = ia.mul_motion(s);
    let d_inv = S::one() / u.dot_motion(s);
    ws.u[i] = u;
    ws.d_inv[i] = d_inv;
    if i == 0 {
        return None;
    }
    let i_a = ia.sub_outer(&u, d_inv);
    let up = i_a.to_parent(&ws.x[i]);
    ws.ia[i - 1] = ws.ia[i - 1].add(&up);
    Some(i_a)
}

/// The inverse mass matrix `M(q)^-1`, row-major n x n, in one articulated-body sweep and
/// one outward sweep, without forming or factoring `M` (Carpentier, "Analytical inverse
/// of the joint space inertia matrix", 2018).
///
/// Column k of `M^-1` is ABA's `qdd` for `tau = e_k` with no velocity or gravity. Inward,
/// with `F^k_i` the bias force that unit torque at joint k exerts on body i's articulated
/// body: `m_ik = D_i^-1 (delta_ik - S_i^T F^k_i)` and
/// `F^k_{i-1} = X_i^*(F^k_i + U_i m_ik)` (`k >= i`). Outward, with `A^k_i` the
/// acceleration of body i: `(M^-1)_ik = m_ik - D_i^-1 U_i^T X_i A^k_{i-1}` and
/// `A^k_i = X_i A^k_{i-1} + S_i (M^-1)_ik`. The upper triangle is computed, the lower
/// copied. A body with no inertia about its joint axis makes the result non-finite.
#[inline]
pub fn mass_matrix_inverse<S: Scalar>(
    p: &ChainParams<S>,
    ws: &mut Workspace<S>,
    q: &[S],
    minv: &mut [S],
) {
    let n = p.dof();
    for i in 0..n {
        let j = &p.joints[i];
        ws.x[i] = joint_transform(j, q[i]);
        ws.ia[i] = ArticulatedInertia::from_rigid(&j.inertia);
    }
    for i in (0..n).rev() {
        articulated_step(p, ws, i);
        let s = &p.joints[i].subspace;
        let (u, d_inv) = (ws.u[i], ws.d_inv[i]);
        let row = i * n;
        minv[row + i] = d_inv;
        for k in i + 1..n {
            minv[row + k] = -(d_inv * ws.fm[k].dot_motion(s));
        }
        if i > 0 {
            let x = ws.x[i];
            ws.fm[i] = x.force_to_parent(&u.scale(d_inv));
            for k in i + 1..n {
                ws.fm[k] = x.force_to_parent(&(ws.fm[k] + u.scale(minv[row + k])));
            }
        }
    }
    for i in 0..n {
        let s = p.joints[i].subspace;
        let (u, d_inv) = (ws.u[i], ws.d_inv[i]);
        let row = i * n;
        for k in i..n {
            let a = if i == 0 {
                Motion::zero()
            } else {
                ws.x[i].motion_to_child(&ws.am[k])
            };
            let m = minv[row + k] - d_inv * u.dot_motion(&a);
            minv[row + k] = m;
            ws.am[k] = a + s.scale(m);
        }
    }
    for i in 0..n {
        for k in 0..i {
            minv[i * n + k] = minv[k * n + i];
        }
    }
}

/// `d qdd / d q`, `d qdd / d qd` of `qdd = ABA(q, qd, tau)` and `M(q)^-1` (`= d qdd / d tau`),
/// row-major n x n: `-M^-1 d tau/d(q, qd)` with the RNEA derivatives taken at
/// `qdd = ABA(q, qd, tau)`.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn aba_derivatives<S: Scalar>(
    p: &ChainParams<S>,
    ws: &mut Workspace<S>,
    q: &[S],
    qd: &[S],
    tau: &[S],
    dqdd_dq: &mut [S],
    dqdd_dqd: &mut [S],
    minv: &mut [S],
) {
    let n = p.dof();
    let mut qdd = core::mem::take(&mut ws.qdd);
    let mut dq = core::mem::take(&mut ws.mat_a);
    let mut dqd = core::mem::take(&mut ws.mat_b);
    aba(p, ws, q, qd, tau, &mut qdd);
    rnea_derivatives(p, ws, q, qd, &qdd, &mut dq, &mut dqd);
    mass_matrix_inverse(p, ws, q, minv);
    for i in 0..n {
        for j in 0..n {
            let (mut x, mut y) = (S::zero(), S::zero());
            for k in 0..n {
                let m = minv[i * n + k];
                x += m * dq[k * n + j];
                y += m * dqd[k * n + j];
            }
            dqdd_dq[i * n + j] = -x;
            dqdd_dqd[i * n + j] = -y;
        }
    }
    ws.qdd = qdd;
    ws.mat_a = dq;
    ws.mat_b = dqd;
}
