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
//! `B^c_i y = I'^c_i y + y x* h^c_i` (`I'` the rate of the inertia,
//! [`RigidInertia::rate`](crate::algebra::RigidInertia::rate), `h^c` the composite
//! momentum):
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
//! `d qdd/d(q, qd) = -M^-1 d tau/d(q, qd)` at `qdd = ABA(q, qd, tau)` ([`aba_derivatives`],
//! which takes `M`, `h` and so `qdd` from the same passes). [`mass_matrix_inverse`] is
//! `M^-1` on its own: the `L D L^T` inverse of the composite-rigid-body `M` up to
//! [`DENSE_INVERSE_MAX_DOF`] joints, the articulated-body sweeps above.

use super::sweep::wrench_to_array;
pub use super::sweep::{derivative_sweep, TERMS_PER_JOINT};
use crate::algebra::dense::neg_product;
use crate::algebra::{
    cross_force, ArticulatedInertia, Motion, RigidInertia, Transform, Vec3, Wrench,
};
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
    let mut terms = core::mem::take(&mut ws.terms);
    rnea_derivative_terms(p, ws, q, qd, qdd, &mut terms);
    derivative_sweep(p.dof(), &mut terms, dtau_dq, dtau_dqd);
    ws.terms = terms;
}

/// The robot-specific part of [`rnea_derivatives`], which the code generator traces: the
/// two passes base to tip, whose per-joint results it leaves in `terms`
/// ([`TERMS_PER_JOINT`] `n` entries, laid out as [`derivative_sweep`] reads them). The
/// passes tip to base are [`derivative_sweep`], the same for every robot.
#[inline]
pub fn rnea_derivative_terms<S: Scalar>(
    p: &ChainParams<S>,
    ws: &mut Workspace<S>,
    q: &[S],
    qd: &[S],
    qdd: &[S],
    terms: &mut [S],
) {
    base_frame_motion(p, ws, q, qd);
    base_frame_forces(p, ws, qd, qdd);
    write_terms(ws, terms);
}

/// The per-joint results of passes 1 and 2 into `terms` ([`TERMS_PER_JOINT`] each).
#[inline(always)]
fn write_terms<S: Scalar>(ws: &Workspace<S>, terms: &mut [S]) {
    for (i, t) in terms
        .chunks_exact_mut(TERMS_PER_JOINT)
        .take(ws.s.len())
        .enumerate()
    {
        t[0..6].copy_from_slice(&ws.s[i].to_array());
        t[6..12].copy_from_slice(&ws.sdot[i].to_array());
        t[12..18].copy_from_slice(&ws.psi[i].to_array());
        t[18..24].copy_from_slice(&wrench_to_array(&ws.f[i]));
        t[24..34].copy_from_slice(&inertia_to_array(&ws.ic[i]));
        t[34..44].copy_from_slice(&inertia_to_array(&ws.icdot[i]));
        t[44..50].copy_from_slice(&wrench_to_array(&ws.hc[i]));
    }
}

/// `(mass, h, I_o)` of an inertia, `I_o` as `xx yy zz xy xz yz`.
#[inline(always)]
fn inertia_to_array<S: Scalar>(x: &RigidInertia<S>) -> [S; 10] {
    let i = &x.i_o;
    [
        x.mass, x.h.x, x.h.y, x.h.z, i.xx, i.yy, i.zz, i.xy, i.xz, i.yz,
    ]
}

/// Pass 1 (base to tip), what does not depend on `qdd`: the base-frame axes `S_i`, their
/// rates `S'_i = v_{i-1} x S_i`, the velocities `v_i` (in `ws.v`), the inertias `I_i`
/// (in `ws.ic`), their rates `I'_i` (in `ws.icdot`) and the momenta `h_i = I_i v_i`
/// (in `ws.hc`).
#[inline(always)]
fn base_frame_motion<S: Scalar>(p: &ChainParams<S>, ws: &mut Workspace<S>, q: &[S], qd: &[S]) {
    let n = p.dof();
    let mut ox = Transform::identity();
    let mut v = Motion::zero();
    for i in 0..n {
        let j = &p.joints[i];
        ox = ox.compose(&joint_transform(j, q[i]));
        let s = ox.motion_to_parent(&j.subspace);
        ws.sdot[i] = v.cross(s);
        v = v + s.scale(qd[i]);
        let inertia = j.inertia.to_parent(&ox);
        ws.hc[i] = inertia.mul_motion(&v);
        ws.icdot[i] = inertia.rate(&v);
        ws.ic[i] = inertia;
        ws.s[i] = s;
        ws.v[i] = v;
    }
}

/// Pass 2 (base to tip), at the accelerations `qdd`: `a_i = a_{i-1} + S_i qdd_i + S'_i
/// qd_i` (`a_0 = -g`), `psi_i = a_{i-1} x S_i + v_{i-1} x S'_i` (in `ws.psi`) and the
/// body forces `f_i = I_i a_i + v_i x* h_i` (in `ws.f`).
#[inline(always)]
fn base_frame_forces<S: Scalar>(p: &ChainParams<S>, ws: &mut Workspace<S>, qd: &[S], qdd: &[S]) {
    let n = p.dof();
    let mut a = Motion::new(Vec3::zeros(), -p.gravity);
    for i in 0..n {
        let (s, sdot, v) = (ws.s[i], ws.sdot[i], ws.v[i]);
        let v_parent = if i == 0 { Motion::zero() } else { ws.v[i - 1] };
        ws.psi[i] = a.cross(s) + v_parent.cross(sdot);
        a = a + s.scale(qdd[i]) + sdot.scale(qd[i]);
        ws.f[i] = ws.ic[i].mul_motion(&a) + cross_force(&v, &ws.hc[i]);
    }
}

/// The torques `tau_i = S_i . sum_{k >= i} f_k` of the forces of [`base_frame_forces`]
/// (RNEA's backward pass in base coordinates), leaving `ws.f` as it was.
#[inline(always)]
fn base_frame_torques<S: Scalar>(ws: &Workspace<S>, tau: &mut [S]) {
    let n = tau.len();
    let mut f = Wrench::zero();
    for i in (0..n).rev() {
        f += ws.f[i];
        tau[i] = f.dot_motion(&ws.s[i]);
    }
}

/// The composite inertias `I^c_i` (in `ws.icc`) and per row `I^c_i S_i` (in
/// `ws.ic_s`), tip to base, for [`mass_matrix_of_composites`] (the derivatives' own
/// composites are [`derivative_sweep`]'s running sums, the same sums in the same order).
#[inline(always)]
fn composite_inertias<S: Scalar>(ws: &mut Workspace<S>) {
    let n = ws.s.len();
    for i in (0..n).rev() {
        let mut ic = ws.ic[i];
        if i + 1 < n {
            ic = ic.add(&ws.icc[i + 1]);
        }
        ws.icc[i] = ic;
        ws.ic_s[i] = ic.mul_motion(&ws.s[i]);
    }
}

/// The joint-space inertia matrix from the composite inertias of
/// [`composite_inertias`]: `M_ij = (I^c_i S_i) . S_j` for `j <= i` (base coordinates).
#[inline(always)]
fn mass_matrix_of_composites<S: Scalar>(ws: &Workspace<S>, m: &mut [S]) {
    let n = ws.s.len();
    for i in 0..n {
        for j in 0..=i {
            let mij = ws.ic_s[i].dot_motion(&ws.s[j]);
            m[i * n + j] = mij;
            m[j * n + i] = mij;
        }
    }
}

/// One step of the articulated-body inertia pass (tip to base), written once for
/// [`aba`](crate::dynamics::aba) and [`mass_matrix_inverse`]:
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
    let mut i_a = ia.sub_outer(&u, d_inv);
    if let Some(k) = p.joints[i].subspace_index {
        i_a.zero_row_column(k);
    }
    let up = i_a.to_parent(&ws.x[i]);
    ws.ia[i - 1] = ws.ia[i - 1].add(&up);
    Some(i_a)
}

/// Up to this many joints [`mass_matrix_inverse`] factors the mass matrix
/// ([`mass_matrix_inverse_dense`]); above, it runs the articulated-body sweeps
/// ([`mass_matrix_inverse_articulated`]), whose cost grows as `n^2` and not `n^3`.
/// Forward dynamics ([`forward_dynamics`](crate::dynamics::forward_dynamics)) switches
/// from the factored mass matrix to ABA at the same count. The crossover was measured
/// for the inverse (docs/generator.md); for forward dynamics it is taken over, not
/// measured.
pub const DENSE_INVERSE_MAX_DOF: usize = 16;

/// The inverse mass matrix `M(q)^-1`, row-major n x n, both triangles: for
/// `n <=` [`DENSE_INVERSE_MAX_DOF`] the composite-rigid-body `M` and its `L D L^T`
/// inverse ([`mass_matrix_inverse_dense`]), else the articulated-body sweeps
/// ([`mass_matrix_inverse_articulated`]). The choice depends on `n` only, so both paths
/// (and the traced code) run the same operations. A body with no inertia about its
/// joint axis makes the result non-finite.
#[inline]
pub fn mass_matrix_inverse<S: Scalar>(
    p: &ChainParams<S>,
    ws: &mut Workspace<S>,
    q: &[S],
    minv: &mut [S],
) {
    if p.dof() <= DENSE_INVERSE_MAX_DOF {
        mass_matrix_inverse_dense(p, ws, q, minv)
    } else {
        mass_matrix_inverse_articulated(p, ws, q, minv)
    }
}

/// `M(q)^-1` as [`mass_matrix`](crate::dynamics::mass_matrix) (CRBA) followed by
/// [`symmetric_inverse`]: on Baxter's right arm 1441 operations in straight-line code
/// against the 3245 of [`mass_matrix_inverse_articulated`] (docs/generator.md), but
/// `n^3 / 2` multiply-adds for the inverse.
#[inline]
pub fn mass_matrix_inverse_dense<S: Scalar>(
    p: &ChainParams<S>,
    ws: &mut Workspace<S>,
    q: &[S],
    minv: &mut [S],
) {
    let mut m = core::mem::take(&mut ws.mat_m);
    super::crba::mass_matrix(p, ws, q, &mut m);
    symmetric_inverse(ws, &m, minv);
    ws.mat_m = m;
}

/// The inverse mass matrix `M(q)^-1`, row-major n x n, in one articulated-body sweep and
/// one outward sweep, without forming or factoring `M` (Carpentier, "Analytical inverse
/// of the joint space inertia matrix", 2018): `O(n^2)` operations.
///
/// Column k of `M^-1` is ABA's `qdd` for `tau = e_k` with no velocity or gravity. Inward,
/// with `F^k_i` the bias force that unit torque at joint k exerts on body i's articulated
/// body: `m_ik = D_i^-1 (delta_ik - S_i^T F^k_i)` and
/// `F^k_{i-1} = X_i^*(F^k_i + U_i m_ik)` (`k >= i`). Outward, with `A^k_i` the
/// acceleration of body i: `(M^-1)_ik = m_ik - D_i^-1 U_i^T X_i A^k_{i-1}` and
/// `A^k_i = X_i A^k_{i-1} + S_i (M^-1)_ik`. The upper triangle is computed, the lower
/// copied. A body with no inertia about its joint axis makes the result non-finite.
#[inline]
pub fn mass_matrix_inverse_articulated<S: Scalar>(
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

/// `m = L D L^T` (L unit lower triangular) of a symmetric positive definite `m`
/// (row-major n x n), into the workspace: `d_j = m_jj - sum_{k<j} L_jk (L_jk d_k)` and
/// `L_ij d_j = m_ij - sum_{k<j} L_ik (L_jk d_k)` (`L` in `mat_l`, `L D` in `mat_ld`,
/// `D^-1` in `ldl_d_inv`), about `n^3 / 6` multiply-adds and n divisions.
///
/// A singular (or indefinite) `m` gives NaN in every `1 / d_j`, not large finite values:
/// a pivot `d_j` below `1e-12 tr(m)` is taken as zero. Without branching on values (the
/// function is traced), `1e-300 sum_j sqrt(d_j - 1e-12 tr(m))` is added to each `1 /
/// d_j` once the factorisation is done: nothing for a regular matrix, NaN for such a
/// pivot, and no square root on the chain from one pivot to the next. (A body with no
/// inertia about its joint axis leaves a pivot of rounding size, 1e-17 and not 0, once
/// the inertias are in base coordinates.)
#[inline]
pub fn ldl_factor<S: Scalar>(ws: &mut Workspace<S>, m: &[S]) {
    let n = ws.ldl_d_inv.len();
    let (l, ld, d_inv) = (&mut ws.mat_l, &mut ws.mat_ld, &mut ws.ldl_d_inv);
    let mut trace = S::zero();
    for j in 0..n {
        trace += m[j * n + j];
    }
    let tiny = trace * S::from_f64(1e-12);
    let mut guard = S::zero();
    for j in 0..n {
        let mut dj = m[j * n + j];
        for k in 0..j {
            dj -= l[j * n + k] * ld[j * n + k];
        }
        guard += (dj - tiny).sqrt();
        let dj_inv = S::one() / dj;
        d_inv[j] = dj_inv;
        for i in j + 1..n {
            let mut v = m[i * n + j];
            for k in 0..j {
                v -= l[i * n + k] * ld[j * n + k];
            }
            ld[i * n + j] = v;
            l[i * n + j] = v * dj_inv;
        }
    }
    let guard = S::from_f64(1e-300) * guard;
    for d in d_inv.iter_mut() {
        *d += guard;
    }
}

/// `x = m^-1 b` in place (`b` of n entries) from the factors of [`ldl_factor`]: `L y =
/// b`, `z = D^-1 y`, `L^T x = z`, about `n^2` multiply-adds.
#[inline]
pub fn ldl_solve<S: Scalar>(ws: &Workspace<S>, b: &mut [S]) {
    let n = ws.ldl_d_inv.len();
    let (l, d_inv) = (&ws.mat_l, &ws.ldl_d_inv);
    for i in 1..n {
        let mut v = b[i];
        for k in 0..i {
            v -= l[i * n + k] * b[k];
        }
        b[i] = v;
    }
    for i in (0..n).rev() {
        let mut v = b[i] * d_inv[i];
        for k in i + 1..n {
            v -= l[k * n + i] * b[k];
        }
        b[i] = v;
    }
}

/// The inverse of a symmetric positive definite `m` (row-major n x n) from its `L D L^T`
/// factors ([`ldl_factor`]): `X = L^-1` (`X_ij = -sum_{j<=k<i} L_ik X_kj`) and `(m^-1)_ij
/// = sum_{k >= max(i, j)} X_ki X_kj / d_k`, about `n^3 / 2` multiply-adds and n
/// divisions. A singular (or indefinite) `m` gives NaN entries ([`ldl_factor`]).
#[inline]
pub fn symmetric_inverse<S: Scalar>(ws: &mut Workspace<S>, m: &[S], minv: &mut [S]) {
    ldl_factor(ws, m);
    let n = ws.ldl_d_inv.len();
    let (l, x, d_inv) = (&ws.mat_l, &mut ws.mat_x, &ws.ldl_d_inv);
    for j in 0..n {
        x[j * n + j] = S::one();
        for i in j + 1..n {
            let mut v = -l[i * n + j];
            for k in j + 1..i {
                v -= l[i * n + k] * x[k * n + j];
            }
            x[i * n + j] = v;
        }
    }
    for i in 0..n {
        for j in i..n {
            let mut v = x[j * n + i] * d_inv[j];
            for k in j + 1..n {
                v += x[k * n + i] * (x[k * n + j] * d_inv[k]);
            }
            minv[i * n + j] = v;
            minv[j * n + i] = v;
        }
    }
}

/// `d qdd / d q`, `d qdd / d qd` of forward dynamics at `(q, qd, tau)` and `M(q)^-1`
/// (`= d qdd / d tau`), row-major n x n: [`aba_derivative_terms`] (`d tau / d(q, qd)` at
/// `qdd = ABA(q, qd, tau)`, and `M^-1`), then `d qdd / d(q, qd) = -M^-1 d tau / d(q, qd)`
/// by [`neg_product`].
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
    let mut dtau_dq = core::mem::take(&mut ws.mat_a);
    let mut dtau_dqd = core::mem::take(&mut ws.mat_b);
    aba_derivative_terms(p, ws, q, qd, tau, &mut dtau_dq, &mut dtau_dqd, minv);
    neg_product(n, minv, &dtau_dq, dqdd_dq);
    neg_product(n, minv, &dtau_dqd, dqdd_dqd);
    ws.mat_a = dtau_dq;
    ws.mat_b = dtau_dqd;
}

/// [`aba_derivatives`] before its products: `d tau / d q`, `d tau / d qd` of RNEA at
/// `(q, qd, qdd)` with `qdd = ABA(q, qd, tau)`, and `M(q)^-1`, row-major n x n, all from
/// the passes of [`rnea_derivatives`]: [`aba_derivative_sweep_terms`] (what the code
/// generator traces), then [`derivative_sweep`].
///
/// (Straight-line code pays for every operation: on Baxter the mass matrix, its factors
/// and `h` take about 1000 operations on top of the RNEA derivatives this way, where ABA
/// and the articulated-body sweeps of [`mass_matrix_inverse_articulated`] took about
/// 4500.)
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn aba_derivative_terms<S: Scalar>(
    p: &ChainParams<S>,
    ws: &mut Workspace<S>,
    q: &[S],
    qd: &[S],
    tau: &[S],
    dtau_dq: &mut [S],
    dtau_dqd: &mut [S],
    minv: &mut [S],
) {
    let mut terms = core::mem::take(&mut ws.terms);
    aba_derivative_sweep_terms(p, ws, q, qd, tau, &mut terms, minv);
    derivative_sweep(p.dof(), &mut terms, dtau_dq, dtau_dqd);
    ws.terms = terms;
}

/// The traced part of [`aba_derivatives`] (before its `Epilogue`): `M^-1` into `minv`
/// and, at `qdd = M^-1 (tau - h)`, the per-joint results of the passes base to tip into
/// `terms` (as [`rnea_derivative_terms`] writes them), for [`derivative_sweep`] to turn
/// into `d tau / d(q, qd)`. `M_ij = (I^c_i S_i) . S_j` from the composite inertias,
/// `M^-1` from the `L D L^T` factors of that ([`symmetric_inverse`]), `h` from the
/// base-frame forces at `qdd = 0`, and `qdd = M^-1 (tau - h)` (the value ABA computes).
#[inline]
pub fn aba_derivative_sweep_terms<S: Scalar>(
    p: &ChainParams<S>,
    ws: &mut Workspace<S>,
    q: &[S],
    qd: &[S],
    tau: &[S],
    terms: &mut [S],
    minv: &mut [S],
) {
    let n = p.dof();
    let mut qdd = core::mem::take(&mut ws.qdd);
    let mut m = core::mem::take(&mut ws.mat_m);
    base_frame_motion(p, ws, q, qd);
    composite_inertias(ws);
    mass_matrix_of_composites(ws, &mut m);
    symmetric_inverse(ws, &m, minv);
    // h = C qd + g from the base-frame forces at qdd = 0 (in `qdd` first), then
    // qdd = M^-1 (tau - h) (`tau - h` in the first entries of `terms` meanwhile)
    let zeros = core::mem::take(&mut ws.zeros);
    base_frame_forces(p, ws, qd, &zeros);
    ws.zeros = zeros;
    base_frame_torques(ws, &mut qdd);
    for ((d, &t), &h) in terms[..n].iter_mut().zip(tau).zip(qdd.iter()) {
        *d = t - h;
    }
    for i in 0..n {
        let mut v = S::zero();
        for k in 0..n {
            v += minv[i * n + k] * terms[k];
        }
        qdd[i] = v;
    }
    base_frame_forces(p, ws, qd, &qdd);
    write_terms(ws, terms);
    ws.qdd = qdd;
    ws.mat_m = m;
}
